//! From findings and figures to the report's checks, thresholds and verdict.

use crate::checks::Line;
use crate::coverage::Coverage;
use crate::findings::{Findings, IssueKind};
use crate::options::Options;
use crate::report::{Check, CheckStatus, FalseNegatives, Threshold, Thresholds, Verdict};

/// The kinds that make a table invalid (or unreadable); `stale` is its own verdict.
pub(crate) const INVALID_KINDS: [IssueKind; 22] = [
    IssueKind::Unreadable,
    IssueKind::Manifest,
    IssueKind::TableId,
    IssueKind::Counts,
    IssueKind::ShardRange,
    IssueKind::RowOrder,
    IssueKind::OrientationCount,
    IssueKind::Decode,
    IssueKind::NonFinite,
    IssueKind::ReachableStatus,
    IssueKind::ReachableWithoutQ,
    IssueKind::QWithoutReachable,
    IssueKind::RowRule,
    IssueKind::Target,
    IssueKind::JointLimit,
    IssueKind::FkMismatch,
    IssueKind::Collision,
    IssueKind::Manipulability,
    IssueKind::Nodes,
    IssueKind::BetaRanges,
    IssueKind::RobotMismatch,
    IssueKind::Bound,
];

/// Findings after which the per-node derivations cannot be trusted (rows missing, doubled or
/// undecodable), so `nodes` and `beta_ranges` are not compared.
pub(crate) const ROW_SHAPE_KINDS: [IssueKind; 6] = [
    IssueKind::Unreadable,
    IssueKind::RowOrder,
    IssueKind::OrientationCount,
    IssueKind::Decode,
    IssueKind::ReachableStatus,
    IssueKind::ShardRange,
];

/// The report's checks: each line fails when a finding of its kinds was recorded, else is
/// skipped when it could not run, else passes.
pub(crate) fn checks(lines: Vec<Line>, findings: &Findings) -> Vec<Check> {
    lines
        .into_iter()
        .map(|line| {
            let (status, detail) = match (findings.any(line.kinds), line.skipped) {
                (true, _) => (CheckStatus::Fail, line.detail),
                (false, Some(reason)) => (CheckStatus::Skipped, reason),
                (false, None) => (CheckStatus::Pass, line.detail),
            };
            Check {
                name: line.name,
                status,
                detail,
                kinds: line.kinds.to_vec(),
            }
        })
        .collect()
}

/// The thresholds of the options against the table's figures.
pub(crate) fn thresholds(
    options: &Options,
    coverage: &Coverage,
    false_negatives: &FalseNegatives,
) -> Thresholds {
    Thresholds {
        min_coverage: options.min_coverage.map(|limit| Threshold {
            limit,
            value: Some(coverage.pose_share),
            pass: coverage.pose_share >= limit,
        }),
        max_false_negative: options.max_false_negative.map(|limit| {
            let value = false_negatives.estimate.map(|e| e.share);
            Threshold {
                limit,
                value,
                pass: value.is_some_and(|v| v <= limit),
            }
        }),
        min_recall: options.min_recall.map(|limit| {
            let value = false_negatives.recall.as_ref().map(|r| r.recall);
            Threshold {
                limit,
                value,
                pass: value.is_some_and(|v| v >= limit),
            }
        }),
    }
}

/// The verdict, worst first: unreadable, invalid, stale, below a threshold, pass.
pub(crate) fn verdict(findings: &Findings, stale: bool, thresholds: &Thresholds) -> Verdict {
    let missed = |t: &Option<Threshold>| t.as_ref().is_some_and(|t| !t.pass);
    if findings.any(&[IssueKind::Unreadable]) {
        Verdict::Unreadable
    } else if findings.any(&INVALID_KINDS) {
        Verdict::Invalid
    } else if stale {
        Verdict::Stale
    } else if missed(&thresholds.min_coverage)
        || missed(&thresholds.max_false_negative)
        || missed(&thresholds.min_recall)
    {
        Verdict::BelowThreshold
    } else {
        Verdict::Pass
    }
}
