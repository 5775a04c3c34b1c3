//! The map of where the joints before a spherical wrist can put its centre, against an arm whose
//! reachable centres have a closed form, and against random configurations of the vendor arms.

use graspmap_kinematics::{ChainSpec, MapResolution, Model, SphericalWrist, WristMap};
use nalgebra::{Rotation3, Vector3};

use crate::common::{Rng, robot};

/// Shoulder height of [`arm`] (m).
const H: f64 = 0.3;
/// Upper arm, shoulder to elbow (m).
const A: f64 = 0.4;
/// Forearm, elbow to wrist centre (m).
const B: f64 = 0.35;

/// The yaw, the shoulder pitch and the elbow pitch of [`arm`] (rad).
const YAW: (f64, f64) = (0.0, 1.0);
const PITCH: (f64, f64) = (0.3, 1.2);
const ELBOW: (f64, f64) = (0.2, 1.5);

/// A 6-dof arm: a yaw and a pitch meeting at the shoulder `H` above the base, the elbow pitch `A`
/// up the upper arm, a roll-pitch-roll wrist meeting `B` up the forearm. The shoulder and the
/// elbow turn in one vertical plane, which the yaw turns: the wrist centre's azimuth is the yaw.
fn arm() -> Model {
    chain(&[])
}

/// [`arm`] with `before` (name, type, axis) in front of the yaw, each between the base and the
/// next link, at the base's origin.
fn chain(before: &[(&str, &str, &str)]) -> Model {
    let joint = |name: &str, kind: &str, z: f64, axis: &str, lim: (f64, f64)| {
        (name.to_owned(), kind.to_owned(), z, axis.to_owned(), lim)
    };
    let wide = (-3.0, 3.0);
    let mut joints: Vec<_> = before
        .iter()
        .map(|&(name, kind, axis)| joint(name, kind, 0.0, axis, (0.0, 0.3)))
        .collect();
    joints.extend([
        joint("yaw", "revolute", H, "0 0 1", YAW),
        joint("pitch", "revolute", 0.0, "0 1 0", PITCH),
        joint("elbow", "revolute", A, "0 1 0", ELBOW),
        joint("roll", "revolute", B, "0 0 1", wide),
        joint("flex", "revolute", 0.0, "0 1 0", wide),
        joint("twist", "revolute", 0.0, "0 0 1", wide),
    ]);
    let mut urdf = String::from(r#"<robot name="arm"><link name="l0"/>"#);
    for (k, (name, kind, z, axis, lim)) in joints.iter().enumerate() {
        urdf += &format!(
            r#"<link name="l{c}"/><joint name="{name}" type="{kind}"><parent link="l{k}"/>
               <child link="l{c}"/><origin xyz="0 0 {z}"/><axis xyz="{axis}"/>
               <limit lower="{}" upper="{}" effort="1" velocity="1"/></joint>"#,
            lim.0,
            lim.1,
            c = k + 1
        );
    }
    urdf += "</robot>";
    let tip = format!("l{}", joints.len());
    Model::from_urdf_str(&urdf, &ChainSpec::new("l0", &tip)).expect("the test arm loads")
}

/// The wrist centre of [`arm`] at yaw, pitch and elbow `q`, composed by hand.
fn centre_by_hand(q: &[f64]) -> Vector3<f64> {
    let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), a);
    let ry = |a: f64| Rotation3::from_axis_angle(&Vector3::y_axis(), a);
    Vector3::new(0.0, 0.0, H)
        + rz(q[0]) * ry(q[1]) * (Vector3::new(0.0, 0.0, A) + ry(q[2]) * Vector3::new(0.0, 0.0, B))
}

/// The distance of the wrist centre from the shoulder at elbow angle `e`.
fn reach_at(e: f64) -> f64 {
    (A * A + B * B + 2.0 * A * B * e.cos()).sqrt()
}

