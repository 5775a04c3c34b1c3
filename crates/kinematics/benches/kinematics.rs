//! FK, Jacobian, one RMRC step, full RMRC solves and the collision check of
//! one configuration for the UR5 (capsules), the Panda and the vendor UR5
//! (`robots/ur5-ros`, convex hulls of its meshes), with the `k` crate's FK
//! and Jacobian on the same URDF as a peer. At the end it prints the CPU and
//! the ratios of the vendor UR5's figures to the capsule UR5's, measured in
//! the same run.
//!
//! `cargo bench -p graspmap-kinematics --bench kinematics`; point at other
//! robot directories with `GRASPMAP_BENCH_ROBOTS=dir1,dir2`.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use graspmap_kinematics::sample::{SplitMix64, random_configuration};
use graspmap_kinematics::{
    Contact, Data, RmrcOptions, check_collisions, forward_kinematics, jacobian, rmrc,
};
use graspmap_robot::Robot;

fn robot_dirs() -> Vec<PathBuf> {
    match std::env::var("GRASPMAP_BENCH_ROBOTS") {
        Ok(list) => list.split(',').map(PathBuf::from).collect(),
        Err(_) => ["ur5", "panda", "ur5-ros"]
            .iter()
            .map(|n| {
                PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                    .join("../../robots")
                    .join(n)
            })
            .collect(),
    }
}

// The machine figures every bench prints, from one file.
#[path = "../../table-gen/benches/support/machine.rs"]
#[allow(dead_code)] // not every figure is printed here
mod machine;

use machine::cpu_model as cpu;

