//! Every bad URDF gives its own error, naming the element (robot.toml: graspmap-robot's tests).

use graspmap_kinematics::{ChainSpec, Model, UrdfError, Warning};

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
