//! The spherical wrist's centre and its reach test against an arm whose wrist centre has a closed
//! form, and the vendor arms that have one and that do not.

use graspmap_kinematics::{
    ChainSpec, JointVec, Model, SphericalWrist, WristOptions, forward_kinematics,
};
use nalgebra::{Rotation3, Vector3};

use crate::common::{Rng, robot};

/// Shoulder height of [`arm`] (m).
const H: f64 = 0.3;
/// Upper arm, shoulder to elbow (m).
const A: f64 = 0.4;
/// Forearm, elbow to wrist centre (m).
const B: f64 = 0.35;
/// Tool, wrist centre to TCP (m).
const T: f64 = 0.1;

/// A 7-dof arm: yaw, pitch and roll meeting at the shoulder `H` above the base, the elbow pitch
/// `A` up the upper arm, and a roll-pitch-roll wrist meeting `B` up the forearm, the tool `T`
/// beyond it; the elbow within `elbow`, the wrist's middle joint `offset` off the forearm's axis.
fn arm(elbow: (f64, f64), offset: f64) -> Model {
    let joint = |name: &str,
                 parent: &str,
                 child: &str,
                 xyz: [f64; 3],
                 axis: &str,
                 lim: (f64, f64)| {
        format!(
            r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>
               <origin xyz="{} {} {}"/><axis xyz="{axis}"/>
               <limit lower="{}" upper="{}" effort="1" velocity="1"/></joint>"#,
            xyz[0], xyz[1], xyz[2], lim.0, lim.1
        )
    };
    let links: String = ["l0", "l1", "l2", "l3", "l4", "l5", "l6", "l7", "tool"]
        .iter()
        .map(|l| format!(r#"<link name="{l}"/>"#))
        .collect();
    let wide = (-3.0, 3.0);
    let joints = [
        joint("j1", "l0", "l1", [0.0, 0.0, H], "0 0 1", wide),
        joint("j2", "l1", "l2", [0.0, 0.0, 0.0], "0 1 0", (-2.0, 2.0)),
        joint("j3", "l2", "l3", [0.0, 0.0, 0.0], "0 0 1", wide),
        joint("j4", "l3", "l4", [0.0, 0.0, A], "0 1 0", elbow),
        joint("j5", "l4", "l5", [0.0, 0.0, B], "0 0 1", wide),
        joint("j6", "l5", "l6", [offset, 0.0, 0.0], "0 1 0", (-2.0, 2.0)),
        joint("j7", "l6", "l7", [-offset, 0.0, 0.0], "0 0 1", wide),
    ]
    .concat();
    let urdf = format!(
        r#"<robot name="arm">{links}{joints}
           <joint name="t" type="fixed"><parent link="l7"/><child link="tool"/>
             <origin xyz="0 0 {T}"/></joint></robot>"#
    );
    Model::from_urdf_str(&urdf, &ChainSpec::new("l0", "tool")).expect("the test arm loads")
}

/// The wrist centre of [`arm`] at `q`, composed by hand: the shoulder rotations, the upper arm,
/// the elbow, the forearm.
fn centre_by_hand(q: &[f64]) -> Vector3<f64> {
    let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a);
    let ry = |a: f64| Rotation3::from_axis_angle(&Vector3::y_axis(), a);
    let shoulder = rz(q[0]) * ry(q[1]) * rz(q[2]);
    Vector3::new(0.0, 0.0, H)
        + shoulder * (Vector3::new(0.0, 0.0, A) + ry(q[3]) * Vector3::new(0.0, 0.0, B))
}

#[test]
fn the_centre_is_where_the_wrist_axes_meet_at_every_configuration() {
    let model = arm((-2.5, 2.5), 0.0);
    let wrist = SphericalWrist::of(&model).expect("a roll-pitch-roll wrist");
    assert_eq!(wrist.joints(), 4);
    assert!((wrist.in_tcp() - Vector3::new(0.0, 0.0, -T)).norm() < 1e-12);
    assert!(wrist.gap() < 1e-12);
    let mut data = model.new_data();
    let mut rng = Rng(3);
    for _ in 0..200 {
        let q = rng.config(&model);
        let by_hand = centre_by_hand(&q);
        let tcp = *forward_kinematics(&model, &mut data, &q);
        assert!((wrist.centre(&tcp) - by_hand).norm() < 1e-12);
        assert!((wrist.centre_at(&model, &mut data, &q) - by_hand).norm() < 1e-12);
    }
}

#[test]
fn the_reach_test_finds_the_elbow_range_and_keeps_the_limits() {
    // The shoulder is a ball joint (within its limits), so the centre reaches a place at distance
    // d from it iff d² = A² + B² + 2AB·cos q4 for an elbow angle within the limits.
    let elbow = (0.3, 1.8);
    let model = arm(elbow, 0.0);
    let wrist = SphericalWrist::of(&model).unwrap();
    let mut data = model.new_data();
    let distance = |q4: f64| (A * A + B * B + 2.0 * A * B * q4.cos()).sqrt();
    let (far, near) = (distance(elbow.0), distance(elbow.1));
    let opts = WristOptions::default();
    let mut rng = Rng(11);
    let starts: Vec<JointVec> = (0..16)
        .map(|_| JointVec::from_slice(&rng.config(&model)))
        .collect();
    let shoulder = Vector3::new(0.0, 0.0, H);
    // Directions in front of and above the shoulder, within its pitch range.
    for (k, dir) in [
        [1.0, 0.0, 1.0],
        [0.3, 0.8, 0.6],
        [-0.5, -0.5, 0.9],
        [0.0, 1.0, 0.2],
    ]
    .iter()
    .enumerate()
    {
        let dir = Vector3::from(*dir).normalize();
        for (d, reachable) in [
            ((far + near) / 2.0, true),
            (far - 1e-3, true),
            (far + 0.01, false),
            (near - 0.01, false),
            (A + B + 0.05, false),
        ] {
            let place = shoulder + dir * d;
            let (reached, _) = wrist.reaches_from(&model, &mut data, &starts, &place, &opts);
            assert_eq!(
                reached, reachable,
                "direction {k}, distance {d:.3} ({near:.3}..{far:.3})"
            );
            if reachable {
                let r = starts
                    .iter()
                    .map(|s| wrist.reach(&model, &mut data, s, &place, &opts))
                    .find(|r| r.reached)
                    .unwrap();
                assert!((centre_by_hand(&r.q) - place).norm() <= opts.tol);
                for (v, j) in r.q.iter().zip(model.joints()) {
                    assert!(*v >= j.lower && *v <= j.upper, "{} at {v}", j.name);
                }
            }
        }
    }
}

#[test]
fn no_wrist_centre_without_three_meeting_revolute_axes() {
    // The middle wrist axis 2 cm off the forearm's: the three no longer meet.
    assert_eq!(SphericalWrist::of(&arm((-2.5, 2.5), 0.02)), None);
    // The UR5's wrist axes do not meet (d5, d6); the PR2's and TIAGo's do, at the wrist flex
    // joint, 0.18 m and 0.197 m behind their tool frames.
    assert_eq!(SphericalWrist::of(&robot("ur5").arm), None);
    assert_eq!(SphericalWrist::of(&robot("panda").arm), None);
    for (name, behind) in [("pr2", 0.18), ("tiago", 0.196575)] {
        let w = SphericalWrist::of(&robot(name).arm).expect(name);
        assert_eq!(w.joints(), 4);
        assert!(
            (w.in_tcp().norm() - behind).abs() < 1e-5,
            "{name}: {}",
            w.in_tcp()
        );
    }
}
