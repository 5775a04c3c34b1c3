//! The false-negative estimate: how many of the poses a table marks unreachable are reachable,
//! and so the table's recall.
//!
//! **Population.** Every unreached row that no bound rejected: the statuses of [`STATUSES`],
//! where `floor_collision` and `self_collision` count only with `steps > 0` (the solver ran and
//! its path collided; another configuration may reach the pose cleanly). Rows a bound rejected
//! without solving — `out_of_reach` (the reach bounds) and `floor_collision` / `self_collision`
//! with `steps = 0` (the checks at the TCP) — are claimed unreachable for every configuration
//! (spec §7.4); they are sampled apart ([`Bound`]) as a check of those bounds, and any of them
//! found reachable is a [`IssueKind::Bound`] finding.
//!
//! **Sample.** The row pass keeps a seeded uniform reservoir per status; after it,
//! [`allocate`] splits `fn_sample` over the statuses by their row counts and each reservoir is
//! cut down to its share, uniformly.
//!
//! **Estimator** ([`Estimator`]), independent of the table's generator: no stored solution,
//! home configuration or path is used.
//!
//! * `analytic`: where the arm's geometry admits one ([`AnalyticIk`]), the closed-form
//!   inverse kinematics gives every branch; a row is reachable when one of them, in a `2π` copy
//!   within the limits, is free of floor and self-collision. Exact but for poses within the
//!   tolerance of the workspace boundary and outside it.
//! * `global_search`: otherwise (the Panda, any arm not detected), [`global_search`] from the
//!   configurations of a bank of FK samples nearest the target pose and from uniform random
//!   ones, each refined by damped Newton with null-space moves. It can miss a reachable pose
//!   whose valid configurations no seed's basin reaches.
//!
//! Either way a solution counts only when it passes the checks of a stored row: FK within the
//! table's tolerance, within the manifest's limits, free of floor and self-collision
//! (the checks of `checks/fk.rs` and `checks/rows.rs`). Each row's random choices come from its own stream
//! `(seed, node_id, orient_id)`, so the result does not depend on the thread count.
//!
//! **Estimate.** Per status the share found with its Wilson interval; over the population the
//! strata weighted by their row counts with the stratified Wilson interval
//! ([`StratifiedShare`]); and the recall `R / (R + p̂ · N)` ([`Recall`]).
//!
//! What "reachable" means: some collision-free configuration within the limits puts the TCP on
//! the target. The table's own criterion may be stricter (the paper's straight-line RMRC path
//! from home), so the estimate bounds what a better solver could add.

use std::collections::BTreeMap;
use std::time::Instant;

use graspmap_kinematics::analytic::{AnalyticIk, Branches, Family};
use graspmap_kinematics::global::{GlobalOptions, PoseBank, SeedOrigin, global_search};
use graspmap_kinematics::{
    Contact, Data, Model, Pose, check_floor, check_self, forward_kinematics,
};
use graspmap_table::{GraspRow, Quat, Status};
use rayon::prelude::*;

use crate::checks::Line;
use crate::checks::fk::check_solution;
use crate::checks::robot::RobotCheck;
use crate::checks::rows::check_limits;
use crate::error::Error;
use crate::findings::{Issue, IssueKind};
use crate::options::{EstimatorChoice, Options};
use crate::progress::Progress;
use crate::report::{
    BoundSample, EstimatorInfo, FalseNegatives, FoundRow, SeedKind, StatusSample, Tolerance,
};
use crate::rng::{Reservoir, SplitMix64, mix};
use crate::stats::{Proportion, Recall, StratifiedShare, Stratum, allocate};

/// The statuses of the population, one stratum each (`floor_collision` and `self_collision`
/// with `steps > 0` only).
pub const STATUSES: [Status; 5] = [
    Status::JointLimit,
    Status::Singular,
    Status::NotConverged,
    Status::FloorCollision,
    Status::SelfCollision,
];

