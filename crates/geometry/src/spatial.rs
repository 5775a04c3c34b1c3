//! Rigid transforms and the rotation logarithm used across the crate.
//!
//! [`Pose`] stores a rotation matrix and a translation. It is the crate's
//! working type because composing 3×3 matrices is what forward kinematics
//! does most, and because the atan2-based [`log_so3`] works on matrices
//! directly. Convert to and from [`nalgebra::Isometry3`] at API boundaries
//! with [`Pose::to_isometry`] and [`Pose::from_isometry`].

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};

/// A rigid transform `x ↦ rot · x + pos` (metres for `pos`).
///
/// Read `t_ab: Pose` as "frame b expressed in frame a": it maps coordinates
/// in frame b to coordinates in frame a.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Rotation part, an orthonormal matrix with determinant +1.
    pub rot: Matrix3<f64>,
    /// Translation part, in metres.
    pub pos: Vector3<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rot: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        pos: Vector3::new(0.0, 0.0, 0.0),
    };

    /// A pose from a rotation matrix and a translation (metres).
    #[inline]
    pub fn new(rot: Matrix3<f64>, pos: Vector3<f64>) -> Self {
        Self { rot, pos }
    }

    /// A pose from URDF-style `xyz` (metres) and `rpy` (radians):
    /// `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
    ///
    /// ```
    /// use graspmap_geometry::Pose;
    /// let p = Pose::from_xyz_rpy([1.0, 0.0, 0.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
    /// let x = p.transform_point(&nalgebra::Vector3::new(1.0, 0.0, 0.0));
    /// assert!((x - nalgebra::Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
    /// ```
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self {
            rot: rpy_matrix(rpy[0], rpy[1], rpy[2]),
            pos: Vector3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// A pure translation (metres).
    #[inline]
    pub fn from_translation(pos: Vector3<f64>) -> Self {
        Self {
            rot: Matrix3::identity(),
            pos,
        }
    }

    /// Composition `self · other`.
    #[inline]
    pub fn mul(&self, other: &Pose) -> Pose {
        Pose {
            rot: self.rot * other.rot,
            pos: self.rot * other.pos + self.pos,
        }
    }

    /// The inverse transform.
    #[inline]
    pub fn inverse(&self) -> Pose {
        let rt = self.rot.transpose();
        Pose {
            rot: rt,
            pos: -(rt * self.pos),
        }
    }

    /// Maps a point from the child frame to the parent frame.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.pos
    }

    /// Converts to an [`Isometry3`] (the rotation is re-orthonormalised
    /// through a quaternion).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(self.pos), self.quaternion())
    }

    /// Converts from an [`Isometry3`].
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self {
            rot: *iso.rotation.to_rotation_matrix().matrix(),
            pos: iso.translation.vector,
        }
    }

    /// The rotation as a unit quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rot))
    }

    /// A pose from a unit quaternion `(x, y, z, w)` and a position in metres.
    pub fn from_quaternion(q: [f64; 4], pos: [f64; 3]) -> Self {
        let uq = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]));
        Self {
            rot: *uq.to_rotation_matrix().matrix(),
            pos: Vector3::new(pos[0], pos[1], pos[2]),
        }
    }

    /// Position distance (metres) and rotation angle (radians) between two poses.
    pub fn distance(&self, other: &Pose) -> (f64, f64) {
        (
            (self.pos - other.pos).norm(),
            log_so3(&(other.rot * self.rot.transpose())).norm(),
        )
    }
}

