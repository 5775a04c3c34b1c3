//! The PR2 as it ships (`robots/pr2`: the vendor's URDF and SRDF, unedited, the other arm tucked
//! by `robot.toml`, its torso lift chosen by the query): plans for picks from shelves and a
//! pick-and-place between two tables with the right arm, and with whichever arm serves best,
//! each returned configuration replayed by joint name ([`verify_named`]).

use super::*;

use crate::replay::{Fingers, shelf, verify_named};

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
        let scene = shelf(height, Fingers::AlongX);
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
    assert_eq!(answered, [0.3, 0.8, 1.4], "shelves the PR2 served");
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

#[test]
fn the_pr2_plans_with_either_arm_and_says_which() {
    // One table per arm: the right arm's (robot.toml's top-level fields) and the left's
    // (`[arms.left]`, `table-gen --arm left`, in `OUT/pr2-left/`).
    let out = tempfile::tempdir().unwrap();
    let right_dir = coarse_table("pr2", out.path());
    let job = arm_table_job("pr2", Some("left"), "coarse", out.path());
    graspmap_table_gen::run(&job, &|_| {}).unwrap();
    let left_dir = job.table_dir().unwrap();
    assert!(
        left_dir.starts_with(out.path().join("pr2-left")),
        "{left_dir:?}"
    );
    let arms = MobileRobot::all_arms(repo().join("robots/pr2")).unwrap();
    let names: Vec<&str> = arms.iter().map(|r| r.arm.as_str()).collect();
    assert_eq!(names, ["right", "left"]);
    assert_eq!(arms[1].arms, ["right", "left"]);
    assert_eq!(arms[1].joint_names()[0], "l_shoulder_pan_joint");
    assert_eq!(arms[1].dof(), 7);
    // Each table's settings digest is its own arm's, and the other arm refuses it as stale.
    let indexes: Vec<TableIndex> = [&right_dir, &left_dir]
        .iter()
        .zip(&arms)
        .map(|(dir, arm)| {
            let meta = graspmap_table::TableReader::open(dir)
                .unwrap()
                .meta()
                .clone();
            assert_eq!(meta.robot_toml_sha256, arm.settings_sha256, "{}", arm.arm);
            TableIndex::load(dir, arm.symmetry()).unwrap()
        })
        .collect();
    assert_ne!(arms[0].settings_sha256, arms[1].settings_sha256);
    let crossed = Planner::new(&indexes[1], &arms[0], QueryOptions::default()).unwrap_err();
    assert_eq!(
        crossed.kind(),
        graspmap_query::ErrorKind::TableMismatch,
        "{crossed}"
    );
    let planners: Vec<Planner<'_>> = indexes
        .iter()
        .zip(&arms)
        .map(|(index, arm)| Planner::new(index, arm, QueryOptions::default()).unwrap())
        .collect();
    let rank = |p: &Plan| {
        let mode = match p.mode {
            Mode::Single => 0,
            Mode::Two => 1,
            Mode::None => 2,
        };
        (mode, p.total.unwrap_or(f64::INFINITY))
    };
    let mut served = Vec::new();
    for (what, scene) in [
        ("two tables", scene("two-tables.toml")),
        ("shelf", shelf(0.8, Fingers::AlongX)),
    ] {
        let best = graspmap_query::plan_with_arms(&planners, &scene);
        let each: Vec<Plan> = planners.iter().map(|p| p.plan(&scene)).collect();
        // The best of the two arms' plans (the right arm's of equals), named.
        let k = if rank(&each[1]) < rank(&each[0]) {
            1
        } else {
            0
        };
        assert_eq!(best.arm, arms[k].arm, "{what}");
        assert_eq!(best.mode, each[k].mode, "{what}");
        assert_eq!(best.total, each[k].total, "{what}");
        assert_ne!(best.mode, Mode::None, "{what}: {:?}", best.reason);
        assert_eq!(best.to_json()["arm"], arms[k].arm.as_str());
        assert!(verify_named(&arms[k], &scene, &best) >= 1, "{what}");
        served.push((what, best.arm.clone()));
    }
    assert!(
        served.iter().any(|(_, arm)| arm == "left"),
        "the left arm serves one of them: {served:?}"
    );
}