/// A bound that rejects rows without solving, checked by a separate sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// The reach bounds: status `out_of_reach`.
    Reach,
    /// The floor and self-collision checks at the TCP: status `floor_collision` or
    /// `self_collision` with `steps = 0`.
    TcpChecks,
}

impl Bound {
    /// The name in reports: `reach`, `tcp_checks`.
    pub fn as_str(self) -> &'static str {
        match self {
            Bound::Reach => "reach",
            Bound::TcpChecks => "tcp_checks",
        }
    }

    /// The bound that rejected `row` without solving, if one did.
    pub fn of(row: &GraspRow) -> Option<Bound> {
        match row.status {
            Status::OutOfReach => Some(Bound::Reach),
            Status::FloorCollision | Status::SelfCollision if row.steps == 0 => {
                Some(Bound::TcpChecks)
            }
            _ => None,
        }
    }

    fn describe(self, status: &str) -> String {
        match self {
            Bound::Reach => "status out_of_reach (the reach bounds)".to_owned(),
            Bound::TcpChecks => format!("status {status} with steps = 0 (the checks at the TCP)"),
        }
    }
}

/// The stratum of an unreached row in the population, or `None` (reached, or rejected by a
/// bound).
pub fn stratum_of(row: &GraspRow) -> Option<usize> {
    if Bound::of(row).is_some() {
        return None;
    }
    STATUSES.iter().position(|&s| s == row.status)
}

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

    fn target(&self) -> Pose {
        let r = self.rotation;
        Pose::from_quaternion([r.x, r.y, r.z, r.w], self.position)
    }
}

/// Streams of the seeded random choices, one per sample.
const STREAM_STRATA: u64 = 2;
const STREAM_REACH: u64 = 3;
const STREAM_TCP: u64 = 4;
const STREAM_CUT: u64 = 5;
const STREAM_BANK: u64 = 6;

/// The samples the row pass draws: a reservoir per stratum, large enough for any allocation,
/// and one per bound.
#[derive(Clone, Debug)]
pub(crate) struct Samples {
    strata: Vec<Reservoir<Candidate>>,
    reach: Reservoir<Candidate>,
    tcp: Reservoir<Candidate>,
}

impl Samples {
    /// Empty samples for `options`.
    pub fn new(options: &Options) -> Samples {
        let seed = |stream| SplitMix64::stream(options.seed, stream).next_u64();
        Samples {
            strata: (0..STATUSES.len())
                .map(|h| Reservoir::new(options.fn_sample, mix(seed(STREAM_STRATA) ^ h as u64)))
                .collect(),
            reach: Reservoir::new(options.fn_sample_out_of_reach, seed(STREAM_REACH)),
            tcp: Reservoir::new(options.fn_sample_rejected, seed(STREAM_TCP)),
        }
    }

    /// Offers an unreached row that passed the row checks.
    pub fn offer(&mut self, row: &GraspRow) {
        let pool = match (Bound::of(row), stratum_of(row)) {
            (Some(Bound::Reach), _) => &mut self.reach,
            (Some(Bound::TcpChecks), _) => &mut self.tcp,
            (None, Some(h)) => &mut self.strata[h],
            (None, None) => return,
        };
        pool.offer_with(|| Candidate::of(row));
    }
}

/// A method that decides whether a pose is reachable, independent of the table's generator.
/// See the [module documentation](self).
#[derive(Debug)]
pub enum Estimator {
    /// The closed form of the arm (boxed: it is ten times the size of the other variant).
    Analytic(Box<AnalyticIk>),
    /// The global search with its bank.
    Global {
        /// The bank of FK samples.
        bank: PoseBank,
        /// Seeds and solver.
        options: GlobalOptions,
    },
}

