//! The centre of a spherical wrist, and whether the joints before the wrist can carry it to a
//! place: a necessary condition for a TCP pose, far cheaper to test than the pose itself.
//!
//! When the last three joints are revolute and their axes meet in one point `W` (the wrist
//! centre of the PR2's and TIAGo's arms), `W` is carried by the body
//! before the three, which all turn about axes through it, and it is fixed in the TCP frame, on
//! the last axis: a target TCP pose places it. Only the joints before the wrist move it, so a
//! target whose `W` they cannot reach within their limits is unreachable whatever the wrist does.
//!
//! Whether they can is three equations in `n − 3` unknowns, solved by damped least squares on the
//! position of `W` alone ([`SphericalWrist::reach`]): a joint at a limit that a step would push
//! further out is held for that step, as Levenberg–Marquardt's active set does, and collisions
//! are not looked at. One iteration is forward kinematics of those joints and a 3×3 solve, a
//! fraction of an iteration on the whole pose. A search that fails is evidence, not proof: a
//! caller says "unreachable" only after every one of a spread of starts failed.

use nalgebra::{Matrix3, Vector3};

use crate::algorithm::{forward_kinematics, forward_kinematics_prefix};
use crate::analytic::{Axis, GEOMETRY_TOL, meet};
use crate::data::{Data, JointVec};
use crate::dls::step_scale;
use crate::model::{MAX_DOF, Model};
use crate::rmrc::clamp_into_limits;
use crate::sample::{SplitMix64, random_configuration};
use crate::spatial::Pose;

/// The wrist centre of a chain whose last three joints form a spherical wrist (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct SphericalWrist {
    /// The joints before the wrist: `W` is fixed in `bodies[carried_by]`, moved by joints
    /// `0..carried_by`.
    carried_by: usize,
    /// `W` in the frame of that body (m).
    in_body: Vector3<f64>,
    /// `W` in the TCP frame (m).
    in_tcp: Vector3<f64>,
    /// The distance between where the first and the second wrist axis meet and where the second
    /// and the third do (m).
    gap: f64,
}

/// The settings of [`SphericalWrist::reach`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WristOptions {
    /// Distance of `W` from the place at which it counts as there (m). Default 1e-4.
    pub tol: f64,
    /// Iteration budget. Default 60.
    pub max_iters: u32,
    /// Give up after this many iterations in a row that lowered the squared distance by less
    /// than 1 % of the best so far. Default 8.
    pub stall_iters: u32,
    /// Largest change of any joint in one iteration (rad or m). Default 0.5.
    pub max_joint_step: f64,
}

impl Default for WristOptions {
    fn default() -> Self {
        Self {
            tol: 1e-4,
            max_iters: 60,
            stall_iters: 8,
            max_joint_step: 0.5,
        }
    }
}

/// What one [`SphericalWrist::reach`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WristReach {
    /// Whether `W` came within [`WristOptions::tol`] of the place.
    pub reached: bool,
    /// The configuration it ended at (the wrist's three joints as the start had them).
    pub q: JointVec,
    /// The distance of the centre from the place at the end (m).
    pub distance: f64,
    /// Iterations spent.
    pub iters: u32,
}

impl SphericalWrist {
    /// The spherical wrist of `model`: `None` unless it has four joints or more, the last three
    /// revolute, and each of them meets the next within [`GEOMETRY_TOL`](crate::analytic::GEOMETRY_TOL)
    /// in one point (no two consecutive ones parallel), at the zero pose and at a seeded
    /// configuration alike, the same point of the body before the wrist and of the TCP frame.
    pub fn of(model: &Model) -> Option<SphericalWrist> {
        let n = model.dof();
        if n < 4
            || !model.joints()[n - 3..]
                .iter()
                .all(|j| j.kind.is_rotational())
        {
            return None;
        }
        let mut data = model.new_data();
        let mut q0 = JointVec::zeros(n);
        clamp_into_limits(model, &mut q0);
        let mut rng = SplitMix64::new(0x0077_7269_7374); // "wrist"
        let q1 = JointVec::from_slice(&random_configuration(model, &mut rng, 1.0));
        let mut found: Option<SphericalWrist> = None;
        for q in [q0, q1] {
            forward_kinematics(model, &mut data, &q);
            let axis = |k: usize| Axis {
                w: data.axes[k].normalize(),
                p: data.bodies[k + 1].pos,
            };
            // Consecutive axes: the first and the last are in line at many a zero pose.
            let a = meet(&axis(n - 3), &axis(n - 2))?;
            let b = meet(&axis(n - 2), &axis(n - 1))?;
            let gap = (a - b).norm();
            if gap > GEOMETRY_TOL {
                return None;
            }
            let w = 0.5 * (a + b);
            let body = &data.bodies[n - 3];
            let wrist = SphericalWrist {
                carried_by: n - 3,
                in_body: body.rot.transpose() * (w - body.pos),
                in_tcp: data.tcp.rot.transpose() * (w - data.tcp.pos),
                gap,
            };
            match &found {
                None => found = Some(wrist),
                Some(f) => {
                    let moved = (f.in_body - wrist.in_body)
                        .norm()
                        .max((f.in_tcp - wrist.in_tcp).norm());
                    if moved > GEOMETRY_TOL {
                        return None;
                    }
                    found = Some(SphericalWrist {
                        gap: f.gap.max(gap),
                        ..f.clone()
                    });
                }
            }
        }
        found
    }