#[test]
fn the_map_admits_every_reachable_centre_and_rejects_the_places_beyond_the_limits() {
    let model = arm();
    let wrist = SphericalWrist::of(&model).expect("a roll-pitch-roll wrist");
    assert_eq!(wrist.joints(), 3);
    let tol = 1e-4;
    let map = WristMap::new(&model, &wrist, tol).expect("a map over the pitch and the elbow");
    // Two joints gridded, about a thousand points each: the centre moves under a millimetre
    // between neighbours.
    assert!(map.reach() < 2e-3, "{}", map.reach());
    let mut rng = Rng(5);
    let mut u = |lo: f64, hi: f64| rng.uniform(lo, hi);
    for _ in 0..20_000 {
        let q = [u(YAW.0, YAW.1), u(PITCH.0, PITCH.1), u(ELBOW.0, ELBOW.1)];
        let w = centre_by_hand(&q);
        // Within the tolerance of a reachable centre, in any direction.
        let d = Vector3::new(u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0));
        let off = if d.norm() > 1e-9 {
            d.normalize() * tol * 0.999
        } else {
            d
        };
        assert!(map.admits(&w), "{q:?}");
        assert!(map.admits(&(w + off)), "{q:?} + {off:?}");

        // The yaw out of its limits by `gap` (below or above, as `side` says): every reachable
        // centre has an azimuth within the limits, so this one is at least ρ·sin(gap) from all
        // of them (ρ its distance from the yaw axis).
        let out_of_yaw = |gap: f64, side: f64| {
            let yaw = if side < 0.5 { YAW.0 - gap } else { YAW.1 + gap };
            (yaw, centre_by_hand(&[yaw, q[1], q[2]]))
        };
        let gap = u(0.2, 1.0);
        let (yaw, w) = out_of_yaw(gap, u(0.0, 1.0));
        if w.xy().norm() * gap.sin() > 0.03 {
            assert!(!map.admits(&w), "yaw {yaw}, pitch {}, elbow {}", q[1], q[2]);
        }
        // Nearer: the map's angle bins (512 a turn) and its spread by the reach (under a
        // millimetre here) admit less than five bins beyond the limits.
        let gap = u(0.06, 0.2);
        let (yaw, w) = out_of_yaw(gap, u(0.0, 1.0));
        if w.xy().norm() > 0.1 {
            assert!(!map.admits(&w), "yaw {yaw} ({gap} out), pitch {}", q[1]);
        }

        // The elbow out of its limits: the centre outside the shell that the elbow's range
        // gives about the shoulder.
        let e = u(-0.4, 2.5);
        let w = centre_by_hand(&[q[0], q[1], e]);
        let d = (w - Vector3::new(0.0, 0.0, H)).norm();
        let outside = (reach_at(ELBOW.1) - d).max(d - reach_at(ELBOW.0));
        if outside > 0.008 {
            assert!(!map.admits(&w), "elbow {e}: {outside} m outside");
        }
    }
    // Off the grid altogether: beyond the arm's length, and below the base.
    assert!(!map.admits(&Vector3::new(2.0, 0.0, H)));
    assert!(!map.admits(&Vector3::new(0.1, 0.1, -1.0)));
}

#[test]
fn the_vendor_arms_maps_admit_every_configuration() {
    // The PR2's and TIAGo's shoulders and elbows: four joints, three of them gridded, a couple
    // of centimetres between neighbours.
    for name in ["pr2", "tiago"] {
        let model = robot(name).arm;
        let wrist = SphericalWrist::of(&model).expect(name);
        let map = WristMap::new(&model, &wrist, 0.0).expect(name);
        let coarse =
            WristMap::with_resolution(&model, &wrist, 0.0, MapResolution::Coarse).expect(name);
        assert!(map.reach() < 0.04, "{name}: {}", map.reach());
        assert!(map.samples() > 500_000, "{name}: {}", map.samples());
        let mut data = model.new_data();
        let mut rng = Rng(17);
        for _ in 0..20_000 {
            let q = rng.config(&model);
            let w = wrist.centre_at(&model, &mut data, &q);
            assert!(map.admits(&w), "{name}: {q:?}");
            assert!(coarse.admits(&w), "{name}, the coarse map: {q:?}");
        }
    }
}

#[test]
fn no_map_without_a_revolute_first_joint_or_with_more_than_four_joints_before_the_wrist() {
    let has_map = |model: &Model| {
        let wrist = SphericalWrist::of(model).expect("the wrist stays spherical");
        WristMap::new(model, &wrist, 0.0).is_some()
    };
    assert!(has_map(&arm()));
    // A turntable in front: four joints before the wrist, the first revolute.
    assert!(has_map(&chain(&[("turn", "revolute", "0 0 1")])));
    // A lift in front: the first joint does not turn the centre about an axis.
    assert!(!has_map(&chain(&[("lift", "prismatic", "0 0 1")])));
    // A turntable and a lift: five joints before the wrist, too many to grid.
    assert!(!has_map(&chain(&[
        ("turn", "revolute", "0 0 1"),
        ("lift", "prismatic", "0 0 1")
    ])));
}
