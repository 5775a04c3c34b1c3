//! Stage 6 of a query (feature `kinematics`): each returned pose refined with the whole-body
//! model, off the table's grid.
//!
//! The table answers on its grid (rings every `r_step`, approach directions every α step), so
//! the best table pose is not the best pose. Starting from it — the base pose and the refined arm
//! `q` — the base moves toward a lower score while the hand stays exactly on the grasp pose: a
//! constrained descent on the whole-body model of the kinematics crate
//! ([`MobileBase::model`](graspmap_robot::MobileBase): base x, base y, base yaw, the torso lift
//! if the robot has one, then the arm). The variables are the three base joints and, per hand
//! held, the torso lift and one arm configuration (two hands for a common pose, which holds the
//! pick and the place hand poses at once: 3 + 6 + 6 for a 6-dof arm, 3 + 8 + 8 for a torso and a
//! 7-dof arm; the torso may stand at another height for the place than for the pick, as the arm
//! does). A torso that [`QueryOptions::torso`](crate::QueryOptions) holds is not moved. Each
//! step moves along the score's gradient projected into the null space of the stacked hand
//! Jacobian, `d = −(I − J⁺J) ∇s`, then restores the hand poses exactly by Gauss–Newton steps
//! `J⁺ e`. The score is the ranking's distance term — the straight-line xy distance of the base
//! from a goal (the start; for the place of a two-pose plan, the refined pick pose) — plus a
//! barrier that keeps each arm away from its singularities and the edge of its reach, where a
//! small base error loses the grasp: `μ · ln(w_ref / w)` for an arm whose manipulability `w`
//! is below `w_ref` ([`MANIPULABILITY_REF`], [`MANIPULABILITY_WEIGHT`] metres per unit of
//! `ln`), 0 above it. The barrier acts with the base tolerance on; without it the score is the
//! distance alone, the pose at the very edge of what is feasible.
//!
//! A step is taken only when, at its end, every arm is within its joint limits with its
//! manipulability at or above the solver's singular threshold, the footprint grown by its margin
//! keeps clear of the obstacles (and of the object at the pick), and the arm keeps its margin
//! from the obstacles and clear of the floor and itself; otherwise the step is halved, and the
//! descent stops when it is shorter than 1 mm, when the projected gradient vanishes, or after a
//! step budget. The last pose must be drivable and hold the base tolerance
//! ([`crate::tolerance`]); if it does not, the descent is walked back (by bisection over its
//! poses) to the last one that does.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Vector2, Vector3};

use graspmap_kinematics::spatial::log_so3;
use graspmap_kinematics::{
    Contact, Model, Pose, RmrcOptions, check_collisions, forward_kinematics, jacobian,
    manipulability, manipulability_gradient,
};

use crate::context::Context;
use crate::drive::Drive;
use crate::geometry::{BasePose, wrap_angle};
use crate::plan::{Mode, Phase, Placement, Plan, WholeBody, WholeBodyStop};
use crate::task::Task;
use crate::tolerance::ArmObstacles;

/// Longest base step (m) of the descent, and the shortest before it stops.
const MAX_STEP: f64 = 0.05;
const MIN_STEP: f64 = 1e-3;
/// Largest change of one arm joint in a step (rad).
const MAX_JOINT_STEP: f64 = 0.2;
/// Bisections of the last step when the descent is walked back: to 1/4 of it.
const WALK_BACK_BISECTIONS: usize = 2;
/// Descent steps at most.
const MAX_STEPS: usize = 80;
/// The manipulability below which the descent's barrier acts (units of `w`; a UR5 at its home
/// has `w ≈ 0.07`, and the solver's singular threshold is `1e-4`).
pub(crate) const MANIPULABILITY_REF: f64 = 1e-2;
/// The barrier's weight (m per unit of `ln(w_ref / w)`): at `w = 1e-3` it is worth 4.6 cm of
/// driving, at the singular threshold 9.2 cm.
pub(crate) const MANIPULABILITY_WEIGHT: f64 = 0.02;
/// How exactly the hand poses are held (m, rad).
const HOLD_POS: f64 = 1e-7;
const HOLD_ROT: f64 = 1e-6;

