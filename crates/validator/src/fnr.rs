//! The false-negative estimate: how many poses a table marks unreachable are in fact reachable.
//!
//! A seeded random sample of the rows marked unreachable with status `joint_limit`, `singular`
//! or `not_converged` ([`STATUSES`]) is drawn during the row pass. Rows that failed on floor or
//! self-collision are left out (another IK reaching them would not contradict the table: the
//! straight-line path from home collided) and so are `out_of_reach` rows, which the reach bound
//! rejected without a solve; those can be sampled separately as a check of the bound.
//!
//! For each sampled row, Levenberg–Marquardt ([`levenberg_marquardt`]) — an IK that follows no
//! path, unlike the sweep's straight-line RMRC — is started from, in order:
//!
//! 1. stored solutions of other orientations of the same node (up to `fn_seeds_per_node`, a
//!    seeded uniform choice among the node's reachable rows);
//! 2. stored solutions of the grid neighbours (same choice per node);
//! 3. `fn_starts` configurations drawn uniformly within the joint limits (±π for an unlimited
//!    joint).
//!
//! The first start that reaches the target within the table's tolerance, within the limits and
//! free of floor and self-collision at the solution makes the row a *false negative*. The share
//! found, with its Wilson interval, estimates the share of all rows of those statuses that are
//! reachable, and converts to the table's recall ([`crate::stats`]). Each row's random starts come
//! from its own stream `(seed, node_id, orient_id)`, so the result does not depend on the thread
//! count.
//!
//! What "reachable" means here: some collision-free configuration within the limits puts the TCP
//! on the target. The table's own criterion is stricter (a straight-line RMRC path from home), so
//! the estimate bounds what a better solver could add, not a defect of the paper's method.

use std::collections::BTreeMap;
use std::time::Instant;

use graspmap_kinematics::{LmOptions, Model, Pose, Stop, forward_kinematics, levenberg_marquardt};
use graspmap_table::{GraspRow, Quat, Sampling, Status};
use rayon::prelude::*;

use crate::checks::robot::RobotCheck;
use crate::coverage::neighbours;
use crate::options::Options;
use crate::progress::Progress;
use crate::report::{
    FalseNegatives, FoundRow, OutOfReachSample, SeedKind, StatusSample, Tolerance,
};
use crate::rng::{Reservoir, SplitMix64, mix};
use crate::scan::Scan;
use crate::stats::{Proportion, Recall};

/// The statuses of the rows sampled for the estimate.
pub const STATUSES: [Status; 3] = [Status::JointLimit, Status::Singular, Status::NotConverged];

/// A row marked unreachable, kept for the estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Node id.
    pub node_id: u32,
    /// Orientation id.
    pub orient_id: u32,
    /// The status the table gives it.
    pub status: Status,
    /// Target position (m, arm base frame).
    pub position: [f64; 3],
    /// Target orientation (arm base frame).
    pub rotation: Quat,
}

impl Candidate {
    /// The candidate of a `grasps` row.
    pub fn of(row: &GraspRow) -> Candidate {
        Candidate {
            node_id: row.node_id,
            orient_id: row.orient_id,
            status: row.status,
            position: row.position,
            rotation: row.rotation,
        }
    }
}

/// Up to `per_node` stored solutions per node, a seeded uniform choice among the node's reachable
/// rows.
#[derive(Clone, Debug)]
pub struct NodeSeeds {
    per_node: usize,
    seed: u64,
    nodes: Vec<Option<Reservoir<Vec<f64>>>>,
}

impl NodeSeeds {
    /// Room for `node_count` nodes.
    pub fn new(node_count: usize, per_node: usize, seed: u64) -> NodeSeeds {
        NodeSeeds {
            per_node,
            seed,
            nodes: vec![None; node_count],
        }
    }

    /// Offers the stored solution `q` of a reachable row of `node_id`.
    pub fn offer(&mut self, node_id: u32, q: &[f64]) {
        if self.per_node == 0 {
            return;
        }
        let (per_node, seed) = (self.per_node, self.seed);
        if let Some(slot) = self.nodes.get_mut(node_id as usize) {
            slot.get_or_insert_with(|| {
                Reservoir::new(per_node, mix(seed ^ mix(u64::from(node_id) + 1)))
            })
            .offer_with(|| q.to_vec());
        }
    }

