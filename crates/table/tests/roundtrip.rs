//! Write → read round trips, streaming and atomicity of the writer.

use graspmap_table::read::open_file;
use graspmap_table::{
    FileKind, GraspRow, OrientationScheme, Shard, Status, TableReader, TableWriter, WriteError,
    WriterOptions, beta::node_beta_ranges,
};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::{Compression, Encoding};

use crate::util::*;

fn small_batches() -> WriterOptions {
    WriterOptions {
        batch_rows: 100,
        row_group_rows: 500,
        ..WriterOptions::default()
    }
}

#[test]
fn paper_table_round_trips_row_for_row_including_nulls() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    let manifest = write_run(dir.path(), &sampling, Shard::UNSHARDED, small_batches());
    let expected = expected_rows(&sampling, Shard::UNSHARDED);
    assert_eq!(expected.len() as u64, sampling.pose_count());
    assert!(expected.iter().any(|r| r.q.is_none()) && expected.iter().any(|r| r.q.is_some()));
    assert!(
        Status::ALL
            .iter()
            .all(|s| expected.iter().any(|r| r.status == *s))
    );

    let table = TableReader::open(dir.path()).unwrap();
    let rows: Vec<GraspRow> = table.grasps().collect::<Result<_, _>>().unwrap();
    assert_eq!(rows, expected);
    assert_eq!(table.meta().joint_names, joint_names());
    assert_eq!(table.meta().sampling, sampling);
    assert_eq!(manifest.counts.rows, expected.len() as u64);
    assert_eq!(
        manifest.counts.reachable,
        expected.iter().filter(|r| r.reachable()).count() as u64
    );
    assert_eq!(table.manifest().unwrap(), manifest);
    assert_eq!(
        names(dir.path()),
        [
            "beta_ranges.parquet",
            "grasps.parquet",
            "manifest.json",
            "nodes.parquet"
        ]
    );
}

#[test]
fn nodes_and_beta_ranges_are_derived_from_the_grasps() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(dir.path(), &sampling, Shard::UNSHARDED, small_batches());
    let table = TableReader::open(dir.path()).unwrap();
    let grasps: Vec<GraspRow> = table.grasps().collect::<Result<_, _>>().unwrap();
    let nodes: Vec<_> = table.nodes().collect::<Result<_, _>>().unwrap();
    let betas: Vec<_> = table.beta_ranges().collect::<Result<_, _>>().unwrap();
    let n_orient = sampling.orientation_count() as usize;
    assert_eq!(nodes.len() as u64, sampling.node_count());
    let mut expected_betas = Vec::new();
    for (node_row, rows) in nodes.iter().zip(grasps.chunks(n_orient)) {
        let node = sampling.grid.node(node_row.node_id).unwrap();
        assert_eq!(node_row.position, node.position);
        let reachable: Vec<bool> = rows.iter().map(GraspRow::reachable).collect();
        let count = reachable.iter().filter(|b| **b).count() as u32;
        let tried = rows
            .iter()
            .filter(|r| r.status != Status::OutOfReach)
            .count() as u32;
        assert_eq!(node_row.reachable_count, count);
        assert_eq!(node_row.orientations_tried, tried);
        assert_eq!(node_row.skipped_unreachable, tried == 0);
        assert_eq!(
            node_row.reachability_index,
            f64::from(count) / n_orient as f64
        );
        let max = rows
            .iter()
            .filter_map(|r| r.manipulability)
            .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
        assert_eq!(node_row.max_manipulability, max);
        expected_betas.extend(node_beta_ranges(&sampling.orientations, &node, &reachable));
    }
    assert!(nodes[5].skipped_unreachable, "the fake solver skips node 5");
    assert_eq!(nodes[5].max_manipulability, None);
    assert!(!expected_betas.is_empty());
    assert_eq!(betas, expected_betas);
    // Runs are sorted by (node, alpha, beta_min).
    assert!(
        betas
            .windows(2)
            .all(|w| (w[0].node_id, w[0].alpha, w[0].beta_min)
                < (w[1].node_id, w[1].alpha, w[1].beta_min))
    );
}

