//! `table-gen`: generate a grasp look-up table for a robot.
//!
//! Exit codes: 0 success (or an identical complete table kept), 1 a failure
//! while generating, 2 bad input (missing file, bad robot.toml field, unknown
//! preset or link); nothing is written for bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use graspmap_table::Shard;
use graspmap_table_gen::{
    GenError, Job, Outcome, Overrides, Progress, RobotSource, SolverSettings, presets, run,
};
use indicatif::{ProgressBar, ProgressStyle};

/// Generate a grasp look-up table: sample hand poses on a spherical grid
/// around the arm base, test each by RMRC from the home configuration (with
/// singularity recovery and a strategy ladder), and write a versioned Parquet
/// table to `OUT/ROBOT/TABLE_ID/`.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// Robot directory with robot.toml and its URDF.
    #[arg(long, conflicts_with = "urdf")]
    robot: Option<PathBuf>,
    /// A bare URDF (no robot.toml): needs --base-link and --tip-link.
    #[arg(long, requires_all = ["base_link", "tip_link"])]
    urdf: Option<PathBuf>,
    /// With --urdf: the arm's base link.
    #[arg(long)]
    base_link: Option<String>,
    /// With --urdf: the arm's tip link (the TCP is its frame).
    #[arg(long)]
    tip_link: Option<String>,
    /// Sampling preset: robot.toml's `[presets.NAME]`, else built-in coarse, paper or fine.
    #[arg(long, default_value = "coarse")]
    preset: String,
    /// Orientation scheme: paper (α about z_n, β about x_n) or uniform (SO(3) grid).
    #[arg(long)]
    scheme: Option<String>,
    /// Override the preset's radius step (m).
    #[arg(long)]
    r_step: Option<f64>,
    /// Override the preset's pan step (deg).
    #[arg(long)]
    pan_step: Option<f64>,
    /// Override the preset's tilt step (deg).
    #[arg(long)]
    tilt_step: Option<f64>,
    /// Override the α step (deg), paper scheme.
    #[arg(long)]
    alpha_step: Option<f64>,
    /// Override the β step (deg), paper scheme.
    #[arg(long)]
    beta_step: Option<f64>,
    /// Orientation count, uniform scheme.
    #[arg(long)]
    count: Option<u32>,
    /// Only the paper's straight line from home (with recovery), no strategy ladder.
    #[arg(long)]
    paper_only: bool,
    /// Run the solver on every target, also those outside the chain's reach
    /// shell (which no configuration reaches; they are `out_of_reach` otherwise).
    #[arg(long)]
    no_reach_shell: bool,
    /// Tables root directory.
    #[arg(long, default_value = "tables")]
    out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Run one deterministic share of the nodes, K of N (1-based).
    #[arg(long, default_value = "1/1")]
    shard: String,
    /// Continue from the checkpoints of an interrupted run.
    #[arg(long)]
    resume: bool,
    /// Replace an existing complete table with the same id.
    #[arg(long)]
    force: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Nodes per checkpointed wave.
    #[arg(long, default_value_t = 16, hide = true)]
    wave_nodes: u32,
    /// Stop after computing this many waves (tests of interrupted runs).
    #[arg(long, hide = true)]
    stop_after_waves: Option<u32>,
}

/// Bad input (exit 2) versus a failure while running (exit 1).
struct BadInput(anyhow::Error);

fn main() -> ExitCode {
    let args = Args::parse();
    match real_main(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(e)) => {
            eprintln!("table-gen: error: {:#}", e.0);
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            eprintln!("table-gen: error: {e:#}");
            ExitCode::from(1)
        }
    }
}

enum Failure {
    Input(BadInput),
    Run(anyhow::Error),
}

fn input<E: Into<anyhow::Error>>(e: E) -> Failure {
    Failure::Input(BadInput(e.into()))
}

