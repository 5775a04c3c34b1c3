//! The base-pose search (the paper's section 4, made exact).
//!
//! For each concrete grasp the hand pose in the world is fixed. A base pose puts the arm base at
//! the mount height, so the hand's height in the arm base frame is fixed too: only the rings of
//! nodes near that height can serve it. Each such ring of horizontal radius ρ gives arm base
//! positions on the circle of radius ρ about the hand, one per *approach direction* φ (the world
//! direction from the arm base to the hand). In the paper scheme, a hand orientation whose x axis
//! is horizontal, `R = Rz(γ) · Rx(β)`, has `α = γ − φ` in the node frame, so the approach
//! directions `φ = γ − α_i` hit the table's α samples exactly; the uniform scheme samples φ in
//! fixed steps. The arm base yaw makes the arm face the hand (the node's pan is 0) when the table
//! is rotationally symmetric, and runs over the node pans otherwise. Every candidate is then
//! looked up in the table from its own hand pose in the arm base frame ([`TableIndex::lookup`]),
//! which is also how a returned pose can be re-verified independently.
//!
//! Candidates are ranked by `w_d · distance from the start − w_β · β width`, and only then
//! checked, best first and lazily: the footprint against the obstacles, drivability from the start
//! on the occupancy grid, and, with refinement, RMRC from the table's `q` to the exact hand pose
//! and the arm at that solution against the obstacles. The gripper is checked once per grasp (its
//! pose does not depend on the base).
//!
//! The ranking never builds the whole candidate list when it need not: with a rotationally
//! symmetric table in the paper scheme a candidate is answered by one bit test, the candidates of
//! one ring and grasp are kept as a group under a lower bound of their scores until that bound
//! comes up, and a candidate's full look-up (for a common pose, the other phase's too) runs only
//! when its bound does (`Ranker`). The order returned is the exact score order.

use std::cell::OnceCell;
use std::collections::{BinaryHeap, HashMap};
use std::time::Instant;

use nalgebra::{Isometry3, Vector2};

use crate::geometry::{BasePose, Obb, wrap_angle};
use crate::index::{Lookup, LookupTolerance, Ring, TableIndex};
use crate::path::DriveGrid;
use crate::plan::{Alternative, Mode, Phase, Placement, Plan, Reason, Score, Stats};
use crate::robot::MobileRobot;
use crate::scene::{GraspInstance, ObstacleShape, Scene};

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

/// Options of a query. `Default` gives the documented defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct QueryOptions {
    /// Ranking weights.
    pub weights: Weights,
    /// Clearance (m) kept between the footprint and every obstacle. Default 0.05.
    pub footprint_margin: f64,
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
    /// Cell size (m) of the occupancy grid. Default 0.05.
    pub grid_resolution: f64,
    /// Approach-direction step (rad) in the uniform scheme. Default 10°.
    pub uniform_yaw_step: f64,
    /// Valid pick poses to pair with place poses in the two-pose search. Default 6.
    pub beam: usize,
    /// Refinements (targets solved by RMRC, see [`Stats::refinements`]) to run at most per phase
    /// before giving up. Default 400.
    pub max_checks: usize,
    /// Distinct table seeds (inverse-kinematics branches) tried per candidate. Default 4.
    pub seeds_per_candidate: usize,
}

impl Default for QueryOptions {
    fn default() -> Self {
        QueryOptions {
            weights: Weights::default(),
            footprint_margin: 0.05,
            support_tolerance: 0.01,
            tolerance: None,
            height_tolerance: None,
            top_k: 1,
            refine: cfg!(feature = "kinematics"),
            grid_resolution: 0.05,
            uniform_yaw_step: 10f64.to_radians(),
            beam: 6,
            max_checks: 400,
            seeds_per_candidate: 4,
        }
    }
}

/// A planner error: the table and the robot do not belong together, or the options are invalid.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The table was made for another robot.
    #[error("table {table} was generated for robot {table_robot:?}, not {robot:?}")]
    WrongRobot {
        /// The table directory.
        table: String,
        /// `graspmap.robot` of the table.
        table_robot: String,
        /// The robot's name.
        robot: String,
    },
    /// The table's joints do not match the arm model.
    #[error("table {table} has {table_dof} joints, the arm model {model_dof}")]
    WrongDof {
        /// The table directory.
        table: String,
        /// Joints in the table.
        table_dof: usize,
        /// Joints of the model.
        model_dof: usize,
    },
    /// An option out of range.
    #[error("option {option}: {problem}")]
    Option {
        /// The option.
        option: &'static str,
        /// What is wrong.
        problem: String,
    },
}

/// Selects base poses against one table for one robot. Cheap to create; immutable; one planner
/// serves any number of scenes.
#[derive(Clone, Debug)]
pub struct Planner<'a> {
    index: &'a TableIndex,
    robot: &'a MobileRobot,
    opts: QueryOptions,
    tol: LookupTolerance,
    height_tol: f64,
}

#[derive(Clone, Copy, Debug)]
struct Cand {
    k: usize,
    base: BasePose,
    looks: [Option<Lookup>; 2],
    beta: f64,
    score: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Reject {
    Footprint,
    #[cfg_attr(not(feature = "kinematics"), allow(dead_code))]
    Arm,
    Refine,
    Unreachable,
}

#[derive(Clone, Debug, Default)]
struct Diag {
    rings: bool,
    feasible: usize,
    gripper_ok: usize,
    gripper_hit: Option<String>,
    footprint: usize,
    arm: usize,
    refine: usize,
    unreachable: usize,
}

impl Diag {
    fn count(&mut self, r: Reject) {
        match r {
            Reject::Footprint => self.footprint += 1,
            Reject::Arm => self.arm += 1,
            Reject::Refine => self.refine += 1,
            Reject::Unreachable => self.unreachable += 1,
        }
    }

