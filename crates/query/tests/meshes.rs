//! Mesh obstacles (`mesh = "table.stl"`, `graspmap_query::MeshObstacle`): the shipped examples
//! with their boxes given as STL meshes plan as with the boxes; a table of a top and four legs
//! serves a pick with the arm clear of its triangles (checked against the triangles themselves,
//! not the convex pieces the query checks) and the footprint clear of the legs' shadows; bad
//! mesh obstacles are errors naming the field.

use graspmap_geometry::{Collider, MeshBvh, TriMesh, collider_mesh_within};
use graspmap_query::{ErrorKind, MeshObstacle};

use super::*;

/// The triangles of the closed box from `lo` to `hi`, outward.
fn box_triangles(lo: [f64; 3], hi: [f64; 3]) -> Vec<[[f64; 3]; 3]> {
    let v = |i: usize| {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    [
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ]
    .iter()
    .map(|t| t.map(v))
    .collect()
}

/// A binary STL of `triangles`.
fn write_stl(path: &Path, triangles: &[[[f64; 3]; 3]]) {
    let mut b = vec![0u8; 80];
    b.extend((triangles.len() as u32).to_le_bytes());
    for t in triangles {
        b.extend([0f32; 3].iter().flat_map(|x| x.to_le_bytes()));
        for p in t {
            b.extend(p.iter().flat_map(|&x| (x as f32).to_le_bytes()));
        }
        b.extend([0u8; 2]);
    }
    std::fs::write(path, b).unwrap();
}

/// `scene` with every box obstacle given as the unit cube's STL (`cube`) scaled by its size and
/// placed at its centre and yaw.
fn as_meshes(scene: &Scene, cube: &Path) -> Scene {
    let mut out = scene.clone();
    for o in &mut out.obstacles {
        let ObstacleShape::Box { center, size, yaw } = o.shape else {
            panic!("{}: not a box", o.name)
        };
        let pose = Isometry3::new(Vector3::from(center), Vector3::z() * yaw);
        o.shape = ObstacleShape::Mesh(MeshObstacle::load(cube, size, &pose, 16).unwrap());
    }
    out
}

#[test]
fn the_examples_with_their_boxes_as_meshes_plan_as_with_the_boxes() {
    let dir = tempfile::tempdir().unwrap();
    let cube = dir.path().join("cube.stl");
    write_stl(&cube, &box_triangles([-0.5; 3], [0.5; 3]));
    let planner = planner(QueryOptions::default());
    for name in ["two-tables.toml", "far-table.toml", "room.toml"] {
        let boxes = scene(name);
        let meshes = as_meshes(&boxes, &cube);
        for o in &meshes.obstacles {
            let ObstacleShape::Mesh(m) = &o.shape else {
                unreachable!()
            };
            assert_eq!(m.piece_count(), 1, "{name}: a box is one convex piece");
        }
        let (a, b) = (planner.plan(&boxes), planner.plan(&meshes));
        assert_eq!(a.mode, b.mode, "{name}");
        assert_ne!(a.mode, Mode::None, "{name}");
        for (p, q) in [(&a.pick, &b.pick), (&a.place, &b.place)] {
            let (Some(p), Some(q)) = (p, q) else {
                assert_eq!(p.is_some(), q.is_some(), "{name}");
                continue;
            };
            assert_eq!((p.base, p.grasp), (q.base, q.grasp), "{name}");
            let (wp, wq) = (p.whole_body.as_ref(), q.whole_body.as_ref());
            let (wp, wq) = (wp.unwrap(), wq.unwrap());
            assert!(wp.base.distance(&wq.base) < 1e-6, "{name}: {wp:?} {wq:?}");
            // The clearances agree: GJK against a hull as against the box.
            let (cp, cq) = (p.clearance.arm.as_ref(), q.clearance.arm.as_ref());
            if let (Some(cp), Some(cq)) = (cp, cq) {
                assert_eq!(cp.to, cq.to, "{name}");
                assert!(
                    (cp.distance - cq.distance).abs() < 1e-6,
                    "{name}: {cp:?} {cq:?}"
                );
            }
        }
        verify_plan(&meshes, &planner, &b);
    }
}

/// A table of a 1.2 × 0.7 m top 4 cm thick at 0.72 m on four 5 cm legs, centred at (1.6, 0).
fn table_triangles() -> Vec<[[f64; 3]; 3]> {
    let (cx, cy) = (1.6, 0.0);
    let mut t = box_triangles([cx - 0.6, cy - 0.35, 0.72], [cx + 0.6, cy + 0.35, 0.76]);
    for (x, y) in [(-0.55, -0.3), (0.55, -0.3), (-0.55, 0.3), (0.55, 0.3)] {
        let (x, y) = (cx + x, cy + y);
        t.extend(box_triangles(
            [x - 0.025, y - 0.025, 0.0],
            [x + 0.025, y + 0.025, 0.72],
        ));
    }
    t
}

const TABLE_SCENE: &str = r#"
[start]
x = 0.0
y = 0.0
[[obstacles]]
name = "table"
mesh = "table.stl"
[object]
name = "block"
size = [0.05, 0.05, 0.12]
pick = { xyz = [1.15, 0.1, 0.82] }
[[grasps]]
rpy = [3.14159265, 0.0, 0.0]
free_axis = [0.0, 0.0, 1.0]
step_deg = 10.0
"#;

#[test]
fn a_table_mesh_serves_a_pick_with_the_arm_clear_of_its_triangles() {
    let dir = tempfile::tempdir().unwrap();
    let triangles = table_triangles();
    write_stl(&dir.path().join("table.stl"), &triangles);
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, TABLE_SCENE).unwrap();
    let scene = Scene::from_file(&path).unwrap();
    let ObstacleShape::Mesh(m) = &scene.obstacles[0].shape else {
        panic!("a mesh obstacle")
    };
    assert!(m.piece_count() >= 5, "{} pieces", m.piece_count());
    // The block rests on the top: the table is its support.
    assert_eq!(
        scene.support_of(
            &scene.object.pick,
            QueryOptions::default().support_tolerance
        ),
        Some(0)
    );
    let opts = QueryOptions::default();
    let planner = planner(opts.clone());
    let plan = planner.plan(&scene);
    assert_eq!(plan.mode, Mode::Single, "{:?}", plan.reason);
    verify_plan(&scene, &planner, &plan);

    // The triangles themselves, as one mesh in the world.
    let mut mesh = TriMesh::default();
    for t in &triangles {
        let k = mesh.vertices.len() as u32;
        mesh.vertices.extend(t.iter().map(|p| Vector3::from(*p)));
        mesh.triangles.push([k, k + 1, k + 2]);
    }
    let bvh = MeshBvh::new(&mesh);
    let f = fixture();
    let arm = &f.robot.kinematics().arm;
    let mut data = arm.new_data();
    let base_height = f.robot.base_height;
    for p in std::iter::once(plan.pick.as_ref().unwrap())
        .chain(plan.alternatives.iter().map(|a| &a.pick))
    {
        let mut poses = vec![(p.base, p.q.clone().unwrap())];
        if let Some(w) = &p.whole_body {
            poses.push((w.base, w.q.clone()));
        }
        for (base, q) in poses {
            forward_kinematics(arm, &mut data, &q);
            let arm_base = planner.arm_base_in_world(&base, 0.0);
            let to_world = Pose::from_isometry(&arm_base);
            for s in arm.shapes().iter().filter(|s| s.body >= 1) {
                let collider: &Collider = s;
                assert!(
                    !collider_mesh_within(
                        collider,
                        &to_world.mul(data.body(s.body)),
                        (&mesh, &bvh),
                        &Pose::IDENTITY,
                        opts.arm_margin - 1e-9
                    ),
                    "{base:?}: a link within the arm margin of the table's triangles"
                );
            }
            // The footprint, grown by its margin and sampled every centimetre, is off the
            // shadows of the triangles that reach below the base's top (the legs').
            let low: Vec<&[[f64; 3]; 3]> = triangles
                .iter()
                .filter(|t| t.iter().any(|v| v[2] < base_height))
                .collect();
            for point in footprint_samples(&f.robot, &base, opts.footprint_margin) {
                assert!(
                    !low.iter().any(|t| in_triangle(point, t)),
                    "{base:?}: the footprint over a leg at {point:?}"
                );
            }
        }
    }
}

