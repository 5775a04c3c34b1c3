//! The hulls of a mesh robot against its meshes: what each collision mesh
//! became, and, on seeded random configurations within the limits, how
//! many configurations the hulls call a contact that the exact
//! triangle-level check (`check_self_exact`, `check_floor_exact`) finds free:
//! the price of bounding each mesh by its convex hull. The reverse (a mesh
//! contact the hulls miss) must never happen and stops the run.
//!
//! `cargo run --release -p graspmap-kinematics --example hulls -- [robot dir] [samples] [seed]`
//! (default `robots/ur5-ros`, 20,000 samples, seed 1).

use std::path::PathBuf;
use std::time::Instant;

use graspmap_kinematics::exact::meshes_within;
use graspmap_kinematics::sample::{SplitMix64, random_configuration};
use graspmap_kinematics::{
    Contact, check_floor, check_floor_exact, check_self, check_self_exact, forward_kinematics,
    shape_distance,
};
use graspmap_robot::Robot;

// The machine figures every bench prints, from one file.
#[path = "../../table-gen/benches/support/machine.rs"]
#[allow(dead_code)] // not every figure is printed here
mod machine;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = args
        .first()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/ur5-ros"));
    let samples: usize = args.get(1).map_or(20_000, |s| s.parse().expect("samples"));
    let seed: u64 = args.get(2).map_or(1, |s| s.parse().expect("seed"));
    println!("CPU: {}", machine::cpu_model());
    let start = Instant::now();
    let robot = Robot::from_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    println!(
        "{}: loaded in {:.1} ms",
        dir.display(),
        start.elapsed().as_secs_f64() * 1e3
    );
    let model = &robot.arm;
    for w in model.warnings() {
        println!("warning: {w}");
    }
    println!("| link | mesh | triangles | mesh vertices | hull vertices |");
    println!("|---|---|---|---|---|");
    for m in model.collision_meshes() {
        println!(
            "| {} | {} | {} | {} | {:?} |",
            m.link,
            m.uri,
            m.mesh.triangles.len(),
            m.mesh.vertices.len(),
            m.hull_vertices
        );
    }
    println!(
        "{} shapes, {} self pairs checked, {} shapes floor-checked",
        model.shapes().len(),
        model.self_collision_pairs().len(),
        model.floor_checked_shapes().len()
    );

    let mut data = model.new_data();
    forward_kinematics(model, &mut data, robot.home());
    println!(
        "home: hulls {:?} / {:?}, meshes {:?} / {:?} (self / floor)",
        check_self(model, &data),
        check_floor(model, &data),
        check_self_exact(model, &data),
        check_floor_exact(model, &data)
    );
    // Per mesh pair: configurations where the hulls touch, and where the
    // meshes do.
    let meshes = model.collision_meshes();
    let mesh_of = |shape: usize| meshes.iter().position(|m| m.shapes.contains(&shape));
    let mut pairs: Vec<(usize, usize)> = model
        .self_collision_pairs()
        .iter()
        .filter_map(|&(i, k)| Some((mesh_of(i as usize)?, mesh_of(k as usize)?)))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    let mut per_pair = vec![(0usize, 0usize); pairs.len()];
    let mut rng = SplitMix64::new(seed);
    let (mut hull_self, mut mesh_self, mut hull_floor, mut mesh_floor) = (0, 0, 0, 0);
    for _ in 0..samples {
        let q = random_configuration(model, &mut rng, 1.0);
        forward_kinematics(model, &mut data, &q);
        let hs = check_self(model, &data) != Contact::Free;
        let ms = check_self_exact(model, &data) != Contact::Free;
        let hf = check_floor(model, &data) != Contact::Free;
        let mf = check_floor_exact(model, &data) != Contact::Free;
        assert!(hs || !ms, "mesh self-contact the hulls miss at q = {q:?}");
        assert!(hf || !mf, "mesh floor contact the hulls miss at q = {q:?}");
        for (n, &(x, y)) in pairs.iter().enumerate() {
            let (a, b) = (&meshes[x], &meshes[y]);
            let (pa, pb) = (data.body(a.body), data.body(b.body));
            let hull = a.shapes.iter().any(|&i| {
                b.shapes.iter().any(|&k| {
                    shape_distance(&model.shapes()[i], pa, &model.shapes()[k], pb)
                        <= model.margin() + 1e-9
                })
            });
            let mesh = meshes_within(a, pa, b, pb, model.margin());
            assert!(
                hull || !mesh,
                "{} - {}: mesh contact without hull contact",
                a.link,
                b.link
            );
            per_pair[n].0 += hull as usize;
            per_pair[n].1 += mesh as usize;
        }
        hull_self += hs as usize;
        mesh_self += ms as usize;
        hull_floor += hf as usize;
        mesh_floor += mf as usize;
    }
    println!("| pair | hull contacts | mesh contacts |");
    println!("|---|---|---|");
    for (n, &(x, y)) in pairs.iter().enumerate() {
        println!(
            "| {} – {} | {} | {} |",
            meshes[x].link, meshes[y].link, per_pair[n].0, per_pair[n].1
        );
    }
    let share = |h: usize, m: usize| {
        if h == 0 {
            0.0
        } else {
            100.0 * (h - m) as f64 / h as f64
        }
    };
    println!(
        "{samples} configurations (seed {seed}): self-collision hulls {hull_self}, meshes {mesh_self} \
         ({:.1}% of hull contacts are mesh-free); floor hulls {hull_floor}, meshes {mesh_floor} \
         ({:.1}% mesh-free); no mesh contact without a hull contact",
        share(hull_self, mesh_self),
        share(hull_floor, mesh_floor)
    );
}
