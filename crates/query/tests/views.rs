//! Plans in 3D (`graspmap_query::view`), read back from the glTF binary: the robot stands at the
//! returned base, its hand on the grasp the JSON reports, every obstacle and the candidates are
//! there, and `base-pose --glb` writes the same file or nothing.

use super::*;

use graspmap_query::Phase;
use graspmap_query::survey::Verdict;
use graspmap_query::view::{ViewOptions, plan_view};
use graspmap_robot::looks::LookSource;
use graspmap_view::Glb;

/// The angle (rad) between two rotations.
fn angle(a: &nalgebra::Matrix3<f64>, b: &nalgebra::Matrix3<f64>) -> f64 {
    let r = a.transpose() * b;
    ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
}

fn view_of(planner: &Planner<'_>, scene: &Scene, plan: &Plan) -> Glb {
    let looks = graspmap_query::view::looks(planner.robot());
    let view = plan_view(planner, scene, plan, &looks, ViewOptions::default()).unwrap();
    Glb::from_bytes(&view.to_glb()).unwrap()
}

#[test]
fn the_robot_stands_at_the_returned_base_with_its_hand_on_the_grasp() {
    let planner = planner(QueryOptions::default());
    let robot = planner.robot();
    let base_link = &robot.kinematics().mobile.as_ref().unwrap().base_link;
    for name in [
        "two-tables.toml",
        "far-table.toml",
        "room.toml",
        "mesh-table.toml",
    ] {
        let scene = scene(name);
        let plan = planner.plan(&scene);
        assert_ne!(plan.mode, Mode::None, "{name}");
        let glb = view_of(&planner, &scene, &plan);
        for p in plan.pick.iter().chain(&plan.place) {
            let phase = p.phase.as_str();
            // The hand node, by forward kinematics of the solid robot, on the JSON's
            // `hand_in_world` (the whole-body refinement's residual is far below 1e-5).
            let hand = glb.world_pose(&format!("hand/{phase}")).unwrap();
            let want = Pose::from_isometry(&p.hand_in_world);
            assert!((hand.pos - want.pos).norm() < 1e-5, "{name} {phase}");
            assert!(angle(&hand.rot, &want.rot) < 1e-4, "{name} {phase}");
            let grasp = glb.world_pose(&format!("grasp/{phase}")).unwrap();
            assert!((grasp.pos - want.pos).norm() < 1e-9);
            // The base link at the returned (whole-body) base: x, y on the floor, turned by yaw.
            let wb = p.whole_body.as_ref().unwrap();
            let base = glb
                .world_pose(&format!("robot/{phase}/{base_link}"))
                .unwrap();
            assert!((base.pos.xy() - Vector2::new(wb.base.x, wb.base.y)).norm() < 1e-9);
            let x = base.rot.column(0);
            assert!((x.y.atan2(x.x) - wb.base.yaw).abs() < 1e-9, "{name}");
            // The table's pose, faint, at the table's base.
            let table = glb
                .world_pose(&format!("robot/{phase}-table/{base_link}"))
                .unwrap();
            assert!((table.pos.xy() - Vector2::new(p.base.x, p.base.y)).norm() < 1e-9);
        }
        for o in &scene.obstacles {
            let node = glb.node(&format!("scene/{}", o.name)).unwrap();
            assert_eq!(node.primitives[0].0, 4, "an obstacle is triangles");
        }
        assert!(glb.node("object/pick").is_some() && glb.node("start").is_some());
        if scene.map.is_some() {
            assert!(
                glb.positions("drive/pick", 1).len() >= 2,
                "{name}: the drive"
            );
            assert!(glb.node("scene/map").is_some());
        }
        // The candidates' points add up to the survey of the pick's grasp, and the table pose
        // the plan returned is among the feasible ones.
        let pick = plan.pick.as_ref().unwrap();
        let surveyed = planner.survey(&scene, Phase::Pick, pick.grasp);
        let mut drawn = 0;
        for v in Verdict::ALL {
            let n = glb
                .positions(&format!("candidates/pick/{}", v.as_str()), 0)
                .len();
            assert_eq!(n, surveyed.iter().filter(|s| s.verdict == v).count());
            drawn += n;
        }
        assert_eq!(drawn, surveyed.len());
        // A common pose is a candidate of either phase's rings; the poses of two are each their
        // own phase's.
        let common = plan.mode == Mode::Single && plan.place.is_some();
        for p in plan.pick.iter().chain(&plan.place) {
            let phases: &[Phase] = if common {
                &[Phase::Pick, Phase::Place]
            } else {
                std::slice::from_ref(&p.phase)
            };
            let found = phases.iter().any(|&phase| {
                planner.survey(&scene, phase, p.grasp).iter().any(|s| {
                    s.verdict == Verdict::Feasible
                        && s.base.distance(&p.base) < 1e-9
                        && (s.base.yaw - p.base.yaw).abs() < 1e-9
                })
            });
            assert!(
                found,
                "{name}: the returned pose is a feasible candidate of the survey"
            );
        }
    }
}