/// One hand pose to hold: the TCP pose in the world, the arm's `q` that reaches it and the lift
/// (m) of the arm base it is reached from.
pub(crate) struct Hold<'a> {
    pub hand: Isometry3<f64>,
    pub q: &'a [f64],
    pub lift: f64,
}

/// What the descent found.
#[derive(Clone, Debug)]
pub(crate) struct Refinement {
    pub base: BasePose,
    /// Per hand held: the arm's joints (rad), its residuals (m, rad) and the lift (m).
    pub arms: Vec<(Vec<f64>, (f64, f64), f64)>,
    pub steps: usize,
    pub stop: WholeBodyStop,
}

/// The descent's fixed data.
struct Problem<'a, 'p, 's> {
    cx: &'a Context<'p>,
    task: &'a Task<'s>,
    model: &'a Model,
    arm: &'a Model,
    targets: Vec<Pose>,
    hands: Vec<Isometry3<f64>>,
    /// The torso lift when the whole-body model has it (its joint follows the base's three), and
    /// whether the descent may move it (the options do not hold it).
    torso: Option<(&'a crate::robot::TorsoLift, bool)>,
    obstacles: ArmObstacles<'s>,
    goal: Vector2<f64>,
    singular: f64,
    with_object: bool,
    /// Whether the manipulability barrier is in the score (with the base tolerance on).
    barrier: bool,
}