#[test]
fn uniform_table_has_null_alpha_beta_and_empty_beta_ranges() {
    let sampling = uniform_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(
        dir.path(),
        &sampling,
        Shard::UNSHARDED,
        WriterOptions::default(),
    );
    let table = TableReader::open(dir.path()).unwrap();
    let rows: Vec<GraspRow> = table.grasps().collect::<Result<_, _>>().unwrap();
    assert_eq!(rows, expected_rows(&sampling, Shard::UNSHARDED));
    assert!(rows.iter().all(|r| r.alpha.is_none() && r.beta.is_none()));
    assert_eq!(table.beta_ranges().count(), 0);
    assert_eq!(table.nodes().count() as u64, sampling.node_count());
    assert_eq!(
        table.meta().sampling.orientations,
        OrientationScheme::Uniform { count: 50 }
    );
}

#[test]
fn rows_are_streamed_in_row_groups_with_zstd_and_byte_stream_split() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(dir.path(), &sampling, Shard::UNSHARDED, small_batches());
    let file = std::fs::File::open(dir.path().join("grasps.parquet")).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let meta = builder.metadata();
    let total = sampling.pose_count() as usize;
    assert_eq!(meta.num_row_groups(), total.div_ceil(500));
    let rg = meta.row_group(0);
    assert_eq!(rg.num_rows(), 500);
    for column in rg.columns() {
        assert!(
            matches!(column.compression(), Compression::ZSTD(_)),
            "{column:?}"
        );
        let root = column.column_path().parts()[0].as_str();
        let encodings: Vec<Encoding> = column.encodings().collect();
        let split = encodings.contains(&Encoding::BYTE_STREAM_SPLIT);
        let high_cardinality = ["q", "manipulability", "pos_err", "rot_err"];
        assert_eq!(
            split,
            high_cardinality.contains(&root),
            "{root}: {encodings:?}"
        );
    }
    // The reader hands out bounded batches.
    let table = TableReader::open(dir.path()).unwrap();
    for batch in table.batches(FileKind::Grasps) {
        assert!(batch.unwrap().num_rows() <= graspmap_table::read::READ_BATCH_ROWS);
    }
}

#[test]
fn nothing_appears_under_a_final_name_before_finish() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    let mut writer = TableWriter::create(
        dir.path(),
        meta(&sampling, Shard::UNSHARDED),
        small_batches(),
    )
    .unwrap();
    let rows = expected_rows(&sampling, Shard::UNSHARDED);
    let total = rows.len();
    for (i, row) in rows.into_iter().enumerate() {
        writer.push(row).unwrap();
        if i % 300 == 0 || i + 1 == total {
            let present = names(dir.path());
            assert_eq!(present.len(), 3, "{present:?}");
            assert!(
                present
                    .iter()
                    .all(|n| n.starts_with('.') && n.ends_with(".tmp")),
                "{present:?}"
            );
            assert!(
                graspmap_table::scan_dir(dir.path()).is_err(),
                "not a table yet"
            );
        }
    }
    writer.finish(run_info()).unwrap();
    let present = names(dir.path());
    assert!(
        present.iter().all(|n| !n.starts_with('.')),
        "temp files left: {present:?}"
    );
    assert_eq!(present.len(), 4);
}

#[test]
fn dropping_an_unfinished_writer_leaves_nothing() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    let mut writer = TableWriter::create(
        dir.path(),
        meta(&sampling, Shard::UNSHARDED),
        small_batches(),
    )
    .unwrap();
    for row in expected_rows(&sampling, Shard::UNSHARDED)
        .into_iter()
        .take(1000)
    {
        writer.push(row).unwrap();
    }
    assert!(!names(dir.path()).is_empty());
    drop(writer);
    assert_eq!(names(dir.path()), Vec::<String>::new());
}

#[test]
fn finishing_early_fails_and_cleans_up() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    let mut writer = TableWriter::create(
        dir.path(),
        meta(&sampling, Shard::UNSHARDED),
        small_batches(),
    )
    .unwrap();
    for row in expected_rows(&sampling, Shard::UNSHARDED)
        .into_iter()
        .take(100)
    {
        writer.push(row).unwrap();
    }
    let err = writer.finish(run_info()).unwrap_err();
    assert!(
        matches!(err, WriteError::Incomplete { next: (1, 28), .. }),
        "72 orientations per node: row 100 is (1, 28): {err}"
    );
    assert_eq!(names(dir.path()), Vec::<String>::new());
}

