//! Seeded sampling: random configurations from the reproducible generator of
//! [`graspmap_geometry::rng`] (re-exported here).

pub use graspmap_geometry::rng::{SplitMix64, mix};

use crate::model::Model;

/// A configuration drawn uniformly within the joint limits, with rotational
/// joints restricted to `[-π, π]` and prismatic ones to
/// `[-prismatic_span, prismatic_span]` (m) where their limits are wider.
pub fn random_configuration(model: &Model, rng: &mut SplitMix64, prismatic_span: f64) -> Vec<f64> {
    model
        .joints()
        .iter()
        .map(|j| {
            let span = if j.kind.is_rotational() {
                std::f64::consts::PI
            } else {
                prismatic_span
            };
            rng.uniform(j.lower.max(-span), j.upper.min(span))
        })
        .collect()
}
