//! The self-motion of an arm with a spherical wrist: every configuration that reaches a TCP pose,
//! walked along, the wrist solved in closed form at each step.
//!
//! With a spherical wrist ([`SphericalWrist`]) a target TCP pose fixes the wrist centre `W`, and
//! the joints before the wrist must carry `W` there. With four of them (the PR2's and TIAGo's
//! shoulder and elbow) those configurations form curves, one degree of freedom (the elbow
//! swinging about the shoulder–wrist line). Along them the wrist's three angles follow from the
//! orientation the target asks of them, in closed form (two solutions, the wrist flipped or not:
//! the subproblems of Paden and Kahan, as in [`analytic`](crate::analytic)). So every
//! configuration that reaches the target lies on those curves, and a walk along one of them
//! visits, at each step, the configurations of every wrist branch at that elbow position.
//!
//! [`SelfMotion::search`] walks from a configuration whose wrist centre is in place: a step along
//! the null space of the centre's 3×4 Jacobian, a Gauss–Newton correction back onto the curve,
//! until the curve closes, leaves the joint limits or is lost, in both directions. At each step
//! the caller is offered every wrist solution within the limits (the whole configuration) and
//! says whether it takes it (a collision check, say). A walk is a sampling of the curve, one step
//! of [`SelfMotionOptions::step`] apart: a window of valid configurations narrower than that can
//! be stepped over, so a walk that finds nothing is evidence, not proof. With three joints before
//! the wrist the curve is a point, and the search offers its wrist solutions only.

use nalgebra::{Matrix3, Vector3};

use crate::analytic::{Roots, angle_about, component, onto};
use crate::data::{Data, JointVec};
use crate::model::Model;
use crate::spatial::{Pose, axis_angle_matrix};
use crate::wrist::{SphericalWrist, centre_column};

/// The settings of [`SelfMotion::search`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelfMotionOptions {
    /// Length of a step along the curve in joint space (rad). Default 0.05.
    pub step: f64,
    /// Steps in each direction at most. Default 400.
    pub max_steps: u32,
    /// Distance of the wrist centre from its place within which the walk is on the curve (m).
    /// Default 1e-4.
    pub tol: f64,
}

impl Default for SelfMotionOptions {
    fn default() -> Self {
        Self {
            step: 0.05,
            max_steps: 400,
            tol: 1e-4,
        }
    }
}

/// What a [`SelfMotion::search`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SelfMotionWalk {
    /// The configuration the caller took, if any.
    pub found: Option<JointVec>,
    /// Points of the curve visited.
    pub steps: u32,
    /// Wrist solutions within the limits offered to the caller.
    pub offered: u32,
    /// Whether the walk came back to its start (the curve is a closed loop within the limits).
    pub closed: bool,
}

/// The self-motion of an arm with a spherical wrist (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct SelfMotion {
    wrist: SphericalWrist,
    /// The wrist's three axes in the frame of the body before the wrist, at the wrist's zero.
    axes: [Vector3<f64>; 3],
    /// The TCP's orientation in that frame at the wrist's zero.
    zero: Matrix3<f64>,
}

impl SelfMotion {
    /// The self-motion of `model`, whose wrist is `wrist`; `None` with more than four joints
    /// before the wrist (a curve of more than one dimension).
    pub fn new(model: &Model, wrist: &SphericalWrist) -> Option<SelfMotion> {
        let m = wrist.joints();
        if m > 4 || m + 3 != model.dof() {
            return None;
        }
        let mut rot = Matrix3::identity();
        let mut axes = [Vector3::zeros(); 3];
        for (k, j) in model.joints()[m..].iter().enumerate() {
            rot *= j.origin.rot;
            axes[k] = (rot * j.axis).normalize();
        }
        Some(SelfMotion {
            wrist: wrist.clone(),
            axes,
            zero: rot * model.tcp_offset.rot,
        })
    }

    /// The wrist.
    pub fn wrist(&self) -> &SphericalWrist {
        &self.wrist
    }

