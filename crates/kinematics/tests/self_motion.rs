//! The self-motion walk of an arm with a spherical wrist: its closed-form wrist against forward
//! kinematics, and its walk against an arm whose self-motion is known (the elbow circle of a
//! shoulder that turns like a ball joint).

use graspmap_kinematics::{
    ChainSpec, Data, JointVec, Model, Pose, SelfMotion, SelfMotionOptions, SelfMotionWalk,
    SphericalWrist, forward_kinematics,
};
use nalgebra::Vector3;

use crate::common::{Rng, robot};

/// Shoulder height, upper arm and forearm of [`arm`] (m).
const H: f64 = 0.3;
const A: f64 = 0.4;
const B: f64 = 0.35;

/// A 7-dof arm: yaw, pitch and roll meeting at the shoulder `H` above the base (a ball joint
/// within its limits), the elbow pitch `A` up the upper arm, a roll-pitch-roll wrist meeting `B`
/// up the forearm and a tool 0.1 m beyond (turned 0.3 rad about x); every joint within ±6.3 rad
/// (more than a turn) but the elbow's.
fn arm(elbow: (f64, f64)) -> Model {
    arm_with((-6.3, 6.3), elbow)
}

/// [`arm`] with the shoulder roll within `roll`.
fn arm_with(roll: (f64, f64), elbow: (f64, f64)) -> Model {
    let joint = |name: &str, parent: &str, child: &str, z: f64, axis: &str, lim: (f64, f64)| {
        format!(
            r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>
               <origin xyz="0 0 {z}"/><axis xyz="{axis}"/>
               <limit lower="{}" upper="{}" effort="1" velocity="1"/></joint>"#,
            lim.0, lim.1
        )
    };
    let links: String = ["l0", "l1", "l2", "l3", "l4", "l5", "l6", "l7", "tool"]
        .iter()
        .map(|l| format!(r#"<link name="{l}"/>"#))
        .collect();
    let wide = (-6.3, 6.3);
    let joints = [
        joint("j1", "l0", "l1", H, "0 0 1", wide),
        joint("j2", "l1", "l2", 0.0, "0 1 0", wide),
        joint("j3", "l2", "l3", 0.0, "0 0 1", roll),
        joint("j4", "l3", "l4", A, "0 1 0", elbow),
        joint("j5", "l4", "l5", B, "0 0 1", wide),
        joint("j6", "l5", "l6", 0.0, "0 1 0", wide),
        joint("j7", "l6", "l7", 0.0, "0 0 1", wide),
    ]
    .concat();
    let urdf = format!(
        r#"<robot name="arm">{links}{joints}
           <joint name="t" type="fixed"><parent link="l7"/><child link="tool"/>
             <origin xyz="0 0 0.1" rpy="0.3 0 0"/></joint></robot>"#
    );
    Model::from_urdf_str(&urdf, &ChainSpec::new("l0", "tool")).expect("the test arm loads")
}

/// The walk of `motion` from `start` with the default options.
fn walk(
    motion: &SelfMotion,
    model: &Model,
    data: &mut Data,
    start: &[f64],
    target: &Pose,
    seen: &mut Vec<[f64; 4]>,
    accept: &mut dyn FnMut(&mut Data, &JointVec) -> bool,
) -> SelfMotionWalk {
    let opts = SelfMotionOptions::default();
    motion.search(model, data, start, target, &opts, seen, accept)
}

#[test]
fn the_wrist_angles_turn_the_tcp_to_the_target_on_every_arm() {
    // At a random configuration, the wrist solutions for the TCP pose it gives, with the joints
    // before the wrist as they are: one of them is the configuration's own wrist (modulo a turn),
    // and each gives the target's orientation and (the centre being in place) its position.
    for model in [arm((0.1, 2.5)), robot("pr2").arm, robot("tiago").arm] {
        let wrist = SphericalWrist::of(&model).expect("a spherical wrist");
        let motion = SelfMotion::new(&model, &wrist).expect("four joints before the wrist");
        let mut data = model.new_data();
        let mut rng = Rng(23);
        for _ in 0..300 {
            let q = rng.config(&model);
            let target = *forward_kinematics(&model, &mut data, &q);
            wrist.centre_at(&model, &mut data, &q);
            let body = *data.body(4);
            let (sols, n) = motion.wrist_angles(&body, &target);
            assert!(n >= 1, "{}: no wrist solution at {q:?}", model.name());
            let mut own = false;
            for s in &sols[..n] {
                let mut full = q.clone();
                full[4..].copy_from_slice(s);
                let (p, r) = forward_kinematics(&model, &mut data, &full).distance(&target);
                assert!(p < 1e-9 && r < 1e-9, "{}: {p} m, {r} rad", model.name());
                let turn = |d: f64| d - std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
                own |= s.iter().zip(&q[4..]).all(|(a, b)| turn(a - b).abs() < 1e-6);
            }
            assert!(
                own,
                "{}: the configuration's own wrist not among {n}",
                model.name()
            );
        }
    }
}

#[test]
fn the_walk_follows_the_elbow_circle_and_offers_only_configurations_on_the_target() {
    // The shoulder turns like a ball joint, so the self-motion of a target is the elbow swinging
    // about the shoulder–wrist line: the elbow's distance to that line stays fixed and every
    // configuration offered reaches the target. With more than a turn for every shoulder joint
    // the whole circle is there: a walk that takes nothing comes back to its start.
    let model = arm((0.3, 2.0));
    let wrist = SphericalWrist::of(&model).unwrap();
    let motion = SelfMotion::new(&model, &wrist).unwrap();
    let mut data = model.new_data();
    let start = [0.4, 0.6, 0.2, 1.2, 0.3, -0.5, 0.7];
    let target = *forward_kinematics(&model, &mut data, &start);
    let shoulder = Vector3::new(0.0, 0.0, H);
    let centre = wrist.centre(&target);
    let line = (centre - shoulder).normalize();
    // `data` holds the forward kinematics at `start`, from the target's.
    let elbow0 = data.body(4).pos;
    let off_line = |e: Vector3<f64>| {
        let d = e - shoulder;
        (d - line * d.dot(&line)).norm()
    };
    let radius = off_line(elbow0);
    let tol = SelfMotionOptions::default().tol;
    let mut offered = Vec::new();
    let mut seen = Vec::new();
    let w = walk(
        &motion,
        &model,
        &mut data,
        &start,
        &target,
        &mut seen,
        &mut |d, q: &JointVec| {
            let (p, r) = forward_kinematics(&model, d, q).distance(&target);
            assert!(p < 2.0 * tol && r < 1e-9, "{p} m, {r} rad at {q:?}");
            let e = d.body(4).pos;
            assert!((off_line(e) - radius).abs() < 1e-3, "elbow off its circle");
            assert!(((e - shoulder).norm() - A).abs() < 1e-9);
            offered.push(e);
            false
        },
    );
    assert!(w.found.is_none());
    assert!(w.closed, "{w:?}");
    // One point per step, two wrist branches each, all around the circle.
    assert!(w.steps > 20, "{w:?}");
    assert_eq!(w.offered as usize, offered.len());
    let spread = offered
        .iter()
        .map(|e| (e - offered[0]).norm())
        .fold(0.0, f64::max);
    assert!(
        spread > 1.9 * radius,
        "the walk covered {spread} m of a {radius} m circle"
    );

    // Taken at the first configuration whose elbow is on the far side of the circle: found,
    // and a second walk from the same start is not walked again.
    let far = |e: Vector3<f64>| (e - elbow0).norm() > 1.5 * radius;
    let mut seen = Vec::new();
    let w = walk(
        &motion,
        &model,
        &mut data,
        &start,
        &target,
        &mut seen,
        &mut |d, _| far(d.body(4).pos),
    );
    let q = w.found.expect("a configuration across the circle");
    let (p, r) = forward_kinematics(&model, &mut data, &q).distance(&target);
    assert!(p < 1e-4 && r < 1e-9);
    let again = walk(
        &motion,
        &model,
        &mut data,
        &start,
        &target,
        &mut seen,
        &mut |_, _| true,
    );
    assert_eq!((again.found, again.steps), (None, 0));
}

#[test]
fn the_walk_stops_at_a_joint_limit() {
    // The shoulder roll held within ±0.3 rad cuts the circle to an arc: the walk ends at the
    // limits on both sides, not back at its start, and every configuration it offers is within
    // the limits.
    let model = arm_with((-0.3, 0.3), (0.3, 2.0));
    let start = [0.4, 0.6, 0.2, 1.2, 0.3, -0.5, 0.7];
    let wrist = SphericalWrist::of(&model).unwrap();
    let motion = SelfMotion::new(&model, &wrist).unwrap();
    let mut data = model.new_data();
    let target = *forward_kinematics(&model, &mut data, &start);
    let mut offered = 0;
    let w = walk(
        &motion,
        &model,
        &mut data,
        &start,
        &target,
        &mut Vec::new(),
        &mut |_, q: &JointVec| {
            assert!(model.within_limits(q, 0.0), "{q:?}");
            offered += 1;
            false
        },
    );
    assert!(!w.closed && w.steps > 0 && offered > 0, "{w:?}");
    // On the full circle the same walk comes back to its start.
    let full = arm((0.3, 2.0));
    let motion = SelfMotion::new(&full, &SphericalWrist::of(&full).unwrap()).unwrap();
    let w = walk(
        &motion,
        &full,
        &mut data,
        &start,
        &target,
        &mut Vec::new(),
        &mut |_, _| false,
    );
    assert!(w.closed, "{w:?}");
}
