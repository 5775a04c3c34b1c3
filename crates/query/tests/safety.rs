//! Margins and the base tolerance, checked from outside the query.
//!
//! Every returned pose (the table's and the whole-body one) of the example scenes and of seeded
//! random scenes is measured with the robot's own collision shapes by GJK (the kinematics
//! crate's `shape_distance`, not the query's capsule-against-box check): the arm's links, the
//! gripper's boxes and the footprint polygon keep their margins from the obstacles. Then the
//! base is moved to the 8 corners and to 200 seeded random points of the default tolerance box,
//! the grasp is re-solved by the closed-form IK of the UR5 (every branch, every 2π copy within
//! the limits) on the branch nearest the returned `q`, and that solution must pass every check
//! with its margin: the joint limits, the manipulability threshold, the floor and self-collision,
//! the arm's and the footprint's margins. At least 99 % of the draws of every pose must pass.

use graspmap_kinematics::{
    AnalyticIk, Contact, Geometry, Pose, RmrcOptions, Shape, check_collisions, forward_kinematics,
    manipulability, shape_distance,
};
use graspmap_query::{
    BasePose, BaseTolerance, ErrorKind, Mode, ObstacleShape, Phase, Placement, Plan, Planner,
    QueryOptions, Reason, Scene,
};
use nalgebra::{Isometry3, Vector2};

use super::scenes::{Lcg, Table, TwoTables, two_tables};
use super::{fixture, planner, scene};

/// The obstacle's box in the world as a detached shape and its pose (a cylinder as its bounding
/// box, as the query's arm and gripper checks take it).
fn obstacle_box(o: &ObstacleShape) -> (Shape, Pose) {
    let b = o.bounding_box();
    (
        Shape::new_detached(Geometry::Box { half: b.half }, Pose::IDENTITY),
        Pose::new(b.rot, b.centre),
    )
}

/// The arm's smallest distance (m) to the scene's obstacles at `q` from the arm base frame
/// `arm_in_world`, over the bodies the query checks (from 1 up), and the obstacle.
fn arm_distance(scene: &Scene, arm_in_world: &Isometry3<f64>, q: &[f64]) -> (f64, String) {
    let model = &fixture().robot.kinematics().arm;
    let mut data = model.new_data();
    forward_kinematics(model, &mut data, q);
    let to_world = Pose::from_isometry(arm_in_world);
    let mut best = (f64::INFINITY, String::new());
    for o in &scene.obstacles {
        let (boxed, pose) = obstacle_box(&o.shape);
        for s in model.shapes().iter().filter(|s| s.body >= 1) {
            let d = shape_distance(s, &to_world.mul(data.body(s.body)), &boxed, &pose);
            if d < best.0 {
                best = (d, o.name.clone());
            }
        }
    }
    best
}

/// The gripper's smallest distance (m) to the obstacles other than the object's support at the
/// hand pose `hand` (world).
fn gripper_distance(scene: &Scene, phase: Phase, hand: &Isometry3<f64>) -> f64 {
    let object = match phase {
        Phase::Pick => scene.object.pick,
        Phase::Place => scene.object.place.unwrap(),
    };
    let support = scene.support_of(&object, QueryOptions::default().support_tolerance);
    let mut best = f64::INFINITY;
    for g in &fixture().robot.gripper {
        let shape = Shape::new_detached(Geometry::Box { half: g.obb.half }, Pose::IDENTITY);
        let pose = Pose::from_isometry(hand).mul(&Pose::new(g.obb.rot, g.obb.centre));
        for (i, o) in scene.obstacles.iter().enumerate() {
            if Some(i) != support {
                let (boxed, bp) = obstacle_box(&o.shape);
                best = best.min(shape_distance(&shape, &pose, &boxed, &bp));
            }
        }
    }
    best
}

/// The distance (m) in the floor plane from point `p` to the outline of `o`; 0 inside.
fn outline_distance(o: &ObstacleShape, p: Vector2<f64>) -> f64 {
    match *o {
        ObstacleShape::Box { center, size, yaw } => {
            let d = p - Vector2::new(center[0], center[1]);
            let (s, c) = yaw.sin_cos();
            let l = Vector2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
            let ex = (l.x.abs() - 0.5 * size[0]).max(0.0);
            let ey = (l.y.abs() - 0.5 * size[1]).max(0.0);
            ex.hypot(ey)
        }
        ObstacleShape::Cylinder { center, radius, .. } => {
            ((p - Vector2::new(center[0], center[1])).norm() - radius).max(0.0)
        }
        _ => unreachable!("the scenes checked here have no mesh obstacle"),
    }
}

