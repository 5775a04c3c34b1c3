//! Reading tables (spec §10).
//!
//! [`TableReader::open`] checks a table directory before any row is read: the layout is
//! complete (spec §4), every file's format version is readable (an unknown major is refused with
//! [`ReadError::UnsupportedVersion`], naming both versions), every schema matches (spec §7,
//! list columns by value type and length), all files belong to one table and each file's
//! `graspmap.shard` matches its name. Then [`TableReader::batches`] streams Arrow record batches
//! of one file kind across all parts in order, and [`TableReader::grasps`],
//! [`TableReader::nodes`] and [`TableReader::beta_ranges`] decode them into row structs.
//! [`open_file`] does the same checks for a single file.
//!
//! A reader that needs only some columns asks for a *projection*: [`TableReader::projected`]
//! streams batches that hold just the named columns (names from [`col`](crate::schema::col)), after the same checks
//! of every file as a full read, and [`GraspColumns`] gives typed access to a `grasps` batch,
//! projected or not. Every codec of spec §5 is decoded (Zstd, Snappy, gzip, LZ4, none), so a table
//! rewritten by pyarrow or pandas stays readable; any other codec is refused with
//! [`ReadError::Codec`] before a row is read.

use std::collections::{HashMap, VecDeque};
use std::fs::File;
use std::path::{Path, PathBuf};

use arrow_array::RecordBatch;
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::{ParquetRecordBatchReader, ParquetRecordBatchReaderBuilder};
use parquet::basic::Compression;
use parquet::errors::ParquetError;
use parquet::file::metadata::ParquetMetaData;

use crate::layout::{LayoutError, Listing, Shard, scan_dir};
use crate::manifest::{Manifest, ManifestError, merge_manifests};
use crate::meta::{MetaError, TableMeta};
use crate::rows::{BetaRangeRow, GraspRow, NodeRow, RowError};
use crate::schema::{FileKind, SchemaError, check_schema};

pub use crate::codec::{
    DecodeError, GraspColumns, JointColumn, decode_beta_ranges, decode_grasps, decode_nodes,
};
use crate::version::{FormatVersion, VersionError};

/// Rows per record batch when reading.
pub const READ_BATCH_ROWS: usize = 8192;

/// A checked Parquet file: its metadata and a reader positioned at its first batch.
pub struct OpenFile {
    /// The file.
    pub path: PathBuf,
    /// Its `graspmap.*` metadata.
    pub meta: TableMeta,
    /// Its record batches.
    pub batches: ParquetRecordBatchReader,
}

impl std::fmt::Debug for OpenFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OpenFile")
            .field("path", &self.path)
            .field("meta", &self.meta)
            .finish_non_exhaustive()
    }
}

/// Opens one Parquet file of `kind`, checking its format version and schema (spec §10 rules 2–3).
///
/// # Errors
///
/// [`ReadError::Io`], [`ReadError::Parquet`], [`ReadError::UnsupportedVersion`],
/// [`ReadError::Meta`] or [`ReadError::Schema`], each with the path.
pub fn open_file(path: &Path, kind: FileKind) -> Result<OpenFile, ReadError> {
    open_file_projected(path, kind, None)
}

