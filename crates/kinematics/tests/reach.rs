//! The reach shell of `ReachBounds` against the UR5's closed form and against sampling.

use graspmap_kinematics::{ReachBounds, forward_kinematics};
use nalgebra::Vector3;

use crate::common::{Rng, robot};

#[test]
fn ur5_shell_matches_the_dh_closed_form() {
    let ur5 = robot("ur5");
    let b = ReachBounds::new(&ur5.arm).expect("a 6-dof chain has bounds");
    // The anchor is the shoulder (on axis 1 at height d1), the wrist point the intersection of the
    // wrist 2 and wrist 3 axes, d6 behind the flange.
    assert!(
        (b.anchor() - Vector3::new(0.0, 0.0, 0.089159)).norm() < 1e-9,
        "{}",
        b.anchor()
    );
    assert!((b.wrist_in_tcp() - Vector3::new(0.0, 0.0, -0.0823)).norm() < 1e-9);
    // In the plane of the upper arm the links a2, a3 and d5 add up (or fold); d4 is normal to it.
    let (a2, a3, d4, d5): (f64, f64, f64, f64) = (0.425, 0.39225, 0.10915, 0.09465);
    let max = ((a2 + a3 + d5) * (a2 + a3 + d5) + d4 * d4).sqrt();
    assert!((b.max() - max).abs() < 1e-6, "max {} vs {max}", b.max());
    assert!((b.min() - d4).abs() < 1e-6, "min {} vs {d4}", b.min());
    // The arm's plane is offset by d4 from the base axis; the height spans the stretched arm.
    assert!((b.axis() - Vector3::z()).norm() < 1e-12);
    let (r_lo, r_hi) = b.radial();
    assert!(
        (r_lo - d4).abs() < 1e-6 && (r_hi - max).abs() < 1e-6,
        "radial {:?}",
        b.radial()
    );
    let (h_lo, h_hi) = b.height();
    let reach = a2 + a3 + d5;
    assert!(
        (h_lo + reach).abs() < 1e-6 && (h_hi - reach).abs() < 1e-6,
        "height {:?}",
        b.height()
    );
    // The wrist 1-wrist 2 intersection circles the wrist 3 axis at d5 from the wrist centre; its
    // distance to the shoulder is that of a two-link arm (a2, a3) with the offset d4.
    let c = b.second_point().expect("a revolute last joint");
    let (center, normal, radius, lo, hi) = (c.center, c.normal, c.radius, c.min, c.max);
    assert!((center - b.wrist_in_tcp()).norm() < 1e-9 && (normal.z.abs() - 1.0).abs() < 1e-12);
    assert!((radius - d5).abs() < 1e-9, "radius {radius}");
    let near = ((a2 - a3) * (a2 - a3) + d4 * d4).sqrt();
    let far = ((a2 + a3) * (a2 + a3) + d4 * d4).sqrt();
    assert!(
        (lo - near).abs() < 1e-6 && (hi - far).abs() < 1e-6,
        "second point [{lo}, {hi}] vs [{near}, {far}]"
    );
}

#[test]
fn sampled_configurations_stay_inside_the_shell_and_reach_its_edges() {
    for name in ["ur5", "panda", "mobile-ur5"] {
        let r = robot(name);
        let b = ReachBounds::new(&r.arm).unwrap();
        let mut data = r.arm.new_data();
        let mut rng = Rng(17);
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for _ in 0..50_000 {
            let q = rng.config(&r.arm);
            let tcp = *forward_kinematics(&r.arm, &mut data, &q);
            let (d, r, h) = b.measures(&tcp);
            assert!(
                d >= b.min() - 1e-9 && d <= b.max() + 1e-9,
                "{name}: {d} outside [{}, {}] at {q:?}",
                b.min(),
                b.max()
            );
            let (rl, rh) = b.radial();
            let (hl, hh) = b.height();
            assert!(
                r >= rl - 1e-9 && r <= rh + 1e-9,
                "{name}: radial {r} at {q:?}"
            );
            assert!(
                h >= hl - 1e-9 && h <= hh + 1e-9,
                "{name}: height {h} at {q:?}"
            );
            assert!(b.admits(&tcp, 1e-4, 1e-3));
            lo = lo.min(d);
            hi = hi.max(d);
        }
        // Random sampling comes close to the extrema, not beyond them.
        assert!(
            hi > b.max() - 0.05 && lo < b.min() + 0.05,
            "{name}: sampled [{lo}, {hi}] vs [{}, {}]",
            b.min(),
            b.max()
        );
        println!(
            "{name}: shell [{:.4}, {:.4}] m, sampled [{lo:.4}, {hi:.4}]",
            b.min(),
            b.max()
        );
    }
}

