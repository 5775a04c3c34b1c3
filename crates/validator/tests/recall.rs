//! Known-answer tests of the false-negative estimate: on a `--paper-only` table of `robots/ur5`
//! (the paper's straight line from home only, generated here through the table-gen library),
//! the true recall is enumerated with the closed-form inverse kinematics — every unreached row,
//! every branch, with the floor and self-collision checks — and the estimate's interval, from
//! a fixed seed and sample size, must contain it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::sync::OnceLock;

use graspmap_kinematics::{AnalyticIk, Contact, Pose, check_floor, check_self, forward_kinematics};
use graspmap_table::{GraspRow, Status};
use graspmap_validator::{EstimatorChoice, NoProgress, Options, Report, Verdict, validate};

use crate::support::{read_rows, robot_dir};

/// The paper-only table and what the enumeration says about each of its unreached rows.
struct Known {
    _tmp: tempfile::TempDir,
    dir: PathBuf,
    rows: Vec<GraspRow>,
    /// `(node_id, orient_id)` of the unreached rows that are reachable.
    reachable: BTreeSet<(u32, u32)>,
}

impl Known {
    /// Rows the table holds, and the reachable ones among the unreached rows of the population
    /// (no bound rejected them): the true recall's parts.
    fn truth(&self) -> (u64, u64, u64) {
        let held = self.rows.iter().filter(|r| r.reachable()).count() as u64;
        let population: Vec<&GraspRow> = self
            .rows
            .iter()
            .filter(|r| !r.reachable() && !rejected_by_a_bound(r))
            .collect();
        let missed = population
            .iter()
            .filter(|r| self.reachable.contains(&(r.node_id, r.orient_id)))
            .count() as u64;
        (held, missed, population.len() as u64)
    }

    fn recall(&self) -> f64 {
        let (held, missed, _) = self.truth();
        held as f64 / (held + missed) as f64
    }
}

fn rejected_by_a_bound(r: &GraspRow) -> bool {
    r.status == Status::OutOfReach
        || (matches!(r.status, Status::FloorCollision | Status::SelfCollision) && r.steps == 0)
}

/// Generates the `--paper-only` table (the straight line from home, no ladder) of `robot` under
/// `out` through the table-gen library; returns its directory.
fn paper_only_table(
    robot: graspmap_robot::Robot,
    sampling: graspmap_table::Sampling,
    out: &std::path::Path,
) -> PathBuf {
    use graspmap_table_gen::{Job, Outcome, SolverSettings, run};
    let solver = SolverSettings {
        ladder: false,
        ..SolverSettings::for_model(&robot.arm)
    };
    let job = Job {
        robot,
        sampling,
        solver,
        out: out.to_path_buf(),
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
    summary.dir
}

fn known() -> &'static Known {
    static KNOWN: OnceLock<Known> = OnceLock::new();
    KNOWN.get_or_init(|| {
        use graspmap_table_gen::presets;
        let tmp = tempfile::tempdir().unwrap();
        let robot = graspmap_robot::Robot::from_dir(robot_dir()).unwrap();
        let sampling = presets::resolve(&robot, "coarse", &Default::default()).unwrap();
        let model = robot.arm.clone();
        let table = paper_only_table(robot, sampling, tmp.path());
        let rows = read_rows(&table);
        // The enumeration: every branch of every unreached row, one 2π copy within the limits
        // (the copies place every body alike), FK within the tolerance, no collision.
        let ik = AnalyticIk::new(&model).expect("the UR5 has a closed form");
        let mut data = model.new_data();
        let mut reachable = BTreeSet::new();
        for row in rows.iter().filter(|r| !r.reachable()) {
            let r = row.rotation;
            let target = Pose::from_quaternion([r.x, r.y, r.z, r.w], row.position);
            for b in ik.branches(&target).iter() {
                let Some(q) = ik.within_limits(b) else {
                    continue;
                };
                assert!(model.within_limits(&q, 0.0));
                let (dp, dr) = forward_kinematics(&model, &mut data, &q).distance(&target);
                if dp <= 1e-4
                    && dr <= 1e-3
                    && check_floor(&model, &data) == Contact::Free
                    && check_self(&model, &data) == Contact::Free
                {
                    reachable.insert((row.node_id, row.orient_id));
                    break;
                }
            }
        }
        Known {
            _tmp: tmp,
            dir: table,
            rows,
            reachable,
        }
    })
}

