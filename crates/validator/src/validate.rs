//! The validation run: open, check the manifest and the robot, stream the rows once, compare the
//! derived files, estimate false negatives, and pass a verdict.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use arrow_array::{Array, RecordBatch, UInt32Array};
use graspmap_kinematics::{
    Contact, Data, Model, Pose, check_floor, check_self, forward_kinematics, manipulability,
};
use graspmap_robot::Robot;
use graspmap_table::beta::node_beta_ranges;
use graspmap_table::layout::PartFile;
use graspmap_table::read::{decode_beta_ranges, decode_grasps, decode_nodes};
use graspmap_table::{
    BetaRangeRow, FileKind, GraspRow, Listing, Manifest, NodeRow, Sampling, Shard, Status,
    TableMeta, TableReader, merge_manifests, sha256_hex,
};
use rayon::prelude::*;

use crate::coverage::{self, BetaRuns, NodeTally};
use crate::error::Error;
use crate::findings::{Findings, Issue, IssueKind};
use crate::fnr::{self, Candidate, NodeSeeds};
use crate::options::Options;
use crate::progress::Progress;
use crate::report::{
    Check, CheckStatus, Digest, FalseNegatives, FkSummary, Report, RobotInfo, TableInfo, Threshold,
    Thresholds, Tolerance, Verdict,
};
use crate::rng::Reservoir;

/// Slack on the joint limits (rad or m): a solver clamps into the limits exactly, so only
/// rounding is forgiven.
pub const LIMIT_SLACK: f64 = 1e-12;

/// Relative slack on the tolerances of the forward-kinematics check: FK recomputed by another
/// program may differ from the solver's last iterate by rounding.
pub const TOLERANCE_SLACK: f64 = 1e-9;

/// Relative tolerance of the stored manipulability against the one recomputed at `q`
/// (plus 1e-12 absolute).
pub const MANIPULABILITY_RTOL: f64 = 1e-6;

/// Streams of the seeded random choices, so that each sample is independent of the others.
const STREAM_FK: u64 = 1;
const STREAM_FN: u64 = 2;
const STREAM_OOR: u64 = 3;

