//! `table-validate`: checks a grasp table's integrity and coverage (`docs/validation.md`).
//!
//! Exit codes, shared by the workspace's binaries:
//!
//! * 0 — success: every check passed, every threshold given is met;
//! * 1 — a valid run whose answer is negative: the table is valid and fresh but below
//!   `--min-coverage` or `--min-recall`, or above `--max-false-negative`;
//! * 2 — bad input: the arguments (clap's usage errors, settings out of range), the robot
//!   directory (does not load), or the table (unreadable, invalid or stale);
//! * 3 — a failure while running: the worker threads do not start, the report or the figures
//!   cannot be written (I/O, a full disk).
//!
//! A closed stdout (`| head`) ends the run quietly with the code it had; other errors are
//! printed as `table-validate: error: ...` with their causes, naming the file and field.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;

use anyhow::Context;
use clap::Parser;
use graspmap_validator::{
    Error, EstimatorChoice, NoProgress, Options, Progress, Report, TableViewOptions, table_view,
    validate_with_robot, write_figures,
};
use indicatif::{ProgressBar, ProgressStyle};

/// Exit code for bad input: arguments, robot directory, an unreadable, invalid or stale table.
const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a run that failed while running (I/O).
const EXIT_FAILURE: u8 = 3;

/// The exit codes, for `--help`.
const EXIT_CODES: &str = "\
Exit codes:
  0  every check passed and every threshold given is met
  1  the table is valid and fresh but a threshold is not met (--min-coverage, --min-recall,
     --max-false-negative)
  2  bad input: arguments, a robot directory that does not load, or a table that is
     unreadable, invalid or stale
  3  a failure while running: the worker threads, the report or the figures cannot be
     started or written (I/O, a full disk)";

/// Checks a grasp table: integrity (format, manifest, every stored solution re-checked by forward
/// kinematics) and coverage (reachable share, shells, height slices, holes, β ranges, and an
/// estimate of the false negatives).
#[derive(Debug, Parser)]
#[command(name = "table-validate", version, about, after_help = EXIT_CODES)]
struct Args {
    /// The table directory (`tables/<robot>/<table-id>`).
    table: PathBuf,
    /// Robot directory (robot.toml + URDF) to check the table against; default the robot the
    /// table's manifest records (its directory, or the bare URDF with the settings table-gen was
    /// given). Without one, staleness, forward kinematics, collisions and the false-negative
    /// estimate are skipped.
    #[arg(long, value_name = "DIR")]
    robot: Option<PathBuf>,
    /// A directory searched first for `package://NAME/...` mesh paths (repeatable; then
    /// ROS_PACKAGE_PATH and AMENT_PREFIX_PATH).
    #[arg(long, value_name = "DIR")]
    package_path: Vec<PathBuf>,
    /// Re-check forward kinematics on a seeded random sample of N reachable rows instead of all.
    #[arg(long, value_name = "N")]
    sample: Option<usize>,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Rows sampled for the false-negative estimate among the unreached rows that no bound
    /// rejected, stratified by status; 0 turns it off.
    #[arg(long, value_name = "N", default_value_t = Options::default().fn_sample)]
    fn_sample: usize,
    /// Rows marked out_of_reach sampled separately (a check of the reach bounds).
    #[arg(long, value_name = "N", default_value_t = Options::default().fn_sample_out_of_reach)]
    fn_sample_out_of_reach: usize,
    /// Rows rejected at the TCP without solving (floor_collision or self_collision with
    /// steps = 0) sampled separately (a check of those checks).
    #[arg(long, value_name = "N", default_value_t = Options::default().fn_sample_rejected)]
    fn_sample_rejected: usize,
    /// The false-negative estimator: auto (the closed form where the arm has one, else the
    /// global search), analytic, global.
    #[arg(long, value_name = "NAME", default_value = "auto")]
    fn_estimator: EstimatorChoice,
    /// Uniform random starts per sampled row of the global search.
    #[arg(long, value_name = "N", default_value_t = Options::default().fn_starts)]
    fn_starts: usize,
    /// Seeds per sampled row from the global search's bank of FK samples.
    #[arg(long, value_name = "N", default_value_t = Options::default().fn_bank_seeds)]
    fn_bank_seeds: usize,
    /// Configurations drawn for the global search's bank.
    #[arg(long, value_name = "N", default_value_t = Options::default().fn_bank)]
    fn_bank: usize,
    /// Position tolerance (m); default the table's solver settings.
    #[arg(long, value_name = "M")]
    tol_pos: Option<f64>,
    /// Rotation tolerance (rad); default the table's solver settings.
    #[arg(long, value_name = "RAD")]
    tol_rot: Option<f64>,
    /// Thickness of the height slices (m); default the grid's radius step.
    #[arg(long, value_name = "M")]
    slice_height: Option<f64>,
    /// Fail (exit 1) when the share of reachable poses is below this (0 … 1).
    #[arg(long, value_name = "SHARE")]
    min_coverage: Option<f64>,
    /// Fail (exit 1) when the estimated false-negative share is above this (0 … 1).
    #[arg(long, value_name = "SHARE")]
    max_false_negative: Option<f64>,
    /// Fail (exit 1) when the estimated recall (reachable rows found over those plus the
    /// estimated missed) is below this (0 … 1).
    #[arg(long, value_name = "SHARE")]
    min_recall: Option<f64>,
    /// Print the report as JSON (docs/validation.md lists the fields).
    #[arg(long)]
    json: bool,
    /// Write PNG figures into DIR.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Height (m, arm base frame) of the top-view figure; default the slice with the most
    /// reached nodes.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    plot_height: Option<f64>,
    /// Write the table in 3D as a glTF binary (`.glb`): the robot at home and the nodes coloured
    /// by their reachability index (`docs/analysis.md`, "3D views").
    #[arg(long, value_name = "FILE")]
    glb: Option<PathBuf>,
    /// With --glb: also one point per reachable pose, off its node along its approach direction.
    #[arg(long, requires = "glb")]
    glb_poses: bool,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// No progress bars.
    #[arg(long, short)]
    quiet: bool,
}

