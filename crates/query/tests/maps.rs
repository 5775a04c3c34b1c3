//! Scenes on an occupancy map (`map = "room.yaml"`, `graspmap_query::map`): the example across
//! two rooms, a closed door, 100 seeded tasks on a generated 20 m × 20 m building, and bad maps.
//! Every returned footprint is checked against the map by an independent rasterisation: points
//! every centimetre inside the footprint polygon, none on a blocked cell.

use std::sync::Arc;

use graspmap_query::map::{Cell, OccupancyMap, UnknownCells};
use graspmap_query::{ErrorKind, Phase};

use super::*;
use crate::building::{Rng, building, task_scene, write_map};

/// Whether the footprint of `robot` at `base` covers a cell of `map` that blocks the base,
/// found by sampling the polygon every centimetre (its edges included) and looking each point
/// up on its own.
fn footprint_on_blocked_cell(robot: &MobileRobot, map: &OccupancyMap, base: &BasePose) -> bool {
    footprint_on_blocked_cell_at(robot, map, base, 0.01)
}

/// The first pose along `route` (its waypoints joined by straight moves, the heading turned the
/// short way) whose footprint covers a blocked cell, sampled every `step` (m, or rad times the
/// footprint's radius) and rasterised every `step`.
fn route_on_blocked_cell(
    robot: &MobileRobot,
    map: &OccupancyMap,
    route: &[BasePose],
    step: f64,
) -> Option<BasePose> {
    let radius = robot.footprint.iter().map(|p| p.norm()).fold(0.0, f64::max);
    for w in route.windows(2) {
        let (a, b) = (w[0], w[1]);
        let turn = (b.yaw - a.yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let along = (b.x - a.x).hypot(b.y - a.y);
        let n = ((along.max(turn.abs() * radius)) / step).ceil().max(1.0) as usize;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let p = BasePose::new(
                a.x + t * (b.x - a.x),
                a.y + t * (b.y - a.y),
                a.yaw + t * turn,
            );
            if footprint_on_blocked_cell_at(robot, map, &p, step) {
                return Some(p);
            }
        }
    }
    None
}

fn footprint_on_blocked_cell_at(
    robot: &MobileRobot,
    map: &OccupancyMap,
    base: &BasePose,
    step: f64,
) -> bool {
    let (s, c) = base.yaw.sin_cos();
    let world =
        |p: &Vector2<f64>| Vector2::new(base.x + c * p.x - s * p.y, base.y + s * p.x + c * p.y);
    let poly: Vec<Vector2<f64>> = robot.footprint.iter().map(world).collect();
    let (mut lo, mut hi) = (poly[0], poly[0]);
    for p in &poly {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let inside = |p: Vector2<f64>| {
        (0..poly.len()).all(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            (b - a).perp(&(p - a)) >= -1e-12
        })
    };
    let (nx, ny) = (
        ((hi.x - lo.x) / step).ceil() as usize,
        ((hi.y - lo.y) / step).ceil() as usize,
    );
    for i in 0..=nx {
        for j in 0..=ny {
            let p = Vector2::new(
                (lo.x + i as f64 * step).min(hi.x),
                (lo.y + j as f64 * step).min(hi.y),
            );
            if inside(p) && map.blocked_at(p.x, p.y) {
                return true;
            }
        }
    }
    // The vertices themselves.
    poly.iter().any(|p| map.blocked_at(p.x, p.y))
}

/// Every base pose of `plan` (the table's and the whole body's).
fn bases(plan: &Plan) -> Vec<BasePose> {
    let mut out = Vec::new();
    for p in [&plan.pick, &plan.place].into_iter().flatten() {
        out.push(p.base);
        if let Some(w) = &p.whole_body {
            out.push(w.base);
        }
    }
    out
}

