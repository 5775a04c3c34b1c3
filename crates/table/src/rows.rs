//! Plain row structs of the three files (spec §7) and the row rules they must satisfy.
//!
//! [`GraspRow`] is both what a generator pushes into a [`TableWriter`](crate::TableWriter) and what
//! a reader decodes; [`GraspRow::out_of_reach`] builds the row of a target rejected by the reach
//! bound, and struct update syntax fills in a solver outcome:
//!
//! ```
//! use graspmap_table::{GraspRow, Status, strategy};
//! # let sampling: graspmap_table::Sampling = serde_json::from_str(r#"{"grid": {"r_min": 0.5,
//! #   "r_max": 0.5, "r_step": 0.1, "pan_step_deg": 90, "tilt_min_deg": 0, "tilt_max_deg": 0,
//! #   "tilt_step_deg": 10}}"#).unwrap();
//! let pose = sampling.pose(0, 0).unwrap();
//! let row = GraspRow {
//!     status: Status::Reached,
//!     strategy: Some(strategy::STRAIGHT_LINE.to_owned()),
//!     q: Some(vec![0.0, 0.3, -0.2, 0.0, 1.1, 0.0]),
//!     manipulability: Some(0.02),
//!     pos_err: Some(1e-5),
//!     rot_err: Some(1e-4),
//!     steps: 57,
//!     ..GraspRow::out_of_reach(&pose)
//! };
//! row.check(6).unwrap();
//! assert!(row.reachable());
//! ```
//!
//! [`NodeRow`]s and [`BetaRangeRow`]s are derived from a node's grasp rows by [`NodeSummary`] and
//! [`crate::beta::node_beta_ranges`]; the writer does this itself.

use std::fmt;
use std::str::FromStr;

use crate::grid::Node;
use crate::rotation::Quat;
use crate::sampling::{Pose, Sampling};

/// Tolerance for comparing stored target values with the values the settings give (spec §7.1).
pub const TARGET_TOL: f64 = 1e-9;

/// Outcome of one target (spec §7.4). A closed set in format version 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// Reached within tolerance, no limit violation, no collision.
    Reached,
    /// A joint limit blocked progress.
    JointLimit,
    /// Stopped at a singularity; recovery did not help.
    Singular,
    /// The arm would pass below the floor plane.
    FloorCollision,
    /// Two arm links would collide.
    SelfCollision,
    /// Iteration budget exhausted with the residual above tolerance.
    NotConverged,
    /// Rejected by a cheap reach bound; the solver did not run.
    OutOfReach,
}

impl Status {
    /// Every status, in the order of spec §7.4.
    pub const ALL: [Status; 7] = [
        Status::Reached,
        Status::JointLimit,
        Status::Singular,
        Status::FloorCollision,
        Status::SelfCollision,
        Status::NotConverged,
        Status::OutOfReach,
    ];

    /// The string stored in the `status` column.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Reached => "reached",
            Status::JointLimit => "joint_limit",
            Status::Singular => "singular",
            Status::FloorCollision => "floor_collision",
            Status::SelfCollision => "self_collision",
            Status::NotConverged => "not_converged",
            Status::OutOfReach => "out_of_reach",
        }
    }

    /// Whether the solver ran (every status but [`Status::OutOfReach`]).
    pub fn solver_ran(self) -> bool {
        self != Status::OutOfReach
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A string that is not one of the statuses of spec §7.4.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown status {0:?}; expected one of reached, joint_limit, singular, floor_collision, self_collision, not_converged, out_of_reach"
)]
pub struct UnknownStatus(pub String);

impl FromStr for Status {
    type Err = UnknownStatus;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Status::ALL
            .into_iter()
            .find(|st| st.as_str() == s)
            .ok_or_else(|| UnknownStatus(s.to_owned()))
    }
}

