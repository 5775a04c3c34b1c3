//! Closed-form inverse kinematics of 6R arms whose geometry admits it, every branch.
//!
//! [`AnalyticIk::new`] inspects a [`Model`]'s joint axes at `q = 0` — their directions and a
//! point of each in the base frame, from forward kinematics — and recognises two families
//! ([`Family`]):
//!
//! * [`Family::ParallelTriple`]: joints 2, 3 and 4 turn about parallel axes and the axes of
//!   joints 5 and 6 meet (the Universal Robots arms);
//! * [`Family::SphericalWrist`]: the axes of joints 4, 5 and 6 meet in one point and those of
//!   joints 2 and 3 are parallel (PUMA-like and most industrial 6R arms).
//!
//! Nothing is read from link names or DH tables: the link frames of the URDF may be any frames
//! (rotated, with non-zero origin `rpy`, joint zeros anywhere), since the solution works on the
//! product-of-exponentials form `FK(q) = e^[S₁]q₁ ⋯ e^[S₆]q₆ · M` whose screw axes `Sᵢ` and
//! zero-configuration TCP pose `M` come out of forward kinematics at `q = 0`.
//!
//! **Method.** Both families reduce to the subproblems of Paden and Kahan (rotation about one
//! axis taking a vector onto another; an angle from `a cos θ + b sin θ = c`):
//!
//! 1. joints 2–3 (or 2–4) keep every point's component along their common direction `w`, so a
//!    point that the target fixes — the wrist centre, or the meeting point of axes 5 and 6 —
//!    gives `q₁` from one such equation (two roots: shoulder left / right);
//! 2. the wrist angle `q₅` from the component along `w` (or along axis 4) of a direction the
//!    target fixes (two roots: wrist flipped or not);
//! 3. the remaining rotation, then the planar two-link problem of the parallel joints (two
//!    roots: elbow up / down).
//!
//! Hence up to 8 branches, returned by [`AnalyticIk::branches`] with every angle in `(-π, π]`,
//! without regard to the joint limits. [`AnalyticIk::solutions`] adds the `2π` copies of each
//! angle that lie within the joint limits (a UR joint has `±2π`, so most angles have two) and
//! drops branches with a joint that has no copy within its limits.
//!
//! **Singular targets.** Where a step's equation holds for every angle (wrist singular: axis 6
//! parallel to `w`, or axes 4 and 6 aligned; shoulder singular: the wrist point on axis 1), the
//! family of solutions is represented by [`FREE_SAMPLES`] values of the free angle spread over
//! the turn. A double root (elbow stretched, wrist point on the edge of its reach) is returned
//! once.
//!
//! **Limitations.** Only chains of six revolute (or continuous) joints in one of the two
//! families; [`NotAnalytic`] says why a model is not one. The geometry tests allow
//! [`GEOMETRY_TOL`] (rad for directions, m for distances); a chain that satisfies them only
//! approximately gets solutions whose forward kinematics misses the target by about that
//! much, so callers check the solutions' residuals. Targets beyond the exact workspace boundary
//! have no solution, even when a pose within a solver tolerance of them is reachable.

use nalgebra::{Matrix3, Vector3};

use crate::algorithm::forward_kinematics;
use crate::data::JointVec;
use crate::model::{JointKind, Model};
use crate::spatial::{Pose, axis_angle_matrix};

/// Tolerance of the geometry tests (rad between directions, m between lines).
pub const GEOMETRY_TOL: f64 = 1e-6;

/// Samples of a free angle at a singular target (spread over the turn, `0` first).
pub const FREE_SAMPLES: usize = 8;

/// The most branches [`AnalyticIk::branches`] returns: 8 regular ones, or `FREE_SAMPLES` per
/// free angle of a singular target.
pub const MAX_BRANCHES: usize = 2 * 2 * 2 * FREE_SAMPLES * 2;

/// The structure that makes a chain solvable in closed form. Joint numbers count from 1, as
/// in the module documentation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Family {
    /// Joints 2, 3 and 4 parallel, axes 5 and 6 meeting (the Universal Robots arms).
    ParallelTriple,
    /// Axes 4, 5 and 6 meeting in one point, axes 2 and 3 parallel.
    SphericalWrist,
}

