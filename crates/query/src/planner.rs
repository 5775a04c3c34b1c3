//! The public entry point of the base-pose search (the paper's section 4, made exact):
//! [`Planner`], its [`QueryOptions`] and ranking [`Weights`].
//!
//! [`Planner::plan`] runs one query as a pipeline of stages, each in its own module and each
//! handing its result to the next:
//!
//! 1. **The task** (`task`): the concrete grasps, the hand pose in the world of each grasp at
//!    the pick and at the place, and the gripper checked there against the obstacles (its pose
//!    does not depend on the base).
//! 2. **Candidates** (`candidates`): for each grasp, base poses that put the hand on the table's
//!    rings of nodes near its height. A ring of horizontal radius ρ gives arm base positions on the
//!    circle of radius ρ about the hand, one per *approach direction* φ (the world direction from
//!    the arm base to the hand). In the paper scheme a hand orientation whose x axis is
//!    horizontal, `R = Rz(γ) · Rx(β)`, has `α = γ − φ` in the node frame, so the approach
//!    directions `φ = γ − α_i` hit the table's α samples exactly; the uniform scheme samples φ in
//!    fixed steps. The arm base yaw makes the arm face the hand (the node's pan is 0) when the
//!    table is rotationally symmetric, and runs over the node pans otherwise. Every candidate is
//!    looked up in the table from its own hand pose in the arm base frame
//!    ([`TableIndex::lookup`]), which is also how a returned pose can be re-verified.
//! 3. **Ranking** (`rank`): candidates come out best first by
//!    `w_d · distance from the start − w_β · β width`, lazily: with a rotationally symmetric
//!    table in the paper scheme a candidate is answered by one bit test, the candidates of one
//!    ring and grasp wait as a group under a lower bound of their scores until that bound comes
//!    up, and a candidate's full look-up (for a common pose, the other phase's too) runs only when
//!    its bound does. The order is the exact score order.
//! 4. **Checks** (`checks`, `drive`): best first, each candidate's footprint against the
//!    obstacles, its drivability from the start on the occupancy grid, and, with refinement, RMRC
//!    from the table's `q` to the exact hand pose and the arm at that solution against the
//!    obstacles. The RMRC solutions (by target in the arm base frame) and the occupancy grid are
//!    memos owned by their stage for the length of one query.
//! 5. **Modes** (`modes`): pick only; one common pose for pick and place with the same grasp; or
//!    two poses with drives start → pick → place. Each returns a [`Plan`].

use std::ops::Deref;
use std::sync::Arc;
use std::time::Instant;

use nalgebra::Isometry3;

use crate::error::{Error, PlanError};
use crate::geometry::BasePose;
use crate::index::{Lookup, LookupTolerance, TableIndex};
use crate::modes;
use crate::plan::Plan;
use crate::robot::MobileRobot;
use crate::scene::Scene;
use crate::task::Task;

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
    /// Look-up tolerances; `None`: the table's [`TableIndex::default_tolerance`].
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
        }
    }
}

/// A table or a robot as a planner holds it: borrowed ([`Planner::new`]) or shared
/// ([`Planner::shared`]).
#[derive(Debug)]
pub(crate) enum Held<'a, T> {
    Borrowed(&'a T),
    Shared(Arc<T>),
}

impl<T> Clone for Held<'_, T> {
    fn clone(&self) -> Self {
        match self {
            Held::Borrowed(t) => Held::Borrowed(t),
            Held::Shared(t) => Held::Shared(Arc::clone(t)),
        }
    }
}

impl<T> Deref for Held<'_, T> {
    type Target = T;

    fn deref(&self) -> &T {
        match self {
            Held::Borrowed(t) => t,
            Held::Shared(t) => t,
        }
    }
}

/// Selects base poses against one table for one robot. Immutable, `Send + Sync`; one planner
/// serves any number of scenes, from any number of threads (each [`Planner::plan`] call owns its
/// own search state). Creating one costs a few milliseconds with the `kinematics` feature (the
/// arm's reach bounds).
///
/// A planner either borrows its table and robot ([`Planner::new`], a `Planner<'a>` that lives in
/// their scope) or shares them ([`Planner::shared`], a `Planner<'static>` that keeps them alive
/// through [`Arc`]s: for a planner stored in a long-lived object, a server's state or a binding).
/// Both plan alike.
#[derive(Clone, Debug)]
pub struct Planner<'a> {
    pub(crate) index: Held<'a, TableIndex>,
    pub(crate) robot: Held<'a, MobileRobot>,
    pub(crate) opts: QueryOptions,
    pub(crate) tol: LookupTolerance,
    /// Height window (m) of the rings that generate candidates.
    pub(crate) height_tol: f64,
    /// The arm's reach bounds: a target outside them is not handed to RMRC.
    #[cfg(feature = "kinematics")]
    pub(crate) reach: Option<graspmap_kinematics::ReachBounds>,
}

