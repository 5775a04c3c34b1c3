//! The validation report: what was checked, what was found, and the verdict.
//!
//! [`Report`] serializes to the JSON that `table-validate --json` prints (field by field in
//! `docs/validation.md`) and displays as the text report.

use std::collections::BTreeMap;
use std::fmt::{self, Write as _};

use serde::Serialize;

use crate::coverage::Coverage;
use crate::findings::{IssueKind, IssueSummary};
use crate::stats::{Proportion, Recall, StratifiedShare};

/// The outcome of a validation, worst first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// A file could not be read (exit code 2).
    Unreadable,
    /// The table breaks a rule of the format or lies about its rows (exit code 2).
    Invalid,
    /// The table was built from other robot files than the robot directory's (exit code 2).
    Stale,
    /// The table is valid but below a coverage or false-negative threshold (exit code 1).
    BelowThreshold,
    /// Every check passed (exit code 0).
    Pass,
}

impl Verdict {
    /// The exit code of `table-validate` for this verdict: 0 pass, 1 below a threshold, 2
    /// invalid, stale or unreadable.
    pub fn exit_code(self) -> u8 {
        match self {
            Verdict::Pass => 0,
            Verdict::BelowThreshold => 1,
            Verdict::Invalid | Verdict::Stale | Verdict::Unreadable => 2,
        }
    }

    /// The snake_case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Unreadable => "unreadable",
            Verdict::Invalid => "invalid",
            Verdict::Stale => "stale",
            Verdict::BelowThreshold => "below_threshold",
            Verdict::Pass => "pass",
        }
    }
}

/// What a check came to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CheckStatus {
    /// Ran and found nothing.
    Pass,
    /// Ran and found something (see the issues of its kinds).
    Fail,
    /// Did not run (the detail says why).
    Skipped,
}

/// One integrity check with its result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// The check's name (`manifest`, `rows`, `fk`, …; `docs/validation.md`).
    pub name: &'static str,
    /// Its result.
    pub status: CheckStatus,
    /// What it covered, or why it was skipped.
    pub detail: String,
    /// The issue kinds it reports.
    pub kinds: Vec<IssueKind>,
}

/// The table as it describes itself.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TableInfo {
    /// The table directory.
    pub dir: String,
    /// Table id.
    pub table_id: String,
    /// Robot name.
    pub robot: String,
    /// Format version of the files.
    pub format_version: String,
    /// Generator name and version.
    pub generator_version: String,
    /// Number of shard parts N.
    pub shard_count: u32,
    /// Nodes of the grid.
    pub nodes: u64,
    /// Orientations per node.
    pub orientations: u64,
    /// Orientation scheme (`paper`, `uniform`).
    pub scheme: String,
    /// Rows the sampling settings call for (`nodes · orientations`).
    pub expected_rows: u64,
    /// Joint names, in `q` order.
    pub joints: Vec<String>,
}

/// A digest in the table against the robot directory's.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Digest {
    /// The table's (metadata) SHA-256.
    pub table: String,
    /// The robot directory file's SHA-256.
    pub robot: String,
    /// Whether they agree.
    pub matches: bool,
}

/// The robot the table was checked against.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotInfo {
    /// The robot directory, or the bare URDF of the manifest's robot source.
    pub dir: String,
    /// Where the robot came from: `argument` (`--robot`) or `manifest` (its `robot_source`).
    pub source: &'static str,
    /// Robot name in its `robot.toml`.
    pub name: String,
    /// URDF digest.
    pub urdf_sha256: Digest,
    /// `robot.toml` digest.
    pub robot_toml_sha256: Digest,
    /// The digests of the other robot files (collision meshes, SRDF; format 2.0): the table's and
    /// the robot's, by role and path.
    pub files: Vec<FileDigest>,
    /// Whether any digest differs.
    pub stale: bool,
}

/// One robot file of the table or of the robot, with both digests.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FileDigest {
    /// `mesh` or `srdf`.
    pub role: &'static str,
    /// The path as written.
    pub path: String,
    /// The table's digest, `None` when the table has no such file.
    pub table: Option<String>,
    /// The robot's digest, `None` when the robot has no such file.
    pub robot: Option<String>,
    /// Whether both digests exist and are equal.
    pub matches: bool,
}