impl Family {
    /// A short name: `parallel_triple` or `spherical_wrist`.
    pub fn as_str(self) -> &'static str {
        match self {
            Family::ParallelTriple => "parallel_triple",
            Family::SphericalWrist => "spherical_wrist",
        }
    }
}

/// Why a model has no closed-form inverse kinematics here.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NotAnalytic {
    /// The chain does not have six joints.
    #[error("the chain has {dof} joints, the closed forms need 6")]
    Dof {
        /// Its joint count.
        dof: usize,
    },
    /// A joint is prismatic.
    #[error("joint `{joint}` is prismatic, the closed forms need revolute joints")]
    Prismatic {
        /// The joint's name.
        joint: String,
    },
    /// The axes at `q = 0` fit neither family.
    #[error(
        "the joint axes fit no closed form: joints 2-4 are not parallel with axes 5 and 6 meeting, and axes 4-6 do not meet in a point with axes 2 and 3 parallel"
    )]
    Geometry,
}

/// The branches of one target: up to [`MAX_BRANCHES`] joint vectors, stored inline.
#[derive(Clone, Debug)]
pub struct Branches {
    q: [[f64; 6]; MAX_BRANCHES],
    len: usize,
}

impl Default for Branches {
    fn default() -> Self {
        Self {
            q: [[0.0; 6]; MAX_BRANCHES],
            len: 0,
        }
    }
}

impl Branches {
    /// The number of branches.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none (the target is out of reach of every branch).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The branches, joint values in radians in `(-π, π]`.
    pub fn iter(&self) -> impl Iterator<Item = &[f64; 6]> {
        self.q[..self.len].iter()
    }

    fn clear(&mut self) {
        self.len = 0;
    }

    fn push(&mut self, q: [f64; 6]) {
        if self.len < MAX_BRANCHES {
            self.q[self.len] = q.map(wrap);
            self.len += 1;
        }
    }
}

/// A joint axis at `q = 0`: unit direction and a point, in the base frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Axis {
    pub(crate) w: Vector3<f64>,
    pub(crate) p: Vector3<f64>,
}

/// The closed-form inverse kinematics of one model. Immutable, `Send + Sync`; build it once
/// per model with [`AnalyticIk::new`].
#[derive(Clone, Debug)]
pub struct AnalyticIk {
    family: Family,
    axes: [Axis; 6],
    /// `M⁻¹`, the inverse of the TCP pose at `q = 0`.
    m_inv: Pose,
    /// The common direction of the parallel joints.
    w: Vector3<f64>,
    /// `wᵢ · w` (±1) for the parallel joints, 0 for the others.
    sign: [f64; 6],
    /// The point the wrist step works on (the meeting point of axes 5 and 6, or the wrist
    /// centre), at `q = 0`.
    x0: Vector3<f64>,
    /// Its component along `w` from axis 1, which the parallel joints keep.
    delta: f64,
    /// The limits of each joint (rad).
    limits: [(f64, f64); 6],
}