/// Refines `base` holding every hand of `holds`, toward `goal` (world xy, m); `drivable` says
/// whether the base can drive to a pose. `None` when the robot has no whole-body model or the
/// starting pose does not pass the checks the descent keeps (its margins, the drive and the base
/// tolerance).
pub(crate) fn refine(
    cx: &Context<'_>,
    task: &Task<'_>,
    base: BasePose,
    holds: &[Hold<'_>],
    goal: Vector2<f64>,
    with_object: bool,
    mut drivable: impl FnMut(&BasePose) -> bool,
) -> Option<Refinement> {
    let mobile = cx.robot.kinematics.mobile.as_ref()?;
    let model = &mobile.model;
    let arm = &cx.robot.kinematics.arm;
    let dof = arm.dof();
    let torso = cx.robot.torso.as_ref();
    let lifted = usize::from(torso.is_some());
    if model.dof() != dof + 3 + lifted || holds.iter().any(|h| h.q.len() != dof) {
        return None;
    }
    // Bodies 0–3 are the floor-level root and the base, whose footprint check covers it against
    // the obstacles; body 4 is a torso's top (checked as the arm model's body 0 is with a torso)
    // or the arm's first link.
    let obstacles = ArmObstacles::new(task.scene, &Isometry3::identity(), 4);
    let p = Problem {
        cx,
        task,
        model,
        arm,
        targets: holds.iter().map(|h| Pose::from_isometry(&h.hand)).collect(),
        hands: holds.iter().map(|h| h.hand).collect(),
        torso: torso.map(|t| (t, cx.lifts_vary())),
        obstacles,
        goal,
        singular: RmrcOptions::default().singular_threshold,
        with_object,
        barrier: !task.safety.tolerance.is_none(),
    };
    let mut z = Vec::with_capacity(3 + (dof + lifted) * holds.len());
    z.extend([base.x, base.y, base.yaw]);
    for h in holds {
        if let Some(t) = torso {
            z.push(t.value(h.lift));
        }
        z.extend_from_slice(h.q);
    }
    let mut data = model.new_data();
    // The table's pose is held by the arms alone: the descent starts at the table's base.
    if !p.hold(&mut data, &mut z, true) || p.violation(&mut data, &z).is_some() {
        return None;
    }
    let mut history = vec![z.clone()];
    let start_distance = p.distance(&z) + 1e-12;
    let mut step = MAX_STEP;
    let mut stop = WholeBodyStop::StepBudget;
    let mut last_violation = WholeBodyStop::Stationary;
    for _ in 0..MAX_STEPS {
        let Some(d) = p.descent(&mut data, &z) else {
            stop = WholeBodyStop::Stationary;
            break;
        };
        let d_xy = d[0].hypot(d[1]);
        let d_joint = d.iter().skip(2).fold(0.0f64, |m, v| m.max(v.abs()));
        if d_xy < 1e-9 {
            stop = WholeBodyStop::Stationary;
            break;
        }
        let mut accepted = false;
        let current = p.score(&z);
        while step >= MIN_STEP {
            let scale = (step / d_xy).min(if d_joint > 0.0 {
                MAX_JOINT_STEP / d_joint
            } else {
                f64::INFINITY
            });
            let mut trial: Vec<f64> = z.iter().zip(&d).map(|(a, b)| a + scale * b).collect();
            if !p.hold(&mut data, &mut trial, false) {
                last_violation = WholeBodyStop::HandLost;
            } else if p.score(&trial) >= current - 1e-9 || p.distance(&trial) > start_distance {
                // No lower score, or (the barrier pushing the base off a table pose near a
                // singularity) farther from the goal than the table's pose.
                last_violation = WholeBodyStop::Stationary;
            } else if let Some(v) = p.violation(&mut data, &trial) {
                last_violation = v;
            } else {
                z = trial;
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            stop = last_violation;
            break;
        }
        history.push(z.clone());
        step = (step * 2.0).min(MAX_STEP);
    }
    // The last pose of the descent that is drivable and holds the base tolerance; the table's
    // pose was checked for both.
    let mut fails = |z: &[f64]| -> Option<WholeBodyStop> {
        if !drivable(&p.base(z)) {
            Some(WholeBodyStop::Undrivable)
        } else if !p.tolerant(z) {
            Some(WholeBodyStop::BaseTolerance)
        } else {
            None
        }
    };
    let mut chosen = history.len() - 1;
    if let Some(why) = fails(&history[chosen]) {
        stop = why;
        let (mut lo, mut hi) = (0, chosen);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if fails(&history[mid]).is_none() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        // The table's pose (`history[0]`, its `q` polished by the arms alone) passed both in the
        // checks stage.
        chosen = lo;
        // Between the last pose that passes and the next, which does not: the longest part of
        // that step that keeps every check, by bisection of its length.
        if chosen + 1 < history.len() {
            let (a, b) = (history[chosen].clone(), history[chosen + 1].clone());
            let (mut lo_s, mut hi_s) = (0.0, 1.0);
            for _ in 0..WALK_BACK_BISECTIONS {
                let s = 0.5 * (lo_s + hi_s);
                let mut trial: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + s * (y - x)).collect();
                let ok = p.hold(&mut data, &mut trial, false)
                    && p.distance(&trial) <= start_distance
                    && p.violation(&mut data, &trial).is_none()
                    && fails(&trial).is_none();
                if ok {
                    lo_s = s;
                    history[chosen] = trial;
                } else {
                    hi_s = s;
                }
            }
        }
    }
    let z = &history[chosen];
    let arms = (0..holds.len())
        .map(|i| {
            let q = p.arm_q(z, i);
            forward_kinematics(model, &mut data, &q);
            let (pos, rot) = data.tcp().distance(&p.targets[i]);
            (p.arm(&q).to_vec(), (pos, rot), p.lift(&q))
        })
        .collect();
    Some(Refinement {
        base: p.base(z),
        arms,
        steps: chosen,
        stop,
    })
}

impl Problem<'_, '_, '_> {
    fn hands(&self) -> usize {
        self.targets.len()
    }

    /// The variables of one hand after the base's three: the torso lift's joint (if the model
    /// has it) and the arm's joints.
    fn block(&self) -> usize {
        self.model.dof() - 3
    }

    /// The whole-body joints of hand `i`: the base's three, then hand `i`'s block.
    fn arm_q(&self, z: &[f64], i: usize) -> Vec<f64> {
        let b = self.block();
        let mut q = Vec::with_capacity(3 + b);
        q.extend_from_slice(&z[..3]);
        q.extend_from_slice(&z[3 + i * b..3 + (i + 1) * b]);
        q
    }

    /// The arm's joints of the whole-body joints `q`.
    fn arm<'q>(&self, q: &'q [f64]) -> &'q [f64] {
        &q[3 + usize::from(self.torso.is_some())..]
    }

    /// The lift (m) of the whole-body joints `q`; 0 without a torso.
    fn lift(&self, q: &[f64]) -> f64 {
        self.torso.map_or(0.0, |(t, _)| t.lift(q[3]))
    }

    fn base(&self, z: &[f64]) -> BasePose {
        BasePose::new(z[0], z[1], wrap_angle(z[2]))
    }

    /// The score (m): the base's xy distance from the goal, plus the manipulability barrier of
    /// each arm (see the module doc).
    fn score(&self, z: &[f64]) -> f64 {
        if !self.barrier {
            return self.distance(z);
        }
        let mut data = self.arm.new_data();
        let barrier: f64 = (0..self.hands())
            .map(|i| {
                let q = self.arm_q(z, i);
                let w = manipulability(self.arm, &mut data, self.arm(&q));
                barrier(w)
            })
            .sum();
        self.distance(z) + barrier
    }

    /// The base's xy distance (m) from the goal.
    fn distance(&self, z: &[f64]) -> f64 {
        (Vector2::new(z[0], z[1]) - self.goal).norm()
    }

    /// Whether every hand's grasp holds the base tolerance from the base of `z`.
    fn tolerant(&self, z: &[f64]) -> bool {
        let base = self.base(z);
        let tol = self.task.safety.tolerance;
        (0..self.hands()).all(|i| {
            let q = self.arm_q(z, i);
            crate::tolerance::holds(
                self.cx,
                self.task,
                &base,
                self.lift(&q),
                &self.hands[i],
                self.arm(&q),
                self.with_object,
                &tol,
            )
        })
    }

    /// The stacked hand Jacobian (6 rows per hand, world-aligned) and the hand errors
    /// `[p* − p; log(R* Rᵀ)]`.
    fn linearise(
        &self,
        data: &mut graspmap_kinematics::Data,
        z: &[f64],
    ) -> (DMatrix<f64>, DVector<f64>) {
        let b = self.block();
        let k = self.hands();
        let mut jac = DMatrix::zeros(6 * k, 3 + b * k);
        let mut err = DVector::zeros(6 * k);
        // A torso the options hold keeps its column at zero: the descent does not move it.
        let held_torso = matches!(self.torso, Some((_, false)));
        for i in 0..k {
            let q = self.arm_q(z, i);
            let j = jacobian(self.model, data, &q);
            for r in 0..6 {
                for c in 0..3 {
                    jac[(6 * i + r, c)] = j[(r, c)];
                }
                for c in usize::from(held_torso)..b {
                    jac[(6 * i + r, 3 + i * b + c)] = j[(r, 3 + c)];
                }
            }
            let tcp = *data.tcp();
            let t = &self.targets[i];
            let dp: Vector3<f64> = t.pos - tcp.pos;
            let dr: Matrix3<f64> = t.rot * tcp.rot.transpose();
            let w = log_so3(&dr);
            for r in 0..3 {
                err[6 * i + r] = dp[r];
                err[6 * i + 3 + r] = w[r];
            }
        }
        (jac, err)
    }

    /// Gauss–Newton steps `z += J⁺ e` until every hand is within the hold tolerances, with the
    /// base's joints and the torso held where `fix_base`; false when they do not converge (a
    /// singular arm, or a target out of reach).
    fn hold(&self, data: &mut graspmap_kinematics::Data, z: &mut [f64], fix_base: bool) -> bool {
        for _ in 0..10 {
            let (mut jac, err) = self.linearise(data, z);
            if fix_base {
                jac.columns_mut(0, 3).fill(0.0);
                if self.torso.is_some() {
                    let b = self.block();
                    for i in 0..self.hands() {
                        jac.column_mut(3 + i * b).fill(0.0);
                    }
                }
            }
            let k = self.hands();
            let held = (0..k).all(|i| {
                let e = err.rows(6 * i, 6);
                e.rows(0, 3).norm() < HOLD_POS && e.rows(3, 3).norm() < HOLD_ROT
            });
            if held {
                return true;
            }
            let Some(dz) = pinv_apply(&jac, &err) else {
                return false;
            };
            for (v, d) in z.iter_mut().zip(dz.iter()) {
                *v += d;
            }
        }
        false
    }

    /// The descent direction `−(I − J⁺J) ∇s`; `None` at a singular Jacobian.
    fn descent(&self, data: &mut graspmap_kinematics::Data, z: &[f64]) -> Option<DVector<f64>> {
        let (jac, _) = self.linearise(data, z);
        let to = Vector2::new(z[0], z[1]) - self.goal;
        let d = to.norm();
        if d < 1e-12 {
            return None;
        }
        let n = z.len();
        let mut g = DVector::zeros(n);
        g[0] = to.x / d;
        g[1] = to.y / d;
        let (b, lifted) = (self.block(), usize::from(self.torso.is_some()));
        let mut data_arm = self.arm.new_data();
        let mut grad = vec![0.0; self.arm.dof()];
        for i in (0..self.hands()).filter(|_| self.barrier) {
            let q = self.arm_q(z, i);
            let w = manipulability_gradient(self.arm, &mut data_arm, self.arm(&q), &mut grad);
            if w < MANIPULABILITY_REF {
                // d/dq of μ ln(w_ref / w) = −μ ∇w / w.
                let k = -MANIPULABILITY_WEIGHT / w.max(1e-12);
                for (c, gv) in grad.iter().enumerate() {
                    g[3 + i * b + lifted + c] = k * gv;
                }
            }
        }
        let jg = &jac * &g;
        let back = pinv_apply(&jac, &jg)?;
        Some(-(g - back))
    }

    /// The first check the pose `z` fails, if any.
    fn violation(&self, data: &mut graspmap_kinematics::Data, z: &[f64]) -> Option<WholeBodyStop> {
        let base = self.base(z);
        if !self
            .task
            .footprint_clear(self.cx, &base, self.task.safety.footprint, self.with_object)
        {
            return Some(WholeBodyStop::Footprint);
        }
        let mut arm_data = self.arm.new_data();
        let (low, high) = self.cx.lifts;
        for i in 0..self.hands() {
            let q = self.arm_q(z, i);
            let lift = self.lift(&q);
            if !self.arm.within_limits(self.arm(&q), 0.0)
                || !(low - 1e-12..=high + 1e-12).contains(&lift)
            {
                return Some(WholeBodyStop::JointLimit);
            }
            if manipulability(self.arm, &mut arm_data, self.arm(&q)) < self.singular {
                return Some(WholeBodyStop::Manipulability);
            }
            forward_kinematics(self.model, data, &q);
            if self.obstacles.hit(self.model, data, self.task.safety.arm) {
                return Some(WholeBodyStop::ArmCollision);
            }
            if !matches!(check_collisions(self.model, data), Contact::Free) {
                return Some(WholeBodyStop::ArmCollision);
            }
        }
        // The base tolerance's checks that need no solve (the footprint's margin and the reach
        // bounds across the box), at every step: the descent stops at them, and the full check
        // with its solves runs once at the end.
        let tol = self.task.safety.tolerance;
        let lifts: Vec<f64> = (0..self.hands())
            .map(|i| self.lift(&self.arm_q(z, i)))
            .collect();
        if !crate::tolerance::may_hold(
            self.cx,
            self.task,
            &base,
            &self.hands,
            &lifts,
            self.with_object,
            &tol,
        ) {
            return Some(WholeBodyStop::BaseTolerance);
        }
        None
    }
}

