//! The table as a whole: it opens, and its manifest agrees with the files' metadata, the
//! directory layout and the rows (spec §4, §8, §9, §10).

use std::path::Path;

use graspmap_table::layout::PartFile;
use graspmap_table::{Listing, Manifest, Shard, TableMeta, TableReader, merge_manifests};

use super::{Line, error_chain};
use crate::error::Error;
use crate::findings::{Issue, IssueKind};
use crate::scan::Scan;

/// A table directory that the reader opened.
pub(crate) struct Opened {
    /// The reader.
    pub reader: TableReader,
    /// The metadata every file carries.
    pub meta: TableMeta,
    /// The files found.
    pub listing: Listing,
    /// The manifest, when it reads and merges.
    pub manifest: Option<Manifest>,
}

/// Opens the table in `dir`; a manifest that cannot be read is a finding.
///
/// # Errors
///
/// [`Error::Open`] when the reader refuses the directory: the table is unreadable.
pub(crate) fn open(dir: &Path) -> Result<(Opened, Vec<Issue>), Error> {
    let reader = TableReader::open(dir).map_err(|source| Error::Open {
        dir: dir.to_path_buf(),
        source,
    })?;
    let meta = reader.meta().clone();
    let listing = reader.listing().clone();
    let mut issues = Vec::new();
    let manifest = match reader.manifest() {
        Ok(m) => Some(m),
        Err(e) => {
            issues.push(Issue::new(IssueKind::Manifest, error_chain(&e)));
            None
        }
    };
    let opened = Opened {
        reader,
        meta,
        listing,
        manifest,
    };
    Ok((opened, issues))
}

/// The manifest against the files' metadata and the directory layout (spec §8, §9, §4).
pub(crate) fn check(table: &Opened) -> Vec<Issue> {
    let (meta, listing) = (&table.meta, &table.listing);
    let mut issues = Vec::new();
    let expected_id = meta.expected_table_id();
    if expected_id != meta.table_id {
        issues.push(Issue::new(
            IssueKind::TableId,
            format!(
                "the files say table id {}, their inputs give {expected_id} (spec §9)",
                meta.table_id
            ),
        ));
    }
    let Some(m) = &table.manifest else {
        return issues;
    };
    let mut differs = m.identity().differences(&meta.identity());
    if m.shards.count != listing.shard_count {
        differs.push("shards.count");
    }
    for field in differs {
        issues.push(Issue::new(
            IssueKind::Manifest,
            format!("manifest field {field} disagrees with the Parquet files' metadata"),
        ));
    }
    for j in &m.joints {
        if let (Some(lo), Some(hi)) = (j.lower, j.upper)
            && !(lo.is_finite() && hi.is_finite() && lo <= hi)
        {
            issues.push(Issue::new(
                IssueKind::Manifest,
                format!("joint {} has limits [{lo}, {hi}]", j.name),
            ));
        }
    }
    // Every part 1..N listed once, with spec §4's node range.
    let node_count = meta.sampling.node_count() as u32;
    let listed: Vec<u32> = m.shards.parts.iter().map(|p| p.shard.index).collect();
    let all: Vec<u32> = (1..=listing.shard_count).collect();
    if listed != all {
        issues.push(Issue::new(
            IssueKind::ShardRange,
            format!(
                "the manifest lists parts {listed:?}; a complete table of {} parts lists {all:?}, each once",
                listing.shard_count
            ),
        ));
    }
    for p in &m.shards.parts {
        let range = Shard {
            index: p.shard.index,
            count: listing.shard_count,
        }
        .node_range(node_count);
        if p.shard.count != listing.shard_count || (p.node_start..p.node_end) != range {
            issues.push(Issue::new(
                IssueKind::ShardRange,
                format!(
                    "part {} covers nodes {}..{}, spec §4 gives {}..{} for {} nodes",
                    p.shard, p.node_start, p.node_end, range.start, range.end, node_count
                ),
            ));
        }
    }
    // A merged manifest must be the merge of the part manifests.
    if listing.shard_count > 1 && listing.merged_manifest.is_some() {
        let parts: Result<Vec<Manifest>, _> = listing
            .parts
            .values()
            .filter_map(|p| p.get(PartFile::Manifest))
            .map(Manifest::read)
            .collect();
        match parts.and_then(|p| merge_manifests(&p)) {
            Ok(merged) => {
                if merged.counts != m.counts || merged.shards.parts.len() != m.shards.parts.len() {
                    issues.push(Issue::new(
                        IssueKind::Manifest,
                        format!(
                            "manifest.json counts {:?} are not the sum of the part manifests' {:?}",
                            m.counts, merged.counts
                        ),
                    ));
                }
            }
            Err(e) => issues.push(Issue::new(IssueKind::Manifest, error_chain(&e))),
        }
    }
    let expected_rows = meta.sampling.pose_count();
    if m.counts.rows != expected_rows || m.counts.nodes != u64::from(node_count) {
        issues.push(Issue::new(
            IssueKind::Counts,
            format!(
                "the manifest counts {} rows and {} nodes, the sampling gives {expected_rows} rows and {node_count} nodes",
                m.counts.rows, m.counts.nodes
            ),
        ));
    }
    issues
}

/// The manifest's counts against what the files hold, for the table and for each part
/// (spec §8). Nothing when the rows could not all be read.
pub(crate) fn check_counts(table: &Opened, scan: &Scan) -> Vec<Issue> {
    let mut issues = Vec::new();
    let Some(m) = &table.manifest else {
        return issues;
    };
    if !scan.complete {
        return issues;
    }
    let rows: u64 = scan.parts.values().map(|p| p.rows).sum();
    let nodes: u64 = scan.parts.values().map(|p| p.nodes).sum();
    for (what, manifest, files) in [
        ("rows", m.counts.rows, rows),
        ("nodes", m.counts.nodes, nodes),
        ("reachable", m.counts.reachable, scan.reachable),
    ] {
        if manifest != files {
            issues.push(
                Issue::new(
                    IssueKind::Counts,
                    format!("the manifest counts {manifest} {what}, the files hold {files}"),
                )
                .in_file("manifest"),
            );
        }
    }
    for p in &m.shards.parts {
        let files = scan.parts.get(&p.shard.index).copied().unwrap_or_default();
        if (p.rows, p.nodes, p.reachable) != (files.rows, files.nodes, files.reachable) {
            issues.push(Issue::new(
                IssueKind::Counts,
                format!(
                    "part {}: the manifest counts {} rows, {} nodes, {} reachable; its files hold {}, {}, {}",
                    p.shard, p.rows, p.nodes, p.reachable, files.rows, files.nodes, files.reachable
                ),
            ));
        }
    }
    issues
}

/// The report's lines of this family.
pub(crate) fn lines() -> Vec<Line> {
    use IssueKind as K;
    vec![
        Line::ran(
            "open",
            &[],
            "layout complete, parts once each, format versions, schemas, metadata (graspmap-table reader)",
        ),
        Line::ran(
            "manifest",
            &[K::Manifest, K::TableId, K::Counts, K::ShardRange],
            "fields against the metadata, table id, counts, shard ranges",
        ),
    ]
}