/// The documented strategy strings of spec §7.5. The set is open: any string matching
/// `[a-z][a-z0-9_]*` is valid ([`is_valid_strategy`]).
pub mod strategy {
    /// RMRC along a straight line from the home configuration (paper §3.1).
    pub const STRAIGHT_LINE: &str = "straight_line";
    /// RMRC after moving to a maximal-manipulability configuration (paper §3.1).
    pub const RECOVERY: &str = "recovery";
    /// Seeded from a neighbouring target's solution.
    pub const NEIGHBOUR_SEED: &str = "neighbour_seed";
    /// Polished from one of a few solutions of other orientations of the
    /// same node, spread over joint space.
    pub const NODE_SEED: &str = "node_seed";
    /// RMRC from one of several alternative start configurations.
    pub const MULTI_HOME: &str = "multi_home";
    /// Damped least squares polishing of a near miss.
    pub const LM_POLISH: &str = "lm_polish";
    /// Found on a walk along the target's self-motion, the wrist solved in closed form (an arm
    /// with a spherical wrist and four joints before it).
    pub const SELF_MOTION: &str = "self_motion";
    /// All documented strategies.
    pub const KNOWN: [&str; 7] = [
        STRAIGHT_LINE,
        RECOVERY,
        NEIGHBOUR_SEED,
        NODE_SEED,
        MULTI_HOME,
        LM_POLISH,
        SELF_MOTION,
    ];
}

/// Whether `s` is a valid strategy string, `[a-z][a-z0-9_]*` (spec §7.5).
pub fn is_valid_strategy(s: &str) -> bool {
    let mut bytes = s.bytes();
    matches!(bytes.next(), Some(b'a'..=b'z'))
        && bytes.all(|b| matches!(b, b'a'..=b'z' | b'0'..=b'9' | b'_'))
}

/// One row of `grasps.parquet` (spec §7.1). Lengths in m, angles in rad, arm base frame.
///
/// The `reachable` column is not a field: it is [`GraspRow::reachable`], derived from `status`, so
/// the two cannot disagree.
#[derive(Clone, Debug, PartialEq)]
pub struct GraspRow {
    /// Node id.
    pub node_id: u32,
    /// Orientation id.
    pub orient_id: u32,
    /// Target TCP position `(x, y, z)` (m, arm base frame).
    pub position: [f64; 3],
    /// Node radius (m).
    pub r: f64,
    /// Node pan (rad).
    pub pan: f64,
    /// Node tilt (rad).
    pub tilt: f64,
    /// α (rad), `None` in the uniform scheme.
    pub alpha: Option<f64>,
    /// β (rad), `None` in the uniform scheme.
    pub beta: Option<f64>,
    /// Target TCP orientation (arm base frame, `w ≥ 0`).
    pub rotation: Quat,
    /// Outcome.
    pub status: Status,
    /// Strategy that reached the target; `Some` iff reachable.
    pub strategy: Option<String>,
    /// Joint values (rad or m) in `graspmap.joint_names` order; `Some` iff reachable.
    pub q: Option<Vec<f64>>,
    /// Manipulability at `q`, ≥ 0; `Some` iff reachable.
    pub manipulability: Option<f64>,
    /// Final position error (m), ≥ 0; `None` iff out of reach.
    pub pos_err: Option<f64>,
    /// Final rotation error (rad), in `[0, π]`; `None` iff out of reach.
    pub rot_err: Option<f64>,
    /// Solver iterations over all strategies tried; 0 when out of reach.
    pub steps: u32,
    /// Whether the outcome used the singularity recovery; false when out of reach.
    pub recovered: bool,
}

impl GraspRow {
    /// The row of a target rejected by the reach bound (`status = out_of_reach`): the target
    /// columns from `pose`, every outcome column null, zero or false. The starting point for other
    /// outcomes through struct update syntax.
    pub fn out_of_reach(pose: &Pose) -> GraspRow {
        GraspRow {
            node_id: pose.node.id,
            orient_id: pose.orient_id,
            position: pose.node.position,
            r: pose.node.r,
            pan: pose.node.pan,
            tilt: pose.node.tilt,
            alpha: pose.alpha,
            beta: pose.beta,
            rotation: pose.rotation,
            status: Status::OutOfReach,
            strategy: None,
            q: None,
            manipulability: None,
            pos_err: None,
            rot_err: None,
            steps: 0,
            recovered: false,
        }
    }

    /// The `reachable` column: `status == Reached`.
    pub fn reachable(&self) -> bool {
        self.status == Status::Reached
    }

