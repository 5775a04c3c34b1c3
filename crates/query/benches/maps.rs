//! Scenes on occupancy maps beside the box scenes, in the same run: reading a 400 × 400 map
//! (20 m at 5 cm, PGM and YAML) with its distance field, reading a 4,000 × 4,000 one (200 m) with
//! the process's peak memory, and the query's medians on tasks in a generated building (its
//! walls, doors, tables and unknown patches on the map) against the 120 bench scenes of boxes.
//!
//! `cargo bench -p graspmap-query --bench maps`
//!
//! A bench script, not criterion: it prints its figures. The robot is `robots/mobile-ur5` with
//! the committed reference table. Map reads: the median of 9. Queries: each scene planned 3
//! times, the sets alternating scene by scene, the per-scene best of 3 (`Plan::elapsed_ms`); the
//! map tasks are `graspmap-query`'s test tasks (`tests/support/building.rs`): 60 pick-only and 60
//! pick-and-place, from a room's middle to tables in the same or other rooms.

use std::path::{Path, PathBuf};
use std::time::Instant;

use graspmap_query::map::{OccupancyMap, UnknownCells};
use graspmap_query::{MobileRobot, Mode, Planner, QueryOptions, TableIndex};

#[path = "../tests/support/building.rs"]
#[allow(dead_code)] // the bench uses the maps and the tasks only
mod building;
#[path = "../../table-gen/benches/support/machine.rs"]
mod machine;
#[path = "support/tables.rs"]
#[allow(dead_code)] // the tables are the committed reference one here
mod tables;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    println!("maps: CPU {}", machine::cpu_model());
    let dir = tempfile::tempdir().expect("temp dir");

    // Reading maps, with the distance field.
    let small = building::building(7, 4);
    let yaml = building::write_map(&small, dir.path());
    let times: Vec<f64> = (0..9)
        .map(|_| {
            let t = Instant::now();
            let m = OccupancyMap::load(&yaml, UnknownCells::Occupied).expect("map");
            std::hint::black_box(&m);
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    println!(
        "maps: 400 x 400 map (PGM + YAML) read with its distance field: median {:.1} ms (of 9: {:.1}-{:.1}), {:.2} MB held",
        median(times.clone()),
        times.iter().cloned().fold(f64::INFINITY, f64::min),
        times.iter().cloned().fold(0.0, f64::max),
        small.map.memory_bytes() as f64 / 1e6
    );

    let robot = MobileRobot::from_dir(repo().join("robots/mobile-ur5")).expect("robot");
    let table =
        graspmap_query::find_table(repo().join("tables/reference/mobile-ur5")).expect("table");
    let index = TableIndex::load(&table, robot.symmetry()).expect("table");
    let planner = Planner::new(&index, &robot, QueryOptions::default()).expect("planner");
    let mut rng = building::Rng(2026);
    let mut map_sets = [Vec::new(), Vec::new()];
    while map_sets[0].len() < 60 || map_sets[1].len() < 60 {
        let kind = if map_sets[0].len() < 60 { 0 } else { 2 };
        let scene = building::task_scene(&small, &mut rng, kind);
        if small.map.blocked_at(scene.start.x, scene.start.y) {
            continue;
        }
        map_sets[usize::from(kind == 2)].push(scene);
    }
    for (set, map_scenes) in ["single", "two"].iter().zip(&map_sets) {
        let box_scenes = tables::scenes(&repo(), set);
        let mut best_map = vec![f64::INFINITY; map_scenes.len()];
        let mut best_box = vec![f64::INFINITY; box_scenes.len()];
        let mut modes = [0usize; 3];
        for round in 0..3 {
            for k in 0..map_scenes.len().max(box_scenes.len()) {
                if let Some(s) = map_scenes.get(k) {
                    let plan = planner.plan(s);
                    best_map[k] = best_map[k].min(plan.elapsed_ms);
                    if round == 0 {
                        modes[match plan.mode {
                            Mode::Single => 0,
                            Mode::Two => 1,
                            Mode::None => 2,
                        }] += 1;
                    }
                }
                if let Some(s) = box_scenes.get(k) {
                    best_box[k] = best_box[k].min(planner.plan(s).elapsed_ms);
                }
            }
        }
        let (m, b) = (median(best_map.clone()), median(best_box.clone()));
        println!(
            "maps: {set}: {} map tasks median {m:.3} ms (p90 {:.3}; {} single, {} two, {} none) | {} box scenes median {b:.3} ms | ratio {:.2}",
            map_scenes.len(),
            {
                let mut t = best_map.clone();
                t.sort_by(f64::total_cmp);
                t[t.len() * 9 / 10]
            },
            modes[0],
            modes[1],
            modes[2],
            box_scenes.len(),
            m / b
        );
    }

    // A 200 m building: read, and the process's peak memory after it.
    let before = machine::peak_rss_mib();
    let big = building::building(3, 40);
    let yaml = building::write_map(&big, dir.path());
    let generated = machine::peak_rss_mib();
    drop(big);
    let t = Instant::now();
    let m = OccupancyMap::load(&yaml, UnknownCells::Occupied).expect("big map");
    let read = t.elapsed().as_secs_f64();
    let (w, h) = m.size();
    println!(
        "maps: {w} x {h} map read with its distance field in {read:.2} s, {:.0} MB held; peak RSS {:.0} MiB (before the map {before:.0} MiB, after generating it {generated:.0} MiB)",
        m.memory_bytes() as f64 / 1e6,
        machine::peak_rss_mib()
    );
    // Queries on it: pick-only and pick-and-place tasks whose start may be a room or more away
    // from the table (the drive's search region grows with the distance).
    let big = building::building(3, 40);
    let m = std::sync::Arc::new(m);
    let mut rng = building::Rng(5);
    let (mut times, mut answered, mut farthest) = (Vec::new(), 0, 0.0f64);
    while times.len() < 10 {
        let kind = 1 + times.len() % 2;
        let scene = building::task_scene(&big, &mut rng, kind)
            .with_map(m.clone())
            .expect("on the map");
        if m.blocked_at(scene.start.x, scene.start.y) {
            continue;
        }
        let plan = planner.plan(&scene);
        times.push(plan.elapsed_ms);
        if let Some(p) = &plan.pick {
            answered += 1;
            farthest = farthest.max(p.base.distance(&scene.start));
        }
    }
    println!(
        "maps: {w} x {h} map: 10 tasks median {:.1} ms (max {:.1}), {answered} answered, the farthest pick pose {farthest:.1} m from its start; peak RSS {:.0} MiB",
        median(times.clone()),
        times.iter().cloned().fold(0.0, f64::max),
        machine::peak_rss_mib()
    );
}
