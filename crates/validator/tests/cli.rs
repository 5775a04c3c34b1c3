//! `table-validate` end to end: exit codes, reports, figures, and one corruption per rule.

use std::path::Path;
use std::sync::Arc;

use arrow_array::{Array, BooleanArray, RecordBatch};
use graspmap_table::read::open_file;
use graspmap_table::write::{FileWriter, grasps_batch, nodes_batch};
use graspmap_table::{
    FileKind, FormatVersion, GraspRow, NodeRow, Status, TableReader, WriterOptions,
};

use crate::support::{
    find, fixture, fresh, issue_kinds, read_rows, rewrite_batch, rewrite_grasps, robot_dir,
    validate_cli, validate_json,
};

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts that the table in `dir` is invalid with exactly the issue kind `kind`.
fn assert_only(dir: &Path, kind: &str) -> serde_json::Value {
    let (code, json) = validate_json(dir, &["--fn-sample", "0"]);
    assert_eq!(issue_kinds(&json), vec![kind.to_owned()], "{json:#}");
    assert_eq!(code, 2, "{json:#}");
    assert_eq!(json["exit_code"], 2);
    assert_eq!(json["verdict"], "invalid");
    json
}

/// Asserts that `table-validate` calls the table in `dir` unreadable, naming `needle`.
fn assert_unreadable(dir: &Path, needle: &str) {
    let robot = robot_dir();
    let out = validate_cli(&[
        dir.to_str().unwrap(),
        "--robot",
        robot.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("unreadable") && err.contains(needle), "{err}");
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["verdict"], "unreadable");
    assert!(json["error"].as_str().unwrap().contains(needle), "{json:#}");
}

#[test]
fn a_fresh_table_exits_0_with_a_text_report() {
    let (_tmp, dir) = fresh(1);
    let robot = robot_dir();
    let out = validate_cli(&[dir.to_str().unwrap(), "--robot", robot.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    for section in [
        "== Integrity",
        "== Coverage",
        "by radius shell",
        "by height slice",
        "β ranges",
        "== Forward kinematics",
        "== False negatives",
        "95 % Wilson CI",
        "estimated recall",
        "PASS (exit code 0)",
    ] {
        assert!(text.contains(section), "missing {section:?} in\n{text}");
    }
    assert!(!text.contains("[FAIL]"), "{text}");
    // No progress bar on a pipe.
    assert!(stderr(&out).is_empty(), "{}", stderr(&out));
}

#[test]
fn thresholds_give_exit_code_1_on_a_valid_table() {
    let (_tmp, dir) = fresh(1);
    let (code, json) = validate_json(&dir, &["--fn-sample", "0", "--min-coverage", "0.9"]);
    assert_eq!(code, 1);
    assert_eq!(json["verdict"], "below_threshold");
    assert_eq!(json["thresholds"]["min_coverage"]["pass"], false);
    let (code, _) = validate_json(&dir, &["--fn-sample", "0", "--min-coverage", "0.05"]);
    assert_eq!(code, 0);
    // The fixture's sweep (RMRC from home, then LM from its last iterate) misses some reachable
    // poses, so a strict false-negative bound fails and a loose one passes.
    let (code, json) = validate_json(
        &dir,
        &["--fn-sample", "80", "--max-false-negative", "0.001"],
    );
    assert_eq!(code, 1, "{json:#}");
    assert!(
        json["false_negatives"]["estimate"]["share"]
            .as_f64()
            .unwrap()
            > 0.001
    );
    let (code, _) = validate_json(&dir, &["--fn-sample", "80", "--max-false-negative", "0.9"]);
    assert_eq!(code, 0);
    // The same on the estimated recall.
    let (code, json) = validate_json(&dir, &["--fn-sample", "80", "--min-recall", "0.999"]);
    assert_eq!(code, 1, "{json:#}");
    let recall = json["false_negatives"]["recall"]["recall"]
        .as_f64()
        .unwrap();
    assert!(recall < 0.999, "{recall}");
    assert_eq!(json["thresholds"]["min_recall"]["pass"], false);
    assert_eq!(
        json["thresholds"]["min_recall"]["value"].as_f64(),
        Some(recall)
    );
    let (code, json) = validate_json(&dir, &["--fn-sample", "80", "--min-recall", "0.5"]);
    assert_eq!(code, 0, "{json:#}");
    assert_eq!(json["thresholds"]["min_recall"]["pass"], true);
}

#[test]
fn the_report_does_not_depend_on_the_thread_count() {
    let (_tmp, dir) = fresh(2);
    let strip = |mut v: serde_json::Value| {
        fn walk(v: &mut serde_json::Value) {
            match v {
                serde_json::Value::Object(m) => {
                    m.remove("elapsed_s");
                    m.values_mut().for_each(walk);
                }
                serde_json::Value::Array(a) => a.iter_mut().for_each(walk),
                _ => {}
            }
        }
        walk(&mut v);
        v
    };
    for estimator in ["analytic", "global"] {
        let args = |threads| {
            [
                "--threads",
                threads,
                "--fn-sample",
                "60",
                "--fn-estimator",
                estimator,
            ]
        };
        let (c1, serial) = validate_json(&dir, &args("1"));
        let (c2, parallel) = validate_json(&dir, &args("2"));
        assert_eq!((c1, c2), (0, 0));
        assert_eq!(
            serial["false_negatives"]["estimator"]["name"]
                .as_str()
                .map(|n| n.starts_with(&estimator[..4])),
            Some(true)
        );
        assert_eq!(strip(serial), strip(parallel));
    }
}

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    let header = (be(16), be(20));
    // And the whole image decodes.
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), header);
    // Not a blank canvas: drawn pixels of several colours.
    let distinct: std::collections::BTreeSet<&[u8]> = buf.chunks(3).collect();
    assert!(
        distinct.len() > 10,
        "{} has {} colours",
        path.display(),
        distinct.len()
    );
    header
}

