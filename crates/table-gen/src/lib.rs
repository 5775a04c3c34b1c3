//! The grasp table sweep behind the `table-gen` binary.
//!
//! [`run`] samples the hand poses of a [`graspmap_table::Sampling`] (the paper's spherical grid
//! and α/β orientations, or a uniform SO(3) grid), solves each with the strategy ladder of
//! `sweep.rs` ([`Sweeper`]) on a rayon pool (each node solved on its own, so the rows are the same for any thread
//! count and shard layout), checkpoints every wave of nodes to disk, and writes a versioned table
//! directory with `graspmap-table` (`docs/table-format.md`): `OUT/ROBOT/TABLE_ID/`.
//!
//! A run has three stages, each in its own (private) module:
//!
//! 1. **the plan** (`plan.rs`): the node range of the shard cut into waves, and for each wave
//!    whether a checkpoint of an interrupted run can be reused or its nodes must be solved;
//! 2. **the sweep** (`pool.rs`): the pool's threads take the nodes to solve one at a time, in id
//!    order, from a shared counter (no thread waits at the end of a wave for another's last node),
//!    and the calling thread puts their rows back in node order, wave by wave;
//! 3. **the output** (`output.rs`): one object owns the run's files — the staging directory
//!    `OUT/ROBOT/.TABLE_ID.partial/K-of-N/`, the wave checkpoints in it, the table being written in
//!    its `table/` by a writer thread while the pool computes the next nodes, and the final move
//!    into `OUT/ROBOT/TABLE_ID/` (renamed whole for an unsharded run; for a shard, its part files
//!    moved with the part manifest last).
//!
//! Every file is written under a temporary name and renamed when complete, so a run killed at any
//! point leaves at most finished waves behind, all under `.partial/`, and [`Job::resume`] picks
//! them up.

#![warn(missing_docs)]

mod output;
mod plan;
mod pool;
pub mod presets;
mod seeds;
mod settings;
mod sweep;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use graspmap_kinematics::{
    Contact, JointKind as KinJointKind, check_collisions, forward_kinematics, write_srdf,
};
use graspmap_robot::Robot;
use graspmap_table::manifest::JointKind;
use graspmap_table::{JointInfo, Manifest, RunInfo, RunInputs, Sampling, Shard, TableMeta};

pub use presets::Overrides;
pub use settings::SolverSettings;
pub use sweep::Sweeper;

/// The generator version recorded in every table (and hashed into its id).
pub const GENERATOR_VERSION: &str = concat!("graspmap-table-gen ", env!("CARGO_PKG_VERSION"));

/// Why a run failed. Each variant names the file, field or setting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GenError {
    /// A robot directory or bare URDF that cannot be used.
    #[error(transparent)]
    Robot(graspmap_robot::RobotError),
    /// The home configuration is in collision, so that no straight line from it is free.
    #[error(
        "{origin}: the home configuration {home:?} is in collision ({contact}){hint}; give a free \
         `home` (robot.toml, or --home), a floor below it (--floor-z), or an SRDF that allows the pair"
    )]
    HomeInCollision {
        /// The robot's directory or URDF.
        origin: String,
        /// The home configuration (rad or m).
        home: Vec<f64>,
        /// What touches, by link names.
        contact: String,
        /// What else explains it, starting with `"; "`, or empty: how the home was chosen when
        /// none was given, and the pairs in contact everywhere that the SRDF leaves checked.
        hint: String,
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

impl GenError {
    /// Whether the error is about the run's input (the robot, the preset, the settings) rather
    /// than a failure while running (a file that cannot be written, a full disk).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            GenError::Robot(_)
                | GenError::HomeInCollision { .. }
                | GenError::UnknownPreset { .. }
                | GenError::UnknownScheme(_)
                | GenError::Sampling { .. }
                | GenError::Meta(_)
        )
    }
}

/// One table-generation run.
#[derive(Clone, Debug)]
pub struct Job {
    /// The robot.
    pub robot: Robot,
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
    /// Stop after this many waves, leaving the checkpoints (for tests of interrupted runs).
    /// `None`: run to the end.
    pub stop_after_waves: Option<u32>,
}

