//! Link pairs to disable when a robot comes without an SRDF.
//!
//! [`always_in_contact`] draws a seeded sample of configurations within the
//! joint limits and returns the link pairs (and links with the floor) that
//! touch at **every** one of them: parts built into each other, such as a
//! base housing and the shoulder turning inside it, which no configuration
//! separates and which would otherwise make every configuration a
//! collision. A pair that touches only at some configurations (at home, or
//! folded) stays checked: those are the collisions a table must not
//! contain. Write the result to an SRDF with
//! [`write_srdf`](crate::write_srdf) for review.

use std::collections::BTreeSet;

use crate::algorithm::forward_kinematics;
use crate::collision::shapes_within;
use crate::model::Model;
use crate::sample::{SplitMix64, random_configuration};

/// The link pairs of `model` in contact at every configuration of a sample
/// of `samples` (seeded by `seed`, uniform within the limits; rotations of
/// joints without limits within ±π, prismatic joints without limits within
/// ±1 m), by link names in model order; `floor` names the floor. Pairs the
/// model never checks (same or adjacent bodies, allowed pairs) are not
/// considered. Cost: `samples` full collision checks of every pair.
///
/// ```
/// use graspmap_kinematics::always_in_contact;
/// use graspmap_robot::Robot;
/// let ur5 = Robot::from_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5")).unwrap();
/// // The capsule model of the UR5 has no pair that touches everywhere.
/// assert!(always_in_contact(&ur5.arm, 200, 1).is_empty());
/// ```
pub fn always_in_contact(model: &Model, samples: usize, seed: u64) -> Vec<(String, String)> {
    let link = |s: u16| model.shapes[s as usize].link;
    const FLOOR: usize = usize::MAX;
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    let mut alive: BTreeSet<(usize, usize)> = model
        .self_pairs
        .iter()
        .map(|&(i, k)| key(link(i), link(k)))
        .collect();
    if model.floor_z.is_some() {
        alive.extend(model.floor_shapes.iter().map(|&i| (link(i), FLOOR)));
    }
    let mut rng = SplitMix64::new(seed);
    let mut data = model.new_data();
    let limit = model.floor_z.unwrap_or(0.0) + model.margin;
    for _ in 0..samples {
        if alive.is_empty() {
            break;
        }
        let q = random_configuration(model, &mut rng, 1.0);
        forward_kinematics(model, &mut data, &q);
        let mut touching: BTreeSet<(usize, usize)> = BTreeSet::new();
        for &(i, k) in &model.self_pairs {
            let kk = key(link(i), link(k));
            if !alive.contains(&kk) || touching.contains(&kk) {
                continue;
            }
            let (a, b) = (&model.shapes[i as usize], &model.shapes[k as usize]);
            if shapes_within(
                a,
                &data.bodies[a.body],
                b,
                &data.bodies[b.body],
                model.margin,
            ) {
                touching.insert(kk);
            }
        }
        if model.floor_z.is_some() {
            for &i in &model.floor_shapes {
                let s = &model.shapes[i as usize];
                if s.lowest_z(&data.bodies[s.body]) < limit {
                    touching.insert((s.link, FLOOR));
                }
            }
        }
        alive.retain(|p| touching.contains(p));
    }
    let name = |l: usize| {
        if l == FLOOR {
            "floor".to_owned()
        } else {
            model.links[l].name.clone()
        }
    };
    alive.into_iter().map(|(a, b)| (name(a), name(b))).collect()
}