#[test]
fn the_room_example_plans_through_the_doorway_and_its_footprints_are_clear() {
    let setup = fixture();
    let planner = planner(QueryOptions::default());
    let scene = scene("room.toml");
    let map = scene.map.clone().expect("room.toml names a map");
    assert_eq!(map.size(), (160, 120));
    let plan = planner.plan(&scene);
    assert_eq!(plan.mode, Mode::Two, "{:?}", plan.reason);
    for b in bases(&plan) {
        assert!(!footprint_on_blocked_cell(&setup.robot, &map, &b), "{b:?}");
    }
    // The drives as waypoints: from the start to the pick pose, on to the place pose; each
    // clear of the map all along, at its headings.
    for p in [&plan.pick, &plan.place].into_iter().flatten() {
        let route = p.drive.as_ref().expect("a drive on a map");
        assert_eq!(route.last(), Some(&p.base));
        // Through the wall at x = 3.05 once, in the doorway, on the way to the place only.
        let crossings: Vec<f64> = route
            .windows(2)
            .filter(|w| (w[0].x - 3.05) * (w[1].x - 3.05) <= 0.0 && w[0].x != w[1].x)
            .map(|w| w[0].y + (3.05 - w[0].x) / (w[1].x - w[0].x) * (w[1].y - w[0].y))
            .collect();
        assert_eq!(
            crossings.len(),
            usize::from(p.phase == Phase::Place),
            "{route:?}"
        );
        assert!(
            crossings.iter().all(|y| (1.4..2.6).contains(y)),
            "{crossings:?}"
        );
        assert_eq!(route_on_blocked_cell(&setup.robot, &map, route, 0.01), None);
        let length: f64 = route
            .windows(2)
            .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
            .sum();
        assert!(
            (length - p.path_length.unwrap()).abs() < 1e-6,
            "{length} {:?}",
            p.path_length
        );
    }
    // The drive between the poses goes through the doorway: longer than the straight line.
    let (pick, place) = (plan.pick.as_ref().unwrap(), plan.place.as_ref().unwrap());
    let drive = place.path_length.unwrap();
    let straight = (pick.base.x - place.base.x).hypot(pick.base.y - place.base.y);
    assert!(drive > straight + 0.05, "{drive} {straight}");

    // The same rooms with the doorway walled up: the place is out of reach of any drive.
    let (w, h) = map.size();
    let mut cells = Vec::with_capacity(w * h);
    for row in 0..h {
        let y = -1.0 + (h - 1 - row) as f64 * 0.05 + 0.025;
        for col in 0..w {
            let x = -1.0 + col as f64 * 0.05 + 0.025;
            let wall = (3.0..3.1).contains(&x);
            cells.push(if wall {
                Cell::Occupied
            } else {
                map.cell_at(x, y).unwrap()
            });
        }
    }
    let closed =
        OccupancyMap::from_cells(&cells, w, map.info().clone(), UnknownCells::Occupied).unwrap();
    let walled = scene.clone().with_map(Arc::new(closed)).unwrap();
    let plan = planner.plan(&walled);
    assert_eq!(plan.mode, Mode::None);
    let why = plan.reason.as_ref().unwrap().to_string();
    assert!(why.contains("cannot drive"), "{why}");

    // Without the map the footprints would stand anywhere the boxes allow; with unknown cells
    // free the unseen corner is no obstacle.
    assert_eq!(map.cell_at(6.5, 4.5), Some(Cell::Unknown));
    assert!(map.blocked_at(6.5, 4.5));
}

