//! A global inverse-kinematics search: seeds from all over the joint space, each refined by
//! the damped Newton of [`crate::newton`].
//!
//! [`PoseBank::new`] draws configurations uniformly within the joint limits (rotations within
//! ±π where the limits are wider, which covers every pose), keeps the collision-free ones and
//! records their TCP poses. [`global_search`] starts [`newton`] on a target from the bank's
//! configurations nearest the target pose (position distance plus
//! [`GlobalOptions::rotation_weight`] times the rotation angle, brute force over the bank), then
//! from fresh uniform configurations, and returns the first valid solution: within the
//! tolerance and the limits, free of floor and self-collision.
//!
//! Nothing here depends on a table or a path from a home configuration, which is what makes it
//! a check of the table generator's solver. What it can miss: a pose whose valid
//! configurations form a small pocket of the joint space that no seed's Newton basin reaches; for
//! a redundant arm a part of the self-motion manifold that the null-space steps from the seeds'
//! solutions do not walk to.

use nalgebra::{Matrix3, Vector3};

use crate::algorithm::forward_kinematics;
use crate::collision::{Contact, check_collisions};
use crate::data::{Data, JointVec};
use crate::model::Model;
use crate::newton::{NewtonOptions, newton};
use crate::rmrc::Stop;
use crate::sample::{SplitMix64, random_configuration};
use crate::spatial::Pose;

/// Collision-free configurations drawn uniformly within the joint limits, with their TCP poses
/// (base frame). Immutable once built; share one across threads.
#[derive(Clone, Debug)]
pub struct PoseBank {
    q: Vec<JointVec>,
    pos: Vec<Vector3<f64>>,
    rot: Vec<Matrix3<f64>>,
}

impl PoseBank {
    /// Draws `draws` configurations from `SplitMix64::new(seed)` (prismatic joints within ±1 m
    /// where the limits are wider) and keeps those free of floor and self-collision. Cost:
    /// `draws` forward kinematics and collision checks.
    pub fn new(model: &Model, draws: usize, seed: u64) -> PoseBank {
        let mut rng = SplitMix64::new(seed);
        let mut data = model.new_data();
        let mut bank = PoseBank {
            q: Vec::new(),
            pos: Vec::new(),
            rot: Vec::new(),
        };
        for _ in 0..draws {
            let q = random_configuration(model, &mut rng, 1.0);
            let tcp = *forward_kinematics(model, &mut data, &q);
            if check_collisions(model, &data) == Contact::Free {
                bank.q.push(JointVec::from_slice(&q));
                bank.pos.push(tcp.pos);
                bank.rot.push(tcp.rot);
            }
        }
        bank
    }

    /// The configurations kept.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// Whether no configuration was kept.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    /// The `k` configurations whose TCP poses are nearest `target` by
    /// `|Δp|² + (weight · θ)²`-like distance (`θ` measured as `‖ΔR‖_F / √2`, within 10 % of
    /// the angle up to 60°), nearest first, into `out` (cleared first).
    pub fn nearest(&self, target: &Pose, k: usize, weight: f64, out: &mut Vec<usize>) {
        out.clear();
        if k == 0 {
            return;
        }
        let w2 = weight * weight;
        let mut best: Vec<(f64, usize)> = Vec::with_capacity(k + 1);
        for i in 0..self.q.len() {
            // ‖R_i − R_t‖²_F = 2 (3 − tr(R_iᵀ R_t)).
            let trace = self.rot[i].component_mul(&target.rot).sum();
            let d = (self.pos[i] - target.pos).norm_squared() + w2 * (3.0 - trace);
            if best.len() < k || d < best[best.len() - 1].0 {
                let at = best.partition_point(|&(x, _)| x <= d);
                best.insert(at, (d, i));
                best.truncate(k);
            }
        }
        out.extend(best.iter().map(|&(_, i)| i));
    }

    /// Configuration `i` of the bank.
    pub fn q(&self, i: usize) -> &[f64] {
        &self.q[i]
    }
}

/// Settings of [`global_search`].
#[derive(Clone, Debug, PartialEq)]
pub struct GlobalOptions {
    /// Seeds from the bank, nearest the target pose first. Default 8.
    pub bank_seeds: usize,
    /// Seeds drawn uniformly within the limits after the bank's. Default 16.
    pub random_starts: usize,
    /// Metres per radian of rotation in the bank's pose distance. Default 0.3.
    pub rotation_weight: f64,
    /// The solver from each seed (tolerances, collision checks).
    pub newton: NewtonOptions,
}

impl Default for GlobalOptions {
    fn default() -> Self {
        Self {
            bank_seeds: 8,
            random_starts: 16,
            rotation_weight: 0.3,
            newton: NewtonOptions::default(),
        }
    }
}

/// Where the seed of a solution came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeedOrigin {
    /// A configuration of the [`PoseBank`] near the target pose.
    Bank,
    /// A configuration drawn uniformly within the limits.
    Random,
}

/// A valid solution of [`global_search`].
#[derive(Clone, Copy, Debug)]
pub struct Found {
    /// The solution (rad or m, joint order).
    pub q: JointVec,
    /// The seed it came from.
    pub seed: SeedOrigin,
    /// The Newton iterations of that seed.
    pub iterations: u32,
}

/// Searches a valid solution of `target` (TCP pose, base frame): [`newton`] from the bank's
/// nearest configurations, then from `random_starts` uniform ones drawn from `rng`. Returns the
/// first solution within tolerance, limits and free of collisions (as
/// [`NewtonOptions::check_collisions`] says), and the Newton iterations spent in all.
/// `scratch` holds the bank's nearest indices between calls.
pub fn global_search(
    model: &Model,
    data: &mut Data,
    bank: &PoseBank,
    target: &Pose,
    opts: &GlobalOptions,
    rng: &mut SplitMix64,
    scratch: &mut Vec<usize>,
) -> (Option<Found>, u32) {
    let mut spent = 0;
    bank.nearest(target, opts.bank_seeds, opts.rotation_weight, scratch);
    let mut seed = JointVec::zeros(model.dof());
    let total = scratch.len() + opts.random_starts;
    for k in 0..total {
        let origin = if k < scratch.len() {
            seed.copy_from_slice(bank.q(scratch[k]));
            SeedOrigin::Bank
        } else {
            for (v, j) in seed.iter_mut().zip(model.joints()) {
                let span = if j.kind.is_rotational() {
                    std::f64::consts::PI
                } else {
                    1.0
                };
                *v = rng.uniform(j.lower.max(-span), j.upper.min(span));
            }
            SeedOrigin::Random
        };
        let out = newton(model, data, &seed, target, &opts.newton, rng);
        spent += out.steps;
        if out.stop == Stop::Reached {
            let found = Found {
                q: out.q,
                seed: origin,
                iterations: out.steps,
            };
            return (Some(found), spent);
        }
    }
    (None, spent)
}
