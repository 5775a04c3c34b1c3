//! The damped least-squares kernel every solver of this crate steps with: one
//! damped solve and one joint-step limit, shared by RMRC ([`rmrc`](crate::rmrc)),
//! Levenberg–Marquardt ([`ik`](crate::ik)) and the damped Newton of
//! [`newton`](crate::newton) (and so the global search of [`global`](crate::global)).
//!
//! With the Jacobian `J` (6 × n) of the last [`fill_jacobian`](crate::algorithm) call and
//! its Gram matrix `G` (`J Jᵀ` for n ≥ 6, `Jᵀ J` padded with the identity for n < 6), the
//! damped step for a task-space error `e` is
//!
//! * `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e` for n ≥ 6 (the minimum-norm step of a redundant arm),
//! * `Δq = (Jᵀ J + λ² I)⁻¹ Jᵀ e` for n < 6 (the least-squares step of an arm with too few
//!   joints to follow every direction),
//!
//! the same map `J⁺_λ` written the way that factors a matrix of size `min(n, 6)`.

use nalgebra::{Matrix6, Vector6};

use crate::algorithm::Chol6;
use crate::data::Data;

/// The Gram matrix `g` of an `n`-joint Jacobian with `lambda2` (λ², m²) added to the
/// diagonal of its `min(n, 6)` leading entries, factored; `None` when it is not positive
/// definite.
#[inline]
pub(crate) fn damped_factor(mut g: Matrix6<f64>, n: usize, lambda2: f64) -> Option<Chol6> {
    for i in 0..n.min(6) {
        g[(i, i)] += lambda2;
    }
    Chol6::new(&g)
}

/// The damped step `J⁺_λ e` (see the module doc) for the first `n` joints of the Jacobian
/// in `data`, from the factor `ch` of its damped Gram matrix, written to `dq[..n]`. The
/// joints in the bit set `held` get no motion; their columns must be left out of the Gram
/// matrix `ch` factors.
#[inline]
pub(crate) fn damped_step(
    data: &Data,
    n: usize,
    ch: &Chol6,
    e: &Vector6<f64>,
    held: u32,
    dq: &mut [f64],
) {
    let j = &data.jac;
    if n >= 6 {
        let y = ch.solve(e);
        for k in 0..n {
            dq[k] = if held & (1 << k) == 0 {
                j.fixed_view::<6, 1>(0, k).dot(&y)
            } else {
                0.0
            };
        }
    } else {
        let mut jte = Vector6::zeros();
        for k in 0..n {
            if held & (1 << k) == 0 {
                jte[k] = j.fixed_view::<6, 1>(0, k).dot(e);
            }
        }
        let x = ch.solve(&jte);
        dq[..n].copy_from_slice(&x.as_slice()[..n]);
    }
}

/// The factor that scales the joint step `dq` so that no joint moves more than
/// `max_step` (rad or m): 1 when none does.
#[inline]
pub(crate) fn step_scale(dq: &[f64], max_step: f64) -> f64 {
    let big = dq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if big > max_step { max_step / big } else { 1.0 }
}
