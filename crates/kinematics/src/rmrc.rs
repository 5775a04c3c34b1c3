//! Resolved motion rate control (RMRC) with manipulability-based
//! singularity recovery.
//!
//! The solver moves the TCP from the pose at a start configuration to a
//! target pose along a straight line in task space (linear in position,
//! geodesic in rotation), split into waypoints no longer than
//! [`RmrcOptions::max_step_pos`] / [`RmrcOptions::max_step_rot`]. Each
//! waypoint takes one damped-least-squares step (Whitney's RMRC with the
//! Nakamura–Hanafusa damping that grows as manipulability falls below
//! [`RmrcOptions::damping_threshold`]); at the end, the same update
//! converges onto the target until the pose error is within tolerance.
//! Joint limits clamp every step. The floor is checked at every step, self-
//! collision every [`RmrcOptions::self_check_every`] steps and at the end.
//!
//! When manipulability on the path falls below
//! [`RmrcOptions::singular_threshold`], or tracking stalls, and recovery is
//! on, the arm is first moved from the start configuration to a
//! configuration of locally maximal manipulability by gradient ascent
//! ([`maximize_manipulability`]), and the straight line is tried again from
//! there — the method of the grasp look-up table paper.
//!
//! In a sweep "unreachable" is data, so [`rmrc`] returns an [`Outcome`]
//! with the reason it stopped, never an error.

use nalgebra::Vector6;

use crate::algorithm::{
    fill_jacobian, forward_kinematics, gram, manipulability_gradient, manipulability_of,
};
use crate::collision::{Contact, check_floor, check_self};
use crate::data::{Data, JointVec};
use crate::dls;
use crate::model::{MAX_DOF, Model};
use crate::spatial::{Pose, exp_so3, log_so3, pose_error};

/// Solver settings. Lengths in metres, angles in radians.
#[derive(Clone, Debug, PartialEq)]
pub struct RmrcOptions {
    /// Largest TCP translation between two waypoints (m). Default 0.04.
    pub max_step_pos: f64,
    /// Largest TCP rotation between two waypoints (rad). Default 0.2.
    pub max_step_rot: f64,
    /// Position tolerance at the target (m). Default 1e-4.
    pub tol_pos: f64,
    /// Rotation tolerance at the target (rad). Default 1e-3.
    pub tol_rot: f64,
    /// Budget of damped-least-squares iterations for one straight line,
    /// waypoints and final convergence together. Default 120.
    pub max_steps: u32,
    /// Manipulability below which a waypoint counts as singular and the line
    /// is abandoned (units of `w`, see
    /// [`manipulability`](crate::manipulability)). Default 1e-4, which suits
    /// arms of about a metre's reach (a UR5 at its home has `w ≈ 0.07`).
    pub singular_threshold: f64,
    /// Largest damping factor λ (m). Default 0.04.
    pub damping: f64,
    /// Manipulability below which damping grows from 0 towards
    /// [`RmrcOptions::damping`]: `λ² = λ_max² (1 - (w/w0)²)`. Default 5e-3.
    pub damping_threshold: f64,
    /// Largest change of any joint in one iteration (rad or m). Default 0.3.
    pub max_joint_step: f64,
    /// Position lag behind the current waypoint that counts as a stall (m).
    /// Default 0.05.
    pub max_tracking_pos: f64,
    /// Rotation lag behind the current waypoint that counts as a stall (rad).
    /// Default 0.3.
    pub max_tracking_rot: f64,
    /// Try the manipulability recovery after a singular or stalled line.
    /// Default `true`.
    pub recovery: bool,
    /// Gradient-ascent iterations of the recovery. Default 30.
    pub recovery_iters: u32,
    /// Joint-space length of one recovery step (rad). Default 0.1.
    pub recovery_step: f64,
    /// Check the floor at every step. Default `true`.
    pub check_floor: bool,
    /// Check self-collision (see [`RmrcOptions::self_check_every`]).
    /// Default `true`.
    pub check_self: bool,
    /// Check self-collision every this many steps, and always at the final
    /// configuration. Default 4.
    pub self_check_every: u32,
}

