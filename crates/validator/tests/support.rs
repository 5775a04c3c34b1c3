//! The fixture: a small grasp table for `robots/ur5`, swept here with the kinematics crate
//! (straight-line RMRC from home, then Levenberg–Marquardt from RMRC's last iterate) and written
//! with `graspmap-table`'s writer, plus helpers that corrupt copies of it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use graspmap_kinematics::{
    JointKind as UrdfJointKind, LmOptions, Pose, RmrcOptions, Stop, levenberg_marquardt,
    manipulability, rmrc,
};
use graspmap_robot::Robot;
use graspmap_table::read::open_file;
use graspmap_table::write::{FileWriter, grasps_batch};
use graspmap_table::{
    FileKind, GraspRow, JointInfo, JointKind, RunInfo, RunInputs, Sampling, Shard, Status,
    TableMeta, TableReader, TableWriter, WriterOptions, finalize_sharded, strategy,
};
use rayon::prelude::*;

/// 5 radii × 4 tilts × 6 pans = 120 nodes; 6 α × 6 β = 36 orientations: 4320 poses. The outer
/// radius (1.25 m) lies beyond the UR5's reach bound (1.11 m), so the table has `out_of_reach`
/// rows too; tilts start above the floor (the UR5 stands on it).
pub const SAMPLING: &str = r#"{
    "grid": {"r_min": 0.25, "r_max": 1.25, "r_step": 0.25,
             "pan_min_deg": 0, "pan_max_deg": 360, "pan_step_deg": 60,
             "tilt_min_deg": 10, "tilt_max_deg": 70, "tilt_step_deg": 20},
    "orientations": {"scheme": "paper", "alpha_step_deg": 60, "beta_step_deg": 30}}"#;

pub fn robot_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/ur5")
}

/// The swept rows, once per test binary.
pub struct Fixture {
    pub robot: Robot,
    pub sampling: Sampling,
    pub rows: Vec<GraspRow>,
}

pub fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let robot = Robot::from_dir(robot_dir()).expect("robots/ur5 loads");
        let sampling: Sampling = serde_json::from_str(SAMPLING).expect("valid sampling");
        sampling.validate().expect("valid sampling");
        let rows = sweep(&robot, &sampling);
        Fixture {
            robot,
            sampling,
            rows,
        }
    })
}

fn sweep(robot: &Robot, sampling: &Sampling) -> Vec<GraspRow> {
    let model = &robot.arm;
    let rmrc_opts = RmrcOptions::default();
    let lm_opts = LmOptions::default();
    let reach = model.reach_bound();
    let n_orient = sampling.orientation_count() as u32;
    (0..sampling.node_count() as u32)
        .into_par_iter()
        .flat_map_iter(|node_id| (0..n_orient).map(move |o| (node_id, o)))
        .map_init(
            || model.new_data(),
            |data, (node_id, orient_id)| {
                let pose = sampling.pose(node_id, orient_id).expect("in range");
                let p = pose.position();
                if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() > reach {
                    return GraspRow::out_of_reach(&pose);
                }
                let r = pose.rotation;
                let target = Pose::from_quaternion([r.x, r.y, r.z, r.w], p);
                let first = rmrc(model, data, robot.home(), &target, &rmrc_opts);
                let (out, strategy_name, steps) = if first.stop == Stop::Reached {
                    let s = if first.recovered {
                        strategy::RECOVERY
                    } else {
                        strategy::STRAIGHT_LINE
                    };
                    (first, s, first.steps)
                } else {
                    let polish = levenberg_marquardt(model, data, &first.q, &target, &lm_opts);
                    (polish, strategy::LM_POLISH, first.steps + polish.steps)
                };
                let reached = out.stop == Stop::Reached;
                GraspRow {
                    status: out.stop.as_str().parse::<Status>().expect("same names"),
                    strategy: reached.then(|| strategy_name.to_owned()),
                    q: reached.then(|| out.q.to_vec()),
                    manipulability: reached.then(|| manipulability(model, data, &out.q)),
                    pos_err: Some(out.pos_err),
                    rot_err: Some(out.rot_err),
                    steps,
                    recovered: out.recovered,
                    ..GraspRow::out_of_reach(&pose)
                }
            },
        )
        .collect()
}

fn meta(fx: &Fixture, shard: Shard) -> TableMeta {
    let model = &fx.robot.arm;
    TableMeta::new(RunInputs {
        robot: &fx.robot.config.name,
        urdf: fx.robot.urdf_text.as_bytes(),
        robot_toml: fx.robot.toml_text.as_bytes(),
        generator_version: "validator-fixture 0.1.0",
        sampling: fx.sampling.clone(),
        solver: serde_json::json!({"tol_pos": 1e-4, "tol_rot": 1e-3, "lm_iters": 60}),
        joint_names: model.joints().iter().map(|j| j.name.clone()).collect(),
        shard,
        robot_files: fx.robot.files.clone(),
    })
    .expect("valid metadata")
}

