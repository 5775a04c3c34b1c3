//! The global search and its damped Newton against forward kinematics: seeded random
//! collision-free configurations give targets known to be reachable; every solution returned is
//! checked by FK, limits and collisions; the null-space walk of a redundant arm finds solutions
//! that a single convergence does not; the bank's nearest poses are the brute-force nearest.

use graspmap_kinematics::global::{GlobalOptions, PoseBank, global_search};
use graspmap_kinematics::newton::{NewtonOptions, newton};
use graspmap_kinematics::sample::{SplitMix64, random_configuration};
use graspmap_kinematics::{
    Contact, Model, Pose, Stop, check_collisions, check_floor, check_self, forward_kinematics,
};

use crate::common::robot;

/// `count` TCP poses of seeded collision-free configurations within the limits.
fn reachable_targets(model: &Model, seed: u64, count: usize) -> Vec<Pose> {
    let mut rng = SplitMix64::new(seed);
    let mut data = model.new_data();
    let mut out = Vec::new();
    while out.len() < count {
        let q = random_configuration(model, &mut rng, 1.0);
        let tcp = *forward_kinematics(model, &mut data, &q);
        if check_collisions(model, &data) == Contact::Free {
            out.push(tcp);
        }
    }
    out
}

/// Asserts that `q` is a valid solution of `target`.
fn assert_valid(model: &Model, q: &[f64], target: &Pose, opts: &NewtonOptions) {
    let mut data = model.new_data();
    let (dp, dr) = forward_kinematics(model, &mut data, q).distance(target);
    assert!(
        dp <= opts.tol_pos && dr <= opts.tol_rot,
        "{dp:e} m, {dr:e} rad"
    );
    assert!(model.within_limits(q, 0.0), "{q:?}");
    assert_eq!(check_floor(model, &data), Contact::Free);
    assert_eq!(check_self(model, &data), Contact::Free);
}

/// The share of `targets` the global search reaches, each solution checked.
fn search_share(model: &Model, targets: &[Pose], opts: &GlobalOptions) -> f64 {
    let bank = PoseBank::new(model, 4096, 5);
    assert!(bank.len() > 1000, "{}", bank.len());
    let mut data = model.new_data();
    let mut scratch = Vec::new();
    let mut found = 0;
    for (i, target) in targets.iter().enumerate() {
        let mut rng = SplitMix64::stream(9, i as u64);
        let (f, _) = global_search(
            model,
            &mut data,
            &bank,
            target,
            opts,
            &mut rng,
            &mut scratch,
        );
        if let Some(f) = f {
            assert_valid(model, &f.q, target, &opts.newton);
            found += 1;
        }
    }
    f64::from(found) / targets.len() as f64
}

#[test]
fn the_global_search_reaches_poses_known_to_be_reachable() {
    for (name, seed) in [("ur5", 21), ("panda", 22), ("mobile-ur5", 23)] {
        let r = robot(name);
        let targets = reachable_targets(&r.arm, seed, 150);
        let share = search_share(&r.arm, &targets, &GlobalOptions::default());
        assert!(share >= 0.97, "{name}: {share}");
    }
}

#[test]
fn the_moves_in_the_null_space_find_solutions_one_convergence_misses() {
    let r = robot("panda");
    let model = &r.arm;
    let targets = reachable_targets(model, 24, 200);
    let mut data = model.new_data();
    let mut share = |repair_iters: u32, null_samples: u32| {
        let opts = NewtonOptions {
            repair_iters,
            null_samples,
            ..NewtonOptions::default()
        };
        let mut reached = 0;
        for (i, target) in targets.iter().enumerate() {
            // One uniform seed per target: its solution often violates a limit or collides.
            let mut rng = SplitMix64::stream(25, i as u64);
            let seed = random_configuration(model, &mut rng, 1.0);
            let out = newton(model, &mut data, &seed, target, &opts, &mut rng);
            if out.stop == Stop::Reached {
                assert_valid(model, &out.q, target, &opts);
                reached += 1;
            }
        }
        reached
    };
    let (plain, repaired, walked) = (share(0, 0), share(8, 0), share(8, 16));
    assert!(
        repaired >= plain + 5 && walked >= repaired + 10,
        "one convergence {plain}, with the limit repair {repaired}, with the walk {walked}"
    );
}

