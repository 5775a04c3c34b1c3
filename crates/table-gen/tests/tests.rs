//! End-to-end tests of `table-gen` through its binary.

mod wrist;

use std::path::{Path, PathBuf};
use std::process::Command;

use graspmap_kinematics::{
    Contact, LmOptions, Pose, check_collisions, forward_kinematics, levenberg_marquardt,
};
use graspmap_robot::Robot;
use graspmap_table::{FileKind, GraspRow, Status, TableReader, scan_dir, strategy};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn table_gen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_table-gen"))
        .current_dir(repo())
        .args(args)
        .output()
        .expect("table-gen runs")
}

/// Runs table-gen (on `robots/ur5` unless `extra` names a robot) and returns the table directory
/// it reports.
fn generate(out: &Path, extra: &[&str]) -> PathBuf {
    let mut args = vec!["--quiet", "--out", out.to_str().unwrap()];
    if !extra.iter().any(|a| *a == "--robot" || *a == "--urdf") {
        args.extend(["--robot", "robots/ur5"]);
    }
    args.extend_from_slice(extra);
    let o = table_gen(&args);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "table-gen failed: {}\n{}",
        stdout,
        String::from_utf8_lossy(&o.stderr)
    );
    let line = stdout
        .lines()
        .find(|l| l.starts_with("table-gen: wrote ") || l.contains("already complete"))
        .expect("a result line");
    let path = line
        .trim_start_matches("table-gen: wrote ")
        .trim_start_matches("table-gen: ")
        .split(" is already complete")
        .next()
        .unwrap()
        .to_owned();
    PathBuf::from(path)
}

fn rows(dir: &Path) -> Vec<GraspRow> {
    let reader = TableReader::open(dir).expect("table opens");
    reader
        .grasps()
        .collect::<Result<Vec<_>, _>>()
        .expect("rows decode")
}

/// A small grid for most tests: 3 radii × 3 pans × 3 tilts × 72 orientations.
const SMALL: [&str; 6] = ["--pan-step", "120", "--tilt-step", "60", "--r-step", "0.3"];

#[test]
fn coarse_table_is_true_both_ways_on_ur5() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = generate(tmp.path(), &[]);
    let reader = TableReader::open(&dir).unwrap();
    let manifest = reader.manifest().unwrap();
    let sampling = reader.meta().sampling.clone();
    let all = rows(&dir);
    assert_eq!(all.len() as u64, sampling.pose_count());
    assert_eq!(manifest.counts.rows, sampling.pose_count());
    assert!(
        sampling.pose_count() <= 25_000,
        "coarse preset is at most 25,000 poses"
    );

    // Every reachable row: FK of q reproduces the target within tolerance and limits.
    let robot = Robot::from_dir(repo().join("robots/ur5")).unwrap();
    let model = &robot.arm;
    let mut data = model.new_data();
    let target = |r: &GraspRow| {
        Pose::from_quaternion(
            [r.rotation.x, r.rotation.y, r.rotation.z, r.rotation.w],
            r.position,
        )
    };
    let mut reachable = 0;
    for r in &all {
        assert_eq!(r.reachable(), r.q.is_some());
        if let Some(q) = &r.q {
            reachable += 1;
            assert!(model.within_limits(q, 0.0), "q outside limits: {r:?}");
            let (dp, dr) = forward_kinematics(model, &mut data, q).distance(&target(r));
            assert!(
                dp <= 1e-4 && dr <= 1e-3,
                "FK misses the target by {dp} m, {dr} rad"
            );
            assert_eq!(check_collisions(model, &data), Contact::Free);
            // The stored manipulability is that of the stored (rounded) q.
            let w = graspmap_kinematics::manipulability(model, &mut data, q);
            let stored = r.manipulability.expect("reachable rows carry it");
            assert!(
                (w - stored).abs() <= 1e-6 * w + 1e-12,
                "manipulability {stored:e} stored, {w:e} at q"
            );
        }
    }
    assert!(reachable > 0);

    // Recall: an independent IK (Levenberg–Marquardt from 24 seeded random
    // starts, not the sweep's homes or neighbours) on a seeded sample of the
    // rows marked unreachable by the solver (reach-bound rejects included).
    let misses: Vec<&GraspRow> = all.iter().filter(|r| !r.reachable()).collect();
    let mut rng = graspmap_kinematics::sample::SplitMix64::new(2024);
    let sample = 400.min(misses.len());
    let mut found = 0;
    for _ in 0..sample {
        let r = misses[rng.below(misses.len() as u64) as usize];
        let t = target(r);
        for _ in 0..24 {
            let seed = graspmap_kinematics::sample::random_configuration(model, &mut rng, 1.0);
            if levenberg_marquardt(
                model,
                &mut data,
                &seed,
                &t,
                &LmOptions {
                    max_iters: 100,
                    ..LmOptions::default()
                },
            )
            .converged
            {
                found += 1;
                break;
            }
        }
    }
    let missed_share = found as f64 / sample as f64;
    let est_missed = missed_share * misses.len() as f64;
    let recall = reachable as f64 / (reachable as f64 + est_missed);
    println!(
        "ur5 coarse: {} rows, {reachable} reachable ({:.1}%); independent IK reached {found}/{sample} sampled unreachable rows; estimated recall {:.2}%",
        all.len(),
        100.0 * reachable as f64 / all.len() as f64,
        100.0 * recall
    );
    assert!(recall >= 0.995, "recall {recall}");
}