    /// Checks the null and value rules of spec §7.1 that a row satisfies on its own, for a robot
    /// with `n_joints` joints.
    ///
    /// # Errors
    ///
    /// The first broken rule, naming the column.
    pub fn check(&self, n_joints: usize) -> Result<(), RowError> {
        let err = |column: &'static str, rule: String| {
            Err(RowError {
                node_id: self.node_id,
                orient_id: self.orient_id,
                column,
                rule,
            })
        };
        let reachable = self.reachable();
        let ran = self.status.solver_ran();
        match (&self.strategy, reachable) {
            (Some(s), true) if !is_valid_strategy(s) => {
                return err("strategy", format!("{s:?} does not match [a-z][a-z0-9_]*"));
            }
            (Some(_), false) => return err("strategy", "must be null when not reachable".into()),
            (None, true) => return err("strategy", "must be set when reachable".into()),
            _ => {}
        }
        match (&self.q, reachable) {
            (Some(q), true) if q.len() != n_joints => {
                return err(
                    "q",
                    format!("has {} values, the table has {n_joints} joints", q.len()),
                );
            }
            (Some(q), true) if !q.iter().all(|v| v.is_finite()) => {
                return err("q", format!("{q:?} holds a non-finite value"));
            }
            (Some(_), false) => return err("q", "must be null when not reachable".into()),
            (None, true) => return err("q", "must be set when reachable".into()),
            _ => {}
        }
        match (self.manipulability, reachable) {
            (Some(m), true) if !(m >= 0.0 && m.is_finite()) => {
                return err("manipulability", format!("{m} is not a finite value ≥ 0"));
            }
            (Some(_), false) => {
                return err("manipulability", "must be null when not reachable".into());
            }
            (None, true) => return err("manipulability", "must be set when reachable".into()),
            _ => {}
        }
        for (column, value, max) in [
            ("pos_err", self.pos_err, f64::INFINITY),
            ("rot_err", self.rot_err, std::f64::consts::PI + TARGET_TOL),
        ] {
            match (value, ran) {
                (Some(v), true) if !(0.0..=max).contains(&v) => {
                    return err(column, format!("{v} is outside [0, {max}]"));
                }
                (Some(_), false) => {
                    return err(column, "must be null when status is out_of_reach".into());
                }
                (None, true) => {
                    return err(column, "must be set when the solver ran".into());
                }
                _ => {}
            }
        }
        if !ran && self.steps != 0 {
            return err(
                "steps",
                format!("is {} but must be 0 when out_of_reach", self.steps),
            );
        }
        if !ran && self.recovered {
            return err("recovered", "must be false when out_of_reach".into());
        }
        let r = self.rotation;
        if !((r.norm() - 1.0).abs() <= 1e-12 && r.w >= 0.0) {
            return err("qw", format!("{r:?} is not a unit quaternion with w ≥ 0"));
        }
        Ok(())
    }

    /// Checks that the target columns equal what `sampling` gives for `(node_id, orient_id)`
    /// within [`TARGET_TOL`] (spec §7.1).
    ///
    /// # Errors
    ///
    /// The first differing column, or `node_id`/`orient_id` when out of range.
    pub fn check_target(&self, sampling: &Sampling) -> Result<(), RowError> {
        let err = |column: &'static str, rule: String| {
            Err(RowError {
                node_id: self.node_id,
                orient_id: self.orient_id,
                column,
                rule,
            })
        };
        let Some(node) = sampling.grid.node(self.node_id) else {
            return err(
                "node_id",
                format!("is beyond the {} nodes of the grid", sampling.node_count()),
            );
        };
        let Some(pose) = sampling.pose_at(&node, self.orient_id) else {
            return err(
                "orient_id",
                format!(
                    "is beyond the {} orientations of the scheme",
                    sampling.orientation_count()
                ),
            );
        };
        let close = |a: f64, b: f64| (a - b).abs() <= TARGET_TOL;
        let scalars = [
            ("x", self.position[0], node.position[0]),
            ("y", self.position[1], node.position[1]),
            ("z", self.position[2], node.position[2]),
            ("r", self.r, node.r),
            ("pan", self.pan, node.pan),
            ("tilt", self.tilt, node.tilt),
        ];
        for (column, found, want) in scalars {
            if !close(found, want) {
                return err(column, format!("is {found}, the settings give {want}"));
            }
        }
        for (column, found, want) in [
            ("alpha", self.alpha, pose.alpha),
            ("beta", self.beta, pose.beta),
        ] {
            let ok = match (found, want) {
                (Some(f), Some(w)) => close(f, w),
                (None, None) => true,
                _ => false,
            };
            if !ok {
                return err(column, format!("is {found:?}, the settings give {want:?}"));
            }
        }
        let (f, w) = (self.rotation, pose.rotation);
        for (column, a, b) in [
            ("qx", f.x, w.x),
            ("qy", f.y, w.y),
            ("qz", f.z, w.z),
            ("qw", f.w, w.w),
        ] {
            if !close(a, b) {
                return err(column, format!("is {a}, the settings give {b}"));
            }
        }
        Ok(())
    }
}