/// The mean time (ns) of `f` over `n` calls, best of 5 rounds.
fn time_ns(n: usize, mut f: impl FnMut(usize)) -> f64 {
    (0..5)
        .map(|_| {
            let start = std::time::Instant::now();
            for i in 0..n {
                f(i);
            }
            start.elapsed().as_secs_f64() * 1e9 / n as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// Figures of one robot for the summary: (name, check of a random
/// configuration, check of a free configuration, median solve) in ns.
type Summary = (String, f64, f64, f64);

fn bench(c: &mut Criterion) {
    println!("CPU: {}", cpu());
    let mut summary: Vec<Summary> = Vec::new();
    for dir in robot_dirs() {
        let robot = Robot::from_dir(&dir).expect("robot directory");
        let name = robot.config.name.clone();
        let model = &robot.arm;
        let mut data = model.new_data();
        let mut rng = SplitMix64::new(42);
        let qs: Vec<Vec<f64>> = (0..256)
            .map(|_| random_configuration(model, &mut rng, 1.0))
            .collect();

        // The collision check of one configuration (floor, then self), the
        // body frames computed ahead: over the seeded configurations, and
        // over the collision-free ones (every pair checked).
        let frames: Vec<Data> = qs
            .iter()
            .map(|q| {
                forward_kinematics(model, &mut data, q);
                data.clone()
            })
            .collect();
        let free: Vec<Data> = frames
            .iter()
            .filter(|d| check_collisions(model, d) == Contact::Free)
            .cloned()
            .collect();
        assert!(!free.is_empty());
        let mut i = 0;
        c.bench_function(&format!("collision/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) & 255;
                black_box(check_collisions(model, black_box(&frames[i])))
            })
        });
        c.bench_function(&format!("collision_free/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) % free.len();
                black_box(check_collisions(model, black_box(&free[i])))
            })
        });
        let check_ns = time_ns(20_000, |k| {
            black_box(check_collisions(model, black_box(&frames[k & 255])));
        });
        let free_ns = time_ns(20_000, |k| {
            black_box(check_collisions(model, black_box(&free[k % free.len()])));
        });

        c.bench_function(&format!("fk/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) & 255;
                black_box(
                    forward_kinematics(model, &mut data, black_box(&qs[i]))
                        .pos
                        .x,
                )
            })
        });
        c.bench_function(&format!("fk+jacobian/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) & 255;
                black_box(jacobian(model, &mut data, black_box(&qs[i]))[(0, 0)])
            })
        });

        // Reachable targets: TCP poses of collision-free configurations that
        // RMRC from home reaches (the solve being timed is the successful one).
        let opts = RmrcOptions::default();
        let home = robot.home().to_vec();
        let mut targets = Vec::new();
        for q in &qs {
            let t = *forward_kinematics(model, &mut data, q);
            if check_collisions(model, &data) == Contact::Free
                && rmrc(model, &mut data, &home, &t, &opts).converged
            {
                targets.push(t);
            }
        }
        assert!(!targets.is_empty());
        let one_step = RmrcOptions {
            max_steps: 1,
            recovery: false,
            ..opts.clone()
        };
        c.bench_function(&format!("rmrc_one_step/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) % targets.len();
                black_box(rmrc(model, &mut data, &home, black_box(&targets[i]), &one_step).steps)
            })
        });
        c.bench_function(&format!("rmrc_solve/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) % targets.len();
                black_box(rmrc(model, &mut data, &home, black_box(&targets[i]), &opts).steps)
            })
        });
        // Criterion's figure is the mean over the targets it cycles through; the solve time of
        // the median target is a separate figure: 2,000 more seeded configurations, the
        // collision-free ones that RMRC from home reaches as targets, each solved 50 times.
        let mut more = SplitMix64::new(7);
        let mut timed = Vec::new();
        for _ in 0..2000 {
            let q = random_configuration(model, &mut more, 1.0);
            let t = *forward_kinematics(model, &mut data, &q);
            if check_collisions(model, &data) == Contact::Free
                && rmrc(model, &mut data, &home, &t, &opts).converged
            {
                timed.push(t);
            }
        }
        let mut per_target: Vec<(f64, u32, bool)> = timed
            .iter()
            .map(|t| {
                let out = rmrc(model, &mut data, &home, t, &opts);
                let start = std::time::Instant::now();
                for _ in 0..50 {
                    black_box(rmrc(model, &mut data, &home, black_box(t), &opts).steps);
                }
                let us = start.elapsed().as_secs_f64() * 1e6 / 50.0;
                (us, out.steps, out.recovered)
            })
            .collect();
        per_target.sort_by(|a, b| a.0.total_cmp(&b.0));
        let at = |q: f64| per_target[((per_target.len() - 1) as f64 * q).round() as usize];
        let mut steps: Vec<u32> = per_target.iter().map(|t| t.1).collect();
        steps.sort_unstable();
        summary.push((name.clone(), check_ns, free_ns, at(0.5).0 * 1e3));
        println!(
            "rmrc_solve/{name}: {} targets; solve time per target median {:.2} µs, p90 {:.2} µs, max {:.2} µs; iterations median {}; {} used the recovery",
            per_target.len(),
            at(0.5).0,
            at(0.9).0,
            at(1.0).0,
            steps[steps.len() / 2],
            per_target.iter().filter(|t| t.2).count()
        );

        // The peer: the k crate on the same URDF and joint values.
        let urdf = dir.join(&robot.config.urdf);
        let chain = k::Chain::<f64>::from_urdf_file(&urdf).expect("k loads the URDF");
        let tip_joint = chain
            .iter()
            .find(|n| {
                n.link()
                    .as_ref()
                    .is_some_and(|l| l.name == robot.config.tip_link)
            })
            .expect("k finds the tip")
            .clone();
        let serial = k::SerialChain::from_end(&tip_joint);
        // Check the peer computes the same pose before timing it.
        serial.set_joint_positions_unchecked(&qs[0]);
        serial.update_transforms();
        let ours = *forward_kinematics(model, &mut data, &qs[0]);
        let theirs = serial.end_transform().translation.vector;
        assert!(
            ((ours.pos.x - theirs.x).powi(2)
                + (ours.pos.y - theirs.y).powi(2)
                + (ours.pos.z - theirs.z).powi(2))
            .sqrt()
                < 1e-9,
            "k disagrees on FK"
        );
        c.bench_function(&format!("k_fk/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) & 255;
                serial.set_joint_positions_unchecked(black_box(&qs[i]));
                black_box(serial.update_transforms().len())
            })
        });
        c.bench_function(&format!("k_fk+jacobian/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) & 255;
                serial.set_joint_positions_unchecked(black_box(&qs[i]));
                serial.update_transforms();
                black_box(k::jacobian(&serial)[(0, 0)])
            })
        });
    }
    println!("CPU: {}", cpu());
    println!(
        "| robot | collision check, random q | collision check, free q | RMRC solve, median target |"
    );
    println!("|---|---|---|---|");
    for (name, check, free, solve) in &summary {
        println!(
            "| {name} | {check:.0} ns | {free:.0} ns | {:.2} µs |",
            solve / 1e3
        );
    }
    let find = |n: &str| summary.iter().find(|s| s.0 == n);
    if let (Some(caps), Some(mesh)) = (find("ur5"), find("ur5-ros")) {
        println!(
            "ur5-ros / ur5: collision check {:.2}x (random q), {:.2}x (free q); RMRC solve {:.2}x",
            mesh.1 / caps.1,
            mesh.2 / caps.2,
            mesh.3 / caps.3
        );
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(40).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
