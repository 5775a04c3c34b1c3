//! The library on fresh and altered copies of the fixture table.

use std::collections::BTreeMap;

use graspmap_robot::Robot;
use graspmap_table::{GraspRow, Status};
use graspmap_validator::coverage::neighbours;
use graspmap_validator::{CheckStatus, Error, IssueKind, NoProgress, Options, Verdict, validate};

use crate::support::{fixture, fresh, robot_dir, write_table};

fn with_robot() -> Options {
    Options {
        robot: Some(robot_dir()),
        ..Options::default()
    }
}

/// A reachable row turned into a false negative: the solver "gave up" on it.
pub fn plant_false_negative(row: &mut GraspRow) {
    assert!(row.reachable());
    row.status = Status::NotConverged;
    row.strategy = None;
    row.q = None;
    row.manipulability = None;
    row.pos_err = Some(0.02);
    row.rot_err = Some(0.1);
}

#[test]
fn a_fresh_coarse_table_passes_with_figures_counted_from_its_rows() {
    let fx = fixture();
    let (_tmp, dir) = fresh(1);
    let report = validate(&dir, &with_robot(), &NoProgress).unwrap();
    assert_eq!(report.verdict, Verdict::Pass, "{report}");
    assert_eq!(report.exit_code, 0);
    assert!(report.issues.is_empty(), "{:?}", report.issues);
    for check in &report.checks {
        assert_eq!(check.status, CheckStatus::Pass, "{check:?}");
    }
    assert!(report.robot.as_ref().is_some_and(|r| !r.stale));
    assert_eq!(report.tolerance.source, "solver settings");

    // Independent counts from the swept rows.
    let rows = &fx.rows;
    let reachable = rows.iter().filter(|r| r.reachable()).count() as u64;
    assert!(reachable > 100 && reachable < rows.len() as u64);
    let c = &report.coverage;
    assert_eq!(c.rows, rows.len() as u64);
    assert_eq!(c.reachable, reachable);
    assert_eq!(c.pose_share, reachable as f64 / rows.len() as f64);
    let mut by_status: BTreeMap<String, u64> = BTreeMap::new();
    for r in rows {
        *by_status.entry(r.status.as_str().to_owned()).or_default() += 1;
    }
    assert_eq!(c.by_status, by_status);
    for shell in &c.shells {
        let of_shell = |r: &&GraspRow| (r.r - shell.r).abs() < 1e-9;
        assert_eq!(shell.rows, rows.iter().filter(of_shell).count() as u64);
        assert_eq!(
            shell.reachable,
            rows.iter()
                .filter(of_shell)
                .filter(|r| r.reachable())
                .count() as u64
        );
    }
    // Per height slice, ρ_max is the largest horizontal distance of a reached node in it.
    for s in &c.slices {
        let rho = rows
            .iter()
            .filter(|r| r.reachable() && r.position[2] >= s.z_min && r.position[2] < s.z_max)
            .map(|r| r.position[0].hypot(r.position[1]))
            .reduce(f64::max);
        assert_eq!(s.r_max_reached, rho, "slice at z = {}", s.z);
    }
    // Every stored q was re-checked, within tolerance.
    assert_eq!(report.fk.checked, reachable);
    assert!(!report.fk.sampled);
    assert!(report.fk.max_pos_err <= 1e-4 && report.fk.max_rot_err <= 1e-3);
    // The false-negative estimate sampled every unreached row that no bound rejected (the
    // fixture's sweep rejects only by the reach bound).
    let fnr = &report.false_negatives;
    let eligible = rows
        .iter()
        .filter(|r| !r.reachable() && r.status != Status::OutOfReach)
        .count() as u64;
    assert!(fnr.ran);
    assert_eq!(fnr.population, eligible);
    assert!(fnr.by_status["floor_collision"].population > 0);
    let e = fnr.estimate.unwrap();
    assert_eq!(e.trials, 1000.min(eligible));
    assert_eq!(
        e.successes,
        fnr.found
            .iter()
            .filter(|f| f.status != "out_of_reach")
            .count() as u64
    );
    assert!(e.ci_low <= e.share && e.share <= e.ci_high);
    let r = fnr.recall.unwrap();
    assert!(r.ci_low <= r.recall && r.recall <= r.ci_high && r.ci_high <= 1.0);
    // β widths come from beta_ranges.parquet: 6 β samples of 30°.
    assert_eq!(c.beta_widths.beta_step_deg, Some(30.0));
    assert_eq!(c.beta_widths.histogram.len(), 6);
    assert!(c.beta_widths.runs > 0);
}

