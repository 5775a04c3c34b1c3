//! `table-gen`: generate a grasp look-up table for a robot.
//!
//! Exit codes (the same meanings for every graspmap binary):
//! 0 success (or an identical complete table kept);
//! 2 bad input — arguments, a robot directory, URDF, mesh or SRDF that does not load, an unknown
//!   preset, a home in collision — with nothing written;
//! 3 a failure while running: a file that cannot be written (a full disk), a checkpoint that
//!   cannot be read.
//! (1, a valid run with a negative answer, does not occur: every run that finishes writes a
//! table.) A closed standard output ends quietly.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use graspmap_kinematics::PackageResolver;
use graspmap_robot::{Robot, RobotDescription};
use graspmap_table::{RobotSource, Shard};
use graspmap_table_gen::{
    GenError, Job, Outcome, Overrides, Progress, SolverSettings, origin, pair_list, presets, run,
    unchecked_pairs_srdf,
};
use indicatif::{ProgressBar, ProgressStyle};

const EXIT_BAD_INPUT: u8 = 2;
const EXIT_FAILURE: u8 = 3;

/// Generate a grasp look-up table: sample hand poses on a spherical grid around the arm base, test
/// each by RMRC from the home configuration (with singularity recovery and a strategy ladder), and
/// write a versioned Parquet table to `OUT/ROBOT/TABLE_ID/`.
#[derive(Parser, Debug)]
#[command(
    version,
    about,
    after_help = "Collision geometry: URDF primitives, and collision meshes (STL, Collada, OBJ) \
bounded by their convex hulls. Link pairs on the same or adjacent bodies are never checked, nor \
the pairs of the SRDF (--srdf, or robot.toml `srdf`); without an SRDF, pairs in contact at every \
one of 1000 seeded configurations are not checked either, and are listed (--write-srdf writes them \
for review); with an SRDF, such pairs it does not disable are named in a warning (--write-srdf \
writes an SRDF that adds them).

With --urdf, the floor is the plane z = --floor-z of the base link frame (default 0: the base on \
the floor; -0.8 for an arm on a 0.8 m pedestal), and the TCP is the tip link frame. Home is \
--home, or else one chosen, scored by how many of 48 seeded sample targets its plain straight \
lines reach: the best free one of the SRDF's named states (group_state, wrapped by whole turns \
into the limits), else the best of each joint's zero clamped into its limits and a seeded search \
about it; which one was taken is said on stderr.

