//! 3D export beside the table load: the `paper`-preset table of `robots/mobile-ur5` (2,112 nodes
//! × 648 orientations) written as a `.glb` with one point per node and with one point per
//! reachable pose, each timed beside the query's own load of the same table
//! (`TableIndex::load`) in the same run; and the plan views of the shipped examples beside
//! their plans.
//!
//! `cargo bench -p graspmap-query --bench views`
//!
//! A bench script, not criterion: the table is generated into `target/bench-tables/` on first
//! use; each figure is the median of 5 runs; the files' sizes are printed in MB (10^6 bytes).

use std::path::{Path, PathBuf};
use std::time::Instant;

#[path = "../../table-gen/benches/support/machine.rs"]
#[allow(dead_code)] // not every figure is printed here
mod machine;
#[path = "support/tables.rs"]
#[allow(dead_code)] // the scene sets are not used here
mod tables;

use graspmap_query::view::{ViewOptions, plan_view};
use graspmap_query::{MobileRobot, Planner, QueryOptions, Scene, TableIndex};
use graspmap_robot::table_view::{TableViewOptions, table_view};
use graspmap_table::TableReader;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The median wall time (s) of 5 runs of `f`, and its last result.
fn median<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..5 {
        let t = Instant::now();
        last = Some(f());
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    (times[2], last.expect("five runs"))
}

fn main() {
    println!("CPU: {}", machine::cpu_model());
    let dir = tables::table(&repo(), "mobile-ur5", "paper");
    let robot = MobileRobot::from_dir(repo().join("robots/mobile-ur5")).expect("robot");
    let (load, index) =
        median(|| TableIndex::load(&dir, robot.symmetry()).expect("the table loads"));
    println!(
        "table {} ({}): TableIndex::load median {:.3} s",
        dir.display(),
        index.info().table_id,
        load
    );
    let out = tempfile::tempdir().expect("temp dir");
    for poses in [false, true] {
        let path = out.path().join("table.glb");
        let (t, bytes) = median(|| {
            let reader = TableReader::open(&dir).expect("reader");
            let view = table_view(
                &reader,
                Some(robot.kinematics()),
                TableViewOptions { poses },
            )
            .expect("view");
            view.write_glb(&path).expect("written");
            std::fs::metadata(&path).expect("file").len()
        });
        println!(
            "table view, {}: median {:.3} s ({:.2}× the load), {:.2} MB",
            if poses {
                "a point per reachable pose"
            } else {
                "a point per node"
            },
            t,
            t / load,
            bytes as f64 / 1e6
        );
    }
    // The plan views on the reference table, beside the plans themselves.
    let reference = graspmap_query::find_table(repo().join("tables/reference/mobile-ur5"))
        .expect("reference table");
    let index = TableIndex::load(&reference, robot.symmetry()).expect("reference table");
    let planner = Planner::new(&index, &robot, QueryOptions::default()).expect("planner");
    let (looks_t, looks) = median(|| graspmap_query::view::looks(&robot));
    println!("robot looks: median {:.2} ms", looks_t * 1e3);
    for name in ["two-tables", "far-table", "room", "mesh-table"] {
        let scene = Scene::from_file(repo().join(format!("docs/examples/{name}.toml"))).unwrap();
        let (plan_t, plan) = median(|| planner.plan(&scene));
        let (view_t, bytes) = median(|| {
            plan_view(&planner, &scene, &plan, &looks, ViewOptions::default())
                .expect("view")
                .to_glb()
                .len()
        });
        println!(
            "{name}: plan median {:.2} ms, its view with the candidates {:.2} ms ({:.2}× the plan), {:.0} kB",
            plan_t * 1e3,
            view_t * 1e3,
            view_t / plan_t,
            bytes as f64 / 1e3
        );
    }
    println!("peak RSS {:.0} MiB", machine::peak_rss_mib());
}