    /// The wrist angles that turn the TCP to `target`'s orientation with the body before the
    /// wrist at `body` (base frame): up to two, each in `(-π, π]`.
    pub fn wrist_angles(&self, body: &Pose, target: &Pose) -> ([[f64; 3]; 2], usize) {
        let [w5, w6, w7] = &self.axes;
        // R(w5, q5) R(w6, q6) R(w7, q7) = x.
        let x = body.rot.transpose() * target.rot * self.zero.transpose();
        let t = x * w7;
        let mut out = [[0.0; 3]; 2];
        let mut n = 0;
        let q6s = match component(w6, w7, w5, w5.dot(&t)) {
            Roots::Some(v, k) => (v, k),
            // The wrist's first and last axes in line with the middle one free: no such wrist.
            Roots::Free => ([0.0, 0.0], 1),
        };
        for &q6 in &q6s.0[..q6s.1] {
            let r6 = axis_angle_matrix(w6, q6);
            let q5 = match onto(w5, &(r6 * w7), &t) {
                Roots::Some(v, _) => v[0],
                // The first and last axes in line: only q5 + q7 matters.
                Roots::Free => 0.0,
            };
            let y = r6.transpose() * axis_angle_matrix(w5, q5).transpose() * x;
            let q7 = angle_about(w7, &y);
            out[n] = [q5, q6, q7];
            n += 1;
        }
        (out, n)
    }

    /// Walks the self-motion of `target` (the TCP pose in the base frame) from `start`, whose
    /// joints before the wrist put the centre near `target`'s (they are first corrected onto the
    /// curve; a start that does not converge there, or lies outside the limits, is not walked).
    /// At each step it offers `accept` the configuration of each wrist branch within the limits
    /// (with `data` free to use), until `accept` takes one. `seen` holds points of the curves
    /// walked before (the joints before the wrist): a start within two steps of one is not
    /// walked again, and this walk's points are added. No allocation but `seen`'s.
    pub fn search(
        &self,
        model: &Model,
        data: &mut Data,
        start: &[f64],
        target: &Pose,
        opts: &SelfMotionOptions,
        seen: &mut Vec<[f64; 4]>,
        accept: &mut dyn FnMut(&mut Data, &JointVec) -> bool,
    ) -> SelfMotionWalk {
        let m = self.wrist.joints();
        let place = self.wrist.centre(target);
        let mut walk = SelfMotionWalk::default();
        let pre = |q: &[f64]| {
            let mut p = [0.0; 4];
            p[..m].copy_from_slice(&q[..m]);
            p
        };
        // Distances between joint vectors, a continuous joint's difference taken modulo a turn.
        let joints = model.joints();
        let near = |a: &[f64; 4], b: &[f64; 4], d: f64| {
            (0..m)
                .map(|k| {
                    let x = a[k] - b[k];
                    let x = if joints[k].upper - joints[k].lower >= std::f64::consts::TAU {
                        x - std::f64::consts::TAU * (x / std::f64::consts::TAU).round()
                    } else {
                        x
                    };
                    x * x
                })
                .sum::<f64>()
                < d * d
        };
        let mut q0 = JointVec::from_slice(start);
        if !self.correct(model, data, &mut q0, &place, opts.tol) || !within(model, &q0, m) {
            return walk;
        }
        let p0 = pre(&q0);
        if seen.iter().any(|s| near(s, &p0, 2.0 * opts.step)) {
            return walk;
        }
        // `data` holds the joints before the wrist at q0 (from the correction); the null
        // direction is read before `accept` may overwrite it.
        let n0 = if m == 4 {
            self.null_direction(model, data)
        } else {
            None
        };
        if self.offer(model, data, &q0, target, &mut walk, accept) {
            return walk;
        }
        seen.push(p0);
        let Some(n0) = n0 else {
            return walk;
        };
        for sign in [1.0, -1.0] {
            let mut q = q0;
            // The null direction at `q`.
            let mut n_q = Some(n0);
            let mut dir = n0.map(|v| v * sign);
            for k in 0..opts.max_steps {
                if k > 0 {
                    let Some(n) = n_q else {
                        break;
                    };
                    // The same way along the curve as the last step.
                    dir = if dot4(&n, &dir) < 0.0 {
                        n.map(|v| -v)
                    } else {
                        n
                    };
                }
                let mut next = q;
                for i in 0..4 {
                    next[i] += opts.step * dir[i];
                }
                if !self.correct(model, data, &mut next, &place, opts.tol) {
                    break;
                }
                walk.steps += 1;
                q = next;
                let p = pre(&q);
                if !within(model, &q, m) {
                    break;
                }
                n_q = self.null_direction(model, data);
                if self.offer(model, data, &q, target, &mut walk, accept) {
                    seen.push(p);
                    return walk;
                }
                if k % 2 == 1 {
                    seen.push(p);
                }
                if k > 4 && near(&p, &p0, opts.step) {
                    walk.closed = true;
                    return walk;
                }
            }
        }
        walk
    }