/// Points every centimetre over the footprint at `base` grown by `margin`: the points of the
/// base frame within `margin` of the footprint polygon (inside it, or nearer than `margin` to
/// an edge), in the world.
fn footprint_samples(robot: &MobileRobot, base: &BasePose, margin: f64) -> Vec<Vector2<f64>> {
    let poly = &robot.footprint;
    let n = poly.len();
    let (mut lo, mut hi) = (poly[0], poly[0]);
    for p in poly {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let (lo, hi) = (lo.add_scalar(-margin), hi.add_scalar(margin));
    let inside =
        |p: Vector2<f64>| (0..n).all(|i| (poly[(i + 1) % n] - poly[i]).perp(&(p - poly[i])) >= 0.0);
    let to_edge = |p: Vector2<f64>| {
        (0..n)
            .map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
                (p - (a + (b - a) * t)).norm()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let (s, c) = base.yaw.sin_cos();
    let mut out = Vec::new();
    let mut x = lo.x;
    while x <= hi.x {
        let mut y = lo.y;
        while y <= hi.y {
            let p = Vector2::new(x, y);
            if inside(p) || to_edge(p) <= margin {
                out.push(Vector2::new(base.x + c * x - s * y, base.y + s * x + c * y));
            }
            y += 0.01;
        }
        x += 0.01;
    }
    out
}

/// Whether `p` lies in the floor projection of triangle `t` (edges included).
fn in_triangle(p: Vector2<f64>, t: &[[f64; 3]; 3]) -> bool {
    let v: Vec<Vector2<f64>> = t.iter().map(|q| Vector2::new(q[0], q[1])).collect();
    let d: Vec<f64> = (0..3)
        .map(|i| (v[(i + 1) % 3] - v[i]).perp(&(p - v[i])))
        .collect();
    let area = (v[1] - v[0]).perp(&(v[2] - v[0]));
    area.abs() > 1e-12 && (d.iter().all(|&x| x >= 0.0) || d.iter().all(|&x| x <= 0.0))
}

#[test]
fn the_mesh_table_example_is_the_table_of_the_test_in_millimetres() {
    // docs/examples/table.stl (make_table_mesh.py) scaled by 0.001 and placed 1.6 m ahead: the
    // table of `table_triangles`, and the same plan.
    let example = scene("mesh-table.toml");
    let ObstacleShape::Mesh(m) = &example.obstacles[0].shape else {
        panic!("a mesh obstacle")
    };
    assert_eq!(m.piece_count(), 5);
    let dir = tempfile::tempdir().unwrap();
    write_stl(&dir.path().join("table.stl"), &table_triangles());
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, TABLE_SCENE).unwrap();
    let test = Scene::from_file(&path).unwrap();
    let (a, b) = (
        example.obstacles[0].shape.bounding_box(),
        test.obstacles[0].shape.bounding_box(),
    );
    assert!(
        (a.centre - b.centre).norm() < 1e-6 && (a.half - b.half).norm() < 1e-6,
        "{a:?} {b:?}"
    );
    let planner = planner(QueryOptions::default());
    let plan = planner.plan(&example);
    assert_eq!(plan.mode, Mode::Single, "{:?}", plan.reason);
    verify_plan(&example, &planner, &plan);
}

#[test]
fn the_table_as_obj_and_as_ascii_stl_is_the_table_as_binary_stl() {
    // The same triangles in the three text and binary forms CAD tools export: the same pieces.
    let dir = tempfile::tempdir().unwrap();
    let triangles = table_triangles();
    write_stl(&dir.path().join("table.stl"), &triangles);
    let mut obj = String::from("# the test table\no table\n");
    let mut ascii = String::from("solid table\n");
    for t in &triangles {
        for p in t {
            obj += &format!("v {} {} {}\n", p[0], p[1], p[2]);
        }
        ascii += "facet normal 0 0 0\n outer loop\n";
        for p in t {
            ascii += &format!("  vertex {} {} {}\n", p[0], p[1], p[2]);
        }
        ascii += " endloop\nendfacet\n";
    }
    for k in 0..triangles.len() {
        obj += &format!("f {} {} {}\n", 3 * k + 1, 3 * k + 2, 3 * k + 3);
    }
    ascii += "endsolid table\n";
    std::fs::write(dir.path().join("table.obj"), obj).unwrap();
    std::fs::write(dir.path().join("ascii.stl"), ascii).unwrap();
    let load = |name: &str| {
        MeshObstacle::load(&dir.path().join(name), [1.0; 3], &Isometry3::identity(), 8).unwrap()
    };
    let binary = load("table.stl");
    assert_eq!(binary.piece_count(), 5);
    for other in [load("table.obj"), load("ascii.stl")] {
        assert_eq!(other.piece_count(), 5, "{}", other.source().display());
        // Binary STL stores f32: the same table to its rounding.
        for (a, b) in binary.piece_vertices().zip(other.piece_vertices()) {
            let (mut a, mut b) = (a.to_vec(), b.to_vec());
            let key = |v: &Vector3<f64>| [v.x, v.y, v.z];
            a.sort_by(|p, q| key(p).partial_cmp(&key(q)).unwrap());
            b.sort_by(|p, q| key(p).partial_cmp(&key(q)).unwrap());
            assert_eq!(a.len(), b.len());
            for (p, q) in a.iter().zip(&b) {
                assert!((p - q).norm() < 1e-6, "{p:?} {q:?}");
            }
        }
    }
}

#[test]
fn a_bad_mesh_obstacle_is_an_error_naming_its_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_stl(&d.join("table.stl"), &table_triangles());
    std::fs::write(d.join("flat.stl"), {
        let mut b = vec![0u8; 80];
        b.extend(1u32.to_le_bytes());
        b.extend([0u8; 12]);
        for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            b.extend(p.iter().flat_map(|x| x.to_le_bytes()));
        }
        b.extend([0u8; 2]);
        b
    })
    .unwrap();
    std::fs::write(d.join("table.ply"), "ply\n").unwrap();
    let cases = [
        ("mesh = \"gone.stl\"", "obstacles[0].mesh", "gone.stl"),
        (
            "mesh = \"table.ply\"",
            "obstacles[0].mesh",
            "unknown format",
        ),
        ("mesh = \"flat.stl\"", "obstacles[0].mesh", "no volume"),
        (
            "mesh = \"table.stl\"\ncenter = [1.0, 0.0, 0.0]",
            "obstacles[0].center",
            "xyz",
        ),
        (
            "mesh = \"table.stl\"\nsize = [1.0, 1.0, 1.0]",
            "obstacles[0].size",
            "xyz",
        ),
        (
            "mesh = \"table.stl\"\npieces = 0",
            "obstacles[0].pieces",
            "[1, 256]",
        ),
        (
            "mesh = \"table.stl\"\nscale = [1.0, 0.0, 1.0]",
            "obstacles[0].scale",
            "positive",
        ),
        ("shape = \"mesh\"", "obstacles[0].mesh", "missing"),
        (
            "center = [1.0, 0.0, 0.36]\nsize = [0.8, 0.8, 0.72]\nxyz = [1.0, 0.0, 0.0]",
            "obstacles[0].xyz",
            "belongs to a mesh obstacle",
        ),
    ];
    for (obstacle, field, says) in cases {
        let text = TABLE_SCENE.replace("mesh = \"table.stl\"", obstacle);
        let path = d.join("scene.toml");
        std::fs::write(&path, &text).unwrap();
        let err = Scene::from_file(&path).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Scene, "{obstacle}");
        assert_eq!(err.field(), Some(field), "{obstacle}: {err}");
        let msg = err.to_string();
        assert!(msg.contains(says), "{obstacle}: {msg}");
        assert!(msg.contains("scene.toml"), "{obstacle}: {msg}");
    }
    // Scaled, turned and moved, the mesh is where its pose puts it.
    let text = TABLE_SCENE.replace(
        "mesh = \"table.stl\"",
        "mesh = \"table.stl\"\nscale = 0.5\nxyz = [0.0, 1.0, 0.0]\nrpy = [0.0, 0.0, 1.5707963267948966]",
    );
    let path = d.join("scene.toml");
    std::fs::write(&path, &text).unwrap();
    let scene = Scene::from_file(&path).unwrap();
    let b = scene.obstacles[0].shape.bounding_box();
    // The table's box (x 1.0..2.2, y ±0.35, z 0..0.76) halved, turned a quarter about z and
    // moved by 1 m along y.
    assert!(
        (b.centre - Vector3::new(0.0, 1.8, 0.19)).norm() < 1e-6,
        "{b:?}"
    );
    assert!(
        (b.half - Vector3::new(0.175, 0.3, 0.19)).norm() < 1e-6,
        "{b:?}"
    );
}
