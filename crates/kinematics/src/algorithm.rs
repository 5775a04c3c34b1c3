//! The kinematics algorithms: free functions over `(&Model, &mut Data)`.

use nalgebra::{Dyn, Matrix3, Matrix6, MatrixView, U1, U6, Vector3, Vector6};

use crate::data::Data;
use crate::model::{FastJoint, Joint, MAX_DOF, Model, OriginRot};
use crate::spatial::Pose;
use crate::trig::sin_cos_all;

/// The frame a Jacobian (or a twist) is expressed in.
///
/// Each Jacobian column is a twist `[v; ω]`: linear velocity (m/s per unit
/// joint velocity) on top, angular velocity (rad/s) below.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Frame {
    /// Base-frame axes, linear part the velocity of the TCP point
    /// (pinocchio's `LOCAL_WORLD_ALIGNED`). The solver works in this frame.
    #[default]
    BaseAligned,
    /// The spatial twist in the base frame: linear part the velocity of the
    /// point at the base origin moving with the TCP body (pinocchio's `WORLD`).
    Base,
    /// TCP-frame axes, linear part the velocity of the TCP point
    /// (pinocchio's `LOCAL`).
    Tcp,
}

/// Computes every body frame and the TCP pose for joint values `q`
/// (rad or m, in [`Model::joints`] order) and returns the TCP pose in the
/// base frame.
///
/// Cost: the sines and cosines of all joint values in one vectorised pass
/// (four lanes at a time, see the `trig` module), then two columns of the
/// parent's rotation turned for a joint whose axis is ±x, ±y or ±z of its
/// frame (with an origin rotation in multiples of π/2 as a column shuffle,
/// otherwise one 3×3 product), or two 3×3 products for a general axis; no
/// allocation. Panics if `q.len() != model.dof()`.
///
/// ```
/// use graspmap_kinematics::{forward_kinematics, ChainSpec, Model};
/// let urdf = r#"<robot name="r"><link name="a"/><link name="b"/><link name="t"/>
///   <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
///     <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
///   <joint name="f" type="fixed"><parent link="b"/><child link="t"/><origin xyz="0.5 0 0"/></joint>
/// </robot>"#;
/// let model = Model::from_urdf_str(urdf, &ChainSpec::new("a", "t")).unwrap();
/// let mut data = model.new_data();
/// let tcp = forward_kinematics(&model, &mut data, &[std::f64::consts::FRAC_PI_2]);
/// assert!((tcp.pos - nalgebra::Vector3::new(0.0, 0.5, 0.0)).norm() < 1e-12);
/// ```
pub fn forward_kinematics<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d Pose {
    assert_eq!(
        q.len(),
        model.dof(),
        "q has {} values, the model {} joints",
        q.len(),
        model.dof()
    );
    let p = forward_kinematics_prefix(model, data, q, model.joints.len());
    data.tcp = p.mul(&model.tcp_offset);
    &data.tcp
}

/// Forward kinematics of the first `count` joints of `q`: `data.bodies[..=count]` and
/// `data.axes[..count]` (the rest of `data` untouched); the last body's pose.
#[inline(always)]
pub(crate) fn forward_kinematics_prefix(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    count: usize,
) -> Pose {
    // The running pose stays in a local: reading it back from `data.bodies`
    // right after storing it stalled on store-to-load forwarding.
    let mut p = data.bodies[0];
    // All sines and cosines in one vectorised pass (prismatic joints' too,
    // unused): cheaper than a library call per joint.
    let (mut sin, mut cos) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
    sin_cos_all(&q[..count], &mut sin, &mut cos);
    for (i, j) in model.joints[..count].iter().enumerate() {
        let (next, axis) = match &j.fast {
            Some(f) => fast_joint(&p, j, f, q[i], sin[i], cos[i]),
            None => {
                let (rl, tl) = if j.kind.is_rotational() {
                    let (s, c) = (sin[i], cos[i]);
                    (j.r_a + j.r_b * s + j.r_c * (1.0 - c), j.origin.pos)
                } else {
                    (j.r_a, j.origin.pos + j.origin_axis * q[i])
                };
                let next = Pose {
                    rot: p.rot * rl,
                    pos: p.rot * tl + p.pos,
                };
                (next, p.rot * j.origin_axis)
            }
        };
        data.axes[i] = axis;
        data.bodies[i + 1] = next;
        p = next;
    }
    p
}

