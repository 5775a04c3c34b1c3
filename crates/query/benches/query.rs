//! Query benchmarks on the `paper`-preset table of `robots/mobile-ur5` (the UR5 arm of the
//! mobile manipulator; about 1.37 million rows).
//!
//! `cargo bench -p graspmap-query --bench query`
//!
//! The table is generated into `target/bench-tables/` on first use (a release `table-gen` run in
//! the bench process). Scenes are read from `benches/scenes/` (the files the Python bench plans
//! too), seeded and randomized: a pick table and a place
//! table of random size, height and yaw, with the block at a random spot on each; "single" scenes
//! put the tables side by side (the paper's first simulation), "two" scenes put them 2.5–3.5 m
//! apart (the second). Each benchmark iteration plans the next scene of its set, so the median is
//! over many scenes. Each set is run three times outside the timing: the bench prints the
//! quantiles of all 180 plans' wall times and, per scene, of the fastest of its three plans
//! (which leaves out the other work of a shared machine), with the refinements per plan and the
//! whole-body gains. Three configurations: `whole_body` (the default), `refined` (RMRC and the
//! arm check without the whole-body refinement) and `table_only`.

use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};

// The machine figures every bench prints, from one file.
#[path = "../../table-gen/benches/support/machine.rs"]
#[allow(dead_code)] // not every figure is printed here
mod machine;
#[path = "support/tables.rs"]
mod tables;
use graspmap_query::{BaseTolerance, MobileRobot, Mode, Plan, Planner, QueryOptions, TableIndex};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn bench(c: &mut Criterion) {
    let table = tables::table(&repo(), "mobile-ur5", "paper");
    let robot = MobileRobot::from_dir(repo().join("robots/mobile-ur5")).expect("robot");
    let symmetry = robot.symmetry();
    let mut g = c.benchmark_group("query");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    g.bench_function("table_load_paper", |b| {
        b.iter(|| TableIndex::load(&table, symmetry).expect("load"))
    });
    drop(g);
    let index = TableIndex::load(&table, symmetry).expect("load");
    println!("CPU: {}", machine::cpu_model());
    println!(
        "table: {} ({} reachable rows)",
        table.display(),
        index.reachable_rows()
    );
    let mut g = c.benchmark_group("query");
    g.sample_size(60).measurement_time(Duration::from_secs(8));
    for name in ["single", "two"] {
        let set = tables::scenes(&repo(), name);
        // The whole-body answers without margins and base tolerance (0.4.0's checks), to which
        // the default answers' drives are compared.
        let mut exact: Option<Vec<Plan>> = None;
        for (config, refine, whole_body, safe) in [
            ("whole_body_no_tolerance", true, true, false),
            ("whole_body", true, true, true),
            ("refined", true, false, true),
            ("table_only", false, false, true),
        ] {
            let defaults = QueryOptions::default();
            let planner = Planner::new(
                &index,
                &robot,
                QueryOptions {
                    refine,
                    whole_body,
                    arm_margin: if safe { defaults.arm_margin } else { 0.0 },
                    gripper_margin: if safe { defaults.gripper_margin } else { 0.0 },
                    base_tolerance: if safe {
                        defaults.base_tolerance
                    } else {
                        BaseTolerance::NONE
                    },
                    ..defaults.clone()
                },
            )
            .expect("planner");
            // What the set yields, once, outside the timing.
            let plans: Vec<_> = (0..3)
                .flat_map(|_| set.iter().map(|s| planner.plan(s)))
                .collect();
            let modes: Vec<Mode> = plans[..set.len()].iter().map(|p| p.mode).collect();
            let mut ms: Vec<f64> = plans.iter().map(|p| p.elapsed_ms).collect();
            ms.sort_by(f64::total_cmp);
            // Per scene the fastest of its three plans: what the scene costs, without the other
            // work of a shared machine that lands on single plans.
            let n = set.len();
            let mut best: Vec<f64> = (0..n)
                .map(|k| {
                    (0..3)
                        .map(|r| plans[r * n + k].elapsed_ms)
                        .fold(f64::INFINITY, f64::min)
                })
                .collect();
            best.sort_by(f64::total_cmp);
            println!(
                "{name} scenes, {config}: per-scene best of 3 median {:.3} ms, p90 {:.3} ms ({:.1} x the median), max {:.3} ms ({n} scenes)",
                best[n / 2],
                best[n * 9 / 10],
                best[n * 9 / 10] / best[n / 2],
                best[n - 1]
            );
            let mut refinements: Vec<usize> = plans.iter().map(|p| p.stats.refinements).collect();
            refinements.sort_unstable();
            println!(
                "{name} scenes, {config}: refinements per plan median {}, p90 {}, max {}",
                refinements[refinements.len() / 2],
                refinements[refinements.len() * 9 / 10],
                refinements[refinements.len() - 1]
            );
            println!(
                "{name} scenes, {config}: per-scene wall time median {:.3} ms, p90 {:.3} ms, max {:.3} ms ({} plans)",
                ms[ms.len() / 2],
                ms[ms.len() * 9 / 10],
                ms[ms.len() - 1],
                ms.len()
            );
            let count = |m: Mode| modes.iter().filter(|&&x| x == m).count();
            println!(
                "{name} scenes, {config}: {} single, {} two, {} none of {}",
                count(Mode::Single),
                count(Mode::Two),
                count(Mode::None),
                set.len()
            );
            if config == "whole_body_no_tolerance" {
                exact = Some(plans[..set.len()].to_vec());
            } else if let (Some(exact), "whole_body") = (&exact, config) {
                // The drive of a plan: its refined poses' path lengths, start → pick → place.
                let drive = |p: &Plan| -> Option<f64> {
                    p.pick
                        .iter()
                        .chain(&p.place)
                        .map(|x| x.whole_body.as_ref().and_then(|w| w.path_length))
                        .sum()
                };
                let mut extra: Vec<f64> = exact
                    .iter()
                    .zip(&plans[..set.len()])
                    .filter_map(|(a, b)| Some(drive(b)? - drive(a)?))
                    .collect();
                extra.sort_by(f64::total_cmp);
                let lost = exact
                    .iter()
                    .zip(&plans[..set.len()])
                    .filter(|(a, b)| a.mode != Mode::None && b.mode == Mode::None)
                    .count();
                if !extra.is_empty() {
                    println!(
                        "{name} scenes, {config}: extra drive against whole_body_no_tolerance median {:.3} m, p90 {:.3} m, max {:.3} m ({} plans compared, {lost} plans lost)",
                        extra[extra.len() / 2],
                        extra[extra.len() * 9 / 10],
                        extra[extra.len() - 1],
                        extra.len()
                    );
                }
            }
            if whole_body {
                let mut gains: Vec<f64> = plans[..set.len()]
                    .iter()
                    .flat_map(|p| p.pick.iter().chain(&p.place))
                    .filter_map(|p| p.whole_body.as_ref().map(|w| w.gain))
                    .collect();
                gains.sort_by(f64::total_cmp);
                if !gains.is_empty() {
                    println!(
                        "{name} scenes, {config}: gain per pose median {:.3} m, p90 {:.3} m, max {:.3} m ({} poses)",
                        gains[gains.len() / 2],
                        gains[gains.len() * 9 / 10],
                        gains[gains.len() - 1],
                        gains.len()
                    );
                }
            }
            let mut i = 0;
            let label = format!("{name}_base_{config}");
            g.bench_function(label, |b| {
                b.iter(|| {
                    i = (i + 1) % set.len();
                    planner.plan(&set[i])
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