fn joints(fx: &Fixture) -> Vec<JointInfo> {
    fx.robot
        .arm
        .joints()
        .iter()
        .map(|j| JointInfo {
            name: j.name.clone(),
            kind: match j.kind {
                UrdfJointKind::Prismatic => JointKind::Prismatic,
                UrdfJointKind::Continuous => JointKind::Continuous,
                UrdfJointKind::Revolute => JointKind::Revolute,
            },
            lower: j.lower.is_finite().then_some(j.lower),
            upper: j.upper.is_finite().then_some(j.upper),
        })
        .collect()
}

/// Writes `rows` (a whole table, in order) into `dir` as `parts` shard parts with the writer,
/// merged manifest included for `parts > 1`.
pub fn write_table(dir: &Path, rows: &[GraspRow], parts: u32) {
    let fx = fixture();
    std::fs::create_dir_all(dir).expect("mkdir");
    let node_count = fx.sampling.node_count() as u32;
    for k in 1..=parts {
        let shard = Shard::new(k, parts).expect("valid shard");
        let range = shard.node_range(node_count);
        let mut writer =
            TableWriter::create(dir, meta(fx, shard), WriterOptions::default()).expect("create");
        for row in rows.iter().filter(|r| range.contains(&r.node_id)) {
            writer.push(row.clone()).expect("fixture rows are valid");
        }
        writer
            .finish(RunInfo {
                joints: joints(fx),
                wall_time_s: 1.0,
                threads: 2,
                // No robot source: these tables are checked against the robot given, or none.
                robot_source: None,
                auto_disabled_pairs: Vec::new(),
            })
            .expect("finish");
    }
    if parts > 1 {
        finalize_sharded(dir).expect("merge manifests");
    }
}

/// A fresh copy of the fixture table in a new temporary directory.
pub fn fresh(parts: u32) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("table");
    write_table(&dir, &fixture().rows, parts);
    (tmp, dir)
}

/// Reads every `grasps` row of a table.
pub fn read_rows(dir: &Path) -> Vec<GraspRow> {
    TableReader::open(dir)
        .expect("opens")
        .grasps()
        .collect::<Result<_, _>>()
        .expect("rows decode")
}

/// Rewrites `grasps.parquet` of an unsharded table with `rows`, bypassing the table writer's row
/// checks (for corruptions it refuses), keeping the file's metadata.
pub fn rewrite_grasps(dir: &Path, rows: &[GraspRow]) {
    let path = dir.join("grasps.parquet");
    let meta = open_file(&path, FileKind::Grasps).expect("opens").meta;
    let batch = grasps_batch(rows, meta.n_joints()).expect("encodes");
    rewrite_batch(&path, &meta, &batch);
}

/// Rewrites one Parquet file of kind `grasps` with `batch` and `meta`.
pub fn rewrite_batch(path: &Path, meta: &TableMeta, batch: &arrow_array::RecordBatch) {
    let mut w = FileWriter::create(path, FileKind::Grasps, meta, &WriterOptions::default())
        .expect("create");
    w.write(batch).expect("write");
    w.close().expect("close").commit().expect("commit");
}

/// Index of the first row matching `pred`.
pub fn find(rows: &[GraspRow], pred: impl Fn(&GraspRow) -> bool) -> usize {
    rows.iter()
        .position(pred)
        .expect("the fixture has such a row")
}

/// Runs `table-validate` with `args`.
pub fn validate_cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_table-validate"))
        .args(args)
        .output()
        .expect("table-validate runs")
}

/// Runs `table-validate --json` on `dir` against robots/ur5 with `extra` arguments; returns the
/// exit code and the JSON report.
pub fn validate_json(dir: &Path, extra: &[&str]) -> (i32, serde_json::Value) {
    let robot = robot_dir();
    let mut args = vec![
        dir.to_str().expect("UTF-8 path"),
        "--robot",
        robot.to_str().expect("UTF-8 path"),
        "--json",
    ];
    args.extend_from_slice(extra);
    let out = validate_cli(&args);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): {}\nstderr: {}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    });
    (out.status.code().expect("exited"), json)
}

/// The issue kinds of a JSON report.
pub fn issue_kinds(json: &serde_json::Value) -> Vec<String> {
    json["issues"]
        .as_array()
        .expect("issues")
        .iter()
        .map(|i| i["kind"].as_str().expect("kind").to_owned())
        .collect()
}