impl<'a> Planner<'a> {
    /// A planner for `robot` on `index`.
    ///
    /// # Errors
    ///
    /// [`ErrorKind::TableMismatch`](crate::ErrorKind::TableMismatch) when the table names another
    /// robot or (with the `kinematics` feature) its joints do not match the arm model or it was
    /// built from another URDF or `robot.toml` than the robot directory's (a stale table);
    /// [`ErrorKind::InvalidOption`](crate::ErrorKind::InvalidOption) for a negative or non-finite
    /// margin or support tolerance, a non-finite weight, a look-up tolerance that is not positive
    /// and finite, a negative or non-finite height tolerance, a zero `top_k`, `beam` or
    /// `seeds_per_candidate`, a non-positive grid resolution or yaw step, or refinement asked for
    /// without the `kinematics` feature.
    pub fn new(
        index: &'a TableIndex,
        robot: &'a MobileRobot,
        opts: QueryOptions,
    ) -> Result<Planner<'a>, Error> {
        Planner::build(Held::Borrowed(index), Held::Borrowed(robot), opts)
    }

    /// A planner for `robot` on `index` that shares them rather than borrowing: it keeps them
    /// alive for as long as it (or a clone of it) lives, and it can be stored anywhere a
    /// `'static` value can. The checks, the errors and the plans are those of [`Planner::new`].
    ///
    /// ```
    /// use std::sync::Arc;
    /// use graspmap_query::{MobileRobot, Planner, QueryOptions, Scene, Symmetry, TableIndex};
    /// # let repo = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    /// let robot = Arc::new(MobileRobot::from_dir(repo.join("robots/mobile-ur5"))?);
    /// let dir = graspmap_query::find_table(repo.join("tables/reference/mobile-ur5"))?;
    /// let index = Arc::new(TableIndex::load(&dir, Symmetry::detect(&robot.kinematics.arm))?);
    /// let opts = QueryOptions { refine: false, whole_body: false, ..QueryOptions::default() };
    /// let planner: Planner<'static> = Planner::shared(index.clone(), robot.clone(), opts.clone())?;
    /// let scene = Scene::from_file(repo.join("docs/examples/two-tables.toml"))?;
    /// // A shared planner moves to another thread and plans as a borrowing one does.
    /// let there = std::thread::spawn(move || planner.plan(&scene)).join().unwrap();
    /// let here = Planner::new(&index, &robot, opts)?
    ///     .plan(&Scene::from_file(repo.join("docs/examples/two-tables.toml"))?);
    /// assert_eq!(there.mode, graspmap_query::Mode::Single);
    /// assert_eq!(there.pick.unwrap().base, here.pick.unwrap().base);
    /// # Ok::<(), graspmap_query::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As [`Planner::new`].
    pub fn shared(
        index: Arc<TableIndex>,
        robot: Arc<MobileRobot>,
        opts: QueryOptions,
    ) -> Result<Planner<'static>, Error> {
        Planner::build(Held::Shared(index), Held::Shared(robot), opts)
    }

    fn build(
        index: Held<'a, TableIndex>,
        robot: Held<'a, MobileRobot>,
        opts: QueryOptions,
    ) -> Result<Planner<'a>, Error> {
        let table = index.dir().to_path_buf();
        if index.meta().robot != robot.name {
            return Err(PlanError::WrongRobot {
                table,
                table_robot: index.meta().robot.clone(),
                robot: robot.name.clone(),
            }
            .into());
        }
        #[cfg(feature = "kinematics")]
        if robot.kinematics.arm.dof() != index.dof() {
            return Err(PlanError::WrongDof {
                table,
                table_dof: index.dof(),
                model_dof: robot.kinematics.arm.dof(),
            }
            .into());
        }
        #[cfg(feature = "kinematics")]
        for (file, table_sha256, text) in [
            (
                "URDF",
                &index.meta().urdf_sha256,
                &robot.kinematics.urdf_text,
            ),
            (
                "robot.toml",
                &index.meta().robot_toml_sha256,
                &robot.kinematics.toml_text,
            ),
        ] {
            let robot_sha256 = graspmap_table::sha256_hex(text.as_bytes());
            if *table_sha256 != robot_sha256 {
                return Err(PlanError::Stale {
                    table: index.dir().to_path_buf(),
                    file,
                    table_sha256: table_sha256.clone(),
                    robot_sha256,
                }
                .into());
            }
        }
        #[cfg(feature = "kinematics")]
        if index.meta().robot_files != robot.kinematics.files {
            let (table_files, robot_files) = (&index.meta().robot_files, &robot.kinematics.files);
            let differs = table_files
                .iter()
                .find(|f| !robot_files.contains(f))
                .or_else(|| robot_files.iter().find(|f| !table_files.contains(f)))
                .expect("two different lists differ in an entry");
            return Err(PlanError::StaleFiles {
                table: index.dir().to_path_buf(),
                path: differs.path.clone(),
            }
            .into());
        }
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
        if opts.whole_body && opts.refine && !cfg!(feature = "kinematics") {
            return Err(bad("whole_body", "needs the `kinematics` feature"));
        }
        if opts.refine && !cfg!(feature = "kinematics") {
            return Err(bad("refine", "needs the `kinematics` feature"));
        }
        let tol = opts.tolerance.unwrap_or_else(|| index.default_tolerance());
        let g = &index.meta().sampling.grid;
        let height_tol = opts
            .height_tolerance
            .unwrap_or(0.5 * g.r_step + 0.5 * g.r_max * g.tilt_step_deg.to_radians().sin());
        #[cfg(feature = "kinematics")]
        let reach = graspmap_kinematics::ReachBounds::new(&robot.kinematics.arm);
        Ok(Planner {
            index,
            robot,
            opts,
            tol,
            height_tol,
            #[cfg(feature = "kinematics")]
            reach,
        })
    }

    /// The table index the planner answers from.
    pub fn index(&self) -> &TableIndex {
        &self.index
    }

    /// The robot the planner places.
    pub fn robot(&self) -> &MobileRobot {
        &self.robot
    }

    /// The options in use.
    pub fn options(&self) -> &QueryOptions {
        &self.opts
    }

    /// The look-up tolerances in use.
    pub fn tolerance(&self) -> LookupTolerance {
        self.tol
    }

    /// The arm base frame in the world for base pose `base`.
    pub fn arm_base_in_world(&self, base: &BasePose) -> Isometry3<f64> {
        base.isometry() * self.robot.mount
    }

    /// Looks up, for base pose `base`, the hand pose `hand_in_world`: the check a planner (or a
    /// test) runs to re-verify a returned pose against the table.
    pub fn lookup(&self, base: &BasePose, hand_in_world: &Isometry3<f64>) -> Lookup {
        let hand = self.arm_base_in_world(base).inverse() * hand_in_world;
        self.index.lookup(&hand, &self.tol)
    }

    /// Whether the footprint at `base`, grown by the footprint margin (the scene's, or the
    /// option), keeps clear of every obstacle that reaches into the base's height band.
    pub fn footprint_free(&self, scene: &Scene, base: &BasePose) -> bool {
        let margin = crate::task::Safety::of(&self.opts, scene).footprint;
        let poly = self.robot.footprint_at(base, margin);
        scene
            .obstacles
            .iter()
            .filter(|o| o.shape.z_range().0 < self.robot.base_height)
            .all(|o| o.shape.plan_distance(&poly) > 0.0)
    }

    /// Drive length (m) from `from` to `to` in `scene` on the occupancy grid the search uses
    /// (see [`crate::path`]); `None` when the base cannot drive there. Builds the grid: a check
    /// for re-verifying a returned pose, not for a loop.
    pub fn drive_length(&self, scene: &Scene, from: &BasePose, to: &BasePose) -> Option<f64> {
        let task = Task::new(self, scene);
        let mut drive = crate::drive::Drive::default();
        let a = drive.connect(self, &task, from)?;
        let b = drive.connect(self, &task, to)?;
        Some(drive.between(self, &task, a, b)).filter(|d| d.is_finite())
    }

    /// Plans the scene: pick only when the object has no place pose, else pick and place.
    pub fn plan(&self, scene: &Scene) -> Plan {
        let t0 = Instant::now();
        let task = Task::new(self, scene);
        let mut plan = modes::plan(self, &task);
        plan.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
        plan
    }

    /// The ranking score of `base` with β width `beta` (rad), distance from `from`.
    pub(crate) fn score(&self, from: &BasePose, base: &BasePose, beta: f64) -> f64 {
        self.opts.weights.distance * from.distance(base) - self.opts.weights.beta * beta
    }

    /// The height (m) of a world hand pose in the arm base frame.
    pub(crate) fn hand_height(&self, hand: &Isometry3<f64>) -> f64 {
        hand.translation.z - self.robot.arm_base_height()
    }
}
