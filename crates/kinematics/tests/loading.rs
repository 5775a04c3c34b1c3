//! Every bad URDF and bad robot.toml gives its own error, naming the element.

use graspmap_kinematics::{ChainSpec, Model, Robot, RobotError, UrdfError, Warning};

use crate::common::robots_dir;

const LIMIT: &str = r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#;

fn urdf(body: &str) -> String {
    format!(r#"<robot name="t">{body}</robot>"#)
}

fn chain3(extra: &str) -> String {
    urdf(&format!(
        r#"<link name="a"/><link name="b"/><link name="c"/>
        <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{LIMIT}</joint>
        <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>{LIMIT}</joint>
        {extra}"#
    ))
}

fn load(text: &str) -> Result<Model, UrdfError> {
    Model::from_urdf_str(text, &ChainSpec::new("a", "c"))
}

#[test]
fn good_chain_loads() {
    let m = load(&chain3("")).unwrap();
    assert_eq!(m.dof(), 2);
    assert_eq!(m.joints()[1].name, "j2");
}

#[test]
fn each_bad_urdf_has_its_own_error() {
    type Check = fn(&UrdfError) -> bool;
    let cases: Vec<(&str, String, Check)> = vec![
        ("missing tip", chain3(""), |e| matches!(e, UrdfError::MissingLink { link, .. } if link == "zz")),
        ("joint to missing link", chain3(r#"<joint name="j3" type="fixed"><parent link="c"/><child link="nope"/></joint>"#),
            |e| matches!(e, UrdfError::MissingLink { link, context } if link == "nope" && context.contains("j3"))),
        ("duplicate link", chain3(r#"<link name="b"/>"#), |e| matches!(e, UrdfError::DuplicateLink(l) if l == "b")),
        ("duplicate joint", chain3(r#"<link name="d"/><joint name="j1" type="fixed"><parent link="c"/><child link="d"/></joint>"#),
            |e| matches!(e, UrdfError::DuplicateJoint(j) if j == "j1")),
        ("two parents", chain3(r#"<joint name="j3" type="fixed"><parent link="a"/><child link="c"/></joint>"#),
            |e| matches!(e, UrdfError::Cycle { link, .. } if link == "c")),
        ("nan origin", chain3("").replace(r#"xyz="0 0 0.5""#, r#"xyz="0 nan 0.5""#),
            |e| matches!(e, UrdfError::NonFinite { element, .. } if element.contains("j2"))),
        ("mimic", chain3("").replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 1 0"/><mimic joint="j1"/>"#),
            |e| matches!(e, UrdfError::Mimic(j) if j == "j2")),
        ("floating", chain3("").replace(r#"name="j2" type="revolute""#, r#"name="j2" type="floating""#),
            |e| matches!(e, UrdfError::UnsupportedJoint { joint, .. } if joint == "j2")),
        ("zero axis", chain3("").replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#),
            |e| matches!(e, UrdfError::ZeroAxis(j) if j == "j2")),
        ("empty range", chain3("").replacen(LIMIT, "", 1),
            |e| matches!(e, UrdfError::EmptyRange { joint, .. } if joint == "j1")),
        ("bad shape", chain3("").replace(r#"<link name="b"/>"#, r#"<link name="b"><collision><geometry><sphere radius="-1"/></geometry></collision></link>"#),
            |e| matches!(e, UrdfError::BadShape { link, .. } if link == "b")),
        ("not xml", "<robot".to_string(), |e| matches!(e, UrdfError::Parse(_))),
    ];
    for (what, text, check) in cases {
        let spec = if what == "missing tip" {
            ChainSpec::new("a", "zz")
        } else {
            ChainSpec::new("a", "c")
        };
        let err = Model::from_urdf_str(&text, &spec).expect_err(what);
        assert!(check(&err), "{what}: got {err:?}");
        assert!(!err.to_string().is_empty());
    }
    // Tip above base: no chain.
    let err = Model::from_urdf_str(&chain3(""), &ChainSpec::new("c", "a")).unwrap_err();
    assert!(matches!(err, UrdfError::NotConnected { .. }), "{err:?}");
    // No moving joint.
    let fixed = urdf(
        r#"<link name="a"/><link name="c"/><joint name="f" type="fixed"><parent link="a"/><child link="c"/></joint>"#,
    );
    assert!(matches!(
        load(&fixed),
        Err(UrdfError::JointCount { dof: 0, .. })
    ));
    // An allowed pair naming a link off the chain.
    let mut spec = ChainSpec::new("a", "c");
    spec.allowed_pairs.push(("a".into(), "ghost".into()));
    assert!(
        matches!(Model::from_urdf_str(&chain3(""), &spec), Err(UrdfError::UnknownAllowedLink(l)) if l == "ghost")
    );
}

#[test]
fn side_branches_are_held_fixed_and_unfound_meshes_are_errors() {
    let finger = format!(
        r#"<link name="finger"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
        <joint name="jf" type="prismatic"><parent link="c"/><child link="finger"/><axis xyz="1 0 0"/>{LIMIT}</joint>"#
    );
    let m = load(&chain3(&finger)).unwrap();
    assert!(m.warnings().contains(&Warning::FixedBranch {
        joint: "jf".into(),
        value: 0.0
    }));
    assert_eq!(m.shapes().len(), 1, "the finger keeps its sphere");
    // A mesh that is nowhere: an error naming the link and the path.
    let text = chain3(
        r#"<link name="m"><collision><geometry><mesh filename="package://x/m.stl"/></geometry></collision></link>
        <joint name="jm" type="fixed"><parent link="c"/><child link="m"/></joint>"#,
    );
    let err = load(&text).unwrap_err();
    assert!(
        matches!(&err, UrdfError::MeshNotFound { link, .. } if link == "m"),
        "{err:?}"
    );
    assert!(err.to_string().contains("package://x/m.stl"), "{err}");
}

/// Writes a robot directory with `robot.toml` text and the UR5 URDF.
fn robot_dir(toml: &str) -> tempdir::Dir {
    let dir = tempdir::Dir::new();
    std::fs::copy(
        robots_dir().join("mobile-ur5/mobile-ur5.urdf"),
        dir.path().join("robot.urdf"),
    )
    .unwrap();
    std::fs::write(dir.path().join("robot.toml"), toml).unwrap();
    dir
}

mod tempdir {
    /// A scratch directory removed on drop.
    pub struct Dir(std::path::PathBuf);
    impl Dir {
        pub fn new() -> Self {
            use std::sync::atomic::{AtomicU32, Ordering};
            static N: AtomicU32 = AtomicU32::new(0);
            let p = std::env::temp_dir().join(format!(
                "graspmap-kin-{}-{}",
                std::process::id(),
                N.fetch_add(1, Ordering::SeqCst)
            ));
            std::fs::create_dir_all(&p).unwrap();
            Self(p)
        }
        pub fn path(&self) -> &std::path::Path {
            &self.0
        }
    }
    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

const GOOD: &str = r#"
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
"#;

#[test]
fn good_robot_toml_loads() {
    let dir = robot_dir(GOOD);
    let r = Robot::from_dir(dir.path()).unwrap();
    assert_eq!(r.arm.dof(), 6);
    assert_eq!(r.mobile.unwrap().model.dof(), 9);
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
            "unknown field" | "missing field" | "wrong type" => {
                matches!(err, RobotError::Toml { .. })
            }
            "missing urdf" => matches!(err, RobotError::Io { .. }),
            "bad link" | "allowed link" => matches!(err, RobotError::Urdf { .. }),
            _ => matches!(err, RobotError::Field { .. }),
        };
        assert!(kind_ok, "{what}: {err:?}");
    }
}
