//! The one pass over the rows: `grasps` streamed batch by batch in table order, each row
//! decoded and checked ([`checks::rows`](crate::checks::rows), and
//! [`checks::fk`](crate::checks::fk) inline when every reachable row is checked), then counted
//! into the per-node tallies, the reach bits and the samples; then `nodes` and `beta_ranges`.
//!
//! The row checks are pure functions of a row and run in parallel within a batch; the
//! bookkeeping (order, tallies, samples) is serial, so nothing depends on the thread count.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use graspmap_table::read::{decode_beta_ranges, decode_nodes};
use graspmap_table::{
    BetaRangeRow, FileKind, GraspRow, Listing, NodeRow, Shard, TableMeta, TableReader,
};
use rayon::prelude::*;

use crate::bits::{bit, set_bit};
use crate::checks::error_chain;
use crate::checks::fk::{FkStats, check_fk};
use crate::checks::rows::{Decoded, RowContext, check_row, decode_lenient};
use crate::coverage::NodeTally;
use crate::findings::{Findings, Issue, IssueKind};
use crate::fnr::Samples;
use crate::options::Options;
use crate::progress::Progress;
use crate::rng::{Reservoir, SplitMix64};

/// The stream of the FK sample's seeded choices (the false-negative samples have their own).
const STREAM_FK: u64 = 1;

/// Counts of one part, from its files.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct PartCounts {
    /// `grasps` rows.
    pub rows: u64,
    /// Reachable rows.
    pub reachable: u64,
    /// `nodes` rows.
    pub nodes: u64,
}

/// What the row pass accumulates.
pub(crate) struct Scan {
    /// Orientations per node.
    pub n_orient: u32,
    /// Nodes of the grid.
    pub node_count: u32,
    shard_count: u32,
    /// Part K of each Parquet file.
    part_of: BTreeMap<PathBuf, u32>,
    /// One tally per node.
    pub tallies: Vec<NodeTally>,
    /// One bit per pose: a row was read.
    pub seen: Vec<u64>,
    /// One bit per pose: the row is reachable.
    pub reach: Vec<u64>,
    last: Option<(u32, u32)>,
    /// Whether every batch of every file was read.
    pub complete: bool,
    /// Reachable rows.
    pub reachable: u64,
    /// Rows per status.
    pub by_status: BTreeMap<&'static str, u64>,
    /// Counts per part.
    pub parts: BTreeMap<u32, PartCounts>,
    /// The FK check's statistics.
    pub fk: FkStats,
    /// The FK sample (`--sample`), when one is drawn.
    pub fk_sample: Option<Reservoir<GraspRow>>,
    /// The false-negative samples, when the estimate runs.
    pub samples: Option<Samples>,
}

impl Scan {
    /// An empty scan of the table; `fn_runs`: the false-negative samples are drawn.
    pub(crate) fn new(
        meta: &TableMeta,
        listing: &Listing,
        options: &Options,
        fn_runs: bool,
    ) -> Scan {
        let s = &meta.sampling;
        let node_count = s.node_count() as u32;
        let n_orient = s.orientation_count() as u32;
        let poses = s.pose_count() as usize;
        let mut part_of = BTreeMap::new();
        for (&k, part) in &listing.parts {
            for kind in FileKind::ALL {
                if let Some(p) = part.parquet(kind) {
                    part_of.insert(p.to_path_buf(), k);
                }
            }
        }
        Scan {
            n_orient,
            node_count,
            shard_count: listing.shard_count,
            part_of,
            tallies: vec![NodeTally::default(); node_count as usize],
            seen: vec![0; poses.div_ceil(64)],
            reach: vec![0; poses.div_ceil(64)],
            last: None,
            complete: true,
            reachable: 0,
            by_status: BTreeMap::new(),
            parts: BTreeMap::new(),
            fk: FkStats::default(),
            fk_sample: options
                .fk_sample
                .map(|n| Reservoir::new(n, SplitMix64::stream(options.seed, STREAM_FK).next_u64())),
            samples: fn_runs.then(|| Samples::new(options)),
        }
    }

