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

/// The name the benches give the vendor Panda of example-robot-data.
pub const PANDA_ERD: &str = "panda-erd";

/// Where the Python tests unpack the example-robot-data wheel (`tests/python/test_vendor_arms.py`),
/// if they have.
pub fn vendor_share() -> Option<PathBuf> {
    let share = repo().join("target/vendor/x/cmeel.prefix/share");
    share.join("example-robot-data").is_dir().then_some(share)
}

/// The robot `name`: a directory under `robots/`, or [`PANDA_ERD`], the vendor Panda (its URDF
/// with collision meshes and its SRDF, as `table-gen --urdf ... --srdf ...` sweeps it, without a
/// home).
pub fn load(name: &str) -> graspmap_robot::Robot {
    if name != PANDA_ERD {
        return graspmap_robot::Robot::from_dir(repo().join("robots").join(name)).expect("robot");
    }
    let share = vendor_share().expect("example-robot-data unpacked");
    let robots = share.join("example-robot-data/robots/panda_description");
    let source = graspmap_table::RobotSource::Urdf {
        urdf: robots.join("urdf/panda.urdf"),
        base_link: "panda_link0".into(),
        tip_link: "panda_hand_tcp".into(),
        srdf: Some(robots.join("srdf/panda.srdf")),
        package_paths: vec![share.clone()],
        floor_z: 0.0,
        home: None,
    };
    graspmap_robot::Robot::from_source_with(
        &source,
        &graspmap_kinematics::PackageResolver::from_env(),
    )
    .expect("the vendor Panda")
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
