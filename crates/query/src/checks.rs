//! Stage 4 of a query: the checks of a ranked candidate in each of its phases — the footprint
//! against the obstacles, then (with refinement) RMRC from the table's seeds to the exact hand
//! pose and the arm at each reached solution against the obstacles.
//!
//! The RMRC solutions depend only on the target in the arm base frame, which grasps turned about
//! a vertical axis share across base poses, so [`Checks`] keeps them by target for the length of
//! one query: a memo the stage owns, counted as one refinement per target solved.

use crate::candidates::Candidate;
use crate::context::Context;
use crate::plan::Phase;
use crate::tally::{Rejection, Tally};
use crate::task::Task;

/// What the checks of one phase found for an accepted candidate: the refined joints and their
/// residuals, `None` without refinement.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Accepted {
    /// Joint values (rad) that reach the hand pose exactly.
    pub q: Option<Vec<f64>>,
    /// Position (m) and rotation (rad) residuals of `q`.
    pub residual: Option<(f64, f64)>,
    /// The base tolerance `q` was checked to hold; `None` without refinement.
    pub tolerance: Option<crate::BaseTolerance>,
}

/// The seeds' reached solutions of one target, in seed order: `(q, position residual, rotation
/// residual)`.
#[cfg(feature = "kinematics")]
type Solutions = Vec<(Vec<f64>, f64, f64)>;

/// The checks stage: its memo of RMRC solutions and the refinements it ran per phase.
#[derive(Debug, Default)]
pub(crate) struct Checks {
    #[cfg(feature = "kinematics")]
    solutions: std::collections::HashMap<[i64; 7], Solutions>,
    refinements: [usize; 2],
}

impl Checks {
    /// Refinements run so far for `phase`.
    pub fn refinements(&self, phase: Phase) -> usize {
        self.refinements[phase.index()]
    }

    /// Checks candidate `c` in each of `phases`, counting a rejection in `tally`; what each phase
    /// found when all pass. The cheap checks of every phase (the footprint, the reach bounds) run
    /// before any phase's RMRC, so that a common pose whose place is out of reach costs no
    /// refinement of its pick.
    pub fn check(
        &mut self,
        cx: &Context<'_>,
        task: &Task<'_>,
        c: &Candidate,
        phases: &[Phase],
        tally: &mut Tally,
    ) -> Option<Vec<Accepted>> {
        for &phase in phases {
            if let Err(r) = precheck(cx, task, c, phase, tally) {
                tally.reject(phase, r);
                return None;
            }
        }
        let mut out = Vec::with_capacity(phases.len());
        for &phase in phases {
            match self.solve(cx, task, c, phase, tally) {
                Ok(x) => out.push(x),
                Err(r) => {
                    tally.reject(phase, r);
                    return None;
                }
            }
        }
        Some(out)
    }

    /// Checks one phase of a candidate: the footprint and the reach bounds, then refinement and
    /// the arm. A rejection is returned, not counted.
    pub fn check_phase(
        &mut self,
        cx: &Context<'_>,
        task: &Task<'_>,
        c: &Candidate,
        phase: Phase,
        tally: &mut Tally,
    ) -> Result<Accepted, Rejection> {
        precheck(cx, task, c, phase, tally)?;
        self.solve(cx, task, c, phase, tally)
    }

    /// Refinement and the arm check of one phase whose precheck passed.
    fn solve(
        &mut self,
        cx: &Context<'_>,
        task: &Task<'_>,
        c: &Candidate,
        phase: Phase,
        tally: &mut Tally,
    ) -> Result<Accepted, Rejection> {
        if !cx.opts.refine {
            return Ok(Accepted {
                q: None,
                residual: None,
                tolerance: None,
            });
        }
        let (result, solved) = self.refine(cx, task, c, phase);
        if solved {
            tally.refinement();
            self.refinements[phase.index()] += 1;
        }
        result
    }