#[test]
fn newton_converges_from_a_nearby_seed_and_reports_why_it_rejects() {
    let r = robot("ur5");
    let model = &r.arm;
    let mut data = model.new_data();
    let mut rng = SplitMix64::new(26);
    let opts = NewtonOptions::default();
    let mut reached = 0;
    assert!(PoseBank::new(model, 0, 1).is_empty());
    let mut tried = 0;
    while tried < 100 {
        let mut q = random_configuration(model, &mut rng, 1.0);
        let at = *forward_kinematics(model, &mut data, &q);
        if check_collisions(model, &data) != Contact::Free {
            continue;
        }
        tried += 1;
        // A seed 0.1 rad from a valid solution in every joint.
        for v in q.iter_mut() {
            *v += rng.uniform(-0.1, 0.1);
        }
        let out = newton(model, &mut data, &q, &at, &opts, &mut rng);
        match out.stop {
            Stop::Reached => {
                assert_valid(model, &out.q, &at, &opts);
                reached += 1;
            }
            Stop::FloorCollision | Stop::SelfCollision | Stop::JointLimit => {
                // Converged onto another configuration that is not valid: on the target.
                let (dp, dr) = forward_kinematics(model, &mut data, &out.q).distance(&at);
                assert!(dp <= opts.tol_pos && dr <= opts.tol_rot);
            }
            other => panic!("{other:?} from 0.1 rad away: {out:?}"),
        }
    }
    assert!(reached >= 95, "{reached}");
    // A pose beyond reach is not converged.
    let far = Pose::from_xyz_rpy([2.0, 0.0, 0.5], [0.0, 0.0, 0.0]);
    let out = newton(model, &mut data, r.home(), &far, &opts, &mut rng);
    assert_eq!(out.stop, Stop::NotConverged);
}

#[test]
fn the_bank_returns_the_nearest_poses_in_order() {
    let r = robot("panda");
    let model = &r.arm;
    let bank = PoseBank::new(model, 2000, 28);
    let weight = 0.3;
    let mut data = model.new_data();
    let mut out = Vec::new();
    for target in reachable_targets(model, 29, 20) {
        bank.nearest(&target, 5, weight, &mut out);
        assert_eq!(out.len(), 5);
        // Brute force with the rotation angle from the trace.
        let mut all: Vec<(f64, usize)> = (0..bank.len())
            .map(|i| {
                let at = *forward_kinematics(model, &mut data, bank.q(i));
                let trace = (at.rot.transpose() * target.rot).trace();
                let d = (at.pos - target.pos).norm_squared() + weight * weight * (3.0 - trace);
                (d, i)
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        let expected: Vec<usize> = all.iter().take(5).map(|&(_, i)| i).collect();
        assert_eq!(out, expected);
    }
}

/// An arm of fewer than six joints steps by `(Jᵀ J + λ² I)⁻¹ Jᵀ e`: from 0.1 rad away it
/// converges onto poses it can reach (the truncated UR5's own FK), as the six-joint UR5 does.
#[test]
fn newton_converges_on_a_five_joint_arm() {
    let model = &crate::common::ur5_five_dof();
    let mut data = model.new_data();
    let mut rng = SplitMix64::new(27);
    let opts = NewtonOptions::default();
    let (mut tried, mut reached) = (0, 0);
    while tried < 100 {
        let mut q = random_configuration(model, &mut rng, 1.0);
        let at = *forward_kinematics(model, &mut data, &q);
        if check_collisions(model, &data) != Contact::Free {
            continue;
        }
        tried += 1;
        for v in q.iter_mut() {
            *v += rng.uniform(-0.1, 0.1);
        }
        let out = newton(model, &mut data, &q, &at, &opts, &mut rng);
        if out.stop == Stop::Reached {
            assert_valid(model, &out.q, &at, &opts);
            reached += 1;
        }
    }
    assert!(reached >= 95, "{reached}");
}
