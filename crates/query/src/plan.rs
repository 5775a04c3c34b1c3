//! What a query returns: the chosen base poses with everything a planner needs to execute them,
//! ranked alternatives, or the reason nothing was found. [`Plan::to_json`] gives the CLI's JSON.

use nalgebra::Isometry3;
use serde_json::{Value, json};

use crate::geometry::{BasePose, row_major};
use crate::index::Lookup;

/// Which kind of answer a plan is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// One base pose serves the pick and the place with a common grasp (or a pick-only query).
    Single,
    /// Two base poses, with drivable paths start → pick → place.
    Two,
    /// Nothing feasible; see [`Plan::reason`].
    None,
}

impl Mode {
    /// `"single"`, `"two"` or `"none"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Single => "single",
            Mode::Two => "two",
            Mode::None => "none",
        }
    }
}

/// Which task a base pose serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Picking the object up.
    Pick,
    /// Putting it down.
    Place,
}

impl Phase {
    /// `"pick"` or `"place"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Phase::Pick => "pick",
            Phase::Place => "place",
        }
    }

    /// 0 for the pick, 1 for the place: the index of per-phase arrays.
    pub(crate) fn index(self) -> usize {
        match self {
            Phase::Pick => 0,
            Phase::Place => 1,
        }
    }
}

/// Why no (or no single) base pose was found. New reasons may be added in a minor release.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Reason {
    /// No table node with a feasible orientation lies at the hand's height.
    OutOfReachAtHeight {
        /// The phase.
        phase: Phase,
        /// The hand height in the arm base frame (m) of the first grasp, with a torso lift at
        /// its lowest (no ring is within the height tolerance of it at any lift).
        height: f64,
    },
    /// Nodes exist at that height but no grasp's orientation is feasible there.
    NoFeasibleGrasp {
        /// The phase.
        phase: Phase,
    },
    /// The gripper hits an obstacle at every grasp.
    GripperCollides {
        /// The phase.
        phase: Phase,
        /// The obstacle hit at the first grasp.
        obstacle: String,
    },
    /// Every feasible base pose collides (footprint, or arm at the refined solution), or its
    /// refinement failed.
    EveryCandidateRejected {
        /// The phase (the pick for a common pose).
        phase: Phase,
        /// Candidates whose footprint overlaps an obstacle.
        footprint: usize,
        /// Candidates whose arm hits an obstacle at the refined solution.
        arm: usize,
        /// Candidates whose refinement did not reach the hand pose.
        refinement: usize,
        /// Candidates the base cannot drive to.
        unreachable: usize,
        /// Candidates whose grasp is lost somewhere in the base tolerance's box
        /// ([`QueryOptions::base_tolerance`](crate::QueryOptions)).
        tolerance: usize,
    },
    /// Pick and place are farther apart than `R_max(pick) + R_max(place)`.
    TooFarForOnePose {
        /// Distance between the pick and place hand positions (m).
        distance: f64,
        /// `R_max(pick) + R_max(place)` (m).
        limit: f64,
    },
    /// No base pose serves both with the same grasp (the paper's Theorem 1 intersection is
    /// empty).
    NoCommonGrasp,
    /// Poses exist for both, but the base cannot drive start → pick → place.
    NoPath,
}