impl Estimator {
    /// The estimator `choice` for `model`, with the table's tolerances `tol`.
    ///
    /// # Errors
    ///
    /// [`Error::Options`] for [`EstimatorChoice::Analytic`] on an arm without a closed form.
    pub fn new(
        model: &Model,
        choice: EstimatorChoice,
        tol: &Tolerance,
        options: &Options,
    ) -> Result<Estimator, Error> {
        let analytic = match choice {
            EstimatorChoice::Global => None,
            _ => match AnalyticIk::new(model) {
                Ok(ik) => Some(ik),
                Err(e) if choice == EstimatorChoice::Analytic => {
                    return Err(Error::Options {
                        setting: "fn_estimator",
                        reason: format!("the arm has no closed-form inverse kinematics: {e}"),
                    });
                }
                Err(_) => None,
            },
        };
        Ok(match analytic {
            Some(ik) => Estimator::Analytic(Box::new(ik)),
            None => {
                let mut newton = options.newton.clone();
                newton.tol_pos = tol.pos;
                newton.tol_rot = tol.rot;
                newton.check_collisions = true;
                let seed = SplitMix64::stream(options.seed, STREAM_BANK).next_u64();
                Estimator::Global {
                    bank: PoseBank::new(model, options.fn_bank, seed),
                    options: GlobalOptions {
                        bank_seeds: options.fn_bank_seeds,
                        random_starts: options.fn_starts,
                        newton,
                        ..GlobalOptions::default()
                    },
                }
            }
        })
    }

    /// A configuration reaching `target` (the TCP pose in the arm base frame) within the
    /// model's joint limits and free of floor and self-collision, if the estimator finds one
    /// (within the tolerances it was built with, for the global search); `rng` draws the global
    /// search's seeds. Cost: the closed form's branches, or up to every seed of the global
    /// search.
    ///
    /// ```
    /// use graspmap_kinematics::forward_kinematics;
    /// use graspmap_robot::Robot;
    /// use graspmap_validator::fnr::Estimator;
    /// use graspmap_validator::report::Tolerance;
    /// use graspmap_validator::rng::SplitMix64;
    /// use graspmap_validator::{EstimatorChoice, Options};
    /// let robot = Robot::from_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/ur5"))?;
    /// let tol = Tolerance { pos: 1e-4, rot: 1e-3, source: "default" };
    /// let ik = Estimator::new(&robot.arm, EstimatorChoice::Auto, &tol, &Options::default())?;
    /// let target = *forward_kinematics(&robot.arm, &mut robot.arm.new_data(), robot.home());
    /// let q = ik.solution(&robot.arm, &target, &mut SplitMix64::new(1)).expect("home is reachable");
    /// let (dp, dr) = forward_kinematics(&robot.arm, &mut robot.arm.new_data(), &q).distance(&target);
    /// assert!(dp < 1e-9 && dr < 1e-9);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn solution(&self, model: &Model, target: &Pose, rng: &mut SplitMix64) -> Option<Vec<f64>> {
        let mut scratch = Scratch {
            data: model.new_data(),
            branches: Branches::default(),
            nearest: Vec::new(),
        };
        self.search(model, &mut scratch, target, rng)
            .map(|(q, _, _)| q)
    }

    /// What the report says about it (`rejected`: solutions that failed the checks).
    fn info(&self, rejected: u64) -> EstimatorInfo {
        match self {
            Estimator::Analytic(ik) => EstimatorInfo {
                name: "analytic",
                family: Some(ik.family().as_str()),
                detail: format!(
                    "closed-form inverse kinematics ({}), every branch and 2π copy within the limits",
                    match ik.family() {
                        Family::ParallelTriple => "joints 2-4 parallel, axes 5 and 6 meeting",
                        Family::SphericalWrist => "spherical wrist, axes 2 and 3 parallel",
                        _ => "closed form",
                    }
                ),
                bank_size: None,
                bank_seeds: None,
                newton_iterations: None,
                null_samples: None,
                rejected_solutions: rejected,
            },
            Estimator::Global { bank, options } => EstimatorInfo {
                name: "global_search",
                family: None,
                detail: format!(
                    "global search: {} seeds from a bank of {} FK samples nearest the target and {} uniform ones, damped Newton ({} iterations, {} null-space steps)",
                    options.bank_seeds,
                    bank.len(),
                    options.random_starts,
                    options.newton.max_iters,
                    options.newton.null_samples
                ),
                bank_size: Some(bank.len()),
                bank_seeds: Some(options.bank_seeds),
                newton_iterations: Some(options.newton.max_iters),
                null_samples: Some(options.newton.null_samples),
                rejected_solutions: rejected,
            },
        }
    }

    fn random_starts(&self) -> usize {
        match self {
            Estimator::Analytic(_) => 0,
            Estimator::Global { options, .. } => options.random_starts,
        }
    }

    /// Candidate solutions of `target`, first valid one by the estimator's own checks, with how
    /// it was found and its Newton iterations.
    fn search(
        &self,
        model: &Model,
        scratch: &mut Scratch,
        target: &Pose,
        rng: &mut SplitMix64,
    ) -> Option<(Vec<f64>, SeedKind, u32)> {
        match self {
            Estimator::Analytic(ik) => {
                ik.branches_into(target, &mut scratch.branches);
                for b in scratch.branches.iter() {
                    let Some(q) = ik.within_limits(b) else {
                        continue;
                    };
                    forward_kinematics(model, &mut scratch.data, &q);
                    if check_floor(model, &scratch.data) == Contact::Free
                        && check_self(model, &scratch.data) == Contact::Free
                    {
                        return Some((q.to_vec(), SeedKind::Analytic, 0));
                    }
                }
                None
            }
            Estimator::Global { bank, options } => {
                let (found, _) = global_search(
                    model,
                    &mut scratch.data,
                    bank,
                    target,
                    options,
                    rng,
                    &mut scratch.nearest,
                );
                found.map(|f| {
                    let seed = match f.seed {
                        SeedOrigin::Bank => SeedKind::Bank,
                        SeedOrigin::Random => SeedKind::Random,
                    };
                    (f.q.to_vec(), seed, f.iterations)
                })
            }
        }
    }
}

