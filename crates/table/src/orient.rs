//! Orientation schemes: the target TCP orientations tried at each node (spec §2.3).
//!
//! * [`OrientationScheme::Paper`]: `R = R_node · Rz(α) · Rx(β)` with α over `[0°, 360°)` and β over
//!   `[180°, 360°)`, `orient_id = iα · nβ + iβ`, expressed relative to the node frame.
//! * [`OrientationScheme::Uniform`]: a super-Fibonacci spiral on SO(3) (Alexa, CVPR 2022), the same
//!   rotations at every node, expressed in the arm base frame.
//!
//! Entry points: [`OrientationScheme::count`], [`OrientationScheme::alpha_beta`] and
//! [`target_rotation`], which gives the target TCP rotation of `(node, orient_id)` as a unit
//! quaternion in the arm base frame.

use std::f64::consts::TAU;

use crate::grid::{Node, count_half_open};
use crate::rotation::Quat;
use crate::sampling::error::SamplingError;

/// The second super-Fibonacci constant ψ, the real root of `ψ⁴ = ψ + 4` (spec §2.3).
pub const SUPER_FIBONACCI_PSI: f64 = 1.533_751_168_755_204_3;

/// Which orientations are tried at each node (spec §2.3), as written in a settings file under
/// `scheme = "paper"` or `scheme = "uniform"`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "scheme", rename_all = "snake_case", deny_unknown_fields)]
pub enum OrientationScheme {
    /// The paper's scheme: `R = R_node · Rz(α) · Rx(β)`, α over `[0°, 360°)` in steps of
    /// `alpha_step_deg`, β over `[180°, 360°)` in steps of `beta_step_deg`.
    Paper {
        /// α step (deg), in `(0, 360]`. Default 10.
        #[serde(default = "default_step")]
        alpha_step_deg: f64,
        /// β step (deg), in `(0, 180]`. Default 10.
        #[serde(default = "default_step")]
        beta_step_deg: f64,
    },
    /// `count` near-uniform rotations of SO(3) (super-Fibonacci spiral), in the arm base frame.
    Uniform {
        /// Number of orientations, ≥ 1.
        count: u32,
    },
}

fn default_step() -> f64 {
    10.0
}

impl Default for OrientationScheme {
    /// The paper's scheme with 10° steps: 36 × 18 = 648 orientations.
    fn default() -> Self {
        OrientationScheme::Paper {
            alpha_step_deg: 10.0,
            beta_step_deg: 10.0,
        }
    }
}