Exit codes: 0 success (or an identical table kept); 2 bad input (arguments, robot, URDF, mesh, \
SRDF, preset, a home in collision), nothing written; 3 a failure while running (I/O, a full disk)."
)]
struct Args {
    /// Robot directory with robot.toml and its URDF.
    #[arg(long, conflicts_with_all = ["urdf", "floor_z", "home"])]
    robot: Option<PathBuf>,
    /// With --robot: the arm to sweep, by its name in robot.toml (`arm`, or `[arms.NAME]`);
    /// default the top-level one. Its table goes to OUT/ROBOT-ARM/ for an arm of [arms.NAME].
    #[arg(long, requires = "robot")]
    arm: Option<String>,
    /// A bare URDF (no robot.toml): needs --base-link and --tip-link.
    #[arg(long, requires_all = ["base_link", "tip_link"])]
    urdf: Option<PathBuf>,
    /// With --urdf: the arm's base link.
    #[arg(long)]
    base_link: Option<String>,
    /// With --urdf: the arm's tip link (the TCP is its frame).
    #[arg(long)]
    tip_link: Option<String>,
    /// With --urdf: a MoveIt SRDF whose <disable_collisions> pairs are not checked.
    #[arg(long, value_name = "FILE", requires = "urdf")]
    srdf: Option<PathBuf>,
    /// A directory searched first for `package://NAME/...` mesh paths: a package itself, a
    /// directory holding NAME/, or one searched for its package.xml (repeatable; then
    /// ROS_PACKAGE_PATH and AMENT_PREFIX_PATH).
    #[arg(long, value_name = "DIR")]
    package_path: Vec<PathBuf>,
    /// With --urdf: height of the floor plane in the base link frame (m).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    floor_z: Option<f64>,
    /// With --urdf: the home configuration, comma-separated joint values (rad or m, chain order).
    #[arg(
        long,
        value_name = "Q,Q,...",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    home: Option<Vec<f64>>,
    /// Write the link pairs this run does not check (besides same and adjacent bodies) as an SRDF,
    /// for review; with an SRDF that leaves pairs in contact everywhere checked, those too, so that
    /// the file can replace it. Written even when the home is in collision.
    #[arg(long, value_name = "FILE")]
    write_srdf: Option<PathBuf>,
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
    /// Run the solver on every target, also those outside the chain's reach shell (which no
    /// configuration reaches; they are `out_of_reach` otherwise).
    #[arg(long)]
    no_reach_shell: bool,
    /// Run the solver on every target, also those whose wrist centre lies outside the map of
    /// where the joints before a spherical wrist can put it (which no configuration reaches;
    /// they are `out_of_reach` otherwise)
    #[arg(long)]
    no_wrist_map: bool,
    /// Build the wrist map at its coarse resolution (128 angle bins, cells of half its reach), as
    /// tables before the setting `wrist_map_fine` did: the same rows reached, fewer of the others
    /// `out_of_reach`
    #[arg(long, conflicts_with = "no_wrist_map")]
    coarse_wrist_map: bool,
    /// Run the ladder on every target the straight line misses, also those whose wrist centre
    /// the joints before a spherical wrist reach from none of the wrist test's starts (they get
    /// only the straight line otherwise)
    #[arg(long, conflicts_with = "paper_only")]
    no_wrist_probe: bool,
    /// Run the whole ladder after the wrist-centre test, instead of walking the self-motion of
    /// an arm with four joints before its spherical wrist and giving the targets its walks miss
    /// only the neighbour passes
    #[arg(long, conflicts_with = "paper_only")]
    no_self_motion: bool,
    /// Run a straight line from each extra home of the multi-home rung before polishing from
    /// it, as tables before the setting `home_lines` did (about a quarter more steps for the
    /// same rows, give or take a few)
    #[arg(long, conflicts_with = "paper_only")]
    home_lines: bool,
    /// Choose the joints a Levenberg–Marquardt polish holds at their limits afresh in each
    /// iteration, from the step that moves every joint, as tables before the setting
    /// `lm_warm_holds` did (a second solve in each iteration a joint rests on its limit, for
    /// the same rows, give or take a few)
    #[arg(long, conflicts_with = "paper_only")]
    lm_fresh_holds: bool,
    /// Start configurations of the ladder's multi-home rung besides the home [default: 6].
    /// Each target no cheaper rung reaches runs a Levenberg–Marquardt polish from every one
    /// (and a straight line first with --home-lines): fewer sweep faster and reach fewer rows
    /// (docs/benchmarks.md, "What the ladder's rungs cost and find")
    #[arg(long, value_name = "N", conflicts_with = "paper_only",
          value_parser = clap::value_parser!(u32).range(0..=32))]
    extra_homes: Option<u32>,
    /// Solutions of a node tried as Levenberg–Marquardt seeds for each of its orientations the
    /// other rungs miss [default: 6, 12 for an arm of more than six joints]; 0 turns the rung off
    #[arg(long, value_name = "N", conflicts_with = "paper_only",
          value_parser = clap::value_parser!(u32).range(0..=64))]
    node_seeds: Option<u32>,
    /// A Levenberg–Marquardt polish gives up after this many iterations in a row without a 1 %
    /// gain [default: 8]; 0 runs every polish to its 60 iterations
    #[arg(long, value_name = "N", conflicts_with = "paper_only",
          value_parser = clap::value_parser!(u32).range(0..=60))]
    lm_stall: Option<u32>,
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

/// A failure, with the exit code it maps to.
enum Failure {
    /// Bad input (exit 2).
    Input(anyhow::Error),
    /// A failure while running (exit 3).
    Run(anyhow::Error),
}

fn input<E: Into<anyhow::Error>>(e: E) -> Failure {
    Failure::Input(e.into())
}