/// One joint of forward kinematics with its axis along a coordinate axis of
/// its frame: `M = P · O` (a column shuffle when `O` is a signed
/// permutation), then the rotation about `e_k` mixes two columns of `M`.
#[inline(always)]
fn fast_joint(
    p: &Pose,
    j: &Joint,
    f: &FastJoint,
    q: f64,
    sin_q: f64,
    cos_q: f64,
) -> (Pose, Vector3<f64>) {
    let m: [Vector3<f64>; 3] = match &f.origin {
        OriginRot::Permutation { perm, sign } => {
            // Selected by value, not by a run-time index into `p.rot`, which
            // would send the running pose through memory.
            let c = [
                p.rot.column(0).into_owned(),
                p.rot.column(1).into_owned(),
                p.rot.column(2).into_owned(),
            ];
            let pick = |r: u8| match r {
                0 => c[0],
                1 => c[1],
                _ => c[2],
            };
            [
                pick(perm[0]) * sign[0],
                pick(perm[1]) * sign[1],
                pick(perm[2]) * sign[2],
            ]
        }
        OriginRot::General(o) => {
            let m = p.rot * o;
            [
                m.column(0).into_owned(),
                m.column(1).into_owned(),
                m.column(2).into_owned(),
            ]
        }
    };
    let k = f.axis as usize;
    // By value, like the columns above: `m[k]` with a run-time `k` read the
    // columns back from the stack right after they were stored, and the
    // wide load stalled on store-to-load forwarding (a third of FK's samples).
    let [m0, m1, m2] = m;
    let axis = match k {
        0 => m0,
        1 => m1,
        _ => m2,
    } * f.axis_sign;
    let base = p.rot * j.origin.pos + p.pos;
    let next = if j.kind.is_rotational() {
        // sin(-q) = -sin q for an axis along a negative coordinate axis.
        let (s, c) = (f.axis_sign * sin_q, cos_q);
        let cols = match k {
            0 => [m0, m1 * c + m2 * s, m2 * c - m1 * s],
            1 => [m0 * c - m2 * s, m1, m0 * s + m2 * c],
            _ => [m0 * c + m1 * s, m1 * c - m0 * s, m2],
        };
        Pose {
            rot: Matrix3::from_columns(&cols),
            pos: base,
        }
    } else {
        Pose {
            rot: Matrix3::from_columns(&m),
            pos: base + axis * q,
        }
    };
    (next, axis)
}

/// The frame of link `link` (an index into [`Model::links`]) in the base
/// frame, from the last [`forward_kinematics`] call.
pub fn link_placement(model: &Model, data: &Data, link: usize) -> Pose {
    let l = &model.links[link];
    data.bodies[l.body].mul(&l.offset)
}

/// The tip link frame in the base frame, from the last [`forward_kinematics`] call.
pub fn tip_placement(model: &Model, data: &Data) -> Pose {
    data.bodies[model.dof()].mul(&model.tip_offset)
}

/// Fills the `BaseAligned` Jacobian from the body frames already in `data`.
#[inline]
pub(crate) fn fill_jacobian(model: &Model, data: &mut Data) {
    let pe = data.tcp.pos;
    for (i, j) in model.joints.iter().enumerate() {
        let z = data.axes[i];
        let (v, w) = if j.kind.is_rotational() {
            (z.cross(&(pe - data.bodies[i + 1].pos)), z)
        } else {
            (z, Vector3::zeros())
        };
        data.jac.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        data.jac.fixed_view_mut::<3, 1>(3, i).copy_from(&w);
    }
}

/// A view of the first `n` columns of the Jacobian in `data`.
pub type JacobianView<'d> = MatrixView<'d, f64, U6, Dyn, U1, U6>;

