//! The job's plan: the shard's nodes cut into waves, each wave reused from a checkpoint of an
//! interrupted run or solved.

use std::ops::Range;

use crate::output::RunOutput;
use crate::{GenError, Job};

/// What to do with one wave.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum WaveStep {
    /// Read the rows back from the wave's checkpoint.
    Resume {
        /// The wave's index.
        wave: usize,
    },
    /// Solve the wave's nodes.
    Solve {
        /// The wave's index.
        wave: usize,
        /// Its nodes.
        nodes: Range<u32>,
    },
}

/// The waves of a run, in order, and the nodes to solve.
#[derive(Clone, Debug)]
pub struct WavePlan {
    /// One step per wave, in wave order, up to where the run stops.
    pub steps: Vec<WaveStep>,
    /// The nodes of the [`WaveStep::Solve`] steps, in order: what the pool works through.
    pub nodes_to_solve: Vec<u32>,
    /// Poses of the shard, resumed or not.
    pub total_poses: u64,
    /// `Some(waves)` when [`Job::stop_after_waves`] cuts the run short after `waves` solved waves.
    pub stopped_early: Option<u32>,
}

impl WavePlan {
    /// The plan of `job`: waves of [`Job::wave_nodes`] nodes over the shard's node range; with
    /// [`Job::resume`], a wave whose checkpoint in `output` belongs to this table and holds all
    /// its rows is resumed; solving stops before the wave past [`Job::stop_after_waves`].
    ///
    /// # Errors
    ///
    /// [`GenError::Read`] when a checkpoint that belongs to this table cannot be read.
    pub fn new(job: &Job, output: &RunOutput) -> Result<WavePlan, GenError> {
        let range = job.shard.node_range(job.sampling.node_count() as u32);
        let n_orient = job.sampling.orientation_count();
        let wave_nodes = job.wave_nodes.max(1);
        let mut plan = WavePlan {
            steps: Vec::new(),
            nodes_to_solve: Vec::new(),
            total_poses: u64::from(range.end - range.start) * n_orient,
            stopped_early: None,
        };
        let mut solved_waves = 0u32;
        let starts = (range.start..range.end).step_by(wave_nodes as usize);
        for (wave, a) in starts.enumerate() {
            let nodes = a..(a + wave_nodes).min(range.end);
            let rows = u64::from(nodes.end - nodes.start) * n_orient;
            if job.resume && output.checkpoint_rows(wave)? == Some(rows) {
                plan.steps.push(WaveStep::Resume { wave });
                continue;
            }
            if job.stop_after_waves.is_some_and(|k| solved_waves >= k) {
                plan.stopped_early = Some(solved_waves);
                break;
            }
            solved_waves += 1;
            plan.nodes_to_solve.extend(nodes.clone());
            plan.steps.push(WaveStep::Solve { wave, nodes });
        }
        Ok(plan)
    }
}