#[test]
fn on_a_20_m_building_no_returned_footprint_stands_on_a_blocked_cell() {
    let setup = fixture();
    let planner = planner(QueryOptions::default());
    let b = building(7, 4);
    assert_eq!(b.map.size(), (400, 400));
    // The map as files reads back to the same cells.
    let dir = tempfile::tempdir().unwrap();
    let read = OccupancyMap::load(write_map(&b, dir.path()), UnknownCells::Occupied).unwrap();
    for (x, y) in [
        (0.05, 0.05),
        (5.0, 2.5),
        (5.0, 1.0),
        (10.3, 7.7),
        (19.97, 19.97),
    ] {
        assert_eq!(read.cell_at(x, y), b.map.cell_at(x, y), "({x}, {y})");
    }
    // The common-pose recall: the query with the brute force's checks (no arm or gripper
    // margin, no base tolerance) against a brute force over base poses every 5 cm and 10°.
    let brute_planner = super::planner(brute::brute_force_options());
    let (mut brute_found, mut query_found) = (0, 0);
    let mut rng = Rng(2026);
    let (mut answered, mut checked, mut routes, mut doors) = (0, 0, 0, 0);
    for t in 0..100 {
        let scene = task_scene(&b, &mut rng, t % 4);
        if b.map.blocked_at(scene.start.x, scene.start.y) {
            continue;
        }
        if let Some(place) = scene.object.place
            && (place.translation.vector - scene.object.pick.translation.vector).norm() < 1.5
        {
            let hands = [scene.object.pick, place].map(|o| o * scene.grasps.instances()[0].pose);
            let brute = brute::nearest_base_every(
                &brute_planner,
                &setup.robot,
                &scene,
                &hands,
                1.0,
                0.05,
                10.0,
            );
            if brute.is_some() {
                brute_found += 1;
                let plan = brute_planner.plan(&scene);
                let common = plan.mode == Mode::Single;
                query_found += usize::from(common);
                if !common {
                    eprintln!(
                        "task {t}: brute force {:?}, query {:?} {:?}",
                        brute.map(|b| b.base),
                        plan.mode,
                        plan.reason
                    );
                }
            }
        }
        let plan = planner.plan(&scene);
        if plan.mode == Mode::None {
            continue;
        }
        answered += 1;
        for base in bases(&plan) {
            assert!(
                !footprint_on_blocked_cell(&setup.robot, &b.map, &base),
                "task {t}: {base:?}"
            );
            checked += 1;
        }
        // Every drive, through the 0.9 m doors, clear at its headings.
        for p in [&plan.pick, &plan.place].into_iter().flatten() {
            if let Some(route) = &p.drive {
                let hit = route_on_blocked_cell(&setup.robot, &b.map, route, 0.02);
                assert_eq!(hit, None, "task {t}: {route:?}");
                routes += 1;
                doors += usize::from(route.windows(2).any(|w| {
                    let wall = |v: f64| (v / 5.0).floor();
                    wall(w[0].x) != wall(w[1].x) || wall(w[0].y) != wall(w[1].y)
                }));
            }
        }
    }
    // Most tasks are served; the figure is printed for the record.
    eprintln!(
        "building: {answered} of 100 tasks answered, {checked} footprints and {routes} drives checked, {doors} through a door"
    );
    eprintln!(
        "building: the query found a common pose in {query_found} of the {brute_found} tasks the brute force found one in"
    );
    assert!(answered >= 60, "{answered}");
    assert!(doors >= 10, "{doors}");
    assert!(brute_found >= 15, "{brute_found}");
    assert!(
        query_found as f64 >= 0.95 * brute_found as f64,
        "{query_found} of {brute_found}"
    );
}