/// Computes forward kinematics and the geometric Jacobian of the TCP in
/// [`Frame::BaseAligned`] for `q`, and returns a 6×n view of it.
///
/// ```
/// use graspmap_kinematics::{jacobian, ChainSpec, Model};
/// let urdf = r#"<robot name="r"><link name="a"/><link name="b"/><link name="t"/>
///   <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
///     <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
///   <joint name="f" type="fixed"><parent link="b"/><child link="t"/><origin xyz="0.5 0 0"/></joint>
/// </robot>"#;
/// let model = Model::from_urdf_str(urdf, &ChainSpec::new("a", "t")).unwrap();
/// let mut data = model.new_data();
/// let j = jacobian(&model, &mut data, &[0.0]);
/// // Turning about z moves the tip at (0.5, 0, 0) along +y at 0.5 m/rad.
/// assert!((j[(1, 0)] - 0.5).abs() < 1e-12 && (j[(5, 0)] - 1.0).abs() < 1e-12);
/// ```
pub fn jacobian<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> JacobianView<'d> {
    forward_kinematics(model, data, q);
    fill_jacobian(model, data);
    data.jac.columns(0, model.dof())
}

/// The Jacobian of the TCP in `frame`, as a 6×[`MAX_DOF`] matrix whose
/// first `model.dof()` columns are used (the rest are zero).
pub fn jacobian_in(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    frame: Frame,
) -> nalgebra::SMatrix<f64, 6, MAX_DOF> {
    jacobian(model, data, q);
    let mut out = data.jac;
    let n = model.dof();
    match frame {
        Frame::BaseAligned => {}
        Frame::Base => {
            let p = data.tcp.pos;
            for c in 0..n {
                let v: Vector3<f64> = out.fixed_view::<3, 1>(0, c).into();
                let w: Vector3<f64> = out.fixed_view::<3, 1>(3, c).into();
                out.fixed_view_mut::<3, 1>(0, c)
                    .copy_from(&(v + p.cross(&w)));
            }
        }
        Frame::Tcp => {
            let rt = data.tcp.rot.transpose();
            for c in 0..n {
                let v: Vector3<f64> = out.fixed_view::<3, 1>(0, c).into();
                let w: Vector3<f64> = out.fixed_view::<3, 1>(3, c).into();
                out.fixed_view_mut::<3, 1>(0, c).copy_from(&(rt * v));
                out.fixed_view_mut::<3, 1>(3, c).copy_from(&(rt * w));
            }
        }
    }
    out
}

/// The Gram matrix of the Jacobian in `data`: `J Jᵀ` when `n ≥ 6`, else
/// `Jᵀ J` padded with the identity to 6×6 (same determinant).
#[inline]
pub(crate) fn gram(model: &Model, data: &Data) -> Matrix6<f64> {
    let n = model.dof();
    let j = &data.jac;
    // A fixed-size product of the columns in use, which the compiler unrolls and vectorises;
    // past eight joints the full one (the columns past n are zero, so it is exact).
    macro_rules! product {
        ($k:literal) => {{
            let jk = j.fixed_columns::<$k>(0);
            jk * jk.transpose()
        }};
    }
    if n >= 6 {
        match n {
            6 => product!(6),
            7 => product!(7),
            8 => product!(8),
            _ => j * j.transpose(),
        }
    } else {
        let mut g = Matrix6::identity();
        for a in 0..n {
            for b in a..n {
                let v = j.fixed_view::<6, 1>(0, a).dot(&j.fixed_view::<6, 1>(0, b));
                g[(a, b)] = v;
                g[(b, a)] = v;
            }
        }
        g
    }
}

/// The factorisation `A = L D Lᵀ` (`L` unit lower triangular, `D`
/// diagonal and positive) of a symmetric positive definite 6×6 matrix, on
/// the stack: a Cholesky factorisation without its square roots. Written
/// out because the solver factors one or two such matrices per iteration,
/// where a generic factorisation and solve cost more than the rest of the
/// step; the square roots of a plain Cholesky factor would sit on the
/// factorisation's dependency chain, one per column.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Chol6 {
    // The strictly lower triangle of L, row by row: L[i][k] (k < i) at
    // i (i - 1) / 2 + k. Packed so that zeroing it is a few stores, not a
    // call to memset.
    l: [f64; 15],
    d: [f64; 6],
    inv_d: [f64; 6],
}

