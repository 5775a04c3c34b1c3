//! Every candidate of one grasp and phase with the first check it fails: what a query weighs,
//! laid out for a 3D view or a report ("why were the nearer poses refused?").
//!
//! [`Planner::survey`] puts the hand on every ring near its height at every approach direction
//! of the table (the candidates a query ranks, before any ranking) and runs each through the
//! query's own checks in the query's order: the table's look-up, the footprint, the reach bounds
//! and the base tolerance's first test, refinement, the arm against the obstacles and the body.
//! It checks every candidate, where a query stops at the first that passes: a tool for
//! inspection, not for a planning loop.

use crate::candidates::{Unscored, generate, score_exactly};
use crate::checks::Checks;
use crate::geometry::BasePose;
use crate::plan::Phase;
use crate::planner::Planner;
use crate::scene::Scene;
use crate::tally::{Rejection, Tally};
use crate::task::Task;

/// The first check a surveyed candidate fails, or that it passes them all.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// It passes every check of its phase (the drive from the start is not checked).
    Feasible,
    /// The table has no feasible orientation for the hand from this base pose.
    Reach,
    /// The footprint, grown by its margin, overlaps an obstacle.
    Footprint,
    /// RMRC from the table's seeds does not reach the hand pose exactly (or the arm's reach
    /// bounds rule it out).
    Refinement,
    /// The arm hits an obstacle or the robot's body at every refined solution.
    Arm,
    /// The grasp is lost somewhere in the base tolerance's box.
    Tolerance,
}

impl Verdict {
    /// Every verdict, in the order of the checks.
    pub const ALL: [Verdict; 6] = [
        Verdict::Feasible,
        Verdict::Reach,
        Verdict::Footprint,
        Verdict::Refinement,
        Verdict::Arm,
        Verdict::Tolerance,
    ];

    /// Its name in views and reports: `feasible`, `reach`, `footprint`, `refinement`, `arm`,
    /// `tolerance`.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Feasible => "feasible",
            Verdict::Reach => "reach",
            Verdict::Footprint => "footprint",
            Verdict::Refinement => "refinement",
            Verdict::Arm => "arm",
            Verdict::Tolerance => "tolerance",
        }
    }
}

/// One surveyed candidate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surveyed {
    /// The base pose (world).
    pub base: BasePose,
    /// The lift (m) of the arm base above its lowest that puts the hand on the candidate's ring.
    pub lift: f64,
    /// The single-phase score from the scene's start (`w_d · distance − w_β · β width`; lower is
    /// better), for a candidate the table finds feasible.
    pub score: Option<f64>,
    /// The first check it fails.
    pub verdict: Verdict,
}

impl Planner<'_> {
    /// Every candidate of grasp `grasp` at `phase` of `scene`, with the first of the query's
    /// checks it fails (see the [module doc](self)). `grasp` is as a [`Placement`] names it: an
    /// index into the scene's grasps and the turn about its free axis (rad; 0 for a fixed
    /// grasp). Empty for a grasp the scene does not have, or a place of a pick-only scene.
    ///
    /// [`Placement`]: crate::Placement
    pub fn survey(&self, scene: &Scene, phase: Phase, grasp: (usize, f64)) -> Vec<Surveyed> {
        let cx = self.context();
        let task = Task::new(&cx, scene);
        let found = task
            .grasps
            .iter()
            .position(|g| g.source == grasp.0 && (g.turn - grasp.1).abs() < 1e-9);
        let Some(grasp) = found else {
            return Vec::new();
        };
        if phase == Phase::Place && scene.object.place.is_none() {
            return Vec::new();
        }
        let hand = *task.hand(phase, grasp);
        let mut bases = Vec::new();
        generate(&cx, &hand, &mut bases);
        let mut tally = Tally::new(task.grasps.len());
        let mut checks = Checks::default();
        bases
            .into_iter()
            .map(|(base, lift)| {
                let item = Unscored {
                    key: 0.0,
                    base,
                    grasp,
                    phase,
                    lift,
                };
                let Some(c) = score_exactly(&cx, &task, &item, &[phase], &scene.start) else {
                    return Surveyed {
                        base,
                        lift,
                        score: None,
                        verdict: Verdict::Reach,
                    };
                };
                let verdict = match checks.check_phase(&cx, &task, &c, phase, &mut tally) {
                    Ok(_) => Verdict::Feasible,
                    Err(Rejection::Footprint) => Verdict::Footprint,
                    Err(Rejection::Refinement) => Verdict::Refinement,
                    Err(Rejection::Arm) => Verdict::Arm,
                    Err(Rejection::Tolerance) => Verdict::Tolerance,
                    Err(Rejection::Undrivable) => {
                        unreachable!("the drive is checked between phases, not by check_phase")
                    }
                };
                Surveyed {
                    base,
                    lift,
                    score: Some(c.score),
                    verdict,
                }
            })
            .collect()
    }
}