/// The contract between the generator and the validator: a table written by `table-gen`'s
/// library (full strategy ladder) passes every check, against the same robot directory.
#[test]
fn a_table_gen_table_passes() {
    use graspmap_table_gen::{Job, Outcome, SolverSettings, run};
    let fx = fixture();
    let out = tempfile::tempdir().unwrap();
    let robot = Robot::from_dir(robot_dir()).unwrap();
    let solver = SolverSettings::for_model(&robot.arm);
    let job = Job {
        robot,
        sampling: fx.sampling.clone(),
        solver,
        out: out.path().to_path_buf(),
        threads: 0,
        shard: graspmap_table::Shard::UNSHARDED,
        resume: false,
        force: false,
        wave_nodes: 32,
        stop_after_waves: None,
    };
    let Outcome::Written(summary) = run(&job, &|_| {}).unwrap() else {
        panic!("a fresh run writes a table");
    };
    let report = validate(&summary.dir, &with_robot(), &NoProgress).unwrap();
    assert_eq!(report.verdict, Verdict::Pass, "{report}");
    assert_eq!(report.coverage.reachable, summary.reachable);
    assert_eq!(report.fk.checked, summary.reachable);
    assert_eq!(
        report.table.generator_version,
        format!("graspmap-table-gen {}", env!("CARGO_PKG_VERSION"))
    );
    // The ladder reaches at least what plain RMRC from home with an LM polish reaches.
    let fixture_reachable = fx.rows.iter().filter(|r| r.reachable()).count() as u64;
    assert!(
        summary.reachable >= fixture_reachable,
        "{} < {fixture_reachable}",
        summary.reachable
    );
}

#[test]
fn a_sharded_table_passes_with_the_figures_of_the_unsharded_one() {
    let (_a, one) = fresh(1);
    let (_b, three) = fresh(3);
    let r1 = validate(&one, &with_robot(), &NoProgress).unwrap();
    let r3 = validate(&three, &with_robot(), &NoProgress).unwrap();
    assert_eq!(r3.verdict, Verdict::Pass, "{r3}");
    assert_eq!(r3.table.shard_count, 3);
    assert_eq!(r1.coverage, r3.coverage);
    assert_eq!(r1.false_negatives.found, r3.false_negatives.found);
    assert_eq!(r1.false_negatives.estimate, r3.false_negatives.estimate);
}

#[test]
fn fk_sample_checks_exactly_the_sample_size() {
    let (_tmp, dir) = fresh(1);
    let options = Options {
        fk_sample: Some(50),
        fn_sample: 0,
        ..with_robot()
    };
    let report = validate(&dir, &options, &NoProgress).unwrap();
    assert_eq!(report.verdict, Verdict::Pass);
    assert_eq!(report.fk.checked, 50);
    assert!(report.fk.sampled);
    assert!(report.fk.candidates > 50);
    assert!(!report.false_negatives.ran);
}

#[test]
fn the_seed_fixes_the_false_negative_sample() {
    let (_tmp, dir) = fresh(1);
    let run = |seed| {
        let options = Options {
            seed,
            fn_sample: 60,
            ..with_robot()
        };
        validate(&dir, &options, &NoProgress)
            .unwrap()
            .false_negatives
    };
    let (a, b, c) = (run(5), run(5), run(6));
    assert_eq!(a.found, b.found);
    assert_eq!(a.estimate, b.estimate);
    assert_ne!(a.found, c.found, "another seed draws another sample");
}