/// The index of `L[i][k]`, `k < i`, in [`Chol6`]'s packed triangle.
#[inline(always)]
const fn tri(i: usize, k: usize) -> usize {
    i * (i - 1) / 2 + k
}

impl Chol6 {
    /// Factors the lower triangle of `a`; `None` unless positive definite.
    /// Always inlined: returned from a call, the 27-value factor would be
    /// copied through `memcpy`.
    #[inline(always)]
    pub(crate) fn new(a: &Matrix6<f64>) -> Option<Self> {
        let mut f = Self {
            l: [0.0; 15],
            d: [0.0; 6],
            inv_d: [0.0; 6],
        };
        // L[i][k] · D[k], kept to save a product per term.
        let mut ld = [0.0; 15];
        // One call per column with a constant index, so that every loop has
        // a constant trip count and unrolls, with constant offsets into the
        // packed triangles and no bounds checks (a loop over the columns kept
        // them).
        let ok = f.column(0, a, &mut ld)
            && f.column(1, a, &mut ld)
            && f.column(2, a, &mut ld)
            && f.column(3, a, &mut ld)
            && f.column(4, a, &mut ld)
            && f.column(5, a, &mut ld);
        ok.then_some(f)
    }

    /// Column `j` of the factorisation; `false` when the pivot is not
    /// positive.
    #[inline(always)]
    fn column(&mut self, j: usize, a: &Matrix6<f64>, ld: &mut [f64; 15]) -> bool {
        let mut dj = a[(j, j)];
        for k in 0..j {
            dj -= ld[tri(j, k)] * self.l[tri(j, k)];
        }
        if dj.is_nan() || dj <= 0.0 {
            return false;
        }
        let inv = 1.0 / dj;
        self.d[j] = dj;
        self.inv_d[j] = inv;
        for i in j + 1..6 {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= ld[tri(i, k)] * self.l[tri(j, k)];
            }
            ld[tri(i, j)] = s;
            self.l[tri(i, j)] = s * inv;
        }
        true
    }

    /// `sqrt(det A)`: the square root of the product of `D`.
    #[inline]
    pub(crate) fn sqrt_det(&self) -> f64 {
        self.d.iter().product::<f64>().sqrt()
    }

    /// Solves `A x = b`.
    #[inline]
    pub(crate) fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let l = &self.l;
        let mut y = [0.0; 6];
        for i in 0..6 {
            let mut s = b[i];
            for k in 0..i {
                s -= l[tri(i, k)] * y[k];
            }
            y[i] = s;
        }
        let mut x = [0.0; 6];
        for i in (0..6).rev() {
            let mut s = y[i] * self.inv_d[i];
            for k in i + 1..6 {
                s -= l[tri(k, i)] * x[k];
            }
            x[i] = s;
        }
        Vector6::from(x)
    }

    /// `A⁻¹`.
    pub(crate) fn inverse(&self) -> Matrix6<f64> {
        let mut inv = Matrix6::zeros();
        for c in 0..6 {
            let mut e = Vector6::zeros();
            e[c] = 1.0;
            inv.set_column(c, &self.solve(&e));
        }
        inv
    }
}

/// Manipulability from a Gram matrix: `sqrt(det G)`, 0 when it is not
/// positive definite. Always inlined, like [`Chol6::new`], so that the
/// factor is built where the caller keeps it.
#[inline(always)]
pub(crate) fn manipulability_of(g: &Matrix6<f64>) -> (f64, Option<Chol6>) {
    match Chol6::new(g) {
        Some(ch) => (ch.sqrt_det().abs(), Some(ch)),
        None => (0.0, None),
    }
}