/// The footprint's smallest distance (m) at `base` to the obstacles below the base top: its
/// outline sampled every millimetre (an obstacle inside a convex footprint would show as a
/// distance of 0 at its nearest outline point only if it crosses the outline, so the sample
/// also tests the footprint's centre).
fn footprint_distance(scene: &Scene, base: &BasePose) -> f64 {
    let f = fixture();
    let fp = &f.robot.footprint;
    let (s, c) = base.yaw.sin_cos();
    let world =
        |l: Vector2<f64>| Vector2::new(base.x + c * l.x - s * l.y, base.y + s * l.x + c * l.y);
    let mut best = f64::INFINITY;
    for o in &scene.obstacles {
        if o.shape.z_range().0 >= f.robot.base_height {
            continue;
        }
        best = best.min(outline_distance(&o.shape, world(Vector2::zeros())));
        for i in 0..fp.len() {
            let (a, b) = (fp[i], fp[(i + 1) % fp.len()]);
            let n = ((b - a).norm() / 1e-3).ceil() as usize;
            for k in 0..=n {
                let p = a + (b - a) * (k as f64 / n as f64);
                best = best.min(outline_distance(&o.shape, world(p)));
            }
        }
    }
    best
}

/// The arm base frame in the world at `base` (the robot.toml mount).
fn arm_in_world(base: &BasePose) -> Isometry3<f64> {
    base.isometry() * fixture().robot.mount
}

/// The checked pose of one placement: its base, its `q`, the hand in the world.
struct Checked {
    base: BasePose,
    q: Vec<f64>,
    hand: Isometry3<f64>,
    phase: Phase,
}

/// The table pose and the whole-body pose of a placement, where they carry a `q`.
fn checked_poses(p: &Placement) -> Vec<Checked> {
    let mut out = Vec::new();
    if let Some(q) = &p.q {
        out.push(Checked {
            base: p.base,
            q: q.clone(),
            hand: p.hand_in_world,
            phase: p.phase,
        });
    }
    if let Some(w) = &p.whole_body {
        out.push(Checked {
            base: w.base,
            q: w.q.clone(),
            hand: p.hand_in_world,
            phase: p.phase,
        });
    }
    out
}

fn placements(plan: &Plan) -> Vec<&Placement> {
    let mut v: Vec<&Placement> = plan.pick.iter().chain(&plan.place).collect();
    for a in &plan.alternatives {
        v.push(&a.pick);
        v.extend(&a.place);
    }
    v
}

/// What fails at one perturbed base, if anything.
fn failure_at(scene: &Scene, c: &Checked, base: &BasePose, opts: &QueryOptions) -> Option<String> {
    let f = fixture();
    let model = &f.robot.kinematics().arm;
    let ik = AnalyticIk::new(model).expect("the UR5 has a closed form");
    let arm = arm_in_world(base);
    let target = Pose::from_isometry(&(arm.inverse() * c.hand));
    let nearest = ik
        .solutions(&target)
        .into_iter()
        .map(|s| s.to_vec())
        .min_by(|a, b| {
            let d = |s: &Vec<f64>| {
                s.iter()
                    .zip(&c.q)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            };
            d(a).total_cmp(&d(b))
        });
    let Some(q) = nearest else {
        return Some("no IK solution within the limits".into());
    };
    // The branch nearest the returned q must be q's own: near it, not a jump to another branch.
    let jump = q
        .iter()
        .zip(&c.q)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    if jump > 0.6 {
        return Some(format!(
            "nearest solution {jump:.2} rad away: another branch"
        ));
    }
    let mut data = model.new_data();
    let w = manipulability(model, &mut data, &q);
    if w < RmrcOptions::default().singular_threshold {
        return Some(format!("manipulability {w:e}"));
    }
    forward_kinematics(model, &mut data, &q);
    if !matches!(check_collisions(model, &data), Contact::Free) {
        return Some("floor or self-collision".into());
    }
    let (d, to) = arm_distance(scene, &arm, &q);
    if d < opts.arm_margin - 1e-9 {
        return Some(format!("arm {d:.4} m from {to}"));
    }
    let d = footprint_distance(scene, base);
    if d < opts.footprint_margin - 1e-3 {
        return Some(format!("footprint {d:.4} m from an obstacle"));
    }
    None
}

