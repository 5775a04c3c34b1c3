//! One common pose: a base pose that serves the pick and the place with the same grasp.
//!
//! Candidates come from either phase's rings; both phases' look-ups must be feasible and both
//! phases pass their checks. The ranking key of a candidate gathered from one phase bounds the
//! other phase's β width by its largest value, so the key stays a lower bound of the exact
//! score (the mean of the two widths).

use super::{SearchState, best_from_start, placement};
use crate::candidates::{CandidatePool, RankKey, gather, rings_at};
use crate::plan::{Alternative, Phase};
use crate::planner::Planner;
use crate::rank::Ranker;
use crate::task::Task;

/// The best common poses (at most `top_k`), unsorted by total; empty when there is none.
pub(crate) fn common_pose(
    planner: &Planner<'_>,
    task: &Task<'_>,
    state: &mut SearchState,
) -> Vec<Alternative> {
    let mut pool = CandidatePool::default();
    let w = planner.opts.weights;
    let beta_max = planner.index.beta_step() * f64::from(planner.index.beta_count());
    let key = RankKey {
        from: Some(task.scene.start),
        beta_scale: 0.5,
        beta_offset: 0.5 * beta_max,
    };
    for grasp in 0..task.grasps.len() {
        for phase in [Phase::Pick, Phase::Place] {
            if task.gripper_free(Phase::Pick, grasp) && task.gripper_free(Phase::Place, grasp) {
                gather(
                    planner,
                    task,
                    phase,
                    grasp,
                    key,
                    &mut state.tally,
                    &mut pool,
                );
            } else {
                let any = rings_at(planner, task.hand(phase, grasp));
                state.tally.rings(phase, any);
            }
        }
    }
    let mut ranker = Ranker::new(pool.unscored, pool.groups);
    let found = best_from_start(
        planner,
        task,
        state,
        &mut ranker,
        &pool.fans,
        &[Phase::Pick, Phase::Place],
        planner.opts.top_k,
    );
    found
        .into_iter()
        .map(|mut f| {
            let place = f.accepted.pop().expect("two phases checked");
            let pick = f.accepted.pop().expect("two phases checked");
            let c = &f.candidate;
            let mut a = placement(planner, task, c, Phase::Pick, pick, f.drive);
            let mut b = placement(planner, task, c, Phase::Place, place, 0.0);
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
