//! End-to-end tests of the query against the committed reference table of `robots/mobile-ur5`.
//!
//! Every pose a test gets back is re-verified without the search's own code: the hand pose in
//! the arm base frame is recomputed from the base pose, the mount in `robot.toml` and the scene's
//! object pose and grasp; the table row the answer names is read with the table reader and must
//! be reachable, with its target (turned about z onto the hand's pan, the table's symmetry) within
//! the look-up tolerance of that hand pose; the refined `q` goes through the kinematics crate's
//! forward kinematics and must reproduce the hand pose within 1e-4 m and 1e-3 rad, within limits;
//! and points sampled over the grown footprint must lie outside every obstacle's outline.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use graspmap_kinematics::{
    BoxObstacle, Contact, Pose, check_collisions, check_obstacles, forward_kinematics,
};
use graspmap_query::{
    BasePose, MobileRobot, Mode, ObstacleShape, Placement, Plan, Planner, QueryOptions, Reason,
    Scene, Symmetry, TableIndex, WholeBody,
};
use graspmap_robot::Robot;
use graspmap_table::{GraspRow, TableReader};
use nalgebra::{Isometry3, Rotation3, Vector2, Vector3};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn reference_table() -> PathBuf {
    graspmap_query::find_table(repo().join("tables/reference/mobile-ur5"))
        .expect("one reference table")
}

struct Fixture {
    robot: MobileRobot,
    index: TableIndex,
    rows: HashMap<(u32, u32), GraspRow>,
}

fn fixture() -> &'static Fixture {
    static F: std::sync::OnceLock<Fixture> = std::sync::OnceLock::new();
    F.get_or_init(|| {
        let robot = MobileRobot::from_dir(repo().join("robots/mobile-ur5")).expect("robot loads");
        let table = reference_table();
        let index = TableIndex::load(&table, Symmetry::detect(&robot.kinematics.arm))
            .expect("reference table loads");
        let rows = TableReader::open(&table)
            .unwrap()
            .grasps()
            .map(|r| r.unwrap())
            .map(|r| ((r.node_id, r.orient_id), r))
            .collect();
        Fixture { robot, index, rows }
    })
}

fn planner(opts: QueryOptions) -> Planner<'static> {
    let f = fixture();
    Planner::new(&f.index, &f.robot, opts).expect("planner")
}

fn scene(name: &str) -> Scene {
    Scene::from_file(repo().join("docs/examples").join(name)).expect("example scene parses")
}

/// The hand pose in the arm base frame, recomputed from the base pose, the robot.toml mount and
/// the scene's object and grasps.
fn recomputed_hand(scene: &Scene, p: &Placement) -> Isometry3<f64> {
    recomputed_hand_at(scene, p, &p.base)
}

/// [`recomputed_hand`] for the placement's grasp seen from base pose `at`.
fn recomputed_hand_at(
    scene: &Scene,
    p: &Placement,
    at: &graspmap_query::BasePose,
) -> Isometry3<f64> {
    let kin = Robot::from_dir(repo().join("robots/mobile-ur5")).unwrap();
    let mount = kin.config.mobile.as_ref().unwrap().mount;
    let mount = Isometry3::from_parts(
        Vector3::from(mount.xyz).into(),
        nalgebra::UnitQuaternion::from_euler_angles(mount.rpy[0], mount.rpy[1], mount.rpy[2]),
    );
    let base = Isometry3::from_parts(
        Vector3::new(at.x, at.y, 0.0).into(),
        nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, at.yaw),
    );
    let object = match p.phase {
        graspmap_query::Phase::Pick => scene.object.pick,
        graspmap_query::Phase::Place => scene.object.place.unwrap(),
    };
    let g = &scene.grasps.grasps[p.grasp.0];
    let grasp = match g.free {
        Some((axis, _)) => {
            Isometry3::from_parts(
                Default::default(),
                nalgebra::UnitQuaternion::from_axis_angle(&axis, p.grasp.1),
            ) * g.pose
        }
        None => g.pose,
    };
    (base * mount).inverse() * object * grasp
}

fn inside_outline(shape: &ObstacleShape, p: Vector2<f64>) -> bool {
    match *shape {
        ObstacleShape::Box { center, size, yaw } => {
            let d = p - Vector2::new(center[0], center[1]);
            let (s, c) = yaw.sin_cos();
            let l = Vector2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
            l.x.abs() <= 0.5 * size[0] && l.y.abs() <= 0.5 * size[1]
        }
        ObstacleShape::Cylinder { center, radius, .. } => {
            (p - Vector2::new(center[0], center[1])).norm() <= radius
        }
    }
}

