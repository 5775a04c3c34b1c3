//! Jacobian and manipulability against finite differences and known singularities.

use graspmap_kinematics::spatial::log_so3;
use graspmap_kinematics::{
    Frame, Model, forward_kinematics, jacobian_in, manipulability, manipulability_gradient,
};
use proptest::prelude::*;

use crate::common::*;

/// Central-difference Jacobian of the TCP in `frame`.
fn fd_jacobian(model: &Model, q: &[f64], frame: Frame) -> Vec<[f64; 6]> {
    let h = 1e-6;
    let mut data = model.new_data();
    let x0 = *forward_kinematics(model, &mut data, q);
    (0..model.dof())
        .map(|k| {
            let mut qp = q.to_vec();
            let mut qm = q.to_vec();
            qp[k] += h;
            qm[k] -= h;
            let p = *forward_kinematics(model, &mut data, &qp);
            let m = *forward_kinematics(model, &mut data, &qm);
            let v = (p.pos - m.pos) / (2.0 * h);
            let w = log_so3(&(p.rot * m.rot.transpose())) / (2.0 * h);
            let (v, w) = match frame {
                Frame::BaseAligned => (v, w),
                Frame::Base => (v + x0.pos.cross(&w), w),
                Frame::Tcp => (x0.rot.transpose() * v, x0.rot.transpose() * w),
            };
            [v.x, v.y, v.z, w.x, w.y, w.z]
        })
        .collect()
}

fn models() -> Vec<(&'static str, Model)> {
    vec![
        ("ur5", robot("ur5").arm),
        ("panda", robot("panda").arm),
        (
            "mobile-ur5 (9 dof)",
            robot("mobile-ur5").mobile.unwrap().model,
        ),
        ("ur5 to wrist 2 (5 dof)", ur5_five_dof()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(7), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn jacobian_matches_finite_differences(seed in any::<u64>(), frame in prop_oneof![Just(Frame::BaseAligned), Just(Frame::Base), Just(Frame::Tcp)]) {
        for (name, model) in models() {
            let q = Rng(seed).config(&model);
            let mut data = model.new_data();
            let j = jacobian_in(&model, &mut data, &q, frame);
            let fd = fd_jacobian(&model, &q, frame);
            for (k, col) in fd.iter().enumerate() {
                for r in 0..6 {
                    let err = (j[(r, k)] - col[r]).abs();
                    prop_assert!(err < 1e-6 * (1.0 + col[r].abs()), "{name} {frame:?} q={q:?} J[{r},{k}] = {} vs {}", j[(r, k)], col[r]);
                }
            }
        }
    }

    #[test]
    fn manipulability_gradient_matches_finite_differences(seed in any::<u64>()) {
        for (name, model) in models() {
            let q = Rng(seed).config(&model);
            let mut data = model.new_data();
            let mut grad = vec![0.0; model.dof()];
            let w = manipulability_gradient(&model, &mut data, &q, &mut grad);
            prop_assert!(w >= 0.0);
            prop_assert!((w - manipulability(&model, &mut data, &q)).abs() < 1e-14);
            let h = 1e-6;
            for k in 0..model.dof() {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[k] += h;
                qm[k] -= h;
                let fd = (manipulability(&model, &mut data, &qp) - manipulability(&model, &mut data, &qm)) / (2.0 * h);
                prop_assert!((grad[k] - fd).abs() < 1e-6 * (1.0 + fd.abs()), "{name} q={q:?} dw/dq{k} = {} vs {fd}", grad[k]);
            }
        }
    }
}

#[test]
fn ur5_manipulability_vanishes_at_wrist_and_elbow_singularities() {
    let model = robot("ur5").arm;
    let mut data = model.new_data();
    let mut rng = Rng(11);
    for _ in 0..200 {
        let mut q = rng.config(&model);
        // Away from both singularities w is positive.
        q[2] = rng.uniform(0.3, 2.8)
            * if rng.uniform(0.0, 1.0) < 0.5 {
                -1.0
            } else {
                1.0
            };
        q[4] = rng.uniform(0.3, 2.8)
            * if rng.uniform(0.0, 1.0) < 0.5 {
                -1.0
            } else {
                1.0
            };
        let w = manipulability(&model, &mut data, &q);
        assert!(w > 1e-5, "w = {w} at {q:?}");
        // Wrist singularity: q5 = 0 aligns the axes of joints 4 and 6.
        let mut qs = q.clone();
        qs[4] = 0.0;
        assert!(
            manipulability(&model, &mut data, &qs) < 1e-7,
            "round-off only"
        );
        // Elbow singularity: q3 = 0 stretches the arm.
        let mut qe = q.clone();
        qe[2] = 0.0;
        assert!(
            manipulability(&model, &mut data, &qe) < 1e-7,
            "round-off only"
        );
    }
}

#[test]
fn manipulability_equals_product_of_singular_values() {
    for (name, model) in models() {
        let mut data = model.new_data();
        let q = Rng(5).config(&model);
        let j = jacobian_in(&model, &mut data, &q, Frame::BaseAligned);
        let n = model.dof();
        let jd = nalgebra::DMatrix::from_fn(6, n, |r, c| j[(r, c)]);
        let prod: f64 = jd.singular_values().iter().take(n.min(6)).product();
        let w = manipulability(&model, &mut data, &q);
        assert!(
            (w - prod).abs() < 1e-10 * (1.0 + prod),
            "{name}: {w} vs {prod}"
        );
    }
}