fn estimate(choice: EstimatorChoice, fn_sample: usize, seed: u64) -> Report {
    let options = Options {
        robot: Some(robot_dir()),
        seed,
        fn_sample,
        fn_estimator: choice,
        ..Options::default()
    };
    validate(&known().dir, &options, &NoProgress).unwrap()
}

#[test]
fn the_paper_only_table_misses_reachable_rows_and_no_bound_is_wrong() {
    let k = known();
    let (held, missed, population) = k.truth();
    // The straight line from home leaves many reachable poses, most labelled with a collision.
    assert!(missed > 200 && held > 1000, "{held} held, {missed} missed");
    let collision_labelled = k
        .rows
        .iter()
        .filter(|r| matches!(r.status, Status::FloorCollision | Status::SelfCollision))
        .filter(|r| k.reachable.contains(&(r.node_id, r.orient_id)))
        .count() as u64;
    assert!(
        collision_labelled * 2 > missed,
        "{collision_labelled} of {missed}"
    );
    assert!(population > missed);
    // None of the rows a bound rejected is reachable.
    let wrong: Vec<_> = k
        .rows
        .iter()
        .filter(|r| rejected_by_a_bound(r) && k.reachable.contains(&(r.node_id, r.orient_id)))
        .map(|r| (r.node_id, r.orient_id, r.status))
        .collect();
    assert!(wrong.is_empty(), "{wrong:?}");
}

#[test]
fn the_closed_form_estimate_contains_the_true_recall() {
    let k = known();
    let report = estimate(EstimatorChoice::Auto, 400, 1);
    assert_eq!(report.verdict, Verdict::Pass, "{report}");
    let fnr = &report.false_negatives;
    assert_eq!(fnr.estimator.as_ref().unwrap().name, "analytic");
    assert_eq!(fnr.estimator.as_ref().unwrap().rejected_solutions, 0);
    let (held, missed, population) = k.truth();
    assert_eq!(fnr.population, population);
    // The strata are the statuses, counted from the rows.
    let mut per_status: BTreeMap<String, u64> = BTreeMap::new();
    for r in k
        .rows
        .iter()
        .filter(|r| !r.reachable() && !rejected_by_a_bound(r))
    {
        *per_status.entry(r.status.to_string()).or_default() += 1;
    }
    for (status, s) in &fnr.by_status {
        assert_eq!(
            s.population,
            per_status.get(status).copied().unwrap_or(0),
            "{status}"
        );
        assert!(s.ci_low <= s.share && s.share <= s.ci_high);
    }
    // Every row found is one the enumeration calls reachable, and in the population.
    for f in &fnr.found {
        assert!(k.reachable.contains(&(f.node_id, f.orient_id)), "{f:?}");
    }
    let e = fnr.estimate.unwrap();
    assert_eq!(e.trials, 400);
    let share = missed as f64 / population as f64;
    assert!(
        e.ci_low <= share && share <= e.ci_high,
        "{share} not in {e:?}"
    );
    let r = fnr.recall.unwrap();
    assert_eq!(r.found, held);
    assert!(
        r.ci_low <= k.recall() && k.recall() <= r.ci_high,
        "true recall {} not in {r:?}",
        k.recall()
    );
    // The bound samples find nothing.
    for b in [&fnr.out_of_reach, &fnr.rejected_at_tcp] {
        let b = b.as_ref().expect("sampled by default");
        assert_eq!(b.estimate.successes, 0, "{b:?}");
    }
    assert_eq!(
        report.check("bounds").unwrap().status,
        graspmap_validator::CheckStatus::Pass
    );
}

