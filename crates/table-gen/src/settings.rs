//! The solver settings of a sweep: the tolerances, the straight line's steps and the rungs of
//! the ladder (`sweep`), recorded in the manifest and part of the table id.

use graspmap_kinematics::{LmOptions, Model, RmrcOptions};
use serde::{Deserialize, Serialize};

/// Solver settings of a sweep; part of the table id. Lengths in metres,
/// angles in radians.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    /// Position tolerance (m).
    pub tol_pos: f64,
    /// Rotation tolerance (rad).
    pub tol_rot: f64,
    /// RMRC waypoint spacing in position (m).
    pub max_step_pos: f64,
    /// RMRC waypoint spacing in rotation (rad).
    pub max_step_rot: f64,
    /// RMRC iteration budget per straight line.
    pub max_steps: u32,
    /// Manipulability below which a waypoint is singular.
    pub singular_threshold: f64,
    /// Whether the manipulability recovery is used.
    pub recovery: bool,
    /// Extra start configurations of the multi-home step: Levenberg–Marquardt polishes from
    /// each, after a straight line from each with [`SolverSettings::home_lines`].
    pub extra_homes: u32,
    /// Levenberg–Marquardt iteration budget.
    pub lm_iters: u32,
    /// Nearest orientations tried as seeds.
    pub neighbours: u32,
    /// Retry passes over unsolved orientations with solved neighbours.
    pub neighbour_passes: u32,
    /// Ladder steps beyond the paper's straight line (2–4 above).
    pub ladder: bool,
    /// Reject targets outside the reach shell of the chain without solving
    /// ([`ReachBounds`](graspmap_kinematics::ReachBounds)). Settings that do not name it read as `false`: the
    /// solver ran on every target.
    #[serde(default)]
    pub reach_shell: bool,
    /// Levenberg–Marquardt gives up after this many iterations in a row
    /// without a 1 % gain ([`LmOptions::stall_iters`]); 0, also what settings
    /// that do not name it read as, runs every polish to `lm_iters`.
    #[serde(default)]
    pub lm_stall: u32,
    /// Solutions of a node, spread over joint space, tried as seeds for each
    /// orientation of that node still unsolved after the neighbour passes
    /// (strategy `node_seed`); 0, also what settings that do not name it read
    /// as, turns the step off.
    #[serde(default)]
    pub node_seeds: u32,
    /// Levenberg–Marquardt holds a joint at a limit out of a step that would
    /// push it further out ([`LmOptions::hold_limits`]); `false`, also what
    /// settings that do not name it read as, clamps the whole step.
    #[serde(default)]
    pub lm_hold_limits: bool,
    /// On an arm with a spherical wrist, a target whose wrist centre the joints before the
    /// wrist reach from none of a spread of starts ([`graspmap_kinematics::SphericalWrist`]: a
    /// necessary condition, tested by a search on the centre's position alone) gets no rung after
    /// the straight line; `false`, also what settings that do not name it read as, runs the
    /// ladder on every target the straight line misses.
    #[serde(default)]
    pub wrist_probe: bool,
    /// On an arm with a spherical wrist, reject without solving (`out_of_reach`) a target whose
    /// wrist centre lies outside the map of where the joints before the wrist can put it
    /// ([`WristMap`](graspmap_kinematics::WristMap): a bound that holds for every configuration within the limits); `false`,
    /// also what settings that do not name it read as, solves them.
    #[serde(default)]
    pub wrist_map: bool,
    /// With the wrist-centre test, on an arm with four joints before its spherical wrist: walk
    /// the target's self-motion from each start that carried the centre into place, the wrist
    /// solved in closed form ([`graspmap_kinematics::SelfMotion`], strategy `self_motion`), and
    /// give a target whose walks find nothing only the neighbour passes, not the heavier rungs;
    /// `false`, also what settings that do not name it read as, runs the ladder after the test.
    #[serde(default)]
    pub self_motion: bool,
    /// The multi-home rung runs a straight line from each extra home before the
    /// Levenberg–Marquardt polishes from them (strategy `multi_home`). Settings that do not name
    /// it read as `true`, what `table-gen` did before it; the default is `false`: the polishes
    /// from the same starts reach the rows the lines did (within ±4 on the coarse presets of
    /// the UR5s and the Pandas, `docs/benchmarks.md`) for about a quarter fewer steps.
    #[serde(default = "yes")]
    pub home_lines: bool,
    /// Levenberg–Marquardt carries the joints it holds at their limits over from one iteration
    /// to the next and lets one go by the sign of its multiplier ([`LmOptions::warm_holds`]):
    /// one solve per iteration where two were. Settings that do not name it read as `false`,
    /// what `table-gen` did before it (each iteration's free step chose the held joints); the
    /// same rows within a few on the coarse presets (`docs/benchmarks.md`).
    #[serde(default)]
    pub lm_warm_holds: bool,
    /// The wrist map at [`MapResolution::Fine`](graspmap_kinematics::MapResolution): 512 angle
    /// bins and cells of a quarter of its reach, admitting less beyond the reach. Settings that
    /// do not name it read as `false`, the coarse map of the tables before it; both are bounds
    /// that hold for every configuration, so the rows reached are the same, the fine map's
    /// `out_of_reach` rows more.
    #[serde(default)]
    pub wrist_map_fine: bool,
}

fn yes() -> bool {
    true
}

impl Default for SolverSettings {
    fn default() -> Self {
        let r = RmrcOptions::default();
        Self {
            tol_pos: r.tol_pos,
            tol_rot: r.tol_rot,
            max_step_pos: r.max_step_pos,
            max_step_rot: r.max_step_rot,
            max_steps: r.max_steps,
            singular_threshold: r.singular_threshold,
            recovery: true,
            extra_homes: 6,
            lm_iters: 60,
            neighbours: 4,
            neighbour_passes: 2,
            ladder: true,
            reach_shell: true,
            lm_stall: 8,
            node_seeds: 6,
            lm_hold_limits: true,
            wrist_probe: true,
            wrist_map: true,
            self_motion: true,
            home_lines: false,
            lm_warm_holds: true,
            wrist_map_fine: true,
        }
    }
}

impl SolverSettings {
    /// The defaults for `model`: [`Default`], with 12 node seeds instead of 6
    /// for a redundant arm (more than six joints). Its solutions of one node
    /// spread along the self-motion of each branch as well as over branches,
    /// and the `joint_limit` rows it misses are reached from more of them; on
    /// a six-joint arm the extra seeds cost more time than they find rows
    /// (`docs/benchmarks.md`).
    pub fn for_model(model: &Model) -> Self {
        let mut s = Self::default();
        if model.dof() > 6 {
            s.node_seeds = 12;
        }
        s
    }

    /// The RMRC options.
    pub fn rmrc(&self) -> RmrcOptions {
        RmrcOptions {
            tol_pos: self.tol_pos,
            tol_rot: self.tol_rot,
            max_step_pos: self.max_step_pos,
            max_step_rot: self.max_step_rot,
            max_steps: self.max_steps,
            singular_threshold: self.singular_threshold,
            recovery: self.recovery,
            ..RmrcOptions::default()
        }
    }

    /// The Levenberg–Marquardt options.
    pub fn lm(&self) -> LmOptions {
        LmOptions {
            tol_pos: self.tol_pos,
            tol_rot: self.tol_rot,
            max_iters: self.lm_iters,
            stall_iters: self.lm_stall,
            hold_limits: self.lm_hold_limits,
            warm_holds: self.lm_warm_holds,
            ..LmOptions::default()
        }
    }
}