/// A row that breaks a rule of spec §7.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("row (node {node_id}, orientation {orient_id}): column {column} {rule}")]
pub struct RowError {
    /// Node id of the row.
    pub node_id: u32,
    /// Orientation id of the row (0 for rows of `nodes` and `beta_ranges`).
    pub orient_id: u32,
    /// The column at fault.
    pub column: &'static str,
    /// What is wrong, in words.
    pub rule: String,
}

/// One row of `nodes.parquet` (spec §7.2). Lengths in m, angles in rad, arm base frame.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeRow {
    /// Node id.
    pub node_id: u32,
    /// Node position (m, arm base frame).
    pub position: [f64; 3],
    /// Node radius (m).
    pub r: f64,
    /// Node pan (rad).
    pub pan: f64,
    /// Node tilt (rad).
    pub tilt: f64,
    /// Rows of the node whose status is not `out_of_reach`.
    pub orientations_tried: u32,
    /// Reachable rows of the node.
    pub reachable_count: u32,
    /// `reachable_count / n_orient`, in `[0, 1]`.
    pub reachability_index: f64,
    /// Largest manipulability over reachable rows; `None` iff `reachable_count == 0`.
    pub max_manipulability: Option<f64>,
    /// `orientations_tried == 0`: the reach bound rejected every orientation.
    pub skipped_unreachable: bool,
}

/// One row of `beta_ranges.parquet` (spec §7.3): a maximal run of reachable β at one α of a node.
#[derive(Clone, Debug, PartialEq)]
pub struct BetaRangeRow {
    /// Node id.
    pub node_id: u32,
    /// Node position (m, arm base frame).
    pub position: [f64; 3],
    /// α (rad).
    pub alpha: f64,
    /// β of the run's first sample (rad).
    pub beta_min: f64,
    /// β of the run's last sample, inclusive (rad).
    pub beta_max: f64,
    /// Number of β samples in the run, ≥ 1.
    pub run_length: u32,
}

/// Accumulates one node's grasp rows into its [`NodeRow`] and its reachable bits (for
/// [`crate::beta::node_beta_ranges`]).
#[derive(Clone, Debug)]
pub struct NodeSummary {
    node: Node,
    n_orient: u32,
    tried: u32,
    reachable: Vec<bool>,
    reachable_count: u32,
    max_manipulability: Option<f64>,
    rows: u32,
}

impl NodeSummary {
    /// An empty summary of `node` in a scheme with `n_orient` orientations.
    pub fn new(node: Node, n_orient: u32) -> NodeSummary {
        NodeSummary {
            node,
            n_orient,
            tried: 0,
            reachable: vec![false; n_orient as usize],
            reachable_count: 0,
            max_manipulability: None,
            rows: 0,
        }
    }

    /// Adds one row of this node (the caller guarantees `row.node_id` and a fresh `orient_id`).
    pub fn add(&mut self, row: &GraspRow) {
        self.rows += 1;
        if row.status.solver_ran() {
            self.tried += 1;
        }
        if row.reachable() {
            self.reachable_count += 1;
            if let Some(flag) = self.reachable.get_mut(row.orient_id as usize) {
                *flag = true;
            }
            if let Some(m) = row.manipulability {
                self.max_manipulability = Some(self.max_manipulability.map_or(m, |x| x.max(m)));
            }
        }
    }