/// The rotation angle (rad) between two rotations, robust at 0 (atan2 of the quaternion parts).
fn angle_between(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&(a.inverse() * b));
    2.0 * q.imag().norm().atan2(q.scalar().abs())
}

/// Re-verifies one returned pose (see the module doc).
fn verify(scene: &Scene, planner: &Planner<'_>, p: &Placement) {
    let f = fixture();
    let hand = recomputed_hand(scene, p);
    let err = (hand.translation.vector - p.hand_in_arm_base.translation.vector).norm();
    assert!(err < 1e-9, "reported hand_in_arm_base is off by {err} m");
    // The table row named by the answer is reachable and close to the hand pose.
    let row = &f.rows[&(p.lookup.node_id, p.lookup.orient_id)];
    assert!(
        row.reachable(),
        "row {:?} is not reachable",
        (row.node_id, row.orient_id)
    );
    let pan = |v: &Vector3<f64>| v.y.atan2(v.x);
    let h = hand.translation.vector;
    let row_pos = Vector3::from(row.position);
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), pan(&h) - pan(&row_pos));
    let tol = planner.tolerance();
    let pos_err = (turn * row_pos - h).norm();
    assert!(
        pos_err <= tol.position + 1e-9,
        "position {pos_err} > {}",
        tol.position
    );
    let q = row.rotation;
    let row_rot =
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
    let rot_err = angle_between(
        &(turn * row_rot.to_rotation_matrix()),
        &hand.rotation.to_rotation_matrix(),
    );
    assert!(
        rot_err <= tol.rotation + 1e-9,
        "rotation {rot_err} > {}",
        tol.rotation
    );
    // Refined joints reproduce the hand pose.
    if let Some(qv) = &p.q {
        assert_reaches(qv, &hand);
    }
    assert_footprint_clear(scene, planner, &p.base);
}

/// Re-verifies the whole-body refinement of `p` (the table's pose, verified by [`verify`]): the
/// hand pose recomputed from the refined base, the FK of the refined `q`, the joint limits, the
/// footprint, the arm against the obstacles, the floor and itself, and the drive from `from`
/// (the start, or the pick pose of a two-pose plan); `common` for the place of a common pose.
fn verify_whole_body(
    scene: &Scene,
    planner: &Planner<'_>,
    p: &Placement,
    w: &WholeBody,
    from: &BasePose,
    common: bool,
) {
    let f = fixture();
    let hand = recomputed_hand_at(scene, p, &w.base);
    let err = (hand.translation.vector - w.hand_in_arm_base.translation.vector).norm();
    assert!(err < 1e-9, "whole_body.hand_in_arm_base is off by {err} m");
    assert_reaches(&w.q, &hand);
    assert!(
        w.residual.0 < 1e-4 && w.residual.1 < 1e-3,
        "{:?}",
        w.residual
    );
    assert_footprint_clear(scene, planner, &w.base);
    // The arm at the refined q against the obstacles (in the arm base frame), the floor and
    // itself.
    let model = &f.robot.kinematics.arm;
    let mut data = model.new_data();
    forward_kinematics(model, &mut data, &w.q);
    let to_arm = w.arm_base_in_world.inverse();
    let boxes: Vec<BoxObstacle> = scene
        .obstacles
        .iter()
        .map(|o| {
            let b = o.shape.bounding_box();
            let pose = to_arm
                * Isometry3::from_parts(
                    b.centre.into(),
                    nalgebra::UnitQuaternion::from_matrix(&b.rot),
                );
            BoxObstacle {
                pose: Pose::from_isometry(&pose),
                half: b.half,
                min_body: 1,
            }
        })
        .collect();
    assert_eq!(
        check_obstacles(model, &data, &boxes, 0.0),
        None,
        "arm in an obstacle at {:?}",
        w.base
    );
    assert!(
        matches!(check_collisions(model, &data), Contact::Free),
        "arm in the floor or itself"
    );
    // The refined base is drivable, and no farther from the ranking's goal than the table's.
    let drive = planner
        .drive_length(scene, from, &w.base)
        .unwrap_or_else(|| panic!("refined base {:?} is not drivable from {from:?}", w.base));
    let gain = from.distance(&p.base) - from.distance(&w.base);
    if common {
        assert_eq!(w.path_length, Some(0.0));
    } else {
        assert!(
            (drive - w.path_length.unwrap()).abs() < 1e-9,
            "{drive} vs {:?}",
            w.path_length
        );
        assert!((gain - w.gain).abs() < 1e-9, "gain {} vs {gain}", w.gain);
    }
    assert!(w.gain >= -1e-12, "refinement moved away: {}", w.gain);
}