#[test]
fn rows_are_the_same_for_any_thread_count() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let mut one = SMALL.to_vec();
    one.extend(["--threads", "1"]);
    let mut two = SMALL.to_vec();
    two.extend(["--threads", "2", "--wave-nodes", "5"]);
    let da = generate(a.path(), &one);
    let db = generate(b.path(), &two);
    assert_eq!(da.file_name(), db.file_name(), "same inputs, same table id");
    assert_eq!(rows(&da), rows(&db));
}

#[test]
fn shards_together_equal_a_single_run() {
    let (single, sharded) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let whole = generate(single.path(), &SMALL);
    for k in ["1/3", "2/3", "3/3"] {
        let mut args = SMALL.to_vec();
        args.extend(["--shard", k]);
        generate(sharded.path(), &args);
    }
    let dir = sharded.path().join("ur5").join(whole.file_name().unwrap());
    assert!(scan_dir(&dir).unwrap().is_complete());
    assert!(
        dir.join("manifest.json").is_file(),
        "merged manifest once all shards are in"
    );
    assert_eq!(rows(&dir), rows(&whole));
    let reader = TableReader::open(&dir).unwrap();
    assert_eq!(reader.listing().parquet_files(FileKind::Grasps).len(), 3);
}

#[test]
fn an_interrupted_run_resumed_equals_an_uninterrupted_one() {
    let (straight, resumed) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let whole = generate(straight.path(), &SMALL);
    let mut first = SMALL.to_vec();
    first.extend(["--wave-nodes", "4", "--stop-after-waves", "3"]);
    let out = resumed.path().to_str().unwrap();
    let o = table_gen(
        &[
            &["--robot", "robots/ur5", "--quiet", "--out", out][..],
            &first,
        ]
        .concat(),
    );
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("stopped after 3 waves"));
    // No table yet: only checkpoints in a hidden directory.
    let robot_dir = resumed.path().join("ur5");
    assert!(!robot_dir.join(whole.file_name().unwrap()).exists());
    let mut again = SMALL.to_vec();
    again.extend(["--wave-nodes", "4", "--resume"]);
    let dir = generate(resumed.path(), &again);
    assert_eq!(rows(&dir), rows(&whole));
    let leftovers: Vec<_> = std::fs::read_dir(&robot_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "only the table remains: {leftovers:?}");
}

#[test]
fn a_killed_run_leaves_no_table_and_resumes() {
    let (straight, killed) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let whole = generate(straight.path(), &[]);
    let out = killed.path().to_str().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_table-gen"))
        .current_dir(repo())
        .args([
            "--robot",
            "robots/ur5",
            "--quiet",
            "--out",
            out,
            "--wave-nodes",
            "4",
            "--threads",
            "1",
        ])
        .spawn()
        .unwrap();
    // Kill it as soon as a first wave is checkpointed (or after 5 s).
    let staged = |dir: &Path| -> bool {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return false;
        };
        entries.flatten().any(|e| {
            let p = e.path();
            p.is_dir() && staged_wave(&p)
        })
    };
    fn staged_wave(dir: &Path) -> bool {
        std::fs::read_dir(dir).is_ok_and(|entries| {
            entries.flatten().any(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                (name.starts_with("wave-") && name.ends_with(".parquet")) || staged_wave(&e.path())
            })
        })
    }
    let robot_dir = killed.path().join("ur5");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while !staged(&robot_dir) && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let table = killed.path().join("ur5").join(whole.file_name().unwrap());
    if table.exists() {
        // It finished before the kill: then it must be complete.
        assert!(TableReader::open(&table).is_ok());
    }
    let dir = generate(killed.path(), &["--wave-nodes", "4", "--resume"]);
    assert_eq!(rows(&dir), rows(&whole));
    // Whatever the kill interrupted (a checkpoint, the table being written),
    // it lived under the hidden staging directory, which the resumed run removed.
    let leftovers: Vec<_> = std::fs::read_dir(killed.path().join("ur5"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "only the table remains: {leftovers:?}");
}