/// `Rz(yaw) · Ry(pitch) · Rx(roll)`, the URDF `rpy` convention.
#[inline]
pub fn rpy_matrix(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// The skew-symmetric matrix `[v]×` with `[v]× u = v × u`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation about a unit axis by `angle` radians (Rodrigues).
#[inline]
pub fn axis_angle_matrix(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let k = skew(axis);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The rotation logarithm: the rotation vector `ω` (axis × angle, radians,
/// angle in `[0, π]`) with `exp([ω]×) = r`.
///
/// Uses `atan2(|sin|, cos)` rather than `acos` of the trace, so the angle
/// keeps full relative precision for small rotations (where `acos` loses
/// about half of the digits), and recovers the axis from the symmetric part
/// near π.
///
/// ```
/// use graspmap_geometry::spatial::{axis_angle_matrix, log_so3};
/// use nalgebra::Vector3;
/// let axis = Vector3::new(1.0, 2.0, 3.0).normalize();
/// for angle in [1e-9, 1e-4, 0.5, 3.0, std::f64::consts::PI - 1e-7] {
///     let w = log_so3(&axis_angle_matrix(&axis, angle));
///     assert!((w - axis * angle).norm() <= 1e-9 * angle.max(1e-6));
/// }
/// ```
#[inline]
pub fn log_so3(r: &Matrix3<f64>) -> Vector3<f64> {
    // 2 sin(θ) · axis = vee(R - Rᵀ), 2 cos(θ) + 1 = tr(R).
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let s2 = v.norm(); // 2 sin θ
    let c2 = r[(0, 0)] + r[(1, 1)] + r[(2, 2)] - 1.0; // 2 cos θ
    if c2 > 0.0 && s2 <= 0.3 {
        // θ ≤ 8.6°, the solvers' usual case: θ / sin θ = asin(s) / s as a
        // series in s = sin θ (relative error below 1e-16), without atan2.
        let s = 0.5 * s2;
        let z = s * s;
        let ratio = 1.0
            + z * (1.0 / 6.0
                + z * (3.0 / 40.0
                    + z * (5.0 / 112.0
                        + z * (35.0 / 1152.0
                            + z * (63.0 / 2816.0
                                + z * (231.0 / 13312.0
                                    + z * (143.0 / 10240.0 + z * (6435.0 / 557_056.0))))))));
        return v * (0.5 * ratio);
    }
    let theta = s2.atan2(c2);
    if c2 > -1.2 {
        // θ below about 2.2 rad: θ / sin θ is well conditioned.
        if s2 < 1e-300 {
            return Vector3::zeros();
        }
        v * (theta / s2)
    } else {
        // Near π the antisymmetric part vanishes: take the axis from
        // R + Rᵀ = 2 cos θ I + 2 (1 - cos θ) a aᵀ, choosing its largest column.
        let c = 0.5 * c2;
        let d = Vector3::new(r[(0, 0)], r[(1, 1)], r[(2, 2)]);
        let k = d.imax();
        let mut a = Vector3::zeros();
        let one_minus_c = 1.0 - c;
        a[k] = ((d[k] - c) / one_minus_c).max(0.0).sqrt();
        for j in 0..3 {
            if j != k {
                a[j] = 0.5 * (r[(j, k)] + r[(k, j)]) / (one_minus_c * a[k]);
            }
        }
        let a = a.normalize();
        // The sign of the axis follows the antisymmetric part.
        let sign = if a.dot(&v) < 0.0 { -1.0 } else { 1.0 };
        a * (sign * theta)
    }
}

/// The rotation exponential: the matrix of rotation vector `w` (radians).
#[inline]
pub fn exp_so3(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta = w.norm();
    if theta < 1e-12 {
        return Matrix3::identity() + skew(w);
    }
    axis_angle_matrix(&(w / theta), theta)
}

/// The pose error `[p_d − p; log(R_d · Rᵀ)]` of pose `at` from the desired position `p_d` (m) and
/// rotation `R_d`, in base-frame axes (m, rad): what resolved-rate and Newton-type solvers drive
/// to zero.
#[inline]
pub fn pose_error(
    desired_pos: &Vector3<f64>,
    desired_rot: &Matrix3<f64>,
    at: &Pose,
) -> Vector6<f64> {
    let ep = desired_pos - at.pos;
    let er = log_so3(&(desired_rot * at.rot.transpose()));
    Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_small_angle_series_matches_atan2() {
        let mut rng = crate::rng::SplitMix64::new(3);
        for _ in 0..20_000 {
            let axis = Vector3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            )
            .normalize();
            let angle = rng.uniform(0.0, 0.25);
            let r = axis_angle_matrix(&axis, angle);
            let w = log_so3(&r);
            // The general formula, as log_so3 takes it above 8.6°.
            let v = Vector3::new(
                r[(2, 1)] - r[(1, 2)],
                r[(0, 2)] - r[(2, 0)],
                r[(1, 0)] - r[(0, 1)],
            );
            let theta = v.norm().atan2(r.trace() - 1.0);
            let general = if v.norm() > 0.0 {
                v * (theta / v.norm())
            } else {
                v
            };
            assert!(
                (w - general).norm() <= 4e-16 * (1.0 + angle),
                "{angle}: {w} vs {general}"
            );
            assert!((w - axis * angle).norm() <= 1e-14, "{angle}");
        }
    }

    #[test]
    fn log_exp_round_trip_over_angle_range() {
        let axes = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, -1.0, 0.0),
            Vector3::new(0.3, -0.5, 0.8).normalize(),
        ];
        for a in &axes {
            for &t in &[
                0.0,
                1e-12,
                1e-6,
                0.1,
                1.0,
                2.0,
                2.5,
                3.0,
                std::f64::consts::PI - 1e-5,
                std::f64::consts::PI,
            ] {
                let w = a * t;
                let back = log_so3(&exp_so3(&w));
                if t < std::f64::consts::PI - 1e-9 {
                    assert!((back - w).norm() < 1e-12 + 1e-9 * t, "{a:?} {t}: {back:?}");
                } else {
                    // At exactly π both signs are the same rotation.
                    assert!((back.norm() - t).abs() < 1e-9);
                    assert!(back.normalize().cross(a).norm() < 1e-6);
                }
            }
        }
    }

    #[test]
    fn rpy_matches_nalgebra_euler() {
        let m = rpy_matrix(0.3, -0.7, 2.1);
        let r = Rotation3::from_euler_angles(0.3, -0.7, 2.1);
        assert!((m - r.matrix()).norm() < 1e-14);
    }

    #[test]
    fn pose_inverse_composes_to_identity() {
        let p = Pose::from_xyz_rpy([0.1, -0.2, 0.3], [0.4, 0.5, -0.6]);
        let i = p.mul(&p.inverse());
        assert!((i.rot - Matrix3::identity()).norm() < 1e-14);
        assert!(i.pos.norm() < 1e-15);
    }
}
