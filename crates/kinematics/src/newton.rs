//! Damped Newton inverse kinematics with null-space sampling.
//!
//! [`newton`] converges from a seed onto a target pose with damped Newton steps on the pose
//! error `e`, `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e` with a small fixed damping `λ²`, and a backtracking
//! line search that halves the step until the error falls. The joint limits are not enforced
//! while iterating but applied to the result, where a revolute joint may take a `2π` copy of
//! its angle: the iterate may pass a limit on the way to a solution on its other side.
//!
//! For a redundant arm (more than six joints), [`newton`] then moves along the self-motion
//! manifold, in the Jacobian's null space, each move followed by Newton steps back onto the
//! target: from a solution outside the joint limits, towards the limits it violates
//! ([`NewtonOptions::repair_iters`] moves); from one that still violates a limit or collides,
//! along the manifold one way and then the other, each step continuing the direction of the one
//! before ([`NewtonOptions::null_samples`] steps of [`NewtonOptions::null_step`]), until a
//! configuration within the limits and free of floor and self-collision turns up. For one
//! redundant joint the manifold is a curve, which this walks in both directions from the seed's
//! solution.
//!
//! It differs on purpose from [`levenberg_marquardt`](crate::levenberg_marquardt) (adaptive
//! damping, limits clamped at every step, no motion in the null space), the table generator's
//! polish: with seeds from all over the joint space ([`crate::global`]) it is an inverse
//! kinematics independent of the generator's.

use nalgebra::Vector6;

use crate::algorithm::{Chol6, fill_jacobian, forward_kinematics, gram};
use crate::collision::{Contact, check_floor, check_self};
use crate::data::{Data, JointVec};
use crate::dls;
use crate::model::{MAX_DOF, Model};
use crate::rmrc::{Outcome, Stop};
use crate::sample::SplitMix64;
use crate::spatial::{Pose, pose_error};

/// Settings of [`newton`]. Lengths in metres, angles in radians.
#[derive(Clone, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Position tolerance of a solution (m). Default 1e-4.
    pub tol_pos: f64,
    /// Rotation tolerance of a solution (rad). Default 1e-3.
    pub tol_rot: f64,
    /// Newton iterations of one convergence onto the target (from the seed, or back from a
    /// null-space step). Default 40.
    pub max_iters: u32,
    /// The damping `λ²` added to the diagonal of `J Jᵀ` (m²). Default 1e-6.
    pub damping: f64,
    /// Largest change of any joint in one step (rad or m). Default 0.5.
    pub max_joint_step: f64,
    /// Moves in the null space of a redundant arm towards the limits a solution violates, each
    /// followed by a convergence back onto the target. Default 8.
    pub repair_iters: u32,
    /// Steps along the self-motion manifold from a solution that violates a limit or collides,
    /// half each way (redundant arms only). Default 16.
    pub null_samples: u32,
    /// Length of one null-space step (rad or m, joint space). Default 1.0.
    pub null_step: f64,
    /// Check the floor and self-collision at a solution. Default `true`.
    pub check_collisions: bool,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            tol_pos: 1e-4,
            tol_rot: 1e-3,
            max_iters: 40,
            damping: 1e-6,
            max_joint_step: 0.5,
            repair_iters: 8,
            null_samples: 16,
            null_step: 1.0,
            check_collisions: true,
        }
    }
}

