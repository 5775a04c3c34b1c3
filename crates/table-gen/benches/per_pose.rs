//! The sweep's CPU per pose, robot against robot in the same run: the UR5 with capsules
//! (`robots/ur5`) beside 7-dof arms with capsules (`robots/panda`) and with the vendors'
//! collision meshes and SRDFs (`robots/pr2`, `robots/tiago`, and the vendor Panda of
//! example-robot-data, `panda-erd`, when the Python tests have unpacked its wheel), and the UR5
//! with its vendor's meshes (`robots/ur5-ros`), each on its own `coarse` preset.
//!
//! `cargo bench -p graspmap-table-gen --bench per_pose`
//!
//! A bench script, not criterion. Each robot's nodes are solved on one thread by
//! [`graspmap_table_gen::Sweeper::solve_node`] (the sweep without its Parquet output and its thread pool), 5 rounds,
//! the robots alternating within a round so that all see the same machine. It prints per robot
//! the median over the rounds of the CPU time per pose, the solver steps per pose (the rows'
//! `steps`, which do not depend on the machine) and the time per step, and the median over the
//! rounds of each robot's time per pose over the UR5's of the same round. The grids differ
//! between robots (their `coarse` presets), and so do the shares of poses that end before the
//! solver (out of reach) or after the whole ladder (a miss): the steps per pose say how much of a
//! ratio comes from that.

use graspmap_table_gen::{Overrides, SolverSettings, presets};

#[path = "support/machine.rs"]
#[allow(dead_code)] // the peak memory is not printed here
mod machine;
#[path = "support/solve.rs"]
#[allow(dead_code)] // the reachable rows are not printed here
mod solve;

use solve::median;

const ROBOTS: [&str; 5] = ["ur5", "panda", "ur5-ros", "pr2", "tiago"];
const ROUNDS: usize = 5;

fn main() {
    let mut names: Vec<&str> = ROBOTS.to_vec();
    if solve::vendor_share().is_some() {
        names.insert(2, solve::PANDA_ERD);
    } else {
        println!(
            "per_pose: {} left out: no example-robot-data unpacked",
            solve::PANDA_ERD
        );
    }
    let robots: Vec<graspmap_robot::Robot> = names.iter().map(|n| solve::load(n)).collect();
    let samplings: Vec<_> = robots
        .iter()
        .map(|r| presets::resolve(r, "coarse", &Overrides::default()).expect("coarse preset"))
        .collect();
    println!("per_pose: CPU {}", machine::cpu_model());
    // per_pose[robot][round] (µs), steps[robot] (the same every round).
    let mut per_pose = vec![Vec::new(); names.len()];
    let mut steps = vec![0u64; names.len()];
    let mut poses = vec![0u64; names.len()];
    for _ in 0..ROUNDS {
        for (k, (robot, sampling)) in robots.iter().zip(&samplings).enumerate() {
            let r = solve::solve(robot, sampling, &SolverSettings::for_model(&robot.arm));
            per_pose[k].push(r.us_per_pose);
            (poses[k], steps[k]) = (r.poses, r.steps);
        }
    }
    let ratios: Vec<f64> = (0..names.len())
        .map(|k| {
            median(
                (0..ROUNDS)
                    .map(|i| per_pose[k][i] / per_pose[0][i])
                    .collect(),
            )
        })
        .collect();
    for (k, name) in names.iter().enumerate() {
        let us = median(per_pose[k].clone());
        let per = steps[k] as f64 / poses[k] as f64;
        println!(
            "per_pose: {name} ({} dof, {} poses): {us:.1} µs/pose (rounds {:.1}–{:.1}), {per:.1} steps/pose, {:.3} µs/step; {:.2}× the UR5's per pose",
            robots[k].arm.dof(),
            poses[k],
            per_pose[k].iter().cloned().fold(f64::INFINITY, f64::min),
            per_pose[k].iter().cloned().fold(0.0, f64::max),
            us / per,
            ratios[k],
        );
    }
}
