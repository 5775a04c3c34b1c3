//! Levenberg–Marquardt inverse kinematics: converge onto a pose from a seed.
//!
//! Unlike [`rmrc`](crate::rmrc()), no path is followed: each iteration
//! takes the damped Gauss–Newton step `Δq = Jᵀ (J Jᵀ + μ I)⁻¹ e` for the
//! pose error `e` and adapts `μ` (halved after a step that lowers the error,
//! quadrupled and the step undone after one that does not), with joint
//! limits clamping every step. It is the final convergence of the table
//! generator's strategy ladder and, from random seeds, an IK independent of
//! the straight line.

use nalgebra::Vector6;

use crate::algorithm::{fill_jacobian, forward_kinematics, gram};
use crate::collision::{Contact, check_floor, check_self};
use crate::data::{Data, JointVec};
use crate::dls;
use crate::model::{MAX_DOF, Model};
use crate::rmrc::{Outcome, Stop, clamp_into_limits};
use crate::spatial::{Pose, pose_error};

/// Levenberg–Marquardt settings. Lengths in metres, angles in radians.
#[derive(Clone, Debug, PartialEq)]
pub struct LmOptions {
    /// Position tolerance (m). Default 1e-4.
    pub tol_pos: f64,
    /// Rotation tolerance (rad). Default 1e-3.
    pub tol_rot: f64,
    /// Iteration budget. Default 60.
    pub max_iters: u32,
    /// Initial damping μ (m²). Default 1e-3.
    pub initial_damping: f64,
    /// Largest change of any joint in one iteration (rad or m). Default 0.5.
    pub max_joint_step: f64,
    /// Check the floor and self-collision at the solution. Default `true`.
    pub check_collisions: bool,
    /// Give up when this many iterations in a row lowered the squared pose
    /// error by less than 1 % of the best so far (a local minimum away from
    /// the target); 0, the default, runs to `max_iters`.
    pub stall_iters: u32,
    /// Hold a joint that sits at a limit out of an iteration whose step
    /// would push it further out, and solve that iteration with the other
    /// joints (an active set of the bound constraints). Without it the
    /// clamp cuts the pushing joint's share of the step and the other
    /// joints, which were solved assuming it moves, miss: LM stalls on the
    /// limit. Default `true`.
    pub hold_limits: bool,
    /// With `hold_limits`, on an arm of six joints or more: carry the held joints over from one
    /// iteration to the next while they sit at their limits, and let one go when its
    /// multiplier says the problem solved without it would move it back inside (the sign of
    /// `j_k · (J Jᵀ + μI)⁻¹ e` over the other columns: the gradient of `|J Δq − e|² + μ|Δq|²`
    /// along joint `k` at that step), as an active-set method does. A joint resting on its
    /// limit then costs one solve per iteration, not the free solve that finds it pushing out
    /// and the solve without it. `false`: the held joints are those the free step of each
    /// iteration pushes out. Default `true`.
    pub warm_holds: bool,
}

impl Default for LmOptions {
    fn default() -> Self {
        Self {
            tol_pos: 1e-4,
            tol_rot: 1e-3,
            max_iters: 60,
            initial_damping: 1e-3,
            max_joint_step: 0.5,
            check_collisions: true,
            stall_iters: 0,
            hold_limits: true,
            warm_holds: true,
        }
    }
}

/// The damped step of [`crate::dls`] with damping `μ` for the Gram matrix `g` of the
/// columns not in the bit set `held`, which get no motion; `None` when the damped matrix is
/// not positive definite. Beside the step, for n ≥ 6, every column's `j_k · (G + μI)⁻¹ e`:
/// for a held joint, the sign of the gradient of `|J Δq − e|² + μ|Δq|²` along it at the
/// step (its multiplier), which says whether freeing it would move it; for n < 6, the step.
#[inline]
fn damped_step(
    model: &Model,
    data: &Data,
    g: nalgebra::Matrix6<f64>,
    mu: f64,
    e: &Vector6<f64>,
    held: u32,
) -> Option<([f64; MAX_DOF], [f64; MAX_DOF])> {
    let n = model.dof();
    let ch = dls::damped_factor(g, n, mu)?;
    let mut dq = [0.0; MAX_DOF];
    if n >= 6 {
        let y = ch.solve(e);
        let mut want = [0.0; MAX_DOF];
        for k in 0..n {
            want[k] = data.jac.fixed_view::<6, 1>(0, k).dot(&y);
            if held & (1 << k) == 0 {
                dq[k] = want[k];
            }
        }
        Some((dq, want))
    } else {
        dls::damped_step(data, n, &ch, e, held, &mut dq[..n]);
        Some((dq, dq))
    }
}