fn real_main(args: Args) -> Result<(), Failure> {
    use std::fmt::Write as _;
    let mut report_text = String::new();
    let robot = match (&args.robot, &args.urdf) {
        (Some(dir), None) => RobotSource::from_dir(dir).map_err(input)?,
        (None, Some(urdf)) => RobotSource::from_urdf(
            urdf,
            args.base_link.as_deref().expect("clap requires it"),
            args.tip_link.as_deref().expect("clap requires it"),
        )
        .map_err(input)?,
        _ => return Err(input(anyhow::anyhow!("give --robot DIR or --urdf FILE"))),
    };
    for w in robot.model.warnings() {
        eprintln!("table-gen: warning: {}: {w}", robot.origin);
    }
    let shard: Shard = args
        .shard
        .parse()
        .with_context(|| format!("--shard {}", args.shard))
        .map_err(input)?;
    let overrides = Overrides {
        scheme: args.scheme.clone(),
        r_step: args.r_step,
        pan_step_deg: args.pan_step,
        tilt_step_deg: args.tilt_step,
        alpha_step_deg: args.alpha_step,
        beta_step_deg: args.beta_step,
        count: args.count,
    };
    let sampling = presets::resolve(&robot, &args.preset, &overrides).map_err(input)?;
    let solver = SolverSettings {
        ladder: !args.paper_only,
        reach_shell: !args.no_reach_shell,
        ..SolverSettings::for_model(&robot.model)
    };
    let job = Job {
        robot,
        sampling,
        solver,
        out: args.out.clone(),
        threads: args.threads,
        shard,
        resume: args.resume,
        force: args.force,
        wave_nodes: args.wave_nodes,
        stop_after_waves: args.stop_after_waves,
    };
    let range = job.shard.node_range(job.sampling.node_count() as u32);
    let total = u64::from(range.end - range.start) * job.sampling.orientation_count();
    if !args.quiet {
        eprintln!(
            "table-gen: {} — preset {}, {} nodes × {} orientations = {} poses{}",
            job.robot.name,
            args.preset,
            job.sampling.node_count(),
            job.sampling.orientation_count(),
            job.sampling.pose_count(),
            if shard.is_unsharded() {
                String::new()
            } else {
                format!(", shard {shard}: {total} poses")
            }
        );
    }
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let bar = ProgressBar::new(total);
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} poses  {per_sec}  {msg}  ETA {eta}")
                .expect("template"),
        );
        bar
    };
    let report = |p: Progress| {
        bar.set_position(p.done);
        if p.done > 0 {
            bar.set_message(format!(
                "{:.1}% reachable",
                100.0 * p.reachable as f64 / p.done as f64
            ));
        }
    };
    let outcome = run(&job, &report).map_err(|e| match e {
        GenError::Robot(_) | GenError::Urdf { .. } | GenError::UnknownPreset { .. } => input(e),
        other => Failure::Run(other.into()),
    })?;
    bar.finish_and_clear();
    match outcome {
        Outcome::Kept { dir } => {
            let _ = writeln!(
                report_text,
                "table-gen: {} is already complete; kept (use --force to regenerate)",
                dir.display()
            );
        }
        Outcome::Interrupted { waves } => {
            let _ = writeln!(
                report_text,
                "table-gen: stopped after {waves} waves; continue with --resume"
            );
        }
        Outcome::Written(s) => {
            let pct = |n: u64| 100.0 * n as f64 / s.rows.max(1) as f64;
            let _ = writeln!(report_text, "table-gen: wrote {}", s.dir.display());
            let _ = writeln!(
                report_text,
                "  rows {}  reachable {} ({:.1}%)  recovered {} ({:.1}%)",
                s.rows,
                s.reachable,
                pct(s.reachable),
                s.recovered,
                pct(s.recovered)
            );
            let _ = writeln!(
                report_text,
                "  wall {:.2} s  {:.0} poses/s  threads {}",
                s.wall_time_s,
                s.solved as f64 / s.wall_time_s.max(1e-9),
                s.threads
            );
            let strategies: Vec<String> = s
                .by_strategy
                .iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect();
            let _ = writeln!(report_text, "  strategies: {}", strategies.join(", "));
            let statuses: Vec<String> = s
                .by_status
                .iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect();
            let _ = writeln!(report_text, "  statuses: {}", statuses.join(", "));
            if !s.complete {
                let _ = writeln!(
                    report_text,
                    "  shard {} written; the table is complete when all shards are",
                    job.shard
                );
            }
        }
    }
    // A closed pipe (`table-gen ... | head`) is not an error.
    use std::io::Write as _;
    let _ = std::io::stdout().write_all(report_text.as_bytes());
    Ok(())
}