    /// Number of rows added.
    pub fn rows(&self) -> u32 {
        self.rows
    }

    /// The node.
    pub fn node(&self) -> &Node {
        &self.node
    }

    /// Reachable flags indexed by `orient_id`.
    pub fn reachable_bits(&self) -> &[bool] {
        &self.reachable
    }

    /// The node's row of `nodes.parquet`.
    pub fn row(&self) -> NodeRow {
        NodeRow {
            node_id: self.node.id,
            position: self.node.position,
            r: self.node.r,
            pan: self.node.pan,
            tilt: self.node.tilt,
            orientations_tried: self.tried,
            reachable_count: self.reachable_count,
            reachability_index: if self.n_orient == 0 {
                0.0
            } else {
                f64::from(self.reachable_count) / f64::from(self.n_orient)
            },
            max_manipulability: self.max_manipulability,
            skipped_unreachable: self.tried == 0,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sampling::tests::example_sampling;

    pub(crate) fn reached(pose: &Pose, n_joints: usize) -> GraspRow {
        GraspRow {
            status: Status::Reached,
            strategy: Some(strategy::STRAIGHT_LINE.to_owned()),
            q: Some((0..n_joints).map(|j| 0.1 * j as f64).collect()),
            manipulability: Some(0.05),
            pos_err: Some(1e-6),
            rot_err: Some(1e-5),
            steps: 40,
            recovered: false,
            ..GraspRow::out_of_reach(pose)
        }
    }

    #[test]
    fn status_strings_round_trip_and_unknown_is_refused() {
        for s in Status::ALL {
            assert_eq!(s.as_str().parse::<Status>(), Ok(s));
        }
        assert_eq!(
            "Reached".parse::<Status>(),
            Err(UnknownStatus("Reached".into()))
        );
    }

    #[test]
    fn strategy_strings() {
        for s in strategy::KNOWN {
            assert!(is_valid_strategy(s));
        }
        for bad in ["", "Straight", "1st", "a-b", "a b", "é"] {
            assert!(!is_valid_strategy(bad), "{bad:?}");
        }
        assert!(is_valid_strategy("ik_fast2"));
    }

    #[test]
    fn null_rules_are_enforced_per_column() {
        let s = example_sampling();
        let pose = s.pose(7, 100).unwrap();
        let ok = reached(&pose, 6);
        ok.check(6).unwrap();
        ok.check_target(&s).unwrap();
        GraspRow::out_of_reach(&pose).check(6).unwrap();
        let not_conv = GraspRow {
            status: Status::NotConverged,
            pos_err: Some(0.1),
            rot_err: Some(0.2),
            steps: 300,
            recovered: true,
            ..GraspRow::out_of_reach(&pose)
        };
        not_conv.check(6).unwrap();
        let cases: Vec<(GraspRow, &str)> = vec![
            (
                GraspRow {
                    strategy: None,
                    ..ok.clone()
                },
                "strategy",
            ),
            (
                GraspRow {
                    strategy: Some("Bad".into()),
                    ..ok.clone()
                },
                "strategy",
            ),
            (
                GraspRow {
                    q: None,
                    ..ok.clone()
                },
                "q",
            ),
            (
                GraspRow {
                    q: Some(vec![0.0; 5]),
                    ..ok.clone()
                },
                "q",
            ),
            (
                GraspRow {
                    q: Some(vec![f64::NAN; 6]),
                    ..ok.clone()
                },
                "q",
            ),
            (
                GraspRow {
                    manipulability: None,
                    ..ok.clone()
                },
                "manipulability",
            ),
            (
                GraspRow {
                    manipulability: Some(-1.0),
                    ..ok.clone()
                },
                "manipulability",
            ),
            (
                GraspRow {
                    pos_err: None,
                    ..ok.clone()
                },
                "pos_err",
            ),
            (
                GraspRow {
                    rot_err: Some(4.0),
                    ..ok.clone()
                },
                "rot_err",
            ),
            (
                GraspRow {
                    strategy: Some("recovery".into()),
                    ..not_conv.clone()
                },
                "strategy",
            ),
            (
                GraspRow {
                    q: Some(vec![0.0; 6]),
                    ..not_conv.clone()
                },
                "q",
            ),
            (
                GraspRow {
                    manipulability: Some(0.1),
                    ..not_conv.clone()
                },
                "manipulability",
            ),
            (
                GraspRow {
                    pos_err: None,
                    ..not_conv.clone()
                },
                "pos_err",
            ),
            (
                GraspRow {
                    pos_err: Some(0.0),
                    ..GraspRow::out_of_reach(&pose)
                },
                "pos_err",
            ),
            (
                GraspRow {
                    steps: 3,
                    ..GraspRow::out_of_reach(&pose)
                },
                "steps",
            ),
            (
                GraspRow {
                    recovered: true,
                    ..GraspRow::out_of_reach(&pose)
                },
                "recovered",
            ),
            (
                GraspRow {
                    rotation: Quat {
                        w: -pose.rotation.w,
                        ..pose.rotation
                    },
                    ..ok.clone()
                },
                "qw",
            ),
        ];
        for (row, column) in cases {
            let e = row.check(6).unwrap_err();
            assert_eq!(e.column, column, "{e}");
            assert_eq!((e.node_id, e.orient_id), (7, 100));
        }
    }

    #[test]
    fn targets_must_match_the_settings() {
        let s = example_sampling();
        let pose = s.pose(9, 5).unwrap();
        let ok = GraspRow::out_of_reach(&pose);
        ok.check_target(&s).unwrap();
        let cases: Vec<(GraspRow, &str)> = vec![
            (
                GraspRow {
                    position: [9.0, 9.0, 9.0],
                    ..ok.clone()
                },
                "x",
            ),
            (
                GraspRow {
                    tilt: ok.tilt + 1e-6,
                    ..ok.clone()
                },
                "tilt",
            ),
            (
                GraspRow {
                    alpha: None,
                    ..ok.clone()
                },
                "alpha",
            ),
            (
                GraspRow {
                    rotation: Quat::IDENTITY,
                    ..ok.clone()
                },
                "qx",
            ),
            (
                GraspRow {
                    orient_id: 5000,
                    ..ok.clone()
                },
                "orient_id",
            ),
            (
                GraspRow {
                    node_id: 10_000_000,
                    ..ok.clone()
                },
                "node_id",
            ),
        ];
        for (row, column) in cases {
            assert_eq!(row.check_target(&s).unwrap_err().column, column);
        }
    }

    #[test]
    fn node_summary_counts_tried_reachable_and_max_manipulability() {
        let s = example_sampling();
        let node = s.grid.node(2).unwrap();
        let mut sum = NodeSummary::new(node, 648);
        for id in 0..648u32 {
            let pose = s.pose_at(&node, id).unwrap();
            let row = match id % 3 {
                0 => GraspRow {
                    manipulability: Some(f64::from(id)),
                    ..reached(&pose, 6)
                },
                1 => GraspRow {
                    status: Status::JointLimit,
                    pos_err: Some(0.1),
                    rot_err: Some(0.1),
                    steps: 9,
                    ..GraspRow::out_of_reach(&pose)
                },
                _ => GraspRow::out_of_reach(&pose),
            };
            sum.add(&row);
        }
        let row = sum.row();
        assert_eq!(sum.rows(), 648);
        assert_eq!(row.orientations_tried, 432);
        assert_eq!(row.reachable_count, 216);
        assert!((row.reachability_index - 216.0 / 648.0).abs() < 1e-15);
        assert_eq!(row.max_manipulability, Some(645.0));
        assert!(!row.skipped_unreachable);
        assert_eq!(sum.reachable_bits().iter().filter(|b| **b).count(), 216);

        let mut skipped = NodeSummary::new(node, 648);
        for id in 0..648u32 {
            skipped.add(&GraspRow::out_of_reach(&s.pose_at(&node, id).unwrap()));
        }
        let row = skipped.row();
        assert!(row.skipped_unreachable);
        assert_eq!((row.orientations_tried, row.reachable_count), (0, 0));
        assert_eq!(row.max_manipulability, None);
        assert_eq!(row.reachability_index, 0.0);
    }
}
