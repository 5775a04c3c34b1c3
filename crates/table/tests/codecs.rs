//! Codecs and projections (spec §5, §10 rule 5): a table rewritten by another tool with another
//! codec, its `graspmap.*` metadata kept, reads as the same table; a projection reads the same
//! values as a full read.

use arrow_array::RecordBatch;
use graspmap_table::read::{GraspColumns, open_file};
use graspmap_table::schema::col;
use graspmap_table::{FileKind, ReadError, Shard, TableReader, WriterOptions};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, GzipLevel, ZstdLevel};
use parquet::file::properties::WriterProperties;

use crate::util::*;

/// Rewrites every Parquet file of `dir` with `codec`, keeping its schema and key-value pairs, as
/// pyarrow's `pq.write_table(pq.read_table(f), f, compression=...)` does.
fn recompress(dir: &std::path::Path, codec: Compression) {
    for kind in FileKind::ALL {
        let path = dir.join(format!("{}.parquet", kind.stem()));
        let file = open_file(&path, kind).unwrap();
        let kv: Vec<_> = file
            .meta
            .to_key_values()
            .into_iter()
            .map(|(k, v)| parquet::file::metadata::KeyValue::new(k, v))
            .collect();
        let batches: Vec<RecordBatch> = file.batches.map(Result::unwrap).collect();
        let schema = batches[0].schema();
        let props = WriterProperties::builder()
            .set_compression(codec)
            .set_key_value_metadata(Some(kv))
            .build();
        let mut w =
            ArrowWriter::try_new(std::fs::File::create(&path).unwrap(), schema, Some(props))
                .unwrap();
        for b in &batches {
            w.write(b).unwrap();
        }
        w.close().unwrap();
    }
}

/// The codec of the first column chunk of `path`.
fn codec_of(path: &std::path::Path) -> Compression {
    use parquet::file::reader::FileReader;
    let reader =
        parquet::file::reader::SerializedFileReader::new(std::fs::File::open(path).unwrap())
            .unwrap();
    reader.metadata().row_group(0).column(0).compression()
}

#[test]
fn every_codec_of_common_writers_reads_as_the_same_table() {
    let sampling = paper_sampling();
    let codecs = [
        Compression::SNAPPY,
        Compression::GZIP(GzipLevel::default()),
        Compression::LZ4_RAW,
        Compression::LZ4,
        Compression::ZSTD(ZstdLevel::try_new(3).unwrap()),
        Compression::UNCOMPRESSED,
    ];
    let expected = expected_rows(&sampling, Shard::UNSHARDED);
    for codec in codecs {
        let dir = tempfile::tempdir().unwrap();
        write_run(
            dir.path(),
            &sampling,
            Shard::UNSHARDED,
            WriterOptions::default(),
        );
        recompress(dir.path(), codec);
        let grasps = dir.path().join("grasps.parquet");
        // The footer records the codec, not its level.
        assert_eq!(
            std::mem::discriminant(&codec_of(&grasps)),
            std::mem::discriminant(&codec),
            "the rewrite used {codec:?}"
        );
        let reader = TableReader::open(dir.path()).unwrap_or_else(|e| panic!("{codec:?}: {e}"));
        let rows: Vec<_> = reader.grasps().map(Result::unwrap).collect();
        assert_eq!(rows, expected, "{codec:?}");
        assert_eq!(
            reader.nodes().count() as u64,
            sampling.node_count(),
            "{codec:?}"
        );
    }
}

#[test]
fn a_projection_reads_the_values_of_a_full_read() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(
        dir.path(),
        &sampling,
        Shard::UNSHARDED,
        WriterOptions::default(),
    );
    let reader = TableReader::open(dir.path()).unwrap();
    let n_joints = reader.meta().n_joints();
    let full: Vec<_> = reader.grasps().map(Result::unwrap).collect();
    let mut seen = Vec::new();
    for batch in reader
        .projected(
            FileKind::Grasps,
            &[col::Q, col::NODE_ID, col::ORIENT_ID, col::REACHABLE],
        )
        .unwrap()
    {
        let batch = batch.unwrap();
        // File order, whatever the order asked for.
        let names: Vec<String> = batch
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        assert_eq!(names, ["node_id", "orient_id", "reachable", "q"]);
        let c = GraspColumns::new(&batch, n_joints);
        let (node, orient, reach, q) = (
            c.node_id().unwrap(),
            c.orient_id().unwrap(),
            c.reachable().unwrap(),
            c.q().unwrap(),
        );
        for i in 0..c.len() {
            seen.push((
                node[i],
                orient[i],
                reach.value(i),
                q.get(i).map(<[f64]>::to_vec),
            ));
        }
    }
    let want: Vec<_> = full
        .iter()
        .map(|r| (r.node_id, r.orient_id, r.reachable(), r.q.clone()))
        .collect();
    assert_eq!(seen, want);
    assert!(want.iter().any(|w| w.3.is_some()) && want.iter().any(|w| w.3.is_none()));
}

#[test]
fn a_projection_of_an_unknown_column_is_refused() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(
        dir.path(),
        &sampling,
        Shard::UNSHARDED,
        WriterOptions::default(),
    );
    let reader = TableReader::open(dir.path()).unwrap();
    let err = reader
        .projected(FileKind::Nodes, &[col::NODE_ID, col::Q])
        .unwrap_err();
    assert!(
        matches!(&err, ReadError::UnknownColumn { column, .. } if column == "q"),
        "{err}"
    );
    // A column missing from a projected batch is a typed error naming it.
    let batch = reader
        .projected(FileKind::Grasps, &[col::NODE_ID])
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    let e = GraspColumns::new(&batch, reader.meta().n_joints())
        .q()
        .unwrap_err();
    assert_eq!(e.column, "q");
}