/// Validates the table in `dir`: integrity, robot, forward kinematics, coverage, false
/// negatives and thresholds. See the crate documentation and `docs/validation.md`.
///
/// `progress` hears about the row pass and the false-negative IK.
///
/// # Errors
///
/// [`Error::Open`] when the directory cannot be opened as a table (the table is unreadable),
/// [`Error::Robot`] when the robot directory cannot be loaded, [`Error::Options`] for a setting
/// out of range. A table that breaks rules is not an error: the report's verdict says so.
pub fn validate(dir: &Path, options: &Options, progress: &dyn Progress) -> Result<Report, Error> {
    let started = Instant::now();
    options.check()?;
    let reader = TableReader::open(dir).map_err(|source| Error::Open {
        dir: dir.to_path_buf(),
        source,
    })?;
    let meta = reader.meta().clone();
    let listing = reader.listing().clone();
    let sampling = meta.sampling.clone();
    let mut findings = Findings::new(options.examples);

    let manifest = match reader.manifest() {
        Ok(m) => Some(m),
        Err(e) => {
            findings.push(Issue::new(IssueKind::Manifest, error_chain(&e)));
            None
        }
    };
    check_manifest(&meta, manifest.as_ref(), &listing, &mut findings);

    // The robot: the option, else the manifest's `robot_dir`.
    let robot_dir = match &options.robot {
        Some(d) => Some((d.clone(), "argument")),
        None => manifest_robot_dir(&listing).map(|d| (d, "manifest")),
    };
    let robot = match &robot_dir {
        Some((d, _)) => Some(Robot::from_dir(d).map_err(|source| Error::Robot {
            dir: d.clone(),
            source,
        })?),
        None => None,
    };
    for (setting, value) in [
        ("max_false_negative", options.max_false_negative),
        ("min_recall", options.min_recall),
    ] {
        if value.is_some() && robot.is_none() {
            return Err(Error::Options {
                setting,
                reason: "the false-negative estimate needs a robot directory (--robot)".into(),
            });
        }
    }
    let robot_info = robot.as_ref().zip(robot_dir.as_ref()).map(|(r, (d, src))| {
        let urdf = sha256_hex(r.urdf_text.as_bytes());
        let toml = sha256_hex(r.toml_text.as_bytes());
        RobotInfo {
            dir: d.display().to_string(),
            source: src,
            name: r.config.name.clone(),
            urdf_sha256: Digest {
                matches: urdf == meta.urdf_sha256,
                table: meta.urdf_sha256.clone(),
                robot: urdf,
            },
            robot_toml_sha256: Digest {
                matches: toml == meta.robot_toml_sha256,
                table: meta.robot_toml_sha256.clone(),
                robot: toml,
            },
            stale: false,
        }
        .finish()
    });
    let stale = robot_info.as_ref().is_some_and(|r| r.stale);
    if let Some(info) = &robot_info {
        for (what, d) in [
            ("URDF", &info.urdf_sha256),
            ("robot.toml", &info.robot_toml_sha256),
        ] {
            if !d.matches {
                findings.push(Issue::new(
                    IssueKind::Stale,
                    format!(
                        "the table was built from a {what} with sha256 {}, the robot directory's has {}: rebuild the table",
                        d.table, d.robot
                    ),
                ));
            }
        }
    }
    // The model used for the robot checks: only when the table is not stale and fits it.
    let model = match &robot {
        Some(r) if !stale && check_robot(&meta, manifest.as_ref(), r, &mut findings) => {
            Some(&r.arm)
        }
        _ => None,
    };

    let tolerance = tolerance(options, &meta.solver);
    let limits = joint_limits(manifest.as_ref(), robot.as_ref().filter(|_| !stale));
    let fn_runs = model.is_some() && options.fn_sample > 0;
    let ctx = RowContext {
        sampling: &sampling,
        n_joints: meta.n_joints(),
        limits: limits.as_deref(),
        model,
        tol: &tolerance,
    };

    // The one pass over the rows.
    let mut scan = Scan::new(&meta, &listing, options, fn_runs);
    progress.start("rows", sampling.pose_count());
    scan.grasps(&reader, &ctx, options, progress, &mut findings);
    progress.finish();
    scan.orientation_counts(&mut findings);
    let rows_complete = scan.complete && !findings.any(&ROW_SHAPE_KINDS);

    // FK on a sample, when asked for one.
    if let (Some(sample), Some(model)) = (scan.fk_sample.take(), model) {
        let mut items = sample.into_items();
        items.sort_by_key(|i| (i.row.node_id, i.row.orient_id));
        let results: Vec<_> = items
            .par_iter()
            .map_init(
                || model.new_data(),
                |data, item| check_fk(model, data, &item.row, &tolerance),
            )
            .collect();
        for (issue, dp, dr) in results {
            scan.fk.record(dp, dr);
            if let Some(issue) = issue {
                findings.push(issue);
            }
        }
    }

    // The derived files.
    let node_rows = scan.nodes_file(&reader, &mut findings);
    let beta_rows = scan.beta_file(&reader, &mut findings);
    if rows_complete {
        compare_nodes(&sampling, &scan, &node_rows, &mut findings);
        compare_beta_ranges(&sampling, &scan, &beta_rows, &mut findings);
    }
    if let Some(m) = &manifest {
        check_counts(m, &scan, &mut findings);
    }

    // Coverage.
    let slice_height = options.slice_height.unwrap_or(sampling.grid.r_step);
    let beta = beta_runs(&beta_rows);
    let coverage = coverage::compute(
        &sampling,
        &scan.tallies,
        scan.by_status
            .iter()
            .map(|(s, n)| ((*s).to_owned(), *n))
            .collect(),
        &beta,
        slice_height,
        options.worst_nodes,
    );

    // False negatives.
    let integrity_ok = !findings.any(&INVALID_KINDS);
    let false_negatives = if !fn_runs {
        FalseNegatives::skipped(
            if options.fn_sample == 0 {
                "turned off (fn_sample = 0)"
            } else if robot.is_none() {
                "no robot directory (--robot)"
            } else if stale {
                "the table is stale"
            } else {
                "the robot does not fit the table"
            },
            options,
        )
    } else if !integrity_ok {
        FalseNegatives::skipped("the table failed integrity checks", options)
    } else {
        let model = model.expect("fn_runs implies a model");
        let candidates = scan.fn_candidates.take().expect("kept when fn_runs");
        let oor = scan.oor_candidates.take();
        let seeds = scan.seeds.take().expect("kept when fn_runs");
        let mut estimate = fnr::estimate(
            model,
            &sampling,
            &seeds,
            candidates,
            oor,
            scan.reachable,
            &tolerance,
            options,
            progress,
        );
        for status in fnr::STATUSES {
            estimate
                .by_status
                .entry(status.as_str().to_owned())
                .or_default()
                .population = scan.by_status.get(status.as_str()).copied().unwrap_or(0);
        }
        estimate
    };

    // Checks, thresholds, verdict.
    let checks = checks(
        &findings,
        &scan,
        &robot_info,
        model.is_some(),
        rows_complete,
    );
    let fk = FkSummary {
        ran: model.is_some(),
        candidates: scan.fk.candidates,
        checked: scan.fk.checked,
        sampled: options.fk_sample.is_some(),
        max_pos_err: scan.fk.max_pos,
        max_rot_err: scan.fk.max_rot,
        skipped: fk_skip_reason(&robot_info, model.is_some()),
    };
    let thresholds = Thresholds {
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
    };
    let verdict = if findings.any(&[IssueKind::Unreadable]) {
        Verdict::Unreadable
    } else if !integrity_ok {
        Verdict::Invalid
    } else if stale {
        Verdict::Stale
    } else if thresholds.min_coverage.as_ref().is_some_and(|t| !t.pass)
        || thresholds
            .max_false_negative
            .as_ref()
            .is_some_and(|t| !t.pass)
        || thresholds.min_recall.as_ref().is_some_and(|t| !t.pass)
    {
        Verdict::BelowThreshold
    } else {
        Verdict::Pass
    };

    Ok(Report {
        validator: concat!("graspmap-validator ", env!("CARGO_PKG_VERSION")).to_owned(),
        table: TableInfo {
            dir: dir.display().to_string(),
            table_id: meta.table_id.clone(),
            robot: meta.robot.clone(),
            format_version: meta.format_version.to_string(),
            generator_version: meta.generator_version.clone(),
            shard_count: listing.shard_count,
            nodes: sampling.node_count(),
            orientations: sampling.orientation_count(),
            scheme: sampling.orientations.name().to_owned(),
            expected_rows: sampling.pose_count(),
            joints: meta.joint_names.clone(),
        },
        robot: robot_info,
        tolerance,
        seed: options.seed,
        checks,
        issues: findings.into_summaries(),
        fk,
        coverage,
        false_negatives,
        thresholds,
        exit_code: verdict.exit_code(),
        verdict,
        elapsed_s: started.elapsed().as_secs_f64(),
    })
}

