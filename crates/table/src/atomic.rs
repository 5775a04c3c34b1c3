//! Files written under a temporary name and renamed into place (spec §4): a killed run leaves
//! only hidden `.<name>.<pid>-<n>.tmp` files, never a half-written table file. Used by the
//! Parquet writers of [`write`](crate::write) and by [`Manifest::write`](crate::Manifest::write).

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use arrow_schema::ArrowError;
use parquet::errors::ParquetError;

use crate::layout::ShardError;
use crate::rows::RowError;
use crate::sampling::SamplingError;
use crate::schema::SchemaError;

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A hidden temporary file beside its final path; removed on drop unless committed.
#[derive(Debug)]
pub(crate) struct TempPath {
    pub(crate) temp: PathBuf,
    pub(crate) target: PathBuf,
    armed: bool,
}

impl TempPath {
    /// Creates `.<name>.<pid>-<n>.tmp` next to `target` (spec §4).
    pub(crate) fn create(target: &Path) -> Result<(TempPath, File), WriteError> {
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
    pub(crate) fn commit(mut self) -> Result<PathBuf, WriteError> {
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
