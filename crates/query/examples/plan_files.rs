//! The Rust side of the Python package's benchmark (`crates/python/benches/bench_planner.py`):
//! loads a table (`TableIndex::load`, timed `--loads` times) and plans each scene file
//! (`Planner::plan`, timed `--rounds` times per scene), then prints one JSON object:
//! `{"load_s": [...], "plan_ms": {"<file>": [...]}}`.
//!
//! `cargo run --release -p graspmap-query --example plan_files -- TABLE ROBOT ROUNDS LOADS SCENE...`
//!
//! The default options, as `graspmap.Planner(table, robot)` has them.

use std::time::Instant;

use graspmap_query::{MobileRobot, Planner, QueryOptions, Scene, TableIndex, find_table};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [table, robot, rounds, loads, files @ ..] = args.as_slice() else {
        return Err("usage: plan_files TABLE ROBOT ROUNDS LOADS SCENE...".into());
    };
    let (rounds, loads): (usize, usize) = (rounds.parse()?, loads.parse()?);
    let robot = MobileRobot::from_dir(robot)?;
    let dir = find_table(table)?;
    let symmetry = robot.symmetry();
    let mut load_s = Vec::new();
    let mut index = None;
    for _ in 0..loads.max(1) {
        let t0 = Instant::now();
        let loaded = TableIndex::load(&dir, symmetry)?;
        load_s.push(t0.elapsed().as_secs_f64());
        index = Some(loaded);
    }
    let index = index.expect("loaded once at least");
    let planner = Planner::new(&index, &robot, QueryOptions::default())?;
    let scenes = files
        .iter()
        .map(Scene::from_file)
        .collect::<Result<Vec<_>, _>>()?;
    let mut plan_ms = serde_json::Map::new();
    let mut times = vec![Vec::new(); scenes.len()];
    // Round by round over the set, as the Python bench goes.
    for _ in 0..rounds {
        for (k, scene) in scenes.iter().enumerate() {
            let t0 = Instant::now();
            let plan = std::hint::black_box(planner.plan(scene));
            times[k].push(t0.elapsed().as_secs_f64() * 1e3);
            drop(plan);
        }
    }
    for (file, t) in files.iter().zip(times) {
        plan_ms.insert(file.clone(), serde_json::json!(t));
    }
    println!(
        "{}",
        serde_json::json!({ "load_s": load_s, "plan_ms": plan_ms })
    );
    Ok(())
}