#[test]
fn ranked_by_path_the_answer_is_the_best_by_its_drive() {
    // Pick-only tasks across the building's walls: ranked by drive length, the answer's total is
    // never above the straight-line ranking's (which checks the same candidates first), its
    // distance term is its drive, and where walls make the nearest poses a detour it is lower.
    let planner = planner(QueryOptions {
        top_k: 3,
        ..QueryOptions::default()
    });
    let b = building(7, 4);
    let mut rng = Rng(77);
    let (mut compared, mut better) = (0, 0);
    for t in 0..40 {
        let straight = task_scene(&b, &mut rng, t % 2);
        if b.map.blocked_at(straight.start.x, straight.start.y) {
            continue;
        }
        let mut by_path = straight.clone();
        by_path.rank_by = graspmap_query::RankBy::Path;
        let (a, p) = (planner.plan(&straight), planner.plan(&by_path));
        assert_eq!(a.mode == Mode::None, p.mode == Mode::None, "task {t}");
        let (Some(ta), Some(tp)) = (a.total, p.total) else {
            continue;
        };
        compared += 1;
        assert!(tp <= ta + 1e-9, "task {t}: by path {tp}, straight {ta}");
        better += usize::from(tp < ta - 1e-6);
        let pick = p.pick.as_ref().unwrap();
        assert_eq!(pick.score.distance, pick.path_length.unwrap(), "task {t}");
        let totals: Vec<f64> = std::iter::once(tp)
            .chain(p.alternatives.iter().map(|x| x.total))
            .collect();
        assert!(
            totals.windows(2).all(|w| w[0] <= w[1]),
            "task {t}: {totals:?}"
        );
    }
    eprintln!("rank_by path: {better} of {compared} answers better by their drive");
    assert!(compared >= 25, "{compared}");
    assert!(better >= 1, "{better} of {compared}");
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

const YAML: &str = "image: m.pgm\nresolution: 0.05\norigin: [-1.0, -1.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

#[test]
fn a_bad_map_is_an_error_naming_its_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pgm = |w: usize, h: usize, n: usize| {
        let mut b = format!("P5\n{w} {h}\n255\n").into_bytes();
        b.extend(std::iter::repeat_n(254u8, n));
        b
    };
    write(d, "m.pgm", &pgm(40, 40, 1600));
    let scene_text =
        |map: &str| BLOCK_ON_TABLE.replacen("[start]", &format!("map = {map:?}\n[start]"), 1);
    let ok = write(d, "ok.yaml", YAML.as_bytes());
    assert!(OccupancyMap::load(&ok, UnknownCells::Occupied).is_ok());
    let cases: [(&str, String, &str); 7] = [
        (
            "missing-image.yaml",
            YAML.replace("m.pgm", "gone.pgm"),
            "gone.pgm",
        ),
        (
            "zero.yaml",
            YAML.replace("resolution: 0.05", "resolution: 0"),
            "resolution",
        ),
        ("mode.yaml", format!("{YAML}mode: fuzzy\n"), "mode"),
        (
            "origin.yaml",
            YAML.replace("[-1.0, -1.0, 0.0]", "[-1.0, -1.0]"),
            "origin",
        ),
        (
            "thresh.yaml",
            YAML.replace("free_thresh: 0.196", "free_thresh: 0.7"),
            "free_thresh",
        ),
        (
            "short.yaml",
            YAML.replace("m.pgm", "short.pgm"),
            "truncated",
        ),
        (
            "nothresh.yaml",
            YAML.replace("occupied_thresh: 0.65\n", ""),
            "occupied_thresh",
        ),
    ];
    write(d, "short.pgm", &pgm(40, 40, 1000));
    for (name, yaml, says) in &cases {
        let path = write(d, name, yaml.as_bytes());
        let err = OccupancyMap::load(&path, UnknownCells::Occupied).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Scene, "{name}");
        let msg = err.to_string();
        assert!(msg.contains(says), "{name}: {msg}");
        // The file at fault: the image for an image's problem.
        let file = match *name {
            "missing-image.yaml" => "gone.pgm",
            "short.yaml" => "short.pgm",
            other => other,
        };
        assert!(msg.contains(file), "{name}: {msg}");
        // A scene naming it fails the same way.
        let scene = write(d, "scene.toml", scene_text(name).as_bytes());
        let err = Scene::from_file(&scene).unwrap_err();
        assert!(err.to_string().contains(says), "{name}: {err}");
    }
    // 40 × 40 cells of 5 cm from (-1, -1): the start at (0, 0) is on it, (2, 0) is not.
    let scene = write(d, "scene.toml", scene_text("ok.yaml").as_bytes());
    assert!(Scene::from_file(&scene).is_ok());
    let far = scene_text("ok.yaml").replacen("x = 0.0", "x = 2.0", 1);
    let scene = write(d, "far.toml", far.as_bytes());
    let err = Scene::from_file(&scene).unwrap_err();
    assert_eq!(err.field(), Some("map"));
    assert!(
        err.to_string().contains("does not cover the start"),
        "{err}"
    );
    let unknown = scene_text("ok.yaml").replacen(
        "map = \"ok.yaml\"",
        "map = { file = \"ok.yaml\", unknown = \"maybe\" }",
        1,
    );
    let scene = write(d, "unknown.toml", unknown.as_bytes());
    assert_eq!(
        Scene::from_file(&scene).unwrap_err().field(),
        Some("map.unknown")
    );
}