/// Checks every returned pose of `plan` (see the module doc); the number of poses checked.
fn check_plan(scene: &Scene, plan: &Plan, opts: &QueryOptions, rng: &mut Lcg) -> usize {
    let tol = opts.base_tolerance;
    let mut checked = 0;
    for p in placements(plan) {
        // The reported clearances are the measured ones, and keep the margins.
        let g = gripper_distance(scene, p.phase, &p.hand_in_world);
        assert!(
            g >= opts.gripper_margin - 1e-9,
            "gripper {g} m from an obstacle"
        );
        if let Some(c) = &p.clearance.gripper {
            assert!(c.distance >= opts.gripper_margin - 1e-9, "{c:?}");
        }
        for c in checked_poses(p) {
            checked += 1;
            let (d, to) = arm_distance(scene, &arm_in_world(&c.base), &c.q);
            assert!(
                d >= opts.arm_margin - 1e-9,
                "{:?} {:?}: arm {d} m from {to}, under the margin",
                c.phase,
                c.base
            );
            let fd = footprint_distance(scene, &c.base);
            assert!(fd >= opts.footprint_margin - 1e-3, "footprint {fd} m");
            let mut fails = Vec::new();
            let draws = 208;
            for k in 0..draws {
                let u = if k < 8 {
                    [
                        (k & 1) as f64 * 2.0 - 1.0,
                        ((k >> 1) & 1) as f64 * 2.0 - 1.0,
                        ((k >> 2) & 1) as f64 * 2.0 - 1.0,
                    ]
                } else {
                    [
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                    ]
                };
                let (s, co) = c.base.yaw.sin_cos();
                let (dx, dy) = (u[0] * tol.xy, u[1] * tol.xy);
                let b = BasePose::new(
                    c.base.x + co * dx - s * dy,
                    c.base.y + s * dx + co * dy,
                    c.base.yaw + u[2] * tol.yaw,
                );
                if let Some(why) = failure_at(scene, &c, &b, opts) {
                    fails.push(why);
                }
            }
            let kept = 1.0 - fails.len() as f64 / draws as f64;
            assert!(
                kept >= 0.99,
                "{:?} pose {:?} keeps {:.1} % of its tolerance box: {:?}",
                c.phase,
                c.base,
                kept * 100.0,
                &fails[..fails.len().min(5)]
            );
        }
    }
    checked
}

