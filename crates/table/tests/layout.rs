//! Sharded runs: file names, equivalence with an unsharded run, completeness checks.

use graspmap_table::{
    FileKind, GraspRow, LayoutError, Manifest, ReadError, Shard, TableReader, WriterOptions,
    finalize_sharded, layout::PartFile, layout::file_name,
};

use crate::util::*;

fn rows_of(dir: &std::path::Path) -> Vec<GraspRow> {
    TableReader::open(dir)
        .unwrap()
        .grasps()
        .collect::<Result<_, _>>()
        .unwrap()
}

#[test]
fn sharded_run_reads_as_the_same_rows_as_a_single_run() {
    let sampling = paper_sampling();
    let single = tempfile::tempdir().unwrap();
    write_run(
        single.path(),
        &sampling,
        Shard::UNSHARDED,
        WriterOptions::default(),
    );
    let sharded = tempfile::tempdir().unwrap();
    // Parts written out of order, as independent jobs would.
    for k in [3, 1, 2] {
        let m = write_run(
            sharded.path(),
            &sampling,
            Shard::new(k, 3).unwrap(),
            WriterOptions::default(),
        );
        assert_eq!(m.shards.parts.len(), 1);
        assert_eq!(m.shards.parts[0].node_end - m.shards.parts[0].node_start, 8);
    }
    assert_eq!(rows_of(sharded.path()), rows_of(single.path()));
    let a = TableReader::open(single.path()).unwrap();
    let b = TableReader::open(sharded.path()).unwrap();
    assert_eq!(
        a.meta(),
        b.meta(),
        "same table id and settings, shard aside"
    );
    let nodes_a: Vec<_> = a.nodes().collect::<Result<_, _>>().unwrap();
    let nodes_b: Vec<_> = b.nodes().collect::<Result<_, _>>().unwrap();
    assert_eq!(nodes_a, nodes_b);
    let betas_a: Vec<_> = a.beta_ranges().collect::<Result<_, _>>().unwrap();
    let betas_b: Vec<_> = b.beta_ranges().collect::<Result<_, _>>().unwrap();
    assert_eq!(betas_a, betas_b);
    assert_eq!(b.listing().parquet_files(FileKind::Grasps).len(), 3);

    // The merged manifest equals the single run's in everything but timing and layout.
    let merged = finalize_sharded(sharded.path()).unwrap();
    assert!(sharded.path().join("manifest.json").exists());
    let single_manifest = a.manifest().unwrap();
    assert_eq!(merged.counts, single_manifest.counts);
    assert_eq!(merged.table_id, single_manifest.table_id);
    assert_eq!(merged.shards.count, 3);
    assert_eq!(merged.wall_time_s, 3.0 * run_info().wall_time_s);
    assert_eq!(b.manifest().unwrap(), merged);
    assert_eq!(
        Manifest::read(&sharded.path().join("manifest.json")).unwrap(),
        merged
    );
    // A finalized directory still opens.
    assert_eq!(rows_of(sharded.path()).len() as u64, sampling.pose_count());
}

#[test]
fn more_shards_than_nodes_gives_empty_parts() {
    let sampling = uniform_sampling();
    let dir = tempfile::tempdir().unwrap();
    let n = 30; // 24 nodes
    for k in 1..=n {
        write_run(
            dir.path(),
            &sampling,
            Shard::new(k, n).unwrap(),
            WriterOptions::default(),
        );
    }
    assert!(dir.path().join("grasps-01-of-30.parquet").exists());
    assert_eq!(
        rows_of(dir.path()),
        expected_rows(&sampling, Shard::UNSHARDED)
    );
}

#[test]
fn a_missing_part_is_named_and_refused() {
    let sampling = uniform_sampling();
    let dir = tempfile::tempdir().unwrap();
    for k in [1, 2, 4] {
        write_run(
            dir.path(),
            &sampling,
            Shard::new(k, 4).unwrap(),
            WriterOptions::default(),
        );
    }
    let err = TableReader::open(dir.path()).unwrap_err();
    let ReadError::Layout(LayoutError::Incomplete { missing, .. }) = &err else {
        panic!("{err}")
    };
    assert_eq!(
        missing,
        &[
            "grasps-3-of-4.parquet",
            "nodes-3-of-4.parquet",
            "beta_ranges-3-of-4.parquet",
            "manifest-3-of-4.json"
        ]
    );
    assert!(finalize_sharded(dir.path()).is_err());
    assert!(!dir.path().join("manifest.json").exists());
}

#[test]
fn a_part_without_its_manifest_is_not_committed() {
    let sampling = uniform_sampling();
    let dir = tempfile::tempdir().unwrap();
    for k in 1..=2 {
        write_run(
            dir.path(),
            &sampling,
            Shard::new(k, 2).unwrap(),
            WriterOptions::default(),
        );
    }
    std::fs::remove_file(dir.path().join("manifest-2-of-2.json")).unwrap();
    assert!(matches!(
        TableReader::open(dir.path()),
        Err(ReadError::Layout(LayoutError::Incomplete { .. }))
    ));
}

#[test]
fn a_duplicate_part_is_refused() {
    let sampling = uniform_sampling();
    let dir = tempfile::tempdir().unwrap();
    for k in 1..=2 {
        write_run(
            dir.path(),
            &sampling,
            Shard::new(k, 2).unwrap(),
            WriterOptions::default(),
        );
    }
    std::fs::copy(
        dir.path().join("grasps-1-of-2.parquet"),
        dir.path().join("grasps-01-of-2.parquet"),
    )
    .unwrap();
    assert!(matches!(
        TableReader::open(dir.path()),
        Err(ReadError::Layout(LayoutError::Duplicate { .. }))
    ));
}

#[test]
fn a_renamed_part_is_caught_by_its_shard_metadata() {
    let sampling = uniform_sampling();
    let dir = tempfile::tempdir().unwrap();
    for k in 1..=2 {
        write_run(
            dir.path(),
            &sampling,
            Shard::new(k, 2).unwrap(),
            WriterOptions::default(),
        );
    }
    let p = |k| {
        dir.path().join(file_name(
            PartFile::Parquet(FileKind::Nodes),
            Shard::new(k, 2).unwrap(),
        ))
    };
    let tmp = dir.path().join("swap");
    std::fs::rename(p(1), &tmp).unwrap();
    std::fs::rename(p(2), p(1)).unwrap();
    std::fs::rename(&tmp, p(2)).unwrap();
    let err = TableReader::open(dir.path()).unwrap_err();
    assert!(
        matches!(&err, ReadError::ShardMismatch { found, expected, .. }
            if found.index == 2 && expected.index == 1),
        "{err}"
    );
}

#[test]
fn parts_of_different_tables_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    write_run(
        dir.path(),
        &uniform_sampling(),
        Shard::new(1, 2).unwrap(),
        WriterOptions::default(),
    );
    let mut other = uniform_sampling();
    other.grid.centre = [0.0, 0.0, 0.3];
    write_run(
        dir.path(),
        &other,
        Shard::new(2, 2).unwrap(),
        WriterOptions::default(),
    );
    let err = TableReader::open(dir.path()).unwrap_err();
    assert!(matches!(err, ReadError::TableMismatch { .. }), "{err}");
    assert!(finalize_sharded(dir.path()).is_err());
}
