//! Mobile bases: a virtual planar base on a URDF without base joints is the same robot as the
//! three base joints in the URDF; the SRDF's virtual joint; a lift held at one value, or left to
//! the query as the torso; footprints derived from the collision geometry.

use graspmap_kinematics::{Contact, check_collisions, forward_kinematics, link_placement};
use graspmap_robot::{FootprintSource, Robot, RobotError};

use crate::loading::{GOOD, robot_dir};

/// `GOOD` on the URDF without base joints, leaving to it all it can give: the base link, the
/// mount, the arm base height and the footprint.
fn virtual_toml() -> String {
    GOOD.replace("urdf = \"robot.urdf\"", "urdf = \"virtual.urdf\"")
        .replace("floor_below_base = 0.45\n", "")
        .replace("root_link = \"world\"\n", "")
        .replace("base_link = \"mobile_base\"\n", "")
        .replace(
            "footprint = [[0.3, 0.25], [-0.3, 0.25], [-0.3, -0.25], [0.3, -0.25]]\n",
            "",
        )
        .replace("mount = { xyz = [0.15, 0.0, 0.45] }\n", "")
}

/// A deterministic sequence in [-1, 1).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn a_virtual_base_is_the_same_robot_as_base_joints_in_the_urdf() {
    let dir = robot_dir(&virtual_toml());
    let r = Robot::from_dir(dir.path()).unwrap();
    let explicit = Robot::from_dir(robot_dir(GOOD).path()).unwrap();
    let (m, e) = (
        r.mobile.as_ref().unwrap(),
        explicit.mobile.as_ref().unwrap(),
    );
    // What the URDF gave.
    assert_eq!(m.base_link, "mobile_base");
    assert_eq!(
        m.base_joint_names(),
        ["virtual_joint/x", "virtual_joint/y", "virtual_joint/theta"]
    );
    assert_eq!(m.planar.as_ref().unwrap().parent_frame, "odom");
    assert!((m.mount.pos - e.mount.pos).norm() < 1e-12);
    assert!((m.mount.rot - e.mount.rot).norm() < 1e-12);
    assert!((r.floor_below_base() - 0.45).abs() < 1e-12);
    let filled = r.config.mobile.as_ref().unwrap();
    assert_eq!(filled.base_link.as_deref(), Some("mobile_base"));
    assert_eq!(filled.mount.unwrap().xyz, [0.15, 0.0, 0.45]);
    // The footprint is the base box's outline, 0.60 m x 0.50 m (the arm base's cylinder lies
    // inside it).
    let FootprintSource::Collision { links } = &m.footprint_source else {
        panic!("{:?}", m.footprint_source)
    };
    assert_eq!(links, &["mobile_base", "base_link"]);
    assert_eq!(m.footprint.len(), 4, "{:?}", m.footprint);
    for corner in [[0.3, 0.25], [-0.3, 0.25], [-0.3, -0.25], [0.3, -0.25]] {
        assert!(
            m.footprint
                .iter()
                .any(|p| (p[0] - corner[0]).abs() < 1e-9 && (p[1] - corner[1]).abs() < 1e-9),
            "{corner:?} not in {:?}",
            m.footprint
        );
    }
    // The two whole-body models agree on every body, every collision verdict.
    assert_eq!(m.model.dof(), e.model.dof());
    let (mut dv, mut de) = (m.model.new_data(), e.model.new_data());
    let mut seed = 7;
    let mut verdicts = [0; 2];
    for _ in 0..200 {
        let q: Vec<f64> = (0..9)
            .map(|i| lcg(&mut seed) * if i < 2 { 5.0 } else { 3.1 })
            .collect();
        let tv = *forward_kinematics(&m.model, &mut dv, &q);
        let te = *forward_kinematics(&e.model, &mut de, &q);
        assert!((tv.pos - te.pos).norm() < 1e-12 && (tv.rot - te.rot).norm() < 1e-12);
        for name in ["mobile_base", "shoulder_link", "wrist_3_link"] {
            let a = link_placement(&m.model, &dv, m.model.link_index(name).unwrap());
            let b = link_placement(&e.model, &de, e.model.link_index(name).unwrap());
            assert!((a.pos - b.pos).norm() < 1e-12, "{name}");
        }
        let free = |c: Contact| matches!(c, Contact::Free);
        let verdict = free(check_collisions(&m.model, &dv));
        assert_eq!(verdict, free(check_collisions(&e.model, &de)), "{q:?}");
        verdicts[usize::from(verdict)] += 1;
    }
    assert!(
        verdicts.iter().all(|&n| n > 10),
        "colliding, free: {verdicts:?}"
    );
}