impl OrientationScheme {
    /// The scheme's name as in settings files: `"paper"` or `"uniform"`.
    pub fn name(&self) -> &'static str {
        match self {
            OrientationScheme::Paper { .. } => "paper",
            OrientationScheme::Uniform { .. } => "uniform",
        }
    }

    /// Number of α samples `n_α` (paper scheme; 0 for uniform or invalid settings).
    pub fn alpha_count(&self) -> u32 {
        match *self {
            OrientationScheme::Paper { alpha_step_deg, .. } => {
                count_half_open(0.0, 360.0, alpha_step_deg).min(u64::from(u32::MAX)) as u32
            }
            OrientationScheme::Uniform { .. } => 0,
        }
    }

    /// Number of β samples `n_β` (paper scheme; 0 for uniform or invalid settings).
    pub fn beta_count(&self) -> u32 {
        match *self {
            OrientationScheme::Paper { beta_step_deg, .. } => {
                count_half_open(180.0, 360.0, beta_step_deg).min(u64::from(u32::MAX)) as u32
            }
            OrientationScheme::Uniform { .. } => 0,
        }
    }

    /// The β step (rad) of the paper scheme, `None` for uniform.
    pub fn beta_step(&self) -> Option<f64> {
        match *self {
            OrientationScheme::Paper { beta_step_deg, .. } => Some(beta_step_deg.to_radians()),
            OrientationScheme::Uniform { .. } => None,
        }
    }

    /// Number of orientations per node (saturating; 0 for invalid settings).
    pub fn count(&self) -> u64 {
        match *self {
            OrientationScheme::Paper { .. } => {
                u64::from(self.alpha_count()) * u64::from(self.beta_count())
            }
            OrientationScheme::Uniform { count } => u64::from(count),
        }
    }

    /// Checks the rules of spec §2.4 for the scheme.
    ///
    /// # Errors
    ///
    /// The first broken rule, naming the field as `orientations.<field>`.
    pub fn validate(&self) -> Result<(), SamplingError> {
        match *self {
            OrientationScheme::Paper {
                alpha_step_deg,
                beta_step_deg,
            } => {
                for (field, v, max) in [
                    ("orientations.alpha_step_deg", alpha_step_deg, 360.0),
                    ("orientations.beta_step_deg", beta_step_deg, 180.0),
                ] {
                    if !v.is_finite() {
                        return Err(SamplingError::NotFinite { field, value: v });
                    }
                    if v <= 0.0 {
                        return Err(SamplingError::NonPositiveStep { field, value: v });
                    }
                    if v > max {
                        return Err(SamplingError::OutOfRange {
                            field,
                            value: v,
                            allowed: if max == 360.0 {
                                "(0°, 360°]"
                            } else {
                                "(0°, 180°]"
                            },
                        });
                    }
                }
                let count = self.count();
                if count > u64::from(u32::MAX) {
                    return Err(SamplingError::TooMany {
                        what: "orientations",
                        count,
                        max: u64::from(u32::MAX),
                    });
                }
                Ok(())
            }
            OrientationScheme::Uniform { count } => {
                if count == 0 {
                    Err(SamplingError::ZeroCount {
                        field: "orientations.count",
                    })
                } else {
                    Ok(())
                }
            }
        }
    }

    /// `(α, β)` in radians of `orient_id` in the paper scheme (spec §2.3); `None` for the uniform
    /// scheme or an id out of range.
    ///
    /// ```
    /// use graspmap_table::OrientationScheme;
    /// let s = OrientationScheme::default();
    /// let (a, b) = s.alpha_beta(18 + 9).unwrap(); // iα = 1, iβ = 9
    /// assert!((a.to_degrees() - 10.0).abs() < 1e-12);
    /// assert!((b.to_degrees() - 270.0).abs() < 1e-12);
    /// ```
    pub fn alpha_beta(&self, orient_id: u32) -> Option<(f64, f64)> {
        match *self {
            OrientationScheme::Paper {
                alpha_step_deg,
                beta_step_deg,
            } => {
                let n_beta = self.beta_count();
                if u64::from(orient_id) >= self.count() || n_beta == 0 {
                    return None;
                }
                let (i_a, i_b) = (orient_id / n_beta, orient_id % n_beta);
                let alpha = (f64::from(i_a) * alpha_step_deg).to_radians();
                let beta = (180.0 + f64::from(i_b) * beta_step_deg).to_radians();
                Some((alpha, beta))
            }
            OrientationScheme::Uniform { .. } => None,
        }
    }

    /// The α (rad) of α index `i_alpha` in the paper scheme, `None` otherwise.
    pub fn alpha(&self, i_alpha: u32) -> Option<f64> {
        match *self {
            OrientationScheme::Paper { alpha_step_deg, .. } if i_alpha < self.alpha_count() => {
                Some((f64::from(i_alpha) * alpha_step_deg).to_radians())
            }
            _ => None,
        }
    }

    /// The β (rad) of β index `i_beta` in the paper scheme, `None` otherwise.
    pub fn beta(&self, i_beta: u32) -> Option<f64> {
        match *self {
            OrientationScheme::Paper { beta_step_deg, .. } if i_beta < self.beta_count() => {
                Some((180.0 + f64::from(i_beta) * beta_step_deg).to_radians())
            }
            _ => None,
        }
    }
}

/// The target TCP rotation of `(node, orient_id)` as a unit quaternion in the arm base frame, with
/// the canonical sign `w ≥ 0` (spec §1, §2.3). `None` when `orient_id ≥ scheme.count()`.
///
/// Paper scheme: `R = Rz(θ) · Rz(α) · Rx(β)` with θ the node's pan. Uniform scheme: the
/// `orient_id`-th super-Fibonacci rotation, the same at every node. Cost: a few trigonometric
/// calls, no allocation.
///
/// ```
/// use graspmap_table::{NodeGrid, OrientationScheme, target_rotation};
/// let grid = NodeGrid {
///     centre: [0.0; 3], r_min: 0.5, r_max: 0.5, r_step: 0.1,
///     pan_min_deg: 0.0, pan_max_deg: 360.0, pan_step_deg: 90.0,
///     tilt_min_deg: 0.0, tilt_max_deg: 0.0, tilt_step_deg: 10.0,
/// };
/// let node = grid.node(0).unwrap();
/// // α = 0, β = 180°: the TCP z axis points straight down.
/// let q = target_rotation(&OrientationScheme::default(), &node, 0).unwrap();
/// let m = q.to_matrix();
/// assert!((m[2][2] + 1.0).abs() < 1e-12);
/// ```
pub fn target_rotation(scheme: &OrientationScheme, node: &Node, orient_id: u32) -> Option<Quat> {
    match *scheme {
        OrientationScheme::Paper { .. } => {
            let (alpha, beta) = scheme.alpha_beta(orient_id)?;
            let yaw = Quat::from_axis_angle([0.0, 0.0, 1.0], node.pan + alpha);
            let roll = Quat::from_axis_angle([1.0, 0.0, 0.0], beta);
            Some((yaw * roll).canonical())
        }
        OrientationScheme::Uniform { count } => {
            (orient_id < count).then(|| super_fibonacci(orient_id, count))
        }
    }
}

