//! The `base-pose` binary: its JSON, flags, exit codes, help, and its failures while running.

use super::*;
use std::process::Command;

pub(crate) fn base_pose(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_base-pose"))
        .current_dir(repo())
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn margin_and_tolerance_flags_reach_the_answer_and_bad_ones_exit_2() {
    let table = reference_table();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "--table",
            table.to_str().unwrap(),
            "--robot",
            "robots/mobile-ur5",
            "--scene",
            "docs/examples/two-tables.toml",
            "--json",
        ];
        args.extend_from_slice(extra);
        base_pose(&args)
    };
    let o = run(&["--max-tolerance", "--arm-margin", "0.05"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let t = &v["pick"]["base_tolerance"];
    assert_eq!(t["xy"].as_f64(), Some(0.03));
    assert!(t["max"]["xy"].as_f64().unwrap() >= 0.03, "{t}");
    let arm = v["pick"]["whole_body"]["clearance"]["arm"]["distance"]
        .as_f64()
        .unwrap();
    assert!(arm >= 0.05 - 1e-9, "{arm}");
    let o = run(&["--no-base-tolerance"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["pick"]["base_tolerance"]["xy"].as_f64(), Some(0.0));
    assert!(v["pick"]["base_tolerance"]["max"].is_null());
    let o = run(&["--gripper-margin=-0.01"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("gripper_margin"));
    let o = run(&["--no-base-tolerance", "--base-tolerance-xy", "0.05"]);
    assert_eq!(o.status.code(), Some(2), "the two contradict each other");
}

#[test]
fn json_output_has_the_documented_fields() {
    let table = reference_table();
    let o = base_pose(&[
        "--table",
        table.to_str().unwrap(),
        "--robot",
        "robots/mobile-ur5",
        "--scene",
        "docs/examples/far-table.toml",
        "--top",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["mode"], "two");
    assert!(v["reason"].is_string());
    assert!(v["elapsed_ms"].as_f64().unwrap() > 0.0);
    for phase in ["pick", "place"] {
        let p = &v[phase];
        for key in ["x", "y", "yaw"] {
            assert!(p["base"][key].is_f64(), "{phase}.base.{key}");
        }
        for key in ["arm_base_in_world", "hand_in_world", "hand_in_arm_base"] {
            let m = p[key].as_array().unwrap();
            assert_eq!(m.len(), 4);
            assert_eq!(
                m[3],
                serde_json::json!([0.0, 0.0, 0.0, 1.0]),
                "{phase}.{key}"
            );
        }
        assert_eq!(p["q"].as_array().unwrap().len(), 6);
        // The same joints by name: the URDF's, in `joint_names` order with `q`'s values.
        let names: Vec<&str> = v["joint_names"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap())
            .collect();
        assert_eq!(
            names,
            [
                "shoulder_pan_joint",
                "shoulder_lift_joint",
                "elbow_joint",
                "wrist_1_joint",
                "wrist_2_joint",
                "wrist_3_joint"
            ]
        );
        for (k, name) in names.iter().enumerate() {
            assert_eq!(p["joints"][name], p["q"][k], "{phase}.joints.{name}");
            assert_eq!(
                p["whole_body"]["joints"][name], p["whole_body"]["q"][k],
                "{phase}.whole_body.joints.{name}"
            );
        }
        // The whole configuration: mobile-ur5's own base joints carry the base pose, then the
        // arm's (nothing is held).
        assert_eq!(
            v["base_joint_names"],
            serde_json::json!(["base_x_joint", "base_y_joint", "base_yaw_joint"])
        );
        assert_eq!(v["held_joints"], serde_json::json!({}));
        for (at, c) in [
            (p, &p["configuration"]),
            (&p["whole_body"], &p["whole_body"]["configuration"]),
        ] {
            assert_eq!(c.as_object().unwrap().len(), 9, "{phase}: {c}");
            assert_eq!(c["base_x_joint"], at["base"]["x"]);
            assert_eq!(c["base_y_joint"], at["base"]["y"]);
            assert_eq!(c["base_yaw_joint"], at["base"]["yaw"]);
            for (k, name) in names.iter().enumerate() {
                assert_eq!(c[name], at["q"][k], "{phase}.configuration.{name}");
            }
        }
        assert_eq!(p["beta_range_deg"].as_array().unwrap().len(), 2);
        assert!(p["grasp"]["index"].is_u64());
        let w = &p["whole_body"];
        assert!(
            w["gain"].as_f64().unwrap() >= 0.0,
            "{phase}.whole_body.gain"
        );
        assert_eq!(w["q"].as_array().unwrap().len(), 6);
        assert!(w["base"]["x"].is_f64() && w["stop"].is_string());
        assert!(p["score"]["total"].is_f64());
    }
    assert_eq!(v["alternatives"].as_array().unwrap().len(), 1);
}

#[test]
fn exit_codes_and_errors() {
    let table = reference_table();
    let t = table.to_str().unwrap();
    let none = base_pose(&[
        "--table",
        t,
        "--robot",
        "robots/mobile-ur5",
        "--scene",
        "docs/examples/high-shelf.toml",
    ]);
    assert_eq!(none.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&none.stdout).contains("out of reach"));
    // The robot's directory holding one table is accepted as --table.
    let ok = base_pose(&[
        "--table",
        "tables/reference/mobile-ur5",
        "--robot",
        "robots/mobile-ur5",
        "--scene",
        "docs/examples/two-tables.toml",
        "--no-refine",
    ]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[start]\nx = 0.0\ny = 0.0\n[object]\nname = \"b\"\nsize = [0.1, 0.1, 0.1]\npick = { xyz = [1.0, 0.0, 0.5] }\ngrasps = []\n").unwrap();
    let o = base_pose(&[
        "--table",
        t,
        "--robot",
        "robots/mobile-ur5",
        "--scene",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.toml") && err.contains("grasps"), "{err}");
    // A table of another robot.
    let o = base_pose(&[
        "--table",
        t,
        "--robot",
        "robots/ur5",
        "--scene",
        "docs/examples/two-tables.toml",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("mobile"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = base_pose(&[
        "--table",
        "no/such/dir",
        "--robot",
        "robots/mobile-ur5",
        "--scene",
        "docs/examples/two-tables.toml",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/dir"));
    // A bad argument.
    let o = base_pose(&["--table", t, "--top", "many"]);
    assert_eq!(o.status.code(), Some(2));
}

fn two_tables_args(table: &Path) -> Vec<String> {
    [
        "--table",
        table.to_str().unwrap(),
        "--robot",
        "robots/mobile-ur5",
        "--scene",
        "docs/examples/two-tables.toml",
        "--json",
    ]
    .map(String::from)
    .to_vec()
}

#[test]
fn help_documents_the_exit_codes() {
    let o = base_pose(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    let help = String::from_utf8_lossy(&o.stdout);
    for line in [
        "0  a plan was found",
        "1  the run was valid",
        "2  bad input",
        "3  a failure while running",
    ] {
        assert!(help.contains(line), "--help lacks {line:?}:\n{help}");
    }
}

#[test]
fn a_full_disk_is_reported_with_exit_code_3() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("no /dev/full here: skipped");
        return;
    };
    let o = Command::new(env!("CARGO_BIN_EXE_base-pose"))
        .current_dir(repo())
        .args(two_tables_args(&reference_table()))
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.starts_with("base-pose: error: cannot write the plan to stdout: "),
        "{err}"
    );
}

#[test]
fn a_closed_pipe_ends_quietly_with_the_runs_code() {
    use std::process::Stdio;
    // A plan and no plan: the reader closes the pipe before the first byte either way.
    for (scene, code) in [
        ("docs/examples/two-tables.toml", 0),
        ("docs/examples/high-shelf.toml", 1),
    ] {
        let table = reference_table();
        let mut args = two_tables_args(&table);
        args[5] = scene.to_string();
        let mut child = Command::new(env!("CARGO_BIN_EXE_base-pose"))
            .current_dir(repo())
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(code), "{scene}");
        assert!(
            o.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn a_stale_table_is_bad_input() {
    // The reference table with its robot.toml edited: the digests no longer match.
    let dir = tempfile::tempdir().unwrap();
    let robot = dir.path().join("robot");
    std::fs::create_dir(&robot).unwrap();
    for entry in std::fs::read_dir(repo().join("robots/mobile-ur5")).unwrap() {
        let p = entry.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, robot.join(p.file_name().unwrap())).unwrap();
        }
    }
    let toml = robot.join("robot.toml");
    let text = std::fs::read_to_string(&toml).unwrap();
    std::fs::write(&toml, format!("{text}\n# edited\n")).unwrap();
    let mut args = two_tables_args(&reference_table());
    args[3] = robot.to_str().unwrap().to_string();
    let o = Command::new(env!("CARGO_BIN_EXE_base-pose"))
        .current_dir(repo())
        .args(&args)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("stale") && err.contains("robot.toml"), "{err}");
}