/// An indicatif bar per stage, on stderr.
struct Bar(Mutex<Option<ProgressBar>>);

impl Progress for Bar {
    fn start(&self, name: &str, total: u64) {
        let bar = ProgressBar::new(total).with_style(
            ProgressStyle::with_template("{msg:>16} [{bar:40}] {pos}/{len} ({eta})")
                .expect("the template is valid")
                .progress_chars("=> "),
        );
        bar.set_message(name.to_owned());
        *self.0.lock().expect("not poisoned") = Some(bar);
    }

    fn advance(&self, n: u64) {
        if let Some(bar) = &*self.0.lock().expect("not poisoned") {
            bar.inc(n);
        }
    }

    fn finish(&self) {
        if let Some(bar) = self.0.lock().expect("not poisoned").take() {
            bar.finish_and_clear();
        }
    }
}

/// What a run ends with.
enum Outcome {
    Report(Box<Report>),
    /// The table could not be opened: unreadable.
    Unreadable(Error),
}

/// Why a run ended without a report.
enum Failure {
    /// Bad arguments or a robot directory that does not load (exit code 2).
    BadInput(anyhow::Error),
    /// A failure while running (exit code 3).
    Run(anyhow::Error),
}

fn run(args: &Args) -> Result<Outcome, Failure> {
    if args.threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(args.threads)
            .build_global()
            .context("cannot start the worker threads")
            .map_err(Failure::Run)?;
    }
    let options = Options {
        robot: args.robot.clone(),
        package_paths: args.package_path.clone(),
        seed: args.seed,
        fk_sample: args.sample,
        tol_pos: args.tol_pos,
        tol_rot: args.tol_rot,
        fn_sample: args.fn_sample,
        fn_sample_out_of_reach: args.fn_sample_out_of_reach,
        fn_sample_rejected: args.fn_sample_rejected,
        fn_estimator: args.fn_estimator,
        fn_starts: args.fn_starts,
        fn_bank_seeds: args.fn_bank_seeds,
        fn_bank: args.fn_bank,
        slice_height: args.slice_height,
        min_coverage: args.min_coverage,
        max_false_negative: args.max_false_negative,
        min_recall: args.min_recall,
        ..Options::default()
    };
    let bar = Bar(Mutex::new(None));
    let progress: &dyn Progress = if args.quiet || !std::io::stderr().is_terminal() {
        &NoProgress
    } else {
        &bar
    };
    let (report, robot) = match validate_with_robot(&args.table, &options, progress) {
        Ok(r) => r,
        Err(e) if e.is_unreadable_table() => return Ok(Outcome::Unreadable(e)),
        Err(e) => {
            let bad_input = e.is_bad_input();
            let e =
                anyhow::Error::new(e).context(format!("cannot validate {}", args.table.display()));
            return Err(if bad_input {
                Failure::BadInput(e)
            } else {
                Failure::Run(e)
            });
        }
    };
    if let Some(dir) = &args.plot {
        write_figures(&report.coverage, dir, args.plot_height)
            .with_context(|| format!("cannot write the figures into {}", dir.display()))
            .map_err(Failure::Run)?;
    }
    if let Some(path) = &args.glb {
        let view_options = TableViewOptions {
            poses: args.glb_poses,
        };
        let view = table_view(&args.table, robot.as_ref(), view_options, path)
            .map_err(|e| Failure::Run(e.into()))?;
        view.write_glb(path)
            .with_context(|| format!("cannot write the 3D view {}", path.display()))
            .map_err(Failure::Run)?;
    }
    Ok(Outcome::Report(Box::new(report)))
}

/// Writes to stdout; a closed pipe (`| head`) is not an error.
fn print(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}

/// Prints an error and its causes on stderr.
fn print_error(e: &anyhow::Error) {
    eprintln!("table-validate: error: {e:#}");
}

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(a) => a,
        Err(e) => {
            // Usage errors exit 2, --help and --version 0; a closed pipe is not an error.
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { EXIT_BAD_INPUT } else { 0 });
        }
    };
    let printed = match run(&args) {
        Ok(Outcome::Report(report)) => {
            let text = if args.json {
                serde_json::to_string_pretty(&report).expect("reports serialize") + "\n"
            } else {
                report.to_string()
            };
            print(&text).map(|()| report.exit_code)
        }
        Ok(Outcome::Unreadable(e)) => {
            let message = format!("{:#}", anyhow::Error::new(e));
            eprintln!("table-validate: error: the table is unreadable: {message}");
            let result = if args.json {
                let json = serde_json::json!({
                    "verdict": "unreadable",
                    "exit_code": EXIT_BAD_INPUT,
                    "table": { "dir": args.table.display().to_string() },
                    "error": message,
                });
                print(&(serde_json::to_string_pretty(&json).expect("JSON") + "\n"))
            } else {
                Ok(())
            };
            result.map(|()| EXIT_BAD_INPUT)
        }
        Err(Failure::BadInput(e)) => {
            print_error(&e);
            return ExitCode::from(EXIT_BAD_INPUT);
        }
        Err(Failure::Run(e)) => {
            print_error(&e);
            return ExitCode::from(EXIT_FAILURE);
        }
    };
    match printed {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            print_error(&anyhow::Error::new(e).context("cannot write the report to stdout"));
            ExitCode::from(EXIT_FAILURE)
        }
    }
}
