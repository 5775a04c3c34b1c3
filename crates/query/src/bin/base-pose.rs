//! `base-pose`: select base poses for a pick, place or pick-and-place scene from a grasp table.
//!
//! Exit codes (the same meanings for every binary of the workspace):
//!
//! | code | meaning |
//! |---|---|
//! | 0 | a plan was found |
//! | 1 | a valid run whose answer is negative: nothing is feasible (the reason is printed) |
//! | 2 | bad input: arguments, robot, scene, or a table that is unreadable, invalid or stale |
//! | 3 | a failure while running: the plan could not be written (a full disk, an I/O error) |
//!
//! A closed pipe on stdout ends the run quietly with the code it would have had. Errors are
//! printed as `base-pose: error: ...` with their causes, naming the file and the field.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;
use graspmap_query::view::{self, ViewOptions, plan_view, planner_for};
use graspmap_query::{
    BaseTolerance, Clearances, FootprintSource, MobileRobot, Mode, Placement, Plan, Planner,
    QueryOptions, Scene, TableIndex, ToleranceReport, Weights,
};
use graspmap_view::View;

const EXIT_CODES: &str = "\
Exit codes:
  0  a plan was found
  1  the run was valid but no plan exists (the reason is printed)
  2  bad input: arguments, robot, scene, or a table that is unreadable, invalid or stale
     (made for another robot or from other robot files)
  3  a failure while running: the plan could not be written (a full disk, an I/O error)
A closed pipe on stdout ends the run quietly with the code it would have had.";

/// Select where a mobile manipulator's base should stand to pick and place an object, from a
/// grasp look-up table made by `table-gen`.
#[derive(Parser, Debug)]
#[command(name = "base-pose", version, after_help = EXIT_CODES)]
struct Args {
    /// The table directory (`<out>/<robot>/<table-id>`), or a directory holding exactly one.
    /// Repeat it with one table per arm of a robot with several (`[arms.NAME]` in robot.toml):
    /// each table is matched to its arm, and the plan uses the arm that serves best (the output
    /// names it).
    #[arg(long, required = true)]
    table: Vec<PathBuf>,
    /// Plan with this arm only (its name in robot.toml), of the arms whose tables are given.
    #[arg(long)]
    arm: Option<String>,
    /// The robot directory (robot.toml with a mobile section and optionally a gripper section).
    #[arg(long)]
    robot: PathBuf,
    /// The scene file (TOML, docs/scene-format.md).
    #[arg(long)]
    scene: PathBuf,
    /// Also return up to K − 1 ranked alternatives.
    #[arg(long, default_value_t = 1)]
    top: usize,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Skip the RMRC refinement and the arm collision check (no `q` in the output); implies
    /// --no-whole-body.
    #[arg(long)]
    no_refine: bool,
    /// Return the table's poses only, without refining them off the grid with the whole-body
    /// model (no `whole_body` in the output).
    #[arg(long)]
    no_whole_body: bool,
    /// Ranking weight of the drive distance (per m).
    #[arg(long, default_value_t = Weights::default().distance)]
    distance_weight: f64,
    /// Ranking weight of the feasible β width (per rad).
    #[arg(long, default_value_t = Weights::default().beta)]
    beta_weight: f64,
    /// Clearance between the footprint and the obstacles (m); the scene's `[margins]` table overrides it.
    #[arg(long, default_value_t = QueryOptions::default().footprint_margin)]
    footprint_margin: f64,
    /// Clearance between the arm's links and the obstacles (m); the scene's `[margins]` table overrides it.
    #[arg(long, default_value_t = QueryOptions::default().arm_margin)]
    arm_margin: f64,
    /// Clearance between the gripper and the obstacles other than the object's support (m); a
    /// scene's `[margins]` table overrides it.
    #[arg(long, default_value_t = QueryOptions::default().gripper_margin)]
    gripper_margin: f64,
    /// Base error to tolerate along and across the heading (± m); the scene's `[base_tolerance]` table
    /// overrides it.
    #[arg(long, default_value_t = QueryOptions::default().base_tolerance.xy)]
    base_tolerance_xy: f64,
    /// Base error to tolerate in yaw (± degrees); the scene's `[base_tolerance]` table overrides it.
    #[arg(long, default_value_t = QueryOptions::default().base_tolerance.yaw.to_degrees())]
    base_tolerance_yaw: f64,
    /// Take the base to stop exactly where it is sent: no base tolerance (the same as
    /// --base-tolerance-xy 0 --base-tolerance-yaw 0).
    #[arg(long, conflicts_with_all = ["base_tolerance_xy", "base_tolerance_yaw"])]
    no_base_tolerance: bool,
    /// Also report the largest base tolerance each returned pose holds (bisection).
    #[arg(long)]
    max_tolerance: bool,
    /// Hold the robot's torso lift at this joint value (m) instead of choosing it for each pose.
    #[arg(long, allow_hyphen_values = true)]
    torso: Option<f64>,
    /// Also write the plan in 3D as a glTF binary (`.glb`): the scene, the robot at each pose,
    /// the grasp frames, the start, the drive and the candidates weighed
    /// (`docs/analysis.md`, "3D views"). Written even when no plan is found.
    #[arg(long, value_name = "FILE")]
    glb: Option<PathBuf>,
    /// With --glb: leave the candidates out (their survey checks every candidate).
    #[arg(long, requires = "glb")]
    glb_no_candidates: bool,
}