    /// The solutions kept for `node_id`.
    pub fn of(&self, node_id: u32) -> Vec<Vec<f64>> {
        self.nodes
            .get(node_id as usize)
            .and_then(|s| s.clone())
            .map(Reservoir::into_items)
            .unwrap_or_default()
    }
}

/// The outcome of the multi-start IK on one candidate.
struct Attempt {
    found: Option<FoundRow>,
}

fn attempt(
    model: &Model,
    data: &mut graspmap_kinematics::Data,
    sampling: &Sampling,
    seeds: &NodeSeeds,
    c: &Candidate,
    lm: &LmOptions,
    starts: usize,
    seed: u64,
) -> Attempt {
    let r = c.rotation;
    let target = Pose::from_quaternion([r.x, r.y, r.z, r.w], c.position);
    let mut starts_list: Vec<(SeedKind, Vec<f64>)> = seeds
        .of(c.node_id)
        .into_iter()
        .map(|q| (SeedKind::SameNode, q))
        .collect();
    let (nb, _) = neighbours(&sampling.grid, c.node_id);
    for id in nb {
        starts_list.extend(seeds.of(id).into_iter().map(|q| (SeedKind::Neighbour, q)));
    }
    let mut rng = SplitMix64::stream(seed, (u64::from(c.node_id) << 32) | u64::from(c.orient_id));
    for _ in 0..starts {
        let q = model
            .joints()
            .iter()
            .map(|j| {
                let (lo, hi) = if j.lower.is_finite() && j.upper.is_finite() {
                    (j.lower, j.upper)
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                rng.uniform(lo, hi)
            })
            .collect();
        starts_list.push((SeedKind::Random, q));
    }
    for (kind, q0) in starts_list {
        let out = levenberg_marquardt(model, data, &q0, &target, lm);
        if out.stop != Stop::Reached || !model.within_limits(&out.q, 0.0) {
            continue;
        }
        // Verify independently of the solver's own bookkeeping.
        let (dp, dr) = forward_kinematics(model, data, &out.q).distance(&target);
        if dp <= lm.tol_pos && dr <= lm.tol_rot {
            return Attempt {
                found: Some(FoundRow {
                    node_id: c.node_id,
                    orient_id: c.orient_id,
                    status: c.status.as_str().to_owned(),
                    seed: kind,
                    iterations: out.steps,
                    pos_err: dp,
                    rot_err: dr,
                    q: out.q.to_vec(),
                }),
            };
        }
    }
    Attempt { found: None }
}

fn search_all(
    model: &Model,
    sampling: &Sampling,
    seeds: &NodeSeeds,
    candidates: &[Candidate],
    lm: &LmOptions,
    options: &Options,
    progress: &dyn Progress,
) -> Vec<Option<FoundRow>> {
    candidates
        .par_iter()
        .map_init(
            || model.new_data(),
            |data, c| {
                let a = attempt(
                    model,
                    data,
                    sampling,
                    seeds,
                    c,
                    lm,
                    options.fn_starts,
                    options.seed,
                );
                progress.advance(1);
                a.found
            },
        )
        .collect()
}

/// Runs the estimate on the sampled `candidates` (and `out_of_reach` ones, if sampled) of a
/// table with `reachable` reachable rows. See the [module documentation](self).
#[allow(clippy::too_many_arguments)]
fn estimate(
    model: &Model,
    sampling: &Sampling,
    seeds: &NodeSeeds,
    candidates: Reservoir<Candidate>,
    out_of_reach: Option<Reservoir<Candidate>>,
    reachable: u64,
    tol: &Tolerance,
    options: &Options,
    progress: &dyn Progress,
) -> FalseNegatives {
    let started = Instant::now();
    let lm = LmOptions {
        tol_pos: tol.pos,
        tol_rot: tol.rot,
        check_collisions: true,
        ..options.lm.clone()
    };
    let population = candidates.seen();
    let mut sample = candidates.into_items();
    sample.sort_by_key(|c| (c.node_id, c.orient_id));
    let (oor_population, mut oor_sample) = match out_of_reach {
        Some(r) => (r.seen(), r.into_items()),
        None => (0, Vec::new()),
    };
    oor_sample.sort_by_key(|c| (c.node_id, c.orient_id));

    progress.start("false negatives", (sample.len() + oor_sample.len()) as u64);
    let found = search_all(model, sampling, seeds, &sample, &lm, options, progress);
    let found_oor = search_all(model, sampling, seeds, &oor_sample, &lm, options, progress);
    progress.finish();

    let mut by_status: BTreeMap<String, StatusSample> = BTreeMap::new();
    for (c, f) in sample.iter().zip(&found) {
        let s = by_status.entry(c.status.as_str().to_owned()).or_default();
        s.sampled += 1;
        s.found += u64::from(f.is_some());
    }
    let hits = found.iter().filter(|f| f.is_some()).count() as u64;
    let estimate = Proportion::wilson(hits, sample.len() as u64);
    let oor_hits = found_oor.iter().filter(|f| f.is_some()).count() as u64;
    FalseNegatives {
        ran: true,
        skipped: None,
        statuses: STATUSES.iter().map(|s| s.as_str()).collect(),
        population,
        recall: Some(Recall::from_false_negatives(
            reachable, population, &estimate,
        )),
        estimate: Some(estimate),
        by_status,
        out_of_reach: (!oor_sample.is_empty()).then(|| OutOfReachSample {
            population: oor_population,
            estimate: Proportion::wilson(oor_hits, oor_sample.len() as u64),
        }),
        random_starts: options.fn_starts,
        seeds_per_node: options.fn_seeds_per_node,
        lm_iterations: lm.max_iters,
        found: found.into_iter().chain(found_oor).flatten().collect(),
        elapsed_s: started.elapsed().as_secs_f64(),
    }
}

/// The estimate on the samples the row pass drew into `scan`, with each status's row count.
pub(crate) fn run(
    model: &Model,
    sampling: &Sampling,
    scan: &mut Scan,
    tol: &Tolerance,
    options: &Options,
    progress: &dyn Progress,
) -> FalseNegatives {
    let candidates = scan
        .fn_candidates
        .take()
        .expect("drawn when the estimate runs");
    let oor = scan.oor_candidates.take();
    let seeds = scan.seeds.take().expect("drawn when the estimate runs");
    let mut estimate = estimate(
        model,
        sampling,
        &seeds,
        candidates,
        oor,
        scan.reachable,
        tol,
        options,
        progress,
    );
    for status in STATUSES {
        estimate
            .by_status
            .entry(status.as_str().to_owned())
            .or_default()
            .population = scan.by_status.get(status.as_str()).copied().unwrap_or(0);
    }
    estimate
}

/// Why the estimate does not run: `fn_runs` says whether its samples were drawn (a robot that
/// fits and `fn_sample > 0`); if they were, the table failed its integrity checks.
pub(crate) fn skip_reason(options: &Options, robot: &RobotCheck, fn_runs: bool) -> &'static str {
    if fn_runs {
        "the table failed integrity checks"
    } else if options.fn_sample == 0 {
        "turned off (fn_sample = 0)"
    } else if robot.robot.is_none() {
        "no robot directory (--robot)"
    } else if robot.stale() {
        "the table is stale"
    } else {
        "the robot does not fit the table"
    }
}

