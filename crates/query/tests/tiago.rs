//! PAL Robotics' TIAGo as it ships (`robots/tiago`: the vendor's URDF made by xacro and its
//! MoveIt SRDF, unedited; one 7-dof arm on a 0.35 m torso lift and a round base, a parallel
//! gripper whose fingers reach 0.10 m beyond the grasping frame): plans for picks from shelves
//! at 0.3, 0.8 and 1.4 m and a pick-and-place between two tables, the torso chosen, each
//! returned configuration replayed by joint name ([`verify_named`]).

use super::*;

use crate::replay::{Fingers, shelf, two_tables_held_above, verify_named};

#[test]
fn tiago_picks_from_shelves_and_between_tables_choosing_its_torso() {
    let out = tempfile::tempdir().unwrap();
    let table = coarse_table("tiago", out.path());
    let robot = MobileRobot::from_dir(repo().join("robots/tiago")).unwrap();
    assert_eq!(robot.dof(), 7);
    let index = TableIndex::load(&table, robot.symmetry()).unwrap();
    let planner = Planner::new(&index, &robot, QueryOptions::default()).unwrap();
    let mut torsos = Vec::new();
    for height in [0.3, 0.8, 1.4] {
        let scene = shelf(height, Fingers::AlongX);
        let plan = planner.plan(&scene);
        assert_eq!(
            plan.mode,
            Mode::Single,
            "shelf at {height} m: {:?}",
            plan.reason
        );
        assert!(
            verify_named(&robot, &scene, &plan) >= 1,
            "shelf at {height} m"
        );
        torsos.push(plan.pick.as_ref().unwrap().torso.unwrap());
    }
    // The 1.4 m shelf needs the torso raised; held at the bottom it is out of reach.
    assert!(torsos[2] > 0.2, "{torsos:?}");
    let held = QueryOptions {
        torso: Some(0.0),
        ..QueryOptions::default()
    };
    let low = Planner::new(&index, &robot, held).unwrap();
    assert_eq!(low.plan(&shelf(1.4, Fingers::AlongX)).mode, Mode::None);

    // Held by its centre, 6 cm above the table, the block cannot be taken from above: the
    // fingers would reach 4 cm into the table. Held 7 cm higher it can.
    let tables = two_tables_held_above(0.0);
    assert_eq!(planner.plan(&tables).mode, Mode::None);
    let tables = two_tables_held_above(0.07);
    let plan = planner.plan(&tables);
    assert_ne!(plan.mode, Mode::None, "{:?}", plan.reason);
    assert!(verify_named(&robot, &tables, &plan) >= 2);
    assert_eq!(
        plan.joint_names.base,
        ["virtual_joint/x", "virtual_joint/y", "virtual_joint/theta"]
    );
    assert_eq!(plan.joint_names.torso.as_deref(), Some("torso_lift_joint"));
    assert_eq!(plan.joint_names.arm[0], "arm_1_joint");
}
