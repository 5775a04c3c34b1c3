//! Tables of a robot with collision meshes and an SRDF (`robots/ur5-ros`): the validator loads
//! the same meshes and pairs as the generator, finds the robot from the manifest when not told,
//! and calls a table stale when a mesh or the SRDF changed.

use std::path::{Path, PathBuf};

use graspmap_robot::Robot;
use graspmap_table::{RobotSource, Sampling};
use graspmap_table_gen::{Job, Outcome, SolverSettings, run};

use crate::support::{issue_kinds, validate_cli};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A small grid: 3 radii × 3 pans × 3 tilts, 72 orientations.
fn small() -> Sampling {
    serde_json::from_str(
        r#"{"grid": {"r_min": 0.25, "r_max": 0.85, "r_step": 0.3, "pan_step_deg": 120,
                     "tilt_min_deg": 0, "tilt_max_deg": 90, "tilt_step_deg": 45},
            "orientations": {"scheme": "paper", "alpha_step_deg": 30, "beta_step_deg": 30}}"#,
    )
    .unwrap()
}

/// Generates the small table of `source` into `out`.
fn generate(source: &RobotSource, out: &Path) -> PathBuf {
    let robot =
        Robot::from_source_with(source, &graspmap_kinematics::PackageResolver::new()).unwrap();
    let solver = SolverSettings::for_model(&robot.arm);
    let job = Job {
        robot,
        sampling: small(),
        solver,
        out: out.to_path_buf(),
        threads: 0,
        shard: graspmap_table::Shard::UNSHARDED,
        resume: false,
        force: false,
        wave_nodes: 16,
        stop_after_waves: None,
    };
    let Outcome::Written(s) = run(&job, &|_| {}).unwrap() else {
        panic!("a fresh run writes a table");
    };
    s.dir
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

fn json(out: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): {}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

#[test]
fn a_mesh_robot_table_passes_against_its_robot_and_the_manifest_finds_it() {
    let tmp = tempfile::tempdir().unwrap();
    let robot = tmp.path().join("ur5-ros");
    copy_dir(&repo().join("robots/ur5-ros"), &robot);
    let dir = generate(
        &RobotSource::Dir { dir: robot.clone() },
        &tmp.path().join("out"),
    );
    let d = dir.to_str().unwrap();
    let told = validate_cli(&[d, "--robot", robot.to_str().unwrap(), "--json"]);
    let report = json(&told);
    assert_eq!(told.status.code(), Some(0), "{report:#}");
    assert_eq!(report["robot"]["source"], "argument");
    let files = report["robot"]["files"].as_array().unwrap();
    assert_eq!(files.len(), 8);
    assert!(files.iter().all(|f| f["matches"] == true));
    // Not told: the manifest names the directory.
    let found = validate_cli(&[d, "--json", "--fn-sample", "100"]);
    let report = json(&found);
    assert_eq!(found.status.code(), Some(0), "{report:#}");
    assert_eq!(report["robot"]["source"], "manifest");

    // A changed mesh (one STL header byte) makes the table stale, naming the mesh.
    let mesh = robot.join("ur_description/meshes/ur5/collision/forearm.stl");
    let mut bytes = std::fs::read(&mesh).unwrap();
    bytes[1] ^= 0x20;
    std::fs::write(&mesh, bytes).unwrap();
    let stale = validate_cli(&[d, "--json", "--fn-sample", "0"]);
    let report = json(&stale);
    assert_eq!(stale.status.code(), Some(2), "{report:#}");
    assert_eq!(report["verdict"], "stale");
    assert_eq!(issue_kinds(&report), ["stale"]);
    let message = report["issues"][0]["examples"][0]["message"]
        .as_str()
        .unwrap();
    assert!(message.contains("collision/forearm.stl"), "{message}");
}

#[test]
fn a_bare_urdf_table_is_checked_from_its_manifest_and_a_changed_srdf_is_stale() {
    let tmp = tempfile::tempdir().unwrap();
    let robot = tmp.path().join("ur5-ros");
    copy_dir(&repo().join("robots/ur5-ros"), &robot);
    let srdf = robot.join("ur5.srdf");
    let source = RobotSource::Urdf {
        urdf: robot.join("ur5.urdf"),
        base_link: "base_link".into(),
        tip_link: "tool0".into(),
        srdf: Some(srdf.clone()),
        package_paths: vec![robot.clone()],
        floor_z: -0.3,
        home: Some(vec![0.0, -1.4, 1.4, -1.4, -1.4, 0.0]),
    };
    let dir = generate(&source, &tmp.path().join("out"));
    let d = dir.to_str().unwrap();
    let out = validate_cli(&[d, "--json", "--fn-sample", "200"]);
    let report = json(&out);
    assert_eq!(out.status.code(), Some(0), "{report:#}");
    assert_eq!(report["robot"]["source"], "manifest");
    assert!(
        report["robot"]["dir"]
            .as_str()
            .unwrap()
            .ends_with("ur5.urdf")
    );
    let text = std::fs::read_to_string(&srdf).unwrap();
    std::fs::write(&srdf, text.replace("</robot>", "<!-- edited -->\n</robot>")).unwrap();
    let out = validate_cli(&[d, "--json", "--fn-sample", "0"]);
    let report = json(&out);
    assert_eq!(out.status.code(), Some(2), "{report:#}");
    assert_eq!(report["verdict"], "stale");
    assert!(
        report["issues"][0]["examples"][0]["message"]
            .as_str()
            .unwrap()
            .contains("srdf"),
        "{report:#}"
    );
}

#[test]
fn a_bare_urdf_table_without_a_home_is_checked_against_the_home_chosen_again() {
    // No home given: the loader chooses one (the search, the vendor's zero pose touching the
    // floor); the validator, loading the robot again from the manifest, chooses the same and
    // finds the table true and not stale.
    let tmp = tempfile::tempdir().unwrap();
    let robot = tmp.path().join("ur5-ros");
    copy_dir(&repo().join("robots/ur5-ros"), &robot);
    let source = RobotSource::Urdf {
        urdf: robot.join("ur5.urdf"),
        base_link: "base_link".into(),
        tip_link: "tool0".into(),
        srdf: None,
        package_paths: vec![robot.clone()],
        floor_z: 0.0,
        home: None,
    };
    let dir = generate(&source, &tmp.path().join("out"));
    let out = validate_cli(&[dir.to_str().unwrap(), "--json", "--fn-sample", "100"]);
    let report = json(&out);
    assert_eq!(out.status.code(), Some(0), "{report:#}");
    assert_eq!(report["robot"]["source"], "manifest");
    assert_eq!(
        report["robot"]["robot_toml_sha256"]["matches"], true,
        "{report:#}"
    );
}