/// The manipulability barrier (m) of an arm at manipulability `w`.
fn barrier(w: f64) -> f64 {
    if w < MANIPULABILITY_REF {
        MANIPULABILITY_WEIGHT * (MANIPULABILITY_REF / w.max(1e-12)).ln()
    } else {
        0.0
    }
}

/// `J⁺ v = Jᵀ (J Jᵀ)⁻¹ v` for a full-row-rank `J`; `None` when `J Jᵀ` is singular.
fn pinv_apply(jac: &DMatrix<f64>, v: &DVector<f64>) -> Option<DVector<f64>> {
    let jjt = jac * jac.transpose();
    let ch = jjt.cholesky()?;
    Some(jac.transpose() * ch.solve(v))
}

/// Where the drive to a refined pose starts.
#[derive(Clone, Copy)]
enum DriveFrom {
    Start,
    Pose(BasePose),
}

/// Refines every answer of `plan` in place (see the module doc): a pick-only answer and a common
/// pose toward the start, a two-pose answer's pick toward the start and its place toward the
/// refined pick.
pub(crate) fn refine_plan(cx: &Context<'_>, task: &Task<'_>, drive: &mut Drive, plan: &mut Plan) {
    let mode = plan.mode;
    if let Some(pick) = plan.pick.as_mut() {
        refine_answer(cx, task, drive, mode, pick, plan.place.as_mut());
    }
    for a in &mut plan.alternatives {
        refine_answer(cx, task, drive, mode, &mut a.pick, a.place.as_mut());
    }
}