/// Per-thread workspace of the search.
struct Scratch {
    data: Data,
    branches: Branches,
    nearest: Vec<usize>,
}

/// What the search made of one candidate.
enum Verdict {
    Found(FoundRow),
    NotFound,
    /// The estimator returned a solution that fails the checks of a stored row.
    Rejected,
}

/// Searches `c` and checks the solution as a stored row's `q` would be checked.
fn decide(
    model: &Model,
    estimator: &Estimator,
    scratch: &mut Scratch,
    c: &Candidate,
    tol: &Tolerance,
    limits: Option<&[(f64, f64)]>,
    seed: u64,
) -> Verdict {
    let target = c.target();
    let mut rng = SplitMix64::stream(seed, (u64::from(c.node_id) << 32) | u64::from(c.orient_id));
    let Some((q, kind, iterations)) = estimator.search(model, scratch, &target, &mut rng) else {
        return Verdict::NotFound;
    };
    let within = limits.is_none_or(|l| check_limits(&q, l).is_none());
    let (broken, dp, dr) = check_solution(model, &mut scratch.data, &q, &target, tol);
    if !within || broken.is_some() {
        return Verdict::Rejected;
    }
    Verdict::Found(FoundRow {
        node_id: c.node_id,
        orient_id: c.orient_id,
        status: c.status.as_str().to_owned(),
        seed: kind,
        iterations,
        pos_err: dp,
        rot_err: dr,
        q,
    })
}

/// The limits the solutions are checked against (those of the stored rows' `q` check), and the
/// tolerances.
pub(crate) struct Checks<'a> {
    /// The tolerances of the FK check.
    pub tol: &'a Tolerance,
    /// The joint limits of the `q` check.
    pub limits: Option<&'a [(f64, f64)]>,
}