#[test]
fn figures_are_valid_png_files() {
    let (tmp, dir) = fresh(1);
    let plots = tmp.path().join("plots");
    let robot = robot_dir();
    let out = validate_cli(&[
        dir.to_str().unwrap(),
        "--robot",
        robot.to_str().unwrap(),
        "--fn-sample",
        "0",
        "--plot",
        plots.to_str().unwrap(),
        "--plot-height",
        "0.3",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    for name in ["reachability_rz.png", "top_view.png", "beta_widths.png"] {
        assert_eq!(png_size(&plots.join(name)), (960, 720), "{name}");
    }
}

#[test]
fn bad_arguments_and_a_robot_that_does_not_load_exit_2() {
    // Clap's usage errors.
    let out = validate_cli(&["--no-such-flag"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let out = validate_cli(&["a-table", "--fn-sample", "many"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    // A setting out of range, named.
    let (_tmp, dir) = fresh(1);
    let robot = robot_dir();
    let out = validate_cli(&[
        dir.to_str().unwrap(),
        "--robot",
        robot.to_str().unwrap(),
        "--min-coverage",
        "1.5",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.starts_with("table-validate: error: ") && err.contains("min_coverage"),
        "{err}"
    );
    // A robot directory that does not load, naming the file.
    let out = validate_cli(&[dir.to_str().unwrap(), "--robot", "/nonexistent/robot"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.starts_with("table-validate: error: ") && err.contains("/nonexistent/robot/robot.toml"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn help_lists_the_exit_codes_and_exits_0() {
    let out = validate_cli(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("--max-false-negative"), "{help}");
    for code in [
        "0  every check passed",
        "1  the table is valid",
        "2  bad input",
        "3  a failure while running",
    ] {
        assert!(help.contains(code), "missing {code:?} in\n{help}");
    }
    let out = validate_cli(&["--version"]);
    assert_eq!(out.status.code(), Some(0));
}

#[test]
fn figures_that_cannot_be_written_exit_3() {
    let (tmp, dir) = fresh(1);
    // The figure directory would have to be made inside a regular file.
    let file = tmp.path().join("not-a-directory");
    std::fs::write(&file, "x").unwrap();
    let plots = file.join("plots");
    let robot = robot_dir();
    let out = validate_cli(&[
        dir.to_str().unwrap(),
        "--robot",
        robot.to_str().unwrap(),
        "--fn-sample",
        "0",
        "--plot",
        plots.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.starts_with("table-validate: error: cannot write the figures into")
            && err.contains("not-a-directory"),
        "{err}"
    );
}

#[test]
fn a_closed_pipe_ends_quietly_with_the_runs_code() {
    let (_tmp, dir) = fresh(1);
    let robot = robot_dir();
    let run = |extra: &[&str]| {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_table-validate"))
            .arg(&dir)
            .arg("--robot")
            .arg(&robot)
            .args(["--fn-sample", "0"])
            .args(extra)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes away before the report is written.
        drop(child.stdout.take());
        child.wait_with_output().unwrap()
    };
    let out = run(&[]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(out.stderr.is_empty(), "{}", stderr(&out));
    // A threshold not met keeps its code 1.
    let out = run(&["--json", "--min-coverage", "0.99"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(out.stderr.is_empty(), "{}", stderr(&out));
}

#[test]
fn a_full_disk_is_reported_and_exits_3() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return; // no /dev/full on this system
    };
    let (_tmp, dir) = fresh(1);
    let robot = robot_dir();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_table-validate"))
        .arg(&dir)
        .arg("--robot")
        .arg(&robot)
        .args(["--fn-sample", "0"])
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.starts_with("table-validate: error: cannot write the report to stdout"),
        "{err}"
    );
}

// --- one corruption per rule -------------------------------------------------------------------

#[test]
fn a_truncated_parquet_file_is_unreadable() {
    let (_tmp, dir) = fresh(1);
    let path = dir.join("grasps.parquet");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    assert_unreadable(&dir, "grasps.parquet");
}

#[test]
fn a_missing_shard_is_unreadable() {
    let (_tmp, dir) = fresh(3);
    for f in [
        "grasps-2-of-3.parquet",
        "nodes-2-of-3.parquet",
        "beta_ranges-2-of-3.parquet",
        "manifest-2-of-3.json",
    ] {
        std::fs::remove_file(dir.join(f)).unwrap();
    }
    assert_unreadable(&dir, "grasps-2-of-3.parquet");
}

#[test]
fn a_duplicated_shard_is_unreadable() {
    let (_tmp, dir) = fresh(3);
    std::fs::copy(
        dir.join("grasps-2-of-3.parquet"),
        dir.join("grasps-02-of-3.parquet"),
    )
    .unwrap();
    assert_unreadable(&dir, "grasps-02-of-3.parquet");
}

#[test]
fn an_unknown_format_version_is_unreadable() {
    let (_tmp, dir) = fresh(1);
    let path = dir.join("grasps.parquet");
    let mut meta = open_file(&path, FileKind::Grasps).unwrap().meta;
    meta.format_version = FormatVersion::new(3, 0);
    let batch = grasps_batch(&read_rows(&dir), meta.n_joints()).unwrap();
    rewrite_batch(&path, &meta, &batch);
    assert_unreadable(&dir, "format version 3.0 is not supported");
}

#[test]
fn a_changed_urdf_makes_the_table_stale() {
    let (tmp, dir) = fresh(1);
    let robot = tmp.path().join("ur5-edited");
    std::fs::create_dir(&robot).unwrap();
    for f in ["robot.toml", "ur5.urdf"] {
        std::fs::copy(robot_dir().join(f), robot.join(f)).unwrap();
    }
    let urdf = robot.join("ur5.urdf");
    let text = std::fs::read_to_string(&urdf).unwrap();
    std::fs::write(&urdf, text.replace("</robot>", "<!-- edited -->\n</robot>")).unwrap();
    let out = validate_cli(&[
        dir.to_str().unwrap(),
        "--robot",
        robot.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["verdict"], "stale");
    assert_eq!(issue_kinds(&json), vec!["stale"]);
    assert_eq!(json["robot"]["urdf_sha256"]["matches"], false);
    assert_eq!(json["robot"]["robot_toml_sha256"]["matches"], true);
}

#[test]
fn an_altered_q_is_an_fk_mismatch() {
    let (_tmp, dir) = fresh(1);
    let mut rows = read_rows(&dir);
    let i = find(&rows, GraspRow::reachable);
    rows[i].q.as_mut().unwrap()[4] += 0.05;
    rewrite_grasps(&dir, &rows);
    let json = assert_only(&dir, "fk_mismatch");
    let example = &json["issues"][0]["examples"][0];
    assert_eq!(example["node_id"], rows[i].node_id);
    assert_eq!(example["orient_id"], rows[i].orient_id);
    assert_eq!(json["issues"][0]["count"], 1);
}

#[test]
fn a_nan_is_a_non_finite_value() {
    let (_tmp, dir) = fresh(1);
    let mut rows = read_rows(&dir);
    let i = find(&rows, GraspRow::reachable);
    rows[i].q.as_mut().unwrap()[2] = f64::NAN;
    let j = find(&rows, |r| r.status == Status::NotConverged);
    rows[j].rot_err = Some(f64::INFINITY);
    rewrite_grasps(&dir, &rows);
    let json = assert_only(&dir, "non_finite");
    assert_eq!(json["issues"][0]["count"], 2);
}

#[test]
fn a_q_outside_its_limits_is_a_joint_limit_violation() {
    let (_tmp, dir) = fresh(1);
    let mut rows = read_rows(&dir);
    let i = find(&rows, GraspRow::reachable);
    rows[i].q.as_mut().unwrap()[0] = 7.0; // the UR5's limits are ±2π
    rewrite_grasps(&dir, &rows);
    let json = assert_only(&dir, "joint_limit");
    let message = json["issues"][0]["examples"][0]["message"]
        .as_str()
        .unwrap();
    assert!(message.contains("q[0] = 7"), "{message}");
}

#[test]
fn a_reachable_row_without_q() {
    let (_tmp, dir) = fresh(1);
    let mut rows = read_rows(&dir);
    let i = find(&rows, GraspRow::reachable);
    rows[i].q = None;
    rewrite_grasps(&dir, &rows);
    assert_only(&dir, "reachable_without_q");
}

#[test]
fn an_unreachable_row_with_q() {
    let (_tmp, dir) = fresh(1);
    let mut rows = read_rows(&dir);
    let i = find(&rows, |r| r.status == Status::NotConverged);
    rows[i].q = Some(vec![0.0; 6]);
    rewrite_grasps(&dir, &rows);
    assert_only(&dir, "q_without_reachable");
}

#[test]
fn a_reachable_flag_that_contradicts_the_status() {
    let (_tmp, dir) = fresh(1);
    let rows = read_rows(&dir);
    let i = find(&rows, |r| r.status == Status::NotConverged);
    let path = dir.join("grasps.parquet");
    let meta = open_file(&path, FileKind::Grasps).unwrap().meta;
    let batch = grasps_batch(&rows, meta.n_joints()).unwrap();
    let col = batch.schema().index_of("reachable").unwrap();
    let old = batch
        .column(col)
        .as_any()
        .downcast_ref::<BooleanArray>()
        .unwrap();
    let flipped: BooleanArray = (0..old.len())
        .map(|k| Some(old.value(k) || k == i))
        .collect();
    let mut columns = batch.columns().to_vec();
    columns[col] = Arc::new(flipped);
    let batch = RecordBatch::try_new(batch.schema(), columns).unwrap();
    rewrite_batch(&path, &meta, &batch);
    assert_only(&dir, "reachable_status");
}

#[test]
fn manifest_counts_that_disagree_with_the_files() {
    let (_tmp, dir) = fresh(1);
    let path = dir.join("manifest.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let reachable = manifest["counts"]["reachable"].as_u64().unwrap();
    manifest["counts"]["reachable"] = (reachable + 1).into();
    std::fs::write(&path, serde_json::to_string_pretty(&manifest).unwrap()).unwrap();
    let json = assert_only(&dir, "counts");
    let message = json["issues"][0]["examples"][0]["message"]
        .as_str()
        .unwrap();
    assert!(message.contains(&format!("{}", reachable + 1)), "{message}");
}

#[test]
fn a_nodes_row_that_disagrees_with_the_grasps_rows() {
    let (_tmp, dir) = fresh(1);
    let path = dir.join("nodes.parquet");
    let meta = open_file(&path, FileKind::Nodes).unwrap().meta;
    let mut nodes: Vec<NodeRow> = TableReader::open(&dir)
        .unwrap()
        .nodes()
        .collect::<Result<_, _>>()
        .unwrap();
    let i = nodes.iter().position(|n| n.reachable_count > 0).unwrap();
    nodes[i].reachable_count -= 1;
    let mut w =
        FileWriter::create(&path, FileKind::Nodes, &meta, &WriterOptions::default()).unwrap();
    w.write(&nodes_batch(&nodes)).unwrap();
    w.close().unwrap().commit().unwrap();
    let json = assert_only(&dir, "nodes");
    assert_eq!(
        json["issues"][0]["examples"][0]["node_id"],
        nodes[i].node_id
    );
}

#[test]
fn a_missing_row_breaks_the_orientation_count_and_the_counts() {
    let (_tmp, dir) = fresh(1);
    let mut rows = read_rows(&dir);
    let removed = rows.remove(100);
    rewrite_grasps(&dir, &rows);
    let (code, json) = validate_json(&dir, &["--fn-sample", "0"]);
    assert_eq!(code, 2);
    assert_eq!(issue_kinds(&json), vec!["counts", "orientation_count"]);
    let example = &json["issues"][1]["examples"][0];
    assert_eq!(example["node_id"], removed.node_id);
    assert!(
        example["message"]
            .as_str()
            .unwrap()
            .contains(&format!("orientation {} is missing", removed.orient_id))
    );
    // The fixture rows are untouched.
    assert_eq!(fixture().rows.len(), rows.len() + 1);
}
