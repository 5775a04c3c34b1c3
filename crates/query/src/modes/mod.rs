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

use crate::candidates::{Candidate, CandidatePool, Scorer, rings_at};
use crate::checks::{Accepted, Checks};
use crate::context::Context;
use crate::drive::Drive;
use crate::plan::{Alternative, Mode, Phase, Placement, Plan, Reason, Score, Stats};
use crate::rank::{Ranker, Settle};
use crate::scene::RankBy;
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
pub(crate) fn plan(cx: &Context<'_>, task: &Task<'_>) -> Plan {
    let mut state = SearchState {
        checks: Checks::default(),
        drive: Drive::default(),
        tally: Tally::new(task.grasps.len()),
    };
    let mut plan = match task.scene.object.place {
        None => single::pick_only(cx, task, &mut state),
        Some(_) => pick_and_place(cx, task, &mut state),
    };
    #[cfg(feature = "kinematics")]
    if cx.opts.refine && cx.opts.whole_body {
        crate::whole_body::refine_plan(cx, task, &mut state.drive, &mut plan);
    }
    if task.scene.map.is_some() {
        attach_drives(cx, task, &mut state.drive, &mut plan);
    }
    plan.stats = state.tally.stats;
    // The table's joint names: the order of every `q` (the planner checked them against the
    // arm with the `kinematics` feature).
    plan.joint_names.arm = cx.index.meta().joint_names.clone();
    #[cfg(feature = "kinematics")]
    if let Some(base) = &cx.robot.kinematics.mobile {
        plan.joint_names.base = base.base_joint_names().map(str::to_owned).to_vec();
        plan.joint_names.held = base.held.iter().map(|(n, v)| (n.clone(), *v)).collect();
    }
    plan.joint_names.torso = cx.robot.torso.as_ref().map(|t| t.joint.clone());
    plan.arm = cx.robot.arm.clone();
    plan
}

/// The drives of the plan's poses as waypoints, on a scene with a map: to the pick pose from the
/// start, to the place pose of a two-pose plan from the pick pose; the whole-body poses' from
/// the start and from the refined pick pose.
fn attach_drives(cx: &Context<'_>, task: &Task<'_>, drive: &mut Drive, plan: &mut Plan) {
    let start = task.scene.start;
    let two = plan.mode == Mode::Two;
    let (table_pick, body_pick) = match &plan.pick {
        Some(p) => (p.base, p.whole_body.as_ref().map(|w| w.base)),
        None => return,
    };
    if let Some(p) = plan.pick.as_mut() {
        p.drive = drive.route(cx, task, &start, &p.base).map(|r| r.waypoints);
        if let Some(w) = p.whole_body.as_mut() {
            w.drive = drive.route(cx, task, &start, &w.base).map(|r| r.waypoints);
        }
    }
    if two && let Some(p) = plan.place.as_mut() {
        p.drive = drive
            .route(cx, task, &table_pick, &p.base)
            .map(|r| r.waypoints);
        if let Some(w) = p.whole_body.as_mut() {
            let from = body_pick.unwrap_or(table_pick);
            w.drive = drive.route(cx, task, &from, &w.base).map(|r| r.waypoints);
        }
    }
}