#[test]
fn the_srdf_virtual_joint_names_the_base() {
    let dir = robot_dir(&virtual_toml().replace(
        "urdf = \"virtual.urdf\"",
        "urdf = \"virtual.urdf\"\nsrdf = \"robot.srdf\"",
    ));
    let srdf = |child: &str| {
        format!(
            r#"<robot name="mobile_ur5">
  <virtual_joint name="base" type="fixed" parent_frame="world" child_link="{child}"/>
  <virtual_joint name="drive" type="planar" parent_frame="map" child_link="{child}"/>
</robot>"#
        )
    };
    std::fs::write(dir.path().join("robot.srdf"), srdf("mobile_base")).unwrap();
    let r = Robot::from_dir(dir.path()).unwrap();
    let m = r.mobile.as_ref().unwrap();
    assert_eq!(m.base_joint_names(), ["drive/x", "drive/y", "drive/theta"]);
    assert_eq!(m.planar.as_ref().unwrap().parent_frame, "map");
    // A planar joint on another link than the URDF's root.
    std::fs::write(dir.path().join("robot.srdf"), srdf("base_link")).unwrap();
    let err = Robot::from_dir(dir.path()).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, RobotError::Field { field, .. } if field == "srdf")
            && msg.contains("root link `mobile_base`")
            && msg.contains("robot.toml"),
        "{msg}"
    );
    // robot.toml's name wins over the SRDF's.
    std::fs::write(dir.path().join("robot.srdf"), srdf("mobile_base")).unwrap();
    let named = virtual_toml().replace("[mobile]\n", "[mobile]\nvirtual_joint = \"base\"\n");
    let named = named.replace(
        "urdf = \"virtual.urdf\"",
        "urdf = \"virtual.urdf\"\nsrdf = \"robot.srdf\"",
    );
    std::fs::write(dir.path().join("robot.toml"), named).unwrap();
    let r = Robot::from_dir(dir.path()).unwrap();
    assert_eq!(
        r.mobile.as_ref().unwrap().base_joint_names()[2],
        "base/theta"
    );
}

#[test]
fn a_lift_held_at_one_value_raises_the_arm_base() {
    let toml = virtual_toml().replace("urdf = \"virtual.urdf\"", "urdf = \"lift.urdf\"");
    let toml = toml.replace(
        "[mobile]\n",
        "[fixed_joints]\narm_mount_joint = 0.2\n[mobile]\n",
    );
    let dir = robot_dir(&toml);
    let r = Robot::from_dir(dir.path()).unwrap();
    let m = r.mobile.as_ref().unwrap();
    assert!((m.mount.pos - nalgebra::Vector3::new(0.15, 0.0, 0.65)).norm() < 1e-12);
    assert!((r.floor_below_base() - 0.65).abs() < 1e-12);
    assert_eq!(m.held.get("arm_mount_joint"), Some(&0.2));
    // The lift is folded into both models: the arm has its 6 joints, the whole body 3 + 6.
    assert_eq!((r.arm.dof(), m.model.dof()), (6, 9));
    assert_eq!(r.arm.floor_z(), Some(-0.65));
    let mut d = m.model.new_data();
    forward_kinematics(&m.model, &mut d, &[0.0; 9]);
    let arm_base = link_placement(&m.model, &d, m.model.link_index("base_link").unwrap());
    assert!((arm_base.pos.z - 0.65).abs() < 1e-12);
    // Out of the lift's limits.
    let high = toml.replace("arm_mount_joint = 0.2", "arm_mount_joint = 0.5");
    std::fs::write(dir.path().join("robot.toml"), high).unwrap();
    let err = Robot::from_dir(dir.path()).unwrap_err().to_string();
    assert!(
        err.contains("arm_mount_joint") && err.contains("limits"),
        "{err}"
    );
}