impl Default for RmrcOptions {
    fn default() -> Self {
        Self {
            max_step_pos: 0.04,
            max_step_rot: 0.2,
            tol_pos: 1e-4,
            tol_rot: 1e-3,
            max_steps: 120,
            singular_threshold: 1e-4,
            damping: 0.04,
            damping_threshold: 5e-3,
            max_joint_step: 0.3,
            max_tracking_pos: 0.05,
            max_tracking_rot: 0.3,
            recovery: true,
            recovery_iters: 30,
            recovery_step: 0.1,
            check_floor: true,
            check_self: true,
            self_check_every: 4,
        }
    }
}

/// Why the solver stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stop {
    /// The target is reached within tolerance, within limits, collision-free.
    Reached,
    /// Tracking stalled with a joint at its limit.
    JointLimit,
    /// Manipulability fell below the singular threshold on the path.
    Singular,
    /// The arm would hit the floor on the path.
    FloorCollision,
    /// Two non-adjacent links would collide on the path.
    SelfCollision,
    /// The step budget ran out, or tracking stalled away from any limit.
    NotConverged,
}

impl Stop {
    /// The name used in grasp tables: `reached`, `joint_limit`, `singular`,
    /// `floor_collision`, `self_collision`, `not_converged`.
    pub fn as_str(self) -> &'static str {
        match self {
            Stop::Reached => "reached",
            Stop::JointLimit => "joint_limit",
            Stop::Singular => "singular",
            Stop::FloorCollision => "floor_collision",
            Stop::SelfCollision => "self_collision",
            Stop::NotConverged => "not_converged",
        }
    }

    /// Every value, in table order.
    pub const ALL: [Stop; 6] = [
        Stop::Reached,
        Stop::JointLimit,
        Stop::Singular,
        Stop::FloorCollision,
        Stop::SelfCollision,
        Stop::NotConverged,
    ];
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What one solve found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The final configuration (within limits); the solution when
    /// `converged`.
    pub q: JointVec,
    /// Whether the target was reached (`stop == Stop::Reached`).
    pub converged: bool,
    /// Damped-least-squares iterations and recovery steps spent, all attempts.
    pub steps: u32,
    /// Final position error (m).
    pub pos_err: f64,
    /// Final rotation error (rad).
    pub rot_err: f64,
    /// Manipulability at the final configuration.
    pub manipulability: f64,
    /// Smallest manipulability met on the path of the returned attempt.
    pub min_manipulability: f64,
    /// Whether the manipulability recovery was used for the returned attempt.
    pub recovered: bool,
    /// Why the solver stopped.
    pub stop: Stop,
}

impl Outcome {
    /// The outcome of a solver that follows no path (Levenberg–Marquardt, Newton) and stopped at
    /// `q` for `stop` after `steps` iterations: its residuals against `target` and its
    /// manipulability (also the path's least, there being no path), from `data`, which holds the
    /// forward kinematics and the Jacobian at `q`.
    pub fn at_rest(
        model: &Model,
        data: &Data,
        q: JointVec,
        target: &Pose,
        steps: u32,
        stop: Stop,
    ) -> Outcome {
        let (pos_err, rot_err) = data.tcp.distance(target);
        let w = manipulability_of(&gram(model, data)).0;
        Outcome {
            q,
            converged: stop == Stop::Reached,
            steps,
            pos_err,
            rot_err,
            manipulability: w,
            min_manipulability: w,
            recovered: false,
            stop,
        }
    }
}