/// [`open_file`] reading only `columns` (names of [`col`](crate::schema::col); every one must be a column of `kind`,
/// spec §7), or every column for `None`. The whole file is checked all the same.
///
/// # Errors
///
/// The errors of [`open_file`], and [`ReadError::UnknownColumn`] for a name that is not a column
/// of `kind`.
pub fn open_file_projected(
    path: &Path,
    kind: FileKind,
    columns: Option<&[&str]>,
) -> Result<OpenFile, ReadError> {
    if let Some(columns) = columns {
        check_projection(kind, columns)?;
    }
    let file = File::open(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(file).map_err(|source| ReadError::Parquet {
            path: path.to_path_buf(),
            source,
        })?;
    let kv: HashMap<String, String> = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|pairs| {
            pairs
                .iter()
                .filter_map(|p| p.value.clone().map(|v| (p.key.clone(), v)))
                .collect()
        })
        .unwrap_or_default();
    let meta = TableMeta::from_key_values(&kv).map_err(|source| match source {
        MetaError::Version(VersionError::UnsupportedMajor { found, supported }) => {
            ReadError::UnsupportedVersion {
                path: path.to_path_buf(),
                found,
                supported,
            }
        }
        source => ReadError::Meta {
            path: path.to_path_buf(),
            source,
        },
    })?;
    check_schema(kind, builder.schema(), meta.format_version, meta.n_joints()).map_err(
        |source| ReadError::Schema {
            path: path.to_path_buf(),
            source,
        },
    )?;
    check_codecs(path, builder.metadata())?;
    let builder = match columns {
        Some(columns) => {
            let mask = ProjectionMask::columns(builder.parquet_schema(), columns.iter().copied());
            builder.with_projection(mask)
        }
        None => builder,
    };
    let batches = builder
        .with_batch_size(READ_BATCH_ROWS)
        .build()
        .map_err(|source| ReadError::Parquet {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(OpenFile {
        path: path.to_path_buf(),
        meta,
        batches,
    })
}

/// Refuses a projection naming a column that `kind` does not have (spec §7).
fn check_projection(kind: FileKind, columns: &[&str]) -> Result<(), ReadError> {
    match columns
        .iter()
        .find(|name| !kind.columns().iter().any(|c| c.name == **name))
    {
        Some(name) => Err(ReadError::UnknownColumn {
            kind,
            column: (*name).to_owned(),
        }),
        None => Ok(()),
    }
}

/// Whether this reader decodes `codec` (spec §5).
fn codec_supported(codec: Compression) -> bool {
    matches!(
        codec,
        Compression::UNCOMPRESSED
            | Compression::SNAPPY
            | Compression::GZIP(_)
            | Compression::LZ4
            | Compression::LZ4_RAW
            | Compression::ZSTD(_)
    )
}

/// Refuses a file with a column chunk in a codec outside spec §5, naming the column and codec.
fn check_codecs(path: &Path, metadata: &ParquetMetaData) -> Result<(), ReadError> {
    for group in metadata.row_groups() {
        for chunk in group.columns() {
            let codec = chunk.compression();
            if !codec_supported(codec) {
                return Err(ReadError::Codec {
                    path: path.to_path_buf(),
                    column: chunk.column_path().string(),
                    codec: format!("{codec:?}"),
                });
            }
        }
    }
    Ok(())
}

/// A checked table directory (spec §10). See the module documentation.
#[derive(Debug, Clone)]
pub struct TableReader {
    listing: Listing,
    meta: TableMeta,
}

impl TableReader {
    /// Opens and checks the table in `dir`: layout, versions, schemas, table ids, shards. Reads
    /// only the files' footers.
    ///
    /// # Errors
    ///
    /// [`ReadError::Layout`] for an incomplete or inconsistent directory, the errors of
    /// [`open_file`] for any file, [`ReadError::TableMismatch`] when files belong to different
    /// tables, [`ReadError::ShardMismatch`] when a file's `graspmap.shard` is not its name's.
    pub fn open(dir: &Path) -> Result<TableReader, ReadError> {
        let listing = scan_dir(dir)
            .and_then(Listing::complete)
            .map_err(ReadError::Layout)?;
        let mut first: Option<TableMeta> = None;
        for (&k, part) in &listing.parts {
            let shard = listing.shard(k);
            for kind in FileKind::ALL {
                let path = part
                    .parquet(kind)
                    .expect("a complete listing has every file");
                let file = open_file(path, kind)?;
                if file.meta.shard != shard {
                    return Err(ReadError::ShardMismatch {
                        path: path.to_path_buf(),
                        found: file.meta.shard,
                        expected: shard,
                    });
                }
                match &first {
                    Some(m) if !m.same_table(&file.meta) => {
                        return Err(ReadError::TableMismatch {
                            path: path.to_path_buf(),
                            expected: m.table_id.clone(),
                            found: file.meta.table_id.clone(),
                        });
                    }
                    Some(_) => {}
                    None => first = Some(file.meta),
                }
            }
        }
        let mut meta = first.expect("a complete listing has at least one part");
        meta.shard = Shard::UNSHARDED;
        Ok(TableReader { listing, meta })
    }

    /// The table's metadata (with `shard` set to `1/1`: it stands for the whole table).
    pub fn meta(&self) -> &TableMeta {
        &self.meta
    }

    /// The files of the table.
    pub fn listing(&self) -> &Listing {
        &self.listing
    }

    /// The table's manifest: `manifest.json` when present, else the part manifests merged.
    ///
    /// # Errors
    ///
    /// The errors of [`Manifest::read`] and [`merge_manifests`].
    pub fn manifest(&self) -> Result<Manifest, ManifestError> {
        if self.listing.shard_count == 1 {
            let part = &self.listing.parts[&1];
            let path = part
                .get(crate::layout::PartFile::Manifest)
                .expect("complete listing");
            return Manifest::read(path);
        }
        if let Some(path) = &self.listing.merged_manifest {
            return Manifest::read(path);
        }
        let parts = self
            .listing
            .parts
            .values()
            .filter_map(|p| p.get(crate::layout::PartFile::Manifest))
            .map(Manifest::read)
            .collect::<Result<Vec<_>, _>>()?;
        merge_manifests(&parts)
    }

    /// Record batches of `kind` across all parts, in part order (spec §4: the table's rows in
    /// order). Each file is opened and checked again when reached.
    pub fn batches(&self, kind: FileKind) -> Batches {
        Batches {
            kind,
            columns: None,
            files: self.listing.parquet_files(kind).into(),
            current: None,
        }
    }

    /// Like [`TableReader::batches`], but each batch holds only `columns` (names from [`col`](crate::schema::col), in
    /// the file's column order whatever their order here): the columns a reader needs, without
    /// decoding the others. Each file is checked in full when reached, as by a full read.
    ///
    /// ```
    /// # let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/golden-v1.0"));
    /// use graspmap_table::{FileKind, TableReader, read::GraspColumns, schema::col};
    /// let reader = TableReader::open(dir)?;
    /// let mut reachable = 0;
    /// for batch in reader.projected(FileKind::Grasps, &[col::REACHABLE, col::Q])? {
    ///     let batch = batch?;
    ///     assert_eq!(batch.num_columns(), 2);
    ///     let columns = GraspColumns::new(&batch, reader.meta().n_joints());
    ///     let (flags, q) = (columns.reachable()?, columns.q()?);
    ///     for i in 0..batch.num_rows() {
    ///         assert_eq!(flags.value(i), q.get(i).is_some());
    ///         reachable += usize::from(flags.value(i));
    ///     }
    /// }
    /// assert_eq!(reachable as u64, reader.manifest()?.counts.reachable);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`ReadError::UnknownColumn`] when a name is not a column of `kind`; the batches then fail
    /// as [`TableReader::batches`] does.
    pub fn projected(&self, kind: FileKind, columns: &[&str]) -> Result<Batches, ReadError> {
        check_projection(kind, columns)?;
        Ok(Batches {
            kind,
            columns: Some(columns.iter().map(|c| (*c).to_owned()).collect()),
            files: self.listing.parquet_files(kind).into(),
            current: None,
        })
    }

    /// Every `grasps` row, in `(node_id, orient_id)` order, decoded and checked against the null
    /// rules of spec §7.1.
    pub fn grasps(&self) -> Rows<GraspRow> {
        let n_joints = self.meta.n_joints();
        Rows::new(self.batches(FileKind::Grasps), move |batch, path| {
            let rows = decode_grasps(batch, n_joints).map_err(|source| ReadError::Decode {
                path: path.to_path_buf(),
                source,
            })?;
            for row in &rows {
                row.check(n_joints).map_err(|source| ReadError::Row {
                    path: path.to_path_buf(),
                    source,
                })?;
            }
            Ok(rows)
        })
    }

    /// Every `nodes` row, in `node_id` order.
    pub fn nodes(&self) -> Rows<NodeRow> {
        Rows::new(self.batches(FileKind::Nodes), |batch, path| {
            decode_nodes(batch).map_err(|source| ReadError::Decode {
                path: path.to_path_buf(),
                source,
            })
        })
    }

    /// Every `beta_ranges` row, in `(node_id, alpha, beta_min)` order.
    pub fn beta_ranges(&self) -> Rows<BetaRangeRow> {
        Rows::new(self.batches(FileKind::BetaRanges), |batch, path| {
            decode_beta_ranges(batch).map_err(|source| ReadError::Decode {
                path: path.to_path_buf(),
                source,
            })
        })
    }
}

/// Iterator over the record batches of one file kind across the parts of a table.
pub struct Batches {
    kind: FileKind,
    columns: Option<Vec<String>>,
    files: VecDeque<PathBuf>,
    current: Option<(PathBuf, ParquetRecordBatchReader)>,
}

impl std::fmt::Debug for Batches {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Batches")
            .field("kind", &self.kind)
            .field("files", &self.files)
            .finish_non_exhaustive()
    }
}

impl Batches {
    /// The file the last batch came from.
    pub fn current_path(&self) -> Option<&Path> {
        self.current.as_ref().map(|(p, _)| p.as_path())
    }
}

impl Iterator for Batches {
    type Item = Result<RecordBatch, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some((path, reader)) = &mut self.current {
                match reader.next() {
                    Some(Ok(batch)) => return Some(Ok(batch)),
                    Some(Err(source)) => {
                        let path = path.clone();
                        self.files.clear();
                        self.current = None;
                        return Some(Err(ReadError::Arrow { path, source }));
                    }
                    None => self.current = None,
                }
            }
            let path = self.files.pop_front()?;
            let columns: Option<Vec<&str>> = self
                .columns
                .as_ref()
                .map(|c| c.iter().map(String::as_str).collect());
            match open_file_projected(&path, self.kind, columns.as_deref()) {
                Ok(file) => self.current = Some((path, file.batches)),
                Err(e) => {
                    self.files.clear();
                    return Some(Err(e));
                }
            }
        }
    }
}