/// Converges from `q_seed` onto `target` (the TCP pose in the base frame) and, for a redundant
/// arm, searches the self-motion manifold for a valid solution. See the
/// [module documentation](self).
///
/// Returns an [`Outcome`]: `Reached` with a solution within tolerance (a tenth of it, so that
/// a re-check with other rounding passes), within the limits and, with
/// [`NewtonOptions::check_collisions`], free of floor and self-collision; otherwise the reason
/// of the last solution rejected (`JointLimit`, `FloorCollision`, `SelfCollision`), or
/// `NotConverged`. `steps` counts Newton iterations; `rng` draws the first direction along the manifold. No
/// allocation.
///
/// ```
/// use graspmap_kinematics::newton::{NewtonOptions, newton};
/// use graspmap_kinematics::sample::SplitMix64;
/// use graspmap_kinematics::{Stop, forward_kinematics};
/// use graspmap_robot::Robot;
/// let robot = Robot::from_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/panda"))?;
/// let model = &robot.arm;
/// let mut data = model.new_data();
/// let q = [0.3, 0.2, -0.4, -2.0, 0.3, 2.1, 0.5];
/// let target = *forward_kinematics(model, &mut data, &q);
/// let seed = [0.0, -0.5, 0.0, -2.2, 0.0, 1.7, 0.8];
/// let out = newton(model, &mut data, &seed, &target, &NewtonOptions::default(), &mut SplitMix64::new(1));
/// assert_eq!(out.stop, Stop::Reached);
/// let (dp, dr) = forward_kinematics(model, &mut data, &out.q).distance(&target);
/// assert!(dp <= 1e-5 && dr <= 1e-4 && model.within_limits(&out.q, 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn newton(
    model: &Model,
    data: &mut Data,
    q_seed: &[f64],
    target: &Pose,
    opts: &NewtonOptions,
    rng: &mut SplitMix64,
) -> Outcome {
    let mut q = JointVec::from_slice(q_seed);
    let mut steps = 0;
    let mut stop = Stop::NotConverged;
    if converge(model, data, &mut q, target, opts, &mut steps) {
        let mut candidate = q;
        match accept(model, data, &mut candidate, opts) {
            None => return outcome(model, data, candidate, target, steps, Stop::Reached),
            Some(s) => stop = s,
        }
        if model.dof() > 6 {
            if stop == Stop::JointLimit {
                let mut repaired = q;
                if repair(model, data, &mut repaired, target, opts, &mut steps) {
                    q = repaired;
                    let mut candidate = q;
                    match accept(model, data, &mut candidate, opts) {
                        None => {
                            return outcome(model, data, candidate, target, steps, Stop::Reached);
                        }
                        Some(s) => stop = s,
                    }
                }
            }
            // Along the self-motion manifold from q, one way then the other: each step along
            // the null space, continuing the previous step's direction.
            let per_side = opts.null_samples.div_ceil(2);
            let mut first: Option<[f64; MAX_DOF]> = None;
            for side in [1.0, -1.0] {
                let mut at = q;
                let mut along: [f64; MAX_DOF] = match first {
                    Some(d) => d.map(|v| side * v),
                    None => std::array::from_fn(|_| rng.uniform(-1.0, 1.0)),
                };
                for _ in 0..per_side {
                    let mut next = at;
                    let Some(d) = null_step(model, data, &mut next, &along, opts) else {
                        break;
                    };
                    if !converge(model, data, &mut next, target, opts, &mut steps) {
                        break;
                    }
                    first.get_or_insert(d);
                    along = d;
                    at = next;
                    let mut candidate = at;
                    match accept(model, data, &mut candidate, opts) {
                        None => {
                            return outcome(model, data, candidate, target, steps, Stop::Reached);
                        }
                        Some(s) => stop = s,
                    }
                }
            }
        }
    }
    outcome(model, data, q, target, steps, stop)
}

fn outcome(
    model: &Model,
    data: &mut Data,
    q: JointVec,
    target: &Pose,
    steps: u32,
    stop: Stop,
) -> Outcome {
    forward_kinematics(model, data, &q);
    fill_jacobian(model, data);
    Outcome::at_rest(model, data, q, target, steps, stop)
}

/// Newton steps from `q` onto the target until within a tenth of the tolerance (`true`), the
/// line search fails or the budget is spent (`false`).
fn converge(
    model: &Model,
    data: &mut Data,
    q: &mut JointVec,
    target: &Pose,
    opts: &NewtonOptions,
    steps: &mut u32,
) -> bool {
    let n = model.dof();
    forward_kinematics(model, data, q);
    let mut e = pose_error(&target.pos, &target.rot, &data.tcp);
    let mut cost = e.norm_squared();
    for _ in 0..opts.max_iters {
        let (ep, er) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
        if ep <= 0.1 * opts.tol_pos && er <= 0.1 * opts.tol_rot {
            return true;
        }
        *steps += 1;
        fill_jacobian(model, data);
        let Some(ch) = dls::damped_factor(gram(model, data), n, opts.damping) else {
            return false;
        };
        let mut dq = [0.0; MAX_DOF];
        dls::damped_step(data, n, &ch, &e, 0, &mut dq[..n]);
        let mut scale = dls::step_scale(&dq[..n], opts.max_joint_step);
        let mut accepted = false;
        let mut trial = *q;
        while scale > 1.0 / 64.0 {
            for k in 0..n {
                trial[k] = q[k] + scale * dq[k];
            }
            forward_kinematics(model, data, &trial);
            let e_new = pose_error(&target.pos, &target.rot, &data.tcp);
            let c_new = e_new.norm_squared();
            if c_new < cost {
                *q = trial;
                e = e_new;
                cost = c_new;
                accepted = true;
                break;
            }
            scale *= 0.5;
        }
        if !accepted {
            return false;
        }
    }
    let (ep, er) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
    ep <= 0.1 * opts.tol_pos && er <= 0.1 * opts.tol_rot
}