    /// Offers `accept` each wrist solution within the limits with the joints before the wrist
    /// at `q`'s, whose forward kinematics `data` holds; whether one was taken (then in
    /// `walk.found`).
    fn offer(
        &self,
        model: &Model,
        data: &mut Data,
        q: &JointVec,
        target: &Pose,
        walk: &mut SelfMotionWalk,
        accept: &mut dyn FnMut(&mut Data, &JointVec) -> bool,
    ) -> bool {
        let m = self.wrist.joints();
        let body = data.bodies[m];
        let (sols, n) = self.wrist_angles(&body, target);
        let joints = model.joints();
        for s in &sols[..n] {
            let mut full = *q;
            let mut ok = true;
            for (k, &a) in s.iter().enumerate() {
                match joints[m + k].copy_within_limits(a) {
                    Some(v) => full[m + k] = v,
                    None => {
                        ok = false;
                        break;
                    }
                }
            }
            if ok {
                walk.offered += 1;
                if accept(data, &full) {
                    walk.found = Some(full);
                    return true;
                }
            }
        }
        false
    }

    /// The unit null vector of the centre's Jacobian over the four joints before the wrist, at
    /// the configuration whose forward kinematics of those joints `data` holds; `None` where the
    /// Jacobian loses rank.
    fn null_direction(&self, model: &Model, data: &Data) -> Option<[f64; 4]> {
        let body = &data.bodies[self.wrist.joints()];
        let w = body.rot * self.wrist.in_body() + body.pos;
        let c = self.columns(model, data, &w);
        // The generalised cross product: component i is (−1)^i det of the other three columns.
        let det = |a: &Vector3<f64>, b: &Vector3<f64>, d: &Vector3<f64>| a.dot(&b.cross(d));
        let n = [
            det(&c[1], &c[2], &c[3]),
            -det(&c[0], &c[2], &c[3]),
            det(&c[0], &c[1], &c[3]),
            -det(&c[0], &c[1], &c[2]),
        ];
        let norm = dot4(&n, &n).sqrt();
        (norm > 1e-9).then(|| n.map(|v| v / norm))
    }

    /// The centre's Jacobian columns over the joints before the wrist, from `data` after a
    /// prefix forward kinematics, `w` the centre.
    fn columns(&self, model: &Model, data: &Data, w: &Vector3<f64>) -> [Vector3<f64>; 4] {
        let mut c = [Vector3::zeros(); 4];
        for (k, col) in c.iter_mut().enumerate().take(self.wrist.joints()) {
            *col = centre_column(model, data, k, w);
        }
        c
    }

    /// Gauss–Newton on the centre's position (the minimum-norm step, three iterations at most)
    /// from `q`; whether it came within `tol` of `place`, and then `data` holds the forward
    /// kinematics of the joints before the wrist at `q`.
    fn correct(
        &self,
        model: &Model,
        data: &mut Data,
        q: &mut JointVec,
        place: &Vector3<f64>,
        tol: f64,
    ) -> bool {
        for _ in 0..3 {
            let w = self.wrist.centre_at(model, data, q);
            let e = place - w;
            if e.norm() <= tol {
                return true;
            }
            let c = self.columns(model, data, &w);
            let mut g = Matrix3::zeros();
            for col in &c {
                g += col * col.transpose();
            }
            let Some(inv) = g.try_inverse() else {
                return false;
            };
            let y = inv * e;
            for (k, col) in c.iter().enumerate() {
                q[k] += col.dot(&y);
            }
        }
        (place - self.wrist.centre_at(model, data, q)).norm() <= tol
    }
}

fn dot4(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Whether the first `m` joints of `q` are within their limits.
fn within(model: &Model, q: &JointVec, m: usize) -> bool {
    model.joints()[..m]
        .iter()
        .zip(q.iter())
        .all(|(j, &v)| v >= j.lower && v <= j.upper)
}
