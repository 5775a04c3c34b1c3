//! The closed-form inverse kinematics against forward kinematics: for seeded random `q`, the
//! solutions of `fk(q)` contain `q` (up to `2π` copies) and every one of them reaches the
//! target within the limits — on `robots/ur5`, on `robots/mobile-ur5`'s arm, on a UR5 URDF whose
//! link frames are not DH frames and on a spherical-wrist arm; at wrist and elbow singularities;
//! and models outside both families are refused with the reason.

use graspmap_kinematics::analytic::{AnalyticIk, FREE_SAMPLES, Family, NotAnalytic};
use graspmap_kinematics::{
    ChainSpec, LmOptions, Model, Pose, forward_kinematics, levenberg_marquardt,
};

use crate::common::{Rng, robot, robots_dir};

fn data_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn load(path: &std::path::Path, base: &str, tip: &str) -> Model {
    Model::from_urdf_file(path, &ChainSpec::new(base, tip)).unwrap()
}

/// The UR5 of `tests/data/ur5-rotated-frames.urdf`: a configuration `q` of it is `φ + s q` of
/// `robots/ur5` (the file's header).
fn rotated_ur5() -> Model {
    load(
        &data_dir().join("ur5-rotated-frames.urdf"),
        "base_link",
        "flange",
    )
}
const ROTATED_SHIFT: [f64; 6] = [
    0.0,
    -std::f64::consts::FRAC_PI_2,
    0.0,
    -std::f64::consts::FRAC_PI_2,
    0.0,
    std::f64::consts::PI,
];
const ROTATED_SIGN: [f64; 6] = [1.0, 1.0, -1.0, 1.0, 1.0, 1.0];

fn fk(model: &Model, q: &[f64]) -> Pose {
    *forward_kinematics(model, &mut model.new_data(), q)
}

/// The angle difference wrapped into `[0, π]`.
fn angle_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// Checks the solutions of `fk(q)`: each within the limits and on the target; one of them is
/// `q` itself (within 1e-9 rad per joint, so not a mere 2π copy); each branch appears once.
/// Returns the number of branches.
fn round_trip(model: &Model, ik: &AnalyticIk, q: &[f64], tol_q: f64) -> usize {
    let target = fk(model, q);
    let mut data = model.new_data();
    let solutions = ik.solutions(&target);
    assert!(!solutions.is_empty(), "no solution for q = {q:?}");
    for s in &solutions {
        assert!(model.within_limits(s, 1e-12), "{s:?} outside the limits");
        let (dp, dr) = forward_kinematics(model, &mut data, s).distance(&target);
        assert!(
            dp < 1e-9 && dr < 1e-9,
            "q = {q:?}: {s:?} misses by {dp:e} m, {dr:e} rad"
        );
    }
    let found = solutions
        .iter()
        .any(|s| s.iter().zip(q).all(|(a, b)| (a - b).abs() < tol_q));
    assert!(found, "q = {q:?} is not among {solutions:?}");
    let branches = ik.branches(&target);
    let list: Vec<_> = branches.iter().collect();
    for (i, a) in list.iter().enumerate() {
        for b in &list[..i] {
            let gap = a.iter().zip(b.iter()).map(|(x, y)| angle_gap(*x, *y));
            assert!(
                gap.fold(0.0, f64::max) > 1e-7,
                "a branch twice for q = {q:?}: {a:?}"
            );
        }
    }
    branches.len()
}

/// `count` seeded configurations within the limits (rotations within ±π) round-trip; returns
/// how many targets had each number of branches.
fn random_round_trips(model: &Model, ik: &AnalyticIk, seed: u64, count: usize) -> [u32; 9] {
    let mut rng = Rng(seed);
    let mut histogram = [0u32; 9];
    for _ in 0..count {
        let q = rng.config(model);
        let n = round_trip(model, ik, &q, 1e-9);
        assert!(n <= 8, "{n} branches for a regular target");
        histogram[n] += 1;
    }
    histogram
}

#[test]
fn ur5_every_solution_reaches_the_target_and_q_is_among_them() {
    let r = robot("ur5");
    let ik = AnalyticIk::new(&r.arm).unwrap();
    assert_eq!(ik.family(), Family::ParallelTriple);
    let histogram = random_round_trips(&r.arm, &ik, 11, 300);
    // A generic pose of the UR5 has 8 branches.
    assert!(histogram[8] > 150, "{histogram:?}");
    // With ±2π limits nearly every angle has two copies: 2⁶ solutions per branch.
    let q = [0.3, -1.2, 1.4, -0.9, -1.3, 0.6];
    let target = fk(&r.arm, &q);
    let (solutions, branches) = (ik.solutions(&target), ik.branches(&target));
    assert_eq!(solutions.len(), 64 * branches.len());
}

