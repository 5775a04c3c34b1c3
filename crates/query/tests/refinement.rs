//! The refinements: without RMRC, without the whole body, the whole body against a brute force,
//! and randomised scenes whose every pose is verified.

use super::scenes::{Lcg, Table, TwoTables};
use super::*;

#[test]
fn without_refinement_there_is_no_q_and_the_table_still_holds() {
    let planner = planner(QueryOptions {
        refine: false,
        ..QueryOptions::default()
    });
    let scene = scene("two-tables.toml");
    let plan = planner.plan(&scene);
    assert_ne!(plan.mode, Mode::None);
    assert!(plan.pick.as_ref().unwrap().q.is_none());
    assert!(
        plan.pick.as_ref().unwrap().whole_body.is_none(),
        "no refinement, no whole body"
    );
    verify_plan(&scene, &planner, &plan);
}

#[test]
fn without_the_whole_body_the_table_poses_are_unchanged() {
    let scene = scene("far-table.toml");
    let on = planner(QueryOptions::default()).plan(&scene);
    let off = planner(QueryOptions {
        whole_body: false,
        ..QueryOptions::default()
    })
    .plan(&scene);
    let (a, b) = (on.pick.as_ref().unwrap(), off.pick.as_ref().unwrap());
    assert_eq!(a.base, b.base);
    assert_eq!(a.q, b.q);
    assert!(a.whole_body.is_some() && b.whole_body.is_none());
    verify_plan(&scene, &planner(QueryOptions::default()), &on);
}

#[test]
fn the_whole_body_answer_is_within_3_cm_of_a_brute_force_best() {
    let planner = planner(brute::brute_force_options());
    let f = fixture();
    for (name, scene) in [
        (
            "block on a table",
            Scene::from_toml_str(BLOCK_ON_TABLE).unwrap(),
        ),
        ("two-tables.toml", scene("two-tables.toml")),
    ] {
        let plan = planner.plan(&scene);
        let pick = plan.pick.as_ref().unwrap();
        let w = pick.whole_body.as_ref().unwrap();
        let mut hands = vec![pick.hand_in_world];
        hands.extend(plan.place.as_ref().map(|p| p.hand_in_world));
        let best = brute::nearest_base(&planner, &f.robot, &scene, &hands, 1.0)
            .unwrap_or_else(|| panic!("{name}: the brute force finds no pose"));
        let table = scene.start.distance(&pick.base) - best.distance;
        let gap = scene.start.distance(&w.base) - best.distance;
        println!(
            "{name}: brute force {:.3} m at {:?} ({} arm base positions), table pose {table:+.3} m, whole body {gap:+.3} m",
            best.distance, best.base, best.positions
        );
        assert!(gap <= 0.03, "{name}: optimality gap {gap} m");
        // A refined pose much nearer than the brute force's best would skip a check.
        assert!(
            gap >= -0.03,
            "{name}: the answer beats the brute force by {} m",
            -gap
        );
    }
}

#[test]
fn randomized_scenes_return_only_verified_poses() {
    let planner = planner(QueryOptions::default());
    let mut rng = Lcg(7);
    let (mut found, mut none) = (0, 0);
    for _ in 0..24 {
        let (tx, ty) = (rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
        let th = rng.range(0.4, 0.9);
        let (px, py) = (rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
        let ph = rng.range(0.3, 0.9);
        let start_yaw = rng.range(-3.0, 3.0);
        let pick_table = Table {
            xy: [tx, ty],
            size: [0.6, 0.6],
            height: th,
            yaw: rng.range(-1.0, 1.0),
        };
        let pick = [tx + rng.range(-0.1, 0.1), ty + rng.range(-0.1, 0.1)];
        let place = [px + rng.range(-0.1, 0.1), py + rng.range(-0.1, 0.1)];
        let text = scenes::two_tables(&TwoTables {
            start_yaw,
            pick_table,
            place_table: Table {
                xy: [px, py],
                size: [0.5, 0.7],
                height: ph,
                yaw: 0.0,
            },
            pick,
            place,
            place_yaw: rng.range(-3.0, 3.0),
            step_deg: 15.0,
        });
        let scene = Scene::from_toml_str(&text).unwrap();
        let plan = planner.plan(&scene);
        if plan.mode == Mode::None {
            none += 1;
            assert!(plan.reason.is_some());
            continue;
        }
        found += 1;
        verify_plan(&scene, &planner, &plan);
        // The start pose is not inside an obstacle here, so the path from it is finite.
        assert!(plan.pick.as_ref().unwrap().path_length.unwrap().is_finite());
    }
    println!("randomized scenes: {found} with a plan, {none} without");
    assert!(found >= 12, "only {found} of 24 random scenes found a plan");
}
