//! End-to-end tests of the query against the committed reference table of `robots/mobile-ur5`.
//!
//! Every pose a test gets back is re-verified without the search's own code: the hand pose in
//! the arm base frame is recomputed from the base pose, the mount in `robot.toml` and the scene's
//! object pose and grasp; the table row the answer names is read with the table reader and must
//! be reachable, with its target (turned about z onto the hand's pan, the table's symmetry) within
//! the look-up tolerance of that hand pose; the refined `q` goes through the kinematics crate's
//! forward kinematics and must reproduce the hand pose within 1e-4 m and 1e-3 rad, within limits;
//! and points sampled over the grown footprint must lie outside every obstacle's outline.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use graspmap_kinematics::{
    BoxObstacle, Contact, Pose, check_collisions, check_obstacles, forward_kinematics,
};
use graspmap_query::{
    BasePose, MobileRobot, Mode, ObstacleShape, Placement, Plan, Planner, QueryOptions, Reason,
    Scene, TableIndex, WholeBody,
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
        let index = TableIndex::load(&table, robot.symmetry()).expect("reference table loads");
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
    let mount = kin.config.mobile.as_ref().unwrap().mount.unwrap();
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
        ObstacleShape::Mesh(ref m) => m.piece_vertices().any(|v| {
            // A piece below the base's top, by the convex outline of its vertices: `p` is
            // inside when no edge between two vertices has every vertex on one side and `p`
            // strictly on the other.
            let low =
                v.iter().map(|q| q.z).fold(f64::INFINITY, f64::min) < fixture().robot.base_height;
            low && v.iter().all(|a| {
                v.iter().all(|b| {
                    let e = (b - a).xy();
                    if e.norm() < 1e-12 {
                        return true;
                    }
                    let side = |q: Vector2<f64>| e.perp(&(q - a.xy()));
                    let (lo, hi) = v.iter().fold((0.0f64, 0.0f64), |(lo, hi), q| {
                        let s = side(q.xy());
                        (lo.min(s), hi.max(s))
                    });
                    let sp = side(p);
                    !((lo >= -1e-12 && sp < -1e-9) || (hi <= 1e-12 && sp > 1e-9))
                })
            })
        }),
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
    let model = &f.robot.kinematics().arm;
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
        let model = &f.robot.kinematics().arm;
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

/// The `table-gen` job for `robots/<name>` at `preset` into `out`.
fn table_job(name: &str, preset: &str, out: &Path) -> graspmap_table_gen::Job {
    arm_table_job(name, None, preset, out)
}

/// The `table-gen` job for the arm `arm` of `robots/<name>` (its top-level arm for `None`).
fn arm_table_job(
    name: &str,
    arm: Option<&str>,
    preset: &str,
    out: &Path,
) -> graspmap_table_gen::Job {
    let dir = repo().join("robots").join(name);
    let source = match arm {
        None => graspmap_robot::Robot::from_dir(dir).unwrap(),
        Some(arm) => graspmap_robot::Robot::from_dir_arm(dir, arm).unwrap(),
    };
    let sampling =
        graspmap_table_gen::presets::resolve(&source, preset, &Default::default()).unwrap();
    let solver = graspmap_table_gen::SolverSettings::for_model(&source.arm);
    graspmap_table_gen::Job {
        robot: source,
        sampling,
        solver,
        out: out.to_owned(),
        threads: 2,
        shard: graspmap_table::Shard::UNSHARDED,
        resume: false,
        force: false,
        wave_nodes: 64,
        stop_after_waves: None,
    }
}

/// A coarse table of `robots/<name>` in `out`, generated as `table-gen` does.
fn coarse_table(name: &str, out: &Path) -> PathBuf {
    let job = table_job(name, "coarse", out);
    graspmap_table_gen::run(&job, &|_| {}).unwrap();
    job.table_dir().unwrap()
}

const BLOCK_ON_TABLE: &str = include_str!("data/block-on-table.toml");

#[path = "support/scenes.rs"]
mod scenes;

#[path = "support/brute.rs"]
mod brute;

#[path = "support/building.rs"]
mod building;

mod api;
#[cfg(feature = "cli")]
mod cli;
mod maps;
mod meshes;
mod modes;
mod planar;
mod pr2;
mod refinement;
mod replay;
mod safety;
mod tiago;
mod torso;
mod views;