/// Moves the TCP in a straight line from its pose at `q_start` to `target`
/// (the TCP pose in the base frame) and returns where it got. See the
/// [module documentation](self).
///
/// `q_start` is clamped into the joint limits first. Cost: about
/// `max(|Δp|/max_step_pos, |Δθ|/max_step_rot)` iterations plus a few to
/// converge, each one forward kinematics, a Jacobian and a 6×6 `L D Lᵀ`
/// solve; no allocation.
///
/// ```
/// use graspmap_kinematics::{forward_kinematics, rmrc, ChainSpec, Model, RmrcOptions, Stop};
/// let urdf = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5/ur5.urdf")).unwrap();
/// let model = Model::from_urdf_str(&urdf, &ChainSpec::new("base_link", "flange")).unwrap();
/// let mut data = model.new_data();
/// let goal = [0.3, -1.2, 1.4, -1.0, -1.2, 0.5];
/// let target = *forward_kinematics(&model, &mut data, &goal);
/// let home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0];
/// let out = rmrc(&model, &mut data, &home, &target, &RmrcOptions::default());
/// assert_eq!(out.stop, Stop::Reached);
/// assert!(out.pos_err < 1e-4 && out.rot_err < 1e-3);
/// ```
pub fn rmrc(
    model: &Model,
    data: &mut Data,
    q_start: &[f64],
    target: &Pose,
    opts: &RmrcOptions,
) -> Outcome {
    solve(model, data, q_start, target, opts, |data| {
        let mut q = JointVec::from_slice(q_start);
        clamp_into_limits(model, &mut q);
        let steps = maximize_manipulability(model, data, &mut q, opts);
        (q, steps)
    })
}

/// A start configuration with its manipulability recovery done ahead.
///
/// The recovery climbs from the start configuration whatever the target, so
/// a sweep that starts many solves from one configuration can climb once:
/// [`rmrc_from`] with an `RmrcStart` returns what [`rmrc`] returns from its
/// `q`, for the same options, steps included (the recovery's steps are
/// counted in every outcome that uses it, as a one-off solve counts them).
#[derive(Clone, Debug, PartialEq)]
pub struct RmrcStart {
    q: JointVec,
    recovered: JointVec,
    recovery_steps: u32,
}

impl RmrcStart {
    /// `q` clamped into the limits, and the configuration the recovery
    /// reaches from there with `opts` (used only if `opts.recovery`).
    pub fn new(model: &Model, q: &[f64], opts: &RmrcOptions) -> RmrcStart {
        let mut start = JointVec::from_slice(q);
        clamp_into_limits(model, &mut start);
        let mut recovered = start;
        let mut data = model.new_data();
        let recovery_steps = if opts.recovery {
            maximize_manipulability(model, &mut data, &mut recovered, opts)
        } else {
            0
        };
        RmrcStart {
            q: start,
            recovered,
            recovery_steps,
        }
    }

    /// The start configuration (within the limits).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// The configuration of locally maximal manipulability the recovery
    /// reaches from it.
    pub fn recovered(&self) -> &[f64] {
        &self.recovered
    }
}

/// [`rmrc`] from a start whose recovery is already done; `opts` must be the
/// options the start was made with.
pub fn rmrc_from(
    model: &Model,
    data: &mut Data,
    start: &RmrcStart,
    target: &Pose,
    opts: &RmrcOptions,
) -> Outcome {
    solve(model, data, &start.q, target, opts, |_| {
        (start.recovered, start.recovery_steps)
    })
}

/// The straight line, then, if it met a singularity or stalled, the
/// recovery (`recover` gives the configuration and the steps it took) and
/// the straight line again from there.
fn solve(
    model: &Model,
    data: &mut Data,
    q_start: &[f64],
    target: &Pose,
    opts: &RmrcOptions,
    recover: impl FnOnce(&mut Data) -> (JointVec, u32),
) -> Outcome {
    let mut steps = 0;
    let first = straight_line(model, data, q_start, target, opts, &mut steps);
    let retry = matches!(
        first.stop,
        Stop::Singular | Stop::NotConverged | Stop::JointLimit
    );
    if first.converged || !opts.recovery || !retry {
        return Outcome { steps, ..first };
    }
    let (q, recovery_steps) = recover(data);
    steps += recovery_steps;
    let mut second = straight_line(model, data, &q, target, opts, &mut steps);
    second.recovered = true;
    second.steps = steps;
    second
}