fn refine_answer(
    cx: &Context<'_>,
    task: &Task<'_>,
    drive: &mut Drive,
    mode: Mode,
    pick: &mut Placement,
    place: Option<&mut Placement>,
) {
    match place {
        None => {
            refine_placements(cx, task, drive, &mut [pick], DriveFrom::Start);
        }
        Some(place) if mode == Mode::Single => {
            refine_placements(cx, task, drive, &mut [pick, place], DriveFrom::Start);
        }
        Some(place) => {
            refine_placements(cx, task, drive, &mut [&mut *pick], DriveFrom::Start);
            let from = pick.whole_body.as_ref().map_or(pick.base, |w| w.base);
            refine_placements(cx, task, drive, &mut [place], DriveFrom::Pose(from));
        }
    }
}

/// Refines the placements of one base pose together (one, or the pick and place of a common
/// pose), writing each one's [`WholeBody`]; the refined base, if any.
fn refine_placements(
    cx: &Context<'_>,
    task: &Task<'_>,
    drive: &mut Drive,
    placements: &mut [&mut Placement],
    from: DriveFrom,
) -> Option<BasePose> {
    let table_base = placements[0].base;
    let goal = match from {
        DriveFrom::Start => task.scene.start,
        DriveFrom::Pose(p) => p,
    };
    let goal_xy = Vector2::new(goal.x, goal.y);
    let holds: Vec<Hold<'_>> = placements
        .iter()
        .map(|p| {
            Some(Hold {
                hand: p.hand_in_world,
                q: p.q.as_deref()?,
                lift: p.lift,
            })
        })
        .collect::<Option<_>>()?;
    let with_object = placements.iter().any(|p| p.phase == Phase::Pick);
    let length = |drive: &mut Drive, b: &BasePose| drive.length(cx, task, &goal, b);
    let r = refine(cx, task, table_base, &holds, goal_xy, with_object, |b| {
        length(drive, b).is_finite()
    })?;
    let path = length(drive, &r.base);
    let gain = goal.distance(&table_base) - goal.distance(&r.base);
    for (i, (p, (q, residual, lift))) in placements.iter_mut().zip(r.arms).enumerate() {
        let arm_base_in_world = cx.arm_base_in_world(&r.base, lift);
        // The place of a common pose is served where the pick is: no drive in between.
        let path_length = if i == 0 { Some(path) } else { Some(0.0) };
        let (clearance, tolerance) = crate::report::safety_at(
            cx,
            task,
            p.phase,
            &r.base,
            lift,
            &p.hand_in_world,
            Some(&q),
            Some(task.safety.tolerance),
        );
        p.whole_body = Some(WholeBody {
            clearance,
            tolerance,
            base: r.base,
            lift,
            torso: cx.torso_at(lift),
            arm_base_in_world,
            hand_in_arm_base: arm_base_in_world.inverse() * p.hand_in_world,
            q,
            residual,
            gain,
            path_length,
            drive: None,
            steps: r.steps,
            stop: r.stop,
        });
    }
    Some(r.base)
}