impl FalseNegatives {
    /// The report of an estimate that did not run, for `reason`.
    pub(crate) fn skipped(reason: &str, options: &Options) -> FalseNegatives {
        FalseNegatives {
            ran: false,
            skipped: Some(reason.to_owned()),
            statuses: STATUSES.iter().map(|s| s.as_str()).collect(),
            population: 0,
            estimate: None,
            recall: None,
            by_status: BTreeMap::new(),
            out_of_reach: None,
            random_starts: options.fn_starts,
            seeds_per_node: options.fn_seeds_per_node,
            lm_iterations: options.lm.max_iters,
            found: Vec::new(),
            elapsed_s: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_seeds_keep_at_most_per_node_and_only_offered_nodes() {
        let mut s = NodeSeeds::new(4, 2, 9);
        for k in 0..10 {
            s.offer(1, &[f64::from(k)]);
        }
        s.offer(3, &[7.0]);
        s.offer(99, &[1.0]); // beyond the grid: ignored
        assert_eq!(s.of(1).len(), 2);
        assert!(s.of(1).iter().all(|q| q[0] < 10.0));
        assert_eq!(s.of(3), vec![vec![7.0]]);
        assert!(s.of(0).is_empty());
        assert!(NodeSeeds::new(2, 0, 1).of(0).is_empty());
    }
}
