//! The URDF's tree without a model (`UrdfTree`) and the virtual planar base (`PlanarBase`):
//! the tree's placements agree with the model's forward kinematics (two separate routes through
//! the URDF), the planar base is the three joints MoveIt names, and bad inputs are refused.

use std::collections::BTreeMap;

use graspmap_kinematics::{
    ChainSpec, Model, PLANAR_TRAVEL, PlanarBase, UrdfError, UrdfTree, forward_kinematics,
    link_placement,
};

use crate::common::{Rng, robots_dir};

fn mobile_ur5() -> String {
    std::fs::read_to_string(robots_dir().join("mobile-ur5/mobile-ur5.urdf")).unwrap()
}

#[test]
fn the_tree_places_links_as_the_model_does() {
    let text = mobile_ur5();
    let tree = UrdfTree::parse(&text).unwrap();
    assert_eq!(tree.root().unwrap(), "world");
    let model = Model::from_urdf_str(&text, &ChainSpec::new("world", "flange")).unwrap();
    let mut data = model.new_data();
    let mut rng = Rng(11);
    for _ in 0..100 {
        let q = rng.config(&model);
        forward_kinematics(&model, &mut data, &q);
        let values: BTreeMap<String, f64> = model
            .joints()
            .iter()
            .zip(&q)
            .map(|(j, v)| (j.name.clone(), *v))
            .collect();
        for link in ["mobile_base", "base_link", "forearm_link", "flange"] {
            let a = tree.placement("world", link, &values).unwrap();
            let b = link_placement(&model, &data, model.link_index(link).unwrap());
            assert!((a.pos - b.pos).norm() < 1e-12, "{link}");
            assert!((a.rot - b.rot).norm() < 1e-12, "{link}");
        }
    }
    let path = tree.joints_between("mobile_base", "flange").unwrap();
    assert_eq!(path.first().unwrap().name, "arm_mount_joint");
    assert_eq!(path.iter().filter(|j| j.moves()).count(), 6);
    let below = tree.links_below("wrist_3_link").unwrap();
    assert_eq!(below, ["wrist_3_link", "flange"]);
    assert!(matches!(
        tree.joints_between("flange", "world"),
        Err(UrdfError::NotBelow { .. })
    ));
    assert!(matches!(
        tree.placement("world", "nope", &BTreeMap::new()),
        Err(UrdfError::MissingLink { .. })
    ));
}

#[test]
fn a_planar_base_is_three_joints_in_front_of_the_root() {
    // The mobile UR5 without its base joints: the root is mobile_base.
    let text = mobile_ur5();
    let tree = UrdfTree::parse(&text).unwrap();
    let body = tree.placement("world", "flange", &BTreeMap::new()).unwrap();
    let planar = PlanarBase {
        name: "base".into(),
        parent_frame: "odom".into(),
    };
    // In front of the explicit robot's root `world` it adds three more joints.
    let mut spec = ChainSpec::new("odom", "flange");
    spec.planar_base = Some(planar.clone());
    let model = Model::from_urdf_str(&text, &spec).unwrap();
    assert_eq!(model.dof(), 12);
    let names: Vec<&str> = model
        .joints()
        .iter()
        .take(3)
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(names, ["base/x", "base/y", "base/theta"]);
    assert_eq!(planar.joint_names(), ["base/x", "base/y", "base/theta"]);
    let j = &model.joints()[0];
    assert_eq!((j.lower, j.upper), (-PLANAR_TRAVEL, PLANAR_TRAVEL));
    assert!(model.joints()[2].upper.is_infinite());
    // At (x, y, θ) and zero elsewhere the flange is the base turned by θ and moved by (x, y).
    let mut data = model.new_data();
    let (x, y, th) = (1.5, -0.7, 2.2);
    let mut q = vec![0.0; 12];
    q[..3].copy_from_slice(&[x, y, th]);
    forward_kinematics(&model, &mut data, &q);
    let got = link_placement(&model, &data, model.link_index("flange").unwrap());
    let (s, c) = th.sin_cos();
    let want = nalgebra::Vector3::new(
        x + c * body.pos.x - s * body.pos.y,
        y + s * body.pos.x + c * body.pos.y,
        body.pos.z,
    );
    assert!((got.pos - want).norm() < 1e-12, "{:?} vs {want:?}", got.pos);
    // The chain must start at the parent frame; the parent frame and the joints must be new.
    let mut wrong = ChainSpec::new("world", "flange");
    wrong.planar_base = Some(planar.clone());
    assert!(matches!(
        Model::from_urdf_str(&text, &wrong),
        Err(UrdfError::PlanarBase { .. })
    ));
    let clash = PlanarBase {
        name: "base".into(),
        parent_frame: "base_link".into(),
    };
    let mut spec = ChainSpec::new("base_link", "flange");
    spec.planar_base = Some(clash);
    let err = Model::from_urdf_str(&text, &spec).unwrap_err();
    assert!(
        err.to_string().contains("already has a link `base_link`"),
        "{err}"
    );
}

#[test]
fn two_roots_are_named() {
    let urdf = r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#;
    let err = UrdfTree::parse(urdf).unwrap().root().unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("2 root links") && msg.contains("`a`") && msg.contains("`b`"),
        "{msg}"
    );
}