/// The `i`-th of `n` super-Fibonacci rotations (spec §2.3), canonical sign `w ≥ 0`.
///
/// For `i < n` the result is a unit quaternion; `n` rotations spread near-uniformly over SO(3)
/// with low discrepancy for every `n`. Panics never; for `i ≥ n` it still returns a unit quaternion.
pub fn super_fibonacci(i: u32, n: u32) -> Quat {
    let n = f64::from(n.max(1));
    let s = f64::from(i) + 0.5;
    let t = (s / n).min(1.0);
    let a = t.sqrt();
    let b = (1.0 - t).sqrt();
    let alpha = TAU * s / std::f64::consts::SQRT_2;
    let beta = TAU * s / SUPER_FIBONACCI_PSI;
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    Quat {
        x: a * sa,
        y: a * ca,
        z: b * sb,
        w: b * cb,
    }
    .canonical()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::tests::example_grid;
    use std::f64::consts::PI;

    fn col(m: &crate::rotation::Mat3, j: usize) -> [f64; 3] {
        [m[0][j], m[1][j], m[2][j]]
    }

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() < tol)
    }

    #[test]
    fn paper_defaults_give_648_orientations_in_alpha_major_order() {
        let s = OrientationScheme::default();
        s.validate().unwrap();
        assert_eq!((s.alpha_count(), s.beta_count(), s.count()), (36, 18, 648));
        let mut seen = 0;
        for i_a in 0..36u32 {
            for i_b in 0..18u32 {
                let id = i_a * 18 + i_b;
                let (a, b) = s.alpha_beta(id).unwrap();
                assert!((a.to_degrees() - 10.0 * f64::from(i_a)).abs() < 1e-9);
                assert!((b.to_degrees() - 180.0 - 10.0 * f64::from(i_b)).abs() < 1e-9);
                assert_eq!(s.alpha(i_a), Some(a));
                assert_eq!(s.beta(i_b), Some(b));
                seen += 1;
            }
        }
        assert_eq!(seen, 648);
        assert!(s.alpha_beta(648).is_none());
        let (_, last_beta) = s.alpha_beta(17).unwrap();
        assert!(last_beta < TAU - 1e-9, "β = 360° is not sampled");
    }

    #[test]
    fn paper_beta_180_alpha_0_points_the_tcp_down_along_minus_z_n() {
        let s = OrientationScheme::default();
        for node in example_grid().nodes().step_by(11) {
            let m = target_rotation(&s, &node, 0).unwrap().to_matrix();
            let frame = node.frame();
            // Analytically: Rz(θ)·Rx(π) has columns x_n, −y_n, −z_n.
            assert!(close(col(&m, 2), [0.0, 0.0, -1.0], 1e-12), "z_tcp = −z_n");
            assert!(close(col(&m, 0), col(&frame, 0), 1e-12), "x_tcp = x_n");
            let minus_yn = col(&frame, 1).map(|v| -v);
            assert!(close(col(&m, 1), minus_yn, 1e-12), "y_tcp = −y_n");
        }
    }

    #[test]
    fn paper_beta_270_is_horizontal_and_alpha_turns_about_z_n() {
        let s = OrientationScheme::default();
        let node = example_grid().node(5).unwrap();
        // iα = 9 (α = 90°), iβ = 9 (β = 270°).
        let m = target_rotation(&s, &node, 9 * 18 + 9).unwrap().to_matrix();
        let theta = node.pan + PI / 2.0;
        // Rz(γ)·Rx(270°) z-column = Rz(γ)·(0, 1, 0) = (−sin γ, cos γ, 0).
        assert!(close(col(&m, 2), [-theta.sin(), theta.cos(), 0.0], 1e-12));
        assert!(close(col(&m, 0), [theta.cos(), theta.sin(), 0.0], 1e-12));
    }

    #[test]
    fn paper_rotation_equals_the_matrix_product_of_the_spec() {
        use crate::rotation::{mat_mul, rot_x, rot_z};
        let s = OrientationScheme::Paper {
            alpha_step_deg: 30.0,
            beta_step_deg: 45.0,
        };
        for node in example_grid().nodes().step_by(37) {
            for id in 0..s.count() as u32 {
                let (a, b) = s.alpha_beta(id).unwrap();
                let want = mat_mul(&mat_mul(&node.frame(), &rot_z(a)), &rot_x(b));
                let q = target_rotation(&s, &node, id).unwrap();
                assert!(q.w >= 0.0 && (q.norm() - 1.0).abs() < 1e-12);
                let got = q.to_matrix();
                for i in 0..3 {
                    assert!(close(got[i], want[i], 1e-12));
                }
            }
        }
    }

    #[test]
    fn uniform_quaternions_are_unit_canonical_node_independent_and_distinct() {
        let s = OrientationScheme::Uniform { count: 500 };
        s.validate().unwrap();
        let grid = example_grid();
        let (a, b) = (grid.node(0).unwrap(), grid.node(1234).unwrap());
        let qs: Vec<Quat> = (0..500)
            .map(|i| target_rotation(&s, &a, i).unwrap())
            .collect();
        for (i, q) in qs.iter().enumerate() {
            assert!((q.norm() - 1.0).abs() < 1e-12);
            assert!(q.w >= 0.0);
            assert_eq!(target_rotation(&s, &b, i as u32), Some(*q));
        }
        assert!(s.alpha_beta(0).is_none());
        assert!(target_rotation(&s, &a, 500).is_none());
        let min_sep = (0..qs.len())
            .flat_map(|i| (0..i).map(move |j| (i, j)))
            .map(|(i, j)| qs[i].angle_to(qs[j]))
            .fold(f64::INFINITY, f64::min);
        assert!(
            min_sep > 0.05,
            "no near-duplicates: min separation {min_sep}"
        );
    }

    /// Deterministic uniform random rotations (Shoemake's method on a splitmix64 stream).
    fn random_rotations(n: usize, seed: u64) -> Vec<Quat> {
        let mut state = seed;
        let mut next = move || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let (u1, u2, u3) = (next(), next(), next());
                let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
                Quat {
                    x: a * (TAU * u2).sin(),
                    y: a * (TAU * u2).cos(),
                    z: b * (TAU * u3).sin(),
                    w: b * (TAU * u3).cos(),
                }
            })
            .collect()
    }

    /// Largest, over `probes`, of the distance to the nearest grid rotation: an estimate (from
    /// below) of the covering radius.
    fn covering_estimate(count: u32, probes: &[Quat]) -> f64 {
        let grid: Vec<Quat> = (0..count).map(|i| super_fibonacci(i, count)).collect();
        probes
            .iter()
            .map(|p| {
                grid.iter()
                    .map(|g| p.angle_to(*g))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn uniform_covering_radius_shrinks_with_count_and_stays_near_the_volume_bound() {
        let probes = random_rotations(2000, 7);
        let mut previous = f64::INFINITY;
        for count in [64u32, 512, 4096] {
            let covering = covering_estimate(count, &probes);
            // Any n rotations leave a hole of radius ρ with n·(ρ − sin ρ)/π ≥ 1 (Haar measure of a
            // geodesic ball), so ρ ≥ (6π/n)^(1/3) roughly; a uniform grid stays within a small
            // factor of that, a clumped one does not.
            let bound = (6.0 * PI / f64::from(count)).cbrt();
            assert!(
                covering < previous,
                "count {count}: {covering} ≥ {previous}"
            );
            assert!(
                covering < 2.0 * bound,
                "count {count}: covering {covering} vs bound {bound}"
            );
            previous = covering;
        }
    }

    #[test]
    fn clumped_grid_fails_the_covering_check() {
        // Sanity check of the test above: half the spiral (one region of SO(3)) covers badly.
        let probes = random_rotations(500, 3);
        let half: Vec<Quat> = (0..256).map(|i| super_fibonacci(i, 512)).collect();
        let covering = probes
            .iter()
            .map(|p| {
                half.iter()
                    .map(|g| p.angle_to(*g))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max);
        assert!(covering > 2.5 * (6.0 * PI / 256.0).cbrt());
    }

    #[test]
    fn validation_names_the_field() {
        let bad = [
            (
                OrientationScheme::Paper {
                    alpha_step_deg: -10.0,
                    beta_step_deg: 10.0,
                },
                "orientations.alpha_step_deg",
            ),
            (
                OrientationScheme::Paper {
                    alpha_step_deg: 10.0,
                    beta_step_deg: 181.0,
                },
                "orientations.beta_step_deg",
            ),
            (
                OrientationScheme::Paper {
                    alpha_step_deg: 10.0,
                    beta_step_deg: f64::NAN,
                },
                "orientations.beta_step_deg",
            ),
            (
                OrientationScheme::Uniform { count: 0 },
                "orientations.count",
            ),
        ];
        for (s, field) in bad {
            let err = s.validate().unwrap_err();
            assert_eq!(err.field(), field);
            assert!(err.to_string().contains(field), "{err}");
        }
    }
}