/// The tolerances of the forward-kinematics check and of the false-negative IK.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Tolerance {
    /// Position tolerance (m).
    pub pos: f64,
    /// Rotation tolerance (rad).
    pub rot: f64,
    /// Where they came from: `options`, `solver settings` (the table's `tol_pos`/`tol_rot`) or
    /// `default`.
    pub source: &'static str,
}

/// What the forward-kinematics re-check covered.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FkSummary {
    /// Whether it ran.
    pub ran: bool,
    /// Reachable rows in the table (with a `q` that passed the row checks).
    pub candidates: u64,
    /// Rows re-checked.
    pub checked: u64,
    /// Whether `checked` is a seeded random subset (`--sample`).
    pub sampled: bool,
    /// Largest position error of FK(q) against the target over the checked rows (m).
    pub max_pos_err: f64,
    /// Largest rotation error (rad).
    pub max_rot_err: f64,
    /// Why it did not run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skipped: Option<String>,
}

/// How a false negative was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum SeedKind {
    /// A branch of the closed-form inverse kinematics.
    Analytic,
    /// The global search, from a configuration of its bank near the target pose.
    Bank,
    /// The global search, from a configuration drawn uniformly within the joint limits.
    Random,
}

impl SeedKind {
    /// The snake_case name.
    pub fn as_str(self) -> &'static str {
        match self {
            SeedKind::Analytic => "analytic",
            SeedKind::Bank => "bank",
            SeedKind::Random => "random",
        }
    }
}

/// A row the table marks unreachable that the estimator reached.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FoundRow {
    /// Node id.
    pub node_id: u32,
    /// Orientation id.
    pub orient_id: u32,
    /// The status the table gives it.
    pub status: String,
    /// How the solution was found.
    pub seed: SeedKind,
    /// Newton iterations of the successful seed (0 for a closed-form branch).
    pub iterations: u32,
    /// Position error at the solution (m).
    pub pos_err: f64,
    /// Rotation error at the solution (rad).
    pub rot_err: f64,
    /// The solution (rad or m, `q` order): within the limits, free of floor and
    /// self-collision.
    pub q: Vec<f64>,
}

/// Population, sample and finds of one status (one stratum of the estimate).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StatusSample {
    /// Rows of this status in the population.
    pub population: u64,
    /// Rows sampled.
    pub sampled: u64,
    /// Sampled rows found reachable.
    pub found: u64,
    /// `found / sampled` (0 without a sample).
    pub share: f64,
    /// Lower end of the 95 % Wilson interval of the share.
    pub ci_low: f64,
    /// Upper end of the 95 % Wilson interval of the share (1 without a sample).
    pub ci_high: f64,
}

/// A separate sample of rows that a bound rejected without solving (`out_of_reach`, or
/// `floor_collision` / `self_collision` with `steps = 0`): none of them may be reachable.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoundSample {
    /// The bound: `reach` (the reach bounds) or `tcp_checks` (the floor and self-collision
    /// checks at the TCP).
    pub bound: &'static str,
    /// Rows the bound rejected in the table.
    pub population: u64,
    /// Share found reachable, with its 95 % Wilson interval: each one is a `bound` finding.
    pub estimate: Proportion,
}

/// The estimator that ran.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EstimatorInfo {
    /// `analytic` (closed-form inverse kinematics) or `global_search`.
    pub name: &'static str,
    /// For `analytic`, the family of the arm (`parallel_triple`, `spherical_wrist`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub family: Option<&'static str>,
    /// In words.
    pub detail: String,
    /// For `global_search`: configurations in the bank (collision-free ones of those drawn).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bank_size: Option<usize>,
    /// For `global_search`: bank seeds per row.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bank_seeds: Option<usize>,
    /// For `global_search`: Newton iterations per convergence.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub newton_iterations: Option<u32>,
    /// For `global_search`: null-space steps per seed (redundant arms).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub null_samples: Option<u32>,
    /// Solutions the estimator returned that failed the checks of a stored row (FK, limits,
    /// collisions) and were not counted; 0 unless the estimator and the checks disagree.
    pub rejected_solutions: u64,
}

