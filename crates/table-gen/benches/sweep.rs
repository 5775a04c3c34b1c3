//! The sweep benchmark: a whole preset on one robot (wall time, poses/s,
//! peak memory, file sizes), then the same targets of a seeded sample of
//! nodes solved by this crate's ladder and by the `k` crate's Jacobian IK
//! solver, on one thread each.
//!
//! `cargo bench -p graspmap-table-gen --bench sweep -- [ROBOT_DIR] [PRESET] [SAMPLE_NODES]`
//! (defaults: robots/ur5, paper, 24). Prints its figures; times nothing in tests.

use std::path::PathBuf;
use std::time::Instant;

use graspmap_kinematics::Pose;
use graspmap_table::Shard;
use graspmap_table_gen::{Job, Outcome, Overrides, SolverSettings, Sweeper, presets, run};
use k::InverseKinematicsSolver;

#[path = "support/machine.rs"]
mod machine;

use machine::{cpu_model, peak_rss_mib};

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let robot_dir = args
        .first()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("robots/ur5"));
    let preset = args.get(1).cloned().unwrap_or_else(|| "paper".into());
    let sample_nodes: u32 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(24);

    let robot = graspmap_robot::Robot::from_dir(&robot_dir).expect("robot directory");
    let sampling = presets::resolve(&robot, &preset, &Overrides::default()).expect("preset");
    let out = tempfile::tempdir().expect("temp dir");
    let job = Job {
        robot: robot.clone(),
        sampling: sampling.clone(),
        solver: SolverSettings::for_model(&robot.arm),
        out: out.path().to_path_buf(),
        threads: 0,
        shard: Shard::new(1, 1).expect("1/1"),
        resume: false,
        force: true,
        wave_nodes: 16,
        stop_after_waves: None,
    };
    println!("sweep: CPU {}", cpu_model());
    println!(
        "sweep: {} preset {}: {} nodes x {} orientations = {} poses",
        robot.config.name,
        preset,
        sampling.node_count(),
        sampling.orientation_count(),
        sampling.pose_count()
    );
    let t = Instant::now();
    let Outcome::Written(s) = run(&job, &|_| {}).expect("sweep runs") else {
        panic!("no table written");
    };
    let wall = t.elapsed().as_secs_f64();
    let size = |name: &str| std::fs::metadata(s.dir.join(name)).map_or(0, |m| m.len()) as f64 / 1e6;
    println!(
        "sweep: wall {wall:.1} s, {:.0} poses/s on {} threads, reachable {:.1}%, peak RSS {:.0} MiB",
        s.rows as f64 / wall,
        s.threads,
        100.0 * s.reachable as f64 / s.rows as f64,
        peak_rss_mib()
    );
    println!(
        "sweep: grasps.parquet {:.1} MB, nodes.parquet {:.2} MB, beta_ranges.parquet {:.2} MB",
        size("grasps.parquet"),
        size("nodes.parquet"),
        size("beta_ranges.parquet")
    );
    println!("sweep: strategies {:?}", s.by_strategy);

    // The peer, on the targets of a seeded sample of nodes within reach.
    let model = &robot.arm;
    let sweeper = Sweeper::new(
        model,
        robot.home(),
        &sampling,
        &SolverSettings::for_model(model),
    );
    let mut data = model.new_data();
    let mut seed: u64 = 7;
    let mut nodes = Vec::new();
    while nodes.len() < sample_nodes as usize {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let id = ((seed >> 33) % sampling.node_count()) as u32;
        let node = sampling.grid.node(id).expect("node");
        let p = node.position;
        if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() <= model.reach_bound() {
            nodes.push(node);
        }
    }
    let t = Instant::now();
    let ours: Vec<_> = nodes
        .iter()
        .flat_map(|n| sweeper.solve_node(&mut data, n))
        .collect();
    let ours_s = t.elapsed().as_secs_f64();
    let ours_ok = ours.iter().filter(|r| r.reachable()).count();

    let description = graspmap_robot::RobotDescription::from_dir(&robot_dir).expect("robot.toml");
    let chain = k::Chain::<f64>::from_urdf_file(description.urdf_path()).expect("k loads");
    let tip = description.config.tip_link.as_str();
    let end = chain
        .iter()
        .find(|n| n.link().as_ref().is_some_and(|l| l.name == tip))
        .expect("tip")
        .clone();
    let arm = k::SerialChain::from_end(&end);
    let solver = k::JacobianIkSolver::new(1e-4, 1e-3, 0.5, 100);
    let targets: Vec<Pose> = ours
        .iter()
        .map(|r| {
            Pose::from_quaternion(
                [r.rotation.x, r.rotation.y, r.rotation.z, r.rotation.w],
                r.position,
            )
        })
        .collect();
    let t = Instant::now();
    let mut k_ok = 0;
    for target in &targets {
        arm.set_joint_positions_unchecked(robot.home());
        let q = target.quaternion();
        let iso = k::Isometry3::from_parts(
            k::Translation3::new(target.pos.x, target.pos.y, target.pos.z),
            k::UnitQuaternion::from_quaternion(k::nalgebra::Quaternion::new(q.w, q.i, q.j, q.k)),
        );
        if solver.solve(&arm, &iso).is_ok() {
            let qs = arm.joint_positions();
            if model.within_limits(&qs, 1e-9) {
                k_ok += 1;
            }
        }
    }
    let k_s = t.elapsed().as_secs_f64();
    let n = targets.len() as f64;
    println!(
        "peer ({} nodes, {} targets, one thread): graspmap ladder {:.0} poses/s, {:.1}% reached (collision-checked); \
         k JacobianIkSolver {:.0} poses/s, {:.1}% reached (no collision model); speed ratio {:.1}x",
        nodes.len(),
        targets.len(),
        n / ours_s,
        100.0 * ours_ok as f64 / n,
        n / k_s,
        100.0 * k_ok as f64 / n,
        (n / ours_s) / (n / k_s)
    );
}