/// Progress, reported after every node and every resumed wave.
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
    /// A complete table (or this shard's part) with the same id existed and was kept.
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
            robot: &self.robot.config.name,
            urdf: self.robot.urdf_text.as_bytes(),
            robot_toml: self.robot.toml_text.as_bytes(),
            generator_version: GENERATOR_VERSION,
            sampling: self.sampling.clone(),
            solver: serde_json::to_value(&self.solver).expect("settings serialise"),
            joint_names: self
                .robot
                .arm
                .joints()
                .iter()
                .map(|j| j.name.clone())
                .collect(),
            shard: self.shard,
            robot_files: self.robot.files.clone(),
        })?)
    }

    /// `out/ROBOT/TABLE_ID/`; `out/ROBOT-ARM/TABLE_ID/` for an arm of `[arms.ARM]`.
    pub fn table_dir(&self) -> Result<PathBuf, GenError> {
        Ok(self.robot_dir().join(self.meta()?.table_id))
    }

    /// The folder of the robot's tables: `out/ROBOT/`, or `out/ROBOT-ARM/` for an arm of
    /// `[arms.ARM]`, so that each arm's folder holds its own tables.
    pub fn robot_dir(&self) -> PathBuf {
        let c = &self.robot.config;
        match &c.other_arm {
            None => self.out.join(&c.name),
            Some(arm) => self.out.join(format!("{}-{arm}", c.name)),
        }
    }

    /// Checks what the sweep assumes of the robot: every path starts at home, so home must be
    /// free of the floor and of self-collision.
    ///
    /// # Errors
    ///
    /// [`GenError::HomeInCollision`] naming the links in contact.
    pub fn check(&self) -> Result<(), GenError> {
        let model = &self.robot.arm;
        let mut data = model.new_data();
        forward_kinematics(model, &mut data, self.robot.home());
        let contact = match check_collisions(model, &data) {
            Contact::Free => return Ok(()),
            c => graspmap_robot::describe_contact(model, c),
        };
        let mut hint = String::new();
        if let Some(choice) = &self.robot.home_choice {
            hint.push_str(&format!("; no home was given, so it is {}", choice.source));
        }
        if !self.robot.srdf_misses.is_empty() {
            hint.push_str(&format!(
                "; the SRDF does not disable {}, in contact at every one of {} sampled \
                 configurations (`table-gen --write-srdf FILE` writes an SRDF that adds them, for \
                 review)",
                pair_list(&self.robot.srdf_misses),
                graspmap_robot::AUTO_DISABLE_SAMPLES
            ));
        }
        Err(GenError::HomeInCollision {
            origin: origin(&self.robot),
            home: self.robot.home().to_vec(),
            contact,
            hint,
        })
    }
}

/// Where the robot came from, for messages: its directory or URDF.
pub fn origin(robot: &Robot) -> String {
    match &robot.source {
        graspmap_table::RobotSource::Dir { dir } => dir.display().to_string(),
        graspmap_table::RobotSource::Urdf { urdf, .. } => urdf.display().to_string(),
    }
}

