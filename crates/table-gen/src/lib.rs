//! The grasp table sweep behind the `table-gen` binary.
//!
//! [`run`] samples the hand poses of a [`graspmap_table::Sampling`]
//! (the paper's spherical grid and α/β orientations, or a uniform SO(3)
//! grid), solves each with the strategy ladder of [`sweep`] on a rayon pool
//! (each node solved on its own, so the rows are the same for any thread
//! count and shard layout), checkpoints every wave of nodes to disk, and
//! writes a versioned table directory with `graspmap-table`
//! (`docs/table-format.md`): `OUT/ROBOT/TABLE_ID/`.
//!
//! The pool's threads take nodes one at a time, in id order, from a shared
//! counter, and the calling thread puts their rows back in node order: no
//! thread waits at the end of a wave for another's last node (on the `paper`
//! preset of the UR5, waves of 16 nodes with a barrier after each took
//! 9.3–10.1 s on 2 threads, the counter 8.6 s).
//!
//! Robustness: every wave of rows is written to
//! `OUT/ROBOT/.TABLE_ID.partial/K-of-N/wave-NNNNNN.parquet` under a
//! temporary name and renamed when complete. A writer thread does that while
//! the pool computes the next nodes, and feeds the same rows to the table
//! being written in `.partial/K-of-N/table/`, which moves into place at the
//! end: renamed to `OUT/ROBOT/TABLE_ID/` (an unsharded run), or its part
//! files moved into that directory with the part manifest last (a shard). A
//! run killed at any point leaves at most finished waves behind, all under
//! `.partial/`, and [`Job::resume`] picks them up (rebuilding the table from
//! the checkpoints and the waves it still computes).

#![warn(missing_docs)]

pub mod presets;
pub mod sweep;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use graspmap_kinematics::JointKind as KinJointKind;
use graspmap_table::layout::{PartFile, file_name};
use graspmap_table::manifest::JointKind;
use graspmap_table::read::open_file;
use graspmap_table::write::{FileWriter, grasps_batch};
use graspmap_table::{
    FileKind, GraspRow, JointInfo, Manifest, RunInfo, RunInputs, Sampling, Shard, TableMeta,
    TableWriter, WriterOptions, scan_dir,
};

pub use presets::{Overrides, RobotSource};
pub use sweep::{SolverSettings, Sweeper};

/// The generator version recorded in every table (and hashed into its id).
pub const GENERATOR_VERSION: &str = concat!("graspmap-table-gen ", env!("CARGO_PKG_VERSION"));