    fn reason(&self, phase: Phase, height: f64) -> Reason {
        if !self.rings {
            Reason::OutOfReachAtHeight { phase, height }
        } else if self.gripper_ok == 0 {
            Reason::GripperCollides {
                phase,
                obstacle: self.gripper_hit.clone().unwrap_or_default(),
            }
        } else if self.feasible == 0 {
            Reason::NoFeasibleGrasp { phase }
        } else {
            Reason::EveryCandidateRejected {
                phase,
                footprint: self.footprint,
                arm: self.arm,
                refinement: self.refine,
                unreachable: self.unreachable,
            }
        }
    }
}

/// A checked pose of one phase: the refined joints, if any.
#[derive(Clone, Debug)]
struct Checked {
    q: Option<Vec<f64>>,
    residual: Option<(f64, f64)>,
}

/// Everything of one query that does not depend on the candidate.
struct Ctx<'s> {
    scene: &'s Scene,
    grasps: Vec<GraspInstance>,
    /// Hand poses in the world per phase (index 0 pick, 1 place) and grasp.
    hands: [Vec<Isometry3<f64>>; 2],
    gripper_ok: [Vec<bool>; 2],
    /// Obstacles that reach into the base's height band; the object at the pick.
    base_obstacles: Vec<ObstacleShape>,
    object_at_pick: Option<ObstacleShape>,
    grid: OnceCell<Option<DriveGrid>>,
    /// Where the start joins the grid.
    start: OnceCell<Option<(usize, f64)>>,
    stats: Stats,
    diag: [Diag; 2],
    /// Refinements run per phase (bounded by `max_checks`).
    refines: [usize; 2],
    /// RMRC solutions by target in the arm base frame (see [`Planner::refine`]).
    #[cfg(feature = "kinematics")]
    solutions: std::cell::RefCell<HashMap<[i64; 7], std::rc::Rc<Solutions>>>,
}

/// The seeds' reached solutions of one target, in seed order: `(q, position residual, rotation
/// residual)`.
#[cfg(feature = "kinematics")]
type Solutions = Vec<(Vec<f64>, f64, f64)>;

fn phase_index(p: Phase) -> usize {
    match p {
        Phase::Pick => 0,
        Phase::Place => 1,
    }
}

impl<'a> Planner<'a> {
    /// A planner for `robot` on `index`.
    ///
    /// # Errors
    ///
    /// [`PlanError::WrongRobot`] when the table names another robot, [`PlanError::WrongDof`]
    /// when its joints do not match the arm model (with the `kinematics` feature),
    /// [`PlanError::Option`] for a negative margin, a zero `top_k` or a non-positive grid
    /// resolution, or refinement asked for without the `kinematics` feature.
    pub fn new(
        index: &'a TableIndex,
        robot: &'a MobileRobot,
        opts: QueryOptions,
    ) -> Result<Planner<'a>, PlanError> {
        let table = index.dir().display().to_string();
        if index.meta().robot != robot.name {
            return Err(PlanError::WrongRobot {
                table,
                table_robot: index.meta().robot.clone(),
                robot: robot.name.clone(),
            });
        }
        #[cfg(feature = "kinematics")]
        if robot.kinematics.arm.dof() != index.dof() {
            return Err(PlanError::WrongDof {
                table,
                table_dof: index.dof(),
                model_dof: robot.kinematics.arm.dof(),
            });
        }
        let bad = |option, problem: &str| PlanError::Option {
            option,
            problem: problem.to_string(),
        };
        if !(opts.footprint_margin >= 0.0 && opts.footprint_margin.is_finite()) {
            return Err(bad("footprint_margin", "must be a finite number ≥ 0"));
        }
        if !(opts.support_tolerance >= 0.0 && opts.support_tolerance.is_finite()) {
            return Err(bad("support_tolerance", "must be a finite number ≥ 0"));
        }
        if opts.top_k == 0 {
            return Err(bad("top_k", "must be at least 1"));
        }
        if !(opts.grid_resolution > 0.0 && opts.grid_resolution.is_finite()) {
            return Err(bad("grid_resolution", "must be positive"));
        }
        if opts.uniform_yaw_step.is_nan() || opts.uniform_yaw_step <= 0.0 {
            return Err(bad("uniform_yaw_step", "must be positive"));
        }
        if opts.refine && !cfg!(feature = "kinematics") {
            return Err(bad("refine", "needs the `kinematics` feature"));
        }
        let tol = opts.tolerance.unwrap_or_else(|| index.default_tolerance());
        let g = &index.meta().sampling.grid;
        let height_tol = opts
            .height_tolerance
            .unwrap_or(0.5 * g.r_step + 0.5 * g.r_max * g.tilt_step_deg.to_radians().sin());
        Ok(Planner {
            index,
            robot,
            opts,
            tol,
            height_tol,
        })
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

    /// Whether the footprint at `base`, grown by the margin, keeps clear of every obstacle that
    /// reaches into the base's height band.
    pub fn footprint_free(&self, scene: &Scene, base: &BasePose) -> bool {
        let poly = self.robot.footprint_at(base, self.opts.footprint_margin);
        scene
            .obstacles
            .iter()
            .filter(|o| o.shape.z_range().0 < self.robot.base_height)
            .all(|o| o.shape.plan_distance(&poly) > 0.0)
    }

    /// Plans the scene: pick only when the object has no place pose, else pick and place.
    pub fn plan(&self, scene: &Scene) -> Plan {
        let t0 = Instant::now();
        let mut ctx = self.context(scene);
        let mut plan = match scene.object.place {
            None => self.pick_only(&mut ctx),
            Some(_) => self.pick_and_place(&mut ctx),
        };
        plan.stats = ctx.stats;
        plan.elapsed_ms = t0.elapsed().as_secs_f64() * 1e3;
        plan
    }