#[test]
fn out_of_order_and_invalid_rows_are_refused_without_side_effects() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    let mut writer = TableWriter::create(
        dir.path(),
        meta(&sampling, Shard::UNSHARDED),
        small_batches(),
    )
    .unwrap();
    let rows = expected_rows(&sampling, Shard::UNSHARDED);
    let err = writer.push(rows[1].clone()).unwrap_err();
    assert!(
        matches!(
            err,
            WriteError::OutOfOrder {
                expected: Some((0, 0)),
                found: (0, 1)
            }
        ),
        "{err}"
    );
    let mut bad = rows[0].clone();
    bad.position[2] += 0.01;
    let err = writer.push(bad).unwrap_err();
    assert!(
        matches!(&err, WriteError::Row(e) if e.column == "z"),
        "{err}"
    );
    let bad = GraspRow {
        q: Some(vec![0.0; N_JOINTS + 1]),
        status: Status::Reached,
        strategy: Some("straight_line".into()),
        manipulability: Some(0.1),
        pos_err: Some(0.0),
        rot_err: Some(0.0),
        ..rows[0].clone()
    };
    let err = writer.push(bad).unwrap_err();
    assert!(
        matches!(&err, WriteError::Row(e) if e.column == "q"),
        "{err}"
    );
    assert_eq!(writer.next_target(), Some((0, 0)));
    for row in rows {
        writer.push(row).unwrap();
    }
    assert_eq!(writer.next_target(), None);
    let extra = GraspRow::out_of_reach(&sampling.pose(0, 0).unwrap());
    assert!(matches!(
        writer.push(extra),
        Err(WriteError::OutOfOrder { expected: None, .. })
    ));
    let mut info = run_info();
    info.joints.pop();
    let err = writer.finish(info).unwrap_err();
    assert!(matches!(err, WriteError::JointsMismatch { .. }), "{err}");
    assert_eq!(names(dir.path()), Vec::<String>::new());
}

#[test]
fn record_batches_can_be_pushed_directly() {
    let sampling = paper_sampling();
    let src = tempfile::tempdir().unwrap();
    write_run(src.path(), &sampling, Shard::UNSHARDED, small_batches());
    let table = TableReader::open(src.path()).unwrap();
    let dst = tempfile::tempdir().unwrap();
    let mut writer = TableWriter::create(
        dst.path(),
        meta(&sampling, Shard::UNSHARDED),
        WriterOptions::default(),
    )
    .unwrap();
    for batch in table.batches(FileKind::Grasps) {
        writer.push_batch(&batch.unwrap()).unwrap();
    }
    writer.finish(run_info()).unwrap();
    let copy = TableReader::open(dst.path()).unwrap();
    let a: Vec<GraspRow> = table.grasps().collect::<Result<_, _>>().unwrap();
    let b: Vec<GraspRow> = copy.grasps().collect::<Result<_, _>>().unwrap();
    assert_eq!(a, b);
    let nodes_a: Vec<_> = table.nodes().collect::<Result<_, _>>().unwrap();
    let nodes_b: Vec<_> = copy.nodes().collect::<Result<_, _>>().unwrap();
    assert_eq!(nodes_a, nodes_b);
}

#[test]
fn single_files_open_with_their_metadata() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(dir.path(), &sampling, Shard::UNSHARDED, small_batches());
    let file = open_file(&dir.path().join("nodes.parquet"), FileKind::Nodes).unwrap();
    assert_eq!(file.meta.shard, Shard::UNSHARDED);
    assert_eq!(file.meta.expected_table_id(), file.meta.table_id);
    let rows: usize = file.batches.map(|b| b.unwrap().num_rows()).sum();
    assert_eq!(rows as u64, sampling.node_count());
    // Opening a file as the wrong kind is a schema mismatch naming a column.
    let err = open_file(&dir.path().join("nodes.parquet"), FileKind::Grasps).unwrap_err();
    assert!(
        matches!(err, graspmap_table::ReadError::Schema { .. }),
        "{err}"
    );
}

#[test]
fn invalid_settings_and_shards_are_refused_before_any_file_is_created() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    let mut bad_shard = meta(&sampling, Shard::UNSHARDED);
    bad_shard.shard = Shard { index: 0, count: 2 };
    let err = TableWriter::create(dir.path(), bad_shard, WriterOptions::default()).unwrap_err();
    assert!(matches!(err, WriteError::Shard(_)), "{err}");
    let mut bad_sampling = meta(&sampling, Shard::UNSHARDED);
    bad_sampling.sampling.grid.r_step = -0.1;
    let err = TableWriter::create(dir.path(), bad_sampling, WriterOptions::default()).unwrap_err();
    assert!(err.to_string().contains("grid.r_step"), "{err}");
    assert_eq!(names(dir.path()), Vec::<String>::new());
}
