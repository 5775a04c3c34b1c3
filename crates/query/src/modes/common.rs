//! One common pose: a base pose that serves the pick and the place with the same grasp.
//!
//! Candidates come from either phase's rings; both phases' look-ups must be feasible and both
//! phases pass their checks. The ranking key of a candidate gathered from one phase bounds the
//! other phase's β width by its largest value, so the key stays a lower bound of the exact
//! score (the mean of the two widths).

use super::{SearchState, best_from_start, gather_grasps, placement};
use crate::candidates::{CandidatePool, RankKey, gather};
use crate::context::Context;
use crate::plan::{Alternative, Phase};
use crate::task::Task;

/// The best common poses (at most `top_k`), unsorted by total; empty when there is none.
pub(crate) fn common_pose(
    cx: &Context<'_>,
    task: &Task<'_>,
    state: &mut SearchState,
) -> Vec<Alternative> {
    let mut pool = CandidatePool::default();
    let w = cx.opts.weights;
    let key = RankKey {
        from: Some(task.scene.start),
        beta_scale: 0.5,
        beta_offset: 0.5 * cx.beta_max(),
    };
    let both = [Phase::Pick, Phase::Place];
    gather_grasps(cx, task, &mut state.tally, &both, |grasp, tally| {
        for phase in both {
            gather(cx, task, phase, grasp, key, tally, &mut pool);
        }
    });
    let found = best_from_start(cx, task, state, pool, &both, cx.opts.top_k);
    found
        .into_iter()
        .map(|mut f| {
            let place = f.accepted.pop().expect("two phases checked");
            let pick = f.accepted.pop().expect("two phases checked");
            let c = &f.candidate;
            let mut a = placement(cx, task, c, Phase::Pick, pick, f.drive);
            let mut b = placement(cx, task, c, Phase::Place, place, 0.0);
            a.path_length = Some(f.drive);
            b.path_length = Some(0.0);
            let total = w.score(f.drive, c.beta_width);
            Alternative {
                pick: a,
                place: Some(b),
                total,
            }
        })
        .collect()
}
