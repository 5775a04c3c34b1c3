//! The derived files against the `grasps` rows: every `nodes` row equals what its node's rows
//! give (spec §7.2), and the `beta_ranges` runs are the maximal runs of reachable β the rows give
//! (spec §7.3).

use graspmap_table::beta::node_beta_ranges;
use graspmap_table::{BetaRangeRow, NodeRow, Sampling};

use super::Line;
use crate::bits::bit;
use crate::findings::{Issue, IssueKind};
use crate::scan::Scan;

/// `nodes` against the tallies of the `grasps` rows (spec §7.2).
pub(crate) fn compare_nodes(sampling: &Sampling, scan: &Scan, rows: &[NodeRow]) -> Vec<Issue> {
    let mut issues = Vec::new();
    let n_orient = f64::from(scan.n_orient.max(1));
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9;
    let mut expected_id = 0u32;
    for row in rows {
        let node_issue = |message: String| Issue {
            node_id: Some(row.node_id),
            ..Issue::new(IssueKind::Nodes, message)
        };
        if row.node_id != expected_id {
            issues.push(node_issue(format!(
                "nodes rows must list every node once in id order; expected node {expected_id}"
            )));
            expected_id = row.node_id;
        }
        expected_id = expected_id.saturating_add(1);
        let (Some(t), Some(node)) = (
            scan.tallies.get(row.node_id as usize),
            sampling.grid.node(row.node_id),
        ) else {
            issues.push(node_issue("the node is not in the grid".into()));
            continue;
        };
        let geometry = close(row.position[0], node.position[0])
            && close(row.position[1], node.position[1])
            && close(row.position[2], node.position[2])
            && close(row.r, node.r)
            && close(row.pan, node.pan)
            && close(row.tilt, node.tilt);
        let index = f64::from(t.reachable) / n_orient;
        let mismatch = if !geometry {
            Some("position, r, pan or tilt differ from the grid's".to_owned())
        } else if row.reachable_count != t.reachable {
            Some(format!(
                "reachable_count is {}, the grasps rows have {}",
                row.reachable_count, t.reachable
            ))
        } else if row.orientations_tried != t.tried {
            Some(format!(
                "orientations_tried is {}, the grasps rows have {}",
                row.orientations_tried, t.tried
            ))
        } else if !close(row.reachability_index, index) {
            Some(format!(
                "reachability_index is {}, the grasps rows give {index}",
                row.reachability_index
            ))
        } else if row.max_manipulability != t.max_manipulability {
            Some(format!(
                "max_manipulability is {:?}, the grasps rows give {:?}",
                row.max_manipulability, t.max_manipulability
            ))
        } else if row.skipped_unreachable != (t.tried == 0) {
            Some(format!(
                "skipped_unreachable is {} with {} orientations tried",
                row.skipped_unreachable, t.tried
            ))
        } else {
            None
        };
        if let Some(m) = mismatch {
            issues.push(node_issue(m));
        }
    }
    if (rows.len() as u64) < u64::from(scan.node_count) && expected_id < scan.node_count {
        issues.push(Issue::new(
            IssueKind::Nodes,
            format!(
                "nodes has {} rows, the grid has {} nodes",
                rows.len(),
                scan.node_count
            ),
        ));
    }
    issues
}

/// `beta_ranges` against the runs the `grasps` rows give (spec §7.3).
pub(crate) fn compare_beta_ranges(
    sampling: &Sampling,
    scan: &Scan,
    rows: &[BetaRangeRow],
) -> Vec<Issue> {
    let mut issues = Vec::new();
    let n = scan.n_orient as usize;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9;
    let same = |a: &BetaRangeRow, b: &BetaRangeRow| {
        a.node_id == b.node_id
            && a.run_length == b.run_length
            && close(a.alpha, b.alpha)
            && close(a.beta_min, b.beta_min)
            && close(a.beta_max, b.beta_max)
            && (0..3).all(|i| close(a.position[i], b.position[i]))
    };
    let mut at = 0;
    for node in sampling.grid.nodes().take(scan.node_count as usize) {
        let bits: Vec<bool> = (0..n)
            .map(|o| bit(&scan.reach, node.id as usize * n + o))
            .collect();
        let expected = node_beta_ranges(&sampling.orientations, &node, &bits);
        let start = at;
        while at < rows.len() && rows[at].node_id == node.id {
            at += 1;
        }
        let found = &rows[start..at];
        let agree =
            found.len() == expected.len() && found.iter().zip(&expected).all(|(a, b)| same(a, b));
        if !agree {
            issues.push(Issue {
                node_id: Some(node.id),
                ..Issue::new(
                    IssueKind::BetaRanges,
                    format!(
                        "beta_ranges has {} runs for the node, its grasps rows give {}{}",
                        found.len(),
                        expected.len(),
                        if found.len() == expected.len() {
                            " with other bounds"
                        } else {
                            ""
                        }
                    ),
                )
            });
        }
    }
    if at < rows.len() {
        issues.push(Issue {
            node_id: Some(rows[at].node_id),
            ..Issue::new(
                IssueKind::BetaRanges,
                format!(
                    "{} beta_ranges rows are out of node order or beyond the grid",
                    rows.len() - at
                ),
            )
        });
    }
    issues
}

/// The report's lines of this family; the comparisons are skipped unless `rows_complete`.
pub(crate) fn lines(rows_complete: bool) -> Vec<Line> {
    let skip = (!rows_complete).then(|| "the grasps rows are incomplete or undecodable".to_owned());
    vec![
        Line::ran(
            "nodes",
            &[IssueKind::Nodes],
            "nodes.parquet against the grasps rows",
        )
        .skipped_for(skip.clone()),
        Line::ran(
            "beta_ranges",
            &[IssueKind::BetaRanges],
            "beta_ranges.parquet against the grasps rows",
        )
        .skipped_for(skip),
    ]
}