/// The false-negative estimate (`docs/validation.md`, "False negatives").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FalseNegatives {
    /// Whether it ran.
    pub ran: bool,
    /// Why it did not run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skipped: Option<String>,
    /// The estimator, when it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimator: Option<EstimatorInfo>,
    /// The statuses of the population (the strata).
    pub statuses: Vec<&'static str>,
    /// Rows of the population: unreached, and rejected by no bound.
    pub population: u64,
    /// The share of the population estimated reachable, strata weighted by their row counts,
    /// with its 95 % stratified Wilson interval (the figure `max_false_negative` bounds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimate: Option<StratifiedShare>,
    /// The recall of the table implied by the estimate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recall: Option<Recall>,
    /// Population, sample, finds and interval per status.
    pub by_status: BTreeMap<String, StatusSample>,
    /// The separate sample of `out_of_reach` rows, when taken.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub out_of_reach: Option<BoundSample>,
    /// The separate sample of rows rejected at the TCP without solving, when taken.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rejected_at_tcp: Option<BoundSample>,
    /// Uniform random starts per row of the global search (0 for the closed form).
    pub random_starts: usize,
    /// Always 0: stored solutions are not used as seeds (kept for readers of earlier reports).
    pub seeds_per_node: usize,
    /// Always 0: no Levenberg–Marquardt runs (kept for readers of earlier reports).
    pub lm_iterations: u32,
    /// The rows found reachable, population first, then the bound samples; each in table order.
    pub found: Vec<FoundRow>,
    /// Wall-clock seconds spent.
    pub elapsed_s: f64,
}

/// One threshold and how the table fares.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Threshold {
    /// The limit.
    pub limit: f64,
    /// The table's figure; `None` when it could not be computed.
    pub value: Option<f64>,
    /// Whether the figure is on the right side of the limit.
    pub pass: bool,
}

/// The thresholds given.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Thresholds {
    /// `min_coverage` against the share of reachable poses.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_coverage: Option<Threshold>,
    /// `max_false_negative` against the estimated false-negative share.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_false_negative: Option<Threshold>,
    /// `min_recall` against the estimated recall.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_recall: Option<Threshold>,
}

/// A validation report. See the [module documentation](self).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// The validator's name and version.
    pub validator: String,
    /// The table.
    pub table: TableInfo,
    /// The robot directory, when one was used.
    pub robot: Option<RobotInfo>,
    /// Tolerances of the forward-kinematics check.
    pub tolerance: Tolerance,
    /// The seed of every random choice.
    pub seed: u64,
    /// The integrity checks.
    pub checks: Vec<Check>,
    /// Everything found, by kind.
    pub issues: Vec<IssueSummary>,
    /// The forward-kinematics re-check.
    pub fk: FkSummary,
    /// Coverage figures.
    pub coverage: Coverage,
    /// The false-negative estimate.
    pub false_negatives: FalseNegatives,
    /// Thresholds and results.
    pub thresholds: Thresholds,
    /// The verdict.
    pub verdict: Verdict,
    /// The exit code of `table-validate`, from the verdict.
    pub exit_code: u8,
    /// Wall-clock seconds of the run.
    pub elapsed_s: f64,
}

impl Report {
    /// The number of findings of `kind`.
    pub fn count(&self, kind: IssueKind) -> u64 {
        self.issues
            .iter()
            .find(|s| s.kind == kind)
            .map_or(0, |s| s.count)
    }

    /// The check named `name`.
    pub fn check(&self, name: &str) -> Option<&Check> {
        self.checks.iter().find(|c| c.name == name)
    }
}

fn pct(v: f64) -> String {
    format!("{:.1} %", 100.0 * v)
}

fn opt_m(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_owned(), |v| format!("{v:.3}"))
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write_header(f)?;
        self.write_integrity(f)?;
        self.write_coverage(f)?;
        self.write_fk(f)?;
        self.write_false_negatives(f)?;
        self.write_verdict(f)
    }
}