/// No solution escapes the enumeration: every configuration that Levenberg–Marquardt reaches from
/// random starts is one of the branches, up to 2π.
#[test]
fn every_solution_found_by_a_numeric_search_is_a_branch() {
    let r = robot("ur5");
    let ik = AnalyticIk::new(&r.arm).unwrap();
    let opts = LmOptions {
        tol_pos: 1e-11,
        tol_rot: 1e-11,
        max_iters: 200,
        check_collisions: false,
        ..LmOptions::default()
    };
    let mut data = r.arm.new_data();
    let mut rng = Rng(17);
    let mut converged = 0;
    for _ in 0..20 {
        let target = fk(&r.arm, &rng.config(&r.arm));
        let branches = ik.branches(&target);
        for _ in 0..40 {
            let out = levenberg_marquardt(&r.arm, &mut data, &rng.config(&r.arm), &target, &opts);
            if !out.converged {
                continue;
            }
            converged += 1;
            assert!(
                branches
                    .iter()
                    .any(|b| (0..6).all(|i| angle_gap(b[i], out.q[i]) < 1e-6)),
                "LM reached {:?}, which is no branch of {:?}",
                out.q,
                branches.iter().collect::<Vec<_>>()
            );
        }
    }
    assert!(converged > 200, "{converged}");
}

#[test]
fn mobile_ur5_arm_with_its_tcp_offset() {
    let r = robot("mobile-ur5");
    let ik = AnalyticIk::new(&r.arm).unwrap();
    assert_eq!(ik.family(), Family::ParallelTriple);
    random_round_trips(&r.arm, &ik, 12, 200);
    // The whole-body chain (base x, y, yaw, then the arm) has no closed form.
    let body = &r.mobile.as_ref().unwrap().model;
    assert_eq!(
        AnalyticIk::new(body).unwrap_err(),
        NotAnalytic::Dof { dof: 9 }
    );
}

#[test]
fn a_ur5_urdf_with_non_dh_link_frames_is_detected_and_solved() {
    let dh = robot("ur5").arm;
    let rotated = rotated_ur5();
    // The file is the UR5: the same flange pose at corresponding configurations.
    let mut rng = Rng(13);
    let to_dh = |q: &[f64]| -> Vec<f64> {
        (0..6)
            .map(|i| ROTATED_SHIFT[i] + ROTATED_SIGN[i] * q[i])
            .collect()
    };
    for _ in 0..50 {
        let q = rng.config(&rotated);
        let (dp, dr) = fk(&rotated, &q).distance(&fk(&dh, &to_dh(&q)));
        assert!(dp < 1e-12 && dr < 1e-12, "{q:?}: {dp:e} m, {dr:e} rad");
    }
    let ik = AnalyticIk::new(&rotated).unwrap();
    assert_eq!(ik.family(), Family::ParallelTriple);
    random_round_trips(&rotated, &ik, 14, 300);
    // Its branches are the DH model's, joint for joint.
    let ik_dh = AnalyticIk::new(&dh).unwrap();
    for _ in 0..50 {
        let q = rng.config(&rotated);
        let target = fk(&rotated, &q);
        let (a, b) = (ik.branches(&target), ik_dh.branches(&target));
        assert_eq!(a.len(), b.len(), "{q:?}");
        for branch in a.iter() {
            let mapped = to_dh(branch);
            assert!(
                b.iter()
                    .any(|d| (0..6).all(|i| angle_gap(d[i], mapped[i]) < 1e-9)),
                "{branch:?} has no DH counterpart"
            );
        }
    }
}

#[test]
fn a_spherical_wrist_arm_is_detected_and_solved_within_narrow_limits() {
    let model = load(&data_dir().join("spherical-wrist.urdf"), "base", "tool");
    let ik = AnalyticIk::new(&model).unwrap();
    assert_eq!(ik.family(), Family::SphericalWrist);
    let histogram = random_round_trips(&model, &ik, 15, 300);
    assert!(histogram[8] > 0, "{histogram:?}");
    // Limits narrower than a turn: at most one copy per angle, and some branches drop out.
    let mut rng = Rng(16);
    let mut dropped = 0;
    for _ in 0..100 {
        let target = fk(&model, &rng.config(&model));
        let (solutions, branches) = (ik.solutions(&target), ik.branches(&target));
        assert!(solutions.len() <= branches.len());
        dropped += branches.len() - solutions.len();
    }
    assert!(dropped > 0);
}

