//! Every bad robot.toml gives its own error, naming the file and the field; the shipped robots
//! load.

use std::path::{Path, PathBuf};

use graspmap_robot::{Robot, RobotDescription, RobotError};

fn robots_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

/// `text` without the element that starts with `start` and ends with the first `end` after it.
fn cut(text: &str, start: &str, end: &str) -> String {
    let a = text.find(start).unwrap_or_else(|| panic!("no `{start}`"));
    let b = a + text[a..].find(end).unwrap() + end.len();
    format!("{}{}", &text[..a], &text[b..])
}

/// The mobile UR5's URDF without its three base joints: the tree starts at `mobile_base`, as a
/// vendor's mobile manipulator starts at `base_footprint`.
pub(crate) fn without_base_joints(urdf: &str) -> String {
    let mut t = urdf.to_owned();
    for link in ["world", "base_x_link", "base_y_link"] {
        t = t.replace(&format!("<link name=\"{link}\"/>"), "");
    }
    for joint in ["base_x_joint", "base_y_joint", "base_yaw_joint"] {
        t = cut(&t, &format!("<joint name=\"{joint}\""), "</joint>");
    }
    t
}

/// A robot directory with `robot.toml` text and the mobile UR5's URDF as `robot.urdf`, beside
/// variants of it: `virtual.urdf` (no base joints), `bare-base.urdf` (no collision geometry on
/// the base or the arm base), `lift.urdf` (no base joints, the arm on a prismatic lift, 0 to
/// 0.3 m) and `slide.urdf` (the same joint sliding along x).
pub(crate) fn robot_dir(toml: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let urdf = std::fs::read_to_string(robots_dir().join("mobile-ur5/mobile-ur5.urdf")).unwrap();
    let write = |name: &str, text: &str| std::fs::write(dir.path().join(name), text).unwrap();
    write("robot.urdf", &urdf);
    write("virtual.urdf", &without_base_joints(&urdf));
    let bare = cut(
        &cut(&urdf, "<collision>", "</collision>"),
        "<collision>",
        "</collision>",
    );
    write("bare-base.urdf", &bare);
    let lift = without_base_joints(&urdf).replace(
        r#"<joint name="arm_mount_joint" type="fixed">"#,
        r#"<joint name="arm_mount_joint" type="prismatic"><axis xyz="0 0 1"/><limit lower="0" upper="0.3" effort="1" velocity="1"/>"#,
    );
    write("lift.urdf", &lift);
    write(
        "slide.urdf",
        &lift.replace("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"1 0 0\"/>"),
    );
    write("robot.toml", toml);
    dir
}

pub(crate) const GOOD: &str = r#"
name = "t"
urdf = "robot.urdf"
base_link = "base_link"
tip_link = "flange"
home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
floor_below_base = 0.45
[mobile]
root_link = "world"
base_link = "mobile_base"
footprint = [[0.3, 0.25], [-0.3, 0.25], [-0.3, -0.25], [0.3, -0.25]]
mount = { xyz = [0.15, 0.0, 0.45] }
[gripper]
boxes = [{ name = "body", center = [0.0, 0.0, -0.05], size = [0.07, 0.13, 0.09] }]
[presets.coarse.grid]
r_min = 0.2
r_max = 0.95
r_step = 0.25
pan_step_deg = 60.0
tilt_min_deg = -60.0
tilt_max_deg = 90.0
tilt_step_deg = 30.0
[presets.fine.grid]
r_min = 0.2
r_max = 0.95
r_step = 0.05
pan_step_deg = 20.0
tilt_min_deg = -60.0
tilt_max_deg = 90.0
tilt_step_deg = 7.5
"#;

#[test]
fn an_srdf_naming_links_the_urdf_lacks_is_refused_or_its_pairs_skipped() {
    // An SRDF of another release of the robot: one pair names a sensor this URDF does not have.
    let srdf = r#"<robot name="t">
  <disable_collisions link1="shoulder_link" link2="forearm_link" reason="Never"/>
  <disable_collisions link1="base_laser_link" link2="upper_arm_link" reason="Never"/>
</robot>"#;
    let toml = GOOD.replace(
        "urdf = \"robot.urdf\"",
        "urdf = \"robot.urdf\"\nsrdf = \"r.srdf\"",
    );
    let dir = robot_dir(&toml);
    std::fs::write(dir.path().join("r.srdf"), srdf).unwrap();
    let err = Robot::from_dir(dir.path()).unwrap_err();
    let text = err.to_string();
    assert_eq!(err.field(), Some("srdf"), "{text}");
    assert!(
        text.contains("line 3") && text.contains("base_laser_link") && text.contains("skip"),
        "{text}"
    );
    let skip = toml.replace(
        "[mobile]",
        "[collision]\nsrdf_unknown_links = \"skip\"\n[mobile]",
    );
    std::fs::write(dir.path().join("robot.toml"), skip).unwrap();
    let r = Robot::from_dir(dir.path()).unwrap();
    assert_eq!(r.srdf_skipped, ["base_laser_link"]);
    let kept = &r.srdf.as_ref().unwrap().pairs;
    assert_eq!(kept.len(), 1);
    assert_eq!(
        (kept[0].link1.as_str(), kept[0].link2.as_str()),
        ("shoulder_link", "forearm_link")
    );
    // A value other than the two is the file's error.
    let bad = toml.replace(
        "[mobile]",
        "[collision]\nsrdf_unknown_links = \"warn\"\n[mobile]",
    );
    std::fs::write(dir.path().join("robot.toml"), bad).unwrap();
    let err = Robot::from_dir(dir.path()).unwrap_err().to_string();
    assert!(
        err.contains("srdf_unknown_links") || err.contains("warn"),
        "{err}"
    );
}

