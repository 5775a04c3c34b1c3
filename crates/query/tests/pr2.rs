//! The PR2 as it ships (`robots/pr2`: the vendor's URDF and SRDF, unedited, its left arm tucked
//! by `robot.toml`, its torso lift chosen by the query): plans for picks from shelves and a
//! pick-and-place between two tables, each returned configuration replayed by joint name
//! ([`verify_named`]).

use super::*;

use crate::replay::{shelf, verify_named};

#[test]
fn the_pr2_picks_from_shelves_and_between_tables() {
    let out = tempfile::tempdir().unwrap();
    let table = coarse_table("pr2", out.path());
    let robot = MobileRobot::from_dir(repo().join("robots/pr2")).unwrap();
    assert_eq!(robot.dof(), 7);
    let index = TableIndex::load(&table, robot.symmetry()).unwrap();
    let planner = Planner::new(&index, &robot, QueryOptions::default()).unwrap();
    let mut answered = Vec::new();
    for height in [0.3, 0.8, 1.4] {
        let scene = shelf(height);
        let plan = planner.plan(&scene);
        if plan.mode != Mode::None {
            assert!(
                verify_named(&robot, &scene, &plan) >= 1,
                "shelf at {height} m"
            );
            answered.push(height);
        }
    }
    let tables = scene("two-tables.toml");
    let plan = planner.plan(&tables);
    assert_ne!(plan.mode, Mode::None, "{:?}", plan.reason);
    assert!(verify_named(&robot, &tables, &plan) >= 2);
    assert_eq!(
        plan.joint_names.base,
        ["world_joint/x", "world_joint/y", "world_joint/theta"]
    );
    assert!(plan.joint_names.held.is_empty());
    assert_eq!(plan.joint_names.torso.as_deref(), Some("torso_lift_joint"));
    assert_eq!(answered, [0.3, 0.8], "shelves the PR2 served");
}

#[test]
fn the_pr2_arm_model_does_not_know_the_base_so_the_query_checks_it() {
    // The table is swept on the arm alone (torso top and up): below the torso lift, the base,
    // the casters and the torso column are the whole-body model's only. Arm
    // configurations that the arm model finds free but the whole body finds in contact exist
    // (the arm reaching down beside the base), which is what the query's body check is for.
    let robot = MobileRobot::from_dir(repo().join("robots/pr2")).unwrap();
    let kin = robot.kinematics();
    let (arm, body) = (&kin.arm, &kin.mobile.as_ref().unwrap().model);
    let (mut da, mut db) = (arm.new_data(), body.new_data());
    let mut seed = 3u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut arm_free, mut body_hits) = (0, 0);
    for _ in 0..2000 {
        let q: Vec<f64> = arm
            .joints()
            .iter()
            .map(|j| {
                let pi = std::f64::consts::PI;
                let (lo, hi) = (j.lower.max(-pi), j.upper.min(pi));
                lo + (hi - lo) * next()
            })
            .collect();
        forward_kinematics(arm, &mut da, &q);
        if !matches!(check_collisions(arm, &da), Contact::Free) {
            continue;
        }
        arm_free += 1;
        // The base at the origin, the torso at the middle of its travel.
        let mut full = vec![0.0, 0.0, 0.0, 0.16];
        full.extend_from_slice(&q);
        forward_kinematics(body, &mut db, &full);
        if !matches!(check_collisions(body, &db), Contact::Free) {
            body_hits += 1;
        }
    }
    assert!(arm_free > 100 && body_hits > 0, "{body_hits} of {arm_free}");
}
