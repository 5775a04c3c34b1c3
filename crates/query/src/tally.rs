//! The counters of one query: the plan's [`Stats`], and per phase why candidates fell out, from
//! which the [`Reason`] of an empty answer is told.

use crate::plan::{Phase, Reason, Stats};
use crate::task::PhaseTask;

/// Why a candidate was rejected in one phase.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Rejection {
    /// The footprint (grown by the margin) overlaps an obstacle.
    Footprint,
    /// The arm hits an obstacle at every refined solution.
    #[cfg_attr(not(feature = "kinematics"), allow(dead_code))]
    Arm,
    /// No table seed's RMRC reached the exact hand pose.
    Refinement,
    /// The base cannot drive there from the start.
    Undrivable,
    /// The grasp is lost somewhere in the base tolerance's box.
    #[cfg_attr(not(feature = "kinematics"), allow(dead_code))]
    Tolerance,
}

/// What one phase's candidates met.
#[derive(Clone, Debug, Default)]
pub(crate) struct PhaseTally {
    /// Some ring with a feasible orientation lies at the hand height of some grasp.
    pub rings: bool,
    /// Candidates feasible in the table.
    pub feasible: usize,
    pub footprint: usize,
    pub arm: usize,
    pub refinement: usize,
    pub undrivable: usize,
    pub tolerance: usize,
}

impl PhaseTally {
    fn count(&mut self, r: Rejection) {
        match r {
            Rejection::Footprint => self.footprint += 1,
            Rejection::Arm => self.arm += 1,
            Rejection::Refinement => self.refinement += 1,
            Rejection::Undrivable => self.undrivable += 1,
            Rejection::Tolerance => self.tolerance += 1,
        }
    }

    /// Why `phase` has no answer: the first stage that left nothing.
    pub fn reason(&self, phase: Phase, task: &PhaseTask, height: f64) -> Reason {
        if !self.rings {
            Reason::OutOfReachAtHeight { phase, height }
        } else if task.gripper_free_count == 0 {
            Reason::GripperCollides {
                phase,
                obstacle: task.first_gripper_hit.clone().unwrap_or_default(),
            }
        } else if self.feasible == 0 {
            Reason::NoFeasibleGrasp { phase }
        } else {
            Reason::EveryCandidateRejected {
                phase,
                footprint: self.footprint,
                arm: self.arm,
                refinement: self.refinement,
                unreachable: self.undrivable,
                tolerance: self.tolerance,
            }
        }
    }
}

/// The counters of one query.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tally {
    pub stats: Stats,
    phases: [PhaseTally; 2],
}

impl Tally {
    /// Counters for a query of `grasps` concrete grasps.
    pub fn new(grasps: usize) -> Tally {
        Tally {
            stats: Stats {
                grasps,
                ..Stats::default()
            },
            phases: Default::default(),
        }
    }

    /// The counters of `phase`.
    pub fn phase(&self, phase: Phase) -> &PhaseTally {
        &self.phases[phase.index()]
    }

    /// Notes whether rings lie at the hand height of a grasp of `phase`.
    pub fn rings(&mut self, phase: Phase, any: bool) {
        self.phases[phase.index()].rings |= any;
    }

    /// `n` candidates generated.
    pub fn generated(&mut self, n: usize) {
        self.stats.candidates += n;
    }

    /// One generated candidate of `phase` feasible in the table.
    pub fn feasible(&mut self, phase: Phase) {
        self.stats.feasible += 1;
        self.phases[phase.index()].feasible += 1;
    }

    /// A candidate rejected in `phase`, counted for the reason and in the plan's stats.
    pub fn reject(&mut self, phase: Phase, r: Rejection) {
        self.phases[phase.index()].count(r);
        match r {
            Rejection::Footprint => self.stats.footprint_rejected += 1,
            Rejection::Arm | Rejection::Refinement => self.stats.arm_rejected += 1,
            Rejection::Tolerance => self.stats.tolerance_rejected += 1,
            Rejection::Undrivable => {}
        }
    }

    /// A checked candidate the base cannot drive to from the start (counted for the reason of
    /// the pick, which is where the drive from the start ends).
    pub fn undrivable(&mut self) {
        self.phases[Phase::Pick.index()].count(Rejection::Undrivable);
    }

    /// A target refused before RMRC: outside the arm's reach bounds.
    #[cfg_attr(not(feature = "kinematics"), allow(dead_code))]
    pub fn out_of_reach(&mut self) {
        self.stats.out_of_reach += 1;
    }

    /// One RMRC refinement run (a target solved).
    pub fn refinement(&mut self) {
        self.stats.refinements += 1;
    }
}