/// Clamps `q` into the model's joint limits.
pub fn clamp_into_limits(model: &Model, q: &mut [f64]) -> bool {
    let mut clamped = false;
    for (v, j) in q.iter_mut().zip(&model.joints) {
        let c = v.clamp(j.lower, j.upper);
        clamped |= c != *v;
        *v = c;
    }
    clamped
}

/// Gradient ascent on manipulability from `q` (updated in place), within
/// joint limits and stopping before any configuration that collides.
/// Returns the number of iterations spent.
///
/// Each iteration steps `recovery_step` (rad, joint space) along the
/// normalised gradient, halving the step until `w` increases; it stops at a
/// local maximum, when the step shrinks below 1e-4, or after
/// `recovery_iters` iterations.
pub fn maximize_manipulability(
    model: &Model,
    data: &mut Data,
    q: &mut JointVec,
    opts: &RmrcOptions,
) -> u32 {
    let n = model.dof();
    let mut grad = [0.0; MAX_DOF];
    let mut trial = *q;
    let mut step = opts.recovery_step;
    let mut iters = 0;
    for _ in 0..opts.recovery_iters {
        iters += 1;
        let w = manipulability_gradient(model, data, q, &mut grad[..n]);
        let gnorm = grad[..n].iter().map(|g| g * g).sum::<f64>().sqrt();
        if gnorm < 1e-12 {
            break;
        }
        let mut accepted = false;
        while step >= 1e-4 {
            for i in 0..n {
                trial[i] = q[i] + step * grad[i] / gnorm;
            }
            clamp_into_limits(model, &mut trial);
            forward_kinematics(model, data, &trial);
            let free = (!opts.check_floor || check_floor(model, data) == Contact::Free)
                && (!opts.check_self || check_self(model, data) == Contact::Free);
            fill_jacobian(model, data);
            let w_new = manipulability_of(&gram(model, data)).0;
            if free && w_new > w {
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            break;
        }
        *q = trial;
    }
    iters
}

/// One damped-least-squares step for error `e` from the Jacobian in `data`,
/// written to `dq`; returns the manipulability.
#[inline]
fn dls_step(
    model: &Model,
    data: &Data,
    e: &Vector6<f64>,
    opts: &RmrcOptions,
    dq: &mut [f64],
) -> f64 {
    let n = model.dof();
    let g = gram(model, data);
    let (w, ch) = manipulability_of(&g);
    let lambda2 = if w < opts.damping_threshold {
        let r = w / opts.damping_threshold;
        opts.damping * opts.damping * (1.0 - r * r)
    } else {
        0.0
    };
    // Reuse the undamped factor when no damping is needed.
    let ch = match ch {
        Some(ch) if lambda2 == 0.0 => ch,
        _ => match dls::damped_factor(g, n, lambda2 + 1e-12) {
            Some(c) => c,
            None => {
                dq.fill(0.0);
                return w;
            }
        },
    };
    dls::damped_step(data, n, &ch, e, 0, dq);
    let s = dls::step_scale(&dq[..n], opts.max_joint_step);
    if s < 1.0 {
        dq[..n].iter_mut().for_each(|v| *v *= s);
    }
    w
}

fn at_limit(model: &Model, q: &[f64]) -> bool {
    model
        .joints
        .iter()
        .zip(q)
        .any(|(j, &v)| (v - j.lower).abs() < 1e-9 || (v - j.upper).abs() < 1e-9)
}

/// One straight-line attempt.
fn straight_line(
    model: &Model,
    data: &mut Data,
    q_start: &[f64],
    target: &Pose,
    opts: &RmrcOptions,
    steps: &mut u32,
) -> Outcome {
    let n = model.dof();
    let mut q = JointVec::from_slice(q_start);
    clamp_into_limits(model, &mut q);
    let start = *forward_kinematics(model, data, &q);
    fill_jacobian(model, data);
    let dp = target.pos - start.pos;
    let dw = log_so3(&(target.rot * start.rot.transpose()));
    let waypoints = ((dp.norm() / opts.max_step_pos).ceil())
        .max((dw.norm() / opts.max_step_rot).ceil())
        .max(1.0) as u32;
    let mut min_w = f64::INFINITY;
    let mut dq = [0.0; MAX_DOF];
    let mut clamped_any = false;
    let mut best_err = f64::INFINITY;
    let mut since_best = 0;
    let mut iter = 0u32;
    // Waypoint k's rotation is exp(k·dw/N)·R_start: one product per
    // waypoint (each loop turn moves on by one) instead of an exponential.
    let step_rot = exp_so3(&(dw / waypoints as f64));
    let mut way_rot = start.rot;
    let stop = loop {
        let k = (iter + 1).min(waypoints);
        let on_path = iter + 1 < waypoints;
        let (pd, rd) = if k == waypoints {
            (target.pos, target.rot)
        } else {
            let s = k as f64 / waypoints as f64;
            way_rot = step_rot * way_rot;
            (start.pos + dp * s, way_rot)
        };
        let e = pose_error(&pd, &rd, &data.tcp);
        let (ep, er) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
        if k == waypoints {
            if ep <= opts.tol_pos && er <= opts.tol_rot {
                if opts.check_self && check_self(model, data) != Contact::Free {
                    break Stop::SelfCollision;
                }
                break Stop::Reached;
            }
            // Stall in the final convergence: no 1% gain in 12 iterations.
            let err = ep + er * 0.1;
            if err < 0.99 * best_err {
                best_err = err;
                since_best = 0;
            } else {
                since_best += 1;
                if since_best >= 12 {
                    break if clamped_any && at_limit(model, &q) {
                        Stop::JointLimit
                    } else {
                        Stop::NotConverged
                    };
                }
            }
        } else if ep > opts.max_tracking_pos + opts.max_step_pos
            || er > opts.max_tracking_rot + opts.max_step_rot
        {
            break if clamped_any && at_limit(model, &q) {
                Stop::JointLimit
            } else {
                Stop::NotConverged
            };
        }
        if iter >= opts.max_steps {
            break if clamped_any && at_limit(model, &q) {
                Stop::JointLimit
            } else {
                Stop::NotConverged
            };
        }
        let w = dls_step(model, data, &e, opts, &mut dq);
        min_w = min_w.min(w);
        if on_path && w < opts.singular_threshold {
            break Stop::Singular;
        }
        for i in 0..n {
            q[i] += dq[i];
        }
        clamped_any |= clamp_into_limits(model, &mut q);
        iter += 1;
        *steps += 1;
        forward_kinematics(model, data, &q);
        fill_jacobian(model, data);
        if opts.check_floor && check_floor(model, data) != Contact::Free {
            break Stop::FloorCollision;
        }
        if opts.check_self
            && opts.self_check_every > 0
            && iter.is_multiple_of(opts.self_check_every)
            && check_self(model, data) != Contact::Free
        {
            break Stop::SelfCollision;
        }
    };
    // `data` holds FK and J at `q`.
    let (pos_err, rot_err) = data.tcp.distance(target);
    let w_final = manipulability_of(&gram(model, data)).0;
    Outcome {
        q,
        converged: stop == Stop::Reached,
        steps: *steps,
        pos_err,
        rot_err,
        manipulability: w_final,
        min_manipulability: min_w.min(w_final),
        recovered: false,
        stop,
    }
}
