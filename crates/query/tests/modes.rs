//! The modes of an answer and the collisions that shape it: one common pose, two poses, pick
//! only, out of reach, a gripper in a closed box, a walled-in start.

use super::*;

#[test]
fn reference_table_matches_the_robot_files() {
    let job = table_job("mobile-ur5", "coarse", &repo().join("tables/reference"));
    let expected = job.table_dir().unwrap();
    assert_eq!(
        expected.file_name(),
        reference_table().file_name(),
        "tables/reference is stale: regenerate it (tables/README.md)"
    );
}

#[test]
fn two_tables_close_together_give_one_common_pose() {
    let planner = planner(QueryOptions {
        top_k: 3,
        ..QueryOptions::default()
    });
    let scene = scene("two-tables.toml");
    let plan = planner.plan(&scene);
    assert_eq!(plan.mode, Mode::Single, "{:?}", plan.reason);
    let (pick, place) = (plan.pick.as_ref().unwrap(), plan.place.as_ref().unwrap());
    assert_eq!(pick.base, place.base, "a common pose is one base pose");
    assert_eq!(pick.grasp, place.grasp, "with a common grasp");
    assert!(pick.q.is_some() && place.q.is_some());
    // The whole-body refinement holds both hands from one base pose, nearer the start.
    let (a, b) = (
        pick.whole_body.as_ref().unwrap(),
        place.whole_body.as_ref().unwrap(),
    );
    assert_eq!(a.base, b.base);
    assert!(a.gain > 0.01, "gain {}", a.gain);
    verify_plan(&scene, &planner, &plan);
}

#[test]
fn far_table_gives_two_poses_and_rejects_colliding_ones() {
    let planner = planner(QueryOptions {
        top_k: 2,
        ..QueryOptions::default()
    });
    let scene = scene("far-table.toml");
    let plan = planner.plan(&scene);
    assert_eq!(plan.mode, Mode::Two, "{:?}", plan.reason);
    assert!(matches!(plan.reason, Some(Reason::TooFarForOnePose { .. })));
    let (pick, place) = (plan.pick.as_ref().unwrap(), plan.place.as_ref().unwrap());
    assert_eq!(pick.grasp, place.grasp, "no re-grasp while driving");
    assert!(pick.base.distance(&place.base) > 1.0);
    assert!(
        plan.stats.footprint_rejected > 0,
        "candidates inside the wall must be rejected"
    );
    // The drive around the wall is longer than the straight line.
    let drive = pick.path_length.unwrap();
    assert!(drive >= pick.base.distance(&scene.start) - 1e-9);
    assert!(place.path_length.unwrap() >= pick.base.distance(&place.base) - 1e-9);
    verify_plan(&scene, &planner, &plan);
}

#[test]
fn out_of_reach_says_so() {
    let plan = planner(QueryOptions::default()).plan(&scene("high-shelf.toml"));
    assert_eq!(plan.mode, Mode::None);
    assert!(
        matches!(plan.reason, Some(Reason::OutOfReachAtHeight { .. })),
        "{:?}",
        plan.reason
    );
    assert!(plan.pick.is_none() && plan.place.is_none());
}

/// A block on a table, grasped from above (`tests/data/block-on-table.toml`).

#[test]
fn pick_only_scene_returns_a_verified_pose() {
    let planner = planner(QueryOptions {
        top_k: 4,
        ..QueryOptions::default()
    });
    let scene = Scene::from_toml_str(BLOCK_ON_TABLE).unwrap();
    let plan = planner.plan(&scene);
    assert_eq!(plan.mode, Mode::Single, "{:?}", plan.reason);
    assert!(plan.place.is_none());
    assert!(!plan.alternatives.is_empty());
    let totals: Vec<f64> = std::iter::once(plan.pick.as_ref().unwrap().score.total)
        .chain(plan.alternatives.iter().map(|a| a.total))
        .collect();
    assert!(
        totals.windows(2).all(|w| w[0] <= w[1]),
        "ranked: {totals:?}"
    );
    verify_plan(&scene, &planner, &plan);
}

#[test]
fn gripper_inside_a_closed_box_is_reported() {
    // The block sits in a closed cabinet: every gripper pose hits it.
    let text = BLOCK_ON_TABLE.replace(
        "[object]",
        "[[obstacles]]\nname = \"cabinet_lid\"\ncenter = [1.2, 0.0, 0.9]\nsize = [0.4, 0.4, 0.05]\n[object]",
    );
    let plan = planner(QueryOptions::default()).plan(&Scene::from_toml_str(&text).unwrap());
    assert_eq!(plan.mode, Mode::None);
    match plan.reason {
        Some(Reason::GripperCollides { obstacle, .. }) => assert_eq!(obstacle, "cabinet_lid"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_walled_in_start_has_no_path() {
    // Four walls around the start.
    let mut text = BLOCK_ON_TABLE.to_string();
    for (name, c, s) in [
        ("w_n", [0.0, 0.8], [1.8, 0.1]),
        ("w_s", [0.0, -0.8], [1.8, 0.1]),
        ("w_e", [0.8, 0.0], [0.1, 1.8]),
        ("w_w", [-0.8, 0.0], [0.1, 1.8]),
    ] {
        text = text.replace(
            "[object]",
            &format!(
                "[[obstacles]]\nname = \"{name}\"\ncenter = [{}, {}, 0.5]\nsize = [{}, {}, 1.0]\n[object]",
                c[0], c[1], s[0], s[1]
            ),
        );
    }
    // Without the base tolerance: the poses squeezed between the walls and the table do not
    // hold it, and would be refused before their drive is tried.
    let opts = QueryOptions {
        base_tolerance: graspmap_query::BaseTolerance::NONE,
        ..QueryOptions::default()
    };
    let plan = planner(opts).plan(&Scene::from_toml_str(&text).unwrap());
    assert_eq!(plan.mode, Mode::None);
    match plan.reason {
        Some(Reason::EveryCandidateRejected { unreachable, .. }) => assert!(unreachable > 0),
        other => panic!("{other:?}"),
    }
}
