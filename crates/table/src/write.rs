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
use std::ops::Range;
use std::path::{Path, PathBuf};

use arrow_array::RecordBatch;
use parquet::arrow::{ArrowSchemaConverter, ArrowWriter};
use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use crate::atomic::TempPath;
pub use crate::atomic::{WriteError, write_atomic};
use crate::beta::node_beta_ranges;
use crate::layout::{PartFile, Shard, file_name};
use crate::manifest::{Manifest, PartInfo, RunInfo};
use crate::meta::TableMeta;
use crate::rows::{BetaRangeRow, GraspRow, NodeRow, NodeSummary};
use crate::schema::{FileKind, col};

pub use crate::codec::{beta_ranges_batch, grasps_batch, nodes_batch};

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
        let rows = crate::codec::decode_grasps(batch, self.meta.n_joints())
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
