//! The entry points a program (or a binding) builds on: finding the table, a shared planner,
//! the options' checks, scenes as TOML and JSON and their errors, the deprecated paths, and the
//! bench's scene files.

use super::*;
use graspmap_query::{ErrorKind, find_table};
use std::sync::Arc;

#[test]
fn find_table_names_the_one_table_and_refuses_none_or_several() {
    let table = reference_table();
    let folder = repo().join("tables/reference/mobile-ur5");
    assert_eq!(find_table(&folder).unwrap(), table);
    assert_eq!(find_table(&table).unwrap(), table);
    // A sharded table without its merged manifest is a table directory by its part names.
    let tmp = tempfile::tempdir().unwrap();
    let one = tmp.path().join("v1-a");
    std::fs::create_dir(&one).unwrap();
    std::fs::write(one.join("grasps-1-of-2.parquet"), b"").unwrap();
    std::fs::create_dir(tmp.path().join("notes")).unwrap();
    std::fs::write(tmp.path().join("README"), b"").unwrap();
    assert_eq!(find_table(tmp.path()).unwrap(), one);
    assert_eq!(find_table(&one).unwrap(), one);
    // Two tables: both named, sorted.
    let two = tmp.path().join("v1-b");
    std::fs::create_dir(&two).unwrap();
    std::fs::write(two.join("manifest.json"), b"{}").unwrap();
    let err = find_table(tmp.path()).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Table);
    assert_eq!(err.path(), Some(tmp.path()));
    assert!(
        err.to_string()
            .ends_with("holds 2 tables (v1-a, v1-b); name one of them"),
        "{err}"
    );
    // No table at all.
    let err = find_table(tmp.path().join("notes")).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Table);
    assert!(err.to_string().contains("not a table directory"), "{err}");
    // A directory that does not exist: the I/O error is the cause.
    let missing = tmp.path().join("missing");
    let err = find_table(&missing).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Table);
    assert_eq!(err.path(), Some(missing.as_path()));
    let cause = std::error::Error::source(&err).expect("the I/O error");
    assert!(cause.downcast_ref::<std::io::Error>().is_some(), "{cause}");
}

#[test]
fn a_shared_planner_plans_as_a_borrowing_one() {
    let f = fixture();
    let shared = Planner::shared(
        Arc::new(f.index.clone()),
        Arc::new(f.robot.clone()),
        QueryOptions {
            top_k: 2,
            ..QueryOptions::default()
        },
    )
    .unwrap();
    let borrowed = planner(QueryOptions {
        top_k: 2,
        ..QueryOptions::default()
    });
    assert_eq!(shared.options(), borrowed.options());
    assert_eq!(shared.robot().name, "mobile-ur5");
    assert_eq!(shared.index().dir(), reference_table());
    for name in ["two-tables.toml", "far-table.toml", "high-shelf.toml"] {
        let s = scene(name);
        let (mut a, mut b) = (shared.plan(&s), borrowed.plan(&s));
        a.elapsed_ms = 0.0;
        b.elapsed_ms = 0.0;
        assert_eq!(a, b, "{name}");
    }
    // A shared planner is 'static: it moves into a thread.
    let s = scene("two-tables.toml");
    let there = std::thread::spawn(move || shared.plan(&s)).join().unwrap();
    assert_eq!(there.mode, Mode::Single);
}