/// The global search on the same rows (the sample does not depend on the estimator): it finds
/// only reachable rows and nearly all of those the closed form finds, and its interval also
/// contains the truth.
#[test]
fn the_global_search_agrees_with_the_closed_form() {
    let k = known();
    let global = estimate(EstimatorChoice::Global, 150, 2);
    let exact = estimate(EstimatorChoice::Analytic, 150, 2);
    let (g, a) = (&global.false_negatives, &exact.false_negatives);
    assert_eq!(g.estimator.as_ref().unwrap().name, "global_search");
    let ids = |f: &graspmap_validator::report::FalseNegatives| -> BTreeSet<(u32, u32)> {
        f.found.iter().map(|f| (f.node_id, f.orient_id)).collect()
    };
    let (gi, ai) = (ids(g), ids(a));
    assert!(
        gi.is_subset(&ai),
        "the global search found rows the closed form did not"
    );
    assert!(ai.len() > 20, "{}", ai.len());
    assert!(
        gi.len() as f64 >= 0.9 * ai.len() as f64,
        "the global search found {} of the {} rows the closed form found",
        gi.len(),
        ai.len()
    );
    let r = g.recall.unwrap();
    assert!(
        r.ci_low <= k.recall() && k.recall() <= r.ci_high,
        "true recall {} not in {r:?}",
        k.recall()
    );
}

/// The Panda has no closed form: `auto` runs the global search on a paper-only table of it, and
/// every row it finds is a solution by forward kinematics, limits and collisions; forcing the
/// closed form is a setting error.
#[test]
fn an_arm_without_a_closed_form_gets_the_global_search() {
    use graspmap_table_gen::presets;
    let tmp = tempfile::tempdir().unwrap();
    let dir = robot_dir().join("../panda");
    let robot = graspmap_robot::Robot::from_dir(&dir).unwrap();
    let sampling = presets::resolve(&robot, "coarse", &Default::default()).unwrap();
    let model = robot.arm.clone();
    let table = paper_only_table(robot, sampling.clone(), tmp.path());
    let options = Options {
        robot: Some(dir.clone()),
        fn_sample: 120,
        fn_sample_out_of_reach: 20,
        fn_sample_rejected: 20,
        ..Options::default()
    };
    let report = validate(&table, &options, &NoProgress).unwrap();
    assert_eq!(report.verdict, Verdict::Pass, "{report}");
    let fnr = &report.false_negatives;
    let estimator = fnr.estimator.as_ref().unwrap();
    assert_eq!((estimator.name, estimator.family), ("global_search", None));
    assert!(estimator.bank_size.unwrap() > 1000);
    // The straight line from home misses many reachable poses of the Panda.
    assert!(fnr.found.len() > 20, "{}", fnr.found.len());
    let mut data = model.new_data();
    for f in &fnr.found {
        let pose = sampling.pose(f.node_id, f.orient_id).unwrap();
        let r = pose.rotation;
        let target = Pose::from_quaternion([r.x, r.y, r.z, r.w], pose.position());
        let (dp, dr) = forward_kinematics(&model, &mut data, &f.q).distance(&target);
        assert!(dp <= 1e-4 && dr <= 1e-3, "{f:?}");
        assert!(model.within_limits(&f.q, 0.0), "{f:?}");
        assert_eq!(check_floor(&model, &data), Contact::Free, "{f:?}");
        assert_eq!(check_self(&model, &data), Contact::Free, "{f:?}");
    }
    let r = fnr.recall.unwrap();
    assert!(
        r.ci_low < r.recall && r.recall < r.ci_high && r.recall < 0.95,
        "{r:?}"
    );
    let forced = Options {
        fn_estimator: EstimatorChoice::Analytic,
        ..options
    };
    match validate(&table, &forced, &NoProgress) {
        Err(graspmap_validator::Error::Options { setting, reason }) => {
            assert_eq!(setting, "fn_estimator");
            assert!(reason.contains("7 joints"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}