/// The kinds that make a table invalid (or unreadable); `stale` is its own verdict.
const INVALID_KINDS: [IssueKind; 21] = [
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
];

/// Findings after which the per-node derivations cannot be trusted (rows missing, doubled or
/// undecodable), so `nodes` and `beta_ranges` are not compared.
const ROW_SHAPE_KINDS: [IssueKind; 6] = [
    IssueKind::Unreadable,
    IssueKind::RowOrder,
    IssueKind::OrientationCount,
    IssueKind::Decode,
    IssueKind::ReachableStatus,
    IssueKind::ShardRange,
];

impl RobotInfo {
    fn finish(mut self) -> RobotInfo {
        self.stale = !(self.urdf_sha256.matches && self.robot_toml_sha256.matches);
        self
    }
}

fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        s.push_str(": ");
        s.push_str(&cause.to_string());
        source = cause.source();
    }
    s
}

/// The string field `robot_dir` of the table's manifest (not part of format 1.0; a generator
/// may add it, readers ignore unknown fields). Relative paths are tried against the current
/// directory, then against the table directory.
fn manifest_robot_dir(listing: &Listing) -> Option<PathBuf> {
    let path = if listing.shard_count == 1 {
        listing
            .parts
            .get(&1)?
            .get(PartFile::Manifest)?
            .to_path_buf()
    } else {
        match &listing.merged_manifest {
            Some(p) => p.clone(),
            None => listing
                .parts
                .values()
                .next()?
                .get(PartFile::Manifest)?
                .to_path_buf(),
        }
    };
    let text = std::fs::read_to_string(path).ok()?;
    let value: serde_json::Value = serde_json::from_str(&text).ok()?;
    let dir = PathBuf::from(value.get("robot_dir")?.as_str()?);
    if dir.is_absolute() || dir.join("robot.toml").exists() {
        Some(dir)
    } else {
        Some(listing.dir.join(dir))
    }
}

