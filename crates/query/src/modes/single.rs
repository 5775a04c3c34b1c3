//! Pick only: the best checked, drivable pick poses, ranked by their exact score from the start.

use super::{SearchState, best_from_start, finish, gather_grasps, no_answer, placement};
use crate::candidates::{CandidatePool, RankKey, gather};
use crate::context::Context;
use crate::plan::{Alternative, Mode, Phase, Plan};
use crate::task::Task;

/// The plan of a scene without a place pose.
pub(crate) fn pick_only(cx: &Context<'_>, task: &Task<'_>, state: &mut SearchState) -> Plan {
    let mut pool = CandidatePool::default();
    let key = RankKey::from_start(task.scene.start);
    gather_grasps(
        cx,
        task,
        &mut state.tally,
        &[Phase::Pick],
        |grasp, tally| {
            gather(cx, task, Phase::Pick, grasp, key, tally, &mut pool);
        },
    );
    let found = best_from_start(cx, task, state, pool, &[Phase::Pick], cx.opts.top_k);
    let found = found
        .into_iter()
        .map(|mut f| {
            let accepted = f.accepted.remove(0);
            let mut pick = placement(cx, task, &f.candidate, Phase::Pick, accepted, f.drive);
            pick.path_length = Some(f.drive);
            let total = pick.score.total;
            Alternative {
                pick,
                place: None,
                total,
            }
        })
        .collect();
    finish(cx, found, Mode::Single, None, || {
        no_answer(cx, task, &state.tally, Phase::Pick)
    })
}
