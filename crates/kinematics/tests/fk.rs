//! Forward kinematics against published DH products and an independent composition.

use graspmap_kinematics::{Pose, forward_kinematics, link_placement, tip_placement};
use nalgebra::Vector3;

use crate::common::*;

#[test]
fn ur5_fk_equals_published_dh_product() {
    let robot = robot("ur5");
    let model = &robot.arm;
    let mut data = model.new_data();
    let mut rng = Rng(1);
    for _ in 0..500 {
        let q = rng.config(model);
        let tcp = *forward_kinematics(model, &mut data, &q);
        let dh = dh_standard(&UR5_D, &UR5_A, &UR5_ALPHA, &q);
        assert!((tcp.pos - dh.pos).norm() < 1e-9, "q = {q:?}");
        assert!((tcp.rot - dh.rot).norm() < 1e-9, "q = {q:?}");
    }
    // The zero configuration, checked by hand: the arm stretched along -x.
    let tcp = *forward_kinematics(model, &mut data, &[0.0; 6]);
    let expect = Vector3::new(-0.425 - 0.39225, -0.10915 - 0.0823, 0.089159 - 0.09465);
    assert!((tcp.pos - expect).norm() < 1e-12, "{:?}", tcp.pos);
}

#[test]
fn panda_fk_equals_published_craig_dh_product() {
    let robot = robot("panda");
    let model = &robot.arm;
    assert_eq!(model.dof(), 7);
    let mut data = model.new_data();
    let mut rng = Rng(2);
    for _ in 0..500 {
        let q = rng.config(model);
        let tcp = *forward_kinematics(model, &mut data, &q);
        let dh = dh_modified(&PANDA_A, &PANDA_D, &PANDA_ALPHA, &q, 0.107);
        assert!(
            (tcp.pos - dh.pos).norm() < 1e-9 && (tcp.rot - dh.rot).norm() < 1e-9,
            "q = {q:?}"
        );
    }
}

#[test]
fn mobile_whole_body_is_base_pose_times_mount_times_arm() {
    let robot = robot("mobile-ur5");
    let mobile = robot.mobile.as_ref().unwrap();
    let whole = &mobile.model;
    assert_eq!(whole.dof(), 9);
    let mut wd = whole.new_data();
    let mut ad = robot.arm.new_data();
    let mut rng = Rng(3);
    for _ in 0..200 {
        let (x, y, yaw) = (
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-3.0, 3.0),
        );
        let arm_q = rng.config(&robot.arm);
        let mut q = vec![x, y, yaw];
        q.extend_from_slice(&arm_q);
        let got = *forward_kinematics(whole, &mut wd, &q);
        let base = Pose::from_xyz_rpy([x, y, 0.0], [0.0, 0.0, yaw]);
        let expect = base
            .mul(&mobile.mount)
            .mul(forward_kinematics(&robot.arm, &mut ad, &arm_q));
        let (dp, dr) = got.distance(&expect);
        assert!(dp < 1e-12 && dr < 1e-12);
    }
}

#[test]
fn link_frames_follow_the_urdf() {
    let robot = robot("ur5");
    let model = &robot.arm;
    let mut data = model.new_data();
    let q = [0.3, -0.4, 0.5, -0.6, 0.7, -0.8];
    forward_kinematics(model, &mut data, &q);
    // Link i of the UR5 URDF is DH frame i-1 turned by q_i: its origin is DH frame i-1's.
    for i in 1..=6 {
        let dh_prev = dh_standard(&UR5_D, &UR5_A, &UR5_ALPHA, &q[..i - 1]);
        let link = link_placement(model, &data, model.joints()[i - 1].child_link);
        assert!((link.pos - dh_prev.pos).norm() < 1e-12, "link {i}");
        // Its z axis is joint i's axis, DH z_{i-1}.
        assert!((link.rot.column(2) - dh_prev.rot.column(2)).norm() < 1e-12);
    }
    let tip = tip_placement(model, &data);
    assert_eq!(model.links()[model.tip_link()].name, "flange");
    let (dp, dr) = tip.distance(data.tcp());
    assert!(dp < 1e-15 && dr < 1e-12);
}