#[test]
fn an_existing_table_is_kept_unless_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = generate(tmp.path(), &SMALL);
    let out = tmp.path().to_str().unwrap();
    let o = table_gen(
        &[
            &["--robot", "robots/ur5", "--quiet", "--out", out][..],
            &SMALL,
        ]
        .concat(),
    );
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("already complete; kept"));
    let mut forced = SMALL.to_vec();
    forced.push("--force");
    assert_eq!(generate(tmp.path(), &forced), dir);
}

#[test]
fn bad_inputs_exit_2_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let out_s = out.to_str().unwrap();
    // A robot directory with a robot.toml that has an unknown field.
    let bad = tmp.path().join("bad");
    std::fs::create_dir(&bad).unwrap();
    std::fs::copy(repo().join("robots/ur5/ur5.urdf"), bad.join("ur5.urdf")).unwrap();
    let toml = std::fs::read_to_string(repo().join("robots/ur5/robot.toml")).unwrap();
    std::fs::write(bad.join("robot.toml"), format!("colour = \"red\"\n{toml}")).unwrap();
    let bad_s = bad.to_str().unwrap();
    let urdf = repo().join("robots/ur5/ur5.urdf");
    let urdf_s = urdf.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--robot", "robots/nope"], "robots/nope"),
        (vec!["--robot", bad_s], "colour"),
        (vec!["--robot", "robots/ur5", "--preset", "huge"], "huge"),
        (
            vec!["--robot", "robots/ur5", "--scheme", "spiral"],
            "spiral",
        ),
        (vec!["--robot", "robots/ur5", "--r-step=-1"], "r_step"),
        (vec!["--robot", "robots/ur5", "--shard", "3/2"], "--shard"),
        (
            vec!["--robot", "robots/ur5", "--extra-homes", "33"],
            "--extra-homes",
        ),
        (
            vec!["--robot", "robots/ur5", "--paper-only", "--lm-stall", "4"],
            "--lm-stall",
        ),
        (
            vec![
                "--urdf",
                urdf_s,
                "--base-link",
                "base_link",
                "--tip-link",
                "hand",
            ],
            "hand",
        ),
    ];
    for (args, needle) in cases {
        let o = table_gen(&[&args[..], &["--quiet", "--out", out_s]].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: `{err}` does not name `{needle}`"
        );
        assert!(!out.exists(), "{args:?} wrote something");
    }
}