impl AnalyticIk {
    /// Detects the family of `model` from its axes at `q = 0`.
    ///
    /// # Errors
    ///
    /// [`NotAnalytic`] when the model is no 6R chain of either family.
    ///
    /// ```
    /// use graspmap_kinematics::analytic::{AnalyticIk, Family};
    /// use graspmap_kinematics::forward_kinematics;
    /// use graspmap_robot::Robot;
    /// let robot = Robot::from_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5"))?;
    /// let ik = AnalyticIk::new(&robot.arm)?;
    /// assert_eq!(ik.family(), Family::ParallelTriple);
    /// let q = [0.3, -1.2, 1.4, -0.9, -1.3, 0.6];
    /// let mut data = robot.arm.new_data();
    /// let target = *forward_kinematics(&robot.arm, &mut data, &q);
    /// let branches = ik.branches(&target);
    /// assert!(branches.len() <= 8);
    /// assert!(branches.iter().any(|b| b.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9)));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(model: &Model) -> Result<AnalyticIk, NotAnalytic> {
        if model.dof() != 6 {
            return Err(NotAnalytic::Dof { dof: model.dof() });
        }
        if let Some(j) = model
            .joints()
            .iter()
            .find(|j| j.kind == JointKind::Prismatic)
        {
            return Err(NotAnalytic::Prismatic {
                joint: j.name.clone(),
            });
        }
        let mut data = model.new_data();
        let m = *forward_kinematics(model, &mut data, &[0.0; 6]);
        let axes: [Axis; 6] = std::array::from_fn(|i| Axis {
            w: data.axes[i].normalize(),
            p: data.bodies[i + 1].pos,
        });
        let limits = std::array::from_fn(|i| (model.joints()[i].lower, model.joints()[i].upper));
        let parallel = |a: usize, b: usize| axes[a].w.cross(&axes[b].w).norm() < GEOMETRY_TOL;
        let apart = |a: usize, b: usize| axes[a].w.cross(&axes[b].w).norm() > 1e-3;
        let build = |family, first: usize, count: usize, x0: Vector3<f64>| {
            let w = axes[first].w;
            let mut sign = [0.0; 6];
            for i in first..first + count {
                sign[i] = axes[i].w.dot(&w).signum();
            }
            AnalyticIk {
                family,
                axes,
                m_inv: m.inverse(),
                w,
                sign,
                x0,
                delta: (x0 - axes[0].p).dot(&w),
                limits,
            }
        };
        // The planar links between the parallel joints must have a length.
        let planar = |from: usize, to: &[Vector3<f64>]| {
            let w = axes[from].w;
            let mut prev = axes[from].p;
            to.iter().all(|x| {
                let d = x - prev;
                prev = *x;
                (d - w * w.dot(&d)).norm() > 1e-4
            })
        };
        if parallel(1, 2)
            && parallel(2, 3)
            && apart(0, 1)
            && apart(3, 4)
            && apart(4, 5)
            && let Some(x0) = meet(&axes[4], &axes[5])
            && planar(1, &[axes[2].p, axes[3].p])
        {
            return Ok(build(Family::ParallelTriple, 1, 3, x0));
        }
        if parallel(1, 2)
            && apart(0, 1)
            && apart(3, 4)
            && apart(4, 5)
            && let (Some(a), Some(b)) = (meet(&axes[3], &axes[4]), meet(&axes[4], &axes[5]))
            && (a - b).norm() < GEOMETRY_TOL
            && planar(1, &[axes[2].p, a])
        {
            return Ok(build(Family::SphericalWrist, 1, 2, a));
        }
        Err(NotAnalytic::Geometry)
    }

    /// The family detected.
    pub fn family(&self) -> Family {
        self.family
    }

    /// Every branch reaching `target` (the TCP pose in the base frame), each angle in
    /// `(-π, π]`, joint limits not applied. Empty when the target is out of reach. Cost: a few
    /// dozen 3×3 products per branch; no allocation.
    pub fn branches(&self, target: &Pose) -> Branches {
        let mut out = Branches::default();
        self.branches_into(target, &mut out);
        out
    }

    /// [`AnalyticIk::branches`] into `out` (cleared first).
    pub fn branches_into(&self, target: &Pose, out: &mut Branches) {
        out.clear();
        let g = target.mul(&self.m_inv);
        match self.family {
            Family::ParallelTriple => self.parallel_triple(&g, out),
            Family::SphericalWrist => self.spherical_wrist(&g, out),
        }
    }

    /// Every solution within the joint limits: each branch with every combination of the
    /// `2π` copies of its angles that lie within the limits (slack 1e-12 rad).
    pub fn solutions(&self, target: &Pose) -> Vec<JointVec> {
        let mut out = Vec::new();
        for b in self.branches(target).iter() {
            let copies: Vec<Vec<f64>> = (0..6).map(|i| self.copies(i, b[i])).collect();
            if copies.iter().any(Vec::is_empty) {
                continue;
            }
            let mut index = [0usize; 6];
            loop {
                let q: [f64; 6] = std::array::from_fn(|i| copies[i][index[i]]);
                out.push(JointVec::from_slice(&q));
                let mut i = 0;
                while i < 6 {
                    index[i] += 1;
                    if index[i] < copies[i].len() {
                        break;
                    }
                    index[i] = 0;
                    i += 1;
                }
                if i == 6 {
                    break;
                }
            }
        }
        out
    }

    /// The copy of branch `q` within the joint limits that is closest to zero in every joint,
    /// or `None` when a joint has no copy within its limits. Every copy has the same body
    /// placements, hence the same collisions.
    pub fn within_limits(&self, q: &[f64; 6]) -> Option<[f64; 6]> {
        let tau = std::f64::consts::TAU;
        let mut out = [0.0; 6];
        for i in 0..6 {
            let (lo, hi) = self.limits[i];
            if !(lo.is_finite() && hi.is_finite()) {
                out[i] = q[i];
                continue;
            }
            let (first, last) = copy_range(q[i], lo, hi);
            let mut best: Option<f64> = None;
            let mut k = first;
            while k <= last {
                let v = (q[i] + k * tau).clamp(lo, hi);
                if best.is_none_or(|b| v.abs() < b.abs()) {
                    best = Some(v);
                }
                k += 1.0;
            }
            out[i] = best?;
        }
        Some(out)
    }

    /// The values `a + 2πk` within the limits of joint `i`, ascending.
    fn copies(&self, i: usize, a: f64) -> Vec<f64> {
        let (lo, hi) = self.limits[i];
        if !(lo.is_finite() && hi.is_finite()) {
            return vec![a];
        }
        let (first, last) = copy_range(a, lo, hi);
        let mut out = Vec::new();
        let mut k = first;
        while k <= last {
            out.push((a + k * std::f64::consts::TAU).clamp(lo, hi));
            k += 1.0;
        }
        out
    }

    /// Joints 2–4 parallel, axes 5 and 6 meeting at `x0`.
    fn parallel_triple(&self, g: &Pose, out: &mut Branches) {
        let a = &self.axes;
        let w = self.w;
        // 1. q1: the meeting point of axes 5 and 6 is fixed in body 4, so its component along
        //    the turned w is the one at q = 0.
        let point = g.transform_point(&self.x0);
        let u6 = g.rot * a[5].w;
        for q1 in first_joint(&a[0], &w, &point, self.delta).iter() {
            let r1 = axis_angle_matrix(&a[0].w, q1);
            let x = r1.transpose() * g.rot;
            // 2. q5: axis 6's component along the turned w depends on q5 alone.
            let s = u6.dot(&(r1 * w));
            for q5 in component(&a[4].w, &a[5].w, &w, s).iter() {
                let r5 = axis_angle_matrix(&a[4].w, q5);
                // 3. q6 takes X^T w onto R5^T w about axis 6; free when both lie along it.
                let v = x.transpose() * w;
                let t = r5.transpose() * w;
                for q6 in onto(&a[5].w, &v, &t).iter() {
                    let r6 = axis_angle_matrix(&a[5].w, q6);
                    // The rotation left for the parallel joints, about w.
                    let y = x * r6.transpose() * r5.transpose();
                    let theta = angle_about(&w, &y);
                    // The point of axis 4 after joints 2 and 3.
                    let inv = |axis: &Axis, r: &Matrix3<f64>, p: &Vector3<f64>| {
                        axis.p + r.transpose() * (p - axis.p)
                    };
                    let p4 = inv(&a[4], &r5, &a[3].p);
                    let p4 = inv(&a[5], &r6, &p4);
                    let p4 = g.transform_point(&p4);
                    let p4 = inv(&a[0], &r1, &p4);
                    for (phi2, phi3) in planar(&w, &a[1].p, &a[2].p, &a[3].p, &p4).iter() {
                        let phi4 = theta - phi2 - phi3;
                        out.push([
                            q1,
                            self.sign[1] * phi2,
                            self.sign[2] * phi3,
                            self.sign[3] * phi4,
                            q5,
                            q6,
                        ]);
                    }
                }
            }
        }
    }

    /// Axes 4–6 meeting at the wrist centre `x0`, joints 2 and 3 parallel.
    fn spherical_wrist(&self, g: &Pose, out: &mut Branches) {
        let a = &self.axes;
        let w = self.w;
        let centre = g.transform_point(&self.x0);
        for q1 in first_joint(&a[0], &w, &centre, self.delta).iter() {
            let r1 = axis_angle_matrix(&a[0].w, q1);
            let local = a[0].p + r1.transpose() * (centre - a[0].p);
            for (phi2, phi3) in planar(&w, &a[1].p, &a[2].p, &self.x0, &local).iter() {
                let (q2, q3) = (self.sign[1] * phi2, self.sign[2] * phi3);
                let r123 = r1 * axis_angle_matrix(&a[1].w, q2) * axis_angle_matrix(&a[2].w, q3);
                let z = r123.transpose() * g.rot;
                // q5 from the component of axis 6 along axis 4, which joint 4 keeps.
                let s = a[3].w.dot(&(z * a[5].w));
                for q5 in component(&a[4].w, &a[5].w, &a[3].w, s).iter() {
                    let r5 = axis_angle_matrix(&a[4].w, q5);
                    for q4 in onto(&a[3].w, &(r5 * a[5].w), &(z * a[5].w)).iter() {
                        let r45 = axis_angle_matrix(&a[3].w, q4) * r5;
                        let e = perpendicular(&a[5].w);
                        let t = r45.transpose() * z * e;
                        for q6 in onto(&a[5].w, &e, &t).iter() {
                            out.push([q1, q2, q3, q4, q5, q6]);
                        }
                    }
                }
            }
        }
    }
}

