//! Streaming, atomic Parquet writers (spec §4, §5).
//!
//! * [`TableWriter`] writes one run (a whole table or one shard): the caller pushes
//!   [`GraspRow`]s (or Arrow record batches of the `grasps` schema) in `(node_id, orient_id)`
//!   order; the writer checks every row, derives `nodes` and `beta_ranges` itself, flushes rows in
//!   batches and row groups so memory stays bounded, and on [`TableWriter::finish`] renames the
//!   three files into place and writes the manifest last.
//! * [`FileWriter`] is the single-file layer below it: the file is written under a hidden
//!   temporary name in the target directory and renamed only by [`StagedFile::commit`]; dropping
//!   an unfinished writer removes the temporary file.
//!
//! Encoding (spec §5): ZSTD level 1; dictionary encoding for low-cardinality columns;
//! `BYTE_STREAM_SPLIT` without dictionary for the high-cardinality float columns.

use std::fs::File;
use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use arrow_array::builder::{
    BooleanBuilder, FixedSizeListBuilder, Float64Builder, StringBuilder, UInt32Builder,
};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::ArrowError;
use parquet::arrow::{ArrowSchemaConverter, ArrowWriter};
use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use crate::beta::node_beta_ranges;
use crate::layout::{PartFile, Shard, ShardError, file_name};
use crate::manifest::{Manifest, PartInfo, RunInfo};
use crate::meta::TableMeta;
use crate::rows::{BetaRangeRow, GraspRow, NodeRow, NodeSummary, RowError};
use crate::sampling::SamplingError;
use crate::schema::{FileKind, SchemaError, col};

/// Tuning of the writers. The defaults follow spec §5.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WriterOptions {
    /// Rows buffered as structs before they are encoded into an Arrow batch. Default 8192.
    pub batch_rows: usize,
    /// Largest row group (rows). Default 131 072. The Parquet writer holds about one row group
    /// of encoded data in memory.
    pub row_group_rows: usize,
    /// ZSTD level. Default 1.
    pub zstd_level: i32,
    /// Write the high-cardinality float columns with `BYTE_STREAM_SPLIT` and no dictionary
    /// (default `true`); `false` leaves Parquet's defaults (dictionary, falling back to plain).
    pub byte_stream_split: bool,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            batch_rows: 8192,
            row_group_rows: 131_072,
            zstd_level: 1,
            byte_stream_split: true,
        }
    }
}

/// The float columns with nearly unique values, written with `BYTE_STREAM_SPLIT` (spec §5). The
/// target quaternions repeat (per pan and orientation in the paper scheme, per orientation in the
/// uniform one), so they keep dictionary encoding.
const SPLIT_COLUMNS: [&str; 4] = [col::Q, col::MANIPULABILITY, col::POS_ERR, col::ROT_ERR];

fn writer_properties(
    kind: FileKind,
    schema: &arrow_schema::Schema,
    meta: &TableMeta,
    options: &WriterOptions,
) -> Result<WriterProperties, ParquetError> {
    let level = ZstdLevel::try_new(options.zstd_level)?;
    let kv = meta
        .to_key_values()
        .into_iter()
        .map(|(k, v)| KeyValue::new(k, v))
        .collect();
    let mut props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(level))
        .set_max_row_group_row_count(Some(options.row_group_rows.max(1)))
        .set_key_value_metadata(Some(kv));
    if options.byte_stream_split && kind == FileKind::Grasps {
        let descr = ArrowSchemaConverter::new().convert(schema)?;
        for leaf in descr.columns() {
            let root = leaf.path().parts().first().map(String::as_str);
            if root.is_some_and(|r| SPLIT_COLUMNS.contains(&r)) {
                props = props
                    .set_column_dictionary_enabled(leaf.path().clone(), false)
                    .set_column_encoding(leaf.path().clone(), Encoding::BYTE_STREAM_SPLIT);
            }
        }
    }
    Ok(props.build())
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A hidden temporary file beside its final path; removed on drop unless committed.
#[derive(Debug)]
struct TempPath {
    temp: PathBuf,
    target: PathBuf,
    armed: bool,
}