impl std::fmt::Display for Reason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Reason::OutOfReachAtHeight { phase, height } => write!(
                f,
                "{}: out of reach at that height: no table node with a feasible orientation within the height tolerance of {height:.3} m (arm base frame)",
                phase.as_str()
            ),
            Reason::NoFeasibleGrasp { phase } => write!(
                f,
                "{}: no grasp of the set is feasible in the table at that height",
                phase.as_str()
            ),
            Reason::GripperCollides { phase, obstacle } => write!(
                f,
                "{}: the gripper hits an obstacle at every grasp (first: {obstacle:?})",
                phase.as_str()
            ),
            Reason::EveryCandidateRejected {
                phase,
                footprint,
                arm,
                refinement,
                unreachable,
                tolerance,
            } => {
                write!(
                    f,
                    "{}: every candidate base pose is rejected ({footprint} footprint collisions, {arm} arm collisions, {refinement} failed refinements, {unreachable} not drivable from the start, {tolerance} not holding the base tolerance)",
                    phase.as_str()
                )?;
                if *tolerance > 0 {
                    write!(
                        f,
                        "; a smaller base tolerance (--base-tolerance-xy, --base-tolerance-yaw) may admit them"
                    )?;
                }
                Ok(())
            }
            Reason::TooFarForOnePose { distance, limit } => write!(
                f,
                "pick and place are {distance:.3} m apart, more than R_max(pick) + R_max(place) = {limit:.3} m"
            ),
            Reason::NoCommonGrasp => write!(
                f,
                "no common grasp: no collision-free base pose serves both the pick and the place with the same grasp"
            ),
            Reason::NoPath => write!(
                f,
                "no path: the base cannot drive from the start to a pick pose and on to a place pose"
            ),
        }
    }
}

/// The score of a base pose; lower is better: `total = w_d · distance − w_β · beta_width`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// Distance term (m): straight-line distance from the start while ranking; the drive length
    /// once the path is known.
    pub distance: f64,
    /// Width of the feasible β range around the grasp (rad); for a common pose, the mean of the
    /// pick and place widths.
    pub beta_width: f64,
    /// The weighted total.
    pub total: f64,
}

/// The smallest distance from one part of the robot to the scene, and to what.
#[derive(Clone, Debug, PartialEq)]
pub struct Clearance {
    /// The distance (m); 0 when touching.
    pub distance: f64,
    /// The obstacle's name, `"floor"`, or `"object"` (the object at the pick, for the footprint).
    pub to: String,
}

/// The smallest clearances of a returned pose, each measured with the shapes the query checks
/// (the arm's collision shapes, the gripper's boxes, the footprint polygon) against the
/// obstacles' boxes (a cylinder as its bounding box for the arm and the gripper): `None` where
/// there is nothing to measure (no obstacle, no gripper, or no `q` without refinement).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Clearances {
    /// The arm's links, from the arm base up, to the obstacles (kept ≥ the arm margin).
    pub arm: Option<Clearance>,
    /// The gripper's boxes to the obstacles but the object's support, and to the floor unless
    /// the object stands on it (kept ≥ the gripper margin).
    pub gripper: Option<Clearance>,
    /// The footprint (without its margin) to the obstacles in the base's height band and to the
    /// object at the pick (kept > the footprint margin).
    pub footprint: Option<Clearance>,
}

impl Clearances {
    /// The clearances as JSON: `{"arm": {"distance", "to"} | null, "gripper": ..., "footprint": ...}`.
    pub fn to_json(&self) -> Value {
        let one = |c: &Option<Clearance>| {
            c.as_ref()
                .map(|c| json!({ "distance": c.distance, "to": c.to }))
        };
        json!({
            "arm": one(&self.arm),
            "gripper": one(&self.gripper),
            "footprint": one(&self.footprint),
        })
    }
}

/// The base error a returned pose was checked to tolerate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToleranceReport {
    /// The box checked and held ([`QueryOptions::base_tolerance`](crate::QueryOptions), or the
    /// scene's); [`BaseTolerance::NONE`](crate::BaseTolerance) when the check is off.
    pub held: crate::BaseTolerance,
    /// With [`QueryOptions::max_tolerance`](crate::QueryOptions): the largest multiple of the box
    /// (of the default box when the check is off) that the pose holds, found by bisection to 1 %
    /// of the box, at most 4 times it.
    pub max: Option<crate::BaseTolerance>,
}

impl ToleranceReport {
    /// The report as JSON: `{"xy": m, "yaw_deg": deg, "max": {"xy", "yaw_deg"} | null}`.
    pub fn to_json(&self) -> Value {
        json!({
            "xy": self.held.xy,
            "yaw_deg": self.held.yaw.to_degrees(),
            "max": self.max.map(|m| json!({ "xy": m.xy, "yaw_deg": m.yaw.to_degrees() })),
        })
    }
}