/// The roots of one step: none, one or two angles, or a free angle (every angle is a root),
/// sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Roots {
    Some([f64; 2], usize),
    Free,
}

impl Roots {
    fn iter(self) -> impl Iterator<Item = f64> {
        let (values, n) = match self {
            Roots::Some(v, n) => (v, n),
            Roots::Free => ([0.0; 2], usize::MAX),
        };
        let free = n == usize::MAX;
        let count = if free { FREE_SAMPLES } else { n };
        (0..count).map(move |k| {
            if free {
                k as f64 * std::f64::consts::TAU / FREE_SAMPLES as f64
            } else {
                values[k]
            }
        })
    }
}

/// The angles θ with `a cos θ + b sin θ = c`: two, one (a double root, or `|c|` beyond
/// `√(a² + b²)` by rounding only), none, or every angle when `a = b = c = 0`.
fn cos_sin(a: f64, b: f64, c: f64) -> Roots {
    let r = a.hypot(b);
    let scale = r.max(c.abs()).max(1e-300);
    if r < 1e-12 * scale.max(1.0) {
        return if c.abs() < 1e-9 {
            Roots::Free
        } else {
            Roots::Some([0.0; 2], 0)
        };
    }
    let ratio = c / r;
    if ratio.abs() > 1.0 + 1e-9 {
        return Roots::Some([0.0; 2], 0);
    }
    let base = b.atan2(a);
    let half = ratio.clamp(-1.0, 1.0).acos();
    // Rounding splits a double root into two roots about 1e-8 apart: one root below 1e-7.
    if half < 1e-7 {
        Roots::Some([base, 0.0], 1)
    } else {
        Roots::Some([base + half, base - half], 2)
    }
}

