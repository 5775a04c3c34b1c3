//! What every stage of a query reads and none changes: the table, the robot, the options and what
//! the planner derived from them once (the look-up tolerance, the ring height window, the arm's
//! reach bounds).
//!
//! The stages take a [`Context`] rather than the [`Planner`](crate::Planner), so that the façade
//! (`planner.rs`) is the only file that knows both the public API and the stages, and a stage can
//! be run on its own in a test.

use nalgebra::{Isometry3, Translation3};

use crate::geometry::BasePose;
use crate::index::{Lookup, LookupTolerance, Ring, TableIndex};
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
    /// The lifts (m) of the arm base above its lowest that the query may choose, `(low, high)`:
    /// the torso lift's travel, one value with the torso held by the options, `(0, 0)` without a
    /// torso.
    pub lifts: (f64, f64),
    /// The arm's reach bounds: a target outside them is not handed to RMRC.
    #[cfg(feature = "kinematics")]
    pub reach: Option<&'q graspmap_kinematics::ReachBounds>,
}

impl<'q> Context<'q> {
    /// The arm base frame in the world for base pose `base`, the arm base lifted `lift` (m) above
    /// its lowest.
    pub fn arm_base_in_world(&self, base: &BasePose, lift: f64) -> Isometry3<f64> {
        base.isometry() * Translation3::new(0.0, 0.0, lift) * self.robot.mount
    }

    /// The table's look-up of the world hand pose `hand_in_world` from base pose `base` with the
    /// arm base lifted `lift` (m).
    pub fn lookup(&self, base: &BasePose, lift: f64, hand_in_world: &Isometry3<f64>) -> Lookup {
        let hand = self.arm_base_in_world(base, lift).inverse() * hand_in_world;
        self.index.lookup(&hand, &self.tol)
    }

    /// The torso lift's joint value (m) at lift `lift` (m); `None` without a torso.
    pub fn torso_at(&self, lift: f64) -> Option<f64> {
        self.robot.torso.as_ref().map(|t| t.value(lift))
    }

    /// Whether the query chooses a lift (a torso lift that the options do not hold).
    pub fn lifts_vary(&self) -> bool {
        self.lifts.1 > self.lifts.0
    }

    /// The lift (m) that puts a hand at height `z` (arm base frame at its lowest) at the height
    /// `ring_z` of a ring, within the lifts allowed.
    pub fn lift_to(&self, z: f64, ring_z: f64) -> f64 {
        (z - ring_z).clamp(self.lifts.0, self.lifts.1)
    }

    /// The rings that a hand at height `z` (arm base frame at its lowest) can be brought to by
    /// some lift, within the ring height window, with the lift that does it (m), lowest ring first.
    pub fn rings_for(&self, z: f64) -> impl Iterator<Item = (&'q Ring, f64)> + '_ {
        let (lo, hi) = self.lifts;
        // Rings from z − hi − tol to z − lo + tol: the window about z − lift for every lift.
        let mid = z - 0.5 * (lo + hi);
        self.index
            .rings_near(mid, 0.5 * (hi - lo) + self.height_tol)
            .map(move |r| (r, self.lift_to(z, r.z)))
    }

    /// The table's look-up of the world hand pose `hand_in_world` from base pose `base` at the
    /// lift that serves it best: of the lifts that bring the hand onto a ring at its distance
    /// from the arm base axis, the one whose look-up is feasible with the widest β run (the
    /// lowest lift of equals); the lowest lift's look-up when none is feasible. With one lift
    /// allowed, that lift's look-up.
    pub fn best_lookup(&self, base: &BasePose, hand_in_world: &Isometry3<f64>) -> (f64, Lookup) {
        let low = self.lifts.0;
        let at_low = self.arm_base_in_world(base, low).inverse() * hand_in_world;
        let first = self.index.lookup(&at_low, &self.tol);
        if !self.lifts_vary() {
            return (low, first);
        }
        let c = self.index.centre();
        let rho = (at_low.translation.vector.xy() - nalgebra::Vector2::new(c[0], c[1])).norm();
        let z = at_low.translation.z + low;
        let step = self.index.beta_step();
        let mut best = (low, first);
        for (ring, lift) in self.rings_for(z) {
            if (ring.rho - rho).abs() > self.tol.position || lift == best.0 {
                continue;
            }
            let mut hand = at_low;
            hand.translation.z -= lift - low;
            let look = self.index.lookup(&hand, &self.tol);
            let better = match (look.feasible, best.1.feasible) {
                (true, false) => true,
                (true, true) => {
                    let (a, b) = (look.beta_width(step), best.1.beta_width(step));
                    a > b || (a == b && lift < best.0)
                }
                _ => false,
            };
            if better {
                best = (lift, look);
            }
        }
        best
    }

    /// The ranking score of `base` with β width `beta` (rad), distance from `from`.
    pub fn score(&self, from: &BasePose, base: &BasePose, beta: f64) -> f64 {
        self.opts.weights.score(from.distance(base), beta)
    }

    /// The height (m) of a world hand pose in the arm base frame at its lowest.
    pub fn hand_height(&self, hand: &Isometry3<f64>) -> f64 {
        hand.translation.z - self.robot.arm_base_height()
    }

    /// The widest β range (rad) a look-up can give: every β sample feasible.
    pub fn beta_max(&self) -> f64 {
        self.index.beta_step() * f64::from(self.index.beta_count())
    }
}
