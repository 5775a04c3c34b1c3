//! RMRC against targets reachable by construction, singular crossings and collisions.

use graspmap_kinematics::{
    Contact, Model, RmrcOptions, Stop, check_collisions, forward_kinematics, rmrc,
};

use crate::common::*;

/// Draws collision-free configurations, solves for their TCP poses from
/// `home`, FK-verifies every success and returns the success rate.
fn success_rate(name: &str, model: &Model, home: &[f64], seed: u64, count: usize) -> f64 {
    let mut rng = Rng(seed);
    let mut data = model.new_data();
    let opts = RmrcOptions::default();
    let (mut tried, mut reached, mut recovered) = (0, 0, 0);
    let mut stops = std::collections::BTreeMap::new();
    while tried < count {
        let q = rng.config(model);
        let target = *forward_kinematics(model, &mut data, &q);
        if check_collisions(model, &data) != Contact::Free {
            continue;
        }
        tried += 1;
        let out = rmrc(model, &mut data, home, &target, &opts);
        *stops.entry(out.stop.as_str()).or_insert(0) += 1;
        assert!(model.within_limits(&out.q, 0.0), "{name}: q outside limits");
        if out.converged {
            reached += 1;
            recovered += out.recovered as usize;
            let got = *forward_kinematics(model, &mut data, &out.q);
            let (dp, dr) = got.distance(&target);
            assert!(
                dp <= opts.tol_pos && dr <= opts.tol_rot,
                "{name}: claimed success off by {dp} m, {dr} rad"
            );
            assert_eq!(
                check_collisions(model, &data),
                Contact::Free,
                "{name}: success collides"
            );
        }
    }
    let rate = reached as f64 / tried as f64;
    println!(
        "{name}: RMRC from home reached {reached}/{tried} = {:.1}% of random reachable targets ({recovered} after recovery); stops {stops:?}",
        100.0 * rate
    );
    rate
}

#[test]
fn rmrc_reaches_random_reachable_targets_ur5() {
    let r = robot("ur5");
    let rate = success_rate("ur5", &r.arm, r.home(), 21, 400);
    // A single straight line from one home cannot reach every branch; the
    // sweep's ladder does better. This bounds regressions of the line itself.
    assert!(rate > 0.5, "success rate {rate}");
}

#[test]
fn rmrc_reaches_random_reachable_targets_panda() {
    let r = robot("panda");
    let rate = success_rate("panda (7 dof, redundant)", &r.arm, r.home(), 22, 400);
    assert!(rate > 0.5, "success rate {rate}");
}

#[test]
fn rmrc_drives_the_nine_dof_whole_body() {
    let r = robot("mobile-ur5");
    let whole = &r.mobile.as_ref().unwrap().model;
    let mut home = vec![0.0, 0.0, 0.0];
    home.extend_from_slice(r.home());
    let mut data = whole.new_data();
    // A hand pose 1.5 m away from the base: only reachable by driving.
    let mut goal = vec![1.2, -0.8, 0.7];
    goal.extend_from_slice(&[0.3, -1.2, 1.4, -1.0, -1.2, 0.5]);
    let target = *forward_kinematics(whole, &mut data, &goal);
    let out = rmrc(whole, &mut data, &home, &target, &RmrcOptions::default());
    assert_eq!(out.stop, Stop::Reached, "{out:?}");
    let got = *forward_kinematics(whole, &mut data, &out.q);
    let (dp, dr) = got.distance(&target);
    assert!(dp < 1e-4 && dr < 1e-3);
}