/// A seeded scene of two tables as the query's randomised tests make them.
fn random_scene(rng: &mut Lcg) -> Scene {
    let (tx, ty) = (rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
    let th = rng.range(0.4, 0.9);
    let near = rng.next() < 0.5;
    let (px, py) = if near {
        let a = rng.range(0.0, std::f64::consts::TAU);
        (tx + 0.8 * a.cos(), ty + 0.8 * a.sin())
    } else {
        (rng.range(-2.0, 2.0), rng.range(-2.0, 2.0))
    };
    let text = two_tables(&TwoTables {
        start_yaw: rng.range(-3.0, 3.0),
        pick_table: Table {
            xy: [tx, ty],
            size: [0.6, 0.6],
            height: th,
            yaw: rng.range(-1.0, 1.0),
        },
        place_table: Table {
            xy: [px, py],
            size: [0.5, 0.5],
            height: rng.range(0.3, 0.9),
            yaw: 0.0,
        },
        pick: [tx + rng.range(-0.1, 0.1), ty + rng.range(-0.1, 0.1)],
        place: [px + rng.range(-0.1, 0.1), py + rng.range(-0.1, 0.1)],
        place_yaw: rng.range(-3.0, 3.0),
        step_deg: 15.0,
    });
    Scene::from_toml_str(&text).unwrap()
}

#[test]
fn returned_poses_keep_their_margins_and_hold_the_base_tolerance() {
    let opts = QueryOptions::default();
    let planner = planner(opts.clone());
    let mut rng = Lcg(2112);
    let mut checked = 0;
    // (high-shelf.toml is out of reach: it has no pose to check.)
    for name in ["two-tables.toml", "far-table.toml"] {
        let s = scene(name);
        let plan = planner.plan(&s);
        assert_ne!(plan.mode, Mode::None, "{name}: {:?}", plan.reason);
        checked += check_plan(&s, &plan, &opts, &mut rng);
    }
    let mut planned = 0;
    for _ in 0..10 {
        let s = random_scene(&mut rng);
        let plan = planner.plan(&s);
        if plan.mode != Mode::None {
            planned += 1;
        }
        checked += check_plan(&s, &plan, &opts, &mut rng);
    }
    assert!(
        planned >= 5,
        "only {planned} of 10 random scenes have a plan"
    );
    assert!(checked >= 20, "only {checked} poses checked");
}

#[test]
fn clearances_are_reported_and_a_larger_margin_keeps_the_arm_farther() {
    let s = scene("two-tables.toml");
    let plan = planner(QueryOptions::default()).plan(&s);
    let pick = plan.pick.as_ref().unwrap();
    let json = plan.to_json();
    for key in ["arm", "gripper", "footprint"] {
        let c = &json["pick"]["clearance"][key];
        assert!(c["distance"].as_f64().is_some(), "{key}: {c}");
        assert!(c["to"].is_string(), "{key}: {c}");
    }
    assert_eq!(json["pick"]["base_tolerance"]["xy"].as_f64(), Some(0.03));
    assert!(json["pick"]["whole_body"]["clearance"]["arm"]["distance"].is_f64());
    // The reported arm clearance is the measured one.
    let (d, to) = arm_distance(&s, &pick.arm_base_in_world, pick.q.as_ref().unwrap());
    let c = pick.clearance.arm.as_ref().unwrap();
    assert!(
        (c.distance - d).abs() < 1e-6 && c.to == to,
        "{c:?} vs {d} to {to}"
    );
    // With a 10 cm arm margin every returned configuration keeps 10 cm.
    let opts = QueryOptions {
        arm_margin: 0.10,
        ..QueryOptions::default()
    };
    let plan = planner(opts.clone()).plan(&s);
    for p in placements(&plan) {
        for c in checked_poses(p) {
            let (d, to) = arm_distance(&s, &arm_in_world(&c.base), &c.q);
            assert!(d >= 0.10 - 1e-9, "arm {d} m from {to}");
        }
    }
}

#[test]
fn the_largest_tolerance_is_at_least_the_one_held() {
    let opts = QueryOptions {
        max_tolerance: true,
        ..QueryOptions::default()
    };
    let s = scene("two-tables.toml");
    let plan = planner(opts.clone()).plan(&s);
    for p in placements(&plan) {
        let t = p.tolerance.expect("refined poses report their tolerance");
        assert_eq!(t.held, opts.base_tolerance);
        let max = t.max.expect("asked for");
        assert!(max.xy >= t.held.xy && max.yaw >= t.held.yaw, "{max:?}");
        // The largest box is the held one scaled: the same proportions.
        assert!((max.xy / t.held.xy - max.yaw / t.held.yaw).abs() < 1e-9);
    }
}

/// A long table along a closed room's back wall: the base stands in front of the table (it
/// cannot pass its ends or get behind it), so the farther the block lies across the table the
/// more the arm must stretch, until only poses at the edge of the reach are left.
fn stretched_scene(across: f64) -> Scene {
    let text = format!(
        r#"[start]
x = -1.0
y = 0.0
[[obstacles]]
name = "table"
center = [0.6, 0.0, 0.35]
size = [0.6, 3.0, 0.7]
[[obstacles]]
name = "back_wall"
center = [0.97, 0.0, 0.5]
size = [0.04, 3.3, 1.0]
[[obstacles]]
name = "front_wall"
center = [-2.0, 0.0, 0.5]
size = [0.04, 3.3, 1.0]
[[obstacles]]
name = "left_wall"
center = [-0.515, 1.62, 0.5]
size = [3.01, 0.04, 1.0]
[[obstacles]]
name = "right_wall"
center = [-0.515, -1.62, 0.5]
size = [3.01, 0.04, 1.0]
[object]
name = "block"
size = [0.05, 0.05, 0.12]
pick = {{ xyz = [{x}, 0.0, 0.76] }}
[[grasps]]
rpy = [3.14159265, 0.0, 0.0]
free_axis = [0.0, 0.0, 1.0]
step_deg = 10.0
"#,
        x = 0.3 + across
    );
    Scene::from_toml_str(&text).unwrap()
}

#[test]
fn a_pose_that_holds_less_than_the_tolerance_is_returned_only_when_the_tolerance_is_lowered() {
    // The block as far across the table as a table pose can reach with the base behind the rail:
    // found without a tolerance, refused with the default one.
    let exact = QueryOptions {
        base_tolerance: BaseTolerance::NONE,
        ..QueryOptions::default()
    };
    let (p_exact, p_default) = (planner(exact), planner(QueryOptions::default()));
    let mut witnessed = None;
    for k in 0..50 {
        let gap = 0.05 + 0.01 * k as f64;
        let s = stretched_scene(gap);
        let (a, b) = (p_exact.plan(&s), p_default.plan(&s));
        if a.mode != Mode::None && b.mode == Mode::None {
            witnessed = Some((gap, b));
            break;
        }
        // Where the default tolerance gives an answer, the exact one does too.
        if b.mode != Mode::None {
            assert_ne!(a.mode, Mode::None, "gap {gap}");
        }
    }
    let (gap, refused) = witnessed.expect("a gap where only a pose with less tolerance exists");
    match &refused.reason {
        Some(Reason::EveryCandidateRejected { tolerance, .. }) => assert!(*tolerance > 0),
        other => panic!("gap {gap}: {other:?}"),
    }
    let text = refused.reason.as_ref().unwrap().to_string();
    assert!(text.contains("base tolerance"), "{text}");
    assert!(refused.stats.tolerance_rejected > 0);
    // A scene may lower the tolerance itself.
    let mut s = stretched_scene(gap);
    s.safety.base_tolerance = Some(BaseTolerance {
        xy: 0.005,
        yaw: 0.5f64.to_radians(),
    });
    let plan = p_default.plan(&s);
    assert_ne!(plan.mode, Mode::None, "gap {gap}: {:?}", plan.reason);
    assert_eq!(plan.pick.unwrap().tolerance.unwrap().held.xy, 0.005);
}

#[test]
fn margins_and_tolerance_options_are_checked() {
    let f = fixture();
    for (option, opts) in [
        (
            "arm_margin",
            QueryOptions {
                arm_margin: -0.01,
                ..QueryOptions::default()
            },
        ),
        (
            "gripper_margin",
            QueryOptions {
                gripper_margin: f64::NAN,
                ..QueryOptions::default()
            },
        ),
        (
            "base_tolerance.xy",
            QueryOptions {
                base_tolerance: BaseTolerance { xy: 2.0, yaw: 0.0 },
                ..QueryOptions::default()
            },
        ),
        (
            "base_tolerance.yaw",
            QueryOptions {
                base_tolerance: BaseTolerance { xy: 0.0, yaw: -0.1 },
                ..QueryOptions::default()
            },
        ),
    ] {
        let e = Planner::new(&f.index, &f.robot, opts).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::InvalidOption, "{option}");
        assert!(e.to_string().contains(option), "{option}: {e}");
    }
}

