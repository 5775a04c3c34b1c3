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
//!    `w_d · distance from the start − w_β · β width`, lazily: in the paper scheme a candidate
//!    is answered by one bit test, the candidates of one ring (at one node pan, without symmetry)
//!    and grasp wait as a group under a lower bound of their scores until that bound comes up, and a candidate's full look-up (for a common pose, the other phase's too) runs only when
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

use crate::context::Context;
use crate::error::{Error, PlanError};
use crate::geometry::BasePose;
use crate::index::{Lookup, LookupTolerance, TableIndex};
use crate::modes;
use crate::plan::Plan;
use crate::robot::MobileRobot;
use crate::scene::Scene;
use crate::task::Task;

pub use crate::options::{
    BaseTolerance, MAX_MARGIN, MAX_TOLERANCE_XY, MAX_TOLERANCE_YAW_DEG, QueryOptions, Weights,
};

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
    /// The lifts (m) the query may choose ([`Context::lifts`]).
    pub(crate) lifts: (f64, f64),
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
    /// let index = Arc::new(TableIndex::load(&dir, robot.symmetry())?);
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
        opts.validate()?;
        let tol = opts.tolerance.unwrap_or_else(|| index.default_tolerance());
        let g = &index.meta().sampling.grid;
        let height_tol = opts
            .height_tolerance
            .unwrap_or(0.5 * g.r_step + 0.5 * g.r_max * g.tilt_step_deg.to_radians().sin());
        let lifts = match (&robot.torso, opts.torso) {
            (None, None) => (0.0, 0.0),
            (Some(t), None) => (0.0, t.travel),
            (Some(t), Some(v)) => {
                let (lo, hi) = (t.lowest.min(t.highest), t.lowest.max(t.highest));
                if !(lo..=hi).contains(&v) {
                    return Err(PlanError::Option {
                        option: "torso",
                        problem: format!(
                            "{v} m is outside the limits [{lo}, {hi}] m of `{}`",
                            t.joint
                        ),
                    }
                    .into());
                }
                let lift = t.lift(v).clamp(0.0, t.travel);
                (lift, lift)
            }
            (None, Some(_)) => {
                return Err(PlanError::Option {
                    option: "torso",
                    problem: format!("robot `{}` has no torso lift to hold", robot.name),
                }
                .into());
            }
        };
        #[cfg(feature = "kinematics")]
        let reach = graspmap_kinematics::ReachBounds::new(&robot.kinematics.arm);
        Ok(Planner {
            index,
            robot,
            opts,
            tol,
            height_tol,
            lifts,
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

    /// The stages' read-only view of this planner for one query.
    pub(crate) fn context(&self) -> Context<'_> {
        Context {
            index: &self.index,
            robot: &self.robot,
            opts: &self.opts,
            tol: self.tol,
            height_tol: self.height_tol,
            lifts: self.lifts,
            #[cfg(feature = "kinematics")]
            reach: self.reach.as_ref(),
        }
    }

    /// The arm base frame in the world for base pose `base`, the arm base lifted `lift` (m) above
    /// its lowest by the torso ([`MobileRobot::torso`]; a placement's
    /// [`lift`](crate::Placement::lift), 0 without a torso).
    pub fn arm_base_in_world(&self, base: &BasePose, lift: f64) -> Isometry3<f64> {
        self.context().arm_base_in_world(base, lift)
    }

    /// Looks up, for base pose `base` and lift `lift` (m), the hand pose `hand_in_world`: the
    /// check a planner (or a test) runs to re-verify a returned pose against the table.
    pub fn lookup(&self, base: &BasePose, lift: f64, hand_in_world: &Isometry3<f64>) -> Lookup {
        self.context().lookup(base, lift, hand_in_world)
    }

    /// The lifts (m) of the arm base above its lowest that the planner chooses from,
    /// `(low, high)`: the torso's travel, one value when [`QueryOptions::torso`] holds it, `(0, 0)`
    /// without a torso.
    pub fn lifts(&self) -> (f64, f64) {
        self.lifts
    }

    /// Whether the footprint at `base`, grown by the footprint margin (the scene's, or the
    /// option), keeps clear of every obstacle that reaches into the base's height band: the rule
    /// the drive check applies along a drive (the object at the pick is an obstacle of a pick
    /// pose's footprint, not of the drive). Works out the scene's task first: a check for
    /// re-verifying a returned pose, not for a loop.
    pub fn footprint_free(&self, scene: &Scene, base: &BasePose) -> bool {
        let cx = self.context();
        let task = Task::new(&cx, scene);
        task.footprint_clear(&cx, base, task.safety.footprint, false)
    }

    /// Drive length (m) from `from` to `to` in `scene` on the occupancy grid the search uses
    /// (`docs/scene-format.md`, the drive check); `None` when the base cannot drive there. Builds
    /// the grid: a check for re-verifying a returned pose, not for a loop.
    pub fn drive_length(&self, scene: &Scene, from: &BasePose, to: &BasePose) -> Option<f64> {
        let cx = self.context();
        let task = Task::new(&cx, scene);
        Some(crate::drive::Drive::default().length(&cx, &task, from, to)).filter(|d| d.is_finite())
    }

    /// Plans the scene: pick only when the object has no place pose, else pick and place.
    pub fn plan(&self, scene: &Scene) -> Plan {
        let t0 = Instant::now();
        let cx = self.context();
        let task = Task::new(&cx, scene);
        let mut plan = modes::plan(&cx, &task);
        plan.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
        plan
    }
}

/// Plans `scene` with each of `planners` — one per arm of a robot, each on its arm's table
/// ([`MobileRobot::all_arms`]) — and returns the best of their plans, whose [`Plan::arm`] names
/// the arm: one common pose (or a pick-only answer) before two poses before none, then the lower
/// [`Plan::total`]; of equals the first planner's. Every pose of a plan is its arm's: the object
/// stays in the hand that picked it. With no plan found, the first planner's (its reason).
///
/// # Panics
///
/// With no planner.
pub fn plan_with_arms(planners: &[Planner<'_>], scene: &Scene) -> Plan {
    let rank = |p: &Plan| match p.mode {
        crate::Mode::Single => 0,
        crate::Mode::Two => 1,
        crate::Mode::None => 2,
    };
    let t0 = Instant::now();
    let mut best: Option<Plan> = None;
    for planner in planners {
        let plan = planner.plan(scene);
        let better = best.as_ref().is_none_or(|b| {
            (rank(&plan), plan.total.unwrap_or(f64::INFINITY))
                < (rank(b), b.total.unwrap_or(f64::INFINITY))
        });
        if better {
            best = Some(plan);
        }
    }
    let mut plan = best.expect("at least one planner");
    plan.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
    plan
}
