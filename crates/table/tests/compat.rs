//! Version and schema compatibility (spec §3, §10).

use std::sync::Arc;

use arrow_array::{ArrayRef, RecordBatch, cast::AsArray};
use arrow_schema::{DataType, Field, Schema};
use graspmap_table::read::open_file;
use graspmap_table::write::{FileWriter, StagedFile};
use graspmap_table::{
    FileKind, FormatVersion, ReadError, SchemaError, Shard, TableMeta, TableReader, WriterOptions,
};
use parquet::arrow::ArrowWriter;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use crate::util::*;

/// Rewrites `path` with `schema`/`columns` and the footer pairs of `meta`, as another tool would.
fn rewrite(path: &std::path::Path, schema: Schema, columns: Vec<ArrayRef>, meta: &TableMeta) {
    let kv = meta
        .to_key_values()
        .into_iter()
        .map(|(k, v)| KeyValue::new(k, v))
        .collect();
    let props = WriterProperties::builder()
        .set_key_value_metadata(Some(kv))
        .build();
    let schema = Arc::new(schema);
    let batch = RecordBatch::try_new(schema.clone(), columns).unwrap();
    let mut w =
        ArrowWriter::try_new(std::fs::File::create(path).unwrap(), schema, Some(props)).unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
}

fn read_all(path: &std::path::Path, kind: FileKind) -> RecordBatch {
    let file = open_file(path, kind).unwrap();
    let batches: Vec<RecordBatch> = file.batches.map(Result::unwrap).collect();
    arrow_select_concat(&batches)
}

fn arrow_select_concat(batches: &[RecordBatch]) -> RecordBatch {
    assert_eq!(batches.len(), 1, "small files read as one batch");
    batches[0].clone()
}

#[test]
fn unknown_major_version_is_refused_naming_both_versions() {
    let sampling = uniform_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(
        dir.path(),
        &sampling,
        Shard::UNSHARDED,
        WriterOptions::default(),
    );
    // Overwrite nodes.parquet with a file claiming version 3.0.
    let mut future = meta(&sampling, Shard::UNSHARDED);
    future.format_version = FormatVersion::new(3, 0);
    let path = dir.path().join("nodes.parquet");
    let writer =
        FileWriter::create(&path, FileKind::Nodes, &future, &WriterOptions::default()).unwrap();
    let staged: StagedFile = writer.close().unwrap();
    staged.commit().unwrap();

    let err = TableReader::open(dir.path()).unwrap_err();
    match &err {
        ReadError::UnsupportedVersion {
            path: p,
            found,
            supported,
        } => {
            assert_eq!(p, &path);
            assert_eq!(*found, FormatVersion::new(3, 0));
            assert_eq!(*supported, FormatVersion::CURRENT);
        }
        other => panic!("{other}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("3.0") && msg.contains("2.1") && msg.contains("nodes.parquet"),
        "{msg}"
    );
}

#[test]
fn newer_minor_version_with_an_extra_column_is_read() {
    let sampling = uniform_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(
        dir.path(),
        &sampling,
        Shard::UNSHARDED,
        WriterOptions::default(),
    );
    let path = dir.path().join("nodes.parquet");
    let batch = read_all(&path, FileKind::Nodes);
    let mut fields: Vec<Field> = batch
        .schema()
        .fields()
        .iter()
        .map(|f| f.as_ref().clone())
        .collect();
    let mut columns = batch.columns().to_vec();
    // A minor version this crate does not know yet.
    let next = FormatVersion::new(
        FormatVersion::CURRENT.major,
        FormatVersion::CURRENT.minor + 1,
    );
    fields.push(Field::new("added_in_next", DataType::Float64, true));
    columns.push(Arc::new(arrow_array::Float64Array::from(vec![
        None;
        batch
            .num_rows(
            )
    ])));
    let mut newer = meta(&sampling, Shard::UNSHARDED);
    newer.format_version = next;
    rewrite(&path, Schema::new(fields.clone()), columns.clone(), &newer);
    let n = TableReader::open(dir.path()).map(|t| t.nodes().count());
    assert!(
        matches!(n, Err(ReadError::TableMismatch { .. })),
        "{next} file beside {} files",
        FormatVersion::CURRENT
    );
    // Alone, the newer file opens and the extra column is ignored by decoding.
    let file = open_file(&path, FileKind::Nodes).unwrap();
    assert_eq!(file.meta.format_version, next);
    // The same extra column in a file claiming the current version is refused.
    rewrite(
        &path,
        Schema::new(fields),
        columns,
        &meta(&sampling, Shard::UNSHARDED),
    );
    let err = open_file(&path, FileKind::Nodes).unwrap_err();
    assert!(
        matches!(&err, ReadError::Schema { source: SchemaError::UnexpectedColumn { column, .. }, .. } if column == "added_in_next"),
        "{err}"
    );
}

#[test]
fn schema_mismatch_is_refused_naming_the_column() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(
        dir.path(),
        &sampling,
        Shard::UNSHARDED,
        WriterOptions::default(),
    );
    let path = dir.path().join("grasps.parquet");
    let batch = read_all(&path, FileKind::Grasps);
    let schema = batch.schema();
    let idx = schema.index_of("steps").unwrap();
    let mut fields: Vec<Field> = schema.fields().iter().map(|f| f.as_ref().clone()).collect();
    let mut columns = batch.columns().to_vec();
    fields[idx] = Field::new("steps", DataType::Int64, false);
    let steps: Vec<i64> = batch
        .column(idx)
        .as_primitive::<arrow_array::types::UInt32Type>()
        .values()
        .iter()
        .map(|v| i64::from(*v))
        .collect();
    columns[idx] = Arc::new(arrow_array::Int64Array::from(steps));
    rewrite(
        &path,
        Schema::new(fields),
        columns,
        &meta(&sampling, Shard::UNSHARDED),
    );
    let err = TableReader::open(dir.path()).unwrap_err();
    match &err {
        ReadError::Schema { source, .. } => assert_eq!(source.column(), "steps"),
        other => panic!("{other}"),
    }
    assert!(err.to_string().contains("\"steps\""), "{err}");
}

