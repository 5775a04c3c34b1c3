//! The options of a query ([`QueryOptions`]: the ranking [`Weights`], the margins, the
//! [`BaseTolerance`], the look-up tolerances and the search's budgets), their defaults, and their
//! checks ([`QueryOptions::validate`]) in one place.

use crate::error::{Error, PlanError};
use crate::index::LookupTolerance;

/// The largest margin (m) an option or a scene may ask for.
pub const MAX_MARGIN: f64 = 1.0;
/// The largest base tolerance along x and y (m) an option or a scene may ask for.
pub const MAX_TOLERANCE_XY: f64 = 0.5;
/// The largest base tolerance in yaw (deg) an option or a scene may ask for.
pub const MAX_TOLERANCE_YAW_DEG: f64 = 45.0;

/// Weights of the ranking: `score = distance · d − beta · w_β` (lower is better).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// Weight of the drive distance (per m). Default 1.
    pub distance: f64,
    /// Weight of the width of the feasible β range around the grasp (per rad). Default 0.1: a
    /// full 180° range is worth 0.31 m of driving.
    pub beta: f64,
}

impl Weights {
    /// The ranking score (lower is better) of a base `distance` metres from the pose it is
    /// measured from (the start, or the pick's base for a place) whose feasible β range is
    /// `beta` radians wide: `distance · d − beta · w_β`. Every ranking of the query is by this
    /// score.
    ///
    /// ```
    /// use graspmap_query::Weights;
    /// let w = Weights::default();
    /// // A full 180° range is worth 0.31 m of driving.
    /// assert!((w.score(1.0, std::f64::consts::PI) - (1.0 - 0.1 * std::f64::consts::PI)).abs() < 1e-12);
    /// ```
    #[inline]
    pub fn score(&self, distance: f64, beta: f64) -> f64 {
        self.distance * distance - self.beta * beta
    }
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            distance: 1.0,
            beta: 0.1,
        }
    }
}

/// How far a real base may stop from the pose it was sent to: a box of ±`xy` metres along and
/// across the base's heading and ±`yaw` radians about the vertical, centred on the returned base
/// pose. A returned pose keeps the grasp feasible — an IK solution on the branch of the returned
/// `q`, within the joint limits and the manipulability threshold, every collision check with its
/// margin — at the box's centre and its 8 corners
/// (`docs/scene-format.md`, "Margins and base tolerance"). [`BaseTolerance::NONE`] turns the
/// check off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseTolerance {
    /// Half-width (m) of the box along and across the heading. Default 0.03.
    pub xy: f64,
    /// Half-width (rad) of the box about the vertical. Default 3°.
    pub yaw: f64,
}

impl BaseTolerance {
    /// No tolerance: the base is taken to stop exactly where it is sent.
    pub const NONE: BaseTolerance = BaseTolerance { xy: 0.0, yaw: 0.0 };

    /// Whether both half-widths are 0 (the check is off).
    pub fn is_none(&self) -> bool {
        self.xy == 0.0 && self.yaw == 0.0
    }

    /// The box scaled by `s`.
    pub fn scaled(&self, s: f64) -> BaseTolerance {
        BaseTolerance {
            xy: self.xy * s,
            yaw: self.yaw * s,
        }
    }
}

impl Default for BaseTolerance {
    fn default() -> Self {
        BaseTolerance {
            xy: 0.03,
            yaw: 3f64.to_radians(),
        }
    }
}