#[cfg(test)]
mod unit {
    use super::*;
    use crate::QueryOptions;
    use crate::scene::Scene;
    use crate::testing::{BLOCK_ON_TABLE, fixture};

    #[test]
    fn the_whole_body_chain_is_the_base_pose_times_the_mount_times_the_arm() {
        // The descent reads the first three whole-body joints as the base pose (x, y, yaw):
        // check that against the composition of the base frame, the mount and the arm's FK.
        let f = fixture();
        let planner = f.planner(QueryOptions::default());
        let model = &f.robot.kinematics.mobile.as_ref().unwrap().model;
        let arm = &f.robot.kinematics.arm;
        let (mut wb, mut ad) = (model.new_data(), arm.new_data());
        let q = [0.3, -1.1, 0.4, -1.2, 0.7, -0.5, 0.9, 1.1];
        for (x, y, yaw) in [(0.0, 0.0, 0.0), (1.2, -0.7, 2.5), (-3.0, 0.4, -1.0)] {
            let base = BasePose::new(x, y, yaw);
            let mut z = vec![x, y, yaw];
            z.extend_from_slice(&q[..6]);
            let tcp = *forward_kinematics(model, &mut wb, &z);
            let arm_tcp = forward_kinematics(arm, &mut ad, &q[..6]).to_isometry();
            let want = planner.arm_base_in_world(&base, 0.0) * arm_tcp;
            assert!((tcp.pos - want.translation.vector).norm() < 1e-12);
            let (_, rot) = tcp.distance(&Pose::from_isometry(&want));
            assert!(rot < 1e-12);
        }
    }

    #[test]
    fn a_refined_pick_is_nearer_the_start_and_holds_the_hand() {
        let f = fixture();
        let planner = f.planner(QueryOptions::default());
        let scene = Scene::from_toml_str(BLOCK_ON_TABLE).unwrap();
        let plan = planner.plan(&scene);
        let pick = plan.pick.as_ref().unwrap();
        let w = pick.whole_body.as_ref().unwrap();
        assert!(w.gain > 0.0 && w.steps > 0, "{w:?}");
        assert!(scene.start.distance(&w.base) < scene.start.distance(&pick.base));
        // FK of the refined q from the refined base reproduces the hand in the world.
        let arm = &f.robot.kinematics.arm;
        let mut data = arm.new_data();
        let tcp = forward_kinematics(arm, &mut data, &w.q).to_isometry();
        let hand = planner.arm_base_in_world(&w.base, w.lift) * tcp;
        let dp = (hand.translation.vector - pick.hand_in_world.translation.vector).norm();
        assert!(dp < 1e-6, "{dp}");
        // A step more toward the start breaks one of the checks or loses the hand, which is why
        // the descent stopped where it did (it is not merely out of budget).
        assert_ne!(w.stop, WholeBodyStop::StepBudget);
    }
}
