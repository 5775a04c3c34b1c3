//! Shared fixtures: robots from `robots/`, a seeded generator, DH products.

use graspmap_kinematics::sample::{SplitMix64, random_configuration};
use graspmap_kinematics::{ChainSpec, Model, Pose};
use graspmap_robot::Robot;
use nalgebra::{Matrix3, Vector3};

pub fn robots_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

pub fn robot(name: &str) -> Robot {
    Robot::from_dir(robots_dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The UR5 truncated after wrist 2: a 5-dof chain.
pub fn ur5_five_dof() -> Model {
    let urdf = std::fs::read_to_string(robots_dir().join("ur5/ur5.urdf")).unwrap();
    Model::from_urdf_str(&urdf, &ChainSpec::new("base_link", "wrist_2_link")).unwrap()
}

/// Seeded test inputs.
pub struct Rng(pub u64);

impl Rng {
    fn next_generator(&mut self) -> SplitMix64 {
        // One generator step per call keeps the seed sequence in `self.0`.
        let mut g = SplitMix64::new(self.0);
        self.0 = g.next_u64();
        g
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.next_generator().uniform(lo, hi)
    }
    /// A configuration within limits (rotations within ±π, prismatic within ±2 m).
    pub fn config(&mut self, model: &Model) -> Vec<f64> {
        random_configuration(model, &mut self.next_generator(), 2.0)
    }
}

fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Standard DH: T = Π Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i).
pub fn dh_standard(d: &[f64], a: &[f64], alpha: &[f64], q: &[f64]) -> Pose {
    let mut t = Pose::IDENTITY;
    for i in 0..q.len() {
        let rot = rz(q[i]);
        let step = Pose::new(
            rot * rx(alpha[i]),
            rot * Vector3::new(a[i], 0.0, 0.0) + Vector3::new(0.0, 0.0, d[i]),
        );
        t = t.mul(&step);
    }
    t
}

/// Craig's modified DH: T = Π Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i), then a final Tz(d_flange).
pub fn dh_modified(a: &[f64], d: &[f64], alpha: &[f64], q: &[f64], d_flange: f64) -> Pose {
    let mut t = Pose::IDENTITY;
    for i in 0..q.len() {
        let r = rx(alpha[i]) * rz(q[i]);
        let step = Pose::new(
            r,
            Vector3::new(a[i], 0.0, 0.0) + r * Vector3::new(0.0, 0.0, d[i]),
        );
        t = t.mul(&step);
    }
    t.mul(&Pose::from_translation(Vector3::new(0.0, 0.0, d_flange)))
}

pub const UR5_D: [f64; 6] = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823];
pub const UR5_A: [f64; 6] = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0];
pub const UR5_ALPHA: [f64; 6] = [
    std::f64::consts::FRAC_PI_2,
    0.0,
    0.0,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    0.0,
];
pub const PANDA_A: [f64; 7] = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
pub const PANDA_D: [f64; 7] = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
pub const PANDA_ALPHA: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
];