/// The bit set of the joints at a limit that `dq` pushes further out.
#[inline]
fn pushing_out(model: &Model, q: &[f64], dq: &[f64; MAX_DOF]) -> u32 {
    let mut held = 0;
    for (k, jt) in model.joints.iter().enumerate() {
        if (dq[k] < 0.0 && q[k] <= jt.lower) || (dq[k] > 0.0 && q[k] >= jt.upper) {
            held |= 1 << k;
        }
    }
    held
}

/// The bit set of the joints that sit at a limit.
#[inline]
fn at_limit(model: &Model, q: &[f64]) -> u32 {
    let mut at = 0;
    for (k, jt) in model.joints.iter().enumerate() {
        if q[k] <= jt.lower || q[k] >= jt.upper {
            at |= 1 << k;
        }
    }
    at
}

/// Of the joints in `held` (each at a limit), those whose multiplier `want` (from
/// [`damped_step`]) points back inside their limits.
#[inline]
fn pulling_in(model: &Model, q: &[f64], want: &[f64; MAX_DOF], held: u32) -> u32 {
    let mut release = 0;
    for (k, jt) in model.joints.iter().enumerate() {
        if held & (1 << k) != 0
            && ((want[k] > 0.0 && q[k] <= jt.lower) || (want[k] < 0.0 && q[k] >= jt.upper))
        {
            release |= 1 << k;
        }
    }
    release
}

/// The Gram matrix of the Jacobian's columns not in the bit set `held`:
/// `J Jᵀ` over those columns for n ≥ 6, `Jᵀ J` with the held rows and
/// columns replaced by the identity's for n < 6.
fn gram_without(model: &Model, data: &Data, held: u32) -> nalgebra::Matrix6<f64> {
    let n = model.dof();
    let j = &data.jac;
    if n >= 6 {
        // The upper triangle, column by column, then mirrored: 21 products a column, not the
        // 36 of an outer product.
        let mut u = [0.0; 21];
        for k in 0..n {
            if held & (1 << k) == 0 {
                let c = j.fixed_view::<6, 1>(0, k);
                let mut i = 0;
                for a in 0..6 {
                    for b in a..6 {
                        u[i] += c[a] * c[b];
                        i += 1;
                    }
                }
            }
        }
        let mut g = nalgebra::Matrix6::zeros();
        let mut i = 0;
        for a in 0..6 {
            for b in a..6 {
                g[(a, b)] = u[i];
                g[(b, a)] = u[i];
                i += 1;
            }
        }
        g
    } else {
        let mut g = gram(model, data);
        for k in 0..n {
            if held & (1 << k) != 0 {
                for i in 0..6 {
                    g[(i, k)] = 0.0;
                    g[(k, i)] = 0.0;
                }
                g[(k, k)] = 1.0;
            }
        }
        g
    }
}