/// Options of a query. `Default` gives the documented defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct QueryOptions {
    /// Ranking weights.
    pub weights: Weights,
    /// Clearance (m) kept between the footprint and every obstacle. Default 0.05. A scene's
    /// `[margins]` overrides it.
    pub footprint_margin: f64,
    /// Clearance (m) kept between the arm's links and every obstacle, at the returned `q`, along
    /// the whole-body refinement and across the base tolerance (needs `refine`). Default 0.02.
    /// A scene's `[margins]` overrides it.
    pub arm_margin: f64,
    /// Clearance (m) kept between the gripper's boxes and every obstacle but the object's support
    /// (which the gripper may touch by `support_tolerance`), and the floor unless the object
    /// stands on it. Default 0.01. A scene's `[margins]` overrides it.
    pub gripper_margin: f64,
    /// The base error a returned pose must tolerate (needs `refine`; [`BaseTolerance::NONE`]
    /// turns it off). Default ±0.03 m, ±3°. A scene's `[base_tolerance]` overrides it.
    pub base_tolerance: BaseTolerance,
    /// Also find, for each returned pose, the largest multiple of the base tolerance's box (of
    /// the default box when the tolerance is off) that it holds, by bisection to 1 % of it
    /// ([`ToleranceReport::max`](crate::ToleranceReport)). Reported only, not ranked on. Default
    /// false.
    pub max_tolerance: bool,
    /// How deep (m) the gripper may touch the surface the object rests on, and how far (m) an
    /// obstacle's top may be from the object's bottom to count as that support. Default 0.01.
    pub support_tolerance: f64,
    /// Look-up tolerances; `None`: the table's [`TableIndex::default_tolerance`](crate::TableIndex::default_tolerance).
    pub tolerance: Option<LookupTolerance>,
    /// Height window (m) for the rings that generate candidates; `None`: half the radius step
    /// plus half the tilt arc at the largest radius.
    pub height_tolerance: Option<f64>,
    /// Answers to return: the best and `top_k − 1` alternatives. Default 1.
    pub top_k: usize,
    /// Refine each returned pose by RMRC from the table's `q` and check the arm against the
    /// obstacles (needs the `kinematics` feature). Default true with the feature.
    pub refine: bool,
    /// Refine each returned pose off the table's grid with the whole-body model: the base moves
    /// toward a lower score while the hand stays on the grasp pose ([`WholeBody`](crate::WholeBody)).
    /// Needs `refine` and the `kinematics` feature; ignored without `refine`. Default true with
    /// the feature.
    pub whole_body: bool,
    /// Cell size (m) of the occupancy grid. Default 0.05.
    pub grid_resolution: f64,
    /// Approach-direction step (rad) in the uniform scheme. Default 10°.
    pub uniform_yaw_step: f64,
    /// Valid pick poses to pair with place poses in the two-pose search. Default 6.
    pub beam: usize,
    /// Refinements (targets solved by RMRC, see [`Stats::refinements`](crate::Stats)) to run at
    /// most per phase before giving up. Default 400.
    pub max_checks: usize,
    /// Distinct table seeds (inverse-kinematics branches) tried per candidate. Default 4.
    pub seeds_per_candidate: usize,
    /// Hold the robot's torso lift at this joint value (m) instead of choosing it
    /// ([`MobileRobot::torso`](crate::MobileRobot)); must lie within the joint's limits. Default
    /// `None`: the query chooses the torso height for each pose.
    pub torso: Option<f64>,
}

impl Default for QueryOptions {
    fn default() -> Self {
        QueryOptions {
            weights: Weights::default(),
            footprint_margin: 0.05,
            arm_margin: 0.02,
            gripper_margin: 0.01,
            base_tolerance: BaseTolerance::default(),
            max_tolerance: false,
            support_tolerance: 0.01,
            tolerance: None,
            height_tolerance: None,
            top_k: 1,
            refine: cfg!(feature = "kinematics"),
            whole_body: cfg!(feature = "kinematics"),
            grid_resolution: 0.05,
            uniform_yaw_step: 10f64.to_radians(),
            beam: 6,
            max_checks: 400,
            seeds_per_candidate: 4,
            torso: None,
        }
    }
}

