//! The home of a bare URDF given without one: the SRDF's named states (wrapped into the limits),
//! the zero pose, the search; always free by forward kinematics and the collision checks, within
//! the limits, and the same on every load.

use std::path::{Path, PathBuf};

use graspmap_kinematics::{Contact, check_collisions, forward_kinematics};
use graspmap_robot::{HomeSource, Robot};
use graspmap_table::RobotSource;

fn robots_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

fn bare(urdf: &str, base: &str, tip: &str, srdf: Option<PathBuf>) -> Robot {
    let dir = robots_dir();
    let source = RobotSource::Urdf {
        urdf: dir.join(urdf),
        base_link: base.into(),
        tip_link: tip.into(),
        srdf,
        package_paths: vec![dir.join("ur5-ros")],
        floor_z: 0.0,
        home: None,
    };
    Robot::from_source_with(&source, &graspmap_kinematics::PackageResolver::new())
        .expect("the bare URDF loads")
}

/// The home is within the limits and free on the robot's own arm model.
fn assert_free(robot: &Robot) {
    let arm = &robot.arm;
    let home = robot.home();
    assert_eq!(home.len(), arm.dof());
    for (j, &v) in arm.joints().iter().zip(home) {
        assert!(v >= j.lower && v <= j.upper, "{} = {v}", j.name);
    }
    let mut data = arm.new_data();
    forward_kinematics(arm, &mut data, home);
    assert_eq!(check_collisions(arm, &data), Contact::Free, "{home:?}");
}

#[test]
fn the_vendor_srdf_names_the_home_and_a_turn_brings_a_state_into_the_limits() {
    let srdf = robots_dir().join("ur5-ros/ur5.srdf");
    let robot = bare("ur5-ros/ur5.urdf", "base_link", "tool0", Some(srdf.clone()));
    let choice = robot.home_choice.as_ref().expect("no home was given");
    // `home` and `up` are free but stretched out (no straight line from them reaches a sample
    // target); `test_configuration`, bent, is taken as the SRDF gives it.
    assert!(
        matches!(&choice.source, HomeSource::Named { name, wrapped, .. } if name == "test_configuration" && wrapped.is_empty()),
        "{choice:?}"
    );
    assert_eq!(robot.home(), [1.54, -1.62, 1.4, -1.2, -1.6, -0.11]);
    assert_eq!(choice.passed_over.len(), 2, "{:?}", choice.passed_over);
    assert!(
        choice.passed_over[0].starts_with("`home`: free"),
        "{:?}",
        choice.passed_over
    );
    assert_free(&robot);
    // An SRDF whose first state leaves a joint out and whose second gives the elbow (limits ±π)
    // a whole turn too much: the second, turned back.
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(&srdf).unwrap();
    let states = r#"
  <group_state group="ur_manipulator" name="partial">
    <joint name="shoulder_pan_joint" value="0"/>
  </group_state>
  <group_state group="ur_manipulator" name="turned">
    <joint name="shoulder_pan_joint" value="0.2"/>
    <joint name="shoulder_lift_joint" value="-1.5"/>
    <joint name="elbow_joint" value="6.583185307179586"/>
    <joint name="wrist_1_joint" value="-1.5"/>
    <joint name="wrist_2_joint" value="-1.5"/>
    <joint name="wrist_3_joint" value="0"/>
  </group_state>"#;
    let body = text.split("<group_state").next().unwrap().to_owned();
    let rest = &text[text.rfind("</group_state>").unwrap() + "</group_state>".len()..];
    let edited = tmp.path().join("turned.srdf");
    std::fs::write(&edited, format!("{body}{states}{rest}")).unwrap();
    let robot = bare("ur5-ros/ur5.urdf", "base_link", "tool0", Some(edited));
    let choice = robot.home_choice.as_ref().unwrap();
    assert!(
        matches!(&choice.source, HomeSource::Named { name, wrapped, .. } if name == "turned" && wrapped == &["elbow_joint".to_owned()]),
        "{choice:?}"
    );
    assert!((robot.home()[2] - 0.3).abs() < 1e-12, "{:?}", robot.home());
    assert_eq!(choice.passed_over.len(), 1);
    assert!(
        choice.passed_over[0].contains("partial")
            && choice.passed_over[0].contains("shoulder_lift_joint"),
        "{:?}",
        choice.passed_over
    );
    assert_free(&robot);
}

#[test]
fn without_an_srdf_a_colliding_zero_pose_gives_way_to_the_search() {
    // The vendor UR5's stretched zero pose reaches below the floor.
    let robot = bare("ur5-ros/ur5.urdf", "base_link", "tool0", None);
    let choice = robot.home_choice.as_ref().unwrap();
    assert!(
        matches!(choice.source, HomeSource::Searched { .. }),
        "{choice:?}"
    );
    assert_free(&robot);
    // Not the stretched-out singular neighbourhood of the zero pose: its manipulability, from
    // the Jacobian, is well off zero, and its straight lines reach at least a third of the sample targets,
    // recounted here with the public RMRC.
    let arm = &robot.arm;
    let mut data = arm.new_data();
    let w = graspmap_kinematics::manipulability(arm, &mut data, robot.home());
    assert!((w - choice.manipulability).abs() < 1e-12);
    assert!(w > 0.02, "{w}");
    assert!(
        3 * choice.straight_lines >= graspmap_robot::HOME_SCORE_TARGETS,
        "{choice:?}"
    );
    // The vendor's documented home, folded up, is a good one: on other targets of the same kind
    // (the FK of seeded free configurations), the search's home does at least 80 % as well.
    use std::f64::consts::FRAC_PI_2;
    let folded = [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0];
    let mut rng = graspmap_kinematics::sample::SplitMix64::new(7);
    let opts = graspmap_kinematics::RmrcOptions {
        recovery: false,
        ..Default::default()
    };
    let (mut ours, mut theirs, mut n) = (0, 0, 0);
    while n < 60 {
        let q = graspmap_kinematics::sample::random_configuration(arm, &mut rng, 0.5);
        forward_kinematics(arm, &mut data, &q);
        if check_collisions(arm, &data) != Contact::Free {
            continue;
        }
        let target = *forward_kinematics(arm, &mut data, &q);
        n += 1;
        let reached = |data: &mut graspmap_kinematics::Data, home: &[f64]| {
            graspmap_kinematics::rmrc(arm, data, home, &target, &opts).stop
                == graspmap_kinematics::Stop::Reached
        };
        ours += usize::from(reached(&mut data, robot.home()));
        theirs += usize::from(reached(&mut data, &folded));
    }
    assert!(
        5 * ours >= 4 * theirs,
        "{ours} vs the folded home's {theirs} of 60"
    );
    // Deterministic.
    let again = bare("ur5-ros/ur5.urdf", "base_link", "tool0", None);
    assert_eq!(again.home(), robot.home());
    // The capsule UR5 and Panda: whatever their zero pose, a free home within the limits.
    for (urdf, base, tip) in [
        ("ur5/ur5.urdf", "base_link", "flange"),
        ("panda/panda.urdf", "panda_link0", "panda_link8"),
    ] {
        let robot = bare(urdf, base, tip, None);
        assert!(robot.home_choice.is_some());
        assert_free(&robot);
    }
}
