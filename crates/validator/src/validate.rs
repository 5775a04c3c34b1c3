//! The validation run: the checks of [`crate::checks`] in order, the coverage figures, the
//! false-negative estimate and the verdict.

use std::path::Path;
use std::time::Instant;

use graspmap_robot::Robot;

use crate::checks::manifest::Opened;
use crate::checks::rows::{RowContext, joint_limits};
use crate::checks::{derived, fk, manifest, robot, rows};
use crate::coverage::{self, BetaRuns};
use crate::error::Error;
use crate::findings::Findings;
use crate::fnr;
use crate::options::Options;
use crate::progress::Progress;
use crate::report::{FalseNegatives, FkSummary, Report, TableInfo};
use crate::scan::Scan;
use crate::verdict::{self, INVALID_KINDS, ROW_SHAPE_KINDS};

/// Validates the table in `dir`: integrity, robot, forward kinematics, coverage, false
/// negatives and thresholds. See the crate documentation and `docs/validation.md`.
///
/// `progress` hears about the row pass and the false-negative IK.
///
/// # Errors
///
/// [`Error::Open`] when the directory cannot be opened as a table (the table is unreadable),
/// [`Error::Robot`] when the robot directory cannot be loaded, [`Error::Options`] for a setting
/// out of range or an estimator that does not apply to the arm. A table that breaks rules is not
/// an error: the report's verdict says so.
pub fn validate(dir: &Path, options: &Options, progress: &dyn Progress) -> Result<Report, Error> {
    validate_with_robot(dir, options, progress).map(|(report, _)| report)
}

/// [`validate`], with the robot it checked the table against (`None` without one): what a
/// caller that also draws the table ([`table_view`](crate::table_view)) reuses rather than
/// loading it again.
///
/// # Errors
///
/// As [`validate`].
pub fn validate_with_robot(
    dir: &Path,
    options: &Options,
    progress: &dyn Progress,
) -> Result<(Report, Option<Robot>), Error> {
    let started = Instant::now();
    options.check()?;
    let mut findings = Findings::new(options.examples);

    // The table, its manifest and the robot.
    let (table, issues) = manifest::open(dir)?;
    findings.extend(issues);
    findings.extend(manifest::check(&table));
    let (robot, issues) = robot::check(&table, options)?;
    findings.extend(issues);
    let model = robot.model();

    // The one pass over the rows, with the row checks and (unless sampled) the FK check.
    let sampling = &table.meta.sampling;
    let tolerance = fk::tolerance(options, &table.meta.solver);
    let limits = joint_limits(table.manifest.as_ref(), robot.fresh());
    let fn_runs = model.is_some() && options.fn_sample > 0;
    let ctx = RowContext {
        sampling,
        n_joints: table.meta.n_joints(),
        limits: limits.as_deref(),
        model,
        tol: &tolerance,
    };
    let mut scan = Scan::new(&table.meta, &table.listing, options, fn_runs);
    progress.start("rows", sampling.pose_count());
    scan.grasps(&table.reader, &ctx, options, progress, &mut findings);
    progress.finish();
    if scan.complete {
        findings.extend(rows::check_orientation_counts(
            &scan.seen,
            scan.node_count,
            scan.n_orient,
        ));
    }
    let rows_complete = scan.complete && !findings.any(&ROW_SHAPE_KINDS);
    if let (Some(sample), Some(model)) = (scan.fk_sample.take(), model) {
        let issues = fk::check_sample(model, sample.into_items(), &tolerance, &mut scan.fk);
        findings.extend(issues);
    }

    // The derived files and the manifest's counts.
    let node_rows = scan.nodes_file(&table.reader, &mut findings);
    let beta_rows = scan.beta_file(&table.reader, &mut findings);
    if rows_complete {
        findings.extend(derived::compare_nodes(sampling, &scan, &node_rows));
        findings.extend(derived::compare_beta_ranges(sampling, &scan, &beta_rows));
    }
    findings.extend(manifest::check_counts(&table, &scan));

    // Coverage, from the rows themselves.
    let coverage = coverage::compute(
        sampling,
        &scan.tallies,
        scan.by_status
            .iter()
            .map(|(s, n)| ((*s).to_owned(), *n))
            .collect(),
        &BetaRuns::of(&beta_rows),
        options.slice_height.unwrap_or(sampling.grid.r_step),
        options.worst_nodes,
    );

    // False negatives, on a table that passed the integrity checks.
    let false_negatives = match (model, scan.samples.take()) {
        (Some(model), Some(samples)) if !findings.any(&INVALID_KINDS) => {
            let checks = fnr::Checks {
                tol: &tolerance,
                limits: limits.as_deref(),
            };
            let (report, issues) =
                fnr::run(model, samples, scan.reachable, &checks, options, progress)?;
            findings.extend(issues);
            report
        }
        _ => FalseNegatives::skipped(fnr::skip_reason(options, &robot, fn_runs)),
    };

    // Checks, thresholds, verdict.
    let mut lines = manifest::lines();
    lines.extend(rows::lines(scan.parts.values().map(|p| p.rows).sum()));
    lines.extend(robot::lines(&robot));
    lines.extend(fk::lines(&robot, &scan.fk));
    lines.extend(derived::lines(rows_complete));
    lines.extend(fnr::lines(&false_negatives));
    let checks = verdict::checks(lines, &findings);
    let thresholds = verdict::thresholds(options, &coverage, &false_negatives);
    let verdict = verdict::verdict(&findings, robot.stale(), &thresholds);
    let fk = FkSummary {
        ran: model.is_some(),
        candidates: scan.fk.candidates,
        checked: scan.fk.checked,
        sampled: options.fk_sample.is_some(),
        max_pos_err: scan.fk.max_pos,
        max_rot_err: scan.fk.max_rot,
        skipped: robot.skip_reason(),
    };
    let report = Report {
        validator: concat!("graspmap-validator ", env!("CARGO_PKG_VERSION")).to_owned(),
        table: table_info(dir, &table),
        robot: robot.info,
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
    };
    Ok((report, robot.robot))
}

/// The table as it describes itself.
fn table_info(dir: &Path, table: &Opened) -> TableInfo {
    let (meta, sampling) = (&table.meta, &table.meta.sampling);
    TableInfo {
        dir: dir.display().to_string(),
        table_id: meta.table_id.clone(),
        robot: meta.robot.clone(),
        format_version: meta.format_version.to_string(),
        generator_version: meta.generator_version.clone(),
        shard_count: table.listing.shard_count,
        nodes: sampling.node_count(),
        orientations: sampling.orientation_count(),
        scheme: sampling.orientations.name().to_owned(),
        expected_rows: sampling.pose_count(),
        joints: meta.joint_names.clone(),
    }
}