/// The text report, one section per function, in the order [`Report`]'s `Display` writes them.
impl Report {
    /// The table, the robot and the tolerance in use.
    fn write_header(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = &self.table;
        writeln!(f, "Grasp table validation ({})", self.validator)?;
        writeln!(f, "table      {}", t.dir)?;
        writeln!(
            f,
            "           id {}, robot {}, format {}, written by {}",
            t.table_id, t.robot, t.format_version, t.generator_version
        )?;
        writeln!(
            f,
            "           {} nodes × {} orientations ({}) = {} rows, {} part{}",
            t.nodes,
            t.orientations,
            t.scheme,
            t.expected_rows,
            t.shard_count,
            if t.shard_count == 1 { "" } else { "s" }
        )?;
        match &self.robot {
            Some(r) => writeln!(
                f,
                "robot      {} ({}, from the {}): URDF sha256 {}, robot.toml sha256 {}",
                r.dir,
                r.name,
                r.source,
                if r.urdf_sha256.matches {
                    "matches"
                } else {
                    "DIFFERS"
                },
                if r.robot_toml_sha256.matches {
                    "matches"
                } else {
                    "DIFFERS"
                },
            )
            .and_then(|()| {
                if r.files.is_empty() {
                    return Ok(());
                }
                let differ = r.files.iter().filter(|d| !d.matches).count();
                writeln!(
                    f,
                    "           {} mesh and SRDF files: {}",
                    r.files.len(),
                    if differ == 0 {
                        "all match".to_owned()
                    } else {
                        format!("{differ} DIFFER")
                    }
                )
            })?,
            None => writeln!(f, "robot      none given: robot checks skipped")?,
        }
        writeln!(
            f,
            "tolerance  {:.1e} m, {:.1e} rad ({}); seed {}",
            self.tolerance.pos, self.tolerance.rot, self.tolerance.source, self.seed
        )?;
        Ok(())
    }