#[test]
fn polars_style_list_element_names_are_accepted() {
    let sampling = paper_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(
        dir.path(),
        &sampling,
        Shard::UNSHARDED,
        WriterOptions::default(),
    );
    let path = dir.path().join("grasps.parquet");
    let original = read_all(&path, FileKind::Grasps);
    let schema = original.schema();
    let idx = schema.index_of("q").unwrap();
    let q = original.column(idx).as_fixed_size_list().clone();
    let element = Arc::new(Field::new("element", DataType::Float64, true));
    let (_, size, values, nulls) = q.into_parts();
    let renamed =
        arrow_array::FixedSizeListArray::try_new(element.clone(), size, values, nulls).unwrap();
    let mut fields: Vec<Field> = schema.fields().iter().map(|f| f.as_ref().clone()).collect();
    fields[idx] = Field::new("q", DataType::FixedSizeList(element, size), true);
    let mut columns = original.columns().to_vec();
    columns[idx] = Arc::new(renamed);
    rewrite(
        &path,
        Schema::new(fields),
        columns,
        &meta(&sampling, Shard::UNSHARDED),
    );
    let file = open_file(&path, FileKind::Grasps).unwrap();
    let batch: Vec<RecordBatch> = file.batches.map(Result::unwrap).collect();
    let DataType::FixedSizeList(child, _) = batch[0].schema().field(idx).data_type().clone() else {
        panic!()
    };
    assert_eq!(
        child.name(),
        "element",
        "the rewrite really renamed the element"
    );
    let table = TableReader::open(dir.path()).unwrap();
    let rows: Vec<_> = table.grasps().collect::<Result<_, _>>().unwrap();
    assert_eq!(rows, expected_rows(&sampling, Shard::UNSHARDED));
}

#[test]
fn missing_metadata_key_is_named() {
    let sampling = uniform_sampling();
    let dir = tempfile::tempdir().unwrap();
    write_run(
        dir.path(),
        &sampling,
        Shard::UNSHARDED,
        WriterOptions::default(),
    );
    let path = dir.path().join("nodes.parquet");
    let batch = read_all(&path, FileKind::Nodes);
    let schema = batch.schema().as_ref().clone();
    // Write without any graspmap keys.
    let mut w = ArrowWriter::try_new(
        std::fs::File::create(&path).unwrap(),
        Arc::new(schema),
        None,
    )
    .unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
    let err = TableReader::open(dir.path()).unwrap_err();
    assert!(matches!(&err, ReadError::Meta { .. }), "{err}");
    assert!(err.to_string().contains("graspmap.format_version"), "{err}");
}
