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

use std::cell::OnceCell;
use std::time::Instant;

use nalgebra::{Isometry3, Vector2};

use crate::geometry::{BasePose, Obb, wrap_angle};
use crate::index::{Lookup, LookupTolerance, TableIndex};
use crate::path::{DistanceField, DriveGrid};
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
    /// Refinements to run at most per phase before giving up. Default 400.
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
    start: OnceCell<Option<(DistanceField, f64)>>,
    stats: Stats,
    diag: [Diag; 2],
    /// Refinements run per phase (bounded by `max_checks`).
    refines: [usize; 2],
}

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

    fn score(&self, start: &BasePose, base: &BasePose, beta: f64) -> f64 {
        self.opts.weights.distance * start.distance(base) - self.opts.weights.beta * beta
    }

    /// Ranked candidates of one phase (each grasp whose gripper is free in `need` phases).
    fn candidates(&self, ctx: &mut Ctx<'_>, phase: Phase, need: &[Phase]) -> Vec<Cand> {
        let p = phase_index(phase);
        let mut out = Vec::new();
        let mut bases = Vec::new();
        let bs = self.index.beta_step();
        for k in 0..ctx.grasps.len() {
            let any_rings = self.generate(&ctx.hands[p][k], &mut bases);
            ctx.diag[p].rings |= any_rings;
            if !need.iter().all(|&n| ctx.gripper_ok[phase_index(n)][k]) {
                continue;
            }
            for base in &bases {
                ctx.stats.candidates += 1;
                let look = self.lookup(base, &ctx.hands[p][k]);
                if !look.feasible {
                    continue;
                }
                ctx.stats.feasible += 1;
                ctx.diag[p].feasible += 1;
                let beta = look.beta_width(bs);
                let mut looks = [None, None];
                looks[p] = Some(look);
                out.push(Cand {
                    k,
                    base: *base,
                    looks,
                    beta,
                    score: self.score(&ctx.scene.start, base, beta),
                });
            }
        }
        out.sort_by(|a, b| a.score.total_cmp(&b.score));
        out
    }

    /// Candidates that serve both phases with the same grasp, from either side's rings.
    fn common_candidates(&self, ctx: &mut Ctx<'_>) -> Vec<Cand> {
        let mut out = Vec::new();
        let mut bases = Vec::new();
        let bs = self.index.beta_step();
        for k in 0..ctx.grasps.len() {
            for p in 0..2 {
                let any = self.generate(&ctx.hands[p][k], &mut bases);
                ctx.diag[p].rings |= any;
                if !(ctx.gripper_ok[0][k] && ctx.gripper_ok[1][k]) {
                    continue;
                }
                for base in &bases {
                    ctx.stats.candidates += 1;
                    let a = self.lookup(base, &ctx.hands[0][k]);
                    if !a.feasible {
                        continue;
                    }
                    let b = self.lookup(base, &ctx.hands[1][k]);
                    if !b.feasible {
                        continue;
                    }
                    ctx.stats.feasible += 1;
                    let beta = 0.5 * (a.beta_width(bs) + b.beta_width(bs));
                    out.push(Cand {
                        k,
                        base: *base,
                        looks: [Some(a), Some(b)],
                        beta,
                        score: self.score(&ctx.scene.start, base, beta),
                    });
                }
            }
        }
        out.sort_by(|a, b| a.score.total_cmp(&b.score));
        out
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
                let obstacles = &ctx.base_obstacles;
                Some(DriveGrid::new(lo, hi, res, inflate, |p| {
                    obstacles
                        .iter()
                        .map(|s| s.plan_point_distance(p))
                        .fold(f64::INFINITY, f64::min)
                }))
            })
            .as_ref()
    }

    /// Where `pose` joins the grid, and the straight length to it.
    fn connect(&self, ctx: &Ctx<'_>, pose: &BasePose) -> Option<(usize, f64)> {
        let grid = self.grid(ctx)?;
        grid.connect(pose, 2.0, |p| self.footprint_free(ctx.scene, p))
    }

    /// Drive length from the start to `base`; infinite when not drivable.
    fn drive_from_start(&self, ctx: &Ctx<'_>, base: &BasePose) -> f64 {
        let start = ctx.start.get_or_init(|| {
            let (cell, len) = self.connect(ctx, &ctx.scene.start)?;
            Some((self.grid(ctx)?.distances_from(cell), len))
        });
        let Some((field, len0)) = start else {
            return f64::INFINITY;
        };
        match self.connect(ctx, base) {
            Some((cell, len)) => len0 + field.get(cell) + len,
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
        ctx.stats.refinements += 1;
        ctx.refines[p] += 1;
        self.refine(ctx, c, phase, &ctx.hands[p][c.k])
    }

    #[cfg(feature = "kinematics")]
    fn refine(
        &self,
        ctx: &Ctx<'_>,
        c: &Cand,
        phase: Phase,
        hand: &Isometry3<f64>,
    ) -> Result<Checked, Reject> {
        use graspmap_kinematics::{
            BoxObstacle, Pose, RmrcOptions, Stop, check_obstacles, forward_kinematics, rmrc,
        };
        let look = c.looks[phase_index(phase)].ok_or(Reject::Refine)?;
        let arm_in_world = self.arm_base_in_world(&c.base);
        let world_to_arm = arm_in_world.inverse();
        let hand_in_arm = world_to_arm * hand;
        let model = &self.robot.kinematics.arm;
        let mut data = model.new_data();
        let target = Pose::new(
            hand_in_arm.rotation.to_rotation_matrix().into_inner(),
            hand_in_arm.translation.vector,
        );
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
        let mut result = Err(Reject::Refine);
        let mut tried: Vec<Vec<f64>> = Vec::new();
        for seed in self.index.seeds(&look) {
            // Seeds within 0.2 rad of one already tried lead to the same solution.
            let near = |t: &Vec<f64>| t.iter().zip(&seed).all(|(a, b)| (a - b).abs() < 0.2);
            if tried.iter().any(near) {
                continue;
            }
            if tried.len() >= self.opts.seeds_per_candidate {
                break;
            }
            tried.push(seed.clone());
            let out = rmrc(model, &mut data, &seed, &target, &RmrcOptions::default());
            if out.stop != Stop::Reached {
                continue;
            }
            forward_kinematics(model, &mut data, &out.q);
            if check_obstacles(model, &data, &obstacles, 0.0).is_some() {
                result = Err(Reject::Arm);
                continue;
            }
            return Ok(Checked {
                q: Some(out.q.to_vec()),
                residual: Some((out.pos_err, out.rot_err)),
            });
        }
        result
    }

    #[cfg(not(feature = "kinematics"))]
    fn refine(
        &self,
        _ctx: &Ctx<'_>,
        _c: &Cand,
        _phase: Phase,
        _hand: &Isometry3<f64>,
    ) -> Result<Checked, Reject> {
        Err(Reject::Refine)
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

    fn pick_only(&self, ctx: &mut Ctx<'_>) -> Plan {
        let cands = self.candidates(ctx, Phase::Pick, &[Phase::Pick]);
        let mut found: Vec<Alternative> = Vec::new();
        for c in &cands {
            if ctx.refines[0] >= self.opts.max_checks || ctx.refines[1] >= self.opts.max_checks {
                break;
            }
            let checked = match self.check_phase(ctx, c, Phase::Pick) {
                Ok(x) => x,
                Err(r) => {
                    self.count(ctx, 0, r);
                    continue;
                }
            };
            let drive = self.drive_from_start(ctx, &c.base);
            if !drive.is_finite() {
                ctx.diag[0].count(Reject::Unreachable);
                continue;
            }
            let mut pick = self.placement(ctx, c, Phase::Pick, checked, drive);
            pick.path_length = Some(drive);
            let total = pick.score.total;
            found.push(Alternative {
                pick,
                place: None,
                total,
            });
            if found.len() >= self.opts.top_k {
                break;
            }
        }
        self.finish(found, Mode::Single, None, || {
            ctx.diag[0].reason(Phase::Pick, self.hand_height(ctx, 0))
        })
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

    fn common(&self, ctx: &mut Ctx<'_>) -> Vec<Alternative> {
        let cands = self.common_candidates(ctx);
        let mut found = Vec::new();
        for c in &cands {
            if ctx.refines[0] >= self.opts.max_checks || ctx.refines[1] >= self.opts.max_checks {
                break;
            }
            let pick = match self.check_phase(ctx, c, Phase::Pick) {
                Ok(x) => x,
                Err(r) => {
                    self.count(ctx, 0, r);
                    continue;
                }
            };
            let place = match self.check_phase(ctx, c, Phase::Place) {
                Ok(x) => x,
                Err(r) => {
                    self.count(ctx, 1, r);
                    continue;
                }
            };
            let drive = self.drive_from_start(ctx, &c.base);
            if !drive.is_finite() {
                ctx.diag[0].count(Reject::Unreachable);
                continue;
            }
            let mut a = self.placement(ctx, c, Phase::Pick, pick, drive);
            let mut b = self.placement(ctx, c, Phase::Place, place, 0.0);
            a.path_length = Some(drive);
            b.path_length = Some(0.0);
            let w = &self.opts.weights;
            let total = w.distance * drive - w.beta * c.beta;
            found.push(Alternative {
                pick: a,
                place: Some(b),
                total,
            });
            if found.len() >= self.opts.top_k {
                break;
            }
        }
        found
    }

    fn two(&self, ctx: &mut Ctx<'_>) -> TwoResult {
        let picks = self.candidates(ctx, Phase::Pick, &[Phase::Pick, Phase::Place]);
        let places = self.candidates(ctx, Phase::Place, &[Phase::Pick, Phase::Place]);
        // Valid picks, best first.
        let mut valid: Vec<(Cand, Checked, f64)> = Vec::new();
        for c in &picks {
            if ctx.refines[0] >= self.opts.max_checks || ctx.refines[1] >= self.opts.max_checks {
                break;
            }
            if valid.len() >= self.opts.beam {
                break;
            }
            let checked = match self.check_phase(ctx, c, Phase::Pick) {
                Ok(x) => x,
                Err(r) => {
                    self.count(ctx, 0, r);
                    continue;
                }
            };
            let drive = self.drive_from_start(ctx, &c.base);
            if !drive.is_finite() {
                ctx.diag[0].count(Reject::Unreachable);
                continue;
            }
            valid.push((*c, checked, drive));
        }
        if valid.is_empty() {
            let z = self.hand_height(ctx, 0);
            return TwoResult {
                pairs: Vec::new(),
                failure: Some(ctx.diag[0].reason(Phase::Pick, z)),
            };
        }
        // Place candidates are checked once each, whichever pick they pair with.
        let mut place_checks: Vec<Option<Result<Checked, Reject>>> = vec![None; places.len()];
        let mut pairs = Vec::new();
        let mut any_place = false;
        let w = self.opts.weights;
        for (pc, pick_checked, drive) in &valid {
            let Some(grid) = self.grid(ctx) else { break };
            let Some((cell, len0)) = self.connect(ctx, &pc.base) else {
                continue;
            };
            let field = grid.distances_from(cell);
            let mut order: Vec<(f64, usize)> = places
                .iter()
                .enumerate()
                .filter(|(_, q)| q.k == pc.k)
                .map(|(i, q)| (w.distance * pc.base.distance(&q.base) - w.beta * q.beta, i))
                .collect();
            order.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut taken = 0;
            for &(_, i) in &order {
                if taken >= self.opts.top_k || ctx.refines[1] >= self.opts.max_checks {
                    break;
                }
                let qc = places[i];
                let result = match &place_checks[i] {
                    Some(r) => r.clone(),
                    None => {
                        let r = self.check_phase(ctx, &qc, Phase::Place);
                        if let Err(e) = r {
                            self.count(ctx, 1, e);
                        }
                        place_checks[i] = Some(r.clone());
                        r
                    }
                };
                let Ok(place_checked) = result else { continue };
                any_place = true;
                let Some((qcell, len1)) = self.connect(ctx, &qc.base) else {
                    continue;
                };
                let leg = len0 + field.get(qcell) + len1;
                if !leg.is_finite() {
                    continue;
                }
                taken += 1;
                let mut a = self.placement(ctx, pc, Phase::Pick, pick_checked.clone(), *drive);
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

struct TwoResult {
    pairs: Vec<Alternative>,
    failure: Option<Reason>,
}
