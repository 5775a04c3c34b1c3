//! The PR2 as it ships (`robots/pr2`: the vendor's URDF and SRDF, unedited, its torso held and
//! its left arm tucked by `robot.toml`): plans for picks from shelves and a pick-and-place
//! between two tables, each returned configuration checked again.
//!
//! The hand is recomputed from the JSON's configuration by joint name through the URDF's tree
//! alone ([`UrdfTree::placement`], which composes the joints' origins and motions and shares no
//! code with the models' forward kinematics); the collision checks use the whole-body model (the
//! base, the torso, the head and the tucked left arm at their places) against the floor, itself
//! and the scene's boxes.

use super::*;

use graspmap_kinematics::{UrdfTree, link_placement};
use serde_json::Value;

/// A shelf whose top is `height` above the floor with the block on it (`data/shelf.toml`).
fn shelf(height: f64) -> Scene {
    let text = include_str!("data/shelf.toml")
        .replace("HALF", &(0.5 * height).to_string())
        .replace("GRASP_Z", &(height + 0.06).to_string())
        .replace("HEIGHT", &height.to_string());
    Scene::from_toml_str(&text).unwrap()
}

/// Every placement of `plan` that has a `q`, checked: its hand on the grasp by the URDF's tree,
/// the whole body free of the floor, itself and the scene.
fn verify_pr2(robot: &MobileRobot, scene: &Scene, plan: &Plan) -> usize {
    let kin = robot.kinematics();
    let mobile = kin.mobile.as_ref().unwrap();
    let tree = UrdfTree::parse(&kin.urdf_text).unwrap();
    let json = plan.to_json();
    let mut checked = 0;
    for (phase, p) in [("pick", &json["pick"]), ("place", &json["place"])] {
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
            assert_eq!(config["world_joint/x"], at["base"]["x"].as_f64().unwrap());
            assert!((config["torso_lift_joint"] - 0.16).abs() < 1e-12);
            // The hand by the URDF's tree: the base pose, then base_footprint to the tool frame.
            let base = Pose::from_xyz_rpy(
                [config["world_joint/x"], config["world_joint/y"], 0.0],
                [0.0, 0.0, config["world_joint/theta"]],
            );
            let tool = tree
                .placement("base_footprint", "r_gripper_tool_frame", &config)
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
            // The whole body at that configuration: free of the floor and of itself, and its arm
            // and gripper links clear of the scene's boxes.
            let names: Vec<&str> = mobile
                .model
                .joints()
                .iter()
                .map(|j| j.name.as_str())
                .collect();
            let q: Vec<f64> = names.iter().map(|n| config[*n]).collect();
            let mut data = mobile.model.new_data();
            forward_kinematics(&mobile.model, &mut data, &q);
            assert!(
                matches!(check_collisions(&mobile.model, &data), Contact::Free),
                "{phase}: the PR2 collides with itself or the floor at {config:?}"
            );
            let arm_base = link_placement(
                &mobile.model,
                &data,
                mobile.model.link_index("r_shoulder_pan_link").unwrap(),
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
                "{phase}: the arm meets the scene (shoulder at {:?})",
                arm_base.pos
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

#[test]
fn the_pr2_picks_from_shelves_and_between_tables() {
    let out = tempfile::tempdir().unwrap();
    let table = coarse_table("pr2", out.path());
    let robot = MobileRobot::from_dir(repo().join("robots/pr2")).unwrap();
    assert_eq!(robot.dof(), 7);
    let index = TableIndex::load(&table, robot.symmetry()).unwrap();
    let planner = Planner::new(&index, &robot, QueryOptions::default()).unwrap();
    let mut answered = Vec::new();
    for height in [0.3, 0.8, 1.4] {
        let scene = shelf(height);
        let plan = planner.plan(&scene);
        if plan.mode != Mode::None {
            assert!(
                verify_pr2(&robot, &scene, &plan) >= 1,
                "shelf at {height} m"
            );
            answered.push(height);
        }
    }
    let tables = scene("two-tables.toml");
    let plan = planner.plan(&tables);
    assert_ne!(plan.mode, Mode::None, "{:?}", plan.reason);
    assert!(verify_pr2(&robot, &tables, &plan) >= 2);
    assert_eq!(
        plan.joint_names.base,
        ["world_joint/x", "world_joint/y", "world_joint/theta"]
    );
    assert_eq!(
        plan.joint_names.held,
        [("torso_lift_joint".to_string(), 0.16)]
    );
    assert_eq!(
        answered,
        [0.3, 0.8],
        "shelves the PR2 served with its torso at 0.16 m"
    );
}

#[test]
fn the_pr2_arm_model_does_not_know_the_base_so_the_query_checks_it() {
    // The table is swept on the arm alone (torso top and up): below the held torso lift, the
    // base, the casters and the torso column are the whole-body model's only. Arm
    // configurations that the arm model finds free but the whole body finds in contact exist
    // (the arm reaching down beside the base), which is what the query's body check is for.
    let robot = MobileRobot::from_dir(repo().join("robots/pr2")).unwrap();
    let kin = robot.kinematics();
    let (arm, body) = (&kin.arm, &kin.mobile.as_ref().unwrap().model);
    let (mut da, mut db) = (arm.new_data(), body.new_data());
    let mut seed = 3u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut arm_free, mut body_hits) = (0, 0);
    for _ in 0..2000 {
        let q: Vec<f64> = arm
            .joints()
            .iter()
            .map(|j| {
                let pi = std::f64::consts::PI;
                let (lo, hi) = (j.lower.max(-pi), j.upper.min(pi));
                lo + (hi - lo) * next()
            })
            .collect();
        forward_kinematics(arm, &mut da, &q);
        if !matches!(check_collisions(arm, &da), Contact::Free) {
            continue;
        }
        arm_free += 1;
        let mut full = vec![0.0; 3];
        full.extend_from_slice(&q);
        forward_kinematics(body, &mut db, &full);
        if !matches!(check_collisions(body, &db), Contact::Free) {
            body_hits += 1;
        }
    }
    assert!(arm_free > 100 && body_hits > 0, "{body_hits} of {arm_free}");
}