    /// RMRC from the table's seeds to the exact hand pose, then the arm at each reached solution
    /// against the obstacles with the arm margin and across the base tolerance; the first
    /// solution that passes both wins. The second value says whether RMRC ran (a target not in
    /// the memo).
    #[cfg(feature = "kinematics")]
    fn refine(
        &mut self,
        cx: &Context<'_>,
        task: &Task<'_>,
        c: &Candidate,
        phase: Phase,
    ) -> (Result<Accepted, Rejection>, bool) {
        use graspmap_kinematics::{RmrcOptions, Stop, forward_kinematics, rmrc};

        use crate::tolerance::{arm_obstacles, holds, target_pose};

        let Some(look) = c.lookups[phase.index()] else {
            return (Err(Rejection::Refinement), false);
        };
        let lift = c.lifts[phase.index()];
        let world_to_arm = cx.arm_base_in_world(&c.base, lift).inverse();
        let hand_in_arm = world_to_arm * task.hand(phase, c.grasp);
        let model = &cx.robot.kinematics.arm;
        let mut data = model.new_data();
        let key = target_key(&hand_in_arm);
        let solved = !self.solutions.contains_key(&key);
        let solutions = self.solutions.entry(key).or_insert_with(|| {
            let target = target_pose(&hand_in_arm);
            let opts = RmrcOptions::default();
            let mut tried: Vec<Vec<f64>> = Vec::new();
            let mut reached = Vec::new();
            for seed in cx.index.seeds(&look) {
                // Seeds within 0.2 rad of one already tried lead to the same solution.
                let near = |t: &Vec<f64>| t.iter().zip(&seed).all(|(a, b)| (a - b).abs() < 0.2);
                if tried.iter().any(near) {
                    continue;
                }
                if tried.len() >= cx.opts.seeds_per_candidate {
                    break;
                }
                let out = rmrc(model, &mut data, &seed, &target, &opts);
                tried.push(seed);
                if out.stop == Stop::Reached {
                    reached.push((out.q.to_vec(), out.pos_err, out.rot_err));
                }
            }
            reached
        });
        if solutions.is_empty() {
            return (Err(Rejection::Refinement), solved);
        }
        // Body 0 is fixed to the arm base (the arm base link, and what hangs from it by fixed
        // joints — a mobile base body above which the arm is mounted rigidly): the footprint
        // check covers it against the obstacles, but for a torso top ([`arm_obstacles`]), and
        // RMRC's self-collision check covers the moving links against it. The robot's body below
        // a moving joint the table does not sweep (a torso lift, held or chosen) and the floor
        // at the chosen lift are checked on the whole-body model.
        let obstacles = arm_obstacles(cx, task, &world_to_arm);
        let hand = task.hand(phase, c.grasp);
        let tol = task.safety.tolerance;
        let mut lost = false;
        let mut body = crate::body::BodyCheck::new(cx);
        for (q, pos_err, rot_err) in solutions.iter() {
            forward_kinematics(model, &mut data, q);
            if obstacles.hit(model, &data, task.safety.arm) {
                continue;
            }
            if body.as_mut().is_some_and(|b| b.hits(&c.base, lift, q)) {
                continue;
            }
            if !holds(cx, task, &c.base, lift, hand, q, phase == Phase::Pick, &tol) {
                lost = true;
                continue;
            }
            let accepted = Accepted {
                q: Some(q.clone()),
                residual: Some((*pos_err, *rot_err)),
                tolerance: Some(tol),
            };
            return (Ok(accepted), solved);
        }
        let why = if lost {
            Rejection::Tolerance
        } else {
            Rejection::Arm
        };
        (Err(why), solved)
    }

    #[cfg(not(feature = "kinematics"))]
    fn refine(
        &mut self,
        _cx: &Context<'_>,
        _task: &Task<'_>,
        _c: &Candidate,
        _phase: Phase,
    ) -> (Result<Accepted, Rejection>, bool) {
        (Err(Rejection::Refinement), false)
    }
}

/// The checks of one phase that cost no RMRC: the footprint, and (with refinement) whether the
/// exact hand pose lies within the arm's reach bounds. The look-up tolerance lets the hand lie
/// beyond the reach where the table's node is within it — at the edge of the workspace, which the
/// distance ranking reaches first — and RMRC would spend its whole budget on such a target.
fn precheck(
    cx: &Context<'_>,
    task: &Task<'_>,
    c: &Candidate,
    phase: Phase,
    tally: &mut Tally,
) -> Result<(), Rejection> {
    if footprint_hits(cx, task, c, phase) {
        return Err(Rejection::Footprint);
    }
    #[cfg(feature = "kinematics")]
    if cx.opts.refine
        && let Some(reach) = &cx.reach
    {
        let opts = graspmap_kinematics::RmrcOptions::default();
        let lift = c.lifts[phase.index()];
        let hand = cx.arm_base_in_world(&c.base, lift).inverse() * task.hand(phase, c.grasp);
        if !reach.admits(
            &crate::tolerance::target_pose(&hand),
            opts.tol_pos,
            opts.tol_rot,
        ) {
            tally.out_of_reach();
            return Err(Rejection::Refinement);
        }
        let hand = task.hand(phase, c.grasp);
        let tol = task.safety.tolerance;
        if !crate::tolerance::may_hold(
            cx,
            task,
            &c.base,
            std::slice::from_ref(hand),
            &[lift],
            phase == Phase::Pick,
            &tol,
        ) {
            return Err(Rejection::Tolerance);
        }
    }
    #[cfg(not(feature = "kinematics"))]
    let _ = tally;
    Ok(())
}

/// Whether the footprint at the candidate's base, grown by the margin, meets an obstacle in the
/// base's height band (or, at the pick, the object itself where it reaches into that band).
pub(crate) fn footprint_hits(
    cx: &Context<'_>,
    task: &Task<'_>,
    c: &Candidate,
    phase: Phase,
) -> bool {
    !task.footprint_clear(cx, &c.base, task.safety.footprint, phase == Phase::Pick)
}

