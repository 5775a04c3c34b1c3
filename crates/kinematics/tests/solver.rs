//! RMRC against targets reachable by construction, singular crossings and collisions.

use graspmap_kinematics::{
    Contact, Model, RmrcOptions, RmrcStart, Stop, check_collisions, forward_kinematics, rmrc,
    rmrc_from,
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

#[test]
fn straight_line_through_a_singularity_fails_without_recovery_and_succeeds_with_it() {
    let r = robot("ur5");
    let model = &r.arm;
    let mut data = model.new_data();
    // The line from home to this pose passes the wrist singularity (q5 crosses 0):
    // found by a seeded search over random targets, kept as a regression case.
    let goal = [
        -0.06141142884015238,
        -1.6235227130741992,
        -0.32040383871157596,
        1.6446552571300401,
        0.778212830813807,
        0.6281244556662116,
    ];
    let target = *forward_kinematics(model, &mut data, &goal);
    assert_eq!(check_collisions(model, &data), Contact::Free);
    let plain = RmrcOptions {
        recovery: false,
        ..RmrcOptions::default()
    };
    let out = rmrc(model, &mut data, r.home(), &target, &plain);
    assert_eq!(out.stop, Stop::Singular, "{out:?}");
    assert!(out.min_manipulability < plain.singular_threshold);
    assert!(!out.recovered);
    let with = rmrc(model, &mut data, r.home(), &target, &RmrcOptions::default());
    assert_eq!(with.stop, Stop::Reached, "{with:?}");
    assert!(with.recovered);
    assert!(with.min_manipulability >= plain.singular_threshold);
    let got = *forward_kinematics(model, &mut data, &with.q);
    let (dp, dr) = got.distance(&target);
    assert!(dp <= 1e-4 && dr <= 1e-3 && model.within_limits(&with.q, 0.0));
}

#[test]
fn recovery_increases_manipulability_within_limits() {
    for name in ["ur5", "panda"] {
        let r = robot(name);
        let model = &r.arm;
        let mut data = model.new_data();
        let mut q = graspmap_kinematics::JointVec::from_slice(r.home());
        let w0 = graspmap_kinematics::manipulability(model, &mut data, &q);
        graspmap_kinematics::maximize_manipulability(
            model,
            &mut data,
            &mut q,
            &RmrcOptions::default(),
        );
        let w1 = graspmap_kinematics::manipulability(model, &mut data, &q);
        assert!(w1 > w0, "{name}: {w0} -> {w1}");
        assert!(model.within_limits(&q, 0.0));
        assert_eq!(check_collisions(model, &data), Contact::Free);
    }
}

#[test]
fn targets_below_the_floor_are_floor_collisions() {
    let r = robot("ur5");
    let model = &r.arm;
    let mut data = model.new_data();
    let mut target = *forward_kinematics(model, &mut data, r.home());
    // Straight down through the floor plane (the UR5 stands on it).
    target.pos.z = -0.2;
    let out = rmrc(model, &mut data, r.home(), &target, &RmrcOptions::default());
    assert_eq!(out.stop, Stop::FloorCollision, "{out:?}");
    assert!(!out.converged);
    // Without the floor check the same pose is reachable: it is the floor that stops it.
    let no_floor = RmrcOptions {
        check_floor: false,
        check_self: false,
        ..RmrcOptions::default()
    };
    assert_eq!(
        rmrc(model, &mut data, r.home(), &target, &no_floor).stop,
        Stop::Reached
    );
}

#[test]
fn folding_the_elbow_is_a_self_collision() {
    let r = robot("ur5");
    let model = &r.arm;
    let mut data = model.new_data();
    // Elbow folded back on the upper arm: the forearm passes through the shoulder.
    forward_kinematics(model, &mut data, &[0.0, -1.57, 3.0, -1.57, -1.57, 0.0]);
    assert!(matches!(
        graspmap_kinematics::check_self(model, &data),
        Contact::SelfCollision { .. }
    ));
    forward_kinematics(model, &mut data, r.home());
    assert_eq!(check_collisions(model, &data), Contact::Free);
}

#[test]
fn unreachable_targets_stop_without_claiming_success() {
    let r = robot("ur5");
    let model = &r.arm;
    let mut data = model.new_data();
    let far = graspmap_kinematics::Pose::from_xyz_rpy([1.5, 0.0, 0.5], [0.0, 0.0, 0.0]);
    assert!(far.pos.norm() > model.reach_bound() * 0.9 || far.pos.norm() > 1.0);
    let out = rmrc(model, &mut data, r.home(), &far, &RmrcOptions::default());
    assert!(!out.converged && out.stop != Stop::Reached);
    assert!(out.pos_err > 0.3);
}

#[test]
fn model_and_data_are_send_and_sync() {
    fn is<T: Send + Sync>() {}
    is::<graspmap_kinematics::Model>();
    is::<graspmap_kinematics::Data>();
}

#[test]
fn levenberg_marquardt_from_random_seeds_reaches_what_the_line_misses() {
    use graspmap_kinematics::{LmOptions, levenberg_marquardt};
    let r = robot("ur5");
    let model = &r.arm;
    let mut data = model.new_data();
    let mut rng = Rng(31);
    let (mut tried, mut line, mut lm) = (0, 0, 0);
    while tried < 200 {
        let q = rng.config(model);
        let target = *forward_kinematics(model, &mut data, &q);
        if check_collisions(model, &data) != Contact::Free {
            continue;
        }
        tried += 1;
        line +=
            rmrc(model, &mut data, r.home(), &target, &RmrcOptions::default()).converged as usize;
        // Up to 8 random seeds.
        for _ in 0..8 {
            let seed = rng.config(model);
            let out = levenberg_marquardt(model, &mut data, &seed, &target, &LmOptions::default());
            if out.converged {
                let got = *forward_kinematics(model, &mut data, &out.q);
                let (dp, dr) = got.distance(&target);
                assert!(dp <= 1e-4 && dr <= 1e-3 && model.within_limits(&out.q, 0.0));
                assert_eq!(check_collisions(model, &data), Contact::Free);
                lm += 1;
                break;
            }
        }
    }
    println!("ur5: straight line reached {line}/{tried}, multi-start LM {lm}/{tried}");
    assert!(
        lm > line && lm as f64 >= 0.9 * tried as f64,
        "LM {lm}/{tried}"
    );
}

/// Levenberg–Marquardt from 6 random seeds onto `tcp`, which a check at the
/// TCP rejected: none may end collision-free within tolerance.
fn no_free_solution(
    name: &str,
    model: &Model,
    data: &mut graspmap_kinematics::Data,
    rng: &mut Rng,
    tcp: &graspmap_kinematics::Pose,
) {
    use graspmap_kinematics::{LmOptions, levenberg_marquardt};
    for _ in 0..6 {
        let seed = rng.config(model);
        let out = levenberg_marquardt(model, data, &seed, tcp, &LmOptions::default());
        assert_ne!(out.stop, Stop::Reached, "{name}: {:?} reaches it", out.q);
    }
}

/// The floor check at the TCP (the last body, and the one before it turning
/// about the last axis) only claims what the full check sees at every
/// configuration with that TCP pose: at random configurations, and at the
/// other solutions Levenberg–Marquardt finds for those TCP poses from random
/// seeds, none of which may come out collision-free.
#[test]
fn floor_check_at_the_tcp_claims_only_what_the_full_check_sees() {
    use graspmap_kinematics::check_floor_at_tcp;
    for name in ["ur5", "panda", "ur5-ros"] {
        let r = robot(name);
        let model = &r.arm;
        let mut data = model.new_data();
        let mut rng = Rng(41);
        let (mut below, mut free, mut second) = (0, 0, 0);
        for _ in 0..4000 {
            let q = rng.config(model);
            let tcp = *forward_kinematics(model, &mut data, &q);
            let Contact::Floor { shape } = check_floor_at_tcp(model, &tcp, 1e-4, 1e-3) else {
                free += 1;
                continue;
            };
            below += 1;
            // The full check at this q sees the floor too (possibly another shape first).
            assert!(matches!(
                graspmap_kinematics::check_floor(model, &data),
                Contact::Floor { .. }
            ));
            let body = model.shapes()[shape as usize].body;
            assert!(
                body + 1 >= model.dof(),
                "{name}: shape {shape} on body {body}"
            );
            if body + 1 == model.dof() {
                second += 1;
                if second <= 40 {
                    no_free_solution(name, model, &mut data, &mut rng, &tcp);
                }
            }
        }
        println!(
            "{name}: {below} below the floor at the TCP ({second} by the body before the last), {free} not"
        );
        assert!(
            below > 100 && free > 100 && second > 0,
            "{name}: {below} below, {free} not"
        );
    }
}

/// The self-collision check at the TCP only claims a collision that the
/// full check sees at every configuration with that TCP pose: at random
/// configurations (those that fold the tool into the base or the shoulder
/// column), and at the other solutions Levenberg–Marquardt finds for those
/// TCP poses from random seeds, none of which may come out collision-free.
#[test]
fn self_check_at_the_tcp_claims_only_what_the_full_check_sees() {
    use graspmap_kinematics::{Pose, check_self_at_tcp};
    for name in ["ur5", "panda", "ur5-ros"] {
        let r = robot(name);
        let model = &r.arm;
        let mut data = model.new_data();
        let mut rng = Rng(43);
        let mut hits = 0;
        for _ in 0..20_000 {
            let q = rng.config(model);
            let tcp = *forward_kinematics(model, &mut data, &q);
            if check_self_at_tcp(model, &tcp, 1e-4, 1e-3) == Contact::Free {
                continue;
            }
            hits += 1;
            assert!(
                matches!(
                    graspmap_kinematics::check_self(model, &data),
                    Contact::SelfCollision { .. }
                ),
                "{name}: q {q:?}"
            );
            if hits <= 40 {
                no_free_solution(name, model, &mut data, &mut rng, &tcp);
            }
        }
        // A tool body at the base origin always meets the base link.
        let at_base = Pose::from_quaternion([0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.03]);
        assert!(matches!(
            check_self_at_tcp(model, &at_base, 1e-4, 1e-3),
            Contact::SelfCollision { .. }
        ));
        let far = Pose::from_quaternion([0.0, 0.0, 0.0, 1.0], [0.6, 0.0, 0.5]);
        assert_eq!(check_self_at_tcp(model, &far, 1e-4, 1e-3), Contact::Free);
        println!("{name}: {hits} of 20000 random configurations rejected at the TCP");
        assert!(hits > 0, "{name}: the check never fired");
    }
}

/// A Panda target whose exact pose puts the tool capsule 0.1 mm into the
/// base capsule, and a configuration within tolerance of it that is free:
/// the check at the TCP must leave it to the solver.
#[test]
fn self_check_at_the_tcp_allows_for_the_solver_tolerance() {
    use graspmap_kinematics::{Pose, check_self, check_self_at_tcp};
    let r = robot("panda");
    let model = &r.arm;
    let mut data = model.new_data();
    let q = [
        -1.0982511877082288,
        -0.5622413820819929,
        2.8380794189870358,
        -2.880443561822176,
        -2.7079749167896807,
        2.7201370536349714,
        -0.7104872541967779,
    ];
    let tcp = *forward_kinematics(model, &mut data, &q);
    assert_eq!(check_self(model, &data), Contact::Free);
    let target = Pose::from_quaternion(
        [
            -0.8528685319524433,
            0.49240387650610395,
            -0.08682408883346514,
            0.15038373318043527,
        ],
        [0.0, 0.14095389311788625, 0.051303021498850306],
    );
    let (dp, dr) = tcp.distance(&target);
    assert!(dp <= 1e-4 && dr <= 1e-3, "{dp} m, {dr} rad");
    assert!(matches!(
        check_self_at_tcp(model, &target, 0.0, 0.0),
        Contact::SelfCollision { .. }
    ));
    assert_eq!(check_self_at_tcp(model, &target, 1e-4, 1e-3), Contact::Free);
}

#[test]
fn a_start_with_its_recovery_done_ahead_gives_the_same_outcomes() {
    for name in ["ur5", "panda"] {
        let r = robot(name);
        let model = &r.arm;
        let opts = RmrcOptions::default();
        let start = RmrcStart::new(model, r.home(), &opts);
        let mut data = model.new_data();
        let mut rng = Rng(77);
        let mut recovered = 0;
        for _ in 0..300 {
            let q = rng.config(model);
            let target = *forward_kinematics(model, &mut data, &q);
            let a = rmrc(model, &mut data, r.home(), &target, &opts);
            let b = rmrc_from(model, &mut data, &start, &target, &opts);
            assert_eq!(a, b, "{name}");
            recovered += a.recovered as usize;
        }
        assert!(recovered > 0, "{name}: no target used the recovery");
    }
}

/// Whether Levenberg–Marquardt from `seed` says it converged onto `target`; when it does, its
/// configuration is checked within the limits and, by forward kinematics, on the target.
fn lm_converges(
    model: &graspmap_kinematics::Model,
    data: &mut graspmap_kinematics::Data,
    seed: &[f64],
    target: &graspmap_kinematics::Pose,
    opts: &graspmap_kinematics::LmOptions,
) -> bool {
    let out = graspmap_kinematics::levenberg_marquardt(model, data, seed, target, opts);
    if out.converged {
        let got = *forward_kinematics(model, data, &out.q);
        let (dp, dr) = got.distance(target);
        assert!(dp <= 1e-4 && dr <= 1e-3 && model.within_limits(&out.q, 0.0));
    }
    out.converged
}

/// The limit of `jt` nearer to `v`.
fn nearer_limit(jt: &graspmap_kinematics::Joint, v: f64) -> f64 {
    if v - jt.lower < jt.upper - v {
        jt.lower
    } else {
        jt.upper
    }
}

/// Targets whose configuration has one joint at a limit, seeds scattered
/// around it: steps that push that joint out are cut by the clamp, so the
/// other joints, solved as if it moved, miss; holding it moves them alone.
#[test]
fn levenberg_marquardt_holding_a_joint_at_its_limit_converges_where_clamping_stalls() {
    use graspmap_kinematics::LmOptions;
    let r = robot("panda");
    let model = &r.arm;
    let mut data = model.new_data();
    let mut rng = Rng(47);
    let (mut tried, mut held, mut clamped) = (0, 0, 0);
    while tried < 300 {
        let mut q = rng.config(model);
        let k = tried % model.dof();
        q[k] = nearer_limit(&model.joints()[k], q[k]);
        let target = *forward_kinematics(model, &mut data, &q);
        if check_collisions(model, &data) != Contact::Free {
            continue;
        }
        tried += 1;
        let mut seed = q.clone();
        for (v, jt) in seed.iter_mut().zip(model.joints()) {
            *v = (*v + rng.uniform(-0.5, 0.5)).clamp(jt.lower, jt.upper);
        }
        for (hold, count) in [(true, &mut held), (false, &mut clamped)] {
            let opts = LmOptions {
                hold_limits: hold,
                ..LmOptions::default()
            };
            if lm_converges(model, &mut data, &seed, &target, &opts) {
                *count += 1;
            }
        }
    }
    println!(
        "panda: LM to a target at a joint limit, holding {held}/{tried}, clamping {clamped}/{tried}"
    );
    assert!(
        held as f64 >= 0.9 * tried as f64 && held >= clamped + tried / 10,
        "holding {held}, clamping {clamped} of {tried}"
    );
}

/// Seeds with two joints on a limit that the target's configuration leaves (and, as above, a
/// target with one joint on its limit): Levenberg–Marquardt carrying its held joints over the
/// iterations must let a joint go once the problem solved without it would move it back
/// inside, or it stays on the seed's limits (then 75 of these 300 converge, against 242 that
/// do). It converges about as often as choosing the held joints afresh from each iteration's
/// free step does (233).
#[test]
fn levenberg_marquardt_carrying_held_joints_lets_them_go_off_their_limits() {
    use graspmap_kinematics::LmOptions;
    let r = robot("panda");
    let model = &r.arm;
    let n = model.dof();
    let mut data = model.new_data();
    let mut rng = Rng(53);
    let (mut tried, mut warm, mut cold) = (0, 0, 0);
    while tried < 300 {
        let mut q = rng.config(model);
        let k = tried % n;
        q[k] = nearer_limit(&model.joints()[k], q[k]);
        let target = *forward_kinematics(model, &mut data, &q);
        if check_collisions(model, &data) != Contact::Free {
            continue;
        }
        let mut seed = q.clone();
        for (v, jt) in seed.iter_mut().zip(model.joints()) {
            *v = (*v + rng.uniform(-0.5, 0.5)).clamp(jt.lower, jt.upper);
        }
        // Two other joints start on the limit nearer to them, at least 0.2 from the target's
        // value of them.
        let others: Vec<usize> = (0..n)
            .filter(|&i| {
                let jt = &model.joints()[i];
                i != k && (nearer_limit(jt, q[i]) - q[i]).abs() >= 0.2
            })
            .collect();
        if others.len() < 2 {
            continue;
        }
        tried += 1;
        for &i in others.iter().skip(tried % (others.len() - 1)).take(2) {
            seed[i] = nearer_limit(&model.joints()[i], seed[i]);
        }
        for (carry, count) in [(true, &mut warm), (false, &mut cold)] {
            let opts = LmOptions {
                warm_holds: carry,
                ..LmOptions::default()
            };
            if lm_converges(model, &mut data, &seed, &target, &opts) {
                *count += 1;
            }
        }
    }
    println!(
        "panda: LM from seeds on two limits, carrying the held joints {warm}/{tried}, \
         choosing them afresh {cold}/{tried}"
    );
    assert!(
        warm as f64 >= 0.75 * tried as f64 && warm + tried / 50 >= cold,
        "carrying {warm}, afresh {cold} of {tried}"
    );
}
