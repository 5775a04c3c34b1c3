//! The true recall of a table of an arm with a closed-form inverse kinematics, by exhaustive
//! enumeration: every unreached row, every branch (each in a `2π` copy within the limits; the
//! copies share their body placements, so one is checked), with the floor and self-collision
//! checks of the kinematics crate. A row is reachable when a branch within the limits puts the
//! TCP within the table's tolerance of the target free of collisions.
//!
//! ```sh
//! cargo run --release -p graspmap-validator --example recall_truth -- TABLE_DIR ROBOT_DIR
//! ```
//!
//! Prints, per status, the rows and how many are reachable, the rows rejected by a bound that
//! are reachable (there should be none), and the true recall `R / (R + F)`: `R` rows the table
//! holds, `F` reachable rows among the unreached ones that no bound rejected. The figure the
//! validator's estimate (`table-validate TABLE --robot ROBOT`) is to be compared with.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, bail};
use graspmap_kinematics::{AnalyticIk, Contact, Pose, check_floor, check_self, forward_kinematics};
use graspmap_robot::Robot;
use graspmap_table::{GraspRow, Status, TableReader};
use rayon::prelude::*;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [table, robot] = args.as_slice() else {
        bail!("usage: recall_truth TABLE_DIR ROBOT_DIR");
    };
    let started = std::time::Instant::now();
    let robot = Robot::from_dir(PathBuf::from(robot)).context("robot directory")?;
    let model = &robot.arm;
    let ik = AnalyticIk::new(model).context("the arm needs a closed form")?;
    let reader = TableReader::open(std::path::Path::new(table)).context("table")?;
    let solver = &reader.meta().solver;
    let tol = |k: &str, d: f64| {
        solver
            .get(k)
            .and_then(serde_json::Value::as_f64)
            .unwrap_or(d)
    };
    let (tol_pos, tol_rot) = (tol("tol_pos", 1e-4), tol("tol_rot", 1e-3));
    let rows: Vec<GraspRow> = reader.grasps().collect::<Result<_, _>>()?;
    let reachable_rows = rows.iter().filter(|r| r.reachable()).count() as u64;
    let verdicts: Vec<(String, bool, bool)> = rows
        .par_iter()
        .filter(|r| !r.reachable())
        .map_init(
            || model.new_data(),
            |data, row| {
                let r = row.rotation;
                let target = Pose::from_quaternion([r.x, r.y, r.z, r.w], row.position);
                let reachable = ik.branches(&target).iter().any(|b| {
                    let Some(q) = ik.within_limits(b) else {
                        return false;
                    };
                    let (dp, dr) = forward_kinematics(model, data, &q).distance(&target);
                    dp <= tol_pos
                        && dr <= tol_rot
                        && check_floor(model, data) == Contact::Free
                        && check_self(model, data) == Contact::Free
                });
                let bound = row.status == Status::OutOfReach
                    || (matches!(row.status, Status::FloorCollision | Status::SelfCollision)
                        && row.steps == 0);
                let class = if bound {
                    format!("{} (bound)", row.status)
                } else {
                    row.status.to_string()
                };
                (class, bound, reachable)
            },
        )
        .collect();
    let mut by_class: BTreeMap<String, (u64, u64)> = BTreeMap::new();
    let (mut missed, mut bound_reachable) = (0u64, 0u64);
    for (class, bound, reachable) in &verdicts {
        let e = by_class.entry(class.clone()).or_default();
        e.0 += 1;
        e.1 += u64::from(*reachable);
        if *reachable {
            if *bound {
                bound_reachable += 1;
            } else {
                missed += 1;
            }
        }
    }
    println!(
        "table {table}: {} rows, {reachable_rows} reachable",
        rows.len()
    );
    println!("{:<28} {:>9} {:>10}", "status", "rows", "reachable");
    for (class, (n, k)) in &by_class {
        println!("{class:<28} {n:>9} {k:>10}");
    }
    let population: u64 = verdicts.iter().filter(|v| !v.1).count() as u64;
    println!(
        "population (unreached, no bound) {population} rows, {missed} reachable = {:.4}",
        missed as f64 / population.max(1) as f64
    );
    println!("rows rejected by a bound that are reachable: {bound_reachable}");
    println!(
        "true recall {:.4} = {reachable_rows} / ({reachable_rows} + {missed}); {:.1} s",
        reachable_rows as f64 / (reachable_rows + missed).max(1) as f64,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
