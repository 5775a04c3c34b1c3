//! Writes the golden table of the current format version (spec §3) into the given directory:
//!
//! ```text
//! cargo run -p graspmap-table --example write_golden -- crates/table/tests/data/golden-v2.1
//! ```
//!
//! Run it once per released format version, into a new directory, and commit the result; the
//! test `golden::golden_tables_stay_readable` reads every committed golden table. Two nodes, the
//! paper scheme with 90° α and 45° β steps (16 orientations), three joints; the outcome of each
//! target follows the rule that the test checks.

use graspmap_table::{
    GraspRow, JointInfo, JointKind, RobotFile, RobotFileRole, RobotSource, RunInfo, RunInputs,
    Sampling, Shard, Status, TableMeta, TableWriter, WriterOptions, strategy,
};

/// The golden rule: reached unless `node_id + orient_id` is a multiple of 3, which is `joint_limit` for
/// node 0 and `out_of_reach` for node 1.
fn outcome(sampling: &Sampling, node_id: u32, orient_id: u32) -> GraspRow {
    let pose = sampling.pose(node_id, orient_id).expect("in range");
    if (node_id + orient_id).is_multiple_of(3) {
        if node_id == 0 {
            GraspRow {
                status: Status::JointLimit,
                pos_err: Some(0.125),
                rot_err: Some(0.25),
                steps: 300,
                ..GraspRow::out_of_reach(&pose)
            }
        } else {
            GraspRow::out_of_reach(&pose)
        }
    } else {
        GraspRow {
            status: Status::Reached,
            strategy: Some(strategy::STRAIGHT_LINE.to_owned()),
            q: Some(vec![
                f64::from(node_id) * 0.5,
                f64::from(orient_id) * 0.125,
                -0.5,
            ]),
            manipulability: Some(f64::from(orient_id) * 0.0625),
            pos_err: Some(0.0),
            rot_err: Some(0.0),
            steps: orient_id,
            recovered: orient_id % 2 == 1,
            ..GraspRow::out_of_reach(&pose)
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .ok_or("usage: write_golden <output directory>")?;
    let dir = std::path::Path::new(&dir);
    std::fs::create_dir_all(dir)?;
    let sampling: Sampling = serde_json::from_str(
        r#"{"grid": {"centre": [0.0, 0.0, 0.25], "r_min": 0.5, "r_max": 0.5, "r_step": 0.1,
                     "pan_min_deg": 0, "pan_max_deg": 360, "pan_step_deg": 180,
                     "tilt_min_deg": 30, "tilt_max_deg": 30, "tilt_step_deg": 10},
            "orientations": {"scheme": "paper", "alpha_step_deg": 90, "beta_step_deg": 45}}"#,
    )?;
    let joint_names: Vec<String> = ["shoulder", "elbow", "wrist"].map(String::from).to_vec();
    let meta = TableMeta::new(RunInputs {
        robot: "golden_arm",
        urdf: b"<robot name=\"golden_arm\"/>\n",
        robot_toml: b"name = \"golden_arm\"\n",
        generator_version: "write_golden 1",
        sampling: sampling.clone(),
        solver: serde_json::json!({"max_steps": 300}),
        joint_names: joint_names.clone(),
        shard: Shard::UNSHARDED,
        robot_files: vec![RobotFile::new(
            RobotFileRole::Mesh,
            "package://golden_arm/meshes/upper.stl",
            b"solid upper\nendsolid upper\n",
        )],
    })?;
    let mut writer = TableWriter::create(dir, meta, WriterOptions::default())?;
    for node_id in 0..sampling.node_count() as u32 {
        for orient_id in 0..sampling.orientation_count() as u32 {
            writer.push(outcome(&sampling, node_id, orient_id))?;
        }
    }
    let joints = joint_names
        .into_iter()
        .map(|name| JointInfo {
            name,
            kind: JointKind::Revolute,
            lower: Some(-3.0),
            upper: Some(3.0),
        })
        .collect();
    let manifest = writer.finish(RunInfo {
        joints,
        wall_time_s: 0.0,
        threads: 1,
        robot_source: Some(RobotSource::Dir {
            dir: "robots/golden_arm".into(),
        }),
        auto_disabled_pairs: Vec::new(),
    })?;
    println!(
        "wrote {} ({} rows)",
        manifest.table_id, manifest.counts.rows
    );
    Ok(())
}