    fn file_name(path: Option<&Path>) -> String {
        path.and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    /// The pass over `grasps`.
    pub(crate) fn grasps(
        &mut self,
        reader: &TableReader,
        ctx: &RowContext<'_>,
        options: &Options,
        progress: &dyn Progress,
        findings: &mut Findings,
    ) {
        let mut batches = reader.batches(FileKind::Grasps);
        let fk_inline = ctx.model.is_some() && options.fk_sample.is_none();
        while let Some(batch) = batches.next() {
            let path = batches.current_path().map(Path::to_path_buf);
            let file = Self::file_name(path.as_deref());
            let batch = match batch {
                Ok(b) => b,
                Err(e) => {
                    findings.push(Issue::new(IssueKind::Unreadable, error_chain(&e)).in_file(file));
                    self.complete = false;
                    break;
                }
            };
            let part = path
                .as_ref()
                .and_then(|p| self.part_of.get(p))
                .copied()
                .unwrap_or(1);
            let (rows, issues) = decode_lenient(&batch, ctx.n_joints, &file);
            for issue in issues {
                findings.push(issue);
            }
            let issues: Vec<Option<Issue>> = rows
                .par_iter()
                .map(|d| match d {
                    Decoded::Row(row) => check_row(ctx, row),
                    Decoded::Failed { .. } => None,
                })
                .collect();
            // Rows whose q the robot checks look at: reachable, and every check so far passed.
            let fk_ok: Vec<bool> = rows
                .iter()
                .zip(&issues)
                .map(|(d, i)| matches!(d, Decoded::Row(r) if r.reachable()) && i.is_none())
                .collect();
            let fk_results: Vec<Option<(Option<Issue>, f64, f64)>> = match (fk_inline, ctx.model) {
                (true, Some(model)) => rows
                    .par_iter()
                    .zip(&fk_ok)
                    .map_init(
                        || model.new_data(),
                        |data, (d, &ok)| match d {
                            Decoded::Row(row) if ok => Some(check_fk(model, data, row, ctx.tol)),
                            _ => None,
                        },
                    )
                    .collect(),
                _ => Vec::new(),
            };
            for (i, (decoded, issue)) in rows.into_iter().zip(issues).enumerate() {
                let (node_id, orient_id) = match &decoded {
                    Decoded::Row(r) => (r.node_id, r.orient_id),
                    Decoded::Failed { node_id, orient_id } => (*node_id, *orient_id),
                };
                self.track(node_id, orient_id, part, &file, findings);
                let clean = issue.is_none();
                if let Some(issue) = issue {
                    findings.push(issue.in_file(file.clone()));
                }
                if let Some(Some((issue, dp, dr))) = fk_results.get(i) {
                    self.fk.record(*dp, *dr);
                    if let Some(issue) = issue {
                        findings.push(issue.clone().in_file(file.clone()));
                    }
                }
                if let Decoded::Row(row) = decoded {
                    self.tally(row, part, clean);
                }
            }
            progress.advance(batch.num_rows() as u64);
        }
    }

    /// Order, ranges and duplicates of one row's ids.
    fn track(
        &mut self,
        node_id: u32,
        orient_id: u32,
        part: u32,
        file: &str,
        findings: &mut Findings,
    ) {
        let range = Shard {
            index: part,
            count: self.shard_count,
        }
        .node_range(self.node_count);
        if !range.contains(&node_id) {
            findings.push(
                Issue::row(
                    IssueKind::ShardRange,
                    node_id,
                    orient_id,
                    format!(
                        "the row lies outside part {part}'s node range {}..{}",
                        range.start, range.end
                    ),
                )
                .in_file(file),
            );
        }
        if let Some(last) = self.last
            && (node_id, orient_id) <= last
        {
            let what = if (node_id, orient_id) == last {
                "repeats"
            } else {
                "comes after"
            };
            findings.push(
                Issue::row(
                    IssueKind::RowOrder,
                    node_id,
                    orient_id,
                    format!(
                        "the row {what} row (node {}, orientation {}); rows must be in strictly increasing (node_id, orient_id) order",
                        last.0, last.1
                    ),
                )
                .in_file(file),
            );
        }
        self.last = Some(
            self.last
                .map_or((node_id, orient_id), |l| l.max((node_id, orient_id))),
        );
        if node_id < self.node_count && orient_id < self.n_orient {
            let idx = node_id as usize * self.n_orient as usize + orient_id as usize;
            if bit(&self.seen, idx) {
                // Reported above as out of order (a repeat is never after its first).
            } else {
                set_bit(&mut self.seen, idx);
            }
        }
        self.parts.entry(part).or_default().rows += 1;
    }

    /// Counts a decoded row into its node's tally and the samples. `clean`: the row passed the
    /// checks that need no robot.
    fn tally(&mut self, row: GraspRow, part: u32, clean: bool) {
        *self.by_status.entry(row.status.as_str()).or_default() += 1;
        if !(row.node_id < self.node_count && row.orient_id < self.n_orient) {
            return;
        }
        let tally = &mut self.tallies[row.node_id as usize];
        tally.rows += 1;
        tally.tried += u32::from(row.status.solver_ran());
        if row.reachable() {
            self.parts.entry(part).or_default().reachable += 1;
            self.reachable += 1;
            tally.reachable += 1;
            if let Some(m) = row.manipulability {
                tally.max_manipulability = Some(tally.max_manipulability.map_or(m, |x| x.max(m)));
            }
            let idx = row.node_id as usize * self.n_orient as usize + row.orient_id as usize;
            set_bit(&mut self.reach, idx);
        }
        if !clean {
            return;
        }
        if row.reachable() {
            self.fk.candidates += 1;
            if let Some(sample) = &mut self.fk_sample {
                sample.offer(row);
            }
            return;
        }
        if let Some(samples) = &mut self.samples {
            samples.offer(&row);
        }
    }

    /// Reads `nodes` (all parts), counting rows per part.
    pub(crate) fn nodes_file(
        &mut self,
        reader: &TableReader,
        findings: &mut Findings,
    ) -> Vec<NodeRow> {
        let mut out = Vec::new();
        let mut batches = reader.batches(FileKind::Nodes);
        while let Some(batch) = batches.next() {
            let path = batches.current_path().map(Path::to_path_buf);
            let file = Self::file_name(path.as_deref());
            let part = path
                .as_ref()
                .and_then(|p| self.part_of.get(p))
                .copied()
                .unwrap_or(1);
            match batch.map(|b| decode_nodes(&b)) {
                Ok(Ok(rows)) => {
                    self.parts.entry(part).or_default().nodes += rows.len() as u64;
                    out.extend(rows);
                }
                Ok(Err(e)) => {
                    findings.push(Issue::new(IssueKind::Decode, e.to_string()).in_file(file));
                    self.complete = false;
                }
                Err(e) => {
                    findings.push(Issue::new(IssueKind::Unreadable, error_chain(&e)).in_file(file));
                    self.complete = false;
                    break;
                }
            }
        }
        out
    }

    /// Reads `beta_ranges` (all parts).
    pub(crate) fn beta_file(
        &mut self,
        reader: &TableReader,
        findings: &mut Findings,
    ) -> Vec<BetaRangeRow> {
        let mut out = Vec::new();
        let mut batches = reader.batches(FileKind::BetaRanges);
        while let Some(batch) = batches.next() {
            let file = Self::file_name(batches.current_path());
            match batch.map(|b| decode_beta_ranges(&b)) {
                Ok(Ok(rows)) => out.extend(rows),
                Ok(Err(e)) => {
                    findings.push(Issue::new(IssueKind::Decode, e.to_string()).in_file(file));
                    self.complete = false;
                }
                Err(e) => {
                    findings.push(Issue::new(IssueKind::Unreadable, error_chain(&e)).in_file(file));
                    self.complete = false;
                    break;
                }
            }
        }
        out
    }
}