    /// The joints that move the wrist centre (those before the wrist).
    pub fn joints(&self) -> usize {
        self.carried_by
    }

    /// The wrist centre in the frame of the body that carries it, `bodies[joints()]` (m).
    pub fn in_body(&self) -> Vector3<f64> {
        self.in_body
    }

    /// The wrist centre in the TCP frame (m).
    pub fn in_tcp(&self) -> Vector3<f64> {
        self.in_tcp
    }

    /// The distance between where the first and the second wrist axis meet and where the second
    /// and the third do (m), at most [`GEOMETRY_TOL`](crate::analytic::GEOMETRY_TOL): the centre is
    /// their midpoint.
    pub fn gap(&self) -> f64 {
        self.gap
    }

    /// How far from where a target puts the centre it is at most when the TCP is within
    /// `tol_pos` (m) and `tol_rot` (rad) of that target: `tol_pos + tol_rot·|W|` (`W` in the TCP
    /// frame) and the axes' own [`gap`](Self::gap) (m).
    pub fn centre_tolerance(&self, tol_pos: f64, tol_rot: f64) -> f64 {
        tol_pos + tol_rot * self.in_tcp.norm() + self.gap
    }

    /// Where the wrist centre is when the TCP is at `tcp` (base frame, m).
    pub fn centre(&self, tcp: &Pose) -> Vector3<f64> {
        tcp.rot * self.in_tcp + tcp.pos
    }

    /// Where the wrist centre is at `q` (base frame, m); fills `data` for the joints before the
    /// wrist only.
    pub fn centre_at(&self, model: &Model, data: &mut Data, q: &[f64]) -> Vector3<f64> {
        let body = forward_kinematics_prefix(model, data, q, self.carried_by);
        body.rot * self.in_body + body.pos
    }

    /// Moves the joints before the wrist from `start` (clamped into the limits) so that the wrist
    /// centre comes to `place` (base frame, m): damped least squares on its position, a joint at
    /// a limit held out of a step that would push it further out, collisions not checked.
    pub fn reach(
        &self,
        model: &Model,
        data: &mut Data,
        start: &[f64],
        place: &Vector3<f64>,
        opts: &WristOptions,
    ) -> WristReach {
        let m = self.carried_by;
        let joints = model.joints();
        let mut q = JointVec::from_slice(start);
        clamp_into_limits(model, &mut q);
        let mut w = self.centre_at(model, data, &q);
        let mut e = place - w;
        let mut c = e.norm_squared();
        let (mut best, mut since_best) = (c, 0);
        let mut mu = 1e-3;
        let mut iters = 0;
        // The columns of the centre's Jacobian at `q`; a rejected trial leaves them.
        let mut cols = [Vector3::zeros(); MAX_DOF];
        let columns = |data: &Data, w: &Vector3<f64>, cols: &mut [Vector3<f64>; MAX_DOF]| {
            for (k, col) in cols[..m].iter_mut().enumerate() {
                *col = centre_column(model, data, k, w);
            }
        };
        columns(data, &w, &mut cols);
        while c.sqrt() > opts.tol && iters < opts.max_iters {
            if c < 0.99 * best {
                (best, since_best) = (c, 0);
            } else {
                since_best += 1;
                if since_best > opts.stall_iters {
                    break;
                }
            }
            iters += 1;
            // The step with the joints that would leave their limits held; holding one can
            // send another out, so twice more at most.
            let mut held = 0u32;
            let mut dq = [0.0; MAX_DOF];
            for _ in 0..3 {
                let mut g = Matrix3::identity() * mu;
                for (k, col) in cols[..m].iter().enumerate() {
                    if held & (1 << k) == 0 {
                        g += col * col.transpose();
                    }
                }
                let Some(y) = solve_spd3(&g, &e) else { break };
                let mut more = 0u32;
                for k in 0..m {
                    dq[k] = if held & (1 << k) == 0 {
                        cols[k].dot(&y)
                    } else {
                        0.0
                    };
                    let jt = &joints[k];
                    if (dq[k] < 0.0 && q[k] <= jt.lower) || (dq[k] > 0.0 && q[k] >= jt.upper) {
                        more |= 1 << k;
                    }
                }
                if more == 0 {
                    break;
                }
                held |= more;
            }
            let s = step_scale(&dq[..m], opts.max_joint_step);
            let mut trial = q;
            for k in 0..m {
                trial[k] = q[k] + dq[k] * s;
            }
            clamp_into_limits(model, &mut trial);
            let w_trial = self.centre_at(model, data, &trial);
            let e_trial = place - w_trial;
            let c_trial = e_trial.norm_squared();
            if c_trial < c {
                (q, w, e, c) = (trial, w_trial, e_trial, c_trial);
                columns(data, &w, &mut cols);
                mu = (mu * 0.5).max(1e-9);
            } else {
                mu *= 4.0;
                if mu > 1e3 {
                    break;
                }
            }
        }
        WristReach {
            reached: c.sqrt() <= opts.tol,
            q,
            distance: c.sqrt(),
            iters,
        }
    }