    /// The integrity checks and the issues they found.
    fn write_integrity(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "\n== Integrity")?;
        for check in &self.checks {
            let mark = match check.status {
                CheckStatus::Pass => "pass",
                CheckStatus::Fail => "FAIL",
                CheckStatus::Skipped => "skip",
            };
            writeln!(f, "  [{mark}] {:<15} {}", check.name, check.detail)?;
        }
        for summary in &self.issues {
            writeln!(f, "  {} × {}:", summary.count, summary.kind)?;
            for issue in &summary.examples {
                writeln!(f, "      {issue}")?;
            }
            if summary.count > summary.examples.len() as u64 {
                writeln!(
                    f,
                    "      … and {} more",
                    summary.count - summary.examples.len() as u64
                )?;
            }
        }
        Ok(())
    }

    /// Coverage: poses and nodes reached, the index histogram, shells, height slices, holes and β widths.
    fn write_coverage(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.coverage;
        writeln!(f, "\n== Coverage")?;
        writeln!(
            f,
            "  reachable poses        {} of {} = {}",
            c.reachable,
            c.rows,
            pct(c.pose_share)
        )?;
        writeln!(
            f,
            "  nodes with a reachable orientation  {} of {} = {}; mean reachability index {:.3}",
            c.nodes_reachable,
            c.nodes,
            pct(c.node_share),
            c.mean_index
        )?;
        let statuses: Vec<String> = c
            .by_status
            .iter()
            .map(|(s, n)| format!("{s} {n}"))
            .collect();
        writeln!(f, "  rows by status         {}", statuses.join(", "))?;
        writeln!(f, "  reachability index (nodes per bin):")?;
        let max_bin = c.index_histogram.iter().map(|b| b.nodes).max().unwrap_or(0);
        for b in &c.index_histogram {
            let label = if b.hi == 0.0 {
                "      0      ".to_owned()
            } else {
                format!("  ({:.1}, {:.1}]", b.lo, b.hi)
            };
            let line = format!("    {label} {:>7}  {}", b.nodes, bar(b.nodes, max_bin, 40));
            writeln!(f, "{}", line.trim_end())?;
        }
        writeln!(f, "  by radius shell:")?;
        writeln!(
            f,
            "    {:>7} {:>7} {:>9} {:>9} {:>8}",
            "r (m)", "nodes", "reached", "poses", "share"
        )?;
        for s in &c.shells {
            writeln!(
                f,
                "    {:>7.3} {:>7} {:>9} {:>9} {:>8}",
                s.r,
                s.nodes,
                s.nodes_reachable,
                s.rows,
                pct(s.share)
            )?;
        }
        self.write_slices(f)?;
        self.write_beta_widths(f)
    }

    /// Coverage by height slice, the holes and the worst nodes.
    fn write_slices(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.coverage;
        writeln!(
            f,
            "  by height slice ({:.3} m thick; ρ = horizontal distance from the base z axis):",
            c.slice_height
        )?;
        writeln!(
            f,
            "    {:>7} {:>6} {:>8} {:>8} {:>8} {:>8} {:>9}",
            "z (m)", "nodes", "reached", "share", "ρ_min", "ρ_max", "annulus"
        )?;
        for s in c.slices.iter().rev() {
            let fill = if s.annulus_nodes == 0 {
                "—".to_owned()
            } else {
                pct(s.annulus_nodes_reachable as f64 / s.annulus_nodes as f64)
            };
            writeln!(
                f,
                "    {:>7.3} {:>6} {:>8} {:>8} {:>8} {:>8} {:>9}",
                s.z,
                s.nodes,
                s.nodes_reachable,
                pct(s.share),
                opt_m(s.r_min_reached),
                opt_m(s.r_max_reached),
                fill
            )?;
        }
        if c.holes.is_empty() {
            writeln!(
                f,
                "  holes                  none (no unreachable interior node among reachable neighbours)"
            )?;
        } else {
            writeln!(f, "  holes                  {}:", c.holes.len())?;
            for n in c.holes.iter().take(20) {
                writeln!(f, "    {}", node_line(n))?;
            }
            if c.holes.len() > 20 {
                writeln!(f, "    … and {} more", c.holes.len() - 20)?;
            }
        }
        if !c.worst_nodes.is_empty() {
            writeln!(
                f,
                "  worst nodes (index furthest below the neighbours' mean):"
            )?;
            for n in &c.worst_nodes {
                writeln!(f, "    {}", node_line(n))?;
            }
        }
        Ok(())
    }

    /// The β widths of the runs, with their histogram.
    fn write_beta_widths(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.coverage;
        let w = &c.beta_widths;
        match w.beta_step_deg {
            None => writeln!(f, "  β ranges               none (uniform scheme)")?,
            Some(step) => {
                writeln!(
                    f,
                    "  β ranges               {} runs over {} of {} (node, α) pairs; width mean {}°, median {}°, max {}° (Δβ = {step}°)",
                    w.runs,
                    w.alphas_with_runs,
                    w.alphas_total,
                    opt_deg(w.mean_width_deg),
                    opt_deg(w.median_width_deg),
                    opt_deg(w.max_width_deg),
                )?;
                let max = w.histogram.iter().map(|b| b.count).max().unwrap_or(0);
                for b in &w.histogram {
                    let line = format!(
                        "    {:>6.0}° {:>7}  {}",
                        b.width_deg,
                        b.count,
                        bar(b.count, max, 40)
                    );
                    writeln!(f, "{}", line.trim_end())?;
                }
            }
        }
        Ok(())
    }

    /// The forward kinematics check of the stored joint values.
    fn write_fk(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "\n== Forward kinematics of the stored q")?;
        match &self.fk.skipped {
            Some(reason) => writeln!(f, "  skipped: {reason}")?,
            None => writeln!(
                f,
                "  {} of {} reachable rows{}; largest error {:.2e} m, {:.2e} rad",
                self.fk.checked,
                self.fk.candidates,
                if self.fk.sampled {
                    " (seeded random sample)"
                } else {
                    ""
                },
                self.fk.max_pos_err,
                self.fk.max_rot_err
            )?,
        }
        Ok(())
    }

    /// The false-negative estimate.
    fn write_false_negatives(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let fnr = &self.false_negatives;
        writeln!(f, "\n== False negatives")?;
        match (&fnr.skipped, &fnr.estimate) {
            (Some(reason), _) => writeln!(f, "  skipped: {reason}")?,
            (None, None) => writeln!(f, "  no estimate")?,
            (None, Some(e)) => {
                if let Some(est) = &fnr.estimator {
                    writeln!(f, "  estimator              {}", est.detail)?;
                }
                writeln!(
                    f,
                    "  population             {} unreached rows that no bound rejected; {} sampled, stratified by status",
                    fnr.population, e.trials
                )?;
                let interval = if e.trials >= fnr.population {
                    "every row searched".to_owned()
                } else {
                    format!(
                        "95 % CI {} – {}, stratified Wilson, effective sample {:.0}",
                        pct(e.ci_low),
                        pct(e.ci_high),
                        e.effective_trials
                    )
                };
                writeln!(
                    f,
                    "  estimated reachable    {} = {} of the population ({interval})",
                    e.successes,
                    pct(e.share),
                )?;
                if let Some(r) = &fnr.recall {
                    writeln!(
                        f,
                        "  estimated recall       {:.3} (95 % CI {:.3} – {:.3}): {} reachable rows found, ≈ {:.0} missed",
                        r.recall, r.ci_low, r.ci_high, r.found, r.estimated_missed
                    )?;
                }
                writeln!(
                    f,
                    "    {:<16} {:>8} {:>8} {:>6}  share (95 % Wilson CI)",
                    "status", "rows", "sampled", "found"
                )?;
                for (status, s) in &fnr.by_status {
                    writeln!(
                        f,
                        "    {status:<16} {:>8} {:>8} {:>6}  {} ({} – {})",
                        s.population,
                        s.sampled,
                        s.found,
                        pct(s.share),
                        pct(s.ci_low),
                        pct(s.ci_high)
                    )?;
                }
                for b in [&fnr.out_of_reach, &fnr.rejected_at_tcp]
                    .into_iter()
                    .flatten()
                {
                    writeln!(
                        f,
                        "  bound check            {} of {} sampled rows rejected by {} (of {}) reachable (95 % CI {} – {})",
                        b.estimate.successes,
                        b.estimate.trials,
                        bound_words(b.bound),
                        b.population,
                        pct(b.estimate.ci_low),
                        pct(b.estimate.ci_high)
                    )?;
                }
                for row in fnr.found.iter().take(10) {
                    let how = match row.seed {
                        SeedKind::Analytic => "by a closed-form branch".to_owned(),
                        seed => format!(
                            "from a {} seed in {} iterations",
                            seed.as_str(),
                            row.iterations
                        ),
                    };
                    writeln!(
                        f,
                        "    node {}, orientation {} ({}): reached {how}, {:.1e} m, {:.1e} rad",
                        row.node_id, row.orient_id, row.status, row.pos_err, row.rot_err
                    )?;
                }
                if fnr.found.len() > 10 {
                    writeln!(f, "    … and {} more", fnr.found.len() - 10)?;
                }
                writeln!(f, "  took {:.1} s", fnr.elapsed_s)?;
            }
        }
        Ok(())
    }

    /// The thresholds and the verdict.
    fn write_verdict(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "\n== Verdict")?;
        let mut thresholds = String::new();
        for (name, t, cmp) in [
            ("min coverage", &self.thresholds.min_coverage, "≥"),
            (
                "max false negative",
                &self.thresholds.max_false_negative,
                "≤",
            ),
            ("min recall", &self.thresholds.min_recall, "≥"),
        ] {
            if let Some(t) = t {
                let _ = writeln!(
                    thresholds,
                    "  {name}: {} {cmp} {} {}",
                    t.value.map_or_else(|| "—".to_owned(), pct),
                    pct(t.limit),
                    if t.pass { "ok" } else { "NOT MET" }
                );
            }
        }
        f.write_str(&thresholds)?;
        writeln!(
            f,
            "  {} (exit code {}) in {:.1} s",
            self.verdict.as_str().to_uppercase().replace('_', " "),
            self.exit_code,
            self.elapsed_s
        )
    }
}

/// A bound's name in words.
pub(crate) fn bound_words(bound: &str) -> &'static str {
    match bound {
        "reach" => "the reach bounds",
        "tcp_checks" => "the checks at the TCP",
        _ => "a bound",
    }
}

fn opt_deg(v: Option<f64>) -> String {
    v.map_or_else(|| "—".to_owned(), |v| format!("{v:.0}"))
}

fn bar(n: u64, max: u64, width: usize) -> String {
    if max == 0 {
        return String::new();
    }
    let len = ((n as f64 / max as f64) * width as f64).round() as usize;
    "#".repeat(if n > 0 { len.max(1) } else { 0 })
}

fn node_line(n: &crate::coverage::NodeRef) -> String {
    format!(
        "node {:>6}  r {:.3} m, pan {:>6.1}°, tilt {:>5.1}°  at ({:.3}, {:.3}, {:.3})  index {:.3}, {} neighbours' mean {:.3}",
        n.node_id,
        n.r,
        n.pan_deg,
        n.tilt_deg,
        n.position[0],
        n.position[1],
        n.position[2],
        n.reachability_index,
        n.neighbours,
        n.neighbour_mean_index
    )
}