#[test]
fn the_ladder_flags_set_the_solver_settings_and_their_rungs() {
    let tmp = tempfile::tempdir().unwrap();
    let default = generate(&tmp.path().join("default"), &SMALL);
    let full = generate(
        &tmp.path().join("full"),
        &[&SMALL[..], &["--home-lines"]].concat(),
    );
    let light_args = [
        &SMALL[..],
        &["--extra-homes", "0", "--node-seeds", "0", "--lm-stall", "3"],
    ]
    .concat();
    let light = generate(&tmp.path().join("light"), &light_args);
    let solver = |dir: &Path| manifest_json(dir)["solver"].clone();
    let (s_full, s_light) = (solver(&full), solver(&light));
    assert_eq!(
        (
            &s_full["extra_homes"],
            &s_full["node_seeds"],
            &s_full["lm_stall"]
        ),
        (&6.into(), &6.into(), &8.into()),
        "the defaults of a six-joint arm"
    );
    assert_eq!(
        (
            &s_light["extra_homes"],
            &s_light["node_seeds"],
            &s_light["lm_stall"]
        ),
        (&0.into(), &0.into(), &3.into())
    );
    // The settings are inputs of the table: another id.
    assert_ne!(full.file_name(), light.file_name());
    let count = |rows: &[GraspRow], strategy: &str| {
        rows.iter()
            .filter(|r| r.strategy.as_deref() == Some(strategy))
            .count()
    };
    let (r_full, r_light) = (rows(&full), rows(&light));
    // The rungs turned off find nothing; with them on, this grid has rows only they reach.
    assert!(count(&r_full, strategy::MULTI_HOME) > 0);
    assert_eq!(count(&r_light, strategy::MULTI_HOME), 0);
    assert_eq!(count(&r_light, strategy::NODE_SEED), 0);
    let reached = |rows: &[GraspRow]| rows.iter().filter(|r| r.q.is_some()).count();
    let steps = |rows: &[GraspRow]| rows.iter().map(|r| u64::from(r.steps)).sum::<u64>();
    assert!(reached(&r_light) < reached(&r_full));
    assert!(steps(&r_light) < steps(&r_full));
    // The straight lines from the extra homes only with --home-lines: without them the
    // polishes from the same homes reach about the same rows, for fewer steps.
    let s_default = solver(&default);
    assert_eq!(
        (&s_default["home_lines"], &s_full["home_lines"]),
        (&false.into(), &true.into())
    );
    let r_default = rows(&default);
    assert_eq!(count(&r_default, strategy::MULTI_HOME), 0);
    assert!(steps(&r_default) < steps(&r_full));
    assert!(
        reached(&r_default) + 3 >= reached(&r_full),
        "{} rows without the lines, {} with",
        reached(&r_default),
        reached(&r_full)
    );
}

/// `--lm-fresh-holds` restores the polish's older choice of the joints it holds at their limits
/// (the setting `lm_warm_holds`, which settings without it read as `false`, as they read
/// `wrist_map_fine`): another table id, and on a seven-joint arm the same rows within a few.
#[test]
fn the_fresh_holds_flag_sets_its_setting_and_older_settings_read_as_before() {
    let tmp = tempfile::tempdir().unwrap();
    let small: Vec<&str> = [&SMALL[..], &["--robot", "robots/panda"]].concat();
    let warm = generate(&tmp.path().join("warm"), &small);
    let fresh = generate(
        &tmp.path().join("fresh"),
        &[&small[..], &["--lm-fresh-holds"]].concat(),
    );
    let solver = |dir: &Path| manifest_json(dir)["solver"].clone();
    let (s_warm, mut s_fresh) = (solver(&warm), solver(&fresh));
    assert_eq!(
        (&s_warm["lm_warm_holds"], &s_fresh["lm_warm_holds"]),
        (&true.into(), &false.into())
    );
    assert_ne!(warm.file_name(), fresh.file_name());
    // Settings written before the fields existed read as what the sweep did then (the coarse
    // wrist map too).
    let older = s_fresh.as_object_mut().unwrap();
    older.remove("lm_warm_holds");
    older.remove("wrist_map_fine");
    let read: graspmap_table_gen::SolverSettings =
        serde_json::from_value(serde_json::Value::Object(older.clone())).unwrap();
    assert!(!read.lm_warm_holds && !read.wrist_map_fine);
    assert!(graspmap_table_gen::SolverSettings::default().wrist_map_fine);
    let reached = |dir: &Path| rows(dir).iter().filter(|r| r.q.is_some()).count();
    let (a, b) = (reached(&warm), reached(&fresh));
    assert!(
        a > 0 && a.abs_diff(b) * 100 <= b,
        "{a} rows carrying the holds, {b} afresh"
    );
}