    /// Whether the wrist centre reaches `place` from any of `starts` ([`SphericalWrist::reach`]
    /// from each in turn until one does), and the iterations spent.
    pub fn reaches_from<'s>(
        &self,
        model: &Model,
        data: &mut Data,
        starts: impl IntoIterator<Item = &'s JointVec>,
        place: &Vector3<f64>,
        opts: &WristOptions,
    ) -> (bool, u32) {
        let mut iters = 0;
        for s in starts {
            let r = self.reach(model, data, s, place, opts);
            iters += r.iters;
            if r.reached {
                return (true, iters);
            }
        }
        (false, iters)
    }
}

/// Column `k` of the wrist centre's Jacobian (joint `k`, before the wrist) at the configuration
/// whose forward kinematics of the joints before the wrist `data` holds, `w` the centre there.
#[inline]
pub(crate) fn centre_column(
    model: &Model,
    data: &Data,
    k: usize,
    w: &Vector3<f64>,
) -> Vector3<f64> {
    let a = data.axes[k];
    if model.joints()[k].kind.is_rotational() {
        a.cross(&(w - data.bodies[k + 1].pos))
    } else {
        a
    }
}

/// `g⁻¹ b` for a symmetric positive definite 3×3 `g`, by its Cholesky factor; `None` when `g`
/// is not positive definite.
#[inline]
fn solve_spd3(g: &Matrix3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
    // Each pivot positive (and not NaN), or no factor.
    let positive = |d: f64| d > 0.0;
    if !positive(g[(0, 0)]) {
        return None;
    }
    let l00 = g[(0, 0)].sqrt();
    let l10 = g[(1, 0)] / l00;
    let l20 = g[(2, 0)] / l00;
    let d1 = g[(1, 1)] - l10 * l10;
    if !positive(d1) {
        return None;
    }
    let l11 = d1.sqrt();
    let l21 = (g[(2, 1)] - l20 * l10) / l11;
    let d2 = g[(2, 2)] - l20 * l20 - l21 * l21;
    if !positive(d2) {
        return None;
    }
    let l22 = d2.sqrt();
    // L y = b, then Lᵀ x = y.
    let y0 = b[0] / l00;
    let y1 = (b[1] - l10 * y0) / l11;
    let y2 = (b[2] - l20 * y0 - l21 * y1) / l22;
    let x2 = y2 / l22;
    let x1 = (y1 - l21 * x2) / l11;
    let x0 = (y0 - l10 * x1 - l20 * x2) / l00;
    Some(Vector3::new(x0, x1, x2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_3x3_solve_matches_lu_and_refuses_an_indefinite_matrix() {
        let mut rng = SplitMix64::new(5);
        for _ in 0..1000 {
            let a = Matrix3::from_fn(|_, _| rng.next_f64() - 0.5);
            let g = a * a.transpose() + Matrix3::identity() * 1e-3;
            let b = Vector3::new(rng.next_f64(), rng.next_f64() - 0.5, -rng.next_f64());
            let x = solve_spd3(&g, &b).expect("positive definite");
            let y = g.lu().solve(&b).expect("invertible");
            assert!((x - y).norm() <= 1e-9 * (1.0 + y.norm()), "{x} vs {y}");
        }
        let indefinite = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
        assert_eq!(solve_spd3(&indefinite, &Vector3::x()), None);
        assert_eq!(
            solve_spd3(&(Matrix3::identity() * f64::NAN), &Vector3::x()),
            None
        );
    }
}