/// The manifest against the files' metadata and the directory layout (spec §8, §9, §4).
fn check_manifest(
    meta: &TableMeta,
    manifest: Option<&Manifest>,
    listing: &Listing,
    findings: &mut Findings,
) {
    let expected_id = meta.expected_table_id();
    if expected_id != meta.table_id {
        findings.push(Issue::new(
            IssueKind::TableId,
            format!(
                "the files say table id {}, their inputs give {expected_id} (spec §9)",
                meta.table_id
            ),
        ));
    }
    let Some(m) = manifest else { return };
    let differs: [(&str, bool); 10] = [
        ("format_version", m.format_version != meta.format_version),
        ("table_id", m.table_id != meta.table_id),
        ("robot", m.robot != meta.robot),
        ("urdf_sha256", m.urdf_sha256 != meta.urdf_sha256),
        (
            "robot_toml_sha256",
            m.robot_toml_sha256 != meta.robot_toml_sha256,
        ),
        (
            "generator_version",
            m.generator_version != meta.generator_version,
        ),
        ("sampling", m.sampling != meta.sampling),
        ("solver", m.solver != meta.solver),
        (
            "joints",
            m.joints
                .iter()
                .map(|j| j.name.as_str())
                .ne(meta.joint_names.iter().map(String::as_str)),
        ),
        ("shards.count", m.shards.count != listing.shard_count),
    ];
    for (field, _) in differs.iter().filter(|(_, d)| *d) {
        findings.push(Issue::new(
            IssueKind::Manifest,
            format!("manifest field {field} disagrees with the Parquet files' metadata"),
        ));
    }
    for j in &m.joints {
        if let (Some(lo), Some(hi)) = (j.lower, j.upper)
            && !(lo.is_finite() && hi.is_finite() && lo <= hi)
        {
            findings.push(Issue::new(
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
        findings.push(Issue::new(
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
            findings.push(Issue::new(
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
                    findings.push(Issue::new(
                        IssueKind::Manifest,
                        format!(
                            "manifest.json counts {:?} are not the sum of the part manifests' {:?}",
                            m.counts, merged.counts
                        ),
                    ));
                }
            }
            Err(e) => findings.push(Issue::new(IssueKind::Manifest, error_chain(&e))),
        }
    }
    let expected_rows = meta.sampling.pose_count();
    if m.counts.rows != expected_rows || m.counts.nodes != u64::from(node_count) {
        findings.push(Issue::new(
            IssueKind::Counts,
            format!(
                "the manifest counts {} rows and {} nodes, the sampling gives {expected_rows} rows and {node_count} nodes",
                m.counts.rows, m.counts.nodes
            ),
        ));
    }
}

/// The robot's joints and limits against the table's (when the digests match). Returns whether
/// the arm model fits the table (same joint count), i.e. the robot checks can run.
fn check_robot(
    meta: &TableMeta,
    manifest: Option<&Manifest>,
    robot: &Robot,
    findings: &mut Findings,
) -> bool {
    let model = &robot.arm;
    if robot.config.name != meta.robot {
        findings.push(Issue::new(
            IssueKind::RobotMismatch,
            format!(
                "the table is for robot {:?}, the robot directory is {:?}",
                meta.robot, robot.config.name
            ),
        ));
    }
    let names: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
    if names != meta.joint_names {
        findings.push(Issue::new(
            IssueKind::RobotMismatch,
            format!(
                "the table's joints are {:?}, the arm's are {names:?}",
                meta.joint_names
            ),
        ));
    }
    if let Some(m) = manifest {
        for (info, joint) in m.joints.iter().zip(model.joints()) {
            let same = |a: Option<f64>, b: f64| match a {
                Some(a) => (a - b).abs() <= 1e-9 || a == b,
                None => !b.is_finite(),
            };
            if !(same(info.lower, joint.lower) && same(info.upper, joint.upper)) {
                findings.push(Issue::new(
                    IssueKind::RobotMismatch,
                    format!(
                        "joint {}: the manifest's limits are [{:?}, {:?}], the URDF's [{}, {}]",
                        joint.name, info.lower, info.upper, joint.lower, joint.upper
                    ),
                ));
            }
        }
    }
    model.dof() == meta.n_joints()
}

fn tolerance(options: &Options, solver: &serde_json::Value) -> Tolerance {
    let from_solver = |key: &str| solver.get(key).and_then(serde_json::Value::as_f64);
    let (sp, sr) = (from_solver("tol_pos"), from_solver("tol_rot"));
    let defaults = graspmap_kinematics::RmrcOptions::default();
    let source = if options.tol_pos.is_some() || options.tol_rot.is_some() {
        "options"
    } else if sp.is_some() || sr.is_some() {
        "solver settings"
    } else {
        "default"
    };
    Tolerance {
        pos: options.tol_pos.or(sp).unwrap_or(defaults.tol_pos),
        rot: options.tol_rot.or(sr).unwrap_or(defaults.tol_rot),
        source,
    }
}

/// The joint limits of the `q` check: the manifest's (spec §8), else the robot's.
fn joint_limits(manifest: Option<&Manifest>, robot: Option<&Robot>) -> Option<Vec<(f64, f64)>> {
    if let Some(m) = manifest {
        return Some(
            m.joints
                .iter()
                .map(|j| {
                    (
                        j.lower.unwrap_or(f64::NEG_INFINITY),
                        j.upper.unwrap_or(f64::INFINITY),
                    )
                })
                .collect(),
        );
    }
    robot.map(|r| r.arm.joints().iter().map(|j| (j.lower, j.upper)).collect())
}

/// What every row check needs.
struct RowContext<'a> {
    sampling: &'a Sampling,
    n_joints: usize,
    limits: Option<&'a [(f64, f64)]>,
    model: Option<&'a Model>,
    tol: &'a Tolerance,
}

/// The checks of one row that need no robot, in order; the first broken rule is reported.
fn check_row(ctx: &RowContext<'_>, row: &GraspRow) -> Option<Issue> {
    let issue = |kind, message: String| Some(Issue::row(kind, row.node_id, row.orient_id, message));
    // 1. NaN and infinities, in any float column.
    let r = &row.rotation;
    let scalars = [
        ("x", Some(row.position[0])),
        ("y", Some(row.position[1])),
        ("z", Some(row.position[2])),
        ("r", Some(row.r)),
        ("pan", Some(row.pan)),
        ("tilt", Some(row.tilt)),
        ("alpha", row.alpha),
        ("beta", row.beta),
        ("qx", Some(r.x)),
        ("qy", Some(r.y)),
        ("qz", Some(r.z)),
        ("qw", Some(r.w)),
        ("manipulability", row.manipulability),
        ("pos_err", row.pos_err),
        ("rot_err", row.rot_err),
    ];
    for (column, value) in scalars {
        if let Some(v) = value
            && !v.is_finite()
        {
            return issue(IssueKind::NonFinite, format!("column {column} is {v}"));
        }
    }
    if let Some(q) = &row.q
        && let Some((j, v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite())
    {
        return issue(IssueKind::NonFinite, format!("q[{j}] is {v}"));
    }
    // 2. reachable exactly when q is present (and status is reached: the decoder checked that
    //    `reachable` agrees with `status`).
    match (row.reachable(), &row.q) {
        (true, None) => {
            return issue(
                IssueKind::ReachableWithoutQ,
                "status reached (reachable) but q is null".into(),
            );
        }
        (false, Some(_)) => {
            return issue(
                IssueKind::QWithoutReachable,
                format!("status {} (not reachable) but q is set", row.status),
            );
        }
        _ => {}
    }
    // 3. The other row rules of spec §7.1.
    if let Err(e) = row.check(ctx.n_joints) {
        return issue(
            IssueKind::RowRule,
            format!("column {} {}", e.column, e.rule),
        );
    }
    // 4. The target is the one the settings give.
    if let Err(e) = row.check_target(ctx.sampling) {
        return issue(IssueKind::Target, format!("column {} {}", e.column, e.rule));
    }
    // 5. q within the joint limits.
    if let (Some(q), Some(limits)) = (&row.q, ctx.limits) {
        for (j, (&v, &(lo, hi))) in q.iter().zip(limits).enumerate() {
            if v < lo - LIMIT_SLACK || v > hi + LIMIT_SLACK {
                return issue(
                    IssueKind::JointLimit,
                    format!("q[{j}] = {v} is outside its limits [{lo}, {hi}]"),
                );
            }
        }
    }
    None
}

/// Forward kinematics, collisions and manipulability of a reachable row's stored `q`. Returns
/// the first broken rule and the position and rotation errors of FK(q) against the target.
fn check_fk(
    model: &Model,
    data: &mut Data,
    row: &GraspRow,
    tol: &Tolerance,
) -> (Option<Issue>, f64, f64) {
    let q = row
        .q
        .as_deref()
        .expect("only reachable rows with q are checked");
    let r = row.rotation;
    let target = Pose::from_quaternion([r.x, r.y, r.z, r.w], row.position);
    let at = *forward_kinematics(model, data, q);
    let (dp, dr) = at.distance(&target);
    let issue = |kind, message: String| Some(Issue::row(kind, row.node_id, row.orient_id, message));
    let over = |err: f64, tol: f64| err > tol * (1.0 + TOLERANCE_SLACK) + 1e-15;
    if over(dp, tol.pos) || over(dr, tol.rot) {
        let p = at.pos;
        return (
            issue(
                IssueKind::FkMismatch,
                format!(
                    "FK(q) puts the TCP at ({:.4}, {:.4}, {:.4}), {dp:.3e} m and {dr:.3e} rad from the target (tolerance {:.1e} m, {:.1e} rad)",
                    p.x, p.y, p.z, tol.pos, tol.rot
                ),
            ),
            dp,
            dr,
        );
    }
    let link = |shape: u16| {
        let link = model.shapes()[shape as usize].link;
        model.links()[link].name.clone()
    };
    let contact = match check_floor(model, data) {
        Contact::Free => check_self(model, data),
        floor => floor,
    };
    match contact {
        Contact::Free => {}
        Contact::Floor { shape } => {
            let m = format!("at q, link {} reaches below the floor", link(shape));
            return (issue(IssueKind::Collision, m), dp, dr);
        }
        Contact::SelfCollision { a, b } => {
            let m = format!("at q, links {} and {} collide", link(a), link(b));
            return (issue(IssueKind::Collision, m), dp, dr);
        }
    }
    if let Some(stored) = row.manipulability {
        let w = manipulability(model, data, q);
        if (w - stored).abs() > MANIPULABILITY_RTOL * w.abs() + 1e-12 {
            return (
                issue(
                    IssueKind::Manipulability,
                    format!("stored manipulability {stored:.6e}, at q it is {w:.6e}"),
                ),
                dp,
                dr,
            );
        }
    }
    (None, dp, dr)
}

/// The node id and orientation id of row `i` of a `grasps` batch, read from the columns
/// directly (for rows that do not decode).
fn ids_at(batch: &RecordBatch, i: usize) -> Option<(u32, u32)> {
    let get = |name: &str| {
        let a = batch
            .column_by_name(name)?
            .as_any()
            .downcast_ref::<UInt32Array>()?;
        (!a.is_null(i)).then(|| a.value(i))
    };
    Some((get("node_id")?, get("orient_id")?))
}

/// A `grasps` row as the pass sees it: decoded, or only its ids.
// Nearly every element is a `Row`; boxing it would cost an allocation per row and save nothing.
#[allow(clippy::large_enum_variant)]
enum Decoded {
    Row(GraspRow),
    Failed { node_id: u32, orient_id: u32 },
}

/// Decodes a batch row by row where the fast path fails, so that one bad row is one finding.
fn decode_lenient(
    batch: &RecordBatch,
    n_joints: usize,
    file: &str,
    findings: &mut Findings,
) -> Vec<Decoded> {
    let n = batch.num_rows();
    let mut out = Vec::with_capacity(n);
    let mut offset = 0;
    while offset < n {
        match decode_grasps(&batch.slice(offset, n - offset), n_joints) {
            Ok(rows) => {
                out.extend(rows.into_iter().map(Decoded::Row));
                break;
            }
            Err(e) => {
                let bad = offset + e.row.min(n - offset - 1);
                if bad > offset
                    && let Ok(rows) = decode_grasps(&batch.slice(offset, bad - offset), n_joints)
                {
                    out.extend(rows.into_iter().map(Decoded::Row));
                }
                let kind = match e.column.as_str() {
                    "reachable" => IssueKind::ReachableStatus,
                    _ => IssueKind::Decode,
                };
                let (node_id, orient_id) = ids_at(batch, bad).unwrap_or((u32::MAX, u32::MAX));
                let message = format!("column {}: {}", e.column, e.reason);
                findings.push(Issue::row(kind, node_id, orient_id, message).in_file(file));
                if node_id != u32::MAX {
                    out.push(Decoded::Failed { node_id, orient_id });
                }
                offset = bad + 1;
            }
        }
    }
    out
}

/// Running maxima of the FK errors.
#[derive(Default)]
struct FkStats {
    candidates: u64,
    checked: u64,
    max_pos: f64,
    max_rot: f64,
}

impl FkStats {
    fn record(&mut self, dp: f64, dr: f64) {
        self.checked += 1;
        self.max_pos = self.max_pos.max(dp);
        self.max_rot = self.max_rot.max(dr);
    }
}

/// A reachable row kept for the FK sample.
struct FkItem {
    row: GraspRow,
}

/// Counts of one part, from its files.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct PartCounts {
    rows: u64,
    reachable: u64,
    nodes: u64,
}

/// What the row pass accumulates.
struct Scan {
    n_orient: u32,
    node_count: u32,
    shard_count: u32,
    /// Part K of each Parquet file.
    part_of: BTreeMap<PathBuf, u32>,
    tallies: Vec<NodeTally>,
    seen: Vec<u64>,
    reach: Vec<u64>,
    last: Option<(u32, u32)>,
    complete: bool,
    reachable: u64,
    by_status: BTreeMap<&'static str, u64>,
    parts: BTreeMap<u32, PartCounts>,
    fk: FkStats,
    fk_sample: Option<Reservoir<FkItem>>,
    fn_candidates: Option<Reservoir<Candidate>>,
    oor_candidates: Option<Reservoir<Candidate>>,
    seeds: Option<NodeSeeds>,
}

fn bit(bits: &[u64], i: usize) -> bool {
    bits[i / 64] >> (i % 64) & 1 == 1
}

fn set_bit(bits: &mut [u64], i: usize) {
    bits[i / 64] |= 1 << (i % 64);
}

impl Scan {
    fn new(meta: &TableMeta, listing: &Listing, options: &Options, fn_runs: bool) -> Scan {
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
            fk_sample: options.fk_sample.map(|n| {
                Reservoir::new(
                    n,
                    crate::rng::SplitMix64::stream(options.seed, STREAM_FK).next_u64(),
                )
            }),
            fn_candidates: fn_runs.then(|| {
                Reservoir::new(
                    options.fn_sample,
                    crate::rng::SplitMix64::stream(options.seed, STREAM_FN).next_u64(),
                )
            }),
            oor_candidates: (fn_runs && options.fn_sample_out_of_reach > 0).then(|| {
                Reservoir::new(
                    options.fn_sample_out_of_reach,
                    crate::rng::SplitMix64::stream(options.seed, STREAM_OOR).next_u64(),
                )
            }),
            seeds: fn_runs.then(|| {
                NodeSeeds::new(node_count as usize, options.fn_seeds_per_node, options.seed)
            }),
        }
    }

    fn file_name(path: Option<&Path>) -> String {
        path.and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    /// The pass over `grasps`.
    fn grasps(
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
            let rows = decode_lenient(&batch, ctx.n_joints, &file, findings);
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
            if let (Some(seeds), Some(q)) = (&mut self.seeds, &row.q) {
                seeds.offer(row.node_id, q);
            }
            if let Some(sample) = &mut self.fk_sample {
                sample.offer(FkItem { row });
            }
            return;
        }
        let pool = match row.status {
            Status::JointLimit | Status::Singular | Status::NotConverged => &mut self.fn_candidates,
            Status::OutOfReach => &mut self.oor_candidates,
            _ => return,
        };
        if let Some(pool) = pool {
            pool.offer_with(|| Candidate::of(&row));
        }
    }

    /// Every node must have exactly one row per orientation.
    fn orientation_counts(&self, findings: &mut Findings) {
        if !self.complete {
            return;
        }
        let n = self.n_orient as usize;
        for node in 0..self.node_count as usize {
            let present = (0..n).filter(|&o| bit(&self.seen, node * n + o)).count();
            if present != n {
                let first_missing = (0..n).find(|&o| !bit(&self.seen, node * n + o));
                findings.push(Issue {
                    node_id: Some(node as u32),
                    ..Issue::new(
                        IssueKind::OrientationCount,
                        format!(
                            "has {present} of the scheme's {n} orientations{}",
                            first_missing.map_or(String::new(), |o| format!(
                                " (orientation {o} is missing)"
                            ))
                        ),
                    )
                });
            }
        }
    }

    /// Reads `nodes` (all parts), counting rows per part.
    fn nodes_file(&mut self, reader: &TableReader, findings: &mut Findings) -> Vec<NodeRow> {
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
    fn beta_file(&mut self, reader: &TableReader, findings: &mut Findings) -> Vec<BetaRangeRow> {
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

/// `nodes` against the tallies of the `grasps` rows (spec §7.2).
fn compare_nodes(sampling: &Sampling, scan: &Scan, rows: &[NodeRow], findings: &mut Findings) {
    let n_orient = f64::from(scan.n_orient.max(1));
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9;
    let mut expected_id = 0u32;
    for row in rows {
        let node_issue = |message: String| Issue {
            node_id: Some(row.node_id),
            ..Issue::new(IssueKind::Nodes, message)
        };
        if row.node_id != expected_id {
            findings.push(node_issue(format!(
                "nodes rows must list every node once in id order; expected node {expected_id}"
            )));
            expected_id = row.node_id;
        }
        expected_id = expected_id.saturating_add(1);
        let (Some(t), Some(node)) = (
            scan.tallies.get(row.node_id as usize),
            sampling.grid.node(row.node_id),
        ) else {
            findings.push(node_issue("the node is not in the grid".into()));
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
            findings.push(node_issue(m));
        }
    }
    if (rows.len() as u64) < u64::from(scan.node_count) && expected_id < scan.node_count {
        findings.push(Issue::new(
            IssueKind::Nodes,
            format!(
                "nodes has {} rows, the grid has {} nodes",
                rows.len(),
                scan.node_count
            ),
        ));
    }
}

/// `beta_ranges` against the runs the `grasps` rows give (spec §7.3).
fn compare_beta_ranges(
    sampling: &Sampling,
    scan: &Scan,
    rows: &[BetaRangeRow],
    findings: &mut Findings,
) {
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
            findings.push(Issue {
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
        findings.push(Issue {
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
}

/// Manifest counts against the files, for the table and for each part (spec §8).
fn check_counts(m: &Manifest, scan: &Scan, findings: &mut Findings) {
    let rows: u64 = scan.parts.values().map(|p| p.rows).sum();
    let nodes: u64 = scan.parts.values().map(|p| p.nodes).sum();
    if !scan.complete {
        return;
    }
    for (what, manifest, files) in [
        ("rows", m.counts.rows, rows),
        ("nodes", m.counts.nodes, nodes),
        ("reachable", m.counts.reachable, scan.reachable),
    ] {
        if manifest != files {
            findings.push(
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
            findings.push(Issue::new(
                IssueKind::Counts,
                format!(
                    "part {}: the manifest counts {} rows, {} nodes, {} reachable; its files hold {}, {}, {}",
                    p.shard, p.rows, p.nodes, p.reachable, files.rows, files.nodes, files.reachable
                ),
            ));
        }
    }
}

fn beta_runs(rows: &[BetaRangeRow]) -> BetaRuns {
    let mut runs = BetaRuns::default();
    let mut last: Option<(u32, u64)> = None;
    for r in rows {
        let len = r.run_length as usize;
        if runs.by_length.len() <= len {
            runs.by_length.resize(len + 1, 0);
        }
        runs.by_length[len] += 1;
        let key = (r.node_id, r.alpha.to_bits());
        if last != Some(key) {
            runs.alphas_with_runs += 1;
            last = Some(key);
        }
    }
    runs
}

fn fk_skip_reason(robot: &Option<RobotInfo>, model: bool) -> Option<String> {
    match robot {
        None => Some("no robot directory (--robot)".into()),
        Some(r) if r.stale => Some("the table is stale".into()),
        Some(_) if !model => Some("the robot's arm does not fit the table's joints".into()),
        _ => None,
    }
}

fn checks(
    findings: &Findings,
    scan: &Scan,
    robot: &Option<RobotInfo>,
    model: bool,
    rows_complete: bool,
) -> Vec<Check> {
    use IssueKind as K;
    let rows = scan.parts.values().map(|p| p.rows).sum::<u64>();
    let robot_skip = fk_skip_reason(robot, model);
    let compare_skip =
        (!rows_complete).then(|| "the grasps rows are incomplete or undecodable".to_owned());
    let defs: Vec<(&'static str, Vec<IssueKind>, String, Option<String>)> = vec![
        (
            "open",
            vec![],
            "layout complete, parts once each, format versions, schemas, metadata (graspmap-table reader)".into(),
            None,
        ),
        (
            "manifest",
            vec![K::Manifest, K::TableId, K::Counts, K::ShardRange],
            "fields against the metadata, table id, counts, shard ranges".into(),
            None,
        ),
        (
            "rows",
            vec![K::Unreadable, K::RowOrder, K::OrientationCount, K::Decode],
            format!("{rows} rows read; order, one row per (node, orientation), decoding"),
            None,
        ),
        (
            "finite",
            vec![K::NonFinite],
            "no NaN or infinite value".into(),
            None,
        ),
        (
            "reachable",
            vec![
                K::ReachableStatus,
                K::ReachableWithoutQ,
                K::QWithoutReachable,
                K::RowRule,
            ],
            "reachable iff status reached iff q present; the other row rules of spec §7.1".into(),
            None,
        ),
        (
            "targets",
            vec![K::Target],
            "target columns as the sampling settings give them".into(),
            None,
        ),
        (
            "joint_limits",
            vec![K::JointLimit],
            "every stored q within the joint limits".into(),
            None,
        ),
        (
            "robot",
            vec![K::Stale, K::RobotMismatch],
            "URDF and robot.toml digests, robot name, joints and limits".into(),
            robot.is_none().then(|| "no robot directory (--robot)".to_owned()),
        ),
        (
            "fk",
            vec![K::FkMismatch],
            format!(
                "FK of {} of {} stored q against their targets",
                scan.fk.checked, scan.fk.candidates
            ),
            robot_skip.clone(),
        ),
        (
            "collision",
            vec![K::Collision],
            "floor and self-collision at the checked q".into(),
            robot_skip.clone(),
        ),
        (
            "manipulability",
            vec![K::Manipulability],
            "stored manipulability against the one at the checked q".into(),
            robot_skip,
        ),
        (
            "nodes",
            vec![K::Nodes],
            "nodes.parquet against the grasps rows".into(),
            compare_skip.clone(),
        ),
        (
            "beta_ranges",
            vec![K::BetaRanges],
            "beta_ranges.parquet against the grasps rows".into(),
            compare_skip,
        ),
    ];
    defs.into_iter()
        .map(|(name, kinds, detail, skip)| {
            let failed = findings.any(&kinds);
            let (status, detail) = match (failed, skip) {
                (true, _) => (CheckStatus::Fail, detail),
                (false, Some(reason)) => (CheckStatus::Skipped, reason),
                (false, None) => (CheckStatus::Pass, detail),
            };
            Check {
                name,
                status,
                detail,
                kinds,
            }
        })
        .collect()
}

impl FalseNegatives {
    pub(crate) fn skipped(reason: &str, options: &Options) -> FalseNegatives {
        FalseNegatives {
            ran: false,
            skipped: Some(reason.to_owned()),
            statuses: fnr::STATUSES.iter().map(|s| s.as_str()).collect(),
            population: 0,
            estimate: None,
            recall: None,
            by_status: BTreeMap::new(),
            out_of_reach: None,
            random_starts: options.fn_starts,
            seeds_per_node: options.fn_seeds_per_node,
            lm_iterations: options.lm.max_iters,
            found: Vec::new(),
            elapsed_s: 0.0,
        }
    }
}
