//! What the integrity checks find: one [`IssueKind`] per broken rule, counted, with examples.

use std::collections::BTreeMap;

use serde::Serialize;

/// A kind of integrity finding. Each names one rule of `docs/table-format.md` (or of the robot)
/// that the table breaks; `docs/validation.md` lists what each means. The JSON form is the
/// snake_case name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum IssueKind {
    /// A record batch cannot be read from a file that opened (corrupt pages). Verdict
    /// `unreadable`.
    Unreadable,
    /// The manifest cannot be read or merged, or one of its fields disagrees with the files'
    /// metadata (table id, digests, sampling, solver, joints, version).
    Manifest,
    /// The table id is not the one its inputs give (spec §9).
    TableId,
    /// Manifest row, node or reachable counts differ from the files.
    Counts,
    /// A part's node range or listing in the manifest is not spec §4's, or a row lies outside its
    /// part's node range.
    ShardRange,
    /// `grasps` rows are not in strictly increasing `(node_id, orient_id)` order.
    RowOrder,
    /// A node has not exactly one row per orientation of the scheme (missing or extra rows).
    OrientationCount,
    /// A row's `status` is not one of spec §7.4, or a value cannot be decoded.
    Decode,
    /// A float value is NaN or infinite.
    NonFinite,
    /// `reachable` disagrees with `status = reached`.
    ReachableStatus,
    /// A reachable row has no `q`.
    ReachableWithoutQ,
    /// A row that is not reachable has a `q`.
    QWithoutReachable,
    /// Another null or value rule of spec §7.1 (strategy, manipulability, errors, steps, …).
    RowRule,
    /// A row's target columns differ from what the sampling settings give (spec §7.1).
    Target,
    /// A stored `q` lies outside the joint limits.
    JointLimit,
    /// Forward kinematics of the stored `q` misses the row's target by more than the tolerance.
    FkMismatch,
    /// The stored `q` puts the arm into the floor or into itself.
    Collision,
    /// The stored manipulability is not the one at the stored `q`.
    Manipulability,
    /// A `nodes` row disagrees with the node's `grasps` rows (spec §7.2).
    Nodes,
    /// The `beta_ranges` rows disagree with the `grasps` rows (spec §7.3).
    BetaRanges,
    /// The robot's joints or limits differ from the table's although the digests match.
    RobotMismatch,
    /// A row that a bound rejected without solving (`out_of_reach`, or `floor_collision` /
    /// `self_collision` with `steps = 0`, spec §7.4) is reachable: the generator's bound is
    /// wrong. Found by the false-negative estimate's separate samples.
    Bound,
    /// The URDF or `robot.toml` digest differs from the robot directory's: the table was built
    /// for other inputs. Verdict `stale`.
    Stale,
}

impl IssueKind {
    /// The snake_case name used in reports and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            IssueKind::Unreadable => "unreadable",
            IssueKind::Manifest => "manifest",
            IssueKind::TableId => "table_id",
            IssueKind::Counts => "counts",
            IssueKind::ShardRange => "shard_range",
            IssueKind::RowOrder => "row_order",
            IssueKind::OrientationCount => "orientation_count",
            IssueKind::Decode => "decode",
            IssueKind::NonFinite => "non_finite",
            IssueKind::ReachableStatus => "reachable_status",
            IssueKind::ReachableWithoutQ => "reachable_without_q",
            IssueKind::QWithoutReachable => "q_without_reachable",
            IssueKind::RowRule => "row_rule",
            IssueKind::Target => "target",
            IssueKind::JointLimit => "joint_limit",
            IssueKind::FkMismatch => "fk_mismatch",
            IssueKind::Collision => "collision",
            IssueKind::Manipulability => "manipulability",
            IssueKind::Nodes => "nodes",
            IssueKind::BetaRanges => "beta_ranges",
            IssueKind::RobotMismatch => "robot_mismatch",
            IssueKind::Bound => "bound",
            IssueKind::Stale => "stale",
        }
    }
}

impl std::fmt::Display for IssueKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One finding: what, where, and in words.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Issue {
    /// The rule broken.
    pub kind: IssueKind,
    /// The file at fault, when one is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The node, for row findings.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub node_id: Option<u32>,
    /// The orientation, for `grasps` row findings.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub orient_id: Option<u32>,
    /// What is wrong, with the values.
    pub message: String,
}