#[test]
fn a_scene_sets_its_margins_and_tolerance_and_bad_ones_name_the_field() {
    let base =
        std::fs::read_to_string(super::repo().join("docs/examples/two-tables.toml")).unwrap();
    let s = Scene::from_toml_str(&format!(
        "{base}\n[margins]\narm = 0.05\nfootprint = 0.1\n[base_tolerance]\nxy = 0.02\nyaw_deg = 2.0\n"
    ))
    .unwrap();
    assert_eq!(s.safety.arm_margin, Some(0.05));
    assert_eq!(s.safety.footprint_margin, Some(0.1));
    assert_eq!(s.safety.gripper_margin, None);
    let t = s.safety.base_tolerance.unwrap();
    assert!((t.xy - 0.02).abs() < 1e-12 && (t.yaw - 2f64.to_radians()).abs() < 1e-12);
    let plan = planner(QueryOptions::default()).plan(&s);
    let pick = plan.pick.as_ref().unwrap();
    assert_eq!(pick.tolerance.unwrap().held, t);
    let c = pick
        .whole_body
        .as_ref()
        .unwrap()
        .clearance
        .arm
        .as_ref()
        .unwrap();
    assert!(c.distance >= 0.05 - 1e-9, "{c:?}");
    for (extra, field) in [
        ("[margins]\narm = -0.1\n", "margins.arm"),
        ("[margins]\nelbow = 0.1\n", "elbow"),
        (
            "[base_tolerance]\nxy = 0.02\nyaw_deg = 90.0\n",
            "base_tolerance.yaw_deg",
        ),
        ("[base_tolerance]\nxy = 0.02\n", "yaw_deg"),
    ] {
        let e = Scene::from_toml_str(&format!("{base}\n{extra}")).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Scene);
        assert!(e.to_string().contains(field), "{field}: {e}");
    }
}

#[test]
fn without_refinement_the_tolerance_is_not_claimed() {
    let opts = QueryOptions {
        refine: false,
        whole_body: false,
        ..QueryOptions::default()
    };
    let plan = planner(opts).plan(&scene("two-tables.toml"));
    let pick = plan.pick.unwrap();
    assert!(pick.q.is_none() && pick.tolerance.is_none());
    assert!(pick.clearance.arm.is_none());
    assert!(pick.clearance.footprint.is_some());
}