#[test]
fn a_bare_urdf_gets_a_table_with_defaults() {
    let tmp = tempfile::tempdir().unwrap();
    let urdf = repo().join("robots/panda/panda.urdf");
    let out = tmp.path().to_str().unwrap();
    let o = table_gen(&[
        "--urdf",
        urdf.to_str().unwrap(),
        "--base-link",
        "panda_link0",
        "--tip-link",
        "panda_link8",
        "--quiet",
        "--out",
        out,
        "--pan-step",
        "180",
        "--tilt-step",
        "60",
        "--alpha-step",
        "60",
        "--beta-step",
        "60",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = std::fs::read_dir(tmp.path().join("panda"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let all = rows(&dir);
    assert!(all.iter().any(|r| r.status == Status::Reached));
    assert_eq!(TableReader::open(&dir).unwrap().meta().joint_names.len(), 7);
}

#[test]
fn the_uniform_scheme_writes_absolute_orientations_without_alpha_beta() {
    let tmp = tempfile::tempdir().unwrap();
    let mut args = SMALL.to_vec();
    args.extend(["--scheme", "uniform", "--count", "40"]);
    let dir = generate(tmp.path(), &args);
    let reader = TableReader::open(&dir).unwrap();
    assert_eq!(reader.meta().sampling.orientation_count(), 40);
    let all = rows(&dir);
    assert!(all.iter().all(|r| r.alpha.is_none() && r.beta.is_none()));
    assert!(all.iter().any(|r| r.reachable()));
    // The same orientation id is the same rotation at every node.
    let first: Vec<_> = all
        .iter()
        .filter(|r| r.node_id == 0)
        .map(|r| r.rotation)
        .collect();
    let other: Vec<_> = all
        .iter()
        .filter(|r| r.node_id == 5)
        .map(|r| r.rotation)
        .collect();
    assert_eq!(first, other);
    assert_eq!(reader.beta_ranges().count(), 0);
}

/// Copies `robots/ur5-ros` (URDF, meshes, SRDF, robot.toml) into `dst`.
fn copy_vendor_robot(dst: &Path) {
    fn copy(from: &Path, to: &Path) {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(from).unwrap() {
            let e = e.unwrap();
            let target = to.join(e.file_name());
            if e.file_type().unwrap().is_dir() {
                copy(&e.path(), &target);
            } else {
                std::fs::copy(e.path(), target).unwrap();
            }
        }
    }
    copy(&repo().join("robots/ur5-ros"), dst);
}

fn manifest_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap()
}

#[test]
fn a_mesh_robot_records_its_files_and_a_changed_mesh_changes_the_table_id() {
    let tmp = tempfile::tempdir().unwrap();
    let robot = tmp.path().join("ur5-ros");
    copy_vendor_robot(&robot);
    let out = tmp.path().join("out");
    let robot_s = robot.to_str().unwrap();
    let mut args = vec!["--robot", robot_s];
    args.extend(SMALL);
    let first = generate(&out, &args);
    let m = manifest_json(&first);
    assert_eq!(m["format_version"], "2.1");
    let files = m["robot_files"].as_array().unwrap();
    let meshes = files.iter().filter(|f| f["role"] == "mesh").count();
    assert_eq!(meshes, 7, "{files:?}");
    let srdf: Vec<_> = files.iter().filter(|f| f["role"] == "srdf").collect();
    assert_eq!(srdf.len(), 1);
    assert_eq!(srdf[0]["path"], "ur5.srdf");
    let base = files
        .iter()
        .find(|f| f["path"].as_str().unwrap().ends_with("collision/base.stl"))
        .unwrap();
    let bytes = std::fs::read(robot.join("ur_description/meshes/ur5/collision/base.stl")).unwrap();
    assert_eq!(base["sha256"], graspmap_table::sha256_hex(&bytes));
    assert_eq!(m["robot_source"]["kind"], "dir");
    assert_eq!(m["robot_source"]["dir"], robot_s);
    // The metadata carries the same list.
    let reader = TableReader::open(&first).unwrap();
    assert_eq!(reader.meta().robot_files.len(), 8);

    // One byte of one mesh (an STL header byte: the shape is the same) makes another table.
    let mut changed = bytes.clone();
    changed[0] ^= 0x20;
    std::fs::write(
        robot.join("ur_description/meshes/ur5/collision/base.stl"),
        changed,
    )
    .unwrap();
    let second = generate(&out, &args);
    assert_ne!(first, second, "a changed mesh keeps the table id");
    // So does the SRDF.
    let srdf_path = robot.join("ur5.srdf");
    let text = std::fs::read_to_string(&srdf_path).unwrap();
    std::fs::write(&srdf_path, format!("{text}\n<!-- reviewed -->\n")).unwrap();
    let third = generate(&out, &args);
    assert_ne!(second, third, "a changed SRDF keeps the table id");
}

#[test]
fn no_reachable_row_of_the_vendor_ur5_collides_with_its_exact_meshes() {
    use graspmap_kinematics::{check_floor_exact, check_self_exact};
    let tmp = tempfile::tempdir().unwrap();
    let mut args = vec!["--robot", "robots/ur5-ros"];
    args.extend(SMALL);
    let dir = generate(tmp.path(), &args);
    let robot = Robot::from_dir(repo().join("robots/ur5-ros")).unwrap();
    let model = &robot.arm;
    let mut data = model.new_data();
    let reached: Vec<GraspRow> = rows(&dir).into_iter().filter(|r| r.reachable()).collect();
    assert!(reached.len() > 100, "{} reachable rows", reached.len());
    for row in &reached {
        let q = row.q.as_ref().unwrap();
        forward_kinematics(model, &mut data, q);
        assert_eq!(check_self_exact(model, &data), Contact::Free, "{q:?}");
        assert_eq!(check_floor_exact(model, &data), Contact::Free, "{q:?}");
    }
}

#[test]
fn a_bare_vendor_urdf_uses_its_package_paths_srdf_floor_and_home() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let out_s = out.to_str().unwrap();
    let srdf_out = tmp.path().join("written.srdf");
    let base = [
        "--urdf",
        "robots/ur5-ros/ur5.urdf",
        "--base-link",
        "base_link",
        "--tip-link",
        "tool0",
        "--quiet",
        "--out",
        out_s,
    ];
    // Without a package path the meshes are not found: bad input, naming the link, the path as
    // written and where it looked; nothing written.
    let o = table_gen(&base);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("package://ur_description/meshes/ur5/collision/") && err.contains("link"),
        "{err}"
    );
    assert!(!out.exists());
    // At the zero configuration the stretched arm's hulls reach below the floor through the base
    // frame: given as --home, bad input, naming what touches.
    let mut with_paths = base.to_vec();
    with_paths.extend(["--package-path", "robots/ur5-ros"]);
    let mut at_zero = with_paths.clone();
    at_zero.extend(["--home", "0,0,0,0,0,0"]);
    let o = table_gen(&at_zero);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("home") && err.contains("floor"), "{err}");
    assert!(!out.exists());
    // On a pedestal, with the vendor's SRDF, a home of the arm folded up: a table, and an SRDF
    // of every pair the run does not check.
    let mut args = with_paths.clone();
    args.extend([
        "--srdf",
        "robots/ur5-ros/ur5.srdf",
        "--floor-z",
        "-0.5",
        "--home",
        "0,-1.5707963267948966,1.5707963267948966,-1.5707963267948966,-1.5707963267948966,0",
        "--write-srdf",
        srdf_out.to_str().unwrap(),
    ]);
    args.extend(SMALL);
    let o = table_gen(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = std::fs::read_dir(out.join("ur5"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let m = manifest_json(&dir);
    assert_eq!(m["robot_source"]["kind"], "urdf");
    assert_eq!(m["robot_source"]["floor_z"], -0.5);
    assert_eq!(m["robot_source"]["srdf"], "robots/ur5-ros/ur5.srdf");
    let srdf = graspmap_kinematics::Srdf::from_file(&srdf_out).unwrap();
    let vendor =
        graspmap_kinematics::Srdf::from_file(repo().join("robots/ur5-ros/ur5.srdf")).unwrap();
    assert_eq!(srdf.pairs.len(), vendor.pairs.len());
    // The vendor's named states are kept, value for value.
    assert_eq!(srdf.states.len(), vendor.states.len());
    for (a, b) in srdf.states.iter().zip(&vendor.states) {
        assert_eq!(
            (&a.name, &a.group, &a.joints),
            (&b.name, &b.group, &b.joints)
        );
    }
    // The floor 0.5 m down: a configuration the floor at 0 forbids is in the table.
    assert!(
        rows(&dir)
            .iter()
            .any(|r| r.reachable() && r.position[2] < -0.1)
    );
}

#[test]
fn failures_while_running_exit_3_and_a_closed_pipe_is_quiet() {
    let tmp = tempfile::tempdir().unwrap();
    // The tables root is a file: the run cannot create its directories.
    let blocker = tmp.path().join("a-file");
    std::fs::write(&blocker, "").unwrap();
    let mut args = vec![
        "--robot",
        "robots/ur5",
        "--quiet",
        "--out",
        blocker.to_str().unwrap(),
    ];
    args.extend(SMALL);
    let o = table_gen(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.starts_with("table-gen: error: ") && err.contains("a-file"),
        "{err}"
    );
    // A full disk for the summary.
    let out = tmp.path().join("out");
    let mut args = vec![
        "--robot",
        "robots/ur5",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(SMALL);
    let full = Command::new(env!("CARGO_BIN_EXE_table-gen"))
        .current_dir(repo())
        .args(&args)
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&full.stderr);
    assert_eq!(full.status.code(), Some(3), "{err}");
    assert!(err.contains("stdout"), "{err}");
    // A closed pipe: the reader has gone, which is no error.
    let mut child = Command::new(env!("CARGO_BIN_EXE_table-gen"))
        .current_dir(repo())
        .args(&args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn without_a_home_a_vendor_arm_takes_the_srdf_state_or_a_searched_free_one() {
    let tmp = tempfile::tempdir().unwrap();
    let base = [
        "--urdf",
        "robots/ur5-ros/ur5.urdf",
        "--base-link",
        "base_link",
        "--tip-link",
        "tool0",
        "--package-path",
        "robots/ur5-ros",
        "--quiet",
    ];
    // With the vendor's SRDF: of its named states, `home` and `up` hold the arm straight up, at
    // a singularity; `test_configuration`, bent, is taken.
    let out = tmp.path().join("srdf");
    let mut args = base.to_vec();
    args.extend([
        "--srdf",
        "robots/ur5-ros/ur5.srdf",
        "--out",
        out.to_str().unwrap(),
    ]);
    args.extend(SMALL);
    let o = table_gen(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("no --home given") && err.contains("named state `test_configuration`"),
        "{err}"
    );
    assert!(
        err.contains("[1.54, -1.62, 1.4, -1.2, -1.6, -0.11]"),
        "{err}"
    );
    assert!(err.contains("named state `home`: free, but"), "{err}");
    // Without it: the zero pose touches the floor, so the search's free configuration nearest
    // it, which the run's own home check accepts (exit 0), the same on every run.
    let mut homes = Vec::new();
    for run in 0..2 {
        let out = tmp.path().join(format!("search{run}"));
        let mut args = base.to_vec();
        args.extend(["--out", out.to_str().unwrap()]);
        args.extend(SMALL);
        let o = table_gen(&args);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{err}");
        assert!(err.contains("of the search about the zero pose"), "{err}");
        let line = err
            .lines()
            .find(|l| l.contains("no --home given"))
            .expect("the home is said")
            .to_owned();
        homes.push(line);
    }
    assert_eq!(homes[0], homes[1]);
}

/// A three-joint arm whose second moving link is a ball about its joint, inside the base box:
/// the pair base–l2 touches at every configuration and is not adjacent.
const STUCK_URDF: &str = r#"<robot name="stuck">
  <link name="base"><collision><origin xyz="0 0 0.5"/><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l1"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l2"><collision><geometry><sphere radius="0.15"/></geometry></collision></link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l3"/>
</robot>
"#;

#[test]
fn an_srdf_that_leaves_a_pair_in_contact_everywhere_checked_is_named_with_the_way_out() {
    let tmp = tempfile::tempdir().unwrap();
    let urdf = tmp.path().join("stuck.urdf");
    std::fs::write(&urdf, STUCK_URDF).unwrap();
    let srdf = tmp.path().join("empty.srdf");
    std::fs::write(&srdf, "<robot name=\"stuck\"/>\n").unwrap();
    let written = tmp.path().join("written.srdf");
    let out = tmp.path().join("out");
    let args = [
        "--urdf",
        urdf.to_str().unwrap(),
        "--base-link",
        "base",
        "--tip-link",
        "l3",
        "--srdf",
        srdf.to_str().unwrap(),
        "--write-srdf",
        written.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let o = table_gen(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    // Every configuration collides: bad input, nothing of the table written.
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!out.exists());
    // The warning and the error name the pair and the way out; the home says how it was chosen.
    assert!(
        err.contains("warning") && err.contains("does not disable base–l2"),
        "{err}"
    );
    assert!(err.contains("--write-srdf"), "{err}");
    assert!(
        err.contains("no home was given") && err.contains("no free configuration"),
        "{err}"
    );
    // The SRDF written disables it; with it, the run finds a home and makes a table.
    let back = graspmap_kinematics::Srdf::from_file(&written).unwrap();
    assert!(
        back.pairs
            .iter()
            .any(|p| (p.link1.as_str(), p.link2.as_str(), p.reason.as_str())
                == ("base", "l2", "Always")),
        "{back:?}"
    );
    let mut fixed = args[..8].to_vec();
    fixed[7] = written.to_str().unwrap();
    fixed.extend(["--out", out.to_str().unwrap(), "--quiet"]);
    fixed.extend(SMALL);
    let o = table_gen(&fixed);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("does not disable"), "{err}");
}