    fn context<'s>(&self, scene: &'s Scene) -> Ctx<'s> {
        let grasps = scene.grasps.instances();
        let pick: Vec<_> = grasps.iter().map(|g| scene.object.pick * g.pose).collect();
        let place: Vec<_> = match scene.object.place {
            Some(p) => grasps.iter().map(|g| p * g.pose).collect(),
            None => Vec::new(),
        };
        let mut diag = [Diag::default(), Diag::default()];
        let mut gripper_ok = [Vec::new(), Vec::new()];
        for (phase, hands) in [&pick, &place].into_iter().enumerate() {
            let object_pose = if phase == 0 {
                Some(scene.object.pick)
            } else {
                scene.object.place
            };
            let Some(object_pose) = object_pose else {
                continue;
            };
            let support = scene.support_of(&object_pose, self.opts.support_tolerance);
            for hand in hands {
                let hit = self.gripper_hit(scene, hand, support);
                if hit.is_none() {
                    diag[phase].gripper_ok += 1;
                } else if diag[phase].gripper_hit.is_none() {
                    diag[phase].gripper_hit = hit.clone();
                }
                gripper_ok[phase].push(hit.is_none());
            }
        }
        let base_obstacles = scene
            .obstacles
            .iter()
            .map(|o| o.shape)
            .filter(|s| s.z_range().0 < self.robot.base_height)
            .collect();
        let t = scene.object.pick.translation.vector;
        let s = scene.object.size;
        let object_at_pick = (t.z - 0.5 * s[2].max(s[0]).max(s[1]) < self.robot.base_height)
            .then_some(ObstacleShape::Cylinder {
                center: [t.x, t.y, t.z],
                radius: 0.5 * s[0].hypot(s[1]),
                height: s[2],
            });
        Ctx {
            scene,
            stats: Stats {
                grasps: grasps.len(),
                ..Stats::default()
            },
            grasps,
            hands: [pick, place],
            gripper_ok,
            base_obstacles,
            object_at_pick,
            grid: OnceCell::new(),
            start: OnceCell::new(),
            diag,
            refines: [0, 0],
            #[cfg(feature = "kinematics")]
            solutions: Default::default(),
        }
    }

    /// The first obstacle the gripper hits at `hand` (world), ignoring the object and letting the
    /// gripper touch the support by the support tolerance.
    fn gripper_hit(
        &self,
        scene: &Scene,
        hand: &Isometry3<f64>,
        support: Option<usize>,
    ) -> Option<String> {
        let allow = self.opts.support_tolerance;
        for b in &self.robot.gripper {
            let obb = Obb::placed(hand, &b.obb);
            let floor_allow = if support.is_none() { allow } else { 0.0 };
            if obb.lowest_z() < -floor_allow {
                return Some("floor".to_string());
            }
            for (i, o) in scene.obstacles.iter().enumerate() {
                if let Some(depth) = obb.penetration(&o.shape.bounding_box()) {
                    let allowed = if Some(i) == support { allow } else { 0.0 };
                    if depth > allowed {
                        return Some(o.name.clone());
                    }
                }
            }
        }
        None
    }

    /// Base poses that put the hand `hand` (world) on the rings near its height, at the
    /// approach directions of the table's α samples (see the module doc).
    fn generate(&self, hand: &Isometry3<f64>, out: &mut Vec<BasePose>) -> bool {
        out.clear();
        let z = hand.translation.z - self.robot.arm_base_height();
        let r = hand.rotation.to_rotation_matrix().into_inner();
        let gamma = if r[(0, 0)].hypot(r[(1, 0)]) > 1e-6 {
            r[(1, 0)].atan2(r[(0, 0)])
        } else {
            r[(1, 1)].atan2(r[(0, 1)]) - std::f64::consts::FRAC_PI_2
        };
        let phis: Vec<f64> = match self.index.alpha_step() {
            Some(da) => {
                let n = (std::f64::consts::TAU / da - 1e-9).ceil() as usize;
                (0..n).map(|i| gamma - i as f64 * da).collect()
            }
            None => {
                let n = (std::f64::consts::TAU / self.opts.uniform_yaw_step - 1e-9).ceil() as usize;
                (0..n)
                    .map(|i| i as f64 * self.opts.uniform_yaw_step)
                    .collect()
            }
        };
        let pans: Vec<f64> = match self.index.symmetry() {
            crate::Symmetry::FirstJointAboutZ { .. } => vec![0.0],
            crate::Symmetry::None => self.index.pans().collect(),
        };
        let mount_xy = Vector2::new(
            self.robot.mount.translation.x,
            self.robot.mount.translation.y,
        );
        let mount_yaw = self.robot.mount_yaw();
        let g = Vector2::new(hand.translation.x, hand.translation.y);
        let mut any = false;
        for ring in self.index.rings_near(z, self.height_tol) {
            any = true;
            for &phi in &phis {
                let a = g - Vector2::new(phi.cos(), phi.sin()) * ring.rho;
                for &theta in &pans {
                    let yaw = wrap_angle(phi - theta - mount_yaw);
                    let (s, c) = yaw.sin_cos();
                    let m = Vector2::new(
                        c * mount_xy.x - s * mount_xy.y,
                        s * mount_xy.x + c * mount_xy.y,
                    );
                    out.push(BasePose::new(a.x - m.x, a.y - m.y, yaw));
                }
            }
        }
        any
    }

    /// Whether any ring with a feasible orientation lies at the height of `hand` (world).
    fn rings_at(&self, hand: &Isometry3<f64>) -> bool {
        let z = hand.translation.z - self.robot.arm_base_height();
        self.index.rings_near(z, self.height_tol).next().is_some()
    }

    fn score(&self, start: &BasePose, base: &BasePose, beta: f64) -> f64 {
        self.opts.weights.distance * start.distance(base) - self.opts.weights.beta * beta
    }

    fn grid<'c>(&self, ctx: &'c Ctx<'_>) -> Option<&'c DriveGrid> {
        ctx.grid
            .get_or_init(|| {
                let scene = ctx.scene;
                let reach = self.index.rings().iter().map(|r| r.rho).fold(0.0, f64::max);
                let pad = reach
                    + self.robot.circumscribed_radius()
                    + self.robot.mount.translation.vector.xy().norm()
                    + 0.5;
                let mut lo = Vector2::new(scene.start.x, scene.start.y);
                let mut hi = lo;
                let mut grow = |p: Vector2<f64>, r: f64| {
                    lo = lo.inf(&(p - Vector2::repeat(r)));
                    hi = hi.sup(&(p + Vector2::repeat(r)));
                };
                grow(Vector2::new(scene.start.x, scene.start.y), pad);
                for pose in std::iter::once(scene.object.pick).chain(scene.object.place) {
                    grow(pose.translation.vector.xy(), pad);
                }
                for o in &scene.obstacles {
                    let b = o.shape.bounding_box();
                    let r = b.half.xy().norm();
                    grow(b.centre.xy(), r);
                }
                let mut res = self.opts.grid_resolution;
                while ((hi.x - lo.x) / res) * ((hi.y - lo.y) / res) > 250_000.0 {
                    res *= 1.5;
                }
                let inflate = self.robot.circumscribed_radius() + self.opts.footprint_margin;
                Some(DriveGrid::new(
                    lo,
                    hi,
                    res,
                    inflate,
                    ctx.base_obstacles.clone(),
                ))
            })
            .as_ref()
    }

    /// Where `pose` joins the grid (a free cell), and the length of the straight drive to it.
    fn connect(&self, ctx: &Ctx<'_>, pose: &BasePose) -> Option<(usize, f64)> {
        let grid = self.grid(ctx)?;
        grid.connect(pose, 2.0, |p| self.footprint_free(ctx.scene, p))
    }

    /// Drive length from the start to `base`; infinite when not drivable.
    fn drive_from_start(&self, ctx: &Ctx<'_>, base: &BasePose) -> f64 {
        let start = *ctx
            .start
            .get_or_init(|| self.connect(ctx, &ctx.scene.start));
        match (start, self.connect(ctx, base)) {
            (Some(from), Some(to)) => self.drive(ctx, from, to),
            _ => f64::INFINITY,
        }
    }

    /// Drive length between two joined poses (see [`Planner::connect`]).
    fn drive(&self, ctx: &Ctx<'_>, (from, len0): (usize, f64), (to, len1): (usize, f64)) -> f64 {
        match self.grid(ctx) {
            Some(grid) => len0 + grid.path_length(from, to) + len1,
            None => f64::INFINITY,
        }
    }

    /// Checks one phase of a candidate: footprint, then refinement and the arm.
    fn check_phase(&self, ctx: &mut Ctx<'_>, c: &Cand, phase: Phase) -> Result<Checked, Reject> {
        let p = phase_index(phase);
        let poly = self.robot.footprint_at(&c.base, self.opts.footprint_margin);
        let hits = ctx
            .base_obstacles
            .iter()
            .any(|s| s.plan_distance(&poly) <= 0.0)
            || (phase == Phase::Pick
                && ctx
                    .object_at_pick
                    .is_some_and(|s| s.plan_distance(&poly) <= 0.0));
        if hits {
            return Err(Reject::Footprint);
        }
        if !self.opts.refine {
            return Ok(Checked {
                q: None,
                residual: None,
            });
        }
        let (result, solved) = self.refine(ctx, c, phase, &ctx.hands[p][c.k]);
        if solved {
            ctx.stats.refinements += 1;
            ctx.refines[p] += 1;
        }
        result
    }

    /// RMRC from the table's seeds to the exact hand pose, then the arm at each reached solution
    /// against the obstacles; the first free one wins. The solutions depend only on the target in
    /// the arm base frame, which grasps turned about a vertical axis share across base poses, so
    /// they are kept per query by target; the second value says whether RMRC ran (a cache miss).
    #[cfg(feature = "kinematics")]
    fn refine(
        &self,
        ctx: &Ctx<'_>,
        c: &Cand,
        phase: Phase,
        hand: &Isometry3<f64>,
    ) -> (Result<Checked, Reject>, bool) {
        use graspmap_kinematics::{
            BoxObstacle, Pose, RmrcOptions, Stop, check_obstacles, forward_kinematics, rmrc,
        };
        let Some(look) = c.looks[phase_index(phase)] else {
            return (Err(Reject::Refine), false);
        };
        let arm_in_world = self.arm_base_in_world(&c.base);
        let world_to_arm = arm_in_world.inverse();
        let hand_in_arm = world_to_arm * hand;
        let model = &self.robot.kinematics.arm;
        let mut data = model.new_data();
        let key = target_key(&hand_in_arm);
        let cached = ctx.solutions.borrow().get(&key).cloned();
        let solved = cached.is_none();
        let solutions = cached.unwrap_or_else(|| {
            let target = Pose::new(
                hand_in_arm.rotation.to_rotation_matrix().into_inner(),
                hand_in_arm.translation.vector,
            );
            let mut tried: Vec<Vec<f64>> = Vec::new();
            let mut reached = Vec::new();
            for seed in self.index.seeds(&look) {
                // Seeds within 0.2 rad of one already tried lead to the same solution.
                let near = |t: &Vec<f64>| t.iter().zip(&seed).all(|(a, b)| (a - b).abs() < 0.2);
                if tried.iter().any(near) {
                    continue;
                }
                if tried.len() >= self.opts.seeds_per_candidate {
                    break;
                }
                let out = rmrc(model, &mut data, &seed, &target, &RmrcOptions::default());
                tried.push(seed);
                if out.stop == Stop::Reached {
                    reached.push((out.q.to_vec(), out.pos_err, out.rot_err));
                }
            }
            let solutions = std::rc::Rc::new(reached);
            ctx.solutions.borrow_mut().insert(key, solutions.clone());
            solutions
        });
        if solutions.is_empty() {
            return (Err(Reject::Refine), solved);
        }
        let to_arm = |b: Obb| {
            let placed = Obb::placed(&world_to_arm, &b);
            BoxObstacle {
                pose: Pose::new(placed.rot, placed.centre),
                half: placed.half,
                min_body: 1,
            }
        };
        // Body 0 is fixed to the base (the arm base link, and the URDF's mobile base body, which
        // hangs from it by a fixed joint): the footprint check covers it against the obstacles,
        // and RMRC's self-collision check covers the moving links against it.
        let obstacles: Vec<BoxObstacle> = ctx
            .scene
            .obstacles
            .iter()
            .map(|o| to_arm(o.shape.bounding_box()))
            .collect();
        for (q, pos_err, rot_err) in solutions.iter() {
            forward_kinematics(model, &mut data, q);
            if check_obstacles(model, &data, &obstacles, 0.0).is_none() {
                let checked = Checked {
                    q: Some(q.clone()),
                    residual: Some((*pos_err, *rot_err)),
                };
                return (Ok(checked), solved);
            }
        }
        (Err(Reject::Arm), solved)
    }

    #[cfg(not(feature = "kinematics"))]
    fn refine(
        &self,
        _ctx: &Ctx<'_>,
        _c: &Cand,
        _phase: Phase,
        _hand: &Isometry3<f64>,
    ) -> (Result<Checked, Reject>, bool) {
        (Err(Reject::Refine), false)
    }

    fn placement(
        &self,
        ctx: &Ctx<'_>,
        c: &Cand,
        phase: Phase,
        checked: Checked,
        distance: f64,
    ) -> Placement {
        let p = phase_index(phase);
        let hand_in_world = ctx.hands[p][c.k];
        let arm_base_in_world = self.arm_base_in_world(&c.base);
        let lookup = c.looks[p].expect("a checked phase has its look-up");
        let g = &ctx.grasps[c.k];
        let beta_width = lookup.beta_width(self.index.beta_step());
        Placement {
            phase,
            base: c.base,
            arm_base_in_world,
            hand_in_world,
            hand_in_arm_base: arm_base_in_world.inverse() * hand_in_world,
            grasp: (g.source, g.turn),
            lookup,
            beta_range: lookup.beta_run,
            score: Score {
                distance,
                beta_width,
                total: self.opts.weights.distance * distance - self.opts.weights.beta * beta_width,
            },
            q: checked.q,
            residual: checked.residual,
            path_length: None,
        }
    }

    fn count(&self, ctx: &mut Ctx<'_>, p: usize, r: Reject) {
        ctx.diag[p].count(r);
        match r {
            Reject::Footprint => ctx.stats.footprint_rejected += 1,
            Reject::Arm | Reject::Refine => ctx.stats.arm_rejected += 1,
            Reject::Unreachable => {}
        }
    }

    fn hand_height(&self, ctx: &Ctx<'_>, p: usize) -> f64 {
        ctx.hands[p]
            .first()
            .map_or(f64::NAN, |h| h.translation.z - self.robot.arm_base_height())
    }

    fn finish(
        &self,
        mut found: Vec<Alternative>,
        mode: Mode,
        why: Option<Reason>,
        none: impl FnOnce() -> Reason,
    ) -> Plan {
        if found.is_empty() {
            return Plan {
                mode: Mode::None,
                reason: Some(none()),
                pick: None,
                place: None,
                alternatives: Vec::new(),
                elapsed_ms: 0.0,
                stats: Stats::default(),
            };
        }
        found.sort_by(|a, b| a.total.total_cmp(&b.total));
        let best = found.remove(0);
        found.truncate(self.opts.top_k - 1);
        Plan {
            mode,
            reason: why,
            pick: Some(best.pick),
            place: best.place,
            alternatives: found,
            elapsed_ms: 0.0,
            stats: Stats::default(),
        }
    }

    /// R_max of a phase: the largest ring radius near the hand height (m).
    fn r_max(&self, ctx: &Ctx<'_>, p: usize) -> f64 {
        let z = self.hand_height(ctx, p);
        self.index
            .rings_near(z, self.height_tol)
            .map(|r| r.rho)
            .fold(0.0, f64::max)
    }

    fn pick_and_place(&self, ctx: &mut Ctx<'_>) -> Plan {
        let pick_xy = ctx.scene.object.pick.translation.vector.xy();
        let place_xy = ctx
            .scene
            .object
            .place
            .expect("pick and place has a place")
            .translation
            .vector
            .xy();
        let distance = (pick_xy - place_xy).norm();
        let limit = self.r_max(ctx, 0) + self.r_max(ctx, 1);
        let mut why = None;
        if distance <= limit {
            let found = self.common(ctx);
            if !found.is_empty() {
                return self.finish(found, Mode::Single, None, || Reason::NoCommonGrasp);
            }
            why = Some(Reason::NoCommonGrasp);
        } else {
            why.get_or_insert(Reason::TooFarForOnePose { distance, limit });
        }
        let found = self.two(ctx);
        let mut plan = self.finish(found.pairs, Mode::Two, why, || match found.failure {
            Some(r) => r,
            None => Reason::NoPath,
        });
        if plan.mode == Mode::Two {
            // The place pose's drive starts at the pick pose.
            if let Some(p) = plan.place.as_mut() {
                p.path_length = Some(p.score.distance);
            }
        }
        plan
    }

    /// Table-feasible base poses of phase `p` for grasp `k`, keyed by `key`, into `out`.
    ///
    /// With a rotationally symmetric table in the paper scheme (the fast path) the hand lands
    /// exactly on a ring and an α sample, so one bit test and the precomputed β run answer each
    /// candidate, and the full look-up runs again only for the candidates the ranking reaches.
    /// There, with `key.from` set, a ring becomes one [`Group`] keyed by a lower bound of its
    /// candidates' keys (the base centres lie on a circle about the hand; the β term is bounded by
    /// the ring's widest run at that β) and is expanded into items only when the bound comes up.
    /// Otherwise each generated base pose is looked up here.
    fn gather(&self, ctx: &mut Ctx<'_>, p: usize, k: usize, key: KeySpec, out: &mut Gathered) {
        let hand = ctx.hands[p][k];
        let z = hand.translation.z - self.robot.arm_base_height();
        let r = hand.rotation.to_rotation_matrix().into_inner();
        let Some(sampler) = self.index.ring_sampler(&r) else {
            let mut bases = Vec::new();
            ctx.diag[p].rings |= self.generate(&hand, &mut bases);
            for base in &bases {
                ctx.stats.candidates += 1;
                let look = self.lookup(base, &hand);
                if look.feasible {
                    ctx.stats.feasible += 1;
                    ctx.diag[p].feasible += 1;
                    let beta = look.beta_width(self.index.beta_step());
                    out.items.push(Item {
                        key: key.of(&self.opts.weights, base, beta),
                        base: *base,
                        k,
                    });
                }
            }
            return;
        };
        let mut rings = self.index.rings_near(z, self.height_tol).peekable();
        ctx.diag[p].rings |= rings.peek().is_some();
        if sampler.rotation_error > self.tol.rotation {
            return;
        }
        let da = self
            .index
            .alpha_step()
            .expect("the fast path is the paper scheme");
        let mount = self.robot.mount.translation.vector.xy();
        let mount_yaw = self.robot.mount_yaw();
        let (sm, cm) = mount_yaw.sin_cos();
        // The mount offset in the frame of the approach direction: the base centre is
        // g − Rz(φ) · (ρ e_x + offset).
        let offset = Vector2::new(cm * mount.x + sm * mount.y, -sm * mount.x + cm * mount.y);
        // Per approach direction φ_i = γ − α_i, once for all rings: its unit vector, the base yaw
        // (φ minus the mount's yaw: the arm faces the hand) and the mount offset turned by it.
        let dirs: Vec<Dir> = (0..self.index.alpha_count())
            .map(|i| {
                let phi = sampler.gamma - f64::from(i) * da;
                let (sp, cp) = phi.sin_cos();
                let (sy, cy) = (sp * cm - cp * sm, cp * cm + sp * sm);
                Dir {
                    cos: cp,
                    sin: sp,
                    yaw: wrap_angle(phi - mount_yaw),
                    mount: Vector2::new(cy * mount.x - sy * mount.y, sy * mount.x + cy * mount.y),
                }
            })
            .collect();
        let g = hand.translation.vector.xy();
        let fan = out.fans.len();
        let mut grouped = false;
        for ring in rings {
            let Some(pos_err) = self.index.on_ring(ring, z) else {
                continue;
            };
            let beta_max = self.index.ring_beta_max(ring, sampler.i_beta);
            if pos_err > self.tol.position || beta_max == 0.0 {
                ctx.stats.candidates += dirs.len();
                continue;
            }
            match key.from {
                Some(from) => {
                    let radius = (Vector2::new(ring.rho, 0.0) + offset).norm();
                    let d = ((from.x - g.x).powi(2) + (from.y - g.y).powi(2)).sqrt();
                    let w = &self.opts.weights;
                    out.groups.push(Group {
                        key: w.distance * (d - radius).abs()
                            - w.beta * (key.beta_scale * beta_max + key.beta_offset),
                        fan,
                        ring: *ring,
                        p,
                        k,
                        spec: key,
                    });
                    grouped = true;
                }
                None => self.expand_ring(
                    ctx,
                    &dirs,
                    g,
                    ring,
                    sampler.i_beta,
                    p,
                    k,
                    key,
                    &mut out.items,
                ),
            }
        }
        if grouped {
            out.fans.push(Fan {
                i_beta: sampler.i_beta,
                g,
                dirs,
            });
        }
    }

    /// The items of one ring of a fan (see [`Planner::gather`]).
    fn expand_ring(
        &self,
        ctx: &mut Ctx<'_>,
        dirs: &[Dir],
        g: Vector2<f64>,
        ring: &Ring,
        i_beta: u32,
        p: usize,
        k: usize,
        key: KeySpec,
        out: &mut Vec<Item>,
    ) {
        let w = &self.opts.weights;
        for (i_a, dir) in dirs.iter().enumerate() {
            ctx.stats.candidates += 1;
            let Some(beta) = self.index.ring_sample(ring, i_a as u32, i_beta) else {
                continue;
            };
            ctx.stats.feasible += 1;
            ctx.diag[p].feasible += 1;
            // The arm base stands at g − ρ (cos φ, sin φ).
            let base = BasePose::new(
                g.x - ring.rho * dir.cos - dir.mount.x,
                g.y - ring.rho * dir.sin - dir.mount.y,
                dir.yaw,
            );
            out.push(Item {
                key: key.of(w, &base, beta),
                base,
                k,
            });
        }
    }

    /// The next candidate of `ranker` in exact score order (see [`Ranker::next`]).
    fn next(
        &self,
        ctx: &mut Ctx<'_>,
        ranker: &mut Ranker,
        phases: &[usize],
        from: &BasePose,
    ) -> Option<(usize, Cand)> {
        loop {
            match ranker.step() {
                Step::Done => return None,
                Step::Ready(i, c) => return Some((i, c)),
                Step::Item(i) => {
                    let item = ranker.items[i];
                    if let Some(c) = self.exact(ctx, &item, phases, from) {
                        ranker.ready(i, c);
                    }
                }
                Step::Group(group) => {
                    let fan = &ranker.fans[group.fan];
                    let mut items = Vec::new();
                    self.expand_ring(
                        ctx,
                        &fan.dirs,
                        fan.g,
                        &group.ring,
                        fan.i_beta,
                        group.p,
                        group.k,
                        group.spec,
                        &mut items,
                    );
                    ranker.push_items(items);
                }
            }
        }
    }

    /// The exact candidate of an item for the phases in `phases`: their full look-ups (all
    /// feasible) and the score `w_d · distance − w_β · mean β width`, distance from `from`.
    fn exact(&self, ctx: &Ctx<'_>, item: &Item, phases: &[usize], from: &BasePose) -> Option<Cand> {
        let mut looks = [None, None];
        let mut beta = 0.0;
        for &p in phases {
            let look = self.lookup(&item.base, &ctx.hands[p][item.k]);
            if !look.feasible {
                return None;
            }
            beta += look.beta_width(self.index.beta_step());
            looks[p] = Some(look);
        }
        beta /= phases.len() as f64;
        Some(Cand {
            k: item.k,
            base: item.base,
            looks,
            beta,
            score: self.score(from, &item.base, beta),
        })
    }

    /// Footprint and (with refinement) arm checks of a candidate in each of `phases`, with the
    /// rejection counted; the checked joints per phase when all pass.
    fn check(&self, ctx: &mut Ctx<'_>, c: &Cand, phases: &[Phase]) -> Option<Vec<Checked>> {
        let mut out = Vec::with_capacity(phases.len());
        for &phase in phases {
            match self.check_phase(ctx, c, phase) {
                Ok(x) => out.push(x),
                Err(r) => {
                    self.count(ctx, phase_index(phase), r);
                    return None;
                }
            }
        }
        Some(out)
    }

    fn budget_left(&self, ctx: &Ctx<'_>) -> bool {
        ctx.refines[0] < self.opts.max_checks && ctx.refines[1] < self.opts.max_checks
    }

    /// The best checked, drivable candidates from `ranker` (at most `top_k`), scored with the drive
    /// length from the start.
    fn best_from_start(
        &self,
        ctx: &mut Ctx<'_>,
        ranker: &mut Ranker,
        phases: &[Phase],
        exact_phases: &[usize],
        want: usize,
    ) -> Vec<(Cand, Vec<Checked>, f64)> {
        let mut found = Vec::new();
        let start = ctx.scene.start;
        while found.len() < want && self.budget_left(ctx) {
            let Some((_, c)) = self.next(ctx, ranker, exact_phases, &start) else {
                break;
            };
            let Some(checked) = self.check(ctx, &c, phases) else {
                continue;
            };
            let drive = self.drive_from_start(ctx, &c.base);
            if !drive.is_finite() {
                ctx.diag[0].count(Reject::Unreachable);
                continue;
            }
            found.push((c, checked, drive));
        }
        found
    }

    fn pick_only(&self, ctx: &mut Ctx<'_>) -> Plan {
        let mut items = Gathered::default();
        let start = ctx.scene.start;
        for k in 0..ctx.grasps.len() {
            if ctx.gripper_ok[0][k] {
                self.gather(ctx, 0, k, KeySpec::from_start(start), &mut items);
            } else {
                ctx.diag[0].rings |= self.rings_at(&ctx.hands[0][k]);
            }
        }
        let mut ranker = Ranker::new(items);
        let found = self.best_from_start(ctx, &mut ranker, &[Phase::Pick], &[0], self.opts.top_k);
        let found = found
            .into_iter()
            .map(|(c, mut checked, drive)| {
                let mut pick = self.placement(ctx, &c, Phase::Pick, checked.remove(0), drive);
                pick.path_length = Some(drive);
                let total = pick.score.total;
                Alternative {
                    pick,
                    place: None,
                    total,
                }
            })
            .collect();
        self.finish(found, Mode::Single, None, || {
            ctx.diag[0].reason(Phase::Pick, self.hand_height(ctx, 0))
        })
    }

    /// Poses that serve both phases with the same grasp, gathered from either side's rings; the
    /// ranking key bounds the other side's β width by its largest value.
    fn common(&self, ctx: &mut Ctx<'_>) -> Vec<Alternative> {
        let mut items = Gathered::default();
        let start = ctx.scene.start;
        let w = self.opts.weights;
        let beta_max = self.index.beta_step() * f64::from(self.index.beta_count());
        let bound = KeySpec {
            from: Some(start),
            beta_scale: 0.5,
            beta_offset: 0.5 * beta_max,
        };
        for k in 0..ctx.grasps.len() {
            for p in 0..2 {
                if ctx.gripper_ok[0][k] && ctx.gripper_ok[1][k] {
                    self.gather(ctx, p, k, bound, &mut items);
                } else {
                    ctx.diag[p].rings |= self.rings_at(&ctx.hands[p][k]);
                }
            }
        }
        let mut ranker = Ranker::new(items);
        let found = self.best_from_start(
            ctx,
            &mut ranker,
            &[Phase::Pick, Phase::Place],
            &[0, 1],
            self.opts.top_k,
        );
        found
            .into_iter()
            .map(|(c, mut checked, drive)| {
                let place = checked.pop().expect("two phases checked");
                let pick = checked.pop().expect("two phases checked");
                let mut a = self.placement(ctx, &c, Phase::Pick, pick, drive);
                let mut b = self.placement(ctx, &c, Phase::Place, place, 0.0);
                a.path_length = Some(drive);
                b.path_length = Some(0.0);
                let total = w.distance * drive - w.beta * c.beta;
                Alternative {
                    pick: a,
                    place: Some(b),
                    total,
                }
            })
            .collect()
    }

    /// Two poses: the best `beam` checked, drivable picks, each paired with the best checked place
    /// poses of the same grasp that the base can drive to from it.
    fn two(&self, ctx: &mut Ctx<'_>) -> TwoResult {
        let start = ctx.scene.start;
        let both = |ctx: &Ctx<'_>, k: usize| ctx.gripper_ok[0][k] && ctx.gripper_ok[1][k];
        let mut picks = Gathered::default();
        let mut places: Vec<Gathered> =
            (0..ctx.grasps.len()).map(|_| Gathered::default()).collect();
        for k in 0..ctx.grasps.len() {
            if !both(ctx, k) {
                for p in 0..2 {
                    ctx.diag[p].rings |= self.rings_at(&ctx.hands[p][k]);
                }
                continue;
            }
            self.gather(ctx, 0, k, KeySpec::from_start(start), &mut picks);
            self.gather(ctx, 1, k, KeySpec::beta_only(), &mut places[k]);
        }
        let mut ranker = Ranker::new(picks);
        let valid = self.best_from_start(ctx, &mut ranker, &[Phase::Pick], &[0], self.opts.beam);
        if valid.is_empty() {
            let z = self.hand_height(ctx, 0);
            return TwoResult {
                pairs: Vec::new(),
                failure: Some(ctx.diag[0].reason(Phase::Pick, z)),
            };
        }
        // Place poses are checked once each, whichever pick they pair with.
        let mut place_checks: HashMap<(usize, usize), Result<Checked, Reject>> = HashMap::new();
        let mut pairs = Vec::new();
        let mut any_place = false;
        let w = self.opts.weights;
        for (pc, pick_checked, drive) in &valid {
            let Some(from) = self.connect(ctx, &pc.base) else {
                continue;
            };
            let items: Vec<Item> = places[pc.k]
                .items
                .iter()
                .map(|it| Item {
                    // The gathered key is −w_β · β; add the distance from this pick.
                    key: w.distance * pc.base.distance(&it.base) + it.key,
                    ..*it
                })
                .collect();
            let mut ranker = Ranker::new(Gathered {
                items,
                ..Gathered::default()
            });
            let mut taken = 0;
            while taken < self.opts.top_k && ctx.refines[1] < self.opts.max_checks {
                let Some((i, qc)) = self.next(ctx, &mut ranker, &[1], &pc.base) else {
                    break;
                };
                let result = match place_checks.get(&(pc.k, i)) {
                    Some(r) => r.clone(),
                    None => {
                        let r = self.check_phase(ctx, &qc, Phase::Place);
                        if let Err(e) = r {
                            self.count(ctx, 1, e);
                        }
                        place_checks.insert((pc.k, i), r.clone());
                        r
                    }
                };
                let Ok(place_checked) = result else { continue };
                any_place = true;
                let Some(to) = self.connect(ctx, &qc.base) else {
                    continue;
                };
                let leg = self.drive(ctx, from, to);
                if !leg.is_finite() {
                    continue;
                }
                taken += 1;
                let mut a = self.placement(ctx, pc, Phase::Pick, pick_checked[0].clone(), *drive);
                a.path_length = Some(*drive);
                let b = self.placement(ctx, &qc, Phase::Place, place_checked, leg);
                let total = w.distance * (drive + leg) - w.beta * 0.5 * (pc.beta + qc.beta);
                pairs.push(Alternative {
                    pick: a,
                    place: Some(b),
                    total,
                });
            }
        }
        let failure = if pairs.is_empty() {
            if any_place {
                Some(Reason::NoPath)
            } else {
                let z = self.hand_height(ctx, 1);
                Some(ctx.diag[1].reason(Phase::Place, z))
            }
        } else {
            None
        };
        TwoResult { pairs, failure }
    }
}