/// The angles of `R(ω, θ) v` whose component along `u` is `s` (unit `ω`, `v`, `u`):
/// `u·R v = (u·v − (ω·u)(ω·v)) cos θ + u·(ω × v) sin θ + (ω·u)(ω·v)`.
pub(crate) fn component(omega: &Vector3<f64>, v: &Vector3<f64>, u: &Vector3<f64>, s: f64) -> Roots {
    let (ou, ov) = (omega.dot(u), omega.dot(v));
    cos_sin(u.dot(v) - ou * ov, u.dot(&omega.cross(v)), s - ou * ov)
}

/// The angle of joint 1 (axis `axis`) that gives `x − p₁` the component `delta` along
/// `R(ω₁, θ) w`.
fn first_joint(axis: &Axis, w: &Vector3<f64>, x: &Vector3<f64>, delta: f64) -> Roots {
    let d = x - axis.p;
    let o = axis.w;
    let (ow, od) = (o.dot(w), o.dot(&d));
    cos_sin(d.dot(w) - ow * od, d.dot(&o.cross(w)), delta - ow * od)
}

/// The angle of the rotation about unit `omega` that takes `v` onto `t` (Paden–Kahan
/// subproblem 1, on their projections onto the plane normal to `omega`); free when either
/// projection vanishes.
pub(crate) fn onto(omega: &Vector3<f64>, v: &Vector3<f64>, t: &Vector3<f64>) -> Roots {
    let vp = v - omega * omega.dot(v);
    let tp = t - omega * omega.dot(t);
    if vp.norm() < 1e-9 || tp.norm() < 1e-9 {
        return Roots::Free;
    }
    Roots::Some([omega.dot(&vp.cross(&tp)).atan2(vp.dot(&tp)), 0.0], 1)
}