/// Runs the estimate on the `samples` of a table with `reachable` reachable rows; returns the
/// report's section and the `bound` findings.
///
/// # Errors
///
/// [`Error::Options`] when the estimator chosen does not apply to the arm.
pub(crate) fn run(
    model: &Model,
    samples: Samples,
    reachable: u64,
    checks: &Checks<'_>,
    options: &Options,
    progress: &dyn Progress,
) -> Result<(FalseNegatives, Vec<Issue>), Error> {
    let started = Instant::now();
    let estimator = Estimator::new(model, options.fn_estimator, checks.tol, options)?;
    let population: Vec<u64> = samples.strata.iter().map(Reservoir::seen).collect();
    let sizes = allocate(options.fn_sample as u64, &population);
    let mut cut = SplitMix64::stream(options.seed, STREAM_CUT);
    let mut strata: Vec<Vec<Candidate>> = samples
        .strata
        .into_iter()
        .zip(&sizes)
        .map(|(r, &n)| subsample(r.into_items(), n as usize, &mut cut))
        .collect();
    let (reach_rows, tcp_rows) = (samples.reach.seen(), samples.tcp.seen());
    let mut reach = samples.reach.into_items();
    let mut tcp = samples.tcp.into_items();
    for list in strata.iter_mut().chain([&mut reach, &mut tcp]) {
        list.sort_by_key(|c| (c.node_id, c.orient_id));
    }
    let all: Vec<&Candidate> = strata.iter().flatten().chain(&reach).chain(&tcp).collect();
    progress.start("false negatives", all.len() as u64);
    let verdicts: Vec<Verdict> = all
        .par_iter()
        .map_init(
            || Scratch {
                data: model.new_data(),
                branches: Branches::default(),
                nearest: Vec::new(),
            },
            |scratch, c| {
                let v = decide(
                    model,
                    &estimator,
                    scratch,
                    c,
                    checks.tol,
                    checks.limits,
                    options.seed,
                );
                progress.advance(1);
                v
            },
        )
        .collect();
    progress.finish();

    let rejected = verdicts
        .iter()
        .filter(|v| matches!(v, Verdict::Rejected))
        .count() as u64;
    let found: Vec<Option<FoundRow>> = verdicts
        .into_iter()
        .map(|v| match v {
            Verdict::Found(f) => Some(f),
            _ => None,
        })
        .collect();
    // Per stratum, in the order of `all`.
    let mut at = 0;
    let mut by_status = BTreeMap::new();
    let mut stratum_counts = Vec::with_capacity(STATUSES.len());
    for (h, list) in strata.iter().enumerate() {
        let hits = found[at..at + list.len()].iter().flatten().count() as u64;
        at += list.len();
        let s = Stratum {
            population: population[h],
            sampled: list.len() as u64,
            found: hits,
        };
        let p = Proportion::wilson(hits, s.sampled);
        by_status.insert(
            STATUSES[h].as_str().to_owned(),
            StatusSample {
                population: s.population,
                sampled: s.sampled,
                found: s.found,
                share: p.share,
                ci_low: p.ci_low,
                ci_high: p.ci_high,
            },
        );
        stratum_counts.push(s);
    }
    let estimate = StratifiedShare::estimate(&stratum_counts);
    let total: u64 = population.iter().sum();
    let mut issues = Vec::new();
    let mut bounds = Vec::new();
    for (bound, list, rows) in [
        (Bound::Reach, &reach, reach_rows),
        (Bound::TcpChecks, &tcp, tcp_rows),
    ] {
        let finds = &found[at..at + list.len()];
        at += list.len();
        for (c, f) in list.iter().zip(finds) {
            if let Some(f) = f {
                issues.push(Issue::row(
                    IssueKind::Bound,
                    c.node_id,
                    c.orient_id,
                    format!(
                        "{} but q = {:?} reaches the target ({:.1e} m, {:.1e} rad) within the limits and free of collisions: the bound is wrong",
                        bound.describe(c.status.as_str()),
                        f.q,
                        f.pos_err,
                        f.rot_err
                    ),
                ));
            }
        }
        let hits = finds.iter().flatten().count() as u64;
        bounds.push((!list.is_empty()).then(|| BoundSample {
            bound: bound.as_str(),
            population: rows,
            estimate: Proportion::wilson(hits, list.len() as u64),
        }));
    }
    let rejected_at_tcp = bounds.pop().flatten();
    let out_of_reach = bounds.pop().flatten();
    let report = FalseNegatives {
        ran: true,
        skipped: None,
        estimator: Some(estimator.info(rejected)),
        statuses: STATUSES.iter().map(|s| s.as_str()).collect(),
        population: total,
        recall: Some(Recall::from_estimate(reachable, total, &estimate)),
        estimate: Some(estimate),
        by_status,
        out_of_reach,
        rejected_at_tcp,
        random_starts: estimator.random_starts(),
        seeds_per_node: 0,
        lm_iterations: 0,
        found: in_table_order(found, strata.iter().map(Vec::len).sum()),
        elapsed_s: started.elapsed().as_secs_f64(),
    };
    Ok((report, issues))
}