/// Link pairs in words: `a–b, c–d`.
pub fn pair_list(pairs: &[(String, String)]) -> String {
    pairs
        .iter()
        .map(|(a, b)| format!("{a}–{b}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The SRDF of the pairs `robot`'s models do not check beyond same and adjacent bodies: those of
/// robot.toml (`User`), of its SRDF (their reasons) and the ones in contact everywhere (`Always`),
/// each pair once; the links allowed to touch the floor, which an SRDF cannot say, in its comment.
/// With an SRDF that leaves pairs in contact everywhere checked ([`Robot::srdf_misses`]), those
/// too (`Always`), and its named states, so that the file written can replace it. What
/// `table-gen --write-srdf` writes, for review.
pub fn unchecked_pairs_srdf(robot: &Robot) -> String {
    let mut pairs: Vec<(String, String, String)> = Vec::new();
    let mut floor = Vec::new();
    let robot_pairs = robot
        .config
        .collision
        .allowed
        .iter()
        .map(|[a, b]| (a.clone(), b.clone(), "User".to_owned()));
    let srdf_pairs = robot.srdf.iter().flat_map(|s| {
        s.pairs
            .iter()
            .map(|p| (p.link1.clone(), p.link2.clone(), p.reason.clone()))
    });
    let auto = robot
        .auto_disabled
        .iter()
        .map(|(a, b)| (a.clone(), b.clone(), "Always".to_owned()));
    let misses = robot
        .srdf_misses
        .iter()
        .map(|(a, b)| (a.clone(), b.clone(), "Always".to_owned()));
    for (a, b, reason) in robot_pairs.chain(srdf_pairs).chain(auto).chain(misses) {
        if a == "floor" || b == "floor" {
            floor.push(if a == "floor" { b } else { a });
        } else if !pairs
            .iter()
            .any(|(x, y, _)| (x, y) == (&a, &b) || (x, y) == (&b, &a))
        {
            pairs.push((a, b, reason));
        }
    }
    let mut comment = format!(
        "Pairs not checked by table-gen for {} (same and adjacent bodies aside).",
        origin(robot)
    );
    if !floor.is_empty() {
        comment.push_str(&format!(
            " Links allowed to touch the floor (not expressible in an SRDF): {}.",
            floor.join(", ")
        ));
    }
    if !robot.srdf_misses.is_empty() {
        comment.push_str(&format!(
            " Added to the given SRDF's pairs, in contact at every one of {} sampled \
             configurations and checked until disabled: {}.",
            graspmap_robot::AUTO_DISABLE_SAMPLES,
            pair_list(&robot.srdf_misses)
        ));
    }
    // The given SRDF's named states stay: the file may replace it.
    let states = robot.srdf.as_ref().map_or(&[][..], |s| &s.states[..]);
    write_srdf(&robot.config.name, &pairs, states, &comment)
}

fn joint_infos(robot: &Robot) -> Vec<JointInfo> {
    robot
        .arm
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

/// Runs `job`, calling `progress` as nodes are done.
///
/// # Errors
///
/// A [`GenError`]; on bad input ([`GenError::is_bad_input`]) nothing is written.
pub fn run(job: &Job, progress: &(dyn Fn(Progress) + Sync)) -> Result<Outcome, GenError> {
    let start = Instant::now();
    job.check()?;
    let meta = job.meta()?;
    let output = output::RunOutput::new(job, meta.clone());
    if output.part_exists() && !job.force {
        return Ok(Outcome::Kept {
            dir: output.table_dir().to_path_buf(),
        });
    }
    output.prepare(job.resume)?;
    let plan = plan::WavePlan::new(job, &output)?;
    let swept = pool::sweep(job, &plan, &output, progress)?;
    if let Some(waves) = plan.stopped_early {
        output.abandon(swept.writer)?;
        return Ok(Outcome::Interrupted { waves });
    }
    let run_info = RunInfo {
        joints: joint_infos(&job.robot),
        wall_time_s: start.elapsed().as_secs_f64(),
        threads: swept.threads as u32,
        robot_source: Some(job.robot.source.clone()),
        auto_disabled_pairs: job
            .robot
            .auto_disabled
            .iter()
            .map(|(a, b)| [a.clone(), b.clone()])
            .collect(),
    };
    let committed = output.commit(swept.writer, run_info, job.force)?;
    let tally = swept.tally;
    Ok(Outcome::Written(Box::new(Summary {
        dir: output.table_dir().to_path_buf(),
        table_id: meta.table_id.clone(),
        rows: tally.rows,
        reachable: tally.by_status.get("reached").copied().unwrap_or(0),
        recovered: tally.recovered,
        by_strategy: tally.by_strategy,
        by_status: tally.by_status,
        wall_time_s: start.elapsed().as_secs_f64(),
        solved: swept.solved,
        threads: swept.threads,
        complete: committed.complete,
        manifest: committed.manifest,
    })))
}
