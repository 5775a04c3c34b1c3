//! The query on mobile manipulators with a torso lift beside the hand-made one without, in the
//! same run: the PR2 (`robots/pr2`: 7-dof right arm, meshes, a virtual planar base, the torso
//! height chosen by the query, the body below the torso checked on the whole-body model),
//! `robots/mobile-ur5-lift` (the UR5 on a 0.40 m torso lift with a mast behind it) and
//! `robots/mobile-ur5` (6-dof, capsules, no torso), each on its own `coarse`-preset table,
//! planning the same 120 bench scenes (`benches/scenes/`).
//!
//! `cargo bench -p graspmap-query --bench robots`
//!
//! A bench script, not criterion: the tables are generated into `target/bench-tables/` on first
//! use; then every scene is planned 3 times by each robot, the robots alternating scene by
//! scene so that both see the same machine, and the script prints per robot and scene set the
//! median and p90 of the per-scene best of 3 (`Plan::elapsed_ms`), the modes, and the ratio of
//! each robot's median over mobile-ur5's.

use std::path::{Path, PathBuf};

#[path = "../../table-gen/benches/support/machine.rs"]
#[allow(dead_code)] // not every figure is printed here
mod machine;
#[path = "support/tables.rs"]
mod tables;
use graspmap_query::{MobileRobot, Mode, Planner, QueryOptions, TableIndex};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported.
    let names = ["mobile-ur5", "mobile-ur5-lift", "pr2"];
    let robots: Vec<MobileRobot> = names
        .iter()
        .map(|n| MobileRobot::from_dir(repo().join("robots").join(n)).expect("robot"))
        .collect();
    let tables: Vec<TableIndex> = names
        .iter()
        .zip(&robots)
        .map(|(n, r)| {
            let dir = tables::table(&repo(), n, "coarse");
            TableIndex::load(&dir, r.symmetry()).expect("table")
        })
        .collect();
    let planners: Vec<Planner<'_>> = robots
        .iter()
        .zip(&tables)
        .map(|(r, t)| Planner::new(t, r, QueryOptions::default()).expect("planner"))
        .collect();
    println!("CPU: {}", machine::cpu_model());
    for set in ["single", "two"] {
        let scenes = tables::scenes(&repo(), set);
        // best[robot][scene]: the fastest of 3 plans; modes[robot][scene].
        let mut best = vec![vec![f64::INFINITY; scenes.len()]; names.len()];
        let mut modes = vec![vec![Mode::None; scenes.len()]; names.len()];
        for _ in 0..3 {
            for (k, scene) in scenes.iter().enumerate() {
                for (r, planner) in planners.iter().enumerate() {
                    let plan = planner.plan(scene);
                    best[r][k] = best[r][k].min(plan.elapsed_ms);
                    modes[r][k] = plan.mode;
                }
            }
        }
        let mut medians = Vec::new();
        for (r, name) in names.iter().enumerate() {
            let mut t = best[r].clone();
            t.sort_by(f64::total_cmp);
            let n = t.len();
            let count = |m: Mode| modes[r].iter().filter(|&&x| x == m).count();
            println!(
                "{set} scenes, {name} ({} dof): per-scene best of 3 median {:.3} ms, p90 {:.3} ms; {} single, {} two, {} none of {n}",
                robots[r].dof(),
                t[n / 2],
                t[n * 9 / 10],
                count(Mode::Single),
                count(Mode::Two),
                count(Mode::None),
            );
            medians.push(t[n / 2]);
        }
        for (r, name) in names.iter().enumerate().skip(1) {
            println!(
                "{set} scenes: median {name} / mobile-ur5 = {:.2}",
                medians[r] / medians[0]
            );
        }
    }
}