#[test]
fn at_a_wrist_singularity_the_free_angle_is_sampled() {
    let r = robot("ur5");
    let ik = AnalyticIk::new(&r.arm).unwrap();
    let mut data = r.arm.new_data();
    // q5 = 0 turns axis 6 parallel to axes 2-4: q6 and q2 + q3 + q4 trade off.
    let q = [0.4, -1.0, 1.2, -0.7, 0.0, 0.9];
    let target = fk(&r.arm, &q);
    let branches = ik.branches(&target);
    assert!(branches.len() >= FREE_SAMPLES, "{}", branches.len());
    for b in branches.iter() {
        let (dp, dr) = forward_kinematics(&r.arm, &mut data, b).distance(&target);
        assert!(dp < 1e-9 && dr < 1e-9, "{b:?}: {dp:e} m, {dr:e} rad");
    }
    // The samples spread over q6.
    let spread = branches
        .iter()
        .map(|b| b[5])
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    assert!(spread.1 - spread.0 > 3.0, "{spread:?}");
    // Close to the singularity the branch of q is still found.
    for q5 in [1e-5, 1e-4, -1e-3] {
        let q = [0.4, -1.0, 1.2, -0.7, q5, 0.9];
        round_trip(&r.arm, &ik, &q, 1e-6);
    }
}

#[test]
fn a_stretched_elbow_is_one_root() {
    let r = robot("ur5");
    let ik = AnalyticIk::new(&r.arm).unwrap();
    for q in [
        [0.2, -0.8, 0.0, -1.1, 1.3, -0.4],
        [-2.0, -2.2, 0.0, 0.5, -0.8, 2.9],
    ] {
        let n = round_trip(&r.arm, &ik, &q, 1e-6);
        // The elbow's two roots of q's shoulder and wrist coincide: one branch fewer.
        assert!(n <= 7, "{n}");
        let target = fk(&r.arm, &q);
        let stretched = ik
            .branches(&target)
            .iter()
            .filter(|b| angle_gap(b[0], q[0]) < 1e-6 && angle_gap(b[4], q[4]) < 1e-6)
            .count();
        assert_eq!(stretched, 1);
    }
    // Beyond the stretched arm: no solution.
    let far = Pose::from_xyz_rpy([1.2, 0.0, 0.3], [0.0, 0.0, 0.0]);
    assert!(ik.branches(&far).is_empty());
    assert!(ik.solutions(&far).is_empty());
}

#[test]
fn models_outside_both_families_are_refused_with_the_reason() {
    let panda = robot("panda");
    assert_eq!(
        AnalyticIk::new(&panda.arm).unwrap_err(),
        NotAnalytic::Dof { dof: 7 }
    );
    let joint = |name: &str, parent: &str, child: &str, kind: &str, xyz: &str, axis: &str| {
        format!(
            r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
               <origin xyz="{xyz}"/><axis xyz="{axis}"/>
               <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>"#
        )
    };
    let chain = |kinds: [&str; 6], axes: [&str; 6]| {
        let mut urdf = String::from(r#"<robot name="r"><link name="l0"/>"#);
        for i in 0..6 {
            urdf += &format!(r#"<link name="l{}"/>"#, i + 1);
            urdf += &joint(
                &format!("j{}", i + 1),
                &format!("l{i}"),
                &format!("l{}", i + 1),
                kinds[i],
                "0.1 0.05 0.2",
                axes[i],
            );
        }
        urdf + "</robot>"
    };
    let revolute = ["revolute"; 6];
    let skew = ["0 0 1", "0 1 0", "1 0 1", "0 1 1", "1 1 0", "1 0 0"];
    let model = Model::from_urdf_str(&chain(revolute, skew), &ChainSpec::new("l0", "l6")).unwrap();
    assert_eq!(AnalyticIk::new(&model).unwrap_err(), NotAnalytic::Geometry);
    let mut kinds = revolute;
    kinds[2] = "prismatic";
    let model = Model::from_urdf_str(&chain(kinds, skew), &ChainSpec::new("l0", "l6")).unwrap();
    assert_eq!(
        AnalyticIk::new(&model).unwrap_err(),
        NotAnalytic::Prismatic { joint: "j3".into() }
    );
    // The UR5 cut after wrist 2.
    let urdf = std::fs::read_to_string(robots_dir().join("ur5/ur5.urdf")).unwrap();
    let five = Model::from_urdf_str(&urdf, &ChainSpec::new("base_link", "wrist_2_link")).unwrap();
    assert_eq!(
        AnalyticIk::new(&five).unwrap_err(),
        NotAnalytic::Dof { dof: 5 }
    );
}
