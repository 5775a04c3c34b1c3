//! Straight-line RMRC from a robot's home to random reachable targets.
//!
//! `cargo run --release -p graspmap-kinematics --example reach -- robots/ur5 [COUNT] [SEED]`
//!
//! Draws collision-free configurations within the joint limits, takes their
//! TCP poses as targets (reachable by construction), solves each from the
//! home configuration with the default options, verifies every success by
//! forward kinematics, and prints the share reached, the stop reasons and
//! the time per solve.

use std::collections::BTreeMap;
use std::process::ExitCode;
use std::time::Instant;

use graspmap_kinematics::sample::{SplitMix64, random_configuration};
use graspmap_kinematics::{Contact, RmrcOptions, check_collisions, forward_kinematics, rmrc};
use graspmap_robot::Robot;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(dir) = args.next() else {
        eprintln!("usage: reach ROBOT_DIR [COUNT] [SEED]");
        return ExitCode::from(2);
    };
    let count: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let robot = match Robot::from_dir(&dir) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    for w in robot.arm.warnings() {
        eprintln!("warning: {w}");
    }
    let model = &robot.arm;
    let mut data = model.new_data();
    let mut rng = SplitMix64::new(seed);
    let mut targets = Vec::with_capacity(count);
    while targets.len() < count {
        let q = random_configuration(model, &mut rng, 1.0);
        let t = *forward_kinematics(model, &mut data, &q);
        if check_collisions(model, &data) == Contact::Free {
            targets.push(t);
        }
    }
    let opts = RmrcOptions::default();
    let mut stops = BTreeMap::new();
    let (mut reached, mut recovered) = (0usize, 0usize);
    let start = Instant::now();
    let outcomes: Vec<_> = targets
        .iter()
        .map(|t| rmrc(model, &mut data, robot.home(), t, &opts))
        .collect();
    let elapsed = start.elapsed();
    for (out, t) in outcomes.iter().zip(&targets) {
        *stops.entry(out.stop.as_str()).or_insert(0usize) += 1;
        if out.converged {
            let (dp, dr) = forward_kinematics(model, &mut data, &out.q).distance(t);
            assert!(dp <= opts.tol_pos && dr <= opts.tol_rot && model.within_limits(&out.q, 0.0));
            reached += 1;
            recovered += out.recovered as usize;
        }
    }
    println!(
        "{}: {} joints, {count} random reachable targets from home",
        robot.config.name,
        model.dof()
    );
    println!(
        "reached {reached} ({:.1}%), {recovered} of them after manipulability recovery; every success FK-verified",
        100.0 * reached as f64 / count as f64
    );
    println!("stops: {stops:?}");
    println!(
        "{:.2} µs per solve on one thread ({:.0} solves/s)",
        elapsed.as_secs_f64() * 1e6 / count as f64,
        count as f64 / elapsed.as_secs_f64()
    );
    ExitCode::SUCCESS
}