/// The rows found: those of the population (the first `population` entries) in table order,
/// then those of the bound samples.
fn in_table_order(found: Vec<Option<FoundRow>>, population: usize) -> Vec<FoundRow> {
    let mut rows: Vec<(bool, FoundRow)> = found
        .into_iter()
        .enumerate()
        .filter_map(|(i, f)| f.map(|f| (i >= population, f)))
        .collect();
    rows.sort_by_key(|(bound, f)| (*bound, f.node_id, f.orient_id));
    rows.into_iter().map(|(_, f)| f).collect()
}

/// `n` of `items`, a uniform choice (a seeded partial shuffle); all of them when fewer.
fn subsample(mut items: Vec<Candidate>, n: usize, rng: &mut SplitMix64) -> Vec<Candidate> {
    let n = n.min(items.len());
    for i in 0..n {
        let j = i + rng.below((items.len() - i) as u64) as usize;
        items.swap(i, j);
    }
    items.truncate(n);
    items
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
    pub(crate) fn skipped(reason: &str) -> FalseNegatives {
        FalseNegatives {
            ran: false,
            skipped: Some(reason.to_owned()),
            estimator: None,
            statuses: STATUSES.iter().map(|s| s.as_str()).collect(),
            population: 0,
            estimate: None,
            recall: None,
            by_status: BTreeMap::new(),
            out_of_reach: None,
            rejected_at_tcp: None,
            random_starts: 0,
            seeds_per_node: 0,
            lm_iterations: 0,
            found: Vec::new(),
            elapsed_s: 0.0,
        }
    }
}

/// The report's line of the bound checks.
pub(crate) fn lines(fnr: &FalseNegatives) -> Vec<Line> {
    let samples: Vec<&BoundSample> = [&fnr.out_of_reach, &fnr.rejected_at_tcp]
        .into_iter()
        .flatten()
        .collect();
    let detail = samples
        .iter()
        .map(|b| {
            format!(
                "{} of {} rows rejected by {} searched",
                b.estimate.trials,
                b.population,
                crate::report::bound_words(b.bound)
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    vec![
        Line::ran(
            "bounds",
            &[IssueKind::Bound],
            format!("{detail}: none may be reachable"),
        )
        .skipped_for(samples.is_empty().then(|| {
            fnr.skipped.clone().unwrap_or_else(|| {
                "no rows sampled (fn_sample_out_of_reach = fn_sample_rejected = 0, or none rejected)"
                    .to_owned()
            })
        })),
    ]
}