#[test]
fn a_wrist_in_the_column_above_the_base_is_rejected() {
    let ur5 = robot("ur5");
    let b = ReachBounds::new(&ur5.arm).unwrap();
    // Hand pointing down with the wrist centre on the base axis, 0.4 m above the shoulder:
    // within the distance shell, but nearer the axis than d4.
    let mut t =
        graspmap_kinematics::Pose::from_xyz_rpy([0.0, 0.0, 0.4], [std::f64::consts::PI, 0.0, 0.0]);
    let (d, r, _) = b.measures(&t);
    assert!(d > b.min() && d < b.max() && r < 1e-9);
    assert!(!b.admits(&t, 1e-4, 1e-3));
    // Moved out to 0.2 m from the axis, it is admitted.
    t.pos.x = 0.2;
    assert!(b.admits(&t, 1e-4, 1e-3));
}

#[test]
fn a_wrist_whose_second_circle_misses_the_forearm_range_is_rejected() {
    let ur5 = robot("ur5");
    let b = ReachBounds::new(&ur5.arm).unwrap();
    let (radius, hi) = (
        b.second_point().unwrap().radius,
        b.second_point().unwrap().max,
    );
    // Wrist centre at 0.85 m from the shoulder (inside the wrist shell, 0.918 m), the hand's
    // z axis (the wrist 3 axis) pointing radially outwards: the circle of radius d5 about it
    // lies at sqrt(0.85² + d5²) ≈ 0.855 m from the shoulder, beyond the forearm's 0.824 m.
    let dir = nalgebra::Vector3::new(0.6, 0.0, 0.8);
    let w = b.anchor() + dir * 0.85;
    let rot = nalgebra::Rotation3::face_towards(&dir, &nalgebra::Vector3::y()).into_inner();
    let tcp = graspmap_kinematics::Pose::new(rot, w + dir * 0.0823);
    let (d, r, h) = b.measures(&tcp);
    assert!((d - 0.85).abs() < 1e-9 && r > b.radial().0 && h < b.height().1);
    assert!(
        (0.85f64 * 0.85 + radius * radius).sqrt() > hi + 0.02,
        "radius {radius}, hi {hi}"
    );
    assert!(!b.admits(&tcp, 1e-4, 1e-3));
    // Turned so that the wrist 3 axis is tangential, the circle comes back within reach.
    let side = nalgebra::Vector3::new(0.0, 1.0, 0.0);
    let rot = nalgebra::Rotation3::face_towards(&side, &dir).into_inner();
    let tcp = graspmap_kinematics::Pose::new(rot, w + side * 0.0823);
    assert!(b.admits(&tcp, 1e-4, 1e-3));
}

#[test]
fn a_target_moved_beyond_the_shell_is_rejected() {
    let ur5 = robot("ur5");
    let b = ReachBounds::new(&ur5.arm).unwrap();
    let mut data = ur5.arm.new_data();
    // A reachable pose, then the same pose moved outwards along the shoulder-to-wrist
    // direction (the wrist point moves with it) to 1 cm beyond the shell.
    let q = [0.3, -0.4, 0.0, 0.0, 1.2, 0.7];
    let tcp = *forward_kinematics(&ur5.arm, &mut data, &q);
    assert!(b.admits(&tcp, 1e-4, 1e-3));
    let d = b.distance(&tcp);
    let dir = (tcp.transform_point(&b.wrist_in_tcp()) - b.anchor()).normalize();
    let mut beyond = tcp;
    beyond.pos += dir * (b.max() - d + 0.01);
    assert!((b.distance(&beyond) - b.max() - 0.01).abs() < 1e-9);
    assert!(!b.admits(&beyond, 1e-4, 1e-3));
}
