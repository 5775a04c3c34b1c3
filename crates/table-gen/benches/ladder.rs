//! What the rungs of the solver ladder cost and what they find: each robot's `coarse` preset
//! solved with the default settings and with lighter ladders (fewer extra homes, fewer node
//! seeds, Levenberg–Marquardt stopped sooner on a stall, the paper's straight line alone), with
//! the UR5's default sweep as the baseline of every round.
//!
//! `cargo bench -p graspmap-table-gen --bench ladder`
//! `cargo bench -p graspmap-table-gen --bench ladder -- ROBOT...` (names under `robots/`)
//!
//! Besides `robots/panda`, `robots/pr2` and `robots/tiago`, the vendor Panda of example-robot-data
//! (`panda-erd`: its URDF with collision meshes and its SRDF, as `table-gen --urdf ... --srdf ...`
//! sweeps it without a home) when the wheel is unpacked where the Python tests put it
//! (`target/vendor/x/cmeel.prefix/share`, `tests/python/test_vendor_arms.py`).
//!
//! A bench script, not criterion. Every node is solved on one thread by [`graspmap_table_gen::Sweeper::solve_node`],
//! 3 rounds, every (robot, ladder) pair once per round in the same order. It prints per pair the
//! reachable rows and their share of the same robot's default ladder's, the solver steps per pose
//! (both independent of the machine), the median CPU time per pose and the median over the rounds
//! of its ratio to the UR5's default time per pose of the same round.

use graspmap_table_gen::{Overrides, SolverSettings, presets};

#[path = "support/machine.rs"]
#[allow(dead_code)] // the peak memory is not printed here
mod machine;
#[path = "support/solve.rs"]
mod solve;

use solve::median;

const ROUNDS: usize = 3;

/// A ladder: its name and the settings it changes from the robot's defaults.
struct Ladder {
    name: &'static str,
    apply: fn(&mut SolverSettings),
}

const LADDERS: [Ladder; 9] = [
    Ladder {
        name: "default",
        apply: |_| {},
    },
    Ladder {
        name: "--no-self-motion",
        apply: |s| s.self_motion = false,
    },
    Ladder {
        name: "--no-self-motion --no-wrist-map",
        apply: |s| {
            s.self_motion = false;
            s.wrist_map = false;
        },
    },
    Ladder {
        name: "--extra-homes 3",
        apply: |s| s.extra_homes = 3,
    },
    Ladder {
        name: "--lm-stall 4",
        apply: |s| s.lm_stall = 4,
    },
    Ladder {
        name: "--node-seeds 6",
        apply: |s| s.node_seeds = 6,
    },
    Ladder {
        name: "--extra-homes 3 --node-seeds 6 --lm-stall 4",
        apply: |s| {
            s.extra_homes = 3;
            s.node_seeds = 6;
            s.lm_stall = 4;
        },
    },
    Ladder {
        name: "--extra-homes 2 --node-seeds 4 --lm-stall 4",
        apply: |s| {
            s.extra_homes = 2;
            s.node_seeds = 4;
            s.lm_stall = 4;
        },
    },
    Ladder {
        name: "--paper-only",
        apply: |s| s.ladder = false,
    },
];

fn main() {
    let mut names: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    if names.is_empty() {
        names = ["panda", "pr2", "tiago"].map(String::from).to_vec();
        if solve::vendor_share().is_some() {
            names.insert(1, solve::PANDA_ERD.into());
        } else {
            println!(
                "ladder: {} left out: no example-robot-data unpacked",
                solve::PANDA_ERD
            );
        }
    }
    let load = |n: &str| {
        let robot = solve::load(n);
        let sampling =
            presets::resolve(&robot, "coarse", &Overrides::default()).expect("coarse preset");
        (robot, sampling)
    };
    let baseline = load("ur5");
    let robots: Vec<_> = names.iter().map(|n| load(n)).collect();
    println!("ladder: CPU {}", machine::cpu_model());
    // times[robot][ladder][round] (µs per pose); counts[robot][ladder] = (poses, reached, steps).
    let mut times = vec![vec![Vec::new(); LADDERS.len()]; robots.len()];
    let mut counts = vec![vec![(0, 0, 0); LADDERS.len()]; robots.len()];
    let mut base = Vec::new();
    for _ in 0..ROUNDS {
        let (robot, sampling) = &baseline;
        base.push(
            solve::solve(robot, sampling, &SolverSettings::for_model(&robot.arm)).us_per_pose,
        );
        for (k, (robot, sampling)) in robots.iter().enumerate() {
            for (l, ladder) in LADDERS.iter().enumerate() {
                let mut settings = SolverSettings::for_model(&robot.arm);
                (ladder.apply)(&mut settings);
                let r = solve::solve(robot, sampling, &settings);
                times[k][l].push(r.us_per_pose);
                counts[k][l] = (r.poses, r.reached, r.steps);
            }
        }
    }
    println!(
        "ladder: ur5 default: {:.1} µs/pose (rounds {:.1}–{:.1}), the baseline",
        median(base.clone()),
        base.iter().cloned().fold(f64::INFINITY, f64::min),
        base.iter().cloned().fold(0.0, f64::max),
    );
    for (k, name) in names.iter().enumerate() {
        let full = counts[k][0].1 as f64;
        for (l, ladder) in LADDERS.iter().enumerate() {
            let (poses, reached, steps) = counts[k][l];
            let ratio = median((0..ROUNDS).map(|i| times[k][l][i] / base[i]).collect());
            println!(
                "ladder: {name} {}: {reached} of {poses} reachable ({:.2} % of the default's), {:.1} steps/pose, {:.1} µs/pose; {ratio:.2}× the UR5's default per pose",
                ladder.name,
                100.0 * reached as f64 / full,
                steps as f64 / poses as f64,
                median(times[k][l].clone()),
            );
        }
    }
}
