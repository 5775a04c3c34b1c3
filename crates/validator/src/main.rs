//! `table-validate`: checks a grasp table's integrity and coverage (`docs/validation.md`).
//!
//! Exit codes: 0 every check passed; 1 the table is valid but below `--min-coverage` or above
//! `--max-false-negative`; 2 the table is invalid, stale or unreadable; 3 the run itself failed
//! (bad arguments, a robot directory that does not load, figures that cannot be written).

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;

use anyhow::Context;
use clap::Parser;
use graspmap_validator::{Error, NoProgress, Options, Progress, Report, validate, write_figures};
use indicatif::{ProgressBar, ProgressStyle};

/// Exit code of a run that could not be carried out.
const EXIT_FAILURE: u8 = 3;

/// Checks a grasp table: integrity (format, manifest, every stored solution re-checked by forward
/// kinematics) and coverage (reachable share, shells, height slices, holes, β ranges, and an
/// estimate of the false negatives). Exit codes: 0 pass, 1 below a threshold, 2 invalid, stale or
/// unreadable, 3 the run failed.
#[derive(Debug, Parser)]
#[command(name = "table-validate", version, about)]
struct Args {
    /// The table directory (`tables/<robot>/<table-id>`).
    table: PathBuf,
    /// Robot directory (robot.toml + URDF) to check the table against; default the manifest's
    /// `robot_dir`, if any. Without one, staleness, forward kinematics, collisions and the
    /// false-negative estimate are skipped.
    #[arg(long, value_name = "DIR")]
    robot: Option<PathBuf>,
    /// Re-check forward kinematics on a seeded random sample of N reachable rows instead of all.
    #[arg(long, value_name = "N")]
    sample: Option<usize>,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Rows marked unreachable (joint_limit, singular, not_converged) sampled for the
    /// false-negative estimate; 0 turns it off.
    #[arg(long, value_name = "N", default_value_t = 200)]
    fn_sample: usize,
    /// Rows marked out_of_reach sampled separately (a check of the reach bound).
    #[arg(long, value_name = "N", default_value_t = 0)]
    fn_sample_out_of_reach: usize,
    /// Random Levenberg–Marquardt starts per sampled row.
    #[arg(long, value_name = "N", default_value_t = 16)]
    fn_starts: usize,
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

fn run(args: &Args) -> anyhow::Result<Outcome> {
    if args.threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(args.threads)
            .build_global()
            .context("cannot start the worker threads")?;
    }
    let options = Options {
        robot: args.robot.clone(),
        seed: args.seed,
        fk_sample: args.sample,
        tol_pos: args.tol_pos,
        tol_rot: args.tol_rot,
        fn_sample: args.fn_sample,
        fn_sample_out_of_reach: args.fn_sample_out_of_reach,
        fn_starts: args.fn_starts,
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
    let report = match validate(&args.table, &options, progress) {
        Ok(r) => r,
        Err(e) if e.is_unreadable_table() => return Ok(Outcome::Unreadable(e)),
        Err(e) => {
            return Err(e).with_context(|| format!("cannot validate {}", args.table.display()));
        }
    };
    if let Some(dir) = &args.plot {
        write_figures(&report.coverage, dir, args.plot_height)
            .with_context(|| format!("cannot write the figures into {}", dir.display()))?;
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

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(a) => a,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_FAILURE } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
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
            eprintln!("error: the table is unreadable: {message}");
            let result = if args.json {
                let json = serde_json::json!({
                    "verdict": "unreadable",
                    "exit_code": 2,
                    "table": { "dir": args.table.display().to_string() },
                    "error": message,
                });
                print(&(serde_json::to_string_pretty(&json).expect("JSON") + "\n"))
            } else {
                Ok(())
            };
            result.map(|()| 2)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            return ExitCode::from(EXIT_FAILURE);
        }
    };
    match printed {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: cannot write the report: {e}");
            ExitCode::from(EXIT_FAILURE)
        }
    }
}
