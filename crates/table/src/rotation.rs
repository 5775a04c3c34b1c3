//! Minimal rotation math for targets: unit quaternions and 3 × 3 matrices (spec §1).
//!
//! The crate keeps its own small types instead of exposing a linear algebra crate, so that readers
//! (the query crate) do not inherit one as a public dependency. Converting to nalgebra is one line:
//! `UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))`.

/// A 3 × 3 matrix, row-major: `m[row][col]`. As a rotation its columns are the axes of the rotated
/// frame expressed in the reference frame.
pub type Mat3 = [[f64; 3]; 3];

/// A unit quaternion `(x, y, z, w)`, Hamilton convention, scalar last (spec §1).
///
/// As a target orientation it maps TCP-frame coordinates to arm-base-frame coordinates:
/// `p_base = R(q) · p_tcp`. Values produced by this crate carry the canonical sign `w ≥ 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quat {
    /// Vector part, x component.
    pub x: f64,
    /// Vector part, y component.
    pub y: f64,
    /// Vector part, z component.
    pub z: f64,
    /// Scalar part.
    pub w: f64,
}

impl Quat {
    /// The identity rotation.
    pub const IDENTITY: Quat = Quat {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// Rotation by `angle` (rad, right-hand rule) about the unit `axis`.
    pub fn from_axis_angle(axis: [f64; 3], angle: f64) -> Quat {
        let (s, c) = (angle / 2.0).sin_cos();
        Quat {
            x: axis[0] * s,
            y: axis[1] * s,
            z: axis[2] * s,
            w: c,
        }
    }

    /// Euclidean norm of the four components (1 for a unit quaternion).
    pub fn norm(self) -> f64 {
        (self.x * self.x + self.y * self.y + self.z * self.z + self.w * self.w).sqrt()
    }

    /// The same rotation with the canonical sign `w ≥ 0` (spec §1): negates all components when
    /// `w < 0`.
    pub fn canonical(self) -> Quat {
        if self.w < 0.0 {
            Quat {
                x: -self.x,
                y: -self.y,
                z: -self.z,
                w: -self.w,
            }
        } else {
            self
        }
    }

    /// Geodesic distance on SO(3) between the rotations `self` and `other` (rad, in `[0, π]`):
    /// the angle of `self⁻¹ · other`. Insensitive to the sign of either quaternion.
    pub fn angle_to(self, other: Quat) -> f64 {
        let dot = self.x * other.x + self.y * other.y + self.z * other.z + self.w * other.w;
        2.0 * dot.abs().min(1.0).acos()
    }

    /// The rotation matrix `R(q)` (row-major) of a unit quaternion.
    pub fn to_matrix(self) -> Mat3 {
        let Quat { x, y, z, w } = self;
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - z * w),
                2.0 * (x * z + y * w),
            ],
            [
                2.0 * (x * y + z * w),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - x * w),
            ],
            [
                2.0 * (x * z - y * w),
                2.0 * (y * z + x * w),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    /// The unit quaternion of a rotation matrix (row-major, orthonormal, determinant +1), with the
    /// canonical sign `w ≥ 0`. Uses Shepperd's method (largest diagonal pivot), accurate for every
    /// rotation angle.
    pub fn from_matrix(m: &Mat3) -> Quat {
        let trace = m[0][0] + m[1][1] + m[2][2];
        let q = if trace > m[0][0].max(m[1][1]).max(m[2][2]) {
            let s = 2.0 * (1.0 + trace).sqrt();
            Quat {
                w: s / 4.0,
                x: (m[2][1] - m[1][2]) / s,
                y: (m[0][2] - m[2][0]) / s,
                z: (m[1][0] - m[0][1]) / s,
            }
        } else if m[0][0] >= m[1][1] && m[0][0] >= m[2][2] {
            let s = 2.0 * (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt();
            Quat {
                x: s / 4.0,
                w: (m[2][1] - m[1][2]) / s,
                y: (m[0][1] + m[1][0]) / s,
                z: (m[0][2] + m[2][0]) / s,
            }
        } else if m[1][1] >= m[2][2] {
            let s = 2.0 * (1.0 + m[1][1] - m[0][0] - m[2][2]).sqrt();
            Quat {
                y: s / 4.0,
                w: (m[0][2] - m[2][0]) / s,
                x: (m[0][1] + m[1][0]) / s,
                z: (m[1][2] + m[2][1]) / s,
            }
        } else {
            let s = 2.0 * (1.0 + m[2][2] - m[0][0] - m[1][1]).sqrt();
            Quat {
                z: s / 4.0,
                w: (m[1][0] - m[0][1]) / s,
                x: (m[0][2] + m[2][0]) / s,
                y: (m[1][2] + m[2][1]) / s,
            }
        };
        q.canonical()
    }
}

impl std::ops::Mul for Quat {
    type Output = Quat;

    /// Hamilton product `self ⊗ rhs`: the rotation that applies `rhs` first, then `self`
    /// (as matrices, `R(self) · R(rhs)`).
    fn mul(self, rhs: Quat) -> Quat {
        let (a, b) = (self, rhs);
        Quat {
            w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
            x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        }
    }
}

/// Product of two 3 × 3 matrices, `a · b`.
pub fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

/// Elementary rotation about x by `a` (rad).
pub fn rot_x(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

/// Elementary rotation about z by `a` (rad).
pub fn rot_z(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

    fn to_na(m: &Mat3) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| m[i][j])
    }

    /// Rotations covering the branches of `from_matrix`: small, large, near π about each axis.
    fn sample_rotations() -> Vec<UnitQuaternion<f64>> {
        let mut out = Vec::new();
        let axes = [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            Vector3::new(1.0, 2.0, -0.5),
            Vector3::new(-0.3, 0.1, 0.9),
        ];
        for axis in axes {
            for angle in [0.0, 1e-6, 0.4, 1.7, 3.0, std::f64::consts::PI - 1e-9, 3.1] {
                out.push(UnitQuaternion::from_axis_angle(
                    &nalgebra::Unit::new_normalize(axis),
                    angle,
                ));
            }
        }
        out
    }

    #[test]
    fn matrix_round_trip_agrees_with_nalgebra() {
        for na_q in sample_rotations() {
            let q = Quat {
                x: na_q.i,
                y: na_q.j,
                z: na_q.k,
                w: na_q.w,
            };
            let m = q.to_matrix();
            let na_m = na_q.to_rotation_matrix();
            assert!((to_na(&m) - na_m.matrix()).abs().max() < 1e-12);
            let back = Quat::from_matrix(&m);
            assert!(back.w >= 0.0);
            assert!(back.angle_to(q) < 1e-7, "{q:?} -> {back:?}");
            assert!((back.norm() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn product_matches_matrix_product() {
        let rots = sample_rotations();
        for a in &rots {
            for b in rots.iter().step_by(3) {
                let qa = Quat {
                    x: a.i,
                    y: a.j,
                    z: a.k,
                    w: a.w,
                };
                let qb = Quat {
                    x: b.i,
                    y: b.j,
                    z: b.k,
                    w: b.w,
                };
                let lhs = (qa * qb).to_matrix();
                let rhs = mat_mul(&qa.to_matrix(), &qb.to_matrix());
                assert!((to_na(&lhs) - to_na(&rhs)).abs().max() < 1e-12);
            }
        }
    }

    #[test]
    fn elementary_rotations_agree_with_nalgebra() {
        for a in [-2.0, 0.3, 1.0, 4.0] {
            let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), a);
            let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), a);
            assert!((to_na(&rot_x(a)) - rx.matrix()).abs().max() < 1e-15);
            assert!((to_na(&rot_z(a)) - rz.matrix()).abs().max() < 1e-15);
            let qz = Quat::from_axis_angle([0.0, 0.0, 1.0], a);
            assert!((to_na(&qz.to_matrix()) - rz.matrix()).abs().max() < 1e-15);
        }
    }

    #[test]
    fn angle_to_is_sign_insensitive_and_exact_for_axis_rotations() {
        let a = Quat::from_axis_angle([0.0, 1.0, 0.0], 0.25);
        let b = Quat::from_axis_angle([0.0, 1.0, 0.0], 1.0);
        assert!((a.angle_to(b) - 0.75).abs() < 1e-12);
        let neg = Quat {
            x: -b.x,
            y: -b.y,
            z: -b.z,
            w: -b.w,
        };
        assert!((a.angle_to(neg) - 0.75).abs() < 1e-12);
        assert_eq!(neg.canonical(), b);
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;
        use proptest::test_runner::RngSeed;

        proptest! {
            #![proptest_config(ProptestConfig {
                cases: 256,
                rng_seed: RngSeed::Fixed(0x7175_6174),
                failure_persistence: None,
                ..ProptestConfig::default()
            })]

            #[test]
            fn matrix_round_trip_recovers_the_rotation(
                v in prop::array::uniform4(-1.0..1.0f64).prop_filter("not tiny", |v| {
                    v.iter().map(|c| c * c).sum::<f64>() > 1e-3
                }),
            ) {
                let n = v.iter().map(|c| c * c).sum::<f64>().sqrt();
                let q = Quat { x: v[0] / n, y: v[1] / n, z: v[2] / n, w: v[3] / n };
                let back = Quat::from_matrix(&q.to_matrix());
                prop_assert!(back.angle_to(q) < 1e-7);
                prop_assert!(back.w >= 0.0);
                prop_assert!((back.norm() - 1.0).abs() < 1e-12);
                let qc = q.canonical();
                prop_assert!((back.x - qc.x).abs() < 1e-9 || qc.w.abs() < 1e-9);
            }
        }
    }
}