/// Why a run failed. Each variant names the file, field or setting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GenError {
    /// A robot directory that cannot be used.
    #[error(transparent)]
    Robot(graspmap_robot::RobotError),
    /// A URDF given with `--urdf` that cannot be used.
    #[error("{path}: {source}")]
    Urdf {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: graspmap_kinematics::UrdfError,
    },
    /// A file or directory operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// No preset of that name.
    #[error("unknown preset `{preset}` (known: {})", known.join(", "))]
    UnknownPreset {
        /// The name asked for.
        preset: String,
        /// The names available.
        known: Vec<String>,
    },
    /// No orientation scheme of that name.
    #[error("unknown orientation scheme `{0}` (known: paper, uniform)")]
    UnknownScheme(String),
    /// The sampling settings are invalid.
    #[error("preset `{preset}`: {source}")]
    Sampling {
        /// The preset.
        preset: String,
        /// What is wrong.
        source: graspmap_table::SamplingError,
    },
    /// Metadata could not be built.
    #[error(transparent)]
    Meta(#[from] graspmap_table::MetaError),
    /// Writing the table failed.
    #[error(transparent)]
    Write(#[from] graspmap_table::WriteError),
    /// A checkpoint could not be read back.
    #[error(transparent)]
    Read(#[from] graspmap_table::ReadError),
    /// The finished shards could not be merged.
    #[error(transparent)]
    Manifest(#[from] graspmap_table::ManifestError),
}

/// One table-generation run.
#[derive(Clone, Debug)]
pub struct Job {
    /// The arm.
    pub robot: RobotSource,
    /// What to sample.
    pub sampling: Sampling,
    /// How to solve.
    pub solver: SolverSettings,
    /// The tables root (tables go to `out/ROBOT/TABLE_ID/`).
    pub out: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Which share of the nodes.
    pub shard: Shard,
    /// Continue from the checkpointed waves of an interrupted run.
    pub resume: bool,
    /// Replace an existing complete table (or part).
    pub force: bool,
    /// Nodes per wave (checkpoint granularity). Does not change the rows.
    pub wave_nodes: u32,
    /// Stop after this many waves, leaving the checkpoints (for tests of
    /// interrupted runs). `None`: run to the end.
    pub stop_after_waves: Option<u32>,
}

/// Progress, reported after every wave.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Poses done (including waves resumed from checkpoints).
    pub done: u64,
    /// Poses of this run.
    pub total: u64,
    /// Reachable poses so far.
    pub reachable: u64,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub enum Outcome {
    /// A complete table (or this shard's part) with the same id existed and
    /// was kept.
    Kept {
        /// The table directory.
        dir: PathBuf,
    },
    /// The run stopped early on request ([`Job::stop_after_waves`]).
    Interrupted {
        /// Waves checkpointed.
        waves: u32,
    },
    /// The table (or part) was written.
    Written(Box<Summary>),
}

/// Figures of a finished run.
#[derive(Clone, Debug)]
pub struct Summary {
    /// The table directory.
    pub dir: PathBuf,
    /// The table id.
    pub table_id: String,
    /// Rows written by this run (its shard).
    pub rows: u64,
    /// Reachable rows.
    pub reachable: u64,
    /// Reachable rows whose solution used the singularity recovery.
    pub recovered: u64,
    /// Reachable rows by strategy.
    pub by_strategy: BTreeMap<String, u64>,
    /// Rows by status.
    pub by_status: BTreeMap<String, u64>,
    /// Wall time of this run (s), assembly included.
    pub wall_time_s: f64,
    /// Poses solved by this run (excluding resumed waves).
    pub solved: u64,
    /// Threads used.
    pub threads: usize,
    /// Whether all shards of the table are now present.
    pub complete: bool,
    /// The manifest written.
    pub manifest: Manifest,
}

impl Job {
    /// The table metadata of this run.
    pub fn meta(&self) -> Result<TableMeta, GenError> {
        Ok(TableMeta::new(RunInputs {
            robot: &self.robot.name,
            urdf: self.robot.urdf_text.as_bytes(),
            robot_toml: self.robot.toml_text.as_bytes(),
            generator_version: GENERATOR_VERSION,
            sampling: self.sampling.clone(),
            solver: serde_json::to_value(&self.solver).expect("settings serialise"),
            joint_names: self
                .robot
                .model
                .joints()
                .iter()
                .map(|j| j.name.clone())
                .collect(),
            shard: self.shard,
        })?)
    }

    /// `out/ROBOT/TABLE_ID/`.
    pub fn table_dir(&self) -> Result<PathBuf, GenError> {
        Ok(self.out.join(&self.robot.name).join(self.meta()?.table_id))
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> GenError + '_ {
    move |source| GenError::Io {
        path: path.to_owned(),
        source,
    }
}

fn joint_infos(robot: &RobotSource) -> Vec<JointInfo> {
    robot
        .model
        .joints()
        .iter()
        .map(|j| JointInfo {
            name: j.name.clone(),
            kind: match j.kind {
                KinJointKind::Revolute => JointKind::Revolute,
                KinJointKind::Continuous => JointKind::Continuous,
                KinJointKind::Prismatic => JointKind::Prismatic,
            },
            lower: j.lower.is_finite().then_some(j.lower),
            upper: j.upper.is_finite().then_some(j.upper),
        })
        .collect()
}

/// Whether this run's part already exists complete in `dir`.
fn part_exists(dir: &Path, shard: Shard) -> bool {
    dir.join(file_name(PartFile::Manifest, shard)).is_file()
}

/// Runs `job`, calling `progress` after each wave.
pub fn run(job: &Job, progress: &(dyn Fn(Progress) + Sync)) -> Result<Outcome, GenError> {
    let start = Instant::now();
    let meta = job.meta()?;
    let robot_dir = job.out.join(&job.robot.name);
    let table_dir = robot_dir.join(&meta.table_id);
    if part_exists(&table_dir, job.shard) && !job.force {
        return Ok(Outcome::Kept { dir: table_dir });
    }
    let shard_tag = format!("{}-of-{}", job.shard.index, job.shard.count);
    let staging = robot_dir
        .join(format!(".{}.partial", meta.table_id))
        .join(&shard_tag);
    if !job.resume && staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
    }
    std::fs::create_dir_all(&staging).map_err(io(&staging))?;

    let node_count = job.sampling.node_count() as u32;
    let range = job.shard.node_range(node_count);
    let n_orient = job.sampling.orientation_count();
    let wave_nodes = job.wave_nodes.max(1);
    let waves: Vec<(u32, u32)> = (range.start..range.end)
        .step_by(wave_nodes as usize)
        .map(|s| (s, (s + wave_nodes).min(range.end)))
        .collect();
    let total = u64::from(range.end - range.start) * n_orient;
    let options = WriterOptions::default();
    let n_joints = job.robot.model.dof();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(job.threads)
        .build()
        .expect("a thread pool");
    let threads = pool.current_num_threads();
    let sweeper = Sweeper::new(
        &job.robot.model,
        &job.robot.home,
        &job.sampling,
        &job.solver,
    );
    let done = AtomicU64::new(0);
    let reachable = AtomicU64::new(0);
    let mut solved = 0u64;
    let mut computed_waves = 0u32;
    let wave_path = |w: usize| staging.join(format!("wave-{w:06}.parquet"));

    // The table is written in the staging directory by a writer thread, fed
    // wave by wave while the pool computes the next one: the thread first
    // checkpoints a computed wave, then pushes its rows (nodes and β runs
    // follow from them). On completion the files move into place.
    let write_dir = staging.join("table");
    if write_dir.exists() {
        std::fs::remove_dir_all(&write_dir).map_err(io(&write_dir))?;
    }
    std::fs::create_dir_all(&write_dir).map_err(io(&write_dir))?;
    let writer = TableWriter::create(&write_dir, meta.clone(), options.clone())?;
    // The plan, in wave order: checkpoints to reuse and waves to compute. A
    // checkpoint is reused when it belongs to this table and holds its
    // wave's rows; the run stops before the computed wave past
    // `stop_after_waves`.
    let mut plan = Vec::with_capacity(waves.len());
    let mut work: Vec<u32> = Vec::new();
    let mut stopped_early = None;
    for (w, &(a, b)) in waves.iter().enumerate() {
        let path = wave_path(w);
        if job.resume
            && path.is_file()
            && open_file(&path, FileKind::Grasps).is_ok_and(|f| f.meta.same_table(&meta))
            && read_wave(&path, n_joints)?.len() as u64 == u64::from(b - a) * n_orient
        {
            plan.push(Step::Resume(w));
            continue;
        }
        if job.stop_after_waves.is_some_and(|k| computed_waves >= k) {
            stopped_early = Some(computed_waves);
            break;
        }
        computed_waves += 1;
        plan.push(Step::Compute(w, (b - a) as usize));
        work.extend(a..b);
    }

    // Pool threads take the nodes to compute one at a time, in order, from a
    // shared counter, so no thread waits at the end of a wave for another's
    // last node; this thread puts their rows back in node order, wave by
    // wave, for the writer thread.
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    // Nodes handed to the writer so far: a worker waits before a node more
    // than `ahead` past it, so that rows held out of order stay a few waves
    // whatever the writer's pace (memory does not grow with the table).
    let consumed = AtomicUsize::new(0);
    let ahead = (wave_nodes as usize * 4).max(64);
    let (node_tx, node_rx) = std::sync::mpsc::channel::<(usize, Vec<GraspRow>)>();
    let senders = std::sync::Mutex::new(
        (0..threads)
            .map(|_| Some(node_tx.clone()))
            .collect::<Vec<_>>(),
    );
    drop(node_tx);
    let (tx, rx) = std::sync::mpsc::sync_channel::<Wave>(1);
    let (fed, assembled) = std::thread::scope(|scope| {
        let feeder = scope.spawn(|| feed(writer, rx, &wave_path, &meta, &options, n_joints));
        // Counts rows as done and reports the progress.
        let tally = |rows: &[GraspRow]| {
            let r = rows.iter().filter(|r| r.reachable()).count() as u64;
            done.fetch_add(rows.len() as u64, Ordering::Relaxed);
            reachable.fetch_add(r, Ordering::Relaxed);
            progress(Progress {
                done: done.load(Ordering::Relaxed),
                total,
                reachable: reachable.load(Ordering::Relaxed),
            });
        };
        let assembled = pool.in_place_scope(|pool_scope| {
            pool_scope.spawn_broadcast(|_, ctx| {
                let Some(out) = senders.lock().expect("no worker panicked")[ctx.index()].take()
                else {
                    return;
                };
                let mut data = job.robot.model.new_data();
                while !stop.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&id) = work.get(i) else { break };
                    while i >= consumed.load(Ordering::Acquire) + ahead {
                        if stop.load(Ordering::Relaxed) {
                            return;
                        }
                        std::thread::sleep(std::time::Duration::from_millis(1));
                    }
                    let node = job.sampling.grid.node(id).expect("node in range");
                    if out.send((i, sweeper.solve_node(&mut data, &node))).is_err() {
                        break;
                    }
                }
            });
            let result = (|| -> Result<(), GenError> {
                let mut pending: BTreeMap<usize, Vec<GraspRow>> = BTreeMap::new();
                let mut taken = 0usize;
                for step in &plan {
                    let wave = match *step {
                        Step::Resume(w) => {
                            let rows = read_wave(&wave_path(w), n_joints)?;
                            tally(&rows);
                            Wave {
                                index: w,
                                rows,
                                checkpoint: false,
                            }
                        }
                        Step::Compute(w, count) => {
                            let mut rows = Vec::with_capacity(count * n_orient as usize);
                            for _ in 0..count {
                                let node_rows = loop {
                                    if let Some(r) = pending.remove(&taken) {
                                        break r;
                                    }
                                    // Every worker gone before its nodes
                                    // came: it panicked (re-raised below).
                                    let Ok((i, r)) = node_rx.recv() else {
                                        return Ok(());
                                    };
                                    tally(&r);
                                    pending.insert(i, r);
                                };
                                taken += 1;
                                consumed.store(taken, Ordering::Release);
                                rows.extend(node_rows);
                            }
                            solved += rows.len() as u64;
                            Wave {
                                index: w,
                                rows,
                                checkpoint: true,
                            }
                        }
                    };
                    if tx.send(wave).is_err() {
                        // The writer stopped on an error, reported below.
                        return Ok(());
                    }
                }
                Ok(())
            })();
            // Workers stop at their next node when this ended early.
            stop.store(true, Ordering::Relaxed);
            result
        });
        drop(tx);
        let fed = feeder.join().expect("the writer thread does not panic");
        (fed, assembled)
    });
    let interrupted = assembled.map(|()| stopped_early);
    let (writer, tally) = fed?;
    if let Some(waves) = interrupted? {
        // The checkpoints stay for --resume; the table being written goes.
        drop(writer);
        std::fs::remove_dir_all(&write_dir).map_err(io(&write_dir))?;
        return Ok(Outcome::Interrupted { waves });
    }
    let unsharded = job.shard.is_unsharded();
    if !unsharded && job.force && part_exists(&table_dir, job.shard) {
        for kind in [FileKind::Grasps, FileKind::Nodes, FileKind::BetaRanges] {
            let p = table_dir.join(file_name(PartFile::Parquet(kind), job.shard));
            let _ = std::fs::remove_file(p);
        }
        let _ = std::fs::remove_file(table_dir.join(file_name(PartFile::Manifest, job.shard)));
    }
    let Tally {
        rows: summary_rows,
        recovered,
        by_strategy,
        by_status,
    } = tally;
    let manifest = writer.finish(RunInfo {
        joints: joint_infos(&job.robot),
        wall_time_s: start.elapsed().as_secs_f64(),
        threads: threads as u32,
    })?;
    if unsharded {
        if table_dir.exists() {
            std::fs::remove_dir_all(&table_dir).map_err(io(&table_dir))?;
        }
        std::fs::rename(&write_dir, &table_dir).map_err(io(&table_dir))?;
    } else {
        // A shard's parts join the shared table directory, its manifest last
        // (the part's commit marker).
        std::fs::create_dir_all(&table_dir).map_err(io(&table_dir))?;
        let parts = [
            PartFile::Parquet(FileKind::Grasps),
            PartFile::Parquet(FileKind::Nodes),
            PartFile::Parquet(FileKind::BetaRanges),
            PartFile::Manifest,
        ];
        for part in parts {
            let name = file_name(part, job.shard);
            let to = table_dir.join(&name);
            std::fs::rename(write_dir.join(&name), &to).map_err(io(&to))?;
        }
    }
    std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
    if let Some(parent) = staging.parent() {
        // Removes the `.partial` directory once no shard is left in it.
        let _ = std::fs::remove_dir(parent);
    }
    let complete = scan_dir(&table_dir)
        .map(|l| l.is_complete())
        .unwrap_or(false);
    let manifest = if complete && !unsharded {
        graspmap_table::manifest::finalize_sharded(&table_dir)?
    } else {
        manifest
    };
    Ok(Outcome::Written(Box::new(Summary {
        dir: table_dir,
        table_id: meta.table_id.clone(),
        rows: summary_rows,
        reachable: by_status.get("reached").copied().unwrap_or(0),
        recovered,
        by_strategy,
        by_status,
        wall_time_s: start.elapsed().as_secs_f64(),
        solved,
        threads,
        complete,
        manifest,
    })))
}

/// A wave of the plan: its checkpoint reused, or its nodes (this many)
/// computed.
enum Step {
    Resume(usize),
    Compute(usize, usize),
}

/// One wave of rows for the writer thread, in wave order.
struct Wave {
    index: usize,
    rows: Vec<GraspRow>,
    /// Computed by this run (write its checkpoint) rather than resumed.
    checkpoint: bool,
}

/// Counts for the run's summary.
#[derive(Default)]
struct Tally {
    rows: u64,
    recovered: u64,
    by_strategy: BTreeMap<String, u64>,
    by_status: BTreeMap<String, u64>,
}

/// The writer thread: checkpoints each computed wave, then pushes every
/// wave's rows into the table; returns the writer, ready to finish.
fn feed(
    mut writer: TableWriter,
    waves: std::sync::mpsc::Receiver<Wave>,
    wave_path: &(dyn Fn(usize) -> PathBuf + Sync),
    meta: &TableMeta,
    options: &WriterOptions,
    n_joints: usize,
) -> Result<(TableWriter, Tally), GenError> {
    let mut tally = Tally::default();
    for wave in waves {
        if wave.checkpoint {
            let path = wave_path(wave.index);
            let mut file = FileWriter::create(&path, FileKind::Grasps, meta, options)?;
            for chunk in wave.rows.chunks(options.batch_rows.max(1)) {
                let batch = grasps_batch(chunk, n_joints).map_err(|source| {
                    graspmap_table::WriteError::Arrow {
                        path: path.clone(),
                        source,
                    }
                })?;
                file.write(&batch)?;
            }
            file.close()?.commit()?;
        }
        for row in wave.rows {
            tally.rows += 1;
            *tally
                .by_status
                .entry(row.status.as_str().to_owned())
                .or_insert(0) += 1;
            if let Some(s) = &row.strategy {
                *tally.by_strategy.entry(s.clone()).or_insert(0) += 1;
                tally.recovered += row.recovered as u64;
            }
            writer.push(row)?;
        }
    }
    Ok((writer, tally))
}

/// The rows of a checkpointed wave.
fn read_wave(path: &Path, n_joints: usize) -> Result<Vec<GraspRow>, GenError> {
    let file = open_file(path, FileKind::Grasps)?;
    let mut rows = Vec::new();
    for batch in file.batches {
        let batch = batch.map_err(|source| graspmap_table::ReadError::Arrow {
            path: path.to_owned(),
            source,
        })?;
        let decoded = graspmap_table::read::decode_grasps(&batch, n_joints).map_err(|e| {
            graspmap_table::ReadError::Decode {
                path: path.to_owned(),
                source: e,
            }
        })?;
        rows.extend(decoded);
    }
    Ok(rows)
}