/// A target pose in the arm base frame as a hash key: position to 0.1 µm, the canonical
/// quaternion to 1e-9.
#[cfg(feature = "kinematics")]
fn target_key(t: &Isometry3<f64>) -> [i64; 7] {
    let p = t.translation.vector;
    let mut q = t.rotation.into_inner().coords;
    if q.w < 0.0 {
        q = -q;
    }
    [
        (p.x * 1e7).round() as i64,
        (p.y * 1e7).round() as i64,
        (p.z * 1e7).round() as i64,
        (q.x * 1e9).round() as i64,
        (q.y * 1e9).round() as i64,
        (q.z * 1e9).round() as i64,
        (q.w * 1e9).round() as i64,
    ]
}

struct TwoResult {
    pairs: Vec<Alternative>,
    failure: Option<Reason>,
}

/// How [`Planner::gather`] keys a candidate: `w_d · distance(from, base) − w_β · (beta_scale · β
/// + beta_offset)`, the distance term left out without `from`.
#[derive(Clone, Copy, Debug)]
struct KeySpec {
    from: Option<BasePose>,
    beta_scale: f64,
    beta_offset: f64,
}

impl KeySpec {
    /// The exact single-phase score from `start`.
    fn from_start(start: BasePose) -> KeySpec {
        KeySpec {
            from: Some(start),
            beta_scale: 1.0,
            beta_offset: 0.0,
        }
    }