/// The angle about unit `w` of a rotation `y` about `w`.
pub(crate) fn angle_about(w: &Vector3<f64>, y: &Matrix3<f64>) -> f64 {
    let e = perpendicular(w);
    let f = y * e;
    w.dot(&e.cross(&f)).atan2(e.dot(&f))
}

/// A unit vector perpendicular to unit `w`.
fn perpendicular(w: &Vector3<f64>) -> Vector3<f64> {
    let k = w.iamin();
    let mut e = Vector3::zeros();
    e[k] = 1.0;
    (e - w * w.dot(&e)).normalize()
}

/// The planar two-link problem of two parallel joints with common direction `w` through `p2`
/// and `p3`: the angles (φ₂, φ₃) about `w` that turn the point `x0` (about `p3` by φ₃, then
/// about `p2` by φ₂) onto `target`, in the plane normal to `w`.
fn planar(
    w: &Vector3<f64>,
    p2: &Vector3<f64>,
    p3: &Vector3<f64>,
    x0: &Vector3<f64>,
    target: &Vector3<f64>,
) -> PlanarRoots {
    let flat = |v: Vector3<f64>| v - w * w.dot(&v);
    let a = flat(p3 - p2);
    let b = flat(x0 - p3);
    let d = flat(target - p2);
    let mut out = PlanarRoots::default();
    let roots = cos_sin(
        a.dot(&b),
        a.dot(&w.cross(&b)),
        0.5 * (d.norm_squared() - a.norm_squared() - b.norm_squared()),
    );
    for phi3 in roots.iter() {
        let v = a + axis_angle_matrix(w, phi3) * b;
        if let Roots::Some([phi2, _], 1) = onto(w, &v, &d) {
            out.push((phi2, phi3));
        }
    }
    out
}

/// Up to `FREE_SAMPLES` solutions of [`planar`], inline.
#[derive(Clone, Copy, Debug, Default)]
struct PlanarRoots {
    v: [(f64, f64); FREE_SAMPLES],
    len: usize,
}

impl PlanarRoots {
    fn push(&mut self, v: (f64, f64)) {
        if self.len < FREE_SAMPLES {
            self.v[self.len] = v;
            self.len += 1;
        }
    }

    fn iter(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.v[..self.len].iter().copied()
    }
}

/// The point where two lines meet (within [`GEOMETRY_TOL`]), the midpoint of their closest
/// points; `None` for parallel or skew lines.
pub(crate) fn meet(a: &Axis, b: &Axis) -> Option<Vector3<f64>> {
    let n = a.w.cross(&b.w);
    let nn = n.norm_squared();
    if nn < 1e-12 {
        return None;
    }
    let d = b.p - a.p;
    if d.dot(&n).abs() / nn.sqrt() > GEOMETRY_TOL {
        return None;
    }
    // a.p + s a.w and b.p + t b.w closest: s = (d × b.w)·n / |n|², t = (d × a.w)·n / |n|².
    let s = d.cross(&b.w).dot(&n) / nn;
    let t = d.cross(&a.w).dot(&n) / nn;
    Some(0.5 * (a.p + a.w * s + b.p + b.w * t))
}