/// Yoshikawa's manipulability of the TCP at `q`: `w = sqrt(det(J Jᵀ))` for
/// `n ≥ 6` joints, `sqrt(det(Jᵀ J))` for fewer, with `J` in
/// [`Frame::BaseAligned`] (translational rows in m/rad or m/m, rotational
/// rows in rad/rad, so `w` depends on the length unit). Zero at a
/// singularity.
pub fn manipulability(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    jacobian(model, data, q);
    manipulability_of(&gram(model, data)).0
}

/// The manipulability `w` at `q` and its gradient `∂w/∂q` (written to
/// `grad`, length `model.dof()`), from the analytic derivative of the
/// geometric Jacobian: `∂w/∂q_k = w · ⟨G⁻¹ J, ∂J/∂q_k⟩` (`n ≥ 6`) or
/// `w · ⟨J (JᵀJ)⁻¹, ∂J/∂q_k⟩` (`n < 6`).
///
/// At a singularity (`w = 0`) the gradient of `w` does not exist; then the
/// function returns 0 and the gradient of `sqrt(det(G + ε I))` with
/// `ε = 1e-10`, which points away from the singularity where one can.
/// Cost: O(n²) cross products after one Jacobian; no allocation.
pub fn manipulability_gradient(model: &Model, data: &mut Data, q: &[f64], grad: &mut [f64]) -> f64 {
    assert_eq!(grad.len(), model.dof());
    jacobian(model, data, q);
    let n = model.dof();
    let g = gram(model, data);
    let (w, ch) = manipulability_of(&g);
    let (w_used, ch) = match ch {
        Some(ch) if w > 0.0 => (w, ch),
        _ => {
            let ge = g + Matrix6::identity() * 1e-10;
            let (we, che) = manipulability_of(&ge);
            match che {
                Some(c) => (we, c),
                None => {
                    grad.fill(0.0);
                    return 0.0;
                }
            }
        }
    };
    // M = G⁻¹ J (n ≥ 6) or J B⁻¹ (n < 6), 6×n.
    let mut m = data.jac;
    if n >= 6 {
        for c in 0..n {
            let col: Vector6<f64> = data.jac.fixed_view::<6, 1>(0, c).into();
            m.fixed_view_mut::<6, 1>(0, c).copy_from(&ch.solve(&col));
        }
    } else {
        let binv = ch.inverse();
        for c in 0..n {
            let mut col = Vector6::zeros();
            for d in 0..n {
                col += data.jac.fixed_view::<6, 1>(0, d) * binv[(d, c)];
            }
            m.fixed_view_mut::<6, 1>(0, c).copy_from(&col);
        }
    }
    let pe = data.tcp.pos;
    for k in 0..n {
        let rot_k = model.joints[k].kind.is_rotational();
        let zk = data.axes[k];
        let jv_k: Vector3<f64> = data.jac.fixed_view::<3, 1>(0, k).into();
        let mut s = 0.0;
        for jj in 0..n {
            let zj = data.axes[jj];
            let mv: Vector3<f64> = m.fixed_view::<3, 1>(0, jj).into();
            let mw: Vector3<f64> = m.fixed_view::<3, 1>(3, jj).into();
            let rot_j = model.joints[jj].kind.is_rotational();
            let (dv, dw) = if k <= jj {
                if !rot_k {
                    continue;
                }
                if rot_j {
                    let r = pe - data.bodies[jj + 1].pos;
                    let dz = zk.cross(&zj);
                    (dz.cross(&r) + zj.cross(&zk.cross(&r)), dz)
                } else {
                    (zk.cross(&zj), Vector3::zeros())
                }
            } else if rot_j {
                (zj.cross(&jv_k), Vector3::zeros())
            } else {
                continue;
            };
            s += mv.dot(&dv) + mw.dot(&dw);
        }
        grad[k] = w_used * s;
    }
    if w > 0.0 { w } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chol6_solves_and_takes_determinants_like_a_general_lu() {
        let mut s = crate::sample::SplitMix64::new(5);
        for _ in 0..200 {
            let m = Matrix6::from_fn(|_, _| s.uniform(-1.0, 1.0));
            let a = m * m.transpose() + Matrix6::identity() * 1e-3;
            let b = Vector6::from_fn(|_, _| s.uniform(-1.0, 1.0));
            let ch = Chol6::new(&a).expect("positive definite");
            let x = ch.solve(&b);
            assert!((a * x - b).norm() < 1e-8 * (1.0 + x.norm()));
            let det = a.lu().determinant();
            assert!((ch.sqrt_det() - det.sqrt()).abs() < 1e-9 * det.sqrt().max(1e-12));
            assert!((ch.inverse() * a - Matrix6::identity()).norm() < 1e-6);
        }
        // Not positive definite.
        let mut a = Matrix6::identity();
        a[(3, 3)] = -1.0;
        assert!(Chol6::new(&a).is_none());
        assert!(Chol6::new(&Matrix6::zeros()).is_none());
    }
}