impl QueryOptions {
    /// Checks every option against its range; what [`Planner::new`](crate::Planner::new) runs.
    ///
    /// ```
    /// use graspmap_query::{ErrorKind, QueryOptions};
    /// assert!(QueryOptions::default().validate().is_ok());
    /// let bad = QueryOptions { arm_margin: -0.01, ..QueryOptions::default() };
    /// let e = bad.validate().unwrap_err();
    /// assert_eq!(e.kind(), ErrorKind::InvalidOption);
    /// assert_eq!(e.to_string(), "option arm_margin: must be a number in [0, 1] m");
    /// ```
    ///
    /// # Errors
    ///
    /// [`ErrorKind::InvalidOption`](crate::ErrorKind::InvalidOption) naming the option: a margin
    /// outside 0 to [`MAX_MARGIN`] m, a base tolerance outside 0 to [`MAX_TOLERANCE_XY`] m or
    /// 0° to [`MAX_TOLERANCE_YAW_DEG`]°, a negative or non-finite support tolerance, a
    /// non-finite weight, a look-up tolerance that is not positive and finite, a negative or
    /// non-finite height tolerance, a zero `top_k`, `beam` or `seeds_per_candidate`, a
    /// non-positive grid resolution or yaw step, or refinement asked for without the
    /// `kinematics` feature.
    pub fn validate(&self) -> Result<(), Error> {
        let opts = self;
        let bad = |option, problem: &str| -> Error {
            PlanError::Option {
                option,
                problem: problem.to_string(),
            }
            .into()
        };
        for (option, v) in [
            ("footprint_margin", opts.footprint_margin),
            ("arm_margin", opts.arm_margin),
            ("gripper_margin", opts.gripper_margin),
        ] {
            if !(0.0..=MAX_MARGIN).contains(&v) {
                return Err(bad(
                    option,
                    &format!("must be a number in [0, {MAX_MARGIN}] m"),
                ));
            }
        }
        let t = opts.base_tolerance;
        if !(0.0..=MAX_TOLERANCE_XY).contains(&t.xy) {
            return Err(bad(
                "base_tolerance.xy",
                &format!("must be a number in [0, {MAX_TOLERANCE_XY}] m"),
            ));
        }
        if !(0.0..=MAX_TOLERANCE_YAW_DEG.to_radians()).contains(&t.yaw) {
            return Err(bad(
                "base_tolerance.yaw",
                &format!("must be an angle in [0°, {MAX_TOLERANCE_YAW_DEG}°]"),
            ));
        }
        if !(opts.support_tolerance >= 0.0 && opts.support_tolerance.is_finite()) {
            return Err(bad("support_tolerance", "must be a finite number ≥ 0"));
        }
        if !(opts.weights.distance.is_finite() && opts.weights.beta.is_finite()) {
            let option = if opts.weights.distance.is_finite() {
                "weights.beta"
            } else {
                "weights.distance"
            };
            return Err(bad(option, "must be a finite number"));
        }
        if let Some(t) = opts.tolerance {
            if !(t.position > 0.0 && t.position.is_finite()) {
                return Err(bad(
                    "tolerance.position",
                    "must be a positive finite number",
                ));
            }
            if !(t.rotation > 0.0 && t.rotation.is_finite()) {
                return Err(bad(
                    "tolerance.rotation",
                    "must be a positive finite number",
                ));
            }
        }
        if let Some(h) = opts.height_tolerance
            && !(h >= 0.0 && h.is_finite())
        {
            return Err(bad("height_tolerance", "must be a finite number ≥ 0"));
        }
        if opts.top_k == 0 {
            return Err(bad("top_k", "must be at least 1"));
        }
        if opts.beam == 0 {
            return Err(bad("beam", "must be at least 1"));
        }
        if opts.seeds_per_candidate == 0 {
            return Err(bad("seeds_per_candidate", "must be at least 1"));
        }
        if !(opts.grid_resolution > 0.0 && opts.grid_resolution.is_finite()) {
            return Err(bad("grid_resolution", "must be positive"));
        }
        if opts.uniform_yaw_step.is_nan() || opts.uniform_yaw_step <= 0.0 {
            return Err(bad("uniform_yaw_step", "must be positive"));
        }
        if opts.torso.is_some_and(|t| !t.is_finite()) {
            return Err(bad("torso", "must be a finite number"));
        }
        if opts.whole_body && opts.refine && !cfg!(feature = "kinematics") {
            return Err(bad("whole_body", "needs the `kinematics` feature"));
        }
        if opts.refine && !cfg!(feature = "kinematics") {
            return Err(bad("refine", "needs the `kinematics` feature"));
        }
        Ok(())
    }
}