/// One chosen base pose and how the arm serves it.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// The phase.
    pub phase: Phase,
    /// The base pose in the world.
    pub base: BasePose,
    /// How far (m) the torso lifts the arm base above its lowest
    /// ([`MobileRobot::torso`](crate::MobileRobot)); 0 without a torso.
    pub lift: f64,
    /// The torso lift's joint value (m) at this pose; `None` without a torso.
    pub torso: Option<f64>,
    /// The arm base frame in the world.
    pub arm_base_in_world: Isometry3<f64>,
    /// The hand (TCP) frame in the world.
    pub hand_in_world: Isometry3<f64>,
    /// The hand (TCP) frame in the arm base frame: the table's target.
    pub hand_in_arm_base: Isometry3<f64>,
    /// The grasp: index into the scene's grasp list, and its turn about the free axis (rad).
    pub grasp: (usize, f64),
    /// The table look-up that made it feasible.
    pub lookup: Lookup,
    /// `[β_min, β_max]` (rad) of the feasible β run at the looked-up node and α.
    pub beta_range: Option<(f64, f64)>,
    /// Score terms.
    pub score: Score,
    /// Joint values reaching `hand_in_arm_base` exactly (refined by RMRC from the table's `q`);
    /// `None` without refinement.
    pub q: Option<Vec<f64>>,
    /// Position (m) and rotation (rad) residuals of `q`.
    pub residual: Option<(f64, f64)>,
    /// Drive length (m) to this pose: from the start for the first pose, from the pick pose for
    /// the place pose of a two-pose plan; 0 for the place of a common pose.
    pub path_length: Option<f64>,
    /// On a scene with a map, the drive to this pose as waypoints (world x, y, yaw), from the
    /// start or the pick pose as [`Placement::path_length`], each leg a straight move at one
    /// heading or a turn in place (`docs/scene-format.md`, "map"); `None` without a map and for
    /// the place of a common pose.
    pub drive: Option<Vec<BasePose>>,
    /// The pose refined with the whole-body model ([`QueryOptions::whole_body`](crate::QueryOptions));
    /// `None` when off, or when the robot has no whole-body model.
    pub whole_body: Option<WholeBody>,
    /// The smallest clearances at this pose (with `q`).
    pub clearance: Clearances,
    /// The base tolerance this pose holds; `None` without refinement (no `q` to check it with).
    pub tolerance: Option<ToleranceReport>,
}

/// Why the whole-body refinement of a pose stopped (see [`WholeBody`]). New reasons may be
/// added in a minor release.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum WholeBodyStop {
    /// No descent direction is left: the score's gradient is orthogonal to every motion that
    /// keeps the hands on their poses (a local optimum).
    Stationary,
    /// The next step would put an arm joint beyond its limit.
    JointLimit,
    /// The next step would bring an arm's manipulability below the solver's singular threshold.
    Manipulability,
    /// The next step would put the footprint (grown by the margin) into an obstacle.
    Footprint,
    /// The next step would bring the arm within its margin of an obstacle, or into the floor or
    /// itself.
    ArmCollision,
    /// The hands could not be held on their poses along the next step.
    HandLost,
    /// The descent went on to a pose the base cannot drive to, and was walked back.
    Undrivable,
    /// The descent went on to a pose that does not hold the base tolerance, and was walked back
    /// to the last one that does.
    BaseTolerance,
    /// The step budget ran out.
    StepBudget,
}

impl WholeBodyStop {
    /// `stationary`, `joint_limit`, `manipulability`, `footprint`, `arm_collision`,
    /// `hand_lost`, `undrivable`, `base_tolerance` or `step_budget`.
    pub fn as_str(self) -> &'static str {
        match self {
            WholeBodyStop::Stationary => "stationary",
            WholeBodyStop::JointLimit => "joint_limit",
            WholeBodyStop::Manipulability => "manipulability",
            WholeBodyStop::Footprint => "footprint",
            WholeBodyStop::ArmCollision => "arm_collision",
            WholeBodyStop::HandLost => "hand_lost",
            WholeBodyStop::Undrivable => "undrivable",
            WholeBodyStop::BaseTolerance => "base_tolerance",
            WholeBodyStop::StepBudget => "step_budget",
        }
    }
}