impl From<GenError> for Failure {
    fn from(e: GenError) -> Failure {
        if e.is_bad_input() {
            Failure::Input(e.into())
        } else {
            Failure::Run(e.into())
        }
    }
}

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(a) => a,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let (code, e) = match real_main(args) {
        Ok(()) => return ExitCode::SUCCESS,
        Err(Failure::Input(e)) => (EXIT_BAD_INPUT, e),
        Err(Failure::Run(e)) => (EXIT_FAILURE, e),
    };
    // A closed pipe (`table-gen ... | head`) is how the reader says it has read enough.
    if is_broken_pipe(&e) {
        return ExitCode::SUCCESS;
    }
    eprintln!("table-gen: error: {e:#}");
    ExitCode::from(code)
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Loads the robot of `--robot` or `--urdf`.
fn load_robot(args: &Args) -> Result<Robot, Failure> {
    let resolver =
        PackageResolver::from_env().with_package_paths(args.package_path.iter().cloned());
    let source = match (&args.robot, &args.urdf) {
        (Some(dir), None) if args.arm.is_some() => {
            let arm = args.arm.as_deref().expect("checked");
            return RobotDescription::from_dir(dir)
                .and_then(|d| d.with_arm(arm))
                .and_then(|d| Robot::from_description_with(d, &resolver))
                .map_err(|e| input(GenError::Robot(e)));
        }
        (Some(dir), None) => RobotSource::Dir { dir: dir.clone() },
        (None, Some(urdf)) => RobotSource::Urdf {
            urdf: urdf.clone(),
            base_link: args.base_link.clone().expect("clap requires it"),
            tip_link: args.tip_link.clone().expect("clap requires it"),
            srdf: args.srdf.clone(),
            package_paths: args.package_path.clone(),
            floor_z: args.floor_z.unwrap_or(0.0),
            home: args.home.clone(),
        },
        _ => return Err(input(anyhow::anyhow!("give --robot DIR or --urdf FILE"))),
    };
    Robot::from_source_with(&source, &resolver).map_err(|e| input(GenError::Robot(e)))
}

fn real_main(args: Args) -> Result<(), Failure> {
    let robot = load_robot(&args)?;
    report_robot(&robot, args.quiet);
    let job = job_of(&args, robot)?;
    // The SRDF asked for is written even when the home is in collision: it is how a pair in
    // contact everywhere that the given SRDF leaves checked gets disabled.
    if let Some(path) = &args.write_srdf {
        graspmap_table::write::write_atomic(path, unchecked_pairs_srdf(&job.robot).as_bytes())
            .with_context(|| format!("--write-srdf {}", path.display()))
            .map_err(Failure::Run)?;
    }
    job.check()?;
    // The input is good: from here on, the table's files are written.
    let range = job.shard.node_range(job.sampling.node_count() as u32);
    let total = u64::from(range.end - range.start) * job.sampling.orientation_count();
    if !args.quiet {
        eprintln!(
            "table-gen: {} — preset {}, {} nodes × {} orientations = {} poses{}",
            job.robot.config.name,
            args.preset,
            job.sampling.node_count(),
            job.sampling.orientation_count(),
            job.sampling.pose_count(),
            if job.shard.is_unsharded() {
                String::new()
            } else {
                format!(", shard {}: {total} poses", job.shard)
            }
        );
    }
    let bar = progress_bar(args.quiet, total);
    let report = |p: Progress| {
        bar.set_position(p.done);
        if p.done > 0 {
            bar.set_message(format!(
                "{:.1}% reachable",
                100.0 * p.reachable as f64 / p.done as f64
            ));
        }
    };
    let outcome = run(&job, &report)?;
    bar.finish_and_clear();
    let text = summary(&outcome, job.shard);
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
        .context("cannot write the summary to stdout")
        .map_err(Failure::Run)
}

/// The loader's warnings, the pairs in contact everywhere (left unchecked, or checked because
/// the SRDF does not disable them), and the home chosen when none was given.
fn report_robot(robot: &Robot, quiet: bool) {
    // Joints off the chain held at robot.toml's `fixed_joints` are as asked; those held at
    // their default are said in one line, the rest of the warnings one by one.
    let mut defaults = Vec::new();
    for w in robot.arm.warnings() {
        match w {
            graspmap_kinematics::Warning::FixedBranch { joint, .. }
                if robot.config.fixed_joints.contains_key(joint) => {}
            graspmap_kinematics::Warning::FixedBranch { joint, value } => {
                defaults.push(format!("`{joint}` at {value}"));
            }
            w => eprintln!("table-gen: warning: {}: {w}", origin(robot)),
        }
    }
    if !defaults.is_empty() {
        eprintln!(
            "table-gen: warning: {}: {} joint{} off the chain held at their default (0 clamped \
             into the limits, or following the joint they mimic; robot.toml `fixed_joints` sets \
             them), the links below attached rigidly: {}",
            origin(robot),
            defaults.len(),
            if defaults.len() == 1 { "" } else { "s" },
            defaults.join(", ")
        );
    }
    if !robot.auto_disabled.is_empty() && !quiet {
        eprintln!(
            "table-gen: not checked, in contact at every one of {} sampled configurations: {}",
            graspmap_robot::AUTO_DISABLE_SAMPLES,
            pair_list(&robot.auto_disabled)
        );
    }
    if !robot.srdf_skipped.is_empty() {
        eprintln!(
            "table-gen: warning: {}: the SRDF's pairs with links the URDF does not have are left \
             out (collision.srdf_unknown_links = \"skip\"): {}",
            origin(robot),
            robot.srdf_skipped.join(", ")
        );
    }
    if !robot.srdf_misses.is_empty() {
        eprintln!(
            "table-gen: warning: {}: the SRDF does not disable {}, in contact at every one of {} \
             sampled configurations, so every configuration collides; `--write-srdf FILE` writes \
             an SRDF that adds them, for review",
            origin(robot),
            pair_list(&robot.srdf_misses),
            graspmap_robot::AUTO_DISABLE_SAMPLES
        );
    }
    // Said even with --quiet: a choice the user did not make, which shapes the table.
    if let Some(choice) = &robot.home_choice {
        for passed in &choice.passed_over {
            eprintln!("table-gen: named state {passed}: not taken as home");
        }
        eprintln!(
            "table-gen: no --home given: home {:?} (manipulability {:.3}; straight lines from \
             it reach {} of {} sample targets) is {}",
            choice.q,
            choice.manipulability,
            choice.straight_lines,
            graspmap_robot::HOME_SCORE_TARGETS,
            choice.source
        );
    }
}

