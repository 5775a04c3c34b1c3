//! What every stage of a query reads and none changes: the table, the robot, the options and what
//! the planner derived from them once (the look-up tolerance, the ring height window, the arm's
//! reach bounds).
//!
//! The stages take a [`Context`] rather than the [`Planner`](crate::Planner), so that the façade
//! (`planner.rs`) is the only file that knows both the public API and the stages, and a stage can
//! be run on its own in a test.

use nalgebra::Isometry3;

use crate::geometry::BasePose;
use crate::index::{Lookup, LookupTolerance, TableIndex};
use crate::options::QueryOptions;
use crate::robot::MobileRobot;

/// The read-only context of one query, borrowed from its planner.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Context<'q> {
    pub index: &'q TableIndex,
    pub robot: &'q MobileRobot,
    pub opts: &'q QueryOptions,
    /// The look-up tolerances in use: the option, or the table's default.
    pub tol: LookupTolerance,
    /// Height window (m) of the rings that generate candidates.
    pub height_tol: f64,
    /// The arm's reach bounds: a target outside them is not handed to RMRC.
    #[cfg(feature = "kinematics")]
    pub reach: Option<&'q graspmap_kinematics::ReachBounds>,
}

impl Context<'_> {
    /// The arm base frame in the world for base pose `base`.
    pub fn arm_base_in_world(&self, base: &BasePose) -> Isometry3<f64> {
        base.isometry() * self.robot.mount
    }

    /// The table's look-up of the world hand pose `hand_in_world` from base pose `base`.
    pub fn lookup(&self, base: &BasePose, hand_in_world: &Isometry3<f64>) -> Lookup {
        let hand = self.arm_base_in_world(base).inverse() * hand_in_world;
        self.index.lookup(&hand, &self.tol)
    }

    /// The ranking score of `base` with β width `beta` (rad), distance from `from`.
    pub fn score(&self, from: &BasePose, base: &BasePose, beta: f64) -> f64 {
        self.opts.weights.score(from.distance(base), beta)
    }

    /// The height (m) of a world hand pose in the arm base frame.
    pub fn hand_height(&self, hand: &Isometry3<f64>) -> f64 {
        hand.translation.z - self.robot.arm_base_height()
    }

    /// The widest β range (rad) a look-up can give: every β sample feasible.
    pub fn beta_max(&self) -> f64 {
        self.index.beta_step() * f64::from(self.index.beta_count())
    }
}