/// Converges from `q_seed` onto `target` (the TCP pose in the base frame).
///
/// Returns an [`Outcome`]: `Reached` when within tolerance, limits and free
/// of collisions at the solution; `FloorCollision` / `SelfCollision` when the
/// converged configuration collides; `JointLimit` or `NotConverged`
/// otherwise. `min_manipulability` is the manipulability at the result; the
/// path in between is not checked (there is none to execute). No allocation.
pub fn levenberg_marquardt(
    model: &Model,
    data: &mut Data,
    q_seed: &[f64],
    target: &Pose,
    opts: &LmOptions,
) -> Outcome {
    let n = model.dof();
    let mut q = JointVec::from_slice(q_seed);
    clamp_into_limits(model, &mut q);
    forward_kinematics(model, data, &q);
    fill_jacobian(model, data);
    let mut e = pose_error(&target.pos, &target.rot, &data.tcp);
    let cost = |e: &Vector6<f64>| e.norm_squared();
    let mut c = cost(&e);
    let mut mu = opts.initial_damping;
    let mut trial = q;
    let mut iters = 0;
    let mut clamped_any = false;
    let mut stop = Stop::NotConverged;
    let mut best = c;
    let mut since_best = 0;
    // Whether the body frames in `data` are those of `q`.
    let mut bodies_at_q = true;
    // The joints the last iteration held at their limits.
    let mut held = 0u32;
    while iters < opts.max_iters {
        let (ep, er) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
        if ep <= opts.tol_pos && er <= opts.tol_rot {
            stop = Stop::Reached;
            break;
        }
        if opts.stall_iters > 0 {
            if c < 0.99 * best {
                best = c;
                since_best = 0;
            } else {
                since_best += 1;
                if since_best > opts.stall_iters {
                    break;
                }
            }
        }
        iters += 1;
        // The joints held last iteration that still sit at their limit are held again first
        // (an active set carried over), so that a joint resting on its limit costs one solve.
        let warm = if opts.hold_limits && opts.warm_holds && n >= 6 {
            held & at_limit(model, &q)
        } else {
            0
        };
        let g = if warm == 0 {
            gram(model, data)
        } else {
            gram_without(model, data, warm)
        };
        let Some((mut dq, want)) = damped_step(model, data, g, mu, &e, warm) else {
            mu *= 4.0;
            continue;
        };
        held = warm;
        if opts.hold_limits {
            // Held joints the solution would turn back inside are let go (the sign of their
            // multiplier), free joints it pushes out are held.
            let next = (warm & !pulling_in(model, &q, &want, warm)) | pushing_out(model, &q, &dq);
            if next != warm {
                let g = gram_without(model, data, next);
                let Some((d, _)) = damped_step(model, data, g, mu, &e, next) else {
                    mu *= 4.0;
                    continue;
                };
                dq = d;
                held = next;
            }
        }
        let s = dls::step_scale(&dq[..n], opts.max_joint_step);
        for k in 0..n {
            trial[k] = q[k] + dq[k] * s;
        }
        let clamped = clamp_into_limits(model, &mut trial);
        // Forward kinematics at the trial overwrites the bodies, axes and TCP
        // in `data` but not the Jacobian; a rejected trial only needs the TCP
        // at `q` back (the bodies are redone at the end if needed).
        let tcp_q = data.tcp;
        forward_kinematics(model, data, &trial);
        let e_new = pose_error(&target.pos, &target.rot, &data.tcp);
        let c_new = cost(&e_new);
        if c_new < c {
            q = trial;
            e = e_new;
            c = c_new;
            clamped_any |= clamped;
            mu = (mu * 0.5).max(1e-9);
            fill_jacobian(model, data);
            bodies_at_q = true;
        } else {
            data.tcp = tcp_q;
            bodies_at_q = false;
            mu *= 4.0;
            if mu > 1e3 {
                break;
            }
        }
    }
    if !bodies_at_q {
        forward_kinematics(model, data, &q);
        fill_jacobian(model, data);
    }
    if stop != Stop::Reached {
        let (ep, er) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
        if ep <= opts.tol_pos && er <= opts.tol_rot {
            stop = Stop::Reached;
        } else if clamped_any
            && model
                .joints
                .iter()
                .zip(q.iter())
                .any(|(jt, &v)| (v - jt.lower).abs() < 1e-9 || (v - jt.upper).abs() < 1e-9)
        {
            stop = Stop::JointLimit;
        }
    }
    // `data` holds FK and J at `q`.
    if stop == Stop::Reached && opts.check_collisions {
        if check_floor(model, data) != Contact::Free {
            stop = Stop::FloorCollision;
        } else if check_self(model, data) != Contact::Free {
            stop = Stop::SelfCollision;
        }
    }
    Outcome::at_rest(model, data, q, target, iters, stop)
}
