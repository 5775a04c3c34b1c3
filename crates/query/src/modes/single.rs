//! Pick only: the best checked, drivable pick poses, ranked by their exact score from the start.

use super::{SearchState, best_from_start, finish, no_answer, placement};
use crate::candidates::{CandidatePool, RankKey, gather, rings_at};
use crate::plan::{Alternative, Mode, Phase, Plan};
use crate::planner::Planner;
use crate::rank::Ranker;
use crate::task::Task;

/// The plan of a scene without a place pose.
pub(crate) fn pick_only(planner: &Planner<'_>, task: &Task<'_>, state: &mut SearchState) -> Plan {
    let mut pool = CandidatePool::default();
    let key = RankKey::from_start(task.scene.start);
    for grasp in 0..task.grasps.len() {
        if task.gripper_free(Phase::Pick, grasp) {
            gather(
                planner,
                task,
                Phase::Pick,
                grasp,
                key,
                &mut state.tally,
                &mut pool,
            );
        } else {
            let any = rings_at(planner, task.hand(Phase::Pick, grasp));
            state.tally.rings(Phase::Pick, any);
        }
    }
    let mut ranker = Ranker::new(pool.unscored, pool.groups);
    let found = best_from_start(
        planner,
        task,
        state,
        &mut ranker,
        &pool.fans,
        &[Phase::Pick],
        planner.opts.top_k,
    );
    let found = found
        .into_iter()
        .map(|mut f| {
            let accepted = f.accepted.remove(0);
            let mut pick = placement(planner, task, &f.candidate, Phase::Pick, accepted, f.drive);
            pick.path_length = Some(f.drive);
            let total = pick.score.total;
            Alternative {
                pick,
                place: None,
                total,
            }
        })
        .collect();
    finish(planner, found, Mode::Single, None, || {
        no_answer(planner, task, &state.tally, Phase::Pick)
    })
}