/// A returned pose refined off the table's grid with the whole-body model (base x, y, yaw, the
/// torso lift if the robot has one, and the arm), the hand held on the same grasp pose. It passes every check the table's pose passed:
/// the footprint, the arm against the obstacles, the floor and itself, the joint limits, the
/// solver's manipulability threshold, and the drive.
#[derive(Clone, Debug, PartialEq)]
pub struct WholeBody {
    /// The refined base pose in the world.
    pub base: BasePose,
    /// The refined lift (m) of the arm base above its lowest, as [`Placement::lift`].
    pub lift: f64,
    /// The refined torso lift's joint value (m); `None` without a torso.
    pub torso: Option<f64>,
    /// The arm base frame in the world at `base` and `lift`.
    pub arm_base_in_world: Isometry3<f64>,
    /// The hand (TCP) frame in the arm base frame at `base` and `lift`.
    pub hand_in_arm_base: Isometry3<f64>,
    /// Arm joint values (rad) reaching the hand pose from `base`.
    pub q: Vec<f64>,
    /// Position (m) and rotation (rad) residuals of `q`.
    pub residual: (f64, f64),
    /// How much nearer (m, straight-line xy distance) the refined base is to the goal of the
    /// ranking — the start, or for the place of a two-pose plan the (refined) pick pose — than
    /// the table's pose; ≥ 0.
    pub gain: f64,
    /// Drive length (m) to the refined pose, as [`Placement::path_length`] for the table's.
    pub path_length: Option<f64>,
    /// The drive to the refined pose, as [`Placement::drive`] for the table's.
    pub drive: Option<Vec<BasePose>>,
    /// Descent steps taken.
    pub steps: usize,
    /// Why the descent stopped.
    pub stop: WholeBodyStop,
    /// The smallest clearances at the refined pose.
    pub clearance: Clearances,
    /// The base tolerance the refined pose holds (the descent keeps it).
    pub tolerance: Option<ToleranceReport>,
}

impl WholeBody {
    /// The refinement as JSON (see `docs/scene-format.md`, "Output"), its joint values also by
    /// name ([`Plan::joint_names`]): `joints` (the arm's) and `configuration` (the base's, the
    /// torso's, the held joints' and the arm's).
    pub fn to_json(&self, names: &JointNames) -> Value {
        json!({
            "base": { "x": self.base.x, "y": self.base.y, "yaw": self.base.yaw },
            "torso": self.torso,
            "arm_base_in_world": row_major(&self.arm_base_in_world),
            "hand_in_arm_base": row_major(&self.hand_in_arm_base),
            "q": self.q,
            "joints": joints_by_name(&names.arm, &self.q),
            "configuration": names.configuration(&self.base, self.torso, &self.q),
            "residual": { "position": self.residual.0, "rotation": self.residual.1 },
            "gain": self.gain,
            "path_length": self.path_length,
            "drive": waypoints_json(self.drive.as_deref()),
            "steps": self.steps,
            "stop": self.stop.as_str(),
            "clearance": self.clearance.to_json(),
            "base_tolerance": self.tolerance.as_ref().map(ToleranceReport::to_json),
        })
    }
}

/// A ranked alternative answer.
#[derive(Clone, Debug, PartialEq)]
pub struct Alternative {
    /// The pick pose.
    pub pick: Placement,
    /// The place pose (the same base for a common pose); `None` for pick-only queries.
    pub place: Option<Placement>,
    /// Total score of the pair.
    pub total: f64,
}

