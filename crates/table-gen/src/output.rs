//! The files of one run, owned by one object ([`RunOutput`]): the staging directory, the wave
//! checkpoints, the table being written, and the final move into place.
//!
//! ```text
//! OUT/ROBOT/.TABLE_ID.partial/K-of-N/wave-000000.parquet   checkpoints, one per solved wave
//! OUT/ROBOT/.TABLE_ID.partial/K-of-N/table/                the table being written
//! OUT/ROBOT/TABLE_ID/                                      the finished table (or its parts)
//! ```
//!
//! Every file is written under a temporary name and renamed when complete; the staging directory
//! goes only once the table is in place.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use graspmap_table::layout::{PartFile, file_name};
use graspmap_table::read::{open_file, open_file_projected};
use graspmap_table::schema::col;
use graspmap_table::write::{FileWriter, grasps_batch};
use graspmap_table::{
    FileKind, GraspRow, Manifest, RunInfo, Shard, TableMeta, TableWriter, WriterOptions, scan_dir,
};

use crate::{GenError, Job};

/// The files of one run of a [`Job`].
#[derive(Debug)]
pub struct RunOutput {
    meta: TableMeta,
    shard: Shard,
    n_joints: usize,
    options: WriterOptions,
    table_dir: PathBuf,
    staging: PathBuf,
}

/// A finished table, or this run's part of it.
#[derive(Clone, Debug)]
pub struct Committed {
    /// The manifest written: the part's, or the merged one when this run completed the table.
    pub manifest: Manifest,
    /// Whether every part of the table is now present.
    pub complete: bool,
}

/// Counts of the rows written, for the run's summary.
#[derive(Clone, Debug, Default)]
pub struct Tally {
    /// Rows.
    pub rows: u64,
    /// Reachable rows whose solution used the singularity recovery.
    pub recovered: u64,
    /// Reachable rows by strategy.
    pub by_strategy: BTreeMap<String, u64>,
    /// Rows by status.
    pub by_status: BTreeMap<String, u64>,
}

impl Tally {
    fn add(&mut self, row: &GraspRow) {
        self.rows += 1;
        *self
            .by_status
            .entry(row.status.as_str().to_owned())
            .or_insert(0) += 1;
        if let Some(s) = &row.strategy {
            *self.by_strategy.entry(s.clone()).or_insert(0) += 1;
            self.recovered += u64::from(row.recovered);
        }
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> GenError + '_ {
    move |source| GenError::Io {
        path: path.to_owned(),
        source,
    }
}

impl RunOutput {
    /// The files of `job`'s run, whose metadata is `meta`. Touches nothing on disk.
    pub fn new(job: &Job, meta: TableMeta) -> RunOutput {
        let robot_dir = job.robot_dir();
        let table_dir = robot_dir.join(&meta.table_id);
        let staging = robot_dir
            .join(format!(".{}.partial", meta.table_id))
            .join(format!("{}-of-{}", job.shard.index, job.shard.count));
        RunOutput {
            shard: job.shard,
            n_joints: meta.n_joints(),
            options: WriterOptions::default(),
            meta,
            table_dir,
            staging,
        }
    }

    /// `OUT/ROBOT/TABLE_ID/`.
    pub fn table_dir(&self) -> &Path {
        &self.table_dir
    }

    /// Whether this run's part already exists, complete, in the table directory.
    pub fn part_exists(&self) -> bool {
        self.table_dir
            .join(file_name(PartFile::Manifest, self.shard))
            .is_file()
    }

    /// Creates the staging directory; without `resume`, first removes what an earlier run left.
    ///
    /// # Errors
    ///
    /// [`GenError::Io`] naming the directory.
    pub fn prepare(&self, resume: bool) -> Result<(), GenError> {
        if !resume && self.staging.exists() {
            std::fs::remove_dir_all(&self.staging).map_err(io(&self.staging))?;
        }
        std::fs::create_dir_all(&self.staging).map_err(io(&self.staging))
    }

    fn checkpoint(&self, wave: usize) -> PathBuf {
        self.staging.join(format!("wave-{wave:06}.parquet"))
    }

    fn write_dir(&self) -> PathBuf {
        self.staging.join("table")
    }

    /// The row count of wave `wave`'s checkpoint when it exists, opens and belongs to this table;
    /// `None` otherwise (the wave is solved again).
    ///
    /// # Errors
    ///
    /// [`GenError::Read`] when a checkpoint of this table cannot be read to the end.
    pub fn checkpoint_rows(&self, wave: usize) -> Result<Option<u64>, GenError> {
        let path = self.checkpoint(wave);
        if !path.is_file() {
            return Ok(None);
        }
        let Ok(file) = open_file_projected(&path, FileKind::Grasps, Some(&[col::NODE_ID])) else {
            return Ok(None);
        };
        if !file.meta.same_table(&self.meta) {
            return Ok(None);
        }
        let mut rows = 0u64;
        for batch in file.batches {
            let batch = batch.map_err(|source| graspmap_table::ReadError::Arrow {
                path: path.clone(),
                source,
            })?;
            rows += batch.num_rows() as u64;
        }
        Ok(Some(rows))
    }