/// Why a run failed: its input (exit code 2) or while running (3).
enum Failure {
    Input(anyhow::Error),
    Running(anyhow::Error),
}

fn main() -> ExitCode {
    // clap exits with 2 on a bad argument and 0 for --help and --version.
    let args = Args::parse();
    match run(&args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(Failure::Input(e)) => {
            eprintln!("base-pose: error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Running(e)) => {
            eprintln!("base-pose: error: {e:#}");
            ExitCode::from(3)
        }
    }
}

/// Loads the inputs and plans: the plan and, with --glb, its view (or why the view could not be
/// made), or an input error.
fn plan(args: &Args) -> Result<(Plan, Option<Result<View>>)> {
    let scene = Scene::from_file(&args.scene)?;
    let arms = MobileRobot::all_arms(&args.robot)?;
    if let Some(arm) = &args.arm
        && !arms.iter().any(|r| &r.arm == arm)
    {
        anyhow::bail!(
            "--arm {arm}: robot `{}` has the arms {}",
            arms[0].name,
            arms[0].arms.join(", ")
        );
    }
    let robot = &arms[0];
    if let FootprintSource::Collision { links } = &robot.footprint_source {
        let named = match links.len() {
            0..=6 => links.join(", "),
            n => format!("{} and {} more links", links[..5].join(", "), n - 5),
        };
        eprintln!(
            "base-pose: note: robot.toml gives no footprint; derived from the collision geometry \
             of {named} projected onto the floor ({} corners, {:.3} m from the base origin at \
             most)",
            robot.footprint.len(),
            robot.circumscribed_radius()
        );
    }
    // Each table with the arm it was made for (its settings digest), else the top-level arm,
    // against which a stale table is reported.
    let mut tables: Vec<(TableIndex, &MobileRobot)> = Vec::new();
    for table in &args.table {
        let dir = graspmap_query::find_table(table)?;
        let digest = TableIndex::settings_sha256(&dir)?;
        let arm = arms
            .iter()
            .find(|r| r.settings_sha256 == digest)
            .unwrap_or(robot);
        if args.arm.as_ref().is_some_and(|a| *a != arm.arm) {
            continue;
        }
        // (A table of no arm goes with the top-level one, whose planner reports it stale.)
        if arm.settings_sha256 == digest && tables.iter().any(|(_, r)| r.arm == arm.arm) {
            anyhow::bail!("two tables for the arm `{}`: give one per arm", arm.arm);
        }
        tables.push((TableIndex::load(&dir, arm.symmetry())?, arm));
    }
    if tables.is_empty() {
        anyhow::bail!(
            "--arm {}: no --table is that arm's",
            args.arm.as_deref().unwrap_or_default()
        );
    }
    let opts = QueryOptions {
        weights: Weights {
            distance: args.distance_weight,
            beta: args.beta_weight,
        },
        footprint_margin: args.footprint_margin,
        arm_margin: args.arm_margin,
        gripper_margin: args.gripper_margin,
        base_tolerance: if args.no_base_tolerance {
            BaseTolerance::NONE
        } else {
            BaseTolerance {
                xy: args.base_tolerance_xy,
                yaw: args.base_tolerance_yaw.to_radians(),
            }
        },
        max_tolerance: args.max_tolerance,
        top_k: args.top,
        refine: !args.no_refine,
        whole_body: !(args.no_refine || args.no_whole_body),
        torso: args.torso,
        ..QueryOptions::default()
    };
    // In the robot's order of its arms: of equal plans, the earlier arm's.
    tables.sort_by_key(|(_, arm)| robot.arms.iter().position(|a| *a == arm.arm));
    let planners = tables
        .iter()
        .map(|(index, arm)| Planner::new(index, arm, opts.clone()))
        .collect::<Result<Vec<_>, _>>()?;
    let plan = graspmap_query::plan_with_arms(&planners, &scene);
    let view = args.glb.as_ref().map(|_| {
        let planner = planner_for(&planners, &plan);
        let looks = view::looks(planner.robot());
        if let Some(note) = looks.summary() {
            eprintln!("base-pose: note: {note}");
        }
        let options = ViewOptions {
            candidates: !args.glb_no_candidates,
        };
        Ok(plan_view(planner, &scene, &plan, &looks, options)?)
    });
    Ok((plan, view))
}

/// Plans and writes the plan; whether one was found.
fn run(args: &Args) -> Result<bool, Failure> {
    let (plan, view) = plan(args).map_err(Failure::Input)?;
    if let (Some(path), Some(view)) = (&args.glb, view) {
        view.and_then(|v| Ok(v.write_glb(path)?))
            .with_context(|| format!("cannot write the 3D view {}", path.display()))
            .map_err(Failure::Running)?;
    }
    let found = plan.mode != Mode::None;
    let mut out = std::io::stdout().lock();
    let written = if args.json {
        let text = serde_json::to_string_pretty(&plan.to_json())
            .context("formatting the plan as JSON")
            .map_err(Failure::Running)?;
        writeln!(out, "{text}")
    } else {
        write_text(&mut out, &plan)
    }
    .and_then(|()| out.flush());
    match written {
        Ok(()) => Ok(found),
        // The reader has gone (`base-pose ... | head`): nothing is lost that it wanted.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(found),
        Err(e) => Err(Failure::Running(
            anyhow::Error::new(e).context("cannot write the plan to stdout"),
        )),
    }
}

/// One line of clearances and the base tolerance held.
fn write_safety(
    out: &mut dyn Write,
    c: &Clearances,
    t: Option<&ToleranceReport>,
) -> std::io::Result<()> {
    write!(out, "        clearance")?;
    for (what, c) in [
        ("arm", &c.arm),
        ("gripper", &c.gripper),
        ("footprint", &c.footprint),
    ] {
        if let Some(c) = c {
            write!(out, "  {what} {:.3} m ({})", c.distance, c.to)?;
        }
    }
    if let Some(t) = t {
        write!(
            out,
            "  holds ±{:.3} m ±{:.1}°",
            t.held.xy,
            t.held.yaw.to_degrees()
        )?;
        if let Some(m) = t.max {
            write!(out, " (at most ±{:.3} m ±{:.1}°)", m.xy, m.yaw.to_degrees())?;
        }
    }
    writeln!(out)
}

fn write_text(out: &mut impl Write, plan: &Plan) -> std::io::Result<()> {
    write!(
        out,
        "mode: {}  ({:.2} ms)",
        plan.mode.as_str(),
        plan.elapsed_ms
    )?;
    // A robot that names its arms: which one serves.
    if plan.arm != graspmap_robot::DEFAULT_ARM {
        write!(out, "  arm {}", plan.arm)?;
    }
    writeln!(out)?;
    if let Some(r) = &plan.reason {
        writeln!(out, "reason: {r}")?;
    }
    let show = |out: &mut dyn Write, p: &Placement| -> std::io::Result<()> {
        let b = p.base;
        write!(
            out,
            "  {:<5} base x {:.3} m  y {:.3} m  yaw {:.1}°  grasp {} turn {:.0}°",
            p.phase.as_str(),
            b.x,
            b.y,
            b.yaw.to_degrees(),
            p.grasp.0,
            p.grasp.1.to_degrees()
        )?;
        if let Some((lo, hi)) = p.beta_range {
            write!(out, "  β {:.0}°..{:.0}°", lo.to_degrees(), hi.to_degrees())?;
        }
        if let Some(d) = p.path_length {
            write!(out, "  drive {d:.2} m")?;
        }
        if let Some(t) = p.torso {
            write!(out, "  torso {t:.3} m")?;
        }
        writeln!(out)?;
        if let Some(q) = &p.q {
            let q: Vec<String> = q.iter().map(|v| format!("{v:.4}")).collect();
            writeln!(out, "        q [{}]", q.join(", "))?;
        }
        write_safety(out, &p.clearance, p.tolerance.as_ref())?;
        if let Some(w) = &p.whole_body {
            let b = w.base;
            write!(
                out,
                "        whole body: base x {:.3} m  y {:.3} m  yaw {:.1}°",
                b.x,
                b.y,
                b.yaw.to_degrees(),
            )?;
            if let Some(t) = w.torso {
                write!(out, "  torso {t:.3} m")?;
            }
            writeln!(out, "  {:.3} m nearer ({})", w.gain, w.stop.as_str())?;
            let q: Vec<String> = w.q.iter().map(|v| format!("{v:.4}")).collect();
            writeln!(out, "        q [{}]", q.join(", "))?;
            write_safety(out, &w.clearance, w.tolerance.as_ref())?;
        }
        Ok(())
    };
    for p in plan.pick.iter().chain(&plan.place) {
        show(out, p)?;
    }
    for (i, a) in plan.alternatives.iter().enumerate() {
        writeln!(out, "alternative {} (score {:.3}):", i + 1, a.total)?;
        show(out, &a.pick)?;
        if let Some(p) = &a.place {
            show(out, p)?;
        }
    }
    let s = plan.stats;
    writeln!(
        out,
        "searched {} grasps, {} candidates, {} feasible in the table, {} footprint and {} arm rejections",
        s.grasps, s.candidates, s.feasible, s.footprint_rejected, s.arm_rejected
    )
}
