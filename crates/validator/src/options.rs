//! What a validation run checks and how hard: [`Options`].

use std::path::PathBuf;

use graspmap_kinematics::newton::NewtonOptions;

/// Which method estimates the false negatives (`docs/validation.md`, "False negatives").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum EstimatorChoice {
    /// The closed form where the arm's geometry admits one, else the global search.
    #[default]
    Auto,
    /// The closed-form inverse kinematics, every branch
    /// ([`AnalyticIk`](graspmap_kinematics::AnalyticIk)); a setting error for an arm without
    /// one.
    Analytic,
    /// The global search ([`global_search`](graspmap_kinematics::global::global_search)): seeds
    /// from a bank of FK samples near the target and uniform ones, damped Newton with
    /// null-space moves.
    Global,
}

impl EstimatorChoice {
    /// The name used on the command line: `auto`, `analytic`, `global`.
    pub fn as_str(self) -> &'static str {
        match self {
            EstimatorChoice::Auto => "auto",
            EstimatorChoice::Analytic => "analytic",
            EstimatorChoice::Global => "global",
        }
    }
}

impl std::str::FromStr for EstimatorChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(EstimatorChoice::Auto),
            "analytic" => Ok(EstimatorChoice::Analytic),
            "global" => Ok(EstimatorChoice::Global),
            other => Err(format!(
                "unknown estimator {other:?}: auto, analytic or global"
            )),
        }
    }
}

/// Settings of [`validate`](crate::validate). Every field has a documented default
/// ([`Options::default`]); the `table-validate` flags map one to one onto them.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// The robot directory (`robot.toml` + URDF) to re-check the table against. `None`: the
    /// robot source the table's manifest records (format 2.0: the robot directory, or the bare
    /// URDF with its settings, that `table-gen` was given; a relative path is relative to the
    /// current directory); without either the robot checks (staleness, forward kinematics,
    /// collisions, false negatives) are skipped. Default `None`.
    pub robot: Option<PathBuf>,
    /// Directories searched first for `package://` mesh paths (then `ROS_PACKAGE_PATH` and
    /// `AMENT_PREFIX_PATH`), after a robot directory's own `package_paths`. Default none.
    pub package_paths: Vec<PathBuf>,
    /// Seed of every random choice (samples and IK starts). Default 1.
    pub seed: u64,
    /// Check forward kinematics, collisions and manipulability on a seeded random subset of this
    /// many reachable rows instead of on all of them. Default `None` (all rows).
    pub fk_sample: Option<usize>,
    /// Position tolerance (m) of the forward-kinematics check and the false-negative IK.
    /// Default `None`: `tol_pos` of the table's solver settings, else 1e-4.
    pub tol_pos: Option<f64>,
    /// Rotation tolerance (rad), as [`Options::tol_pos`]. Default `None`: `tol_rot` of the solver
    /// settings, else 1e-3.
    pub tol_rot: Option<f64>,
    /// Rows sampled for the false-negative estimate among the rows marked unreachable that no
    /// bound rejected (statuses `joint_limit`, `singular`, `not_converged`, and
    /// `floor_collision` / `self_collision` with `steps > 0`), stratified by status
    /// ([`stats::allocate`](crate::stats::allocate)). 0 turns the estimate off. Default 1000.
    pub fn_sample: usize,
    /// Rows sampled separately among the `out_of_reach` rows, a check of the reach bound.
    /// Default 100.
    pub fn_sample_out_of_reach: usize,
    /// Rows sampled separately among the rows rejected at the TCP without solving
    /// (`floor_collision` / `self_collision` with `steps = 0`), a check of those checks.
    /// Default 100.
    pub fn_sample_rejected: usize,
    /// The estimator. Default [`EstimatorChoice::Auto`].
    pub fn_estimator: EstimatorChoice,
    /// Uniform random starts per sampled row of the global search, after the bank's seeds.
    /// Default 16.
    pub fn_starts: usize,
    /// Seeds per sampled row from the global search's bank of FK samples, nearest the target
    /// pose first. Default 8.
    pub fn_bank_seeds: usize,
    /// Configurations drawn for the global search's bank (the collision-free ones are kept).
    /// Default 16384.
    pub fn_bank: usize,
    /// The global search's solver; its tolerances are replaced by the table's. Default
    /// [`NewtonOptions::default`] (40 iterations per convergence, 8 limit repairs, 16
    /// null-space steps, collisions checked at the solution).
    pub newton: NewtonOptions,
    /// Thickness of the height slices (m). Default `None`: the grid's radius step.
    pub slice_height: Option<f64>,
    /// Smallest acceptable share of reachable poses (reachable rows / all rows), in `[0, 1]`.
    /// Default `None` (no threshold).
    pub min_coverage: Option<f64>,
    /// Largest acceptable estimated false-negative share (point estimate), in `[0, 1]`.
    /// Default `None` (no threshold).
    pub max_false_negative: Option<f64>,
    /// Smallest acceptable estimated recall (point estimate: reachable rows found over those
    /// plus the estimated missed ones), in `[0, 1]`. Default `None` (no threshold).
    pub min_recall: Option<f64>,
    /// Examples kept per kind of finding. Default 5.
    pub examples: usize,
    /// Nodes listed as the worst in the report. Default 10.
    pub worst_nodes: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            robot: None,
            package_paths: Vec::new(),
            seed: 1,
            fk_sample: None,
            tol_pos: None,
            tol_rot: None,
            fn_sample: 1000,
            fn_sample_out_of_reach: 100,
            fn_sample_rejected: 100,
            fn_estimator: EstimatorChoice::Auto,
            fn_starts: 16,
            fn_bank_seeds: 8,
            fn_bank: 16384,
            newton: NewtonOptions::default(),
            slice_height: None,
            min_coverage: None,
            max_false_negative: None,
            min_recall: None,
            examples: 5,
            worst_nodes: 10,
        }
    }
}

impl Options {
    /// Checks the settings that have a range.
    ///
    /// # Errors
    ///
    /// [`crate::Error::Options`] naming the setting.
    pub fn check(&self) -> Result<(), crate::Error> {
        let bad =
            |setting: &'static str, reason: String| Err(crate::Error::Options { setting, reason });
        for (setting, value) in [
            ("min_coverage", self.min_coverage),
            ("max_false_negative", self.max_false_negative),
            ("min_recall", self.min_recall),
        ] {
            if let Some(v) = value
                && !(0.0..=1.0).contains(&v)
            {
                return bad(setting, format!("{v} is not a share in [0, 1]"));
            }
        }
        for (setting, value) in [
            ("tol_pos", self.tol_pos),
            ("tol_rot", self.tol_rot),
            ("slice_height", self.slice_height),
        ] {
            if let Some(v) = value
                && !(v.is_finite() && v > 0.0)
            {
                return bad(setting, format!("{v} is not a positive number"));
            }
        }
        if self.fk_sample == Some(0) {
            return bad("fk_sample", "a sample needs at least one row".into());
        }
        for (setting, value) in [
            ("max_false_negative", self.max_false_negative),
            ("min_recall", self.min_recall),
        ] {
            if value.is_some() && self.fn_sample == 0 {
                return bad(
                    setting,
                    "needs the false-negative estimate (fn_sample > 0)".into(),
                );
            }
        }
        Ok(())
    }
}