#[test]
fn a_survey_agrees_with_the_planners_own_checks() {
    // Each verdict is what the public checks say: a footprint refusal has a footprint that
    // overlaps an obstacle (grown by the scene's margin; the object is an obstacle at the pick),
    // a reach refusal has no feasible look-up, a feasible candidate's look-up is feasible and
    // its footprint free.
    let planner = planner(QueryOptions::default());
    let scene = scene("two-tables.toml");
    let surveyed = planner.survey(&scene, Phase::Pick, (0, 0.0));
    assert!(surveyed.len() > 100, "{}", surveyed.len());
    let hand = scene.object.pick * scene.grasps.instances()[0].pose;
    let mut seen = std::collections::HashSet::new();
    for s in &surveyed {
        seen.insert(s.verdict);
        let look = planner.lookup(&s.base, s.lift, &hand);
        match s.verdict {
            Verdict::Reach => assert!(!look.feasible && s.score.is_none()),
            Verdict::Feasible => {
                assert!(look.feasible && s.score.is_some());
                assert!(planner.footprint_free(&scene, &s.base));
            }
            _ => assert!(look.feasible),
        }
    }
    assert!(seen.contains(&Verdict::Feasible) && seen.contains(&Verdict::Footprint));
    assert!(planner.survey(&scene, Phase::Pick, (99, 0.0)).is_empty());
    assert!(!planner.survey(&scene, Phase::Place, (0, 0.0)).is_empty());
}

#[test]
fn the_looks_are_the_collision_geometry_where_the_urdf_has_no_visuals() {
    // mobile-ur5's URDF has capsules and boxes as collision and no visual: every link with a
    // collision shape is drawn by it.
    let robot = &fixture().robot;
    let model = &robot.kinematics().mobile.as_ref().unwrap().model;
    let looks = graspmap_query::view::looks(robot);
    assert!(looks.notes.is_empty(), "{:?}", looks.notes);
    let with_shapes: std::collections::BTreeSet<usize> =
        model.shapes().iter().map(|s| s.link).collect();
    for (i, look) in looks.links.iter().enumerate() {
        assert_eq!(look.is_some(), with_shapes.contains(&i), "link {i}");
        if let Some(l) = look {
            assert_eq!(l.source, LookSource::Collision, "link {i}");
        }
    }
}