    /// The rows of wave `wave`'s checkpoint.
    ///
    /// # Errors
    ///
    /// [`GenError::Read`] naming the file.
    pub fn read_checkpoint(&self, wave: usize) -> Result<Vec<GraspRow>, GenError> {
        let path = self.checkpoint(wave);
        let file = open_file(&path, FileKind::Grasps)?;
        let mut rows = Vec::new();
        for batch in file.batches {
            let batch = batch.map_err(|source| graspmap_table::ReadError::Arrow {
                path: path.clone(),
                source,
            })?;
            let decoded =
                graspmap_table::read::decode_grasps(&batch, self.n_joints).map_err(|source| {
                    graspmap_table::ReadError::Decode {
                        path: path.clone(),
                        source,
                    }
                })?;
            rows.extend(decoded);
        }
        Ok(rows)
    }

    /// Writes the checkpoint of wave `wave` (atomically: a temporary name, then a rename).
    ///
    /// # Errors
    ///
    /// [`GenError::Write`] naming the file.
    pub fn write_checkpoint(&self, wave: usize, rows: &[GraspRow]) -> Result<(), GenError> {
        let path = self.checkpoint(wave);
        let mut file = FileWriter::create(&path, FileKind::Grasps, &self.meta, &self.options)?;
        for chunk in rows.chunks(self.options.batch_rows.max(1)) {
            let batch = grasps_batch(chunk, self.n_joints).map_err(|source| {
                graspmap_table::WriteError::Arrow {
                    path: path.clone(),
                    source,
                }
            })?;
            file.write(&batch)?;
        }
        file.close()?.commit()?;
        Ok(())
    }

    /// A writer of the table in the staging directory (an earlier, unfinished one is removed).
    ///
    /// # Errors
    ///
    /// [`GenError::Io`] or [`GenError::Write`] naming the path.
    pub fn table_writer(&self) -> Result<TableWriter, GenError> {
        let dir = self.write_dir();
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(io(&dir))?;
        }
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        Ok(TableWriter::create(
            &dir,
            self.meta.clone(),
            self.options.clone(),
        )?)
    }

    /// Writes one wave: its checkpoint when it was solved by this run, then its rows into the
    /// table, counted in `tally`.
    ///
    /// # Errors
    ///
    /// [`GenError::Write`] naming the file.
    pub fn write_wave(
        &self,
        writer: &mut TableWriter,
        wave: usize,
        rows: Vec<GraspRow>,
        solved: bool,
        tally: &mut Tally,
    ) -> Result<(), GenError> {
        if solved {
            self.write_checkpoint(wave, &rows)?;
        }
        for row in rows {
            tally.add(&row);
            writer.push(row)?;
        }
        Ok(())
    }

    /// Drops the table being written after an interrupted run; the checkpoints stay for
    /// `--resume`.
    ///
    /// # Errors
    ///
    /// [`GenError::Io`] naming the directory.
    pub fn abandon(&self, writer: TableWriter) -> Result<(), GenError> {
        drop(writer);
        let dir = self.write_dir();
        std::fs::remove_dir_all(&dir).map_err(io(&dir))
    }

    /// Finishes the table and moves it into place: an unsharded table replaces the table
    /// directory; a shard's part files join it, its manifest last (the part's commit marker),
    /// replacing an existing part when `force`. Then the staging directory goes, and when every
    /// part is present the merged manifest is written.
    ///
    /// # Errors
    ///
    /// [`GenError::Write`], [`GenError::Io`] or [`GenError::Manifest`] naming the file.
    pub fn commit(
        &self,
        writer: TableWriter,
        run: RunInfo,
        force: bool,
    ) -> Result<Committed, GenError> {
        let unsharded = self.shard.is_unsharded();
        if !unsharded && force && self.part_exists() {
            for part in Self::parts() {
                let path = self.table_dir.join(file_name(part, self.shard));
                if path.exists() {
                    std::fs::remove_file(&path).map_err(io(&path))?;
                }
            }
        }
        let manifest = writer.finish(run)?;
        let write_dir = self.write_dir();
        if unsharded {
            if self.table_dir.exists() {
                std::fs::remove_dir_all(&self.table_dir).map_err(io(&self.table_dir))?;
            }
            std::fs::rename(&write_dir, &self.table_dir).map_err(io(&self.table_dir))?;
        } else {
            std::fs::create_dir_all(&self.table_dir).map_err(io(&self.table_dir))?;
            for part in Self::parts() {
                let name = file_name(part, self.shard);
                let to = self.table_dir.join(&name);
                std::fs::rename(write_dir.join(&name), &to).map_err(io(&to))?;
            }
        }
        std::fs::remove_dir_all(&self.staging).map_err(io(&self.staging))?;
        if let Some(parent) = self.staging.parent() {
            // The `.partial` directory goes once no shard is left in it; another shard still
            // running keeps it, which is not an error.
            let _ = std::fs::remove_dir(parent);
        }
        let complete = scan_dir(&self.table_dir)
            .map(|l| l.is_complete())
            .unwrap_or(false);
        let manifest = if complete && !unsharded {
            graspmap_table::manifest::finalize_sharded(&self.table_dir)?
        } else {
            manifest
        };
        Ok(Committed { manifest, complete })
    }

    /// The files of a part, its manifest last.
    fn parts() -> [PartFile; 4] {
        [
            PartFile::Parquet(FileKind::Grasps),
            PartFile::Parquet(FileKind::Nodes),
            PartFile::Parquet(FileKind::BetaRanges),
            PartFile::Manifest,
        ]
    }
}