/// Counters of the search, for diagnosis and benchmarks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Concrete grasps tried (free axes expanded).
    pub grasps: usize,
    /// Candidate base poses generated.
    pub candidates: usize,
    /// Candidates feasible in the table.
    pub feasible: usize,
    /// Candidates rejected by the footprint check.
    pub footprint_rejected: usize,
    /// Candidates rejected by the arm check or the refinement.
    pub arm_rejected: usize,
    /// Candidates rejected because the grasp is lost somewhere in the base tolerance's box.
    pub tolerance_rejected: usize,
    /// Refinements run: targets solved by RMRC (a target in the arm base frame that several
    /// candidates share is solved once per query).
    pub refinements: usize,
    /// Refinements refused without RMRC: the exact hand pose lies outside the arm's reach bounds
    /// (the table's node, within the look-up tolerance of it, does not).
    pub out_of_reach: usize,
}

/// The answer to a query.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The kind of answer.
    pub mode: Mode,
    /// Why nothing was found (mode `None`), or why a single pose was not possible (mode `Two`).
    pub reason: Option<Reason>,
    /// The pick pose.
    pub pick: Option<Placement>,
    /// The place pose.
    pub place: Option<Placement>,
    /// Further answers in rank order (`top_k − 1` at most).
    pub alternatives: Vec<Alternative>,
    /// The total score of the answer (`pick` and `place` together, as [`Alternative::total`]);
    /// `None` without one.
    pub total: Option<f64>,
    /// Wall time of the query (ms).
    pub elapsed_ms: f64,
    /// Search counters.
    pub stats: Stats,
    /// The URDF's names of the plan's joints: the arm's in the order of every `q`, the base's
    /// and the held ones'.
    pub joint_names: JointNames,
    /// The arm that serves the plan, by its name in `robot.toml` ([`MobileRobot::arm`]).
    ///
    /// [`MobileRobot::arm`]: crate::MobileRobot
    pub arm: String,
}

fn deg(v: f64) -> f64 {
    v.to_degrees()
}

/// Joint values `q` by name, as a JSON object (`{"shoulder_pan_joint": 0.1, ...}`): `names` are
/// in the order of `q` ([`JointNames::arm`]).
pub fn joints_by_name(names: &[String], q: &[f64]) -> Value {
    Value::Object(
        names
            .iter()
            .zip(q)
            .map(|(name, &v)| (name.clone(), json!(v)))
            .collect(),
    )
}

/// The URDF's names of a plan's joints: what a tool that sets joints by name (a ROS
/// `JointState`, a MoveIt `RobotState`, pinocchio) needs to replay an answer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointNames {
    /// The arm's joints, in the order of every `q` of the plan (the table's, checked against
    /// the arm).
    pub arm: Vec<String>,
    /// The base's three joints, the variables of the base pose's x (m), y (m) and yaw (rad), in
    /// that order: a virtual planar base's `name/x`, `name/y`, `name/theta` (MoveIt's), or the
    /// URDF's own base joints. Empty without the `kinematics` feature.
    pub base: Vec<String>,
    /// Joints between the base and the arm base held at one value (a torso lift), by name, with
    /// that value (rad or m). Empty without the `kinematics` feature.
    pub held: Vec<(String, f64)>,
    /// The torso lift the query chooses, whose value each pose gives
    /// ([`Placement::torso`]); `None` without one.
    pub torso: Option<String>,
}

impl JointNames {
    /// The held joints by name, as a JSON object (`{"torso_lift_joint": 0.16}`).
    pub fn held_by_name(&self) -> Value {
        Value::Object(
            self.held
                .iter()
                .map(|(n, v)| (n.clone(), json!(v)))
                .collect(),
        )
    }

    /// The whole configuration at base pose `base`, torso lift joint value `torso` (m) and arm
    /// joints `q`, as a JSON object by joint name: the base joints, the torso, the held joints,
    /// then the arm's.
    pub fn configuration(&self, base: &BasePose, torso: Option<f64>, q: &[f64]) -> Value {
        let base_values = [base.x, base.y, base.yaw];
        let mut out = serde_json::Map::new();
        for (name, v) in self.base.iter().zip(base_values) {
            out.insert(name.clone(), json!(v));
        }
        if let (Some(name), Some(v)) = (&self.torso, torso) {
            out.insert(name.clone(), json!(v));
        }
        for (name, v) in &self.held {
            out.insert(name.clone(), json!(v));
        }
        for (name, v) in self.arm.iter().zip(q) {
            out.insert(name.clone(), json!(v));
        }
        Value::Object(out)
    }
}

