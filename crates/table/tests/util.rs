//! Shared fixtures: settings, metadata and a deterministic fake solver.

use std::path::Path;

use graspmap_table::{
    GraspRow, JointInfo, JointKind, Manifest, NodeGrid, OrientationScheme, Pose, RobotFile,
    RobotFileRole, RobotSource, RunInfo, RunInputs, Sampling, Shard, Status, TableMeta,
    TableWriter, WriterOptions, strategy,
};

pub const N_JOINTS: usize = 6;

/// 3 radii × 2 tilts × 4 pans = 24 nodes.
pub fn small_grid() -> NodeGrid {
    NodeGrid {
        centre: [0.0, 0.0, 0.25],
        r_min: 0.3,
        r_max: 0.5,
        r_step: 0.1,
        pan_min_deg: -180.0,
        pan_max_deg: 180.0,
        pan_step_deg: 90.0,
        tilt_min_deg: 0.0,
        tilt_max_deg: 30.0,
        tilt_step_deg: 30.0,
    }
}

/// Paper scheme with 30° steps: 12 α × 6 β = 72 orientations.
pub fn paper_sampling() -> Sampling {
    Sampling {
        grid: small_grid(),
        orientations: OrientationScheme::Paper {
            alpha_step_deg: 30.0,
            beta_step_deg: 30.0,
        },
    }
}

pub fn uniform_sampling() -> Sampling {
    Sampling {
        grid: small_grid(),
        orientations: OrientationScheme::Uniform { count: 50 },
    }
}

pub fn joint_names() -> Vec<String> {
    (1..=N_JOINTS).map(|j| format!("joint_{j}")).collect()
}

pub fn meta(sampling: &Sampling, shard: Shard) -> TableMeta {
    TableMeta::new(RunInputs {
        robot: "fara_as2",
        urdf: b"<robot name='fara_as2'/>",
        robot_toml: b"name = 'fara_as2'\n",
        generator_version: "table-gen 0.1.0",
        sampling: sampling.clone(),
        solver: serde_json::json!({"max_steps": 300, "damping": 0.01}),
        joint_names: joint_names(),
        shard,
        robot_files: vec![RobotFile::new(
            RobotFileRole::Mesh,
            "package://fara/meshes/link1.stl",
            b"solid link1",
        )],
    })
    .unwrap()
}

pub fn run_info() -> RunInfo {
    RunInfo {
        joints: joint_names()
            .into_iter()
            .map(|name| JointInfo {
                name,
                kind: JointKind::Revolute,
                lower: Some(-2.9),
                upper: Some(2.9),
            })
            .collect(),
        wall_time_s: 1.5,
        threads: 2,
        robot_source: Some(RobotSource::Dir {
            dir: "robots/fara".into(),
        }),
        auto_disabled_pairs: vec![["link0".into(), "link1".into()]],
    }
}

/// A deterministic stand-in for the solver: every status occurs, nulls follow the spec, and one
/// node (id 5) is skipped entirely by the reach bound.
pub fn fake_outcome(pose: &Pose) -> GraspRow {
    let h = pose.node.id.wrapping_mul(2_654_435_761) ^ pose.orient_id.wrapping_mul(40_503);
    let base = GraspRow::out_of_reach(pose);
    if pose.node.id == 5 {
        return base;
    }
    match h % 9 {
        0..=2 => GraspRow {
            status: Status::Reached,
            strategy: Some(strategy::KNOWN[(h % 5) as usize].to_owned()),
            q: Some(
                (0..N_JOINTS)
                    .map(|j| (f64::from(pose.orient_id) * 0.01 + j as f64 * 0.3).sin())
                    .collect(),
            ),
            manipulability: Some(f64::from(h % 1000) * 1e-4),
            pos_err: Some(f64::from(h % 97) * 1e-7),
            rot_err: Some(f64::from(h % 89) * 1e-7),
            steps: 10 + h % 200,
            recovered: h.is_multiple_of(2),
            ..base
        },
        3 => base,
        k => GraspRow {
            status: [
                Status::JointLimit,
                Status::Singular,
                Status::FloorCollision,
                Status::SelfCollision,
                Status::NotConverged,
            ][(k - 4) as usize],
            pos_err: Some(0.01 * f64::from(k)),
            rot_err: Some(0.1),
            steps: 500,
            recovered: k == 5,
            ..base
        },
    }
}

/// Every row of the run of `shard`, in push order.
pub fn expected_rows(sampling: &Sampling, shard: Shard) -> Vec<GraspRow> {
    let range = shard.node_range(sampling.node_count() as u32);
    let n_orient = sampling.orientation_count() as u32;
    range
        .flat_map(|node| (0..n_orient).map(move |o| (node, o)))
        .map(|(node, o)| fake_outcome(&sampling.pose(node, o).unwrap()))
        .collect()
}

/// Writes the run of `shard` into `dir` with the fake solver.
pub fn write_run(
    dir: &Path,
    sampling: &Sampling,
    shard: Shard,
    options: WriterOptions,
) -> Manifest {
    let mut writer = TableWriter::create(dir, meta(sampling, shard), options).unwrap();
    for row in expected_rows(sampling, shard) {
        writer.push(row).unwrap();
    }
    writer.finish(run_info()).unwrap()
}

/// Names of the entries of `dir`, sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    out.sort();
    out
}
