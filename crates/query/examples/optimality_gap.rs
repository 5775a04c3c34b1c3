//! The whole-body answer's optimality gap against a brute-force planner on a 1 cm grid
//! (`tests/support/brute.rs`), distance-only ranking, on seeded pick-only scenes of a block on a
//! table like the examples, against the reference table.
//!
//! `cargo run --release -p graspmap-query --example optimality_gap -- [SCENES [TABLE_DIR]]`
//! (default: 12 scenes, the committed reference table of `robots/mobile-ur5`)
//!
//! Prints per scene the brute force's best distance from the start and the gaps (answer minus
//! brute force, m) of the table's pose and of the whole-body refined pose, then their medians and
//! maxima.

use std::path::{Path, PathBuf};

use graspmap_query::{MobileRobot, Planner, Scene, TableIndex};

// Shared with the tests, which use all of both.
#[allow(dead_code)]
#[path = "../tests/support/brute.rs"]
mod brute;
#[allow(dead_code)]
#[path = "../tests/support/scenes.rs"]
mod scenes;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args().nth(1).map_or(Ok(12), |a| a.parse())?;
    let robot = MobileRobot::from_dir(repo().join("robots/mobile-ur5"))?;
    let table = match std::env::args().nth(2) {
        Some(dir) => PathBuf::from(dir),
        None => std::fs::read_dir(repo().join("tables/reference/mobile-ur5"))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .find(|p| p.join("manifest.json").is_file())
            .ok_or("no reference table")?,
    };
    let index = TableIndex::load(&table, robot.symmetry())?;
    let planner = Planner::new(&index, &robot, brute::brute_force_options())?;
    let mut rng = scenes::Lcg(17);
    let (mut table_gaps, mut gaps) = (Vec::new(), Vec::new());
    for k in 0..n {
        // A block on a table 1.2–2 m ahead, the start turned at random.
        let (tx, ty) = (rng.range(1.2, 2.0), rng.range(-0.8, 0.8));
        let height = rng.range(0.5, 0.85);
        let (bx, by) = (
            tx - 0.25 + rng.range(-0.05, 0.05),
            ty + rng.range(-0.2, 0.2),
        );
        let text = format!(
            "[start]\nx = 0.0\ny = 0.0\nyaw = {}\n[[obstacles]]\nname = \"table\"\ncenter = [{tx}, {ty}, {}]\nsize = [0.8, 0.6, {height}]\nyaw = {}\n[object]\nname = \"block\"\nsize = [0.05, 0.05, 0.12]\npick = {{ xyz = [{bx}, {by}, {}] }}\n[[grasps]]\nrpy = [3.14159265, 0.0, 0.0]\nfree_axis = [0.0, 0.0, 1.0]\nstep_deg = 10.0\n",
            rng.range(-3.0, 3.0),
            height / 2.0,
            rng.range(-0.3, 0.3),
            height + 0.06
        );
        let scene = Scene::from_toml_str(&text)?;
        let plan = planner.plan(&scene);
        let Some(pick) = plan.pick.as_ref() else {
            println!(
                "scene {k}: no plan ({})",
                plan.reason.map(|r| r.to_string()).unwrap_or_default()
            );
            continue;
        };
        let Some(best) = brute::nearest_base(&planner, &robot, &scene, &[pick.hand_in_world], 1.0)
        else {
            println!("scene {k}: the brute force finds no pose");
            continue;
        };
        let table_gap = scene.start.distance(&pick.base) - best.distance;
        let answer = pick.whole_body.as_ref().map_or(pick.base, |w| w.base);
        let gap = scene.start.distance(&answer) - best.distance;
        println!(
            "scene {k}: brute force {:.3} m, gap of the table pose {table_gap:+.3} m, of the whole-body pose {gap:+.3} m ({})",
            best.distance,
            pick.whole_body
                .as_ref()
                .map_or("no refinement", |w| w.stop.as_str())
        );
        table_gaps.push(table_gap);
        gaps.push(gap);
    }
    for (what, v) in [("table pose", &mut table_gaps), ("whole body", &mut gaps)] {
        v.sort_by(f64::total_cmp);
        if let (Some(max), false) = (v.last(), v.is_empty()) {
            println!(
                "{what}: gap median {:+.3} m, max {max:+.3} m over {} scenes",
                v[v.len() / 2],
                v.len()
            );
        }
    }
    Ok(())
}