impl Placement {
    /// The placement as JSON (see `docs/scene-format.md`, "Output"), its joint values also by
    /// name ([`Plan::joint_names`]): `joints` (the arm's) and `configuration` (the base's, the
    /// torso's, the held joints' and the arm's), when it has a `q`.
    pub fn to_json(&self, names: &JointNames) -> Value {
        json!({
            "base": { "x": self.base.x, "y": self.base.y, "yaw": self.base.yaw },
            "torso": self.torso,
            "arm_base_in_world": row_major(&self.arm_base_in_world),
            "hand_in_world": row_major(&self.hand_in_world),
            "hand_in_arm_base": row_major(&self.hand_in_arm_base),
            "grasp": { "index": self.grasp.0, "turn_deg": deg(self.grasp.1) },
            "beta_range_deg": self.beta_range.map(|(a, b)| [deg(a), deg(b)]),
            "score": {
                "distance": self.score.distance,
                "beta_width_deg": deg(self.score.beta_width),
                "total": self.score.total,
            },
            "table": {
                "node_id": self.lookup.node_id,
                "orient_id": self.lookup.orient_id,
                "position_error": self.lookup.position_error,
                "rotation_error_deg": deg(self.lookup.rotation_error),
            },
            "q": self.q,
            "joints": self.q.as_deref().map(|q| joints_by_name(&names.arm, q)),
            "configuration": self
                .q
                .as_deref()
                .map(|q| names.configuration(&self.base, self.torso, q)),
            "residual": self.residual.map(|(p, r)| json!({ "position": p, "rotation": r })),
            "path_length": self.path_length,
            "drive": waypoints_json(self.drive.as_deref()),
            "clearance": self.clearance.to_json(),
            "base_tolerance": self.tolerance.as_ref().map(ToleranceReport::to_json),
            "whole_body": self.whole_body.as_ref().map(|w| w.to_json(names)),
        })
    }
}

/// Waypoints as JSON: `[[x, y, yaw], ...]`, or null.
fn waypoints_json(drive: Option<&[BasePose]>) -> Value {
    drive.map_or(Value::Null, |w| {
        Value::Array(w.iter().map(|p| json!([p.x, p.y, p.yaw])).collect())
    })
}

impl Plan {
    /// The plan as JSON: `mode`, `arm`, `total`, `reason`, `elapsed_ms`, `joint_names` (the arm's),
    /// `base_joint_names`, `torso_joint`, `held_joints`, `pick`, `place`, `alternatives`, `stats`; each
    /// placement with its `joints` and `configuration` by name.
    pub fn to_json(&self) -> Value {
        let placement = |p: &Placement| p.to_json(&self.joint_names);
        json!({
            "mode": self.mode.as_str(),
            "arm": self.arm,
            "total": self.total,
            "reason": self.reason.as_ref().map(|r| r.to_string()),
            "elapsed_ms": self.elapsed_ms,
            "joint_names": self.joint_names.arm,
            "base_joint_names": self.joint_names.base,
            "torso_joint": self.joint_names.torso,
            "held_joints": self.joint_names.held_by_name(),
            "pick": self.pick.as_ref().map(placement),
            "place": self.place.as_ref().map(placement),
            "alternatives": self.alternatives.iter().map(|a| json!({
                "pick": placement(&a.pick),
                "place": a.place.as_ref().map(placement),
                "total": a.total,
            })).collect::<Vec<_>>(),
            "stats": {
                "grasps": self.stats.grasps,
                "candidates": self.stats.candidates,
                "feasible": self.stats.feasible,
                "footprint_rejected": self.stats.footprint_rejected,
                "arm_rejected": self.stats.arm_rejected,
                "tolerance_rejected": self.stats.tolerance_rejected,
                "refinements": self.stats.refinements,
                "out_of_reach": self.stats.out_of_reach,
            },
        })
    }
}