#[test]
fn options_out_of_range_are_refused_by_name() {
    let f = fixture();
    let d = QueryOptions::default();
    let tol = graspmap_query::LookupTolerance {
        position: 0.05,
        rotation: 0.1,
    };
    let cases: Vec<(&str, QueryOptions)> = vec![
        (
            "weights.distance",
            QueryOptions {
                weights: graspmap_query::Weights {
                    distance: f64::NAN,
                    beta: 0.1,
                },
                ..d.clone()
            },
        ),
        (
            "weights.beta",
            QueryOptions {
                weights: graspmap_query::Weights {
                    distance: 1.0,
                    beta: f64::INFINITY,
                },
                ..d.clone()
            },
        ),
        (
            "footprint_margin",
            QueryOptions {
                footprint_margin: -0.1,
                ..d.clone()
            },
        ),
        (
            "support_tolerance",
            QueryOptions {
                support_tolerance: f64::NAN,
                ..d.clone()
            },
        ),
        (
            "tolerance.position",
            QueryOptions {
                tolerance: Some(graspmap_query::LookupTolerance {
                    position: 0.0,
                    ..tol
                }),
                ..d.clone()
            },
        ),
        (
            "tolerance.rotation",
            QueryOptions {
                tolerance: Some(graspmap_query::LookupTolerance {
                    rotation: f64::NAN,
                    ..tol
                }),
                ..d.clone()
            },
        ),
        (
            "height_tolerance",
            QueryOptions {
                height_tolerance: Some(-1.0),
                ..d.clone()
            },
        ),
        (
            "top_k",
            QueryOptions {
                top_k: 0,
                ..d.clone()
            },
        ),
        (
            "beam",
            QueryOptions {
                beam: 0,
                ..d.clone()
            },
        ),
        (
            "seeds_per_candidate",
            QueryOptions {
                seeds_per_candidate: 0,
                ..d.clone()
            },
        ),
        (
            "grid_resolution",
            QueryOptions {
                grid_resolution: 0.0,
                ..d.clone()
            },
        ),
        (
            "uniform_yaw_step",
            QueryOptions {
                uniform_yaw_step: f64::NAN,
                ..d.clone()
            },
        ),
    ];
    for (option, opts) in cases {
        let err = Planner::new(&f.index, &f.robot, opts).expect_err(option);
        assert_eq!(err.kind(), ErrorKind::InvalidOption, "{option}: {err}");
        assert_eq!(err.field(), Some(option), "{err}");
        assert!(
            err.to_string().starts_with(&format!("option {option}: ")),
            "{err}"
        );
    }
    // The edges of the ranges are valid.
    let edge = QueryOptions {
        footprint_margin: 0.0,
        support_tolerance: 0.0,
        height_tolerance: Some(0.0),
        max_checks: 0,
        tolerance: Some(tol),
        ..d
    };
    assert!(Planner::new(&f.index, &f.robot, edge).is_ok());
}

/// The TOML scene's fields as a JSON value.
fn as_json(toml_text: &str) -> serde_json::Value {
    serde_json::to_value(toml::from_str::<toml::Value>(toml_text).unwrap()).unwrap()
}

fn assert_same_scene(a: &Scene, b: &Scene) {
    assert_eq!(a.start, b.start);
    assert_eq!(a.obstacles, b.obstacles);
    assert_eq!(a.object, b.object);
    assert_eq!(a.grasps, b.grasps);
}

#[test]
fn json_scenes_are_the_toml_scenes() {
    let tmp = tempfile::tempdir().unwrap();
    for name in ["two-tables.toml", "far-table.toml", "high-shelf.toml"] {
        let path = repo().join("docs/examples").join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        let toml_scene = Scene::from_file(&path).unwrap();
        let value = as_json(&text);
        assert_same_scene(&Scene::from_json_value(value.clone()).unwrap(), &toml_scene);
        let json_text = serde_json::to_string(&value).unwrap();
        assert_same_scene(&Scene::from_json_str(&json_text).unwrap(), &toml_scene);
        // A .json file is read as JSON.
        let json_path = tmp.path().join(name.replace(".toml", ".json"));
        std::fs::write(&json_path, &json_text).unwrap();
        assert_same_scene(&Scene::from_file(&json_path).unwrap(), &toml_scene);
    }
}

#[test]
fn bad_json_scenes_name_the_field_path() {
    let good = as_json(BLOCK_ON_TABLE);
    let with = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v = good.clone();
        edit(&mut v);
        Scene::from_json_value(v).unwrap_err()
    };
    let cases: Vec<(serde_json::Value, &str)> = vec![
        (
            serde_json::json!({"start": {"x": 0.0}}),
            "start: missing field `y`",
        ),
        (
            {
                let mut v = good.clone();
                v["grasps"][0]["rpy"] = serde_json::json!([1.0, 2.0]);
                v
            },
            "grasps[0].rpy: invalid length 2, expected an array of length 3",
        ),
        (
            {
                let mut v = good.clone();
                v["obstacles"][0]["colour"] = serde_json::json!("red");
                v
            },
            "obstacles[0].colour: unknown field `colour`, expected one of `name`, `shape`, `center`, `size`, `yaw`, `radius`, `height`, `mesh`, `scale`, `xyz`, `rpy`, `pieces`",
        ),
        (
            {
                let mut v = good.clone();
                v["object"]["size"][0] = serde_json::json!("big");
                v
            },
            "object.size[0]: invalid type: string \"big\", expected f64",
        ),
    ];
    for (value, expected) in cases {
        let err = Scene::from_json_value(value).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Scene);
        assert_eq!(err.to_string(), format!("<scene>: {expected}"));
    }
    // Range checks are the TOML form's.
    let err = with(&|v| v["obstacles"][0]["size"][1] = serde_json::json!(-0.8));
    assert_eq!(err.field(), Some("obstacles[0].size"));
    assert_eq!(
        err.to_string(),
        "<scene>: obstacles[0].size: must be positive"
    );
    // Trailing text after the object.
    let text = format!("{} []", serde_json::to_string(&good).unwrap());
    let err = Scene::from_json_str(&text).unwrap_err();
    assert!(err.to_string().contains("trailing characters"), "{err}");
}

