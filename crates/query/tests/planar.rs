//! A mobile manipulator whose URDF has no base joints (`robots/mobile-ur5-planar`: the tree starts
//! at the base body, and `robot.toml` leaves the base link, the mount, the arm base height and the
//! footprint to the URDF) plans exactly as the same robot with its three base joints in the URDF
//! (`robots/mobile-ur5`), on every example scene; only the names of the base joints differ.

use super::*;

use serde_json::Value;

/// Whether two answers agree: every number within `1e-9` (relative above 1), every other value
/// equal but the obstacle a clearance names where two are equally near, keys that name the base
/// joints or time the query left out.
fn same(a: &Value, b: &Value, at: &str, differences: &mut Vec<String>) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() > 1e-9 * x.abs().max(1.0) {
                differences.push(format!("{at}: {x} vs {y}"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            let skip = ["base_joint_names", "configuration", "elapsed_ms"];
            let keys = |o: &serde_json::Map<String, Value>| {
                o.keys()
                    .filter(|k| !skip.contains(&k.as_str()))
                    .cloned()
                    .collect::<Vec<_>>()
            };
            if keys(x) != keys(y) {
                differences.push(format!("{at}: keys {:?} vs {:?}", keys(x), keys(y)));
                return;
            }
            for k in keys(x) {
                // Two obstacles at the same clearance (within rounding: the derived footprint's
                // corners are the given ones to 1e-16) may be named either way.
                if k == "to" && x.contains_key("distance") {
                    let mut d = Vec::new();
                    same(&x["distance"], &y["distance"], at, &mut d);
                    if d.is_empty() {
                        continue;
                    }
                }
                same(&x[&k], &y[&k], &format!("{at}.{k}"), differences);
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                same(p, q, &format!("{at}[{i}]"), differences);
            }
        }
        _ if a == b => {}
        _ => differences.push(format!("{at}: {a} vs {b}")),
    }
}

#[test]
fn a_virtual_planar_base_plans_as_the_base_joints_in_the_urdf_do() {
    let out = tempfile::tempdir().unwrap();
    let table = coarse_table("mobile-ur5-planar", out.path());
    let planar = MobileRobot::from_dir(repo().join("robots/mobile-ur5-planar")).unwrap();
    assert_eq!(
        planar.footprint_source,
        graspmap_query::FootprintSource::Collision {
            links: vec!["mobile_base".into(), "base_link".into()]
        }
    );
    let index = TableIndex::load(&table, planar.symmetry()).unwrap();
    let f = fixture();
    let opts = QueryOptions {
        top_k: 3,
        ..QueryOptions::default()
    };
    let ours = Planner::new(&index, &planar, opts.clone()).unwrap();
    let theirs = Planner::new(&f.index, &f.robot, opts).unwrap();
    // The example scenes and the query bench's 120.
    let mut scenes: Vec<(String, Scene)> = Vec::new();
    for entry in std::fs::read_dir(repo().join("docs/examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            scenes.push((path.display().to_string(), Scene::from_file(&path).unwrap()));
        }
    }
    for far in [false, true] {
        for (i, text) in scenes::bench_set(far).iter().enumerate() {
            let name = scenes::bench_file_name(far, i);
            scenes.push((name, Scene::from_toml_str(text).unwrap()));
        }
    }
    let mut answered = 0;
    for (name, scene) in &scenes {
        let (a, b) = (ours.plan(scene), theirs.plan(scene));
        answered += usize::from(a.mode != Mode::None);
        let (ja, jb) = (a.to_json(), b.to_json());
        let mut differences = Vec::new();
        same(&ja, &jb, "plan", &mut differences);
        assert!(differences.is_empty(), "{name}: {differences:#?}");
        // The base pose is the virtual base's joints, by MoveIt's names.
        assert_eq!(
            ja["base_joint_names"],
            serde_json::json!(["base/x", "base/y", "base/theta"])
        );
        if let Some(pick) = ja["pick"].as_object().filter(|p| !p["q"].is_null()) {
            assert_eq!(pick["configuration"]["base/x"], pick["base"]["x"]);
            assert_eq!(pick["configuration"]["base/theta"], pick["base"]["yaw"]);
        }
    }
    assert!(
        scenes.len() >= 123 && answered >= 100,
        "{answered} of {} answered",
        scenes.len()
    );
}