#[test]
fn base_pose_writes_the_view_or_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("answer.glb");
    let table = reference_table();
    let run = |glb: &Path, extra: &[&str]| {
        let mut args = vec![
            "--table",
            table.to_str().unwrap(),
            "--robot",
            "robots/mobile-ur5",
            "--scene",
            "docs/examples/two-tables.toml",
            "--json",
            "--glb",
            glb.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        crate::cli::base_pose(&args)
    };
    let o = run(&out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let glb = Glb::from_file(&out).unwrap();
    // `hand_in_world` is a row-major 4 × 4 matrix.
    let h = &json["pick"]["hand_in_world"];
    let m = |i: usize, j: usize| h[i][j].as_f64().unwrap();
    let hand = glb.world_pose("hand/pick").unwrap();
    assert!((hand.pos - Vector3::new(m(0, 3), m(1, 3), m(2, 3))).norm() < 1e-5);
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                (hand.rot[(i, j)] - m(i, j)).abs() < 1e-4,
                "rotation ({i}, {j})"
            );
        }
    }
    assert!(glb.node("candidates/pick").is_some());
    let o = run(&out, &["--glb-no-candidates"]);
    assert!(o.status.success());
    assert!(Glb::from_file(&out).unwrap().node("candidates").is_none());
    // A directory that does not exist: exit 3, the file named, nothing left behind.
    let bad = dir.path().join("missing/answer.glb");
    let o = run(&bad, &[]);
    assert_eq!(o.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&o.stderr).contains("answer.glb"));
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(left.len(), 1, "only the first answer.glb");
}

#[test]
fn without_refinement_the_robot_stands_in_the_tables_solution() {
    // No `q` of the plan's own: the view puts the arm in the table's stored solution of the row
    // looked up, whose hand lies within the look-up tolerance of the grasp.
    let planner = planner(QueryOptions {
        refine: false,
        whole_body: false,
        ..QueryOptions::default()
    });
    let scene = scene("two-tables.toml");
    let plan = planner.plan(&scene);
    let pick = plan.pick.as_ref().unwrap();
    assert!(pick.q.is_none() && pick.whole_body.is_none());
    let glb = view_of(&planner, &scene, &plan);
    let hand = glb.world_pose("hand/pick").unwrap();
    let want = Pose::from_isometry(&pick.hand_in_world);
    let tol = planner.tolerance();
    let (dp, dr) = ((hand.pos - want.pos).norm(), angle(&hand.rot, &want.rot));
    assert!(
        dp <= tol.position + 1e-6 && dr <= tol.rotation + 1e-6,
        "{dp} m, {dr} rad"
    );
    assert!(dp > 0.0, "the table's solution, not an exact one");
    assert!(
        glb.node("robot/pick-table").is_none(),
        "no whole-body pose, no faint copy"
    );
}

#[test]
fn the_alternatives_stand_faint_at_their_own_bases() {
    let planner = planner(QueryOptions {
        top_k: 3,
        ..QueryOptions::default()
    });
    let scene = scene("far-table.toml");
    let plan = planner.plan(&scene);
    assert!(!plan.alternatives.is_empty(), "{:?}", plan.reason);
    let glb = view_of(&planner, &scene, &plan);
    let base_link = &planner
        .robot()
        .kinematics()
        .mobile
        .as_ref()
        .unwrap()
        .base_link;
    for (k, alt) in plan.alternatives.iter().enumerate() {
        for p in std::iter::once(&alt.pick).chain(&alt.place) {
            let b = p.whole_body.as_ref().map_or(p.base, |w| w.base);
            let name = format!("alternatives/{}/{}/{base_link}", k + 1, p.phase.as_str());
            let pose = glb.world_pose(&name).unwrap();
            assert!(
                (pose.pos.xy() - Vector2::new(b.x, b.y)).norm() < 1e-9,
                "{name}"
            );
            // Faint: every material of the alternative's links is blended.
            let node = &glb.json["nodes"][glb.node(&name).unwrap().index];
            for prim in glb.json["meshes"][node["mesh"].as_u64().unwrap() as usize]["primitives"]
                .as_array()
                .unwrap()
            {
                let m = &glb.json["materials"][prim["material"].as_u64().unwrap() as usize];
                assert_eq!(m["alphaMode"], "BLEND");
            }
        }
    }
}
