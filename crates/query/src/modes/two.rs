//! Two poses: the best `beam` checked, drivable pick poses from the start, each paired with the
//! best checked place poses of the same grasp (no re-grasp while driving) that the base can drive
//! to from it, ranked by their distance from that pick.

use std::collections::HashMap;

use super::{SearchState, best_from_start, gather_grasps, no_answer, placement};
use crate::candidates::{CandidatePool, RankKey, Scorer, Unscored, gather};
use crate::checks::Accepted;
use crate::context::Context;
use crate::plan::{Alternative, Phase, Reason};
use crate::rank::{Ranker, Settle};
use crate::scene::RankBy;
use crate::tally::Rejection;
use crate::task::Task;

/// The pairs found (unsorted by total), or why there is none.
pub(crate) struct TwoPoses {
    pub pairs: Vec<Alternative>,
    pub failure: Option<Reason>,
}

/// The two-pose search (see the module doc).
pub(crate) fn two_poses(cx: &Context<'_>, task: &Task<'_>, state: &mut SearchState) -> TwoPoses {
    let start = task.scene.start;
    let n = task.grasps.len();
    let mut picks = CandidatePool::default();
    // Per grasp, the place candidates keyed by −w_β · β: the distance term depends on the pick.
    let mut places: Vec<CandidatePool> = (0..n).map(|_| CandidatePool::default()).collect();
    let pick_key = RankKey::from_start(start);
    gather_grasps(
        cx,
        task,
        &mut state.tally,
        &[Phase::Pick, Phase::Place],
        |grasp, tally| {
            gather(cx, task, Phase::Pick, grasp, pick_key, tally, &mut picks);
            gather(
                cx,
                task,
                Phase::Place,
                grasp,
                RankKey::beta_only(),
                tally,
                &mut places[grasp],
            );
        },
    );
    let valid = best_from_start(cx, task, state, picks, &[Phase::Pick], cx.opts.beam);
    if valid.is_empty() {
        return TwoPoses {
            pairs: Vec::new(),
            failure: Some(no_answer(cx, task, &state.tally, Phase::Pick)),
        };
    }
    // Place poses are checked once each, whichever pick they pair with.
    let mut place_checks: HashMap<(usize, usize), Result<Accepted, Rejection>> = HashMap::new();
    let mut pairs = Vec::new();
    let mut any_place = false;
    let w = cx.opts.weights;
    let by_path = task.scene.rank_by == RankBy::Path;
    for pick in &valid {
        let pc = &pick.candidate;
        let unscored: Vec<Unscored> = places[pc.grasp]
            .unscored
            .iter()
            .map(|it| Unscored {
                // The gathered key is −w_β · β; add the distance from this pick.
                key: w.distance * pc.base.distance(&it.base) + it.key,
                ..*it
            })
            .collect();
        let mut ranker = Ranker::new(unscored, Vec::new());
        let mut taken = 0;
        // With `rank_by = "path"`, the drivable place poses wait until no place pose still to
        // come can have a lower score by its drive (see `best_from_start`).
        let mut settle = Settle::default();
        let mut take = |pair: Alternative, taken: &mut usize| {
            *taken += 1;
            pairs.push(pair);
        };
        while taken < cx.opts.top_k && state.checks.refinements(Phase::Place) < cx.opts.max_checks {
            let mut scorer = Scorer {
                cx,
                task,
                fans: &[],
                phases: &[Phase::Place],
                from: pc.base,
                tally: &mut state.tally,
            };
            let next = ranker.next(&mut scorer);
            let bound = next.as_ref().map_or(f64::INFINITY, |(_, c)| c.score);
            while taken < cx.opts.top_k
                && let Some(pair) = settle.pop_settled(bound)
            {
                take(pair, &mut taken);
            }
            let Some((i, qc)) = next.filter(|_| taken < cx.opts.top_k) else {
                break;
            };
            let result = match place_checks.get(&(pc.grasp, i)) {
                Some(r) => r.clone(),
                None => {
                    let r = state
                        .checks
                        .check_phase(cx, task, &qc, Phase::Place, &mut state.tally);
                    if let Err(e) = r {
                        state.tally.reject(Phase::Place, e);
                    }
                    place_checks.insert((pc.grasp, i), r.clone());
                    r
                }
            };
            let Ok(place_accepted) = result else { continue };
            any_place = true;
            let leg = state.drive.length(cx, task, &pc.base, &qc.base);
            if !leg.is_finite() {
                continue;
            }
            let pick_accepted = pick.accepted[0].clone();
            let mut a = placement(cx, task, pc, Phase::Pick, pick_accepted, pick.drive);
            a.path_length = Some(pick.drive);
            let b = placement(cx, task, &qc, Phase::Place, place_accepted, leg);
            let total = w.score(pick.drive + leg, 0.5 * (pc.beta_width + qc.beta_width));
            let pair = Alternative {
                pick: a,
                place: Some(b),
                total,
            };
            if by_path {
                let detour = leg - pc.base.distance(&qc.base);
                settle.push(qc.score + w.distance * detour, pair);
            } else {
                take(pair, &mut taken);
            }
        }
        while taken < cx.opts.top_k
            && let Some(pair) = settle.pop_settled(f64::INFINITY)
        {
            take(pair, &mut taken);
        }
    }
    let failure = if !pairs.is_empty() {
        None
    } else if any_place {
        Some(Reason::NoPath)
    } else {
        Some(no_answer(cx, task, &state.tally, Phase::Place))
    };
    TwoPoses { pairs, failure }
}