impl TempPath {
    /// Creates `.<name>.<pid>-<n>.tmp` next to `target` (spec §4).
    fn create(target: &Path) -> Result<(TempPath, File), WriteError> {
        let io = |source| WriteError::Io {
            path: target.to_path_buf(),
            source,
        };
        let name = target
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| io(std::io::Error::other("target has no UTF-8 file name")))?;
        let dir = target.parent().unwrap_or(Path::new("."));
        loop {
            let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
            let temp = dir.join(format!(".{name}.{}-{n}.tmp", std::process::id()));
            match File::options().write(true).create_new(true).open(&temp) {
                Ok(file) => {
                    return Ok((
                        TempPath {
                            temp,
                            target: target.to_path_buf(),
                            armed: true,
                        },
                        file,
                    ));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(io(e)),
            }
        }
    }

    /// Renames the temporary file to its target (replacing an existing file).
    fn commit(mut self) -> Result<PathBuf, WriteError> {
        std::fs::rename(&self.temp, &self.target).map_err(|source| WriteError::Io {
            path: self.target.clone(),
            source,
        })?;
        self.armed = false;
        if let Some(dir) = self.target.parent() {
            // Make the rename durable where the platform allows opening a directory.
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(self.target.clone())
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        if self.armed {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Writes `bytes` to `path` atomically: a hidden temporary file in the same directory, synced,
/// then renamed over `path`.
///
/// # Errors
///
/// [`WriteError::Io`] with the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let (temp, mut file) = TempPath::create(path)?;
    let io = |source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    };
    file.write_all(bytes).map_err(io)?;
    file.sync_all().map_err(io)?;
    drop(file);
    temp.commit().map(|_| ())
}

/// One Parquet file being written under a temporary name (spec §4, §5).
///
/// ```
/// use graspmap_table::write::{FileWriter, WriterOptions};
/// use graspmap_table::{FileKind, RunInputs, Shard, TableMeta};
/// # let sampling = serde_json::from_str(r#"{"grid": {"r_min": 0.5, "r_max": 0.5, "r_step": 0.1,
/// #     "pan_step_deg": 90, "tilt_min_deg": 0, "tilt_max_deg": 0, "tilt_step_deg": 10}}"#).unwrap();
/// # let meta = || TableMeta::new(RunInputs {
/// #     robot: "arm", urdf: b"<robot/>", robot_toml: b"", generator_version: "doc 0",
/// #     sampling, solver: serde_json::json!({}), joint_names: vec!["j1".into()],
/// #     shard: Shard::UNSHARDED,
/// #     robot_files: vec![],
/// # }).unwrap();
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("nodes.parquet");
/// let writer = FileWriter::create(&path, FileKind::Nodes, &meta(), &WriterOptions::default()).unwrap();
/// assert!(!path.exists(), "only a hidden temporary file exists until commit");
/// let staged = writer.close().unwrap();
/// staged.commit().unwrap();
/// assert!(path.exists());
/// ```
pub struct FileWriter {
    writer: Option<ArrowWriter<File>>,
    temp: TempPath,
    schema: arrow_schema::SchemaRef,
    rows: u64,
}

impl std::fmt::Debug for FileWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FileWriter")
            .field("target", &self.temp.target)
            .field("temp", &self.temp.temp)
            .field("rows", &self.rows)
            .finish()
    }
}