#[cfg(test)]
mod fast_path_tests {
    use super::*;
    use crate::urdf::ChainSpec;

    /// A chain with every axis kind: ±x, ±y, ±z, a skew axis, prismatic
    /// joints, origins in multiples of π/2 and general ones.
    const URDF: &str = r#"<robot name="mixed">
      <link name="l0"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/>
      <link name="l5"/><link name="l6"/><link name="l7"/>
      <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/>
        <origin xyz="0 0 0.1" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
        <origin xyz="0.2 0.01 0" rpy="0.3 -0.2 0.9"/><axis xyz="0 -1 0"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
        <origin xyz="0 0.1 0.05" rpy="0 3.141592653589793 -1.5707963267948966"/><axis xyz="-1 0 0"/>
        <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
      <joint name="j4" type="continuous"><parent link="l3"/><child link="l4"/>
        <origin xyz="0.1 0 0.2" rpy="0 0 0"/><axis xyz="1 0 0"/></joint>
      <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/>
        <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0.6 0 0.8"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j6" type="prismatic"><parent link="l5"/><child link="l6"/>
        <origin xyz="0.03 0 0.1" rpy="0.1 0.2 0.3"/><axis xyz="0 0 -1"/>
        <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
      <joint name="j7" type="revolute"><parent link="l6"/><child link="l7"/>
        <origin xyz="0 0.05 0.1" rpy="-1.5707963267948966 0 1.5707963267948966"/><axis xyz="0 1 0"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    </robot>"#;

    #[test]
    fn the_coordinate_axis_path_matches_the_general_one() {
        let fast = Model::from_urdf_str(URDF, &ChainSpec::new("l0", "l7")).unwrap();
        let kinds: Vec<_> = fast
            .joints
            .iter()
            .map(|j| match &j.fast {
                None => "general",
                Some(f) => match f.origin {
                    OriginRot::Permutation { .. } => "permutation",
                    OriginRot::General(_) => "rotated",
                },
            })
            .collect();
        assert_eq!(
            kinds,
            [
                "permutation",
                "rotated",
                "permutation",
                "permutation",
                "general",
                "rotated",
                "permutation"
            ]
        );
        let mut slow = fast.clone();
        for j in &mut slow.joints {
            j.fast = None;
        }
        let (mut a, mut b) = (fast.new_data(), slow.new_data());
        let mut rng = crate::sample::SplitMix64::new(5);
        for _ in 0..1000 {
            let q = crate::sample::random_configuration(&fast, &mut rng, 0.5);
            forward_kinematics(&fast, &mut a, &q);
            forward_kinematics(&slow, &mut b, &q);
            for i in 0..=fast.dof() {
                assert!(
                    (a.bodies[i].rot - b.bodies[i].rot).amax() < 1e-12,
                    "body {i}"
                );
                assert!(
                    (a.bodies[i].pos - b.bodies[i].pos).amax() < 1e-12,
                    "body {i}"
                );
            }
            for i in 0..fast.dof() {
                assert!((a.axes[i] - b.axes[i]).amax() < 1e-12, "axis {i}");
            }
            assert!((a.tcp.pos - b.tcp.pos).amax() < 1e-12);
        }
    }
}
