//! Answers replayed by joint name, as a tool outside graspmap would: the JSON's `configuration`
//! of each pose set on the URDF's tree and on the whole-body model, for robots whose base is a
//! virtual planar joint (the PR2, `robots/mobile-ur5-lift`).
//!
//! The hand is recomputed from the configuration through the URDF's tree alone
//! ([`UrdfTree::placement`], which composes the joints' origins and motions and shares no code
//! with the models' forward kinematics); the collision checks use the whole-body model (the
//! base, the torso at its value, what rides on it) against the floor, itself and the scene's
//! boxes.

use super::*;

use graspmap_kinematics::UrdfTree;
use serde_json::Value;

/// The TCP axis along which a robot's fingers close: it sets the roll of the shelf's side grasp.
#[derive(Clone, Copy)]
pub(super) enum Fingers {
    /// `robots/mobile-ur5-lift`: the side grasp has the TCP x axis down, no `paper` sample.
    AlongY,
    /// The PR2: the side grasp has the TCP y axis down, a `paper` sample at β = 270°.
    AlongX,
}

/// A shelf whose top is `height` above the floor with the block on it (`data/shelf.toml`),
/// grasped from above or from the side with the fingers closing horizontally.
pub(super) fn shelf(height: f64, fingers: Fingers) -> Scene {
    let side = match fingers {
        Fingers::AlongY => "[0.0, 1.5707963, 0.0]",
        Fingers::AlongX => "[-1.5707963, 0.0, -1.5707963]",
    };
    let text = include_str!("data/shelf.toml")
        .replace("SIDE_RPY", side)
        .replace("HALF", &(0.5 * height).to_string())
        .replace("GRASP_Z", &(height + 0.06).to_string())
        .replace("HEIGHT", &height.to_string());
    Scene::from_toml_str(&text).unwrap()
}

/// The two-tables example (`docs/examples/two-tables.toml`) with the block grasped from above
/// `above` (m) over its centre rather than at it: for a gripper whose fingers reach far beyond
/// its TCP (TIAGo's, 0.10 m), which would meet the table holding the block by its centre.
pub(super) fn two_tables_held_above(above: f64) -> Scene {
    let text = std::fs::read_to_string(repo().join("docs/examples/two-tables.toml")).unwrap();
    let grasp = "xyz = [0.0, 0.0, 0.0]\nrpy = [3.14159265, 0.0, 0.0]";
    assert!(text.contains(grasp), "the example's top-down grasp");
    let text = text.replace(grasp, &grasp.replace("0.0]\n", &format!("{above}]\n")));
    Scene::from_toml_str(&text).unwrap()
}

/// Every placement of `plan` that has a `q`, checked (see the module doc); how many were.
pub(super) fn verify_named(robot: &MobileRobot, scene: &Scene, plan: &Plan) -> usize {
    let kin = robot.kinematics();
    let mobile = kin.mobile.as_ref().unwrap();
    let tree = UrdfTree::parse(&kin.urdf_text).unwrap();
    let root = tree.root().unwrap().to_owned();
    let json = plan.to_json();
    let base_names: Vec<&str> = json["base_joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let mut checked = 0;
    let poses = [("pick", &json["pick"]), ("place", &json["place"])];
    for (phase, p) in poses {
        if p["q"].is_null() {
            continue;
        }
        for at in [p, &p["whole_body"]] {
            if at.is_null() {
                continue;
            }
            let config: BTreeMap<String, f64> = at["configuration"]
                .as_object()
                .unwrap()
                .iter()
                .map(|(k, v)| (k.clone(), v.as_f64().unwrap()))
                .collect();
            let [x, y, yaw] = [0, 1, 2].map(|i| config[base_names[i]]);
            assert_eq!(x, at["base"]["x"].as_f64().unwrap());
            // The torso by its name, within its limits.
            if let Some(t) = &robot.torso {
                let v = config[&t.joint];
                assert_eq!(v, at["torso"].as_f64().unwrap());
                let (lo, hi) = (t.lowest.min(t.highest), t.lowest.max(t.highest));
                assert!((lo - 1e-9..=hi + 1e-9).contains(&v), "{phase}: torso {v}");
            }
            // The hand by the URDF's tree: the base pose, then the root link to the tip link.
            let base = Pose::from_xyz_rpy([x, y, 0.0], [0.0, 0.0, yaw]);
            let tool = tree
                .placement(&root, &kin.config.tip_link, &config)
                .unwrap();
            let hand = base.mul(&tool).mul(&kin.config.tcp.pose());
            let want = matrix(&p["hand_in_world"]);
            assert!(
                (hand.pos - want.pos).norm() < 1e-4,
                "{phase}: hand at {:?}, the grasp at {:?}",
                hand.pos,
                want.pos
            );
            let (_, rot) = hand.distance(&want);
            assert!(rot < 1e-3, "{phase}: hand turned {rot} rad off the grasp");
            // The whole body at that configuration: free of the floor and of itself, and what
            // rides on the torso and the arm clear of the scene's boxes.
            let q: Vec<f64> = mobile
                .model
                .joints()
                .iter()
                .map(|j| config[&j.name])
                .collect();
            let mut data = mobile.model.new_data();
            forward_kinematics(&mobile.model, &mut data, &q);
            assert!(
                matches!(check_collisions(&mobile.model, &data), Contact::Free),
                "{phase}: the robot collides with itself or the floor at {config:?}"
            );
            let boxes: Vec<BoxObstacle> = scene
                .obstacles
                .iter()
                .map(|o| {
                    let b = o.shape.bounding_box();
                    BoxObstacle {
                        pose: Pose::new(b.rot, b.centre),
                        half: b.half,
                        min_body: 4,
                    }
                })
                .collect();
            assert!(
                check_obstacles(&mobile.model, &data, &boxes, 0.0).is_none(),
                "{phase}: the arm meets the scene at {config:?}"
            );
            checked += 1;
        }
    }
    checked
}

fn matrix(v: &Value) -> Pose {
    let m: Vec<Vec<f64>> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect();
    let rot = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
    Pose::new(rot, Vector3::new(m[0][3], m[1][3], m[2][3]))
}