/// One common pose when pick and place are close enough and one exists, else two poses.
fn pick_and_place(cx: &Context<'_>, task: &Task<'_>, state: &mut SearchState) -> Plan {
    let object = &task.scene.object;
    let pick_xy = object.pick.translation.vector.xy();
    let place_xy = object
        .place
        .expect("pick and place has a place")
        .translation
        .vector
        .xy();
    let distance = (pick_xy - place_xy).norm();
    let limit = r_max(cx, task, Phase::Pick) + r_max(cx, task, Phase::Place);
    let why = if distance <= limit {
        let found = common::common_pose(cx, task, state);
        if !found.is_empty() {
            return finish(cx, found, Mode::Single, None, || Reason::NoCommonGrasp);
        }
        Reason::NoCommonGrasp
    } else {
        Reason::TooFarForOnePose { distance, limit }
    };
    let found = two::two_poses(cx, task, state);
    let mut plan = finish(cx, found.pairs, Mode::Two, Some(why), || {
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
fn budget_left(cx: &Context<'_>, checks: &Checks) -> bool {
    let max = cx.opts.max_checks;
    checks.refinements(Phase::Pick) < max && checks.refinements(Phase::Place) < max
}

/// Gathers the candidates of every grasp whose gripper is free in each of `needs` with
/// `gather_grasp`; for the other grasps, counts in `tally` whether the table has rings at each of
/// `needs`' hand heights (what the reason for no answer reports). The gather loop of every mode.
fn gather_grasps(
    cx: &Context<'_>,
    task: &Task<'_>,
    tally: &mut Tally,
    needs: &[Phase],
    mut gather_grasp: impl FnMut(usize, &mut Tally),
) {
    for grasp in 0..task.grasps.len() {
        if needs.iter().all(|&phase| task.gripper_free(phase, grasp)) {
            gather_grasp(grasp, tally);
        } else {
            for &phase in needs {
                let any = rings_at(cx, task.hand(phase, grasp));
                tally.rings(phase, any);
            }
        }
    }
}

/// The best checked, drivable candidates of `pool` (at most `want`), ranked and scored for
/// `phases` from the start, with their drive lengths from the start.
fn best_from_start(
    cx: &Context<'_>,
    task: &Task<'_>,
    state: &mut SearchState,
    pool: CandidatePool,
    phases: &[Phase],
    want: usize,
) -> Vec<Found> {
    let start = task.scene.start;
    let by_path = task.scene.rank_by == RankBy::Path;
    let mut ranker = Ranker::new(pool.unscored, pool.groups);
    let mut found = Vec::new();
    // With `rank_by = "path"`, the checked, drivable candidates wait here until no candidate
    // still to come can have a lower score by its drive than theirs (a drive is never shorter
    // than the straight line the ranker's scores measure).
    let mut settle = Settle::default();
    while found.len() < want && budget_left(cx, &state.checks) {
        let mut scorer = Scorer {
            cx,
            task,
            fans: &pool.fans,
            phases,
            from: start,
            tally: &mut state.tally,
        };
        let next = ranker.next(&mut scorer);
        let bound = next.as_ref().map_or(f64::INFINITY, |(_, c)| c.score);
        while found.len() < want
            && let Some(f) = settle.pop_settled(bound)
        {
            found.push(f);
        }
        let Some((_, c)) = next.filter(|_| found.len() < want) else {
            break;
        };
        let Some(accepted) = state.checks.check(cx, task, &c, phases, &mut state.tally) else {
            continue;
        };
        let drive = state.drive.length_from_start(cx, task, &c.base);
        if !drive.is_finite() {
            state.tally.undrivable();
            continue;
        }
        let f = Found {
            candidate: c,
            accepted,
            drive,
        };
        if by_path {
            let detour = drive - start.distance(&c.base);
            settle.push(c.score + cx.opts.weights.distance * detour, f);
        } else {
            found.push(f);
        }
    }
    // Out of candidates or of checks: the rest in their order.
    while found.len() < want
        && let Some(f) = settle.pop_settled(f64::INFINITY)
    {
        found.push(f);
    }
    found
}

/// The placement of candidate `c` in `phase`, with what its checks found and its distance term
/// (m).
fn placement(
    cx: &Context<'_>,
    task: &Task<'_>,
    c: &Candidate,
    phase: Phase,
    accepted: Accepted,
    distance: f64,
) -> Placement {
    let hand_in_world = *task.hand(phase, c.grasp);
    let lift = c.lifts[phase.index()];
    let arm_base_in_world = cx.arm_base_in_world(&c.base, lift);
    let lookup = c.lookups[phase.index()].expect("a checked phase has its look-up");
    let g = &task.grasps[c.grasp];
    let beta_width = lookup.beta_width(cx.index.beta_step());
    let w = cx.opts.weights;
    let (clearance, tolerance) = crate::report::safety_at(
        cx,
        task,
        phase,
        &c.base,
        lift,
        &hand_in_world,
        accepted.q.as_deref(),
        accepted.tolerance,
    );
    Placement {
        phase,
        base: c.base,
        lift,
        torso: cx.torso_at(lift),
        arm_base_in_world,
        hand_in_world,
        hand_in_arm_base: arm_base_in_world.inverse() * hand_in_world,
        grasp: (g.source, g.turn),
        lookup,
        beta_range: lookup.beta_run,
        score: Score {
            distance,
            beta_width,
            total: w.score(distance, beta_width),
        },
        q: accepted.q,
        residual: accepted.residual,
        path_length: None,
        drive: None,
        whole_body: None,
        clearance,
        tolerance,
    }
}

/// The plan of the answers `found` (best first after sorting by total, at most `top_k`), or of
/// none with the reason `none` gives.
fn finish(
    cx: &Context<'_>,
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
            total: None,
            elapsed_ms: 0.0,
            stats: Stats::default(),
            joint_names: Default::default(),
            arm: String::new(),
        };
    }
    found.sort_by(|a, b| a.total.total_cmp(&b.total));
    let best = found.remove(0);
    found.truncate(cx.opts.top_k - 1);
    Plan {
        mode,
        reason: why,
        pick: Some(best.pick),
        place: best.place,
        alternatives: found,
        total: Some(best.total),
        elapsed_ms: 0.0,
        stats: Stats::default(),
        joint_names: Default::default(),
        arm: String::new(),
    }
}

/// R_max of a phase: the largest ring radius near the first grasp's hand height (m).
fn r_max(cx: &Context<'_>, task: &Task<'_>, phase: Phase) -> f64 {
    let z = task.phase(phase).first_hand_height(cx);
    cx.rings_for(z).map(|(r, _)| r.rho).fold(0.0, f64::max)
}

/// The reason `phase` found nothing, from the counters.
fn no_answer(cx: &Context<'_>, task: &Task<'_>, tally: &Tally, phase: Phase) -> Reason {
    let t = task.phase(phase);
    tally.phase(phase).reason(phase, t, t.first_hand_height(cx))
}

#[cfg(all(test, feature = "kinematics"))]
#[path = "../../tests/support/scenes.rs"]
// The bench sets are the integration tests' and the bench's.
#[allow(dead_code)]
mod scenes;

#[cfg(all(test, feature = "kinematics"))]
mod unit {
    use super::scenes::{Lcg, Table, TwoTables, two_tables};
    use super::*;
    use crate::candidates::{CandidatePool, RankKey, gather, score_exactly};
    use crate::scene::Scene;
    use crate::testing::fixture;
    use crate::{BasePose, QueryOptions};

    /// A seeded scene of two tables with the block on each, like the examples.
    fn random_scene(rng: &mut Lcg) -> Scene {
        let (tx, ty) = (rng.range(0.8, 2.0), rng.range(-1.0, 1.0));
        let th = rng.range(0.4, 0.9);
        let ang = rng.range(0.0, std::f64::consts::TAU);
        let dist = rng.range(0.5, 1.2);
        let (px, py) = (tx + dist * ang.cos(), ty + dist * ang.sin());
        let text = two_tables(&TwoTables {
            start_yaw: rng.range(-3.0, 3.0),
            pick_table: Table {
                xy: [tx, ty],
                size: [0.6, 0.6],
                height: th,
                yaw: rng.range(-1.0, 1.0),
            },
            place_table: Table {
                xy: [px, py],
                size: [0.5, 0.7],
                height: rng.range(0.4, 0.9),
                yaw: 0.0,
            },
            pick: [tx + rng.range(-0.1, 0.1), ty + rng.range(-0.1, 0.1)],
            place: [px + rng.range(-0.1, 0.1), py + rng.range(-0.1, 0.1)],
            place_yaw: rng.range(-3.0, 3.0),
            step_deg: 15.0,
        });
        Scene::from_toml_str(&text).unwrap()
    }

    type Ranked = (f64, usize, [u64; 3]);

    fn identity(c: &Candidate) -> Ranked {
        (
            c.score,
            c.grasp,
            [c.base.x.to_bits(), c.base.y.to_bits(), c.base.yaw.to_bits()],
        )
    }

    /// Every candidate of `phases` in the ranker's lazy order, and all of them scored eagerly and
    /// fully sorted.
    fn lazy_and_full(
        cx: &Context<'_>,
        task: &Task<'_>,
        phases: &[Phase],
        key: RankKey,
    ) -> (Vec<Ranked>, Vec<Ranked>) {
        let start = task.scene.start;
        let mut tally = Tally::new(task.grasps.len());
        let (mut lazy_pool, mut full_pool) = (CandidatePool::default(), CandidatePool::default());
        let eager = RankKey { from: None, ..key };
        for grasp in 0..task.grasps.len() {
            for &phase in phases {
                gather(cx, task, phase, grasp, key, &mut tally, &mut lazy_pool);
                gather(cx, task, phase, grasp, eager, &mut tally, &mut full_pool);
            }
        }
        assert!(full_pool.groups.is_empty());
        let mut ranker = Ranker::new(lazy_pool.unscored, lazy_pool.groups);
        let mut scorer = Scorer {
            cx,
            task,
            fans: &lazy_pool.fans,
            phases,
            from: start,
            tally: &mut tally,
        };
        let mut lazy = Vec::new();
        while let Some((_, c)) = ranker.next(&mut scorer) {
            lazy.push(identity(&c));
        }
        let mut full: Vec<Ranked> = full_pool
            .unscored
            .iter()
            .filter_map(|it| score_exactly(cx, task, it, phases, &start))
            .map(|c| identity(&c))
            .collect();
        full.sort_by(|a, b| a.0.total_cmp(&b.0));
        (lazy, full)
    }

    fn assert_same_order(lazy: &[Ranked], full: &[Ranked], what: &str) {
        let scores = |v: &[Ranked]| v.iter().map(|r| r.0).collect::<Vec<_>>();
        assert_eq!(scores(lazy), scores(full), "{what}: the scores in order");
        // Candidates of equal score may come in either order: compare them as sets.
        let sorted = |v: &[Ranked]| {
            let mut v = v.to_vec();
            v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
            v
        };
        assert_eq!(sorted(lazy), sorted(full), "{what}: the same candidates");
    }

    #[test]
    fn ranked_candidates_of_random_scenes_come_in_full_sort_order() {
        let f = fixture();
        let planner = f.planner(QueryOptions::default());
        let cx = planner.context();
        let mut rng = Lcg(99);
        let beta_max = cx.index.beta_step() * f64::from(cx.index.beta_count());
        let mut ranked = 0;
        for case in 0..16 {
            let mut scene = random_scene(&mut rng);
            scene.start = BasePose::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), 0.0);
            let task = Task::new(&cx, &scene);
            let single = RankKey::from_start(scene.start);
            let (lazy, full) = lazy_and_full(&cx, &task, &[Phase::Pick], single);
            assert_same_order(&lazy, &full, &format!("scene {case}, pick"));
            ranked += lazy.len();
            let common = RankKey {
                from: Some(scene.start),
                beta_scale: 0.5,
                beta_offset: 0.5 * beta_max,
            };
            let both = [Phase::Pick, Phase::Place];
            let (lazy, full) = lazy_and_full(&cx, &task, &both, common);
            assert_same_order(&lazy, &full, &format!("scene {case}, common"));
            ranked += lazy.len();
        }
        assert!(ranked > 1000, "only {ranked} candidates ranked");
    }
}
