//! Mesh collision against capsules on the whole sweep: the same arm and grid generated twice in
//! one run, `robots/ur5` (capsules) and `robots/ur5-ros` (the vendor's collision meshes bounded
//! by their convex hulls, the vendor's SRDF), with the wall-time ratio, the peak memory, and
//! every reachable row of the mesh table re-checked with the exact meshes.
//!
//! `cargo bench -p graspmap-table-gen --bench meshes -- [PRESET] [CAPSULE_DIR] [MESH_DIR]`
//! (defaults: paper, robots/ur5, robots/ur5-ros). Prints its figures; times nothing in tests.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use graspmap_kinematics::{Contact, check_floor_exact, check_self_exact, forward_kinematics};
use graspmap_robot::Robot;
use graspmap_table::{Shard, TableReader};
use graspmap_table_gen::{Job, Outcome, Overrides, SolverSettings, presets, run};
use rayon::prelude::*;

/// Generates `preset` of the robot in `dir` into a temporary directory; returns the robot, the
/// table directory (kept alive by the returned guard), the wall time and the rows.
fn sweep(dir: &PathBuf, preset: &str) -> (Robot, tempfile::TempDir, PathBuf, f64, u64, u64) {
    let robot = Robot::from_dir(dir).expect("robot directory");
    let sampling = presets::resolve(&robot, preset, &Overrides::default()).expect("preset");
    let out = tempfile::tempdir().expect("temp dir");
    let job = Job {
        robot: robot.clone(),
        sampling,
        solver: SolverSettings::for_model(&robot.arm),
        out: out.path().to_path_buf(),
        threads: 0,
        shard: Shard::UNSHARDED,
        resume: false,
        force: true,
        wave_nodes: 16,
        stop_after_waves: None,
    };
    let t = Instant::now();
    let Outcome::Written(s) = run(&job, &|_| {}).expect("sweep runs") else {
        panic!("no table written");
    };
    let wall = t.elapsed().as_secs_f64();
    (robot, out, s.dir.clone(), wall, s.rows, s.reachable)
}

#[path = "support/machine.rs"]
mod machine;

use machine::{cpu_model, peak_rss_mib};

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let preset = args.first().cloned().unwrap_or_else(|| "paper".into());
    let capsules = args
        .get(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("robots/ur5"));
    let meshes = args
        .get(2)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("robots/ur5-ros"));
    println!(
        "meshes: CPU {}, {} threads",
        cpu_model(),
        rayon::current_num_threads()
    );

    let (_, _keep_a, _, wall_a, rows_a, reach_a) = sweep(&capsules, &preset);
    println!(
        "meshes: {} ({preset}): {rows_a} poses in {wall_a:.1} s ({:.0} poses/s), {reach_a} reachable",
        capsules.display(),
        rows_a as f64 / wall_a
    );
    let (robot, _keep_b, dir_b, wall_b, rows_b, reach_b) = sweep(&meshes, &preset);
    println!(
        "meshes: {} ({preset}): {rows_b} poses in {wall_b:.1} s ({:.0} poses/s), {reach_b} reachable",
        meshes.display(),
        rows_b as f64 / wall_b
    );
    println!(
        "meshes: wall-time ratio meshes / capsules {:.2}x; peak RSS of this process {:.0} MiB",
        wall_b / wall_a,
        peak_rss_mib()
    );

    // Every reachable row of the mesh table, at its stored q, against the exact meshes and the
    // SRDF's pairs.
    let model = &robot.arm;
    let reader = TableReader::open(&dir_b).expect("the mesh table opens");
    let rows: Vec<Vec<f64>> = reader
        .grasps()
        .map(|r| r.expect("rows decode"))
        .filter_map(|r| r.q)
        .collect();
    let (self_hits, floor_hits) = (AtomicU64::new(0), AtomicU64::new(0));
    let t = Instant::now();
    rows.par_iter().for_each_init(
        || model.new_data(),
        |data, q| {
            forward_kinematics(model, data, q);
            if check_self_exact(model, data) != Contact::Free {
                self_hits.fetch_add(1, Ordering::Relaxed);
            }
            if check_floor_exact(model, data) != Contact::Free {
                floor_hits.fetch_add(1, Ordering::Relaxed);
            }
        },
    );
    println!(
        "meshes: exact re-check of {} reachable rows in {:.1} s: {} self-collide, {} below the floor",
        rows.len(),
        t.elapsed().as_secs_f64(),
        self_hits.load(Ordering::Relaxed),
        floor_hits.load(Ordering::Relaxed)
    );
}