#[test]
fn planted_false_negatives_are_found() {
    let fx = fixture();
    let mut rows = fx.rows.clone();
    // Every fourth reachable row of the nodes with at least 8 reachable orientations.
    let mut per_node: BTreeMap<u32, u32> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.reachable()) {
        *per_node.entry(r.node_id).or_default() += 1;
    }
    let mut planted = Vec::new();
    let mut k = 0;
    for row in rows.iter_mut() {
        if row.reachable() && per_node[&row.node_id] >= 8 {
            k += 1;
            if k % 4 == 0 {
                plant_false_negative(row);
                planted.push((row.node_id, row.orient_id));
            }
        }
    }
    assert!(planted.len() >= 30, "{} planted", planted.len());
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("planted");
    write_table(&dir, &rows, 1);

    // Sample every eligible row, so that every planted one is tried.
    let options = Options {
        fn_sample: 100_000,
        ..with_robot()
    };
    let planted_report = validate(&dir, &options, &NoProgress).unwrap();
    assert_eq!(planted_report.verdict, Verdict::Pass, "{planted_report}");
    let fnr = &planted_report.false_negatives;
    let found: Vec<(u32, u32)> = fnr.found.iter().map(|f| (f.node_id, f.orient_id)).collect();
    let missed: Vec<_> = planted.iter().filter(|p| !found.contains(p)).collect();
    assert!(missed.is_empty(), "planted rows not found: {missed:?}");
    // Each find is a real solution of its target.
    let model = &fx.robot.arm;
    let mut data = model.new_data();
    for f in &fnr.found {
        let pose = fx.sampling.pose(f.node_id, f.orient_id).unwrap();
        let r = pose.rotation;
        let target =
            graspmap_kinematics::Pose::from_quaternion([r.x, r.y, r.z, r.w], pose.position());
        let (dp, dr) =
            graspmap_kinematics::forward_kinematics(model, &mut data, &f.q).distance(&target);
        assert!(dp <= 1e-4 && dr <= 1e-3 && model.within_limits(&f.q, 0.0));
    }

    // The same exhaustive estimate on the original table: the planted rows joined the
    // population, and the estimated share of false negatives rose.
    let (_t, original) = fresh(1);
    let base = validate(&original, &options, &NoProgress).unwrap();
    let (b, p) = (
        base.false_negatives.estimate.unwrap(),
        fnr.estimate.unwrap(),
    );
    assert_eq!(p.trials, b.trials + planted.len() as u64);
    assert!(p.share > b.share && p.ci_low > b.ci_low);
    let (rb, rp) = (base.false_negatives.recall.unwrap(), fnr.recall.unwrap());
    assert!(rp.recall < rb.recall);
}