/// A target pose in the arm base frame as a hash key: position to 0.1 µm, the canonical
/// quaternion to 1e-9.
#[cfg(feature = "kinematics")]
fn target_key(t: &nalgebra::Isometry3<f64>) -> [i64; 7] {
    let p = t.translation.vector;
    let mut q = t.rotation.into_inner().coords;
    if q.w < 0.0 {
        q = -q;
    }
    [
        (p.x * 1e7).round() as i64,
        (p.y * 1e7).round() as i64,
        (p.z * 1e7).round() as i64,
        (q.x * 1e9).round() as i64,
        (q.y * 1e9).round() as i64,
        (q.z * 1e9).round() as i64,
        (q.w * 1e9).round() as i64,
    ]
}

#[cfg(all(test, feature = "kinematics"))]
mod unit {
    use super::*;
    use crate::QueryOptions;
    use crate::candidates::{CandidatePool, RankKey, gather, score_exactly};
    use crate::scene::Scene;
    use crate::testing::{BLOCK_ON_TABLE, fixture};

    /// The first few exact pick candidates of the block-on-table scene.
    fn candidates(cx: &Context<'_>, task: &Task<'_>) -> Vec<Candidate> {
        let mut tally = Tally::new(task.grasps.len());
        let mut pool = CandidatePool::default();
        for grasp in 0..task.grasps.len() {
            gather(
                cx,
                task,
                Phase::Pick,
                grasp,
                RankKey::beta_only(),
                &mut tally,
                &mut pool,
            );
        }
        pool.unscored
            .iter()
            .filter_map(|it| score_exactly(cx, task, it, &[Phase::Pick], &task.scene.start))
            .collect()
    }

    #[test]
    fn a_refined_solution_reaches_the_hand_and_a_repeated_target_is_not_solved_again() {
        let f = fixture();
        let planner = f.planner(QueryOptions::default());
        let cx = planner.context();
        let scene = Scene::from_toml_str(BLOCK_ON_TABLE).unwrap();
        let task = Task::new(&cx, &scene);
        let mut checks = Checks::default();
        let mut tally = Tally::new(task.grasps.len());
        let model = &f.robot.kinematics.arm;
        let mut data = model.new_data();
        let mut accepted = 0;
        for c in candidates(&cx, &task).iter().take(40) {
            let before = tally.stats.refinements;
            let result = checks.check_phase(&cx, &task, c, Phase::Pick, &mut tally);
            // Candidates share targets (grasps turned about the vertical): at most one solve.
            assert!(tally.stats.refinements <= before + 1);
            let Ok(a) = result else {
                continue;
            };
            accepted += 1;
            let solved = tally.stats.refinements;
            // Forward kinematics of the refined q reproduces the hand pose in the arm base
            // frame.
            let q = a.q.as_ref().unwrap();
            let hand = planner.arm_base_in_world(&c.base, c.lifts[0]).inverse()
                * task.hand(Phase::Pick, c.grasp);
            let tcp = *graspmap_kinematics::forward_kinematics(model, &mut data, q);
            assert!((tcp.pos - hand.translation.vector).norm() < 1e-4);
            // The same candidate again comes from the memo.
            let again = checks.check_phase(&cx, &task, c, Phase::Pick, &mut tally);
            assert_eq!(again, Ok(a));
            assert_eq!(
                tally.stats.refinements, solved,
                "a target in the memo is not solved again"
            );
        }
        assert!(accepted > 0);
        assert_eq!(checks.refinements(Phase::Pick), tally.stats.refinements);
    }

    #[test]
    fn a_base_inside_the_table_is_a_footprint_rejection() {
        let f = fixture();
        let planner = f.planner(QueryOptions::default());
        let cx = planner.context();
        let scene = Scene::from_toml_str(BLOCK_ON_TABLE).unwrap();
        let task = Task::new(&cx, &scene);
        let mut c = candidates(&cx, &task)[0];
        // The table is centred at (1.5, 0); a base there overlaps it.
        c.base = crate::BasePose::new(1.5, 0.0, 0.0);
        assert!(footprint_hits(&cx, &task, &c, Phase::Pick));
        let mut tally = Tally::new(task.grasps.len());
        let r = Checks::default().check(&cx, &task, &c, &[Phase::Pick], &mut tally);
        assert!(r.is_none());
        assert_eq!(tally.stats.footprint_rejected, 1);
        assert_eq!(
            tally.stats.refinements, 0,
            "no RMRC for a base that cannot stand there"
        );
        // Far from the table (and from the start) nothing is hit.
        c.base = crate::BasePose::new(-3.0, 2.0, 0.4);
        assert!(!footprint_hits(&cx, &task, &c, Phase::Pick));
    }
}