/// The job the arguments describe for `robot`: its shard, sampling (the preset with the
/// overrides) and solver settings.
fn job_of(args: &Args, robot: Robot) -> Result<Job, Failure> {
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
    let sampling = presets::resolve(&robot, &args.preset, &overrides)?;
    let defaults = SolverSettings::for_model(&robot.arm);
    let solver = SolverSettings {
        ladder: !args.paper_only,
        reach_shell: !args.no_reach_shell,
        wrist_map: !args.no_wrist_map,
        wrist_map_fine: !args.coarse_wrist_map,
        wrist_probe: !args.no_wrist_probe,
        self_motion: !args.no_self_motion,
        home_lines: args.home_lines,
        lm_warm_holds: !args.lm_fresh_holds,
        extra_homes: args.extra_homes.unwrap_or(defaults.extra_homes),
        node_seeds: args.node_seeds.unwrap_or(defaults.node_seeds),
        lm_stall: args.lm_stall.unwrap_or(defaults.lm_stall),
        ..defaults
    };
    Ok(Job {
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
    })
}

/// The progress bar of `total` poses (hidden when quiet).
fn progress_bar(quiet: bool, total: u64) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} poses  {per_sec}  {msg}  ETA {eta}")
            .expect("template"),
    );
    bar
}

/// What a run printed on stdout: the table written (rows, reachable share, speed, strategies,
/// statuses), kept, or interrupted.
fn summary(outcome: &Outcome, shard: Shard) -> String {
    use std::fmt::Write as _;
    let mut text = String::new();
    match outcome {
        Outcome::Kept { dir } => {
            let _ = writeln!(
                text,
                "table-gen: {} is already complete; kept (use --force to regenerate)",
                dir.display()
            );
        }
        Outcome::Interrupted { waves } => {
            let _ = writeln!(
                text,
                "table-gen: stopped after {waves} waves; continue with --resume"
            );
        }
        Outcome::Written(s) => {
            let pct = |n: u64| 100.0 * n as f64 / s.rows.max(1) as f64;
            let _ = writeln!(text, "table-gen: wrote {}", s.dir.display());
            let _ = writeln!(
                text,
                "  rows {}  reachable {} ({:.1}%)  recovered {} ({:.1}%)",
                s.rows,
                s.reachable,
                pct(s.reachable),
                s.recovered,
                pct(s.recovered)
            );
            let _ = writeln!(
                text,
                "  wall {:.2} s  {:.0} poses/s  threads {}",
                s.wall_time_s,
                s.solved as f64 / s.wall_time_s.max(1e-9),
                s.threads
            );
            let join = |m: &std::collections::BTreeMap<String, u64>| {
                m.iter()
                    .map(|(k, v)| format!("{k} {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let _ = writeln!(text, "  strategies: {}", join(&s.by_strategy));
            let _ = writeln!(text, "  statuses: {}", join(&s.by_status));
            if !s.manifest.auto_disabled_pairs.is_empty() {
                let pairs: Vec<String> = s
                    .manifest
                    .auto_disabled_pairs
                    .iter()
                    .map(|[a, b]| format!("{a}–{b}"))
                    .collect();
                let _ = writeln!(
                    text,
                    "  not checked (always in contact): {}",
                    pairs.join(", ")
                );
            }
            if !s.complete {
                let _ = writeln!(
                    text,
                    "  shard {} written; the table is complete when all shards are",
                    shard
                );
            }
        }
    }
    text
}
