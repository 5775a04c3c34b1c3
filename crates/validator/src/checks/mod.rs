//! The integrity checks, one module per family.
//!
//! | module | checks (report names) | issue kinds |
//! | --- | --- | --- |
//! | [`manifest`] | `open`, `manifest` | `manifest`, `table_id`, `counts`, `shard_range` |
//! | [`rows`] | `rows`, `finite`, `reachable`, `targets`, `joint_limits` | `unreadable`, `row_order`, `orientation_count`, `decode`, `non_finite`, `reachable_status`, `reachable_without_q`, `q_without_reachable`, `row_rule`, `target`, `joint_limit` |
//! | [`robot`] | `robot` | `stale`, `robot_mismatch` |
//! | [`fk`] | `fk`, `collision`, `manipulability` | `fk_mismatch`, `collision`, `manipulability` |
//! | [`derived`] | `nodes`, `beta_ranges` | `nodes`, `beta_ranges` |
//! | [`crate::fnr`] | `bounds` | `bound` (from the false-negative estimate's bound samples) |
//!
//! Each family returns its findings as [`Issue`](crate::Issue)s (row checks one per row, from
//! the pass over the rows in [`crate::scan`]) and describes its lines of the report as
//! [`Line`]s; [`crate::verdict`] turns lines and findings into the report's checks. A new check
//! is a new module here with its check functions and its `lines`, called from
//! [`validate`](crate::validate).

pub(crate) mod derived;
pub(crate) mod fk;
pub(crate) mod manifest;
pub(crate) mod robot;
pub(crate) mod rows;

use crate::findings::IssueKind;

/// One check of the report before its result is known: it fails when any finding of its kinds
/// was recorded, and is skipped (with the reason) otherwise when `skipped` is set.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Line {
    /// The check's name in the report.
    pub name: &'static str,
    /// The issue kinds it reports.
    pub kinds: &'static [IssueKind],
    /// What it covered.
    pub detail: String,
    /// Why it could not run.
    pub skipped: Option<String>,
}

impl Line {
    /// A check that ran.
    pub fn ran(name: &'static str, kinds: &'static [IssueKind], detail: impl Into<String>) -> Line {
        Line {
            name,
            kinds,
            detail: detail.into(),
            skipped: None,
        }
    }

    /// The same check, skipped for `reason` when there is one.
    pub fn skipped_for(mut self, reason: Option<String>) -> Line {
        self.skipped = reason;
        self
    }
}

/// An error and its sources, joined by `": "`.
pub(crate) fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        s.push_str(": ");
        s.push_str(&cause.to_string());
        source = cause.source();
    }
    s
}