impl FileWriter {
    /// Starts writing a file of `kind` that will be renamed to `path` on commit, with the
    /// key-value metadata of `meta` (spec §6) and the schema of spec §7.
    ///
    /// # Errors
    ///
    /// [`WriteError::Io`] when the temporary file cannot be created, [`WriteError::Parquet`] when
    /// the writer cannot be set up.
    pub fn create(
        path: &Path,
        kind: FileKind,
        meta: &TableMeta,
        options: &WriterOptions,
    ) -> Result<FileWriter, WriteError> {
        let schema = kind.schema(meta.n_joints());
        let props = writer_properties(kind, &schema, meta, options).map_err(|source| {
            WriteError::Parquet {
                path: path.to_path_buf(),
                source,
            }
        })?;
        let (temp, file) = TempPath::create(path)?;
        let writer = ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(|source| {
            WriteError::Parquet {
                path: path.to_path_buf(),
                source,
            }
        })?;
        Ok(FileWriter {
            writer: Some(writer),
            temp,
            schema,
            rows: 0,
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.temp.target
    }

    /// The path of the temporary file being written.
    pub fn temp_path(&self) -> &Path {
        &self.temp.temp
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Appends a batch. Its schema must equal the file's (spec §7), metadata aside.
    ///
    /// # Errors
    ///
    /// [`WriteError::BatchSchema`] for another schema, [`WriteError::Parquet`] when encoding or
    /// writing fails.
    pub fn write(&mut self, batch: &RecordBatch) -> Result<(), WriteError> {
        if batch.schema().fields() != self.schema.fields() {
            return Err(WriteError::BatchSchema {
                path: self.temp.target.clone(),
                expected: format!("{:?}", self.schema.fields()),
                found: format!("{:?}", batch.schema().fields()),
            });
        }
        let writer = self.writer.as_mut().expect("writer present until close");
        writer.write(batch).map_err(|source| WriteError::Parquet {
            path: self.temp.target.clone(),
            source,
        })?;
        self.rows += batch.num_rows() as u64;
        Ok(())
    }

    /// Writes the footer and syncs the temporary file. The result still has to be committed.
    ///
    /// # Errors
    ///
    /// [`WriteError::Parquet`] or [`WriteError::Io`]; the temporary file is removed.
    pub fn close(mut self) -> Result<StagedFile, WriteError> {
        let writer = self.writer.take().expect("writer present until close");
        let file = writer.into_inner().map_err(|source| WriteError::Parquet {
            path: self.temp.target.clone(),
            source,
        })?;
        file.sync_all().map_err(|source| WriteError::Io {
            path: self.temp.target.clone(),
            source,
        })?;
        let FileWriter { temp, rows, .. } = self;
        Ok(StagedFile { temp, rows })
    }
}

/// A complete file under its temporary name, waiting for [`StagedFile::commit`]. Dropping it
/// removes the temporary file.
#[derive(Debug)]
pub struct StagedFile {
    temp: TempPath,
    rows: u64,
}

impl StagedFile {
    /// Rows in the file.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Atomically renames the file to its final path (replacing an existing file) and returns
    /// that path.
    ///
    /// # Errors
    ///
    /// [`WriteError::Io`] when the rename fails; the temporary file is then removed.
    pub fn commit(self) -> Result<PathBuf, WriteError> {
        self.temp.commit()
    }
}

/// Encodes `grasps` rows as a record batch of the spec §7.1 schema. Rows are not checked here.
///
/// # Errors
///
/// [`ArrowError`] when a `q` has another length than `n_joints`.
pub fn grasps_batch(rows: &[GraspRow], n_joints: usize) -> Result<RecordBatch, ArrowError> {
    let n = rows.len();
    let u32s = |f: fn(&GraspRow) -> u32| -> ArrayRef {
        let mut b = UInt32Builder::with_capacity(n);
        rows.iter().for_each(|r| b.append_value(f(r)));
        Arc::new(b.finish())
    };
    let f64s = |f: fn(&GraspRow) -> f64| -> ArrayRef {
        let mut b = Float64Builder::with_capacity(n);
        rows.iter().for_each(|r| b.append_value(f(r)));
        Arc::new(b.finish())
    };
    let opt_f64s = |f: fn(&GraspRow) -> Option<f64>| -> ArrayRef {
        let mut b = Float64Builder::with_capacity(n);
        rows.iter().for_each(|r| b.append_option(f(r)));
        Arc::new(b.finish())
    };
    let bools = |f: fn(&GraspRow) -> bool| -> ArrayRef {
        let mut b = BooleanBuilder::with_capacity(n);
        rows.iter().for_each(|r| b.append_value(f(r)));
        Arc::new(b.finish())
    };
    let mut status = StringBuilder::with_capacity(n, n * 8);
    let mut strategy = StringBuilder::with_capacity(n, n * 8);
    for r in rows {
        status.append_value(r.status.as_str());
        strategy.append_option(r.strategy.as_deref());
    }
    let schema = FileKind::Grasps.schema(n_joints);
    let element = match schema
        .field_with_name(col::Q)
        .map(|f| f.data_type().clone())
    {
        Ok(arrow_schema::DataType::FixedSizeList(element, _)) => element,
        _ => unreachable!("the grasps schema has a fixed-size list q"),
    };
    let len = i32::try_from(n_joints)
        .map_err(|_| ArrowError::InvalidArgumentError(format!("{n_joints} joints")))?;
    let mut q =
        FixedSizeListBuilder::with_capacity(Float64Builder::with_capacity(n * n_joints), len, n)
            .with_field(element);
    for r in rows {
        match &r.q {
            Some(values) if values.len() == n_joints => {
                q.values().append_slice(values);
                q.append(true);
            }
            Some(values) => {
                return Err(ArrowError::InvalidArgumentError(format!(
                    "row ({}, {}): q has {} values, expected {n_joints}",
                    r.node_id,
                    r.orient_id,
                    values.len()
                )));
            }
            None => {
                for _ in 0..n_joints {
                    q.values().append_null();
                }
                q.append(false);
            }
        }
    }
    let columns: Vec<ArrayRef> = vec![
        u32s(|r| r.node_id),
        u32s(|r| r.orient_id),
        f64s(|r| r.position[0]),
        f64s(|r| r.position[1]),
        f64s(|r| r.position[2]),
        f64s(|r| r.r),
        f64s(|r| r.pan),
        f64s(|r| r.tilt),
        opt_f64s(|r| r.alpha),
        opt_f64s(|r| r.beta),
        f64s(|r| r.rotation.x),
        f64s(|r| r.rotation.y),
        f64s(|r| r.rotation.z),
        f64s(|r| r.rotation.w),
        bools(GraspRow::reachable),
        Arc::new(status.finish()),
        Arc::new(strategy.finish()),
        Arc::new(q.finish()),
        opt_f64s(|r| r.manipulability),
        opt_f64s(|r| r.pos_err),
        opt_f64s(|r| r.rot_err),
        u32s(|r| r.steps),
        bools(|r| r.recovered),
    ];
    RecordBatch::try_new(schema, columns)
}

/// Encodes `nodes` rows as a record batch of the spec §7.2 schema.
pub fn nodes_batch(rows: &[NodeRow]) -> RecordBatch {
    let u32s = |f: fn(&NodeRow) -> u32| -> ArrayRef {
        Arc::new(rows.iter().map(f).collect::<arrow_array::UInt32Array>())
    };
    let f64s = |f: fn(&NodeRow) -> f64| -> ArrayRef {
        Arc::new(rows.iter().map(f).collect::<arrow_array::Float64Array>())
    };
    let columns: Vec<ArrayRef> = vec![
        u32s(|r| r.node_id),
        f64s(|r| r.position[0]),
        f64s(|r| r.position[1]),
        f64s(|r| r.position[2]),
        f64s(|r| r.r),
        f64s(|r| r.pan),
        f64s(|r| r.tilt),
        u32s(|r| r.orientations_tried),
        u32s(|r| r.reachable_count),
        f64s(|r| r.reachability_index),
        Arc::new(
            rows.iter()
                .map(|r| r.max_manipulability)
                .collect::<arrow_array::Float64Array>(),
        ),
        Arc::new(
            rows.iter()
                .map(|r| Some(r.skipped_unreachable))
                .collect::<arrow_array::BooleanArray>(),
        ),
    ];
    RecordBatch::try_new(FileKind::Nodes.schema(0), columns)
        .expect("nodes columns match the nodes schema")
}

/// Encodes `beta_ranges` rows as a record batch of the spec §7.3 schema.
pub fn beta_ranges_batch(rows: &[BetaRangeRow]) -> RecordBatch {
    let f64s = |f: fn(&BetaRangeRow) -> f64| -> ArrayRef {
        Arc::new(rows.iter().map(f).collect::<arrow_array::Float64Array>())
    };
    let columns: Vec<ArrayRef> = vec![
        Arc::new(
            rows.iter()
                .map(|r| r.node_id)
                .collect::<arrow_array::UInt32Array>(),
        ),
        f64s(|r| r.position[0]),
        f64s(|r| r.position[1]),
        f64s(|r| r.position[2]),
        f64s(|r| r.alpha),
        f64s(|r| r.beta_min),
        f64s(|r| r.beta_max),
        Arc::new(
            rows.iter()
                .map(|r| r.run_length)
                .collect::<arrow_array::UInt32Array>(),
        ),
    ];
    RecordBatch::try_new(FileKind::BetaRanges.schema(0), columns)
        .expect("beta_ranges columns match the beta_ranges schema")
}

/// Writes one run of a table: `grasps`, `nodes`, `beta_ranges` and the manifest (spec §4).
///
/// Rows must be pushed in exactly the order of the part: node ids of the shard's node range
/// ascending, and for each node every `orient_id` from 0 to `n_orient − 1`. Each row is checked
/// against the null rules and the sampling settings (spec §7.1). Nothing appears under a final
/// name before [`TableWriter::finish`]; dropping the writer removes its temporary files.
///
/// See the crate documentation for an example.
#[derive(Debug)]
pub struct TableWriter {
    meta: TableMeta,
    options: WriterOptions,
    n_orient: u32,
    node_range: Range<u32>,
    grasps: FileWriter,
    nodes: FileWriter,
    betas: FileWriter,
    pending: Vec<GraspRow>,
    pending_nodes: Vec<NodeRow>,
    pending_betas: Vec<BetaRangeRow>,
    current: Option<NodeSummary>,
    next_node: u32,
    next_orient: u32,
    reachable: u64,
}

impl TableWriter {
    /// Starts a run in `dir` (which must exist) with metadata `meta`; the files are named for
    /// `meta.shard` (spec §4).
    ///
    /// # Errors
    ///
    /// [`WriteError::Sampling`] for invalid settings, [`WriteError::Shard`] for an invalid shard,
    /// [`WriteError::Io`] or
    /// [`WriteError::Parquet`] when a file cannot be created.
    pub fn create(
        dir: &Path,
        meta: TableMeta,
        options: WriterOptions,
    ) -> Result<TableWriter, WriteError> {
        meta.sampling.validate().map_err(WriteError::Sampling)?;
        Shard::new(meta.shard.index, meta.shard.count).map_err(WriteError::Shard)?;
        let n_orient = meta.sampling.orientation_count() as u32;
        let node_range = meta.shard.node_range(meta.sampling.node_count() as u32);
        let path = |kind: FileKind| dir.join(file_name(PartFile::Parquet(kind), meta.shard));
        let grasps =
            FileWriter::create(&path(FileKind::Grasps), FileKind::Grasps, &meta, &options)?;
        let nodes = FileWriter::create(&path(FileKind::Nodes), FileKind::Nodes, &meta, &options)?;
        let betas = FileWriter::create(
            &path(FileKind::BetaRanges),
            FileKind::BetaRanges,
            &meta,
            &options,
        )?;
        Ok(TableWriter {
            next_node: node_range.start,
            next_orient: 0,
            pending: Vec::with_capacity(options.batch_rows.max(1)),
            pending_nodes: Vec::new(),
            pending_betas: Vec::new(),
            current: None,
            reachable: 0,
            meta,
            options,
            n_orient,
            node_range,
            grasps,
            nodes,
            betas,
        })
    }

    /// The run's metadata.
    pub fn meta(&self) -> &TableMeta {
        &self.meta
    }

    /// The node ids this run must cover.
    pub fn node_range(&self) -> Range<u32> {
        self.node_range.clone()
    }

    /// The `(node_id, orient_id)` the next pushed row must have, `None` when the run is complete.
    pub fn next_target(&self) -> Option<(u32, u32)> {
        (self.next_node < self.node_range.end).then_some((self.next_node, self.next_orient))
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.grasps.rows() + self.pending.len() as u64
    }

    /// Appends one row.
    ///
    /// # Errors
    ///
    /// [`WriteError::OutOfOrder`] when the row is not the expected next target,
    /// [`WriteError::Row`] when it breaks a rule of spec §7.1, [`WriteError::Parquet`] when a
    /// flush fails. A push refused by a check leaves the writer unchanged.
    pub fn push(&mut self, row: GraspRow) -> Result<(), WriteError> {
        let Some((node_id, orient_id)) = self.next_target() else {
            return Err(WriteError::OutOfOrder {
                expected: None,
                found: (row.node_id, row.orient_id),
            });
        };
        if (row.node_id, row.orient_id) != (node_id, orient_id) {
            return Err(WriteError::OutOfOrder {
                expected: Some((node_id, orient_id)),
                found: (row.node_id, row.orient_id),
            });
        }
        row.check(self.meta.n_joints()).map_err(WriteError::Row)?;
        row.check_target(&self.meta.sampling)
            .map_err(WriteError::Row)?;
        let summary = match &mut self.current {
            Some(s) => s,
            None => {
                let node = self
                    .meta
                    .sampling
                    .grid
                    .node(node_id)
                    .expect("checked by check_target");
                self.current.insert(NodeSummary::new(node, self.n_orient))
            }
        };
        summary.add(&row);
        if row.reachable() {
            self.reachable += 1;
        }
        self.pending.push(row);
        if orient_id + 1 == self.n_orient {
            let summary = self.current.take().expect("set above");
            self.pending_nodes.push(summary.row());
            self.pending_betas.extend(node_beta_ranges(
                &self.meta.sampling.orientations,
                summary.node(),
                summary.reachable_bits(),
            ));
            self.next_node += 1;
            self.next_orient = 0;
        } else {
            self.next_orient += 1;
        }
        self.flush_if_full()
    }

    /// Appends every row of a record batch of the `grasps` schema (spec §7.1), e.g. one read
    /// from another table. Equivalent to decoding it and pushing each row.
    ///
    /// # Errors
    ///
    /// [`WriteError::Schema`] when the batch's schema does not match, [`WriteError::Decode`] for
    /// undecodable values, then as [`TableWriter::push`].
    pub fn push_batch(&mut self, batch: &RecordBatch) -> Result<(), WriteError> {
        crate::schema::check_schema(
            FileKind::Grasps,
            &batch.schema(),
            self.meta.format_version,
            self.meta.n_joints(),
        )
        .map_err(WriteError::Schema)?;
        let rows = crate::read::decode_grasps(batch, self.meta.n_joints())
            .map_err(|e| WriteError::Decode(e.to_string()))?;
        for row in rows {
            self.push(row)?;
        }
        Ok(())
    }

    fn flush_if_full(&mut self) -> Result<(), WriteError> {
        let limit = self.options.batch_rows.max(1);
        if self.pending.len() >= limit {
            self.flush_grasps()?;
        }
        if self.pending_nodes.len() >= limit {
            let batch = nodes_batch(&self.pending_nodes);
            self.nodes.write(&batch)?;
            self.pending_nodes.clear();
        }
        if self.pending_betas.len() >= limit {
            let batch = beta_ranges_batch(&self.pending_betas);
            self.betas.write(&batch)?;
            self.pending_betas.clear();
        }
        Ok(())
    }

    fn flush_grasps(&mut self) -> Result<(), WriteError> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let batch = grasps_batch(&self.pending, self.meta.n_joints()).map_err(|source| {
            WriteError::Arrow {
                path: self.grasps.path().to_path_buf(),
                source,
            }
        })?;
        self.grasps.write(&batch)?;
        self.pending.clear();
        Ok(())
    }

    /// Completes the run: flushes, closes and renames `grasps`, `nodes` and `beta_ranges` into
    /// place, then writes the run's manifest (its commit marker, spec §4) and returns it.
    ///
    /// # Errors
    ///
    /// [`WriteError::Incomplete`] when rows are missing, [`WriteError::JointsMismatch`] when
    /// `run.joints` does not name the metadata's joints, I/O and Parquet errors. On error no
    /// manifest is written and uncommitted temporary files are removed.
    pub fn finish(mut self, run: RunInfo) -> Result<Manifest, WriteError> {
        if let Some((node_id, orient_id)) = self.next_target() {
            return Err(WriteError::Incomplete {
                next: (node_id, orient_id),
                node_end: self.node_range.end,
            });
        }
        let names: Vec<&str> = run.joints.iter().map(|j| j.name.as_str()).collect();
        if names != self.meta.joint_names {
            return Err(WriteError::JointsMismatch {
                expected: self.meta.joint_names.clone(),
                found: names.into_iter().map(str::to_owned).collect(),
            });
        }
        self.flush_grasps()?;
        if !self.pending_nodes.is_empty() {
            self.nodes.write(&nodes_batch(&self.pending_nodes))?;
        }
        if !self.pending_betas.is_empty() {
            self.betas.write(&beta_ranges_batch(&self.pending_betas))?;
        }
        let TableWriter {
            meta,
            grasps,
            nodes,
            betas,
            node_range,
            reachable,
            ..
        } = self;
        let dir = grasps
            .path()
            .parent()
            .unwrap_or(Path::new("."))
            .to_path_buf();
        let staged = [grasps.close()?, nodes.close()?, betas.close()?];
        let (rows, node_rows) = (staged[0].rows(), staged[1].rows());
        for file in staged {
            file.commit()?;
        }
        let part = PartInfo {
            shard: meta.shard,
            node_start: node_range.start,
            node_end: node_range.end,
            rows,
            nodes: node_rows,
            reachable,
            wall_time_s: run.wall_time_s,
            threads: run.threads,
        };
        let manifest = Manifest::for_part(&meta, run, part);
        manifest.write(&dir.join(file_name(PartFile::Manifest, meta.shard)))?;
        Ok(manifest)
    }

    /// The shard being written.
    pub fn shard(&self) -> Shard {
        self.meta.shard
    }
}

/// Why writing a table failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    /// A file operation failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The final path of the file concerned.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The Parquet writer failed.
    #[error("Parquet error writing {}: {source}", path.display())]
    Parquet {
        /// The final path of the file concerned.
        path: PathBuf,
        /// The Parquet error.
        source: ParquetError,
    },
    /// Arrow arrays could not be built from the rows.
    #[error("Arrow error encoding {}: {source}", path.display())]
    Arrow {
        /// The final path of the file concerned.
        path: PathBuf,
        /// The Arrow error.
        source: ArrowError,
    },
    /// A record batch's schema is not the file's.
    #[error("batch for {} has fields {found}, expected {expected}", path.display())]
    BatchSchema {
        /// The final path of the file concerned.
        path: PathBuf,
        /// The file's fields.
        expected: String,
        /// The batch's fields.
        found: String,
    },
    /// A pushed batch does not match the `grasps` schema.
    #[error("pushed batch does not match the grasps schema: {0}")]
    Schema(SchemaError),
    /// A pushed batch holds values that do not decode (e.g. an unknown status).
    #[error("pushed batch does not decode: {0}")]
    Decode(String),
    /// A row breaks a rule of spec §7.1.
    #[error(transparent)]
    Row(RowError),
    /// A row is not the next target of the run.
    #[error("row (node {}, orientation {}) pushed out of order; expected {}", found.0, found.1,
        match expected { Some((n, o)) => format!("(node {n}, orientation {o})"), None => "no more rows".to_owned() })]
    OutOfOrder {
        /// The expected `(node_id, orient_id)`, `None` when the run was already complete.
        expected: Option<(u32, u32)>,
        /// The pushed row's `(node_id, orient_id)`.
        found: (u32, u32),
    },
    /// `finish` was called before every target of the run was pushed.
    #[error("run incomplete: next expected row is (node {}, orientation {}), nodes end at {node_end}", next.0, next.1)]
    Incomplete {
        /// The next `(node_id, orient_id)` expected.
        next: (u32, u32),
        /// One past the run's last node id.
        node_end: u32,
    },
    /// The manifest's joints do not match the metadata's joint names.
    #[error("run joints {found:?} do not match the table's joint names {expected:?}")]
    JointsMismatch {
        /// The metadata's joint names.
        expected: Vec<String>,
        /// The names in the run info.
        found: Vec<String>,
    },
    /// The sampling settings are invalid.
    #[error("invalid sampling settings: {0}")]
    Sampling(SamplingError),
    /// The metadata's shard is not a valid `K/N`.
    #[error("invalid shard: {0}")]
    Shard(ShardError),
}