/// `q` is within the arm's limits and its forward kinematics reproduces `hand` (arm base frame)
/// within 1e-4 m and 1e-3 rad.
fn assert_reaches(qv: &[f64], hand: &Isometry3<f64>) {
    let f = fixture();
    let h = hand.translation.vector;
    {
        let model = &f.robot.kinematics.arm;
        assert!(
            model.within_limits(qv, 1e-9),
            "q outside the limits: {qv:?}"
        );
        let mut data = model.new_data();
        let tcp = *forward_kinematics(model, &mut data, qv);
        let dp = (tcp.pos - h).norm();
        let dr = angle_between(
            &Rotation3::from_matrix_unchecked(tcp.rot),
            &hand.rotation.to_rotation_matrix(),
        );
        assert!(
            dp < 1e-4 && dr < 1e-3,
            "FK(q) misses the hand by {dp} m, {dr} rad"
        );
    }
}

/// The footprint at `base`, grown by the margin, clears every obstacle below the base top
/// (points sampled over the grown rectangle).
fn assert_footprint_clear(scene: &Scene, planner: &Planner<'_>, base: &graspmap_query::BasePose) {
    let f = fixture();
    let margin = planner.options().footprint_margin;
    let fp = &f.robot.footprint;
    let (mut lo, mut hi) = (
        Vector2::repeat(f64::INFINITY),
        Vector2::repeat(f64::NEG_INFINITY),
    );
    for v in fp {
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    let (s, c) = base.yaw.sin_cos();
    let n = 24;
    for i in 0..=n {
        for j in 0..=n {
            let l = Vector2::new(
                lo.x - margin + (hi.x - lo.x + 2.0 * margin) * i as f64 / n as f64,
                lo.y - margin + (hi.y - lo.y + 2.0 * margin) * j as f64 / n as f64,
            );
            // Keep points within the margin of the (rectangular) footprint's outline.
            let w = Vector2::new(base.x + c * l.x - s * l.y, base.y + s * l.x + c * l.y);
            for o in &scene.obstacles {
                if o.shape.z_range().0 < f.robot.base_height {
                    assert!(
                        !inside_outline(&o.shape, w),
                        "footprint point {w:?} of base {:?} lies in {}",
                        base,
                        o.name
                    );
                }
            }
        }
    }
}

fn verify_plan(scene: &Scene, planner: &Planner<'_>, plan: &Plan) {
    if let Some(pick) = &plan.pick {
        verify_answer(scene, planner, pick, plan.place.as_ref());
    }
    for a in &plan.alternatives {
        verify_answer(scene, planner, &a.pick, a.place.as_ref());
    }
}

fn verify_answer(
    scene: &Scene,
    planner: &Planner<'_>,
    pick: &Placement,
    place: Option<&Placement>,
) {
    verify(scene, planner, pick);
    if let Some(w) = &pick.whole_body {
        verify_whole_body(scene, planner, pick, w, &scene.start, false);
    }
    let Some(place) = place else { return };
    verify(scene, planner, place);
    if let Some(w) = &place.whole_body {
        let common = pick.base == place.base;
        let from = match (&pick.whole_body, common) {
            (_, true) => scene.start,
            (Some(pw), false) => pw.base,
            (None, false) => pick.base,
        };
        verify_whole_body(scene, planner, place, w, &from, common);
        if common {
            assert_eq!(
                pick.whole_body.as_ref().map(|w| w.base),
                Some(w.base),
                "one refined base"
            );
        }
    }
}

#[test]
fn reference_table_matches_the_robot_files() {
    let source = graspmap_robot::Robot::from_dir(repo().join("robots/mobile-ur5")).unwrap();
    let sampling =
        graspmap_table_gen::presets::resolve(&source, "coarse", &Default::default()).unwrap();
    let solver = graspmap_table_gen::SolverSettings::for_model(&source.arm);
    let job = graspmap_table_gen::Job {
        robot: source,
        sampling,
        solver,
        out: repo().join("tables/reference"),
        threads: 1,
        shard: graspmap_table::Shard::UNSHARDED,
        resume: false,
        force: false,
        wave_nodes: 64,
        stop_after_waves: None,
    };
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
const BLOCK_ON_TABLE: &str = include_str!("data/block-on-table.toml");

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

#[path = "support/scenes.rs"]
mod scenes;

#[path = "support/brute.rs"]
mod brute;

mod safety;

#[test]
fn the_whole_body_answer_is_within_3_cm_of_a_brute_force_best() {
    // Distance-only ranking, as the optimality gap is defined, and the brute force's checks:
    // no arm or gripper margin, no base tolerance.
    let planner = planner(QueryOptions {
        weights: graspmap_query::Weights {
            distance: 1.0,
            beta: 0.0,
        },
        arm_margin: 0.0,
        gripper_margin: 0.0,
        base_tolerance: graspmap_query::BaseTolerance::NONE,
        ..QueryOptions::default()
    });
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

use scenes::{Lcg, Table, TwoTables};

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

#[test]
fn bad_scenes_name_the_field() {
    let cases: [(&str, &str); 6] = [
        ("[start]\nx = 0.0\ny = 0.0\nz = 1.0\n", "z"),
        (
            &BLOCK_ON_TABLE.replace("size = [0.8, 0.8, 0.72]", "size = [0.8, -0.8, 0.72]"),
            "obstacles[0].size",
        ),
        (
            &BLOCK_ON_TABLE.replace("step_deg = 10.0", "step_deg = 0.0"),
            "grasps[0].step_deg",
        ),
        (
            &BLOCK_ON_TABLE.replace("free_axis = [0.0, 0.0, 1.0]", "free_axis = [0.0, 0.0, 0.0]"),
            "grasps[0].free_axis",
        ),
        (
            &BLOCK_ON_TABLE.replace("name = \"table\"", "name = \"table\"\nshape = \"cone\""),
            "obstacles[0].shape",
        ),
        (
            &BLOCK_ON_TABLE.replace("pick = { xyz = [1.2, 0.0, 0.78] }", ""),
            "pick",
        ),
    ];
    for (text, field) in cases {
        let err = Scene::from_toml_str(text).expect_err(field).to_string();
        assert!(err.contains(field), "error {err:?} does not name {field}");
    }
}

#[cfg(feature = "cli")]
mod cli {
    use super::*;
    use std::process::Command;

    fn base_pose(args: &[&str]) -> std::process::Output {
        Command::new(env!("CARGO_BIN_EXE_base-pose"))
            .current_dir(repo())
            .args(args)
            .output()
            .unwrap()
    }

    #[test]
    fn margin_and_tolerance_flags_reach_the_answer_and_bad_ones_exit_2() {
        let table = reference_table();
        let run = |extra: &[&str]| {
            let mut args = vec![
                "--table",
                table.to_str().unwrap(),
                "--robot",
                "robots/mobile-ur5",
                "--scene",
                "docs/examples/two-tables.toml",
                "--json",
            ];
            args.extend_from_slice(extra);
            base_pose(&args)
        };
        let o = run(&["--max-tolerance", "--arm-margin", "0.05"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let t = &v["pick"]["base_tolerance"];
        assert_eq!(t["xy"].as_f64(), Some(0.03));
        assert!(t["max"]["xy"].as_f64().unwrap() >= 0.03, "{t}");
        let arm = v["pick"]["whole_body"]["clearance"]["arm"]["distance"]
            .as_f64()
            .unwrap();
        assert!(arm >= 0.05 - 1e-9, "{arm}");
        let o = run(&["--no-base-tolerance"]);
        assert!(o.status.success());
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["pick"]["base_tolerance"]["xy"].as_f64(), Some(0.0));
        assert!(v["pick"]["base_tolerance"]["max"].is_null());
        let o = run(&["--gripper-margin=-0.01"]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("gripper_margin"));
        let o = run(&["--no-base-tolerance", "--base-tolerance-xy", "0.05"]);
        assert_eq!(o.status.code(), Some(2), "the two contradict each other");
    }

    #[test]
    fn json_output_has_the_documented_fields() {
        let table = reference_table();
        let o = base_pose(&[
            "--table",
            table.to_str().unwrap(),
            "--robot",
            "robots/mobile-ur5",
            "--scene",
            "docs/examples/far-table.toml",
            "--top",
            "2",
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["mode"], "two");
        assert!(v["reason"].is_string());
        assert!(v["elapsed_ms"].as_f64().unwrap() > 0.0);
        for phase in ["pick", "place"] {
            let p = &v[phase];
            for key in ["x", "y", "yaw"] {
                assert!(p["base"][key].is_f64(), "{phase}.base.{key}");
            }
            for key in ["arm_base_in_world", "hand_in_world", "hand_in_arm_base"] {
                let m = p[key].as_array().unwrap();
                assert_eq!(m.len(), 4);
                assert_eq!(
                    m[3],
                    serde_json::json!([0.0, 0.0, 0.0, 1.0]),
                    "{phase}.{key}"
                );
            }
            assert_eq!(p["q"].as_array().unwrap().len(), 6);
            assert_eq!(p["beta_range_deg"].as_array().unwrap().len(), 2);
            assert!(p["grasp"]["index"].is_u64());
            let w = &p["whole_body"];
            assert!(
                w["gain"].as_f64().unwrap() >= 0.0,
                "{phase}.whole_body.gain"
            );
            assert_eq!(w["q"].as_array().unwrap().len(), 6);
            assert!(w["base"]["x"].is_f64() && w["stop"].is_string());
            assert!(p["score"]["total"].is_f64());
        }
        assert_eq!(v["alternatives"].as_array().unwrap().len(), 1);
    }

    #[test]
    fn exit_codes_and_errors() {
        let table = reference_table();
        let t = table.to_str().unwrap();
        let none = base_pose(&[
            "--table",
            t,
            "--robot",
            "robots/mobile-ur5",
            "--scene",
            "docs/examples/high-shelf.toml",
        ]);
        assert_eq!(none.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&none.stdout).contains("out of reach"));
        // The robot's directory holding one table is accepted as --table.
        let ok = base_pose(&[
            "--table",
            "tables/reference/mobile-ur5",
            "--robot",
            "robots/mobile-ur5",
            "--scene",
            "docs/examples/two-tables.toml",
            "--no-refine",
        ]);
        assert_eq!(
            ok.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&ok.stderr)
        );
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, "[start]\nx = 0.0\ny = 0.0\n[object]\nname = \"b\"\nsize = [0.1, 0.1, 0.1]\npick = { xyz = [1.0, 0.0, 0.5] }\ngrasps = []\n").unwrap();
        let o = base_pose(&[
            "--table",
            t,
            "--robot",
            "robots/mobile-ur5",
            "--scene",
            bad.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("bad.toml") && err.contains("grasps"), "{err}");
        // A table of another robot.
        let o = base_pose(&[
            "--table",
            t,
            "--robot",
            "robots/ur5",
            "--scene",
            "docs/examples/two-tables.toml",
        ]);
        assert_eq!(o.status.code(), Some(2));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("mobile"),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let o = base_pose(&[
            "--table",
            "no/such/dir",
            "--robot",
            "robots/mobile-ur5",
            "--scene",
            "docs/examples/two-tables.toml",
        ]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/dir"));
        // A bad argument.
        let o = base_pose(&["--table", t, "--top", "many"]);
        assert_eq!(o.status.code(), Some(2));
    }

    fn two_tables_args(table: &Path) -> Vec<String> {
        [
            "--table",
            table.to_str().unwrap(),
            "--robot",
            "robots/mobile-ur5",
            "--scene",
            "docs/examples/two-tables.toml",
            "--json",
        ]
        .map(String::from)
        .to_vec()
    }

    #[test]
    fn help_documents_the_exit_codes() {
        let o = base_pose(&["--help"]);
        assert_eq!(o.status.code(), Some(0));
        let help = String::from_utf8_lossy(&o.stdout);
        for line in [
            "0  a plan was found",
            "1  the run was valid",
            "2  bad input",
            "3  a failure while running",
        ] {
            assert!(help.contains(line), "--help lacks {line:?}:\n{help}");
        }
    }

    #[test]
    fn a_full_disk_is_reported_with_exit_code_3() {
        let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
            eprintln!("no /dev/full here: skipped");
            return;
        };
        let o = Command::new(env!("CARGO_BIN_EXE_base-pose"))
            .current_dir(repo())
            .args(two_tables_args(&reference_table()))
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(3));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.starts_with("base-pose: error: cannot write the plan to stdout: "),
            "{err}"
        );
    }

    #[test]
    fn a_closed_pipe_ends_quietly_with_the_runs_code() {
        use std::process::Stdio;
        // A plan and no plan: the reader closes the pipe before the first byte either way.
        for (scene, code) in [
            ("docs/examples/two-tables.toml", 0),
            ("docs/examples/high-shelf.toml", 1),
        ] {
            let table = reference_table();
            let mut args = two_tables_args(&table);
            args[5] = scene.to_string();
            let mut child = Command::new(env!("CARGO_BIN_EXE_base-pose"))
                .current_dir(repo())
                .args(&args)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            drop(child.stdout.take());
            let o = child.wait_with_output().unwrap();
            assert_eq!(o.status.code(), Some(code), "{scene}");
            assert!(
                o.stderr.is_empty(),
                "{}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }

    #[test]
    fn a_stale_table_is_bad_input() {
        // The reference table with its robot.toml edited: the digests no longer match.
        let dir = tempfile::tempdir().unwrap();
        let robot = dir.path().join("robot");
        std::fs::create_dir(&robot).unwrap();
        for entry in std::fs::read_dir(repo().join("robots/mobile-ur5")).unwrap() {
            let p = entry.unwrap().path();
            if p.is_file() {
                std::fs::copy(&p, robot.join(p.file_name().unwrap())).unwrap();
            }
        }
        let toml = robot.join("robot.toml");
        let text = std::fs::read_to_string(&toml).unwrap();
        std::fs::write(&toml, format!("{text}\n# edited\n")).unwrap();
        let mut args = two_tables_args(&reference_table());
        args[3] = robot.to_str().unwrap().to_string();
        let o = Command::new(env!("CARGO_BIN_EXE_base-pose"))
            .current_dir(repo())
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("stale") && err.contains("robot.toml"), "{err}");
    }
}

#[test]
#[allow(deprecated)]
fn the_old_search_paths_still_build_a_planner() {
    use graspmap_query::search;
    let f = fixture();
    let opts = search::QueryOptions {
        weights: search::Weights::default(),
        ..search::QueryOptions::default()
    };
    let planner: Result<search::Planner<'_>, search::PlanError> =
        search::Planner::new(&f.index, &f.robot, opts);
    let plan = planner.expect("planner").plan(&scene("two-tables.toml"));
    assert_eq!(plan.mode, Mode::Single);
    // A bad option through the old path is the crate's one error, with its kind.
    let err = search::Planner::new(
        &f.index,
        &f.robot,
        search::QueryOptions {
            top_k: 0,
            ..search::QueryOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(err.kind(), graspmap_query::ErrorKind::InvalidOption);
    assert_eq!(err.field(), Some("top_k"));
}

mod api {
    //! The entry points a program (or a binding) builds on: finding the table, a shared planner,
    //! the options' checks, scenes as JSON.
    use super::*;
    use graspmap_query::{ErrorKind, find_table};
    use std::sync::Arc;

    #[test]
    fn find_table_names_the_one_table_and_refuses_none_or_several() {
        let table = reference_table();
        let folder = repo().join("tables/reference/mobile-ur5");
        assert_eq!(find_table(&folder).unwrap(), table);
        assert_eq!(find_table(&table).unwrap(), table);
        // A sharded table without its merged manifest is a table directory by its part names.
        let tmp = tempfile::tempdir().unwrap();
        let one = tmp.path().join("v1-a");
        std::fs::create_dir(&one).unwrap();
        std::fs::write(one.join("grasps-1-of-2.parquet"), b"").unwrap();
        std::fs::create_dir(tmp.path().join("notes")).unwrap();
        std::fs::write(tmp.path().join("README"), b"").unwrap();
        assert_eq!(find_table(tmp.path()).unwrap(), one);
        assert_eq!(find_table(&one).unwrap(), one);
        // Two tables: both named, sorted.
        let two = tmp.path().join("v1-b");
        std::fs::create_dir(&two).unwrap();
        std::fs::write(two.join("manifest.json"), b"{}").unwrap();
        let err = find_table(tmp.path()).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Table);
        assert_eq!(err.path(), Some(tmp.path()));
        assert!(
            err.to_string()
                .ends_with("holds 2 tables (v1-a, v1-b); name one of them"),
            "{err}"
        );
        // No table at all.
        let err = find_table(tmp.path().join("notes")).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Table);
        assert!(err.to_string().contains("not a table directory"), "{err}");
        // A directory that does not exist: the I/O error is the cause.
        let missing = tmp.path().join("missing");
        let err = find_table(&missing).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Table);
        assert_eq!(err.path(), Some(missing.as_path()));
        let cause = std::error::Error::source(&err).expect("the I/O error");
        assert!(cause.downcast_ref::<std::io::Error>().is_some(), "{cause}");
    }

    #[test]
    fn a_shared_planner_plans_as_a_borrowing_one() {
        let f = fixture();
        let shared = Planner::shared(
            Arc::new(f.index.clone()),
            Arc::new(f.robot.clone()),
            QueryOptions {
                top_k: 2,
                ..QueryOptions::default()
            },
        )
        .unwrap();
        let borrowed = planner(QueryOptions {
            top_k: 2,
            ..QueryOptions::default()
        });
        assert_eq!(shared.options(), borrowed.options());
        assert_eq!(shared.robot().name, "mobile-ur5");
        assert_eq!(shared.index().dir(), reference_table());
        for name in ["two-tables.toml", "far-table.toml", "high-shelf.toml"] {
            let s = scene(name);
            let (mut a, mut b) = (shared.plan(&s), borrowed.plan(&s));
            a.elapsed_ms = 0.0;
            b.elapsed_ms = 0.0;
            assert_eq!(a, b, "{name}");
        }
        // A shared planner is 'static: it moves into a thread.
        let s = scene("two-tables.toml");
        let there = std::thread::spawn(move || shared.plan(&s)).join().unwrap();
        assert_eq!(there.mode, Mode::Single);
    }

    #[test]
    fn options_out_of_range_are_refused_by_name() {
        let f = fixture();
        let d = QueryOptions::default();
        let tol = graspmap_query::LookupTolerance {
            position: 0.05,
            rotation: 0.1,
        };
        let cases: Vec<(&str, QueryOptions)> = vec![
            (
                "weights.distance",
                QueryOptions {
                    weights: graspmap_query::Weights {
                        distance: f64::NAN,
                        beta: 0.1,
                    },
                    ..d.clone()
                },
            ),
            (
                "weights.beta",
                QueryOptions {
                    weights: graspmap_query::Weights {
                        distance: 1.0,
                        beta: f64::INFINITY,
                    },
                    ..d.clone()
                },
            ),
            (
                "footprint_margin",
                QueryOptions {
                    footprint_margin: -0.1,
                    ..d.clone()
                },
            ),
            (
                "support_tolerance",
                QueryOptions {
                    support_tolerance: f64::NAN,
                    ..d.clone()
                },
            ),
            (
                "tolerance.position",
                QueryOptions {
                    tolerance: Some(graspmap_query::LookupTolerance {
                        position: 0.0,
                        ..tol
                    }),
                    ..d.clone()
                },
            ),
            (
                "tolerance.rotation",
                QueryOptions {
                    tolerance: Some(graspmap_query::LookupTolerance {
                        rotation: f64::NAN,
                        ..tol
                    }),
                    ..d.clone()
                },
            ),
            (
                "height_tolerance",
                QueryOptions {
                    height_tolerance: Some(-1.0),
                    ..d.clone()
                },
            ),
            (
                "top_k",
                QueryOptions {
                    top_k: 0,
                    ..d.clone()
                },
            ),
            (
                "beam",
                QueryOptions {
                    beam: 0,
                    ..d.clone()
                },
            ),
            (
                "seeds_per_candidate",
                QueryOptions {
                    seeds_per_candidate: 0,
                    ..d.clone()
                },
            ),
            (
                "grid_resolution",
                QueryOptions {
                    grid_resolution: 0.0,
                    ..d.clone()
                },
            ),
            (
                "uniform_yaw_step",
                QueryOptions {
                    uniform_yaw_step: f64::NAN,
                    ..d.clone()
                },
            ),
        ];
        for (option, opts) in cases {
            let err = Planner::new(&f.index, &f.robot, opts).expect_err(option);
            assert_eq!(err.kind(), ErrorKind::InvalidOption, "{option}: {err}");
            assert_eq!(err.field(), Some(option), "{err}");
            assert!(
                err.to_string().starts_with(&format!("option {option}: ")),
                "{err}"
            );
        }
        // The edges of the ranges are valid.
        let edge = QueryOptions {
            footprint_margin: 0.0,
            support_tolerance: 0.0,
            height_tolerance: Some(0.0),
            max_checks: 0,
            tolerance: Some(tol),
            ..d
        };
        assert!(Planner::new(&f.index, &f.robot, edge).is_ok());
    }

    /// The TOML scene's fields as a JSON value.
    fn as_json(toml_text: &str) -> serde_json::Value {
        serde_json::to_value(toml::from_str::<toml::Value>(toml_text).unwrap()).unwrap()
    }

    fn assert_same_scene(a: &Scene, b: &Scene) {
        assert_eq!(a.start, b.start);
        assert_eq!(a.obstacles, b.obstacles);
        assert_eq!(a.object, b.object);
        assert_eq!(a.grasps, b.grasps);
    }

    #[test]
    fn json_scenes_are_the_toml_scenes() {
        let tmp = tempfile::tempdir().unwrap();
        for name in ["two-tables.toml", "far-table.toml", "high-shelf.toml"] {
            let path = repo().join("docs/examples").join(name);
            let text = std::fs::read_to_string(&path).unwrap();
            let toml_scene = Scene::from_file(&path).unwrap();
            let value = as_json(&text);
            assert_same_scene(&Scene::from_json_value(value.clone()).unwrap(), &toml_scene);
            let json_text = serde_json::to_string(&value).unwrap();
            assert_same_scene(&Scene::from_json_str(&json_text).unwrap(), &toml_scene);
            // A .json file is read as JSON.
            let json_path = tmp.path().join(name.replace(".toml", ".json"));
            std::fs::write(&json_path, &json_text).unwrap();
            assert_same_scene(&Scene::from_file(&json_path).unwrap(), &toml_scene);
        }
    }

    #[test]
    fn bad_json_scenes_name_the_field_path() {
        let good = as_json(BLOCK_ON_TABLE);
        let with = |edit: &dyn Fn(&mut serde_json::Value)| {
            let mut v = good.clone();
            edit(&mut v);
            Scene::from_json_value(v).unwrap_err()
        };
        let cases: Vec<(serde_json::Value, &str)> = vec![
            (
                serde_json::json!({"start": {"x": 0.0}}),
                "start: missing field `y`",
            ),
            (
                {
                    let mut v = good.clone();
                    v["grasps"][0]["rpy"] = serde_json::json!([1.0, 2.0]);
                    v
                },
                "grasps[0].rpy: invalid length 2, expected an array of length 3",
            ),
            (
                {
                    let mut v = good.clone();
                    v["obstacles"][0]["colour"] = serde_json::json!("red");
                    v
                },
                "obstacles[0].colour: unknown field `colour`, expected one of `name`, `shape`, `center`, `size`, `yaw`, `radius`, `height`",
            ),
            (
                {
                    let mut v = good.clone();
                    v["object"]["size"][0] = serde_json::json!("big");
                    v
                },
                "object.size[0]: invalid type: string \"big\", expected f64",
            ),
        ];
        for (value, expected) in cases {
            let err = Scene::from_json_value(value).unwrap_err();
            assert_eq!(err.kind(), ErrorKind::Scene);
            assert_eq!(err.to_string(), format!("<scene>: {expected}"));
        }
        // Range checks are the TOML form's.
        let err = with(&|v| v["obstacles"][0]["size"][1] = serde_json::json!(-0.8));
        assert_eq!(err.field(), Some("obstacles[0].size"));
        assert_eq!(
            err.to_string(),
            "<scene>: obstacles[0].size: must be positive"
        );
        // Trailing text after the object.
        let text = format!("{} []", serde_json::to_string(&good).unwrap());
        let err = Scene::from_json_str(&text).unwrap_err();
        assert!(err.to_string().contains("trailing characters"), "{err}");
    }

    #[test]
    fn scene_lengths_and_grasp_steps_are_bounded() {
        for (from, to, field) in [
            ("x = 0.0", "x = 1e300", "start"),
            (
                "center = [1.5, 0.0, 0.36]",
                "center = [1.5, 0.0, 1e9]",
                "obstacles[0].center",
            ),
            (
                "size = [0.8, 0.8, 0.72]",
                "size = [0.8, 2e4, 0.72]",
                "obstacles[0].size",
            ),
            (
                "pick = { xyz = [1.2, 0.0, 0.78] }",
                "pick = { xyz = [-1e5, 0.0, 0.78] }",
                "object.pick.xyz",
            ),
            ("step_deg = 10.0", "step_deg = 0.01", "grasps[0].step_deg"),
        ] {
            assert!(BLOCK_ON_TABLE.contains(from), "{from}");
            let err = Scene::from_toml_str(&BLOCK_ON_TABLE.replace(from, to)).unwrap_err();
            assert_eq!(err.field(), Some(field), "{err}");
        }
        // At the bounds a scene is valid.
        let edge = BLOCK_ON_TABLE
            .replace("x = 0.0", "x = -10000.0")
            .replace("step_deg = 10.0", "step_deg = 0.1");
        assert_eq!(
            Scene::from_toml_str(&edge)
                .unwrap()
                .grasps
                .instances()
                .len(),
            3600
        );
    }
}

#[test]
fn the_bench_scene_files_are_the_seeded_sets() {
    let dir = repo().join("crates/query/benches/scenes");
    for far in [false, true] {
        for (i, text) in scenes::bench_set(far).iter().enumerate() {
            let path = dir.join(scenes::bench_file_name(far, i));
            let file = std::fs::read_to_string(&path).unwrap_or_else(|e| {
                panic!(
                    "{}: {e}; run `cargo run -p graspmap-query --example bench_scenes`",
                    path.display()
                )
            });
            let body: String = file
                .lines()
                .filter(|l| !l.starts_with("# Scene "))
                .map(|l| format!("{l}\n"))
                .collect();
            assert_eq!(
                &body,
                text,
                "{} is not the generated scene; run `cargo run -p graspmap-query --example bench_scenes`",
                path.display()
            );
            // And it reads back as the same scene.
            let (a, b) = (
                Scene::from_file(&path).unwrap(),
                Scene::from_toml_str(text).unwrap(),
            );
            assert_eq!(
                (a.start, &a.obstacles, &a.object),
                (b.start, &b.obstacles, &b.object)
            );
        }
    }
}