type DecodeFn<T> = Box<dyn FnMut(&RecordBatch, &Path) -> Result<Vec<T>, ReadError>>;

/// Iterator over decoded rows of one file kind; stops after the first error.
pub struct Rows<T> {
    batches: Batches,
    decode: DecodeFn<T>,
    buffer: VecDeque<T>,
    failed: bool,
}

impl<T> std::fmt::Debug for Rows<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Rows")
            .field("batches", &self.batches)
            .field("buffered", &self.buffer.len())
            .finish_non_exhaustive()
    }
}

impl<T> Rows<T> {
    fn new(
        batches: Batches,
        decode: impl FnMut(&RecordBatch, &Path) -> Result<Vec<T>, ReadError> + 'static,
    ) -> Rows<T> {
        Rows {
            batches,
            decode: Box::new(decode),
            buffer: VecDeque::new(),
            failed: false,
        }
    }
}

impl<T> Iterator for Rows<T> {
    type Item = Result<T, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(row) = self.buffer.pop_front() {
                return Some(Ok(row));
            }
            if self.failed {
                return None;
            }
            let batch = match self.batches.next()? {
                Ok(b) => b,
                Err(e) => {
                    self.failed = true;
                    return Some(Err(e));
                }
            };
            let path = self
                .batches
                .current_path()
                .map(Path::to_path_buf)
                .unwrap_or_default();
            match (self.decode)(&batch, &path) {
                Ok(rows) => self.buffer.extend(rows),
                Err(e) => {
                    self.failed = true;
                    return Some(Err(e));
                }
            }
        }
    }
}

