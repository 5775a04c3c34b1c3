//! Two poses: the best `beam` checked, drivable pick poses from the start, each paired with the
//! best checked place poses of the same grasp (no re-grasp while driving) that the base can drive
//! to from it, ranked by their distance from that pick.

use std::collections::HashMap;

use super::{SearchState, best_from_start, no_answer, placement};
use crate::candidates::{CandidatePool, RankKey, Scorer, Unscored, gather, rings_at};
use crate::checks::Accepted;
use crate::plan::{Alternative, Phase, Reason};
use crate::planner::Planner;
use crate::rank::Ranker;
use crate::tally::Rejection;
use crate::task::Task;

/// The pairs found (unsorted by total), or why there is none.
pub(crate) struct TwoPoses {
    pub pairs: Vec<Alternative>,
    pub failure: Option<Reason>,
}

/// The two-pose search (see the module doc).
pub(crate) fn two_poses(
    planner: &Planner<'_>,
    task: &Task<'_>,
    state: &mut SearchState,
) -> TwoPoses {
    let start = task.scene.start;
    let n = task.grasps.len();
    let mut picks = CandidatePool::default();
    // Per grasp, the place candidates keyed by −w_β · β: the distance term depends on the pick.
    let mut places: Vec<CandidatePool> = (0..n).map(|_| CandidatePool::default()).collect();
    for grasp in 0..n {
        if !(task.gripper_free(Phase::Pick, grasp) && task.gripper_free(Phase::Place, grasp)) {
            for phase in [Phase::Pick, Phase::Place] {
                let any = rings_at(planner, task.hand(phase, grasp));
                state.tally.rings(phase, any);
            }
            continue;
        }
        let tally = &mut state.tally;
        gather(
            planner,
            task,
            Phase::Pick,
            grasp,
            RankKey::from_start(start),
            tally,
            &mut picks,
        );
        gather(
            planner,
            task,
            Phase::Place,
            grasp,
            RankKey::beta_only(),
            tally,
            &mut places[grasp],
        );
    }
    let mut ranker = Ranker::new(picks.unscored, picks.groups);
    let valid = best_from_start(
        planner,
        task,
        state,
        &mut ranker,
        &picks.fans,
        &[Phase::Pick],
        planner.opts.beam,
    );
    if valid.is_empty() {
        return TwoPoses {
            pairs: Vec::new(),
            failure: Some(no_answer(planner, task, &state.tally, Phase::Pick)),
        };
    }
    // Place poses are checked once each, whichever pick they pair with.
    let mut place_checks: HashMap<(usize, usize), Result<Accepted, Rejection>> = HashMap::new();
    let mut pairs = Vec::new();
    let mut any_place = false;
    let w = planner.opts.weights;
    for pick in &valid {
        let pc = &pick.candidate;
        let Some(from) = state.drive.connect(planner, task, &pc.base) else {
            continue;
        };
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
        while taken < planner.opts.top_k
            && state.checks.refinements(Phase::Place) < planner.opts.max_checks
        {
            let mut scorer = Scorer {
                planner,
                task,
                fans: &[],
                phases: &[Phase::Place],
                from: pc.base,
                tally: &mut state.tally,
            };
            let Some((i, qc)) = ranker.next(&mut scorer) else {
                break;
            };
            let result = match place_checks.get(&(pc.grasp, i)) {
                Some(r) => r.clone(),
                None => {
                    let r = state.checks.check_phase(
                        planner,
                        task,
                        &qc,
                        Phase::Place,
                        &mut state.tally,
                    );
                    if let Err(e) = r {
                        state.tally.reject(Phase::Place, e);
                    }
                    place_checks.insert((pc.grasp, i), r.clone());
                    r
                }
            };
            let Ok(place_accepted) = result else { continue };
            any_place = true;
            let Some(to) = state.drive.connect(planner, task, &qc.base) else {
                continue;
            };
            let leg = state.drive.between(planner, task, from, to);
            if !leg.is_finite() {
                continue;
            }
            taken += 1;
            let pick_accepted = pick.accepted[0].clone();
            let mut a = placement(planner, task, pc, Phase::Pick, pick_accepted, pick.drive);
            a.path_length = Some(pick.drive);
            let b = placement(planner, task, &qc, Phase::Place, place_accepted, leg);
            let total = w.score(pick.drive + leg, 0.5 * (pc.beta_width + qc.beta_width));
            pairs.push(Alternative {
                pick: a,
                place: Some(b),
                total,
            });
        }
    }
    let failure = if !pairs.is_empty() {
        None
    } else if any_place {
        Some(Reason::NoPath)
    } else {
        Some(no_answer(planner, task, &state.tally, Phase::Place))
    };
    TwoPoses { pairs, failure }
}