    /// `−w_β · β`: rekeyed later (the two-pose search's places, keyed by the pick they pair with).
    fn beta_only() -> KeySpec {
        KeySpec {
            from: None,
            beta_scale: 1.0,
            beta_offset: 0.0,
        }
    }

    #[inline]
    fn of(&self, w: &Weights, base: &BasePose, beta: f64) -> f64 {
        let d = self.from.map_or(0.0, |f| w.distance * f.distance(base));
        d - w.beta * (self.beta_scale * beta + self.beta_offset)
    }
}

/// A table-feasible candidate before its exact score: the ranking key (a lower bound of the
/// score), the base pose and the grasp.
#[derive(Clone, Copy, Debug)]
struct Item {
    key: f64,
    base: BasePose,
    k: usize,
}

/// What [`Planner::gather`] collects: items, and (fast path) rings not yet expanded with the
/// fans of approach directions they share.
#[derive(Debug, Default)]
struct Gathered {
    fans: Vec<Fan>,
    groups: Vec<Group>,
    items: Vec<Item>,
}

/// The approach directions of one grasp and phase (fast path).
#[derive(Debug)]
struct Fan {
    i_beta: u32,
    /// The hand position in the world floor plane (m).
    g: Vector2<f64>,
    dirs: Vec<Dir>,
}

