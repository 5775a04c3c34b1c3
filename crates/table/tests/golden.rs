//! Golden tables of released format versions stay readable (spec §3).

use std::path::{Path, PathBuf};

use graspmap_table::{GraspRow, Status, TableReader, strategy};

fn golden_dirs() -> Vec<PathBuf> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&data)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .starts_with("golden-v")
        })
        .collect();
    dirs.sort();
    dirs
}

/// The rule `examples/write_golden.rs` wrote, restated independently.
fn check_golden_row(row: &GraspRow) {
    let (n, o) = (row.node_id, row.orient_id);
    if (n + o).is_multiple_of(3) {
        let want = if n == 0 {
            Status::JointLimit
        } else {
            Status::OutOfReach
        };
        assert_eq!(row.status, want, "({n}, {o})");
        assert_eq!(row.q, None);
        if n == 0 {
            assert_eq!(
                (row.pos_err, row.rot_err, row.steps),
                (Some(0.125), Some(0.25), 300)
            );
        }
    } else {
        assert_eq!(row.status, Status::Reached, "({n}, {o})");
        assert_eq!(row.strategy.as_deref(), Some(strategy::STRAIGHT_LINE));
        assert_eq!(
            row.q,
            Some(vec![f64::from(n) * 0.5, f64::from(o) * 0.125, -0.5])
        );
        assert_eq!(row.manipulability, Some(f64::from(o) * 0.0625));
        assert_eq!(row.steps, o);
        assert_eq!(row.recovered, o % 2 == 1);
    }
}

#[test]
fn golden_tables_stay_readable() {
    let dirs = golden_dirs();
    assert!(
        ["golden-v1.0", "golden-v2.0", "golden-v2.1"]
            .iter()
            .all(|g| dirs.iter().any(|d| d.ends_with(g))),
        "the 1.0, 2.0 and 2.1 golden tables are committed: {dirs:?}"
    );
    for dir in dirs {
        let table = TableReader::open(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let meta = table.meta();
        assert_eq!(meta.expected_table_id(), meta.table_id, "{}", dir.display());
        let rows: Vec<GraspRow> = table.grasps().collect::<Result<_, _>>().unwrap();
        assert_eq!(rows.len() as u64, meta.sampling.pose_count());
        for row in &rows {
            // Targets still mean what they meant: grid, node frame and orientation conventions.
            row.check_target(&meta.sampling).unwrap();
            check_golden_row(row);
        }
        let manifest = table.manifest().unwrap();
        assert_eq!(manifest.counts.rows, rows.len() as u64);
        assert_eq!(manifest.table_id, meta.table_id);
    }
}

#[test]
fn golden_v1_0_values() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden-v1.0");
    let table = TableReader::open(&dir).unwrap();
    assert_eq!(table.meta().table_id, "v1-6faea4f36c92853d");
    assert_eq!(table.meta().joint_names, ["shoulder", "elbow", "wrist"]);
    let rows: Vec<GraspRow> = table.grasps().collect::<Result<_, _>>().unwrap();
    assert_eq!(rows.len(), 2 * 16);
    // Node 1: r = 0.5, tilt 30°, pan 180°, centre (0, 0, 0.25).
    let r = &rows[16];
    let c30 = 30f64.to_radians().cos();
    assert!((r.position[0] + 0.5 * c30).abs() < 1e-12 && r.position[1].abs() < 1e-12);
    assert!((r.position[2] - 0.5).abs() < 1e-12);
    // Node 0, orientation 0: α = 0, β = 180°, pan 0: Rx(π), quaternion (1, 0, 0, 0).
    let q = rows[0].rotation;
    assert!((q.x - 1.0).abs() < 1e-12 && q.y.abs() < 1e-12 && q.z.abs() < 1e-12);
    assert!(q.w >= 0.0 && q.w < 1e-12);
    // Node 1, orientation 5: iα = 1 (90°), iβ = 1 (225°); pan 180° makes the yaw 270°.
    let (a, b) = (rows[21].alpha.unwrap(), rows[21].beta.unwrap());
    assert!((a.to_degrees() - 90.0).abs() < 1e-9 && (b.to_degrees() - 225.0).abs() < 1e-9);
    let nodes: Vec<_> = table.nodes().collect::<Result<_, _>>().unwrap();
    assert_eq!(nodes.len(), 2);
    assert_eq!(
        (nodes[0].reachable_count, nodes[0].orientations_tried),
        (10, 16)
    );
    assert_eq!(
        (nodes[1].reachable_count, nodes[1].orientations_tried),
        (11, 11)
    );
    let runs: Vec<_> = table.beta_ranges().collect::<Result<_, _>>().unwrap();
    let node0: Vec<(u32, u32)> = runs
        .iter()
        .filter(|r| r.node_id == 0)
        .map(|r| ((r.alpha.to_degrees().round()) as u32, r.run_length))
        .collect();
    // Node 0 is unreachable at orient ids 0, 3, 6, 9, 12, 15; per α (4 β each, bits in β order):
    // α 0°: 0110 → one run of 2; α 90°: 1101 → 2, 1; α 180°: 1011 → 1, 2; α 270°: 0110 → 2.
    assert_eq!(
        node0,
        [(0, 2), (90, 2), (90, 1), (180, 1), (180, 2), (270, 2)]
    );
}

#[test]
fn golden_v2_0_robot_files_and_source() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden-v2.0");
    let table = TableReader::open(&dir).unwrap();
    let meta = table.meta();
    assert_eq!(meta.format_version, graspmap_table::FormatVersion::V2_0);
    assert_eq!(meta.table_id, "v2-592112d61ea1a025");
    assert_eq!(meta.robot_files.len(), 1);
    let file = &meta.robot_files[0];
    assert_eq!(file.role, graspmap_table::RobotFileRole::Mesh);
    assert_eq!(file.path, "package://golden_arm/meshes/upper.stl");
    assert_eq!(
        file.sha256,
        graspmap_table::sha256_hex(b"solid upper\nendsolid upper\n")
    );
    let manifest = table.manifest().unwrap();
    assert_eq!(manifest.robot_files, meta.robot_files);
    assert_eq!(
        manifest.robot_source,
        Some(graspmap_table::RobotSource::Dir {
            dir: "robots/golden_arm".into()
        })
    );
    // The 1.0 table has none of these, and reads all the same.
    let old = TableReader::open(&dir.with_file_name("golden-v1.0")).unwrap();
    assert!(old.meta().robot_files.is_empty());
    assert_eq!(old.manifest().unwrap().robot_source, None);
}
