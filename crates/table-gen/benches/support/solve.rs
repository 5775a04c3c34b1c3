//! One robot's sampling solved node by node on this thread: the sweep without its Parquet output
//! and its thread pool, what the per-pose benches time; with the repository root and a median.

use std::path::{Path, PathBuf};
use std::time::Instant;

use graspmap_table_gen::{SolverSettings, Sweeper};

/// What one [`solve`] counted.
pub struct Solved {
    /// CPU time per pose on this thread (µs).
    pub us_per_pose: f64,
    /// Rows written.
    pub poses: u64,
    /// Reachable rows.
    pub reached: u64,
    /// Solver steps, summed over the rows.
    pub steps: u64,
}

/// Every node of `sampling` through [`Sweeper::solve_node`] from `robot`'s home with `settings`;
/// the sweeper is built before the clock starts.
pub fn solve(
    robot: &graspmap_robot::Robot,
    sampling: &graspmap_table::Sampling,
    settings: &SolverSettings,
) -> Solved {
    let model = &robot.arm;
    let sweeper = Sweeper::new(model, robot.home(), sampling, settings);
    let mut data = model.new_data();
    let t = Instant::now();
    let (mut poses, mut reached, mut steps) = (0u64, 0u64, 0u64);
    for id in 0..sampling.node_count() as u32 {
        let node = sampling.grid.node(id).expect("node");
        for row in sweeper.solve_node(&mut data, &node) {
            poses += 1;
            reached += u64::from(row.q.is_some());
            steps += u64::from(row.steps);
        }
    }
    Solved {
        us_per_pose: t.elapsed().as_secs_f64() * 1e6 / poses as f64,
        poses,
        reached,
        steps,
    }
}

/// The repository root (robots are under `robots/`).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The median of `v` (the upper one of an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