/// One approach direction: unit vector, base yaw, mount offset turned by that yaw.
#[derive(Clone, Copy, Debug)]
struct Dir {
    cos: f64,
    sin: f64,
    yaw: f64,
    mount: Vector2<f64>,
}

/// A ring of one fan, keyed by a lower bound of its items' keys.
#[derive(Clone, Copy, Debug)]
struct Group {
    key: f64,
    fan: usize,
    ring: Ring,
    p: usize,
    k: usize,
    spec: KeySpec,
}

/// Min-heap entry: (key, 0 for an item or 1 for a group, index), ties broken by kind and index
/// so the order is deterministic.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Key(f64, u8, usize);

impl Eq for Key {}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then(other.1.cmp(&self.1))
            .then(other.2.cmp(&self.2))
    }
}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// What the ranker wants next.
enum Step {
    /// Nothing is left.
    Done,
    /// The next candidate in exact score order: no pending key can beat it.
    Ready(usize, Cand),
    /// An item whose exact score is wanted ([`Ranker::ready`] takes it).
    Item(usize),
    /// A group to expand ([`Ranker::push_items`] takes its items).
    Group(Group),
}

/// Best-first order over entries whose keys are lower bounds of their exact scores: an item's
/// exact score is computed only when its key comes up, a group is expanded only when its bound
/// does, and a candidate is returned once no pending key can beat it. Building is linear (a heap
/// over the keys); each step is logarithmic.
struct Ranker {
    fans: Vec<Fan>,
    groups: Vec<Group>,
    items: Vec<Item>,
    pending: BinaryHeap<Key>,
    ready: BinaryHeap<Key>,
    exact: Vec<(usize, Cand)>,
}