impl Issue {
    /// A finding that concerns no particular row.
    pub fn new(kind: IssueKind, message: impl Into<String>) -> Issue {
        Issue {
            kind,
            file: None,
            node_id: None,
            orient_id: None,
            message: message.into(),
        }
    }

    /// A finding about row `(node_id, orient_id)` of `grasps`.
    pub fn row(kind: IssueKind, node_id: u32, orient_id: u32, message: impl Into<String>) -> Issue {
        Issue {
            node_id: Some(node_id),
            orient_id: Some(orient_id),
            ..Issue::new(kind, message)
        }
    }

    /// The same finding, naming `file`.
    pub fn in_file(mut self, file: impl Into<String>) -> Issue {
        self.file = Some(file.into());
        self
    }
}

impl std::fmt::Display for Issue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{file}: ")?;
        }
        match (self.node_id, self.orient_id) {
            (Some(n), Some(o)) => write!(f, "node {n}, orientation {o}: ")?,
            (Some(n), None) => write!(f, "node {n}: ")?,
            _ => {}
        }
        f.write_str(&self.message)
    }
}

/// All findings of one kind: the count and the first few.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IssueSummary {
    /// The rule broken.
    pub kind: IssueKind,
    /// How many times.
    pub count: u64,
    /// The first findings, in table order.
    pub examples: Vec<Issue>,
}

/// Collects findings, keeping counts and the first `examples` of each kind.
#[derive(Clone, Debug)]
pub struct Findings {
    examples: usize,
    by_kind: BTreeMap<IssueKind, IssueSummary>,
}

impl Findings {
    /// An empty collection keeping `examples` examples per kind.
    pub fn new(examples: usize) -> Findings {
        Findings {
            examples,
            by_kind: BTreeMap::new(),
        }
    }

    /// Records one finding.
    pub fn push(&mut self, issue: Issue) {
        let keep = self.examples;
        let entry = self
            .by_kind
            .entry(issue.kind)
            .or_insert_with(|| IssueSummary {
                kind: issue.kind,
                count: 0,
                examples: Vec::new(),
            });
        entry.count += 1;
        if entry.examples.len() < keep {
            entry.examples.push(issue);
        }
    }

    /// Records every finding of `issues`, in order.
    pub fn extend(&mut self, issues: impl IntoIterator<Item = Issue>) {
        for issue in issues {
            self.push(issue);
        }
    }

    /// Findings of `kind` so far.
    pub fn count(&self, kind: IssueKind) -> u64 {
        self.by_kind.get(&kind).map_or(0, |s| s.count)
    }

    /// Whether any finding of these kinds was recorded.
    pub fn any(&self, kinds: &[IssueKind]) -> bool {
        kinds.iter().any(|k| self.count(*k) > 0)
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.by_kind.is_empty()
    }

    /// The summaries, ordered by kind.
    pub fn into_summaries(self) -> Vec<IssueSummary> {
        self.by_kind.into_values().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_every_finding_and_keeps_the_first_examples() {
        let mut f = Findings::new(2);
        for o in 0..5 {
            f.push(Issue::row(IssueKind::JointLimit, 3, o, "q[0] = 7"));
        }
        f.push(Issue::new(IssueKind::Counts, "rows 10 != 11").in_file("manifest.json"));
        assert_eq!(f.count(IssueKind::JointLimit), 5);
        assert!(f.any(&[IssueKind::Counts, IssueKind::Stale]));
        assert!(!f.any(&[IssueKind::Stale]));
        let s = f.into_summaries();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].kind, IssueKind::Counts);
        assert_eq!(s[1].examples.len(), 2);
        assert_eq!(s[1].examples[1].orient_id, Some(1));
        assert_eq!(s[0].examples[0].to_string(), "manifest.json: rows 10 != 11");
    }

    #[test]
    fn names_are_the_json_names() {
        for kind in [
            IssueKind::QWithoutReachable,
            IssueKind::FkMismatch,
            IssueKind::Stale,
        ] {
            let json = serde_json::to_value(kind).unwrap();
            assert_eq!(json, serde_json::Value::from(kind.as_str()));
        }
    }
}
