//! This crate's convex hulls and GJK against parry3d-f64's, on the hulls of
//! the vendor UR5's collision meshes (`robots/ur5-ros`): building each hull,
//! and, for the checked pairs at seeded random configurations, the contact
//! test (ours: `shapes_within`; parry: `intersection_test`) and the
//! distance (ours: `shape_distance`; parry: `distance`). The answers are
//! compared before anything is timed.
//!
//! `cargo bench -p graspmap-kinematics --features parry-peer --bench convex`

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use graspmap_kinematics::collision::shapes_within;
use graspmap_kinematics::sample::{SplitMix64, random_configuration};
use graspmap_kinematics::{ConvexHull, Pose, forward_kinematics, shape_distance};
use graspmap_robot::Robot;
use parry3d_f64::na::{Isometry3, Point3};
use parry3d_f64::query;
use parry3d_f64::shape::ConvexPolyhedron;

// The machine figures every bench prints, from one file.
#[path = "../../table-gen/benches/support/machine.rs"]
#[allow(dead_code)] // not every figure is printed here
mod machine;

use machine::cpu_model as cpu;

fn bench(c: &mut Criterion) {
    println!("CPU: {}", cpu());
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/ur5-ros");
    let robot = Robot::from_dir(&dir).expect("robots/ur5-ros");
    let model = &robot.arm;
    let meshes: Vec<Vec<Point3<f64>>> = model
        .collision_meshes()
        .iter()
        .map(|m| m.mesh.vertices.iter().map(|v| Point3::from(*v)).collect())
        .collect();
    let clouds: Vec<Vec<nalgebra::Vector3<f64>>> = model
        .collision_meshes()
        .iter()
        .map(|m| m.mesh.vertices.clone())
        .collect();
    let polys: Vec<ConvexPolyhedron> = meshes
        .iter()
        .map(|p| ConvexPolyhedron::from_convex_hull(p).expect("parry builds the hull"))
        .collect();
    for (k, m) in model.collision_meshes().iter().enumerate() {
        println!(
            "{}: {} mesh vertices, hull vertices ours {}, parry {}",
            m.link,
            m.mesh.vertices.len(),
            m.hull_vertices[0],
            polys[k].points().len()
        );
    }
    let mut i = 0;
    c.bench_function("hull_build/ours", |b| {
        b.iter(|| {
            i = (i + 1) % clouds.len();
            black_box(ConvexHull::new(black_box(&clouds[i])).vertices().len())
        })
    });
    c.bench_function("hull_build/parry", |b| {
        b.iter(|| {
            i = (i + 1) % meshes.len();
            black_box(
                ConvexPolyhedron::from_convex_hull(black_box(&meshes[i])).map(|p| p.points().len()),
            )
        })
    });

    // The checked pairs at seeded configurations: (shape a, pose a, shape b, pose b).
    let mut rng = SplitMix64::new(3);
    let mut data = model.new_data();
    let mut cases: Vec<(usize, Pose, usize, Pose)> = Vec::new();
    for _ in 0..64 {
        let q = random_configuration(model, &mut rng, 1.0);
        forward_kinematics(model, &mut data, &q);
        for &(a, b) in model.self_collision_pairs() {
            let (sa, sb) = (&model.shapes()[a as usize], &model.shapes()[b as usize]);
            cases.push((
                a as usize,
                *data.body(sa.body),
                b as usize,
                *data.body(sb.body),
            ));
        }
    }
    // Shape index -> mesh index (one hull per mesh here).
    let mesh_of = |s: usize| {
        model
            .collision_meshes()
            .iter()
            .position(|m| m.shapes.contains(&s))
            .expect("every shape is a mesh hull")
    };
    let iso = |p: &Pose| -> Isometry3<f64> { p.to_isometry() };
    let (mut agree, mut close) = (0, 0);
    for (a, pa, b, pb) in &cases {
        let (sa, sb) = (&model.shapes()[*a], &model.shapes()[*b]);
        let (ma, mb) = (mesh_of(*a), mesh_of(*b));
        let ours = shapes_within(sa, pa, sb, pb, 0.0);
        let theirs = query::intersection_test(&iso(pa), &polys[ma], &iso(pb), &polys[mb]).unwrap();
        let d_ours = shape_distance(sa, pa, sb, pb);
        let d_theirs = query::distance(&iso(pa), &polys[ma], &iso(pb), &polys[mb]).unwrap();
        assert!(
            (d_ours - d_theirs).abs() < 1e-6,
            "distance {d_ours} against parry's {d_theirs}"
        );
        if ours == theirs {
            agree += 1;
        } else {
            // Only within the touching slack.
            assert!(
                d_ours < 1e-6,
                "contact {ours} against parry's {theirs} at {d_ours} m"
            );
            close += 1;
        }
    }
    println!(
        "{} pair queries: contact agrees on {agree}, differs within 1 µm of touching on {close}; distances agree within 1e-6 m",
        cases.len()
    );
    let mut k = 0;
    c.bench_function("contact/ours", |bch| {
        bch.iter(|| {
            k = (k + 1) % cases.len();
            let (a, pa, b, pb) = &cases[k];
            black_box(shapes_within(
                &model.shapes()[*a],
                pa,
                &model.shapes()[*b],
                pb,
                0.0,
            ))
        })
    });
    let isos: Vec<(usize, Isometry3<f64>, usize, Isometry3<f64>)> = cases
        .iter()
        .map(|(a, pa, b, pb)| (mesh_of(*a), iso(pa), mesh_of(*b), iso(pb)))
        .collect();
    c.bench_function("contact/parry", |bch| {
        bch.iter(|| {
            k = (k + 1) % isos.len();
            let (a, pa, b, pb) = &isos[k];
            black_box(query::intersection_test(pa, &polys[*a], pb, &polys[*b]).unwrap())
        })
    });
    c.bench_function("distance/ours", |bch| {
        bch.iter(|| {
            k = (k + 1) % cases.len();
            let (a, pa, b, pb) = &cases[k];
            black_box(shape_distance(
                &model.shapes()[*a],
                pa,
                &model.shapes()[*b],
                pb,
            ))
        })
    });
    c.bench_function("distance/parry", |bch| {
        bch.iter(|| {
            k = (k + 1) % isos.len();
            let (a, pa, b, pb) = &isos[k];
            black_box(query::distance(pa, &polys[*a], pb, &polys[*b]).unwrap())
        })
    });
    println!("CPU: {}", cpu());
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