/// Moves `q` (on the target) towards the joint limits it violates, in the null space of the
/// Jacobian, converging back onto the target after each move; `true` when `q` ends within the
/// limits (revolute angles up to `2π` copies) and on the target.
fn repair(
    model: &Model,
    data: &mut Data,
    q: &mut JointVec,
    target: &Pose,
    opts: &NewtonOptions,
    steps: &mut u32,
) -> bool {
    let n = model.dof();
    for _ in 0..opts.repair_iters {
        let mut h = [0.0; MAX_DOF];
        let mut outside = false;
        for (k, j) in model.joints().iter().enumerate() {
            let v = nearest_copy(j, q[k]);
            if v < j.lower || v > j.upper {
                // Aim a little inside the range, at most a quarter of it.
                let inset = (0.25 * (j.upper - j.lower)).min(0.02);
                let aim = v.clamp(j.lower + inset, j.upper - inset);
                h[k] = aim - v;
                q[k] = v;
                outside = true;
            }
        }
        if !outside {
            return true;
        }
        forward_kinematics(model, data, q);
        fill_jacobian(model, data);
        let Some(ch) = dls::damped_factor(gram(model, data), n, opts.damping) else {
            return false;
        };
        project_out(model, data, &ch, &mut h);
        let big = h[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if big < 1e-9 {
            return false;
        }
        let scale = dls::step_scale(&h[..n], opts.max_joint_step);
        for k in 0..n {
            q[k] += scale * h[k];
        }
        if !converge(model, data, q, target, opts, steps) {
            return false;
        }
    }
    model
        .joints()
        .iter()
        .enumerate()
        .all(|(k, j)| (j.lower..=j.upper).contains(&nearest_copy(j, q[k])))
}

/// The `2π` copy of a revolute joint's angle `v` that is within its limits, or nearest them;
/// `v` itself for other joints.
fn nearest_copy(j: &crate::model::Joint, v: f64) -> f64 {
    if !(j.kind.is_rotational() && j.lower.is_finite() && j.upper.is_finite()) {
        return v;
    }
    if v >= j.lower && v <= j.upper {
        return v;
    }
    let tau = std::f64::consts::TAU;
    let up = v + ((j.lower - v) / tau).ceil() * tau;
    if up <= j.upper {
        return up;
    }
    // No copy inside: the one closest to the range.
    let below = up - tau;
    if (j.lower - below) < (up - j.upper) {
        below
    } else {
        up
    }
}

/// `h` minus its component in the row space of the Jacobian in `data` (whose damped Gram
/// matrix `ch` factors): `h − J⁺_λ J h` (the damped step of [`crate::dls`] for the task
/// motion `J h`), its projection onto the null space.
fn project_out(model: &Model, data: &Data, ch: &Chol6, h: &mut [f64; MAX_DOF]) {
    let n = model.dof();
    let mut jh = Vector6::zeros();
    for k in 0..n {
        jh += data.jac.fixed_view::<6, 1>(0, k) * h[k];
    }
    let mut along = [0.0; MAX_DOF];
    dls::damped_step(data, n, ch, &jh, 0, &mut along[..n]);
    for k in 0..n {
        h[k] -= along[k];
    }
}

/// A step of length `null_step` from `q` along `along` projected onto the null space of the
/// Jacobian at `q`; returns the unit direction taken, `None` when the projection vanishes.
fn null_step(
    model: &Model,
    data: &mut Data,
    q: &mut JointVec,
    along: &[f64; MAX_DOF],
    opts: &NewtonOptions,
) -> Option<[f64; MAX_DOF]> {
    let n = model.dof();
    forward_kinematics(model, data, q);
    fill_jacobian(model, data);
    let ch = dls::damped_factor(gram(model, data), n, opts.damping)?;
    let mut h = [0.0; MAX_DOF];
    h[..n].copy_from_slice(&along[..n]);
    project_out(model, data, &ch, &mut h);
    let norm = h[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm < 1e-9 {
        return None;
    }
    for v in h.iter_mut().take(n) {
        *v /= norm;
    }
    for k in 0..n {
        q[k] += h[k] * opts.null_step;
    }
    Some(h)
}

/// Brings `q` (on the target) into the joint limits through `2π` copies of revolute angles and
/// checks it: `None` when it is a valid solution, else why not. Leaves FK at `q` in `data`.
fn accept(model: &Model, data: &mut Data, q: &mut JointVec, opts: &NewtonOptions) -> Option<Stop> {
    for (k, j) in model.joints().iter().enumerate() {
        match j.copy_within_limits(q[k]) {
            Some(v) => q[k] = v,
            None => return Some(Stop::JointLimit),
        }
    }
    forward_kinematics(model, data, q);
    if opts.check_collisions {
        if check_floor(model, data) != Contact::Free {
            return Some(Stop::FloorCollision);
        }
        if check_self(model, data) != Contact::Free {
            return Some(Stop::SelfCollision);
        }
    }
    None
}
