//! Stage 5 of a query: the answer's mode, and the search that gives each.
//!
//! - [`single`]: pick only — the best checked, drivable pick poses from the start.
//! - [`common`]: one base pose that serves the pick and the place with the same grasp, tried
//!   first when pick and place are at most `R_max(pick) + R_max(place)` apart (the largest ring
//!   radius at each hand height).
//! - [`two`]: two base poses, the pick's drive from the start and the place's from the pick; the
//!   answer when no common pose exists or the two are too far apart.
//!
//! Each mode gathers candidates (stage 2), ranks them (stage 3) and checks them best first
//! (stage 4) in one [`SearchState`], which owns the stages' memos and the counters for the length
//! of the query.

pub(crate) mod common;
pub(crate) mod single;
pub(crate) mod two;

use crate::candidates::{ApproachFan, Candidate, RingGroup, Scorer};
use crate::checks::{Accepted, Checks};
use crate::drive::Drive;
use crate::plan::{Alternative, Mode, Phase, Placement, Plan, Reason, Score, Stats};
use crate::planner::Planner;
use crate::rank::Ranker;
use crate::tally::Tally;
use crate::task::Task;

/// The mutable state of one query: the checks' memo of RMRC solutions, the drive grid, and the
/// counters.
pub(crate) struct SearchState {
    pub checks: Checks,
    pub drive: Drive,
    pub tally: Tally,
}

/// A candidate that passed its checks in every phase, with the drive length (m) from the start.
pub(crate) struct Found {
    pub candidate: Candidate,
    /// What the checks found, per phase checked, in order.
    pub accepted: Vec<Accepted>,
    pub drive: f64,
}

/// Plans `task`: pick only when the object has no place pose, else pick and place.
pub(crate) fn plan(planner: &Planner<'_>, task: &Task<'_>) -> Plan {
    let mut state = SearchState {
        checks: Checks::default(),
        drive: Drive::default(),
        tally: Tally::new(task.grasps.len()),
    };
    let mut plan = match task.scene.object.place {
        None => single::pick_only(planner, task, &mut state),
        Some(_) => pick_and_place(planner, task, &mut state),
    };
    plan.stats = state.tally.stats;
    plan
}

/// One common pose when pick and place are close enough and one exists, else two poses.
fn pick_and_place(planner: &Planner<'_>, task: &Task<'_>, state: &mut SearchState) -> Plan {
    let object = &task.scene.object;
    let pick_xy = object.pick.translation.vector.xy();
    let place_xy = object
        .place
        .expect("pick and place has a place")
        .translation
        .vector
        .xy();
    let distance = (pick_xy - place_xy).norm();
    let limit = r_max(planner, task, Phase::Pick) + r_max(planner, task, Phase::Place);
    let why = if distance <= limit {
        let found = common::common_pose(planner, task, state);
        if !found.is_empty() {
            return finish(planner, found, Mode::Single, None, || Reason::NoCommonGrasp);
        }
        Reason::NoCommonGrasp
    } else {
        Reason::TooFarForOnePose { distance, limit }
    };
    let found = two::two_poses(planner, task, state);
    let mut plan = finish(planner, found.pairs, Mode::Two, Some(why), || {
        found.failure.unwrap_or(Reason::NoPath)
    });
    if plan.mode == Mode::Two {
        // The place pose's drive starts at the pick pose.
        if let Some(p) = plan.place.as_mut() {
            p.path_length = Some(p.score.distance);
        }
    }
    plan
}

/// Whether either phase has refinements left (see [`QueryOptions::max_checks`](crate::QueryOptions)).
fn budget_left(planner: &Planner<'_>, checks: &Checks) -> bool {
    let max = planner.opts.max_checks;
    checks.refinements(Phase::Pick) < max && checks.refinements(Phase::Place) < max
}

/// The best checked, drivable candidates of `ranker` (at most `want`), scored for `phases` from
/// the start, with their drive lengths from the start.
fn best_from_start(
    planner: &Planner<'_>,
    task: &Task<'_>,
    state: &mut SearchState,
    ranker: &mut Ranker<RingGroup>,
    fans: &[ApproachFan],
    phases: &[Phase],
    want: usize,
) -> Vec<Found> {
    let mut found = Vec::new();
    while found.len() < want && budget_left(planner, &state.checks) {
        let mut scorer = Scorer {
            planner,
            task,
            fans,
            phases,
            from: task.scene.start,
            tally: &mut state.tally,
        };
        let Some((_, c)) = ranker.next(&mut scorer) else {
            break;
        };
        let Some(accepted) = state
            .checks
            .check(planner, task, &c, phases, &mut state.tally)
        else {
            continue;
        };
        let drive = state.drive.length_from_start(planner, task, &c.base);
        if !drive.is_finite() {
            state.tally.undrivable();
            continue;
        }
        found.push(Found {
            candidate: c,
            accepted,
            drive,
        });
    }
    found
}

/// The placement of candidate `c` in `phase`, with what its checks found and its distance term
/// (m).
fn placement(
    planner: &Planner<'_>,
    task: &Task<'_>,
    c: &Candidate,
    phase: Phase,
    accepted: Accepted,
    distance: f64,
) -> Placement {
    let hand_in_world = *task.hand(phase, c.grasp);
    let arm_base_in_world = planner.arm_base_in_world(&c.base);
    let lookup = c.lookups[phase.index()].expect("a checked phase has its look-up");
    let g = &task.grasps[c.grasp];
    let beta_width = lookup.beta_width(planner.index.beta_step());
    let w = planner.opts.weights;
    Placement {
        phase,
        base: c.base,
        arm_base_in_world,
        hand_in_world,
        hand_in_arm_base: arm_base_in_world.inverse() * hand_in_world,
        grasp: (g.source, g.turn),
        lookup,
        beta_range: lookup.beta_run,
        score: Score {
            distance,
            beta_width,
            total: w.distance * distance - w.beta * beta_width,
        },
        q: accepted.q,
        residual: accepted.residual,
        path_length: None,
    }
}

/// The plan of the answers `found` (best first after sorting by total, at most `top_k`), or of
/// none with the reason `none` gives.
fn finish(
    planner: &Planner<'_>,
    mut found: Vec<Alternative>,
    mode: Mode,
    why: Option<Reason>,
    none: impl FnOnce() -> Reason,
) -> Plan {
    if found.is_empty() {
        return Plan {
            mode: Mode::None,
            reason: Some(none()),
            pick: None,
            place: None,
            alternatives: Vec::new(),
            elapsed_ms: 0.0,
            stats: Stats::default(),
        };
    }
    found.sort_by(|a, b| a.total.total_cmp(&b.total));
    let best = found.remove(0);
    found.truncate(planner.opts.top_k - 1);
    Plan {
        mode,
        reason: why,
        pick: Some(best.pick),
        place: best.place,
        alternatives: found,
        elapsed_ms: 0.0,
        stats: Stats::default(),
    }
}

/// R_max of a phase: the largest ring radius near the first grasp's hand height (m).
fn r_max(planner: &Planner<'_>, task: &Task<'_>, phase: Phase) -> f64 {
    let z = task.phase(phase).first_hand_height(planner);
    planner
        .index
        .rings_near(z, planner.height_tol)
        .map(|r| r.rho)
        .fold(0.0, f64::max)
}

/// The reason `phase` found nothing, from the counters.
fn no_answer(planner: &Planner<'_>, task: &Task<'_>, tally: &Tally, phase: Phase) -> Reason {
    let t = task.phase(phase);
    tally
        .phase(phase)
        .reason(phase, t, t.first_hand_height(planner))
}