#[test]
fn an_unreachable_node_among_reachable_neighbours_is_a_hole() {
    let fx = fixture();
    let grid = &fx.sampling.grid;
    let n_orient = fx.sampling.orientation_count() as usize;
    let reachable = |id: u32| {
        fx.rows[id as usize * n_orient..(id as usize + 1) * n_orient]
            .iter()
            .any(GraspRow::reachable)
    };
    let node = (0..fx.sampling.node_count() as u32)
        .find(|&id| {
            let (nb, interior) = neighbours(grid, id);
            interior && reachable(id) && nb.iter().all(|&j| reachable(j))
        })
        .expect("the fixture has a reachable interior node among reachable neighbours");
    let mut rows = fx.rows.clone();
    for row in rows
        .iter_mut()
        .filter(|r| r.node_id == node && r.reachable())
    {
        plant_false_negative(row);
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("holed");
    write_table(&dir, &rows, 1);
    let options = Options {
        fn_sample: 0,
        ..with_robot()
    };
    let report = validate(&dir, &options, &NoProgress).unwrap();
    let holes: Vec<u32> = report.coverage.holes.iter().map(|h| h.node_id).collect();
    assert_eq!(holes, vec![node]);
    assert_eq!(report.coverage.worst_nodes[0].node_id, node);
    // The fresh table has no hole there.
    let (_t, original) = fresh(1);
    let base = validate(&original, &options, &NoProgress).unwrap();
    assert!(!base.coverage.holes.iter().any(|h| h.node_id == node));
}

#[test]
fn a_stale_table_skips_the_robot_checks() {
    let (_tmp, dir) = fresh(1);
    let robot = tempfile::tempdir().unwrap();
    for f in ["robot.toml", "ur5.urdf"] {
        std::fs::copy(robot_dir().join(f), robot.path().join(f)).unwrap();
    }
    let toml = robot.path().join("robot.toml");
    let text = std::fs::read_to_string(&toml).unwrap();
    std::fs::write(&toml, text + "\n# edited after the table was built\n").unwrap();
    let options = Options {
        robot: Some(robot.path().to_path_buf()),
        ..Options::default()
    };
    let report = validate(&dir, &options, &NoProgress).unwrap();
    assert_eq!(report.verdict, Verdict::Stale);
    assert_eq!(report.exit_code, 2);
    assert_eq!(report.count(IssueKind::Stale), 1);
    let info = report.robot.as_ref().unwrap();
    assert!(info.urdf_sha256.matches && !info.robot_toml_sha256.matches);
    assert_eq!(report.check("fk").unwrap().status, CheckStatus::Skipped);
    assert!(!report.false_negatives.ran);
}

#[test]
fn without_a_robot_the_robot_checks_are_skipped_and_the_rest_passes() {
    let (_tmp, dir) = fresh(1);
    let report = validate(&dir, &Options::default(), &NoProgress).unwrap();
    assert_eq!(report.verdict, Verdict::Pass);
    assert!(report.robot.is_none());
    for name in ["robot", "fk", "collision", "manipulability"] {
        assert_eq!(
            report.check(name).unwrap().status,
            CheckStatus::Skipped,
            "{name}"
        );
    }
    assert_eq!(
        report.check("joint_limits").unwrap().status,
        CheckStatus::Pass
    );
    // A false-negative threshold cannot be judged without the robot.
    let options = Options {
        max_false_negative: Some(0.1),
        ..Options::default()
    };
    assert!(matches!(
        validate(&dir, &options, &NoProgress),
        Err(Error::Options {
            setting: "max_false_negative",
            ..
        })
    ));
}

#[test]
fn a_directory_that_is_no_table_is_an_open_error() {
    let tmp = tempfile::tempdir().unwrap();
    let err = validate(tmp.path(), &Options::default(), &NoProgress).unwrap_err();
    assert!(err.is_unreadable_table(), "{err}");
    let bad = Options {
        min_coverage: Some(1.5),
        ..Options::default()
    };
    assert!(matches!(
        validate(tmp.path(), &bad, &NoProgress),
        Err(Error::Options {
            setting: "min_coverage",
            ..
        })
    ));
}

#[test]
fn out_of_reach_rows_sampled_separately_are_not_reachable() {
    // The fixture's outer radius (1.25 m) lies beyond the UR5's reach bound: no configuration
    // reaches it, so the independent IK must find none of the sampled rows.
    let fx = fixture();
    let population = fx
        .rows
        .iter()
        .filter(|r| r.status == Status::OutOfReach)
        .count() as u64;
    assert!(population > 0);
    let (_tmp, dir) = fresh(1);
    let options = Options {
        fn_sample: 10,
        fn_sample_out_of_reach: 25,
        ..with_robot()
    };
    let report = validate(&dir, &options, &NoProgress).unwrap();
    let oor = report.false_negatives.out_of_reach.as_ref().unwrap();
    assert_eq!(oor.population, population);
    assert_eq!((oor.estimate.trials, oor.estimate.successes), (25, 0));
    assert!(oor.estimate.ci_high > 0.0 && oor.estimate.ci_high < 0.2);
    // The main estimate is unaffected by the separate sample.
    assert_eq!(report.false_negatives.estimate.unwrap().trials, 10);
    assert!(
        report
            .false_negatives
            .found
            .iter()
            .all(|f| f.status != "out_of_reach")
    );
    assert_eq!(report.count(IssueKind::Bound), 0);
}

/// A reachable row turned into one a bound rejected without solving.
fn plant_rejected(row: &mut GraspRow, status: Status) {
    assert!(row.reachable());
    *row = GraspRow {
        status,
        pos_err: (status != Status::OutOfReach).then_some(0.3),
        rot_err: (status != Status::OutOfReach).then_some(1.0),
        ..GraspRow::out_of_reach(&fixture().sampling.pose(row.node_id, row.orient_id).unwrap())
    };
}

#[test]
fn a_reachable_row_that_a_bound_rejected_is_a_bound_finding() {
    let fx = fixture();
    for (status, bound) in [
        (Status::OutOfReach, "reach"),
        (Status::FloorCollision, "tcp_checks"),
        (Status::SelfCollision, "tcp_checks"),
    ] {
        let mut rows = fx.rows.clone();
        let i = rows.iter().position(GraspRow::reachable).unwrap();
        plant_rejected(&mut rows[i], status);
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("bound");
        write_table(&dir, &rows, 1);
        // Every rejected row sampled: the planted one among them.
        let options = Options {
            fn_sample: 20,
            fn_sample_out_of_reach: 100_000,
            fn_sample_rejected: 100_000,
            ..with_robot()
        };
        let report = validate(&dir, &options, &NoProgress).unwrap();
        assert_eq!(report.verdict, Verdict::Invalid, "{status}: {report}");
        assert_eq!(report.count(IssueKind::Bound), 1, "{status}");
        assert_eq!(report.check("bounds").unwrap().status, CheckStatus::Fail);
        let example = &report
            .issues
            .iter()
            .find(|s| s.kind == IssueKind::Bound)
            .unwrap()
            .examples[0];
        assert_eq!(
            (example.node_id, example.orient_id),
            (Some(rows[i].node_id), Some(rows[i].orient_id))
        );
        assert!(
            example.message.contains("the bound is wrong"),
            "{}",
            example.message
        );
        let sample = match bound {
            "reach" => report.false_negatives.out_of_reach.as_ref(),
            _ => report.false_negatives.rejected_at_tcp.as_ref(),
        }
        .unwrap();
        assert_eq!((sample.bound, sample.estimate.successes), (bound, 1));
        // The row is not counted in the population.
        assert!(
            report
                .false_negatives
                .found
                .iter()
                .any(|f| f.node_id == rows[i].node_id && f.orient_id == rows[i].orient_id)
        );
    }
}
