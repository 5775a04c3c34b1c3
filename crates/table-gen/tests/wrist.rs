//! The sweep of an arm with a spherical wrist (the PR2's right arm): the wrist-centre test, the
//! map of where the centre can be and the walk along the self-motion, each against the sweep
//! without it.

use graspmap_kinematics::{Contact, Pose, check_collisions, forward_kinematics};
use graspmap_robot::Robot;
use graspmap_table::{GraspRow, Status, strategy};

use crate::{generate, manifest_json, repo, rows};

#[test]
fn the_wrist_probe_spares_the_pr2_steps_and_no_row() {
    // The PR2's right arm has a spherical wrist: with the probe, the targets whose wrist centre
    // the shoulder and elbow cannot carry into place skip the heavier rungs, which reached none
    // of them (every column but `steps` equal to the run without it). Both without the wrist
    // map, which would reject most of those targets before the probe sees them, and without the
    // self-motion walk, which changes the rungs after the probe.
    let tmp = tempfile::tempdir().unwrap();
    let with = generate(
        &tmp.path().join("with"),
        &[
            "--robot",
            "robots/pr2",
            "--no-wrist-map",
            "--no-self-motion",
        ],
    );
    let without = generate(
        &tmp.path().join("without"),
        &[
            "--robot",
            "robots/pr2",
            "--no-wrist-map",
            "--no-self-motion",
            "--no-wrist-probe",
        ],
    );
    assert_eq!(manifest_json(&with)["solver"]["wrist_probe"], true);
    assert_eq!(manifest_json(&without)["solver"]["wrist_probe"], false);
    let (a, b) = (rows(&with), rows(&without));
    assert_eq!(a.len(), b.len());
    let mut spared = 0;
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(
            GraspRow {
                steps: 0,
                ..x.clone()
            },
            GraspRow {
                steps: 0,
                ..y.clone()
            },
            "node {} orientation {}",
            x.node_id,
            x.orient_id
        );
        assert!(x.steps <= y.steps);
        spared += u64::from(y.steps - x.steps);
    }
    let total: u64 = b.iter().map(|r| u64::from(r.steps)).sum();
    assert!(
        spared * 2 > total,
        "the probe spared {spared} of {total} steps"
    );
    assert!(a.iter().filter(|r| r.q.is_some()).count() > 1000);
}

#[test]
fn the_wrist_map_rejects_only_pr2_targets_that_no_rung_reached() {
    // The PR2's right arm has a spherical wrist with four joints before it: the targets whose
    // wrist centre the map proves out of their reach become `out_of_reach` without solving. None
    // of them was reached by the whole ladder, and every other row is the same, steps included
    // (an unreached target seeds no other): with the fine map and with the coarse one, which
    // rejects fewer.
    let tmp = tempfile::tempdir().unwrap();
    let with = generate(&tmp.path().join("with"), &["--robot", "robots/pr2"]);
    let without = generate(
        &tmp.path().join("without"),
        &["--robot", "robots/pr2", "--no-wrist-map"],
    );
    assert_eq!(manifest_json(&with)["solver"]["wrist_map"], true);
    assert_eq!(manifest_json(&without)["solver"]["wrist_map"], false);
    // The coarse map of the tables before the setting `wrist_map_fine`.
    let coarse = generate(
        &tmp.path().join("coarse"),
        &["--robot", "robots/pr2", "--coarse-wrist-map"],
    );
    assert_eq!(manifest_json(&with)["solver"]["wrist_map_fine"], true);
    assert_eq!(manifest_json(&coarse)["solver"]["wrist_map_fine"], false);
    let b = rows(&without);
    let mut counts = Vec::new();
    for a in [rows(&with), rows(&coarse)] {
        assert_eq!(a.len(), b.len());
        let mut rejected = 0;
        for (x, y) in a.iter().zip(&b) {
            let at = format!("node {} orientation {}", x.node_id, x.orient_id);
            if x.status == Status::OutOfReach && y.status != Status::OutOfReach {
                assert_eq!(y.q, None, "{at}: rejected by the map, reached without it");
                assert_eq!((x.steps, x.pos_err), (0, None), "{at}");
                rejected += 1;
            } else {
                assert_eq!(x, y, "{at}");
            }
        }
        assert!(rejected > 2000, "the map rejected {rejected} rows");
        assert!(a.iter().filter(|r| r.q.is_some()).count() > 1000);
        counts.push(rejected);
    }
    // 3,341 against 3,017 when measured.
    assert!(
        counts[0] > counts[1] + 200,
        "the fine map rejected {}, the coarse {}",
        counts[0],
        counts[1]
    );
}

#[test]
fn the_self_motion_walk_reaches_the_pr2_rows_of_the_ladder_for_under_half_its_steps() {
    // With four joints before its spherical wrist, the PR2's right arm gets the walk along each
    // target's self-motion after the straight line, and the targets it misses only the neighbour
    // passes. Against the whole ladder after the wrist-centre test: about the same rows (a
    // handful differ either way) for under half the steps; every row the walk reached is within
    // the tolerances and the limits and free of collisions.
    let tmp = tempfile::tempdir().unwrap();
    let with = generate(&tmp.path().join("with"), &["--robot", "robots/pr2"]);
    let without = generate(
        &tmp.path().join("without"),
        &["--robot", "robots/pr2", "--no-self-motion"],
    );
    assert_eq!(manifest_json(&with)["solver"]["self_motion"], true);
    assert_eq!(manifest_json(&without)["solver"]["self_motion"], false);
    let (a, b) = (rows(&with), rows(&without));
    let lost = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.q.is_none() && y.q.is_some())
        .count();
    let gained = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.q.is_some() && y.q.is_none())
        .count();
    let reached = b.iter().filter(|r| r.q.is_some()).count();
    assert!(
        lost * 200 <= reached,
        "the walk lost {lost} of {reached} rows"
    );
    let steps = |t: &[GraspRow]| t.iter().map(|r| u64::from(r.steps)).sum::<u64>();
    assert!(
        steps(&a) * 2 < steps(&b),
        "{} steps with the walk, {} without",
        steps(&a),
        steps(&b)
    );
    let robot = Robot::from_dir(repo().join("robots/pr2")).unwrap();
    let model = &robot.arm;
    let mut data = model.new_data();
    let mut walked = 0;
    for r in a
        .iter()
        .filter(|r| r.strategy.as_deref() == Some(strategy::SELF_MOTION))
    {
        let q = r.q.as_ref().expect("a reached row");
        let target = Pose::from_quaternion(
            [r.rotation.x, r.rotation.y, r.rotation.z, r.rotation.w],
            r.position,
        );
        assert!(model.within_limits(q, 0.0), "{q:?}");
        let (dp, dr) = forward_kinematics(model, &mut data, q).distance(&target);
        assert!(dp <= 1e-4 && dr <= 1e-3, "{dp} m, {dr} rad");
        assert_eq!(check_collisions(model, &data), Contact::Free, "{q:?}");
        walked += 1;
    }
    assert!(
        walked > 500,
        "{walked} rows from the walk ({gained} gained)"
    );
}