#[test]
fn every_shipped_robot_loads() {
    for entry in std::fs::read_dir(robots_dir()).unwrap() {
        let dir = entry.unwrap().path();
        if !dir.join("robot.toml").is_file() {
            continue;
        }
        let robot = Robot::from_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        assert_eq!(robot.home().len(), robot.arm.dof(), "{}", dir.display());
        assert!(!robot.config.presets.is_empty(), "{}", dir.display());
    }
}

#[test]
fn a_good_robot_toml_loads_with_its_models() {
    let dir = robot_dir(GOOD);
    let r = Robot::from_dir(dir.path()).unwrap();
    assert_eq!(r.arm.dof(), 6);
    let mobile = r.mobile.as_ref().unwrap();
    assert_eq!(mobile.model.dof(), 9);
    let area2 = |p: &[[f64; 2]]| -> f64 {
        (0..p.len())
            .map(|i| {
                let (a, b) = (p[i], p[(i + 1) % p.len()]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum()
    };
    assert!(area2(&mobile.footprint) > 0.0);
    // Given clockwise, the footprint is kept counter-clockwise.
    let cw = robot_dir(&GOOD.replace(
        "[[0.3, 0.25], [-0.3, 0.25], [-0.3, -0.25], [0.3, -0.25]]",
        "[[0.3, -0.25], [-0.3, -0.25], [-0.3, 0.25], [0.3, 0.25]]",
    ));
    let d = RobotDescription::from_dir(cw.path()).unwrap();
    let footprint = &d.config.mobile.as_ref().unwrap().footprint;
    assert!(area2(footprint) > 0.0);
    assert_eq!(footprint[0], [0.3, 0.25]);
    assert_eq!(r.config.gripper.as_ref().unwrap().boxes[0].name, "body");
    assert_eq!(
        r.config.presets["coarse"].node_count(),
        4 * 6 * 6,
        "presets are parsed into sampling settings"
    );
}

#[test]
fn the_description_needs_no_urdf() {
    let dir = robot_dir(GOOD);
    std::fs::remove_file(dir.path().join("robot.urdf")).unwrap();
    let d = RobotDescription::from_dir(dir.path()).unwrap();
    assert_eq!(d.config.name, "t");
    assert_eq!(d.toml_text, GOOD);
    // The models do.
    let err = Robot::from_description(d).unwrap_err();
    assert!(matches!(err, RobotError::Io { .. }), "{err:?}");
}

#[test]
fn each_bad_robot_toml_has_its_own_error() {
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "unknown field",
            GOOD.replace("name = \"t\"", "name = \"t\"\ncolour = \"red\""),
            "colour",
        ),
        (
            "missing field",
            GOOD.replace("home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]\n", ""),
            "home",
        ),
        (
            "home length",
            GOOD.replace(
                "home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]",
                "home = [0.0]",
            ),
            "home",
        ),
        (
            "home limits",
            GOOD.replace("home = [0.0,", "home = [9.0,"),
            "shoulder_pan_joint",
        ),
        (
            "home not finite",
            GOOD.replace("home = [0.0,", "home = [nan,"),
            "home",
        ),
        (
            "bad link",
            GOOD.replace("tip_link = \"flange\"", "tip_link = \"hand\""),
            "hand",
        ),
        (
            "mount",
            GOOD.replace("xyz = [0.15, 0.0, 0.45]", "xyz = [0.2, 0.0, 0.45]"),
            "mobile.mount",
        ),
        (
            "mount tilt",
            GOOD.replace(
                "mount = { xyz = [0.15, 0.0, 0.45] }",
                "mount = { xyz = [0.15, 0.0, 0.45], rpy = [0.1, 0.0, 0.0] }",
            ),
            "mobile.mount.rpy",
        ),
        (
            "floor",
            GOOD.replace("floor_below_base = 0.45", "floor_below_base = 0.3"),
            "floor_below_base",
        ),
        (
            "footprint",
            GOOD.replace(
                "[[0.3, 0.25], [-0.3, 0.25], [-0.3, -0.25], [0.3, -0.25]]",
                "[[0.3, 0.25], [-0.3, -0.25], [-0.3, 0.25], [0.3, -0.25]]",
            ),
            "mobile.footprint",
        ),
        (
            "footprint and radius",
            GOOD.replace("footprint = [", "robot_radius = 0.3\nfootprint = ["),
            "mobile.robot_radius",
        ),
        (
            "radius not positive",
            GOOD.replace(
                "footprint = [[0.3, 0.25], [-0.3, 0.25], [-0.3, -0.25], [0.3, -0.25]]",
                "robot_radius = -0.3",
            ),
            "mobile.robot_radius",
        ),
        (
            "no footprint to derive",
            GOOD.replace(
                "footprint = [[0.3, 0.25], [-0.3, 0.25], [-0.3, -0.25], [0.3, -0.25]]\n",
                "",
            )
            .replace("urdf = \"robot.urdf\"", "urdf = \"bare-base.urdf\""),
            "mobile.footprint",
        ),
        (
            "base link off the root",
            GOOD.replace("root_link = \"world\"\n", ""),
            "mobile.base_link",
        ),
        (
            "a free joint below the base that does not lift the arm base",
            GOOD.replace("root_link = \"world\"\n", "")
                .replace("base_link = \"mobile_base\"", "")
                .replace("urdf = \"robot.urdf\"", "urdf = \"slide.urdf\""),
            "fixed_joints",
        ),
        (
            "wrong type",
            GOOD.replace("floor_below_base = 0.45", "floor_below_base = \"low\""),
            "floor_below_base",
        ),
        (
            "missing urdf",
            GOOD.replace("urdf = \"robot.urdf\"", "urdf = \"gone.urdf\""),
            "gone.urdf",
        ),
        (
            "margin",
            GOOD.replace("[mobile]", "[collision]\nmargin = -1.0\n[mobile]"),
            "collision.margin",
        ),
        (
            "allowed link",
            GOOD.replace(
                "[mobile]",
                "[collision]\nallowed = [[\"ghost\", \"floor\"]]\n[mobile]",
            ),
            "ghost",
        ),
        (
            "base joints",
            GOOD.replace("root_link = \"world\"", "root_link = \"base_y_link\""),
            "mobile.root_link",
        ),
        (
            "gripper size",
            GOOD.replace("size = [0.07, 0.13, 0.09]", "size = [0.07, 0.0, 0.09]"),
            "gripper.boxes[0].size",
        ),
        (
            "gripper unknown field",
            GOOD.replace(
                "size = [0.07, 0.13, 0.09]",
                "size = [0.07, 0.1, 0.09], colour = 1",
            ),
            "colour",
        ),
        // A preset the run may never use is checked all the same.
        (
            "preset range",
            GOOD.replace("r_step = 0.05", "r_step = -0.05"),
            "presets.fine.grid.r_step",
        ),
        (
            "preset typo",
            GOOD.replace("tilt_step_deg = 7.5", "tilt_stpe_deg = 7.5"),
            "tilt_stpe_deg",
        ),
    ];
    for (what, text, needle) in cases {
        let dir = robot_dir(&text);
        let err = Robot::from_dir(dir.path()).expect_err(what);
        let msg = err.to_string();
        assert!(
            msg.contains(needle),
            "{what}: `{msg}` does not name `{needle}`"
        );
        assert!(
            msg.contains("robot.toml") || msg.contains(".urdf"),
            "{what}: `{msg}` names no file"
        );
        let kind_ok = match what {
            "unknown field"
            | "missing field"
            | "wrong type"
            | "gripper unknown field"
            | "preset typo" => matches!(err, RobotError::Toml { .. }),
            "missing urdf" => matches!(err, RobotError::Io { .. }),
            "bad link" | "allowed link" => matches!(err, RobotError::Urdf { .. }),
            _ => matches!(err, RobotError::Field { .. }),
        };
        assert!(kind_ok, "{what}: {err:?}");
        // What the description alone can see, it reports without the URDF.
        let needs_urdf = matches!(
            what,
            "home length"
                | "home limits"
                | "bad link"
                | "mount"
                | "floor"
                | "missing urdf"
                | "allowed link"
                | "base joints"
                | "no footprint to derive"
                | "base link off the root"
                | "a free joint below the base that does not lift the arm base"
        );
        assert_eq!(
            RobotDescription::from_dir(dir.path()).is_err(),
            !needs_urdf,
            "{what}"
        );
    }
}

#[test]
fn a_round_base_is_the_polygon_circumscribed_about_its_radius() {
    let text = GOOD.replace(
        "footprint = [[0.3, 0.25], [-0.3, 0.25], [-0.3, -0.25], [0.3, -0.25]]",
        "robot_radius = 0.28",
    );
    let dir = robot_dir(&text);
    let d = RobotDescription::from_dir(dir.path()).unwrap();
    let fp = &d.config.mobile.as_ref().unwrap().footprint;
    assert_eq!(fp.len(), graspmap_robot::RADIUS_SIDES);
    // Every edge touches the circle at its midpoint (the polygon holds the circle and hugs it),
    // counter-clockwise.
    for (i, a) in fp.iter().enumerate() {
        let b = fp[(i + 1) % fp.len()];
        let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        assert!((mid[0].hypot(mid[1]) - 0.28).abs() < 1e-12, "edge {i}");
        assert!(a[0] * b[1] - a[1] * b[0] > 0.0, "edge {i} turns clockwise");
    }
    // The whole robot loads with it.
    Robot::from_description(d).unwrap();
}