/// Why reading a table failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The directory is not a complete, consistent table (spec §4).
    #[error(transparent)]
    Layout(LayoutError),
    /// A file could not be opened.
    #[error("cannot open {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file is not valid Parquet.
    #[error("cannot read Parquet file {}: {source}", path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// The Parquet error.
        source: ParquetError,
    },
    /// Decoding a record batch failed.
    #[error("cannot decode a record batch of {}: {source}", path.display())]
    Arrow {
        /// The file.
        path: PathBuf,
        /// The Arrow error.
        source: arrow_schema::ArrowError,
    },
    /// The file is of a major format version this reader does not know (spec §3).
    #[error("{}: format version {found} is not supported; this reader supports {supported} (major {})", path.display(), supported.major)]
    UnsupportedVersion {
        /// The file.
        path: PathBuf,
        /// The file's version.
        found: FormatVersion,
        /// The version this reader supports.
        supported: FormatVersion,
    },
    /// The key-value metadata is missing or malformed (spec §6).
    #[error("{}: {source}", path.display())]
    Meta {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the key.
        source: MetaError,
    },
    /// The schema does not match the spec (spec §7).
    #[error("{}: schema mismatch: {source}", path.display())]
    Schema {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the column.
        source: SchemaError,
    },
    /// A file's `graspmap.shard` is not the one its name says.
    #[error("{}: metadata says shard {found}, the file name says {expected}", path.display())]
    ShardMismatch {
        /// The file.
        path: PathBuf,
        /// The shard in the metadata.
        found: Shard,
        /// The shard of the file name.
        expected: Shard,
    },
    /// A file belongs to another table (or another run of it) than the first file read.
    #[error("{}: belongs to table {found}, not {expected} (or differs in its other metadata)", path.display())]
    TableMismatch {
        /// The file.
        path: PathBuf,
        /// Table id of the first file.
        expected: String,
        /// Table id of this file.
        found: String,
    },
    /// A value cannot be decoded.
    #[error("{}: {source}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// The column, row and reason.
        source: DecodeError,
    },
    /// A column chunk is compressed with a codec outside spec §5.
    #[error("{}: column `{column}` is compressed with {codec}, which this reader does not decode (spec §5: uncompressed, Snappy, gzip, LZ4, Zstd); rewrite the file with one of those", path.display())]
    Codec {
        /// The file.
        path: PathBuf,
        /// The column's path in the Parquet schema.
        column: String,
        /// The codec.
        codec: String,
    },
    /// A projection names a column that the file kind does not have (spec §7).
    #[error("`{column}` is not a column of {kind:?} files (spec §7)")]
    UnknownColumn {
        /// The file kind.
        kind: FileKind,
        /// The name asked for.
        column: String,
    },
    /// A decoded row breaks a rule of spec §7.1.
    #[error("{}: {source}", path.display())]
    Row {
        /// The file.
        path: PathBuf,
        /// The rule, naming the column.
        source: RowError,
    },
}