/// The first and last `k` (as floats) with `a + 2πk` within `[lo, hi]` (slack 1e-12 rad);
/// `first > last` when there is none.
fn copy_range(a: f64, lo: f64, hi: f64) -> (f64, f64) {
    let tau = std::f64::consts::TAU;
    let slack = 1e-12;
    (
        ((lo - slack - a) / tau).ceil(),
        ((hi + slack - a) / tau).floor(),
    )
}

/// `a` wrapped into `(-π, π]`.
fn wrap(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut v = a % tau;
    if v > std::f64::consts::PI {
        v -= tau;
    } else if v <= -std::f64::consts::PI {
        v += tau;
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roots(r: Roots) -> Vec<f64> {
        r.iter().collect()
    }

    #[test]
    fn cos_sin_has_two_one_or_no_roots() {
        // cos θ + sin θ = 1: θ = 0 and π/2.
        let mut r = roots(cos_sin(1.0, 1.0, 1.0));
        r.sort_by(f64::total_cmp);
        assert!((r[0] - 0.0).abs() < 1e-12 && (r[1] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // 3 cos θ + 4 sin θ = 5: the double root atan2(4, 3), once.
        let r = roots(cos_sin(3.0, 4.0, 5.0));
        assert_eq!(r.len(), 1);
        assert!((r[0] - 4f64.atan2(3.0)).abs() < 1e-12);
        assert!(roots(cos_sin(3.0, 4.0, 5.1)).is_empty());
        assert_eq!(cos_sin(0.0, 0.0, 0.0), Roots::Free);
        assert_eq!(roots(cos_sin(0.0, 0.0, 0.0)).len(), FREE_SAMPLES);
        assert!(roots(cos_sin(0.0, 0.0, 1.0)).is_empty());
        for &(a, b, c) in &[(0.3, -0.8, 0.5), (-1.0, 0.2, -0.9), (2.0, 0.0, -1.0)] {
            for t in roots(cos_sin(a, b, c)) {
                assert!(
                    (a * t.cos() + b * t.sin() - c).abs() < 1e-12,
                    "{a} {b} {c} {t}"
                );
            }
        }
    }

    #[test]
    fn onto_turns_one_vector_onto_the_other() {
        let omega = Vector3::new(0.2, -0.3, 0.9).normalize();
        let v = Vector3::new(1.0, 0.4, -0.2);
        for angle in [-3.0, -1.0, 0.0, 0.7, 3.1] {
            let t = axis_angle_matrix(&omega, angle) * v;
            let r = roots(onto(&omega, &v, &t));
            assert_eq!(r.len(), 1);
            assert!((wrap(r[0] - angle)).abs() < 1e-12, "{angle}: {r:?}");
        }
        assert_eq!(onto(&omega, &omega, &v), Roots::Free);
    }

    #[test]
    fn lines_meet_where_they_cross_and_not_when_skew() {
        let a = Axis {
            w: Vector3::x(),
            p: Vector3::new(0.0, 1.0, 2.0),
        };
        let b = Axis {
            w: Vector3::new(0.0, 1.0, 1.0).normalize(),
            p: Vector3::new(3.0, 0.0, 1.0),
        };
        let x = meet(&a, &b).unwrap();
        assert!((x - Vector3::new(3.0, 1.0, 2.0)).norm() < 1e-12);
        let skew = Axis {
            p: b.p + Vector3::new(0.0, 0.0, 1e-3),
            ..b
        };
        assert!(meet(&a, &skew).is_none());
        assert!(meet(&a, &a).is_none());
    }

    #[test]
    fn wrap_keeps_the_half_open_turn() {
        let pi = std::f64::consts::PI;
        assert_eq!(wrap(pi), pi);
        assert!((wrap(-pi) - pi).abs() < 1e-15);
        assert!((wrap(7.0) - (7.0 - 2.0 * pi)).abs() < 1e-12);
        assert!((wrap(-7.0) - (-7.0 + 2.0 * pi)).abs() < 1e-12);
    }
}