#[test]
fn scene_lengths_and_grasp_steps_are_bounded() {
    for (from, to, field) in [
        ("x = 0.0", "x = 1e300", "start"),
        (
            "center = [1.5, 0.0, 0.36]",
            "center = [1.5, 0.0, 1e9]",
            "obstacles[0].center",
        ),
        (
            "size = [0.8, 0.8, 0.72]",
            "size = [0.8, 2e4, 0.72]",
            "obstacles[0].size",
        ),
        (
            "pick = { xyz = [1.2, 0.0, 0.78] }",
            "pick = { xyz = [-1e5, 0.0, 0.78] }",
            "object.pick.xyz",
        ),
        ("step_deg = 10.0", "step_deg = 0.01", "grasps[0].step_deg"),
    ] {
        assert!(BLOCK_ON_TABLE.contains(from), "{from}");
        let err = Scene::from_toml_str(&BLOCK_ON_TABLE.replace(from, to)).unwrap_err();
        assert_eq!(err.field(), Some(field), "{err}");
    }
    // At the bounds a scene is valid.
    let edge = BLOCK_ON_TABLE
        .replace("x = 0.0", "x = -10000.0")
        .replace("step_deg = 10.0", "step_deg = 0.1");
    assert_eq!(
        Scene::from_toml_str(&edge)
            .unwrap()
            .grasps
            .instances()
            .len(),
        3600
    );
}

#[test]
#[allow(deprecated)]
fn the_old_search_paths_still_build_a_planner() {
    use graspmap_query::search;
    let f = fixture();
    let opts = search::QueryOptions {
        weights: search::Weights::default(),
        ..search::QueryOptions::default()
    };
    let planner: Result<search::Planner<'_>, search::PlanError> =
        search::Planner::new(&f.index, &f.robot, opts);
    let plan = planner.expect("planner").plan(&scene("two-tables.toml"));
    assert_eq!(plan.mode, Mode::Single);
    // A bad option through the old path is the crate's one error, with its kind.
    let err = search::Planner::new(
        &f.index,
        &f.robot,
        search::QueryOptions {
            top_k: 0,
            ..search::QueryOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(err.kind(), graspmap_query::ErrorKind::InvalidOption);
    assert_eq!(err.field(), Some("top_k"));
}

#[test]
fn bad_scenes_name_the_field() {
    let cases: [(&str, &str); 6] = [
        ("[start]\nx = 0.0\ny = 0.0\nz = 1.0\n", "z"),
        (
            &BLOCK_ON_TABLE.replace("size = [0.8, 0.8, 0.72]", "size = [0.8, -0.8, 0.72]"),
            "obstacles[0].size",
        ),
        (
            &BLOCK_ON_TABLE.replace("step_deg = 10.0", "step_deg = 0.0"),
            "grasps[0].step_deg",
        ),
        (
            &BLOCK_ON_TABLE.replace("free_axis = [0.0, 0.0, 1.0]", "free_axis = [0.0, 0.0, 0.0]"),
            "grasps[0].free_axis",
        ),
        (
            &BLOCK_ON_TABLE.replace("name = \"table\"", "name = \"table\"\nshape = \"cone\""),
            "obstacles[0].shape",
        ),
        (
            &BLOCK_ON_TABLE.replace("pick = { xyz = [1.2, 0.0, 0.78] }", ""),
            "pick",
        ),
    ];
    for (text, field) in cases {
        let err = Scene::from_toml_str(text).expect_err(field).to_string();
        assert!(err.contains(field), "error {err:?} does not name {field}");
    }
}

#[test]
fn the_bench_scene_files_are_the_seeded_sets() {
    let dir = repo().join("crates/query/benches/scenes");
    for far in [false, true] {
        for (i, text) in scenes::bench_set(far).iter().enumerate() {
            let path = dir.join(scenes::bench_file_name(far, i));
            let file = std::fs::read_to_string(&path).unwrap_or_else(|e| {
                panic!(
                    "{}: {e}; run `cargo run -p graspmap-query --example bench_scenes`",
                    path.display()
                )
            });
            let body: String = file
                .lines()
                .filter(|l| !l.starts_with("# Scene "))
                .map(|l| format!("{l}\n"))
                .collect();
            assert_eq!(
                &body,
                text,
                "{} is not the generated scene; run `cargo run -p graspmap-query --example bench_scenes`",
                path.display()
            );
            // And it reads back as the same scene.
            let (a, b) = (
                Scene::from_file(&path).unwrap(),
                Scene::from_toml_str(text).unwrap(),
            );
            assert_eq!(
                (a.start, &a.obstacles, &a.object),
                (b.start, &b.obstacles, &b.object)
            );
        }
    }
}