impl Ranker {
    fn new(g: Gathered) -> Ranker {
        let keys: Vec<Key> = (g.items.iter().enumerate().map(|(i, it)| Key(it.key, 0, i)))
            .chain(g.groups.iter().enumerate().map(|(j, gr)| Key(gr.key, 1, j)))
            .collect();
        Ranker {
            fans: g.fans,
            groups: g.groups,
            items: g.items,
            pending: BinaryHeap::from(keys),
            ready: BinaryHeap::new(),
            exact: Vec::new(),
        }
    }

    fn step(&mut self) -> Step {
        let bound = self.pending.peek().map_or(f64::INFINITY, |k| k.0);
        if let Some(&Key(score, _, slot)) = self.ready.peek()
            && score <= bound
        {
            self.ready.pop();
            let (i, c) = self.exact[slot];
            return Step::Ready(i, c);
        }
        match self.pending.pop() {
            None => Step::Done,
            Some(Key(_, 0, i)) => Step::Item(i),
            Some(Key(_, _, j)) => Step::Group(self.groups[j]),
        }
    }

    /// Item `i`'s exact candidate.
    fn ready(&mut self, i: usize, c: Cand) {
        self.ready.push(Key(c.score, 0, self.exact.len()));
        self.exact.push((i, c));
    }

    /// A group's items.
    fn push_items(&mut self, items: Vec<Item>) {
        for it in items {
            self.pending.push(Key(it.key, 0, self.items.len()));
            self.items.push(it);
        }
    }
}