#[test]
fn a_lift_left_free_is_the_torso_the_query_chooses() {
    // `lift.urdf`: the arm base on a prismatic joint along z, 0 to 0.3 m, at 0.45 m above the
    // floor at 0. Not held, it is the torso: the mount at its lowest, the floor below the arm
    // base at its highest, and the whole body has it as its fourth joint.
    let toml = virtual_toml().replace("urdf = \"virtual.urdf\"", "urdf = \"lift.urdf\"");
    let dir = robot_dir(&toml);
    let r = Robot::from_dir(dir.path()).unwrap();
    let m = r.mobile.as_ref().unwrap();
    let t = m.torso.as_ref().expect("a torso");
    assert_eq!(
        (t.joint.as_str(), t.lowest, t.highest),
        ("arm_mount_joint", 0.0, 0.3)
    );
    assert!((t.travel - 0.3).abs() < 1e-12);
    assert!(m.held.is_empty());
    assert!((m.mount.pos - nalgebra::Vector3::new(0.15, 0.0, 0.45)).norm() < 1e-12);
    assert!((r.floor_below_base() - 0.75).abs() < 1e-12);
    assert_eq!(r.arm.floor_z(), Some(-0.75));
    assert_eq!((r.arm.dof(), m.model.dof()), (6, 10));
    assert_eq!(m.model.joints()[3].name, "arm_mount_joint");
    // The whole body's arm base rises with the torso joint by its value.
    let mut d = m.model.new_data();
    for v in [0.0, 0.1, 0.3] {
        let mut q = [0.0; 10];
        q[3] = t.value(v);
        forward_kinematics(&m.model, &mut d, &q);
        let arm_base = link_placement(&m.model, &d, m.model.link_index("base_link").unwrap());
        assert!((arm_base.pos.z - (0.45 + v)).abs() < 1e-12, "{v}");
        assert!((t.lift(q[3]) - v).abs() < 1e-12);
    }
    // Given, `floor_below_base` must be the arm base's height with the torso at its top.
    let low = toml.replace("[mobile]\n", "floor_below_base = 0.45\n[mobile]\n");
    std::fs::write(dir.path().join("robot.toml"), &low).unwrap();
    let err = Robot::from_dir(dir.path()).unwrap_err();
    assert_eq!(err.field(), Some("floor_below_base"), "{err}");
    // A lift whose axis points down: its lowest arm base is at its upper limit.
    std::fs::write(dir.path().join("robot.toml"), &toml).unwrap();
    let urdf = std::fs::read_to_string(dir.path().join("lift.urdf")).unwrap();
    let down = urdf.replace(
        "<axis xyz=\"0 0 1\"/><limit lower=\"0\" upper=\"0.3\"",
        "<axis xyz=\"0 0 -2\"/><limit lower=\"-0.3\" upper=\"0\"",
    );
    assert_ne!(down, urdf);
    std::fs::write(dir.path().join("lift.urdf"), down).unwrap();
    let r = Robot::from_dir(dir.path()).unwrap();
    let t = r.mobile.as_ref().unwrap().torso.clone().unwrap();
    assert_eq!((t.lowest, t.highest), (0.0, -0.3));
    assert!((t.travel - 0.3).abs() < 1e-12);
    assert!((t.value(0.1) + 0.1).abs() < 1e-12);
}

#[test]
fn a_free_joint_that_does_not_lift_the_arm_base_straight_up_is_refused() {
    // Sliding along x, or turning: the query cannot choose it, and the error says to hold it.
    let toml = virtual_toml().replace("urdf = \"virtual.urdf\"", "urdf = \"slide.urdf\"");
    let dir = robot_dir(&toml);
    let err = Robot::from_dir(dir.path()).unwrap_err();
    let text = err.to_string();
    assert_eq!(err.field(), Some("fixed_joints"), "{text}");
    assert!(
        text.contains("arm_mount_joint") && text.contains("not straight up"),
        "{text}"
    );
    let urdf = std::fs::read_to_string(dir.path().join("slide.urdf")).unwrap();
    std::fs::write(
        dir.path().join("slide.urdf"),
        urdf.replace(
            "type=\"prismatic\"><axis xyz=\"1 0 0\"/>",
            "type=\"revolute\"><axis xyz=\"0 0 1\"/>",
        ),
    )
    .unwrap();
    let err = Robot::from_dir(dir.path()).unwrap_err();
    assert!(err.to_string().contains("is not prismatic"), "{err}");
}

#[test]
fn a_round_base_gives_a_polygon_that_holds_its_circle_and_hugs_it() {
    let dir = robot_dir(&virtual_toml());
    let urdf = std::fs::read_to_string(dir.path().join("virtual.urdf")).unwrap();
    let round = urdf.replace(
        r#"<geometry><box size="0.6 0.5 0.45"/></geometry>"#,
        r#"<geometry><cylinder radius="0.32" length="0.45"/></geometry>"#,
    );
    assert_ne!(round, urdf);
    std::fs::write(dir.path().join("virtual.urdf"), round).unwrap();
    let r = Robot::from_dir(dir.path()).unwrap();
    let fp = &r.mobile.as_ref().unwrap().footprint;
    assert_eq!(fp.len(), graspmap_robot::FOOTPRINT_DIRECTIONS);
    let slack = 0.32 * (1.0 / (std::f64::consts::PI / 64.0).cos() - 1.0);
    for (i, a) in fp.iter().enumerate() {
        let b = fp[(i + 1) % fp.len()];
        // Each edge's line is tangent to the circle (distance from the centre = r) ...
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let dist = (a[0] * ey - a[1] * ex).abs() / ex.hypot(ey);
        assert!((dist - 0.32).abs() < 1e-9, "edge {i}: {dist}");
        // ... and no corner is farther out than the circumscribed 64-gon's.
        assert!(a[0].hypot(a[1]) <= 0.32 + slack + 1e-9, "corner {i}");
        assert!(a[0] * b[1] - a[1] * b[0] > 0.0, "edge {i} turns clockwise");
    }
}
