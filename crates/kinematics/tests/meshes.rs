//! Collision meshes: file formats, ROS path conventions, SRDF pairs, links
//! held off the chain, GJK against closed forms and brute force, and the
//! hulls of the vendor UR5 against its exact meshes.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use graspmap_kinematics::exact::meshes_within;
use graspmap_kinematics::{
    BoxObstacle, ChainSpec, Contact, ConvexHull, Decompose, Geometry, MeshError, Model,
    PackageResolver, Pose, ResolveError, Shape, Srdf, TriMesh, UrdfError, Warning,
    always_in_contact, check_floor, check_floor_exact, check_obstacles, check_self,
    check_self_exact, forward_kinematics, shape_distance,
};
use nalgebra::Vector3;

use crate::common::*;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn bounds_of(m: &TriMesh) -> ([f64; 3], [f64; 3]) {
    let (lo, hi) = m.bounds();
    ([lo.x, lo.y, lo.z], [hi.x, hi.y, hi.z])
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-6)
}

#[test]
fn stl_ascii_binary_and_obj_give_the_same_box() {
    let ascii = TriMesh::from_file(data("box_ascii.stl")).unwrap();
    let binary = TriMesh::from_file(data("box_binary.stl")).unwrap();
    let obj = TriMesh::from_file(data("box.obj")).unwrap();
    for (what, m) in [("ascii", &ascii), ("binary", &binary), ("obj", &obj)] {
        assert_eq!(m.vertices.len(), 8, "{what}: corners merged");
        assert_eq!(m.triangles.len(), 12, "{what}");
        let (lo, hi) = bounds_of(m);
        assert!(
            close(lo, [0.0; 3]) && close(hi, [0.2, 0.1, 0.05]),
            "{what}: {lo:?} {hi:?}"
        );
        // Closed and consistently oriented: the signed volume is the box's.
        let vol: f64 = (0..m.triangles.len())
            .map(|t| {
                let [a, b, c] = m.triangle(t);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum();
        assert!(
            (vol - 0.2 * 0.1 * 0.05).abs() < 1e-9,
            "{what}: volume {vol}"
        );
    }
}

#[test]
fn collada_units_up_axes_and_node_transforms() {
    // Millimetres, Z_UP; translate 100 mm after a 90° turn about z.
    let m = TriMesh::from_file(data("box_mm_zup.dae")).unwrap();
    let (lo, hi) = bounds_of(&m);
    assert!(
        close(lo, [0.0, 0.0, 0.0]) && close(hi, [0.1, 0.2, 0.05]),
        "{lo:?} {hi:?}"
    );
    assert_eq!(m.triangles.len(), 12, "polylist quads fan-triangulated");
    // Y_UP: the file's y becomes z, its z becomes -y; the <matrix> moves
    // the box 0.5 along the file's y.
    let m = TriMesh::from_file(data("box_yup.dae")).unwrap();
    let (lo, hi) = bounds_of(&m);
    assert!(
        close(lo, [0.0, -0.05, 0.5]) && close(hi, [0.2, 0.0, 0.6]),
        "{lo:?} {hi:?}"
    );
    // <polygons> (one in a <ph>), two instances of a library node, one
    // scaled and moved.
    let m = TriMesh::from_file(data("boxes_polygons.dae")).unwrap();
    let (lo, hi) = bounds_of(&m);
    assert!(
        close(lo, [0.0; 3]) && close(hi, [1.4, 0.1, 0.05]),
        "{lo:?} {hi:?}"
    );
    assert_eq!((m.vertices.len(), m.triangles.len()), (16, 24));
}

#[test]
fn corrupt_meshes_are_errors_naming_the_file() {
    let cases: [(&str, Option<usize>); 3] = [
        ("truncated.stl", None),
        ("bad_index.obj", Some(4)),
        ("bad_number.dae", Some(5)),
    ];
    for (file, line) in cases {
        let err = TriMesh::from_file(data(file)).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains(file), "{msg}");
        match err {
            MeshError::Parse { line: l, .. } => assert_eq!(l, line, "{msg}"),
            other => panic!("{file}: {other:?}"),
        }
    }
    assert!(matches!(
        TriMesh::from_file(data("missing.stl")),
        Err(MeshError::Io { .. })
    ));
    assert!(matches!(
        TriMesh::from_file(data("packages/fixture_meshes/package.xml")),
        Err(MeshError::UnknownFormat { .. })
    ));
}

/// A two-joint arm whose tip link carries the mesh `uri` (with `extra`
/// attributes on `<mesh>`), 0.5 m up the second joint.
fn mesh_arm(uri: &str, extra: &str) -> String {
    format!(
        r#"<robot name="m">
  <link name="a"/><link name="b"/>
  <link name="c"><collision><origin xyz="0 0 0.5"/><geometry><mesh filename="{uri}" {extra}/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#
    )
}

fn load_with(
    urdf: &str,
    resolver: PackageResolver,
    base: Option<&Path>,
) -> Result<Model, UrdfError> {
    let mut spec = ChainSpec::new("a", "c");
    spec.meshes.resolver = resolver;
    spec.meshes.base_dir = base.map(Path::to_owned);
    Model::from_urdf_str(urdf, &spec)
}

/// The model's one mesh resolved to `expect`, and its hull is the box.
fn loaded_box(m: &Model, expect: &Path) {
    let meshes = m.collision_meshes();
    assert_eq!(meshes.len(), 1);
    let cm = &meshes[0];
    assert_eq!(cm.link, "c");
    assert_eq!(
        std::fs::canonicalize(&cm.path).unwrap(),
        std::fs::canonicalize(expect).unwrap()
    );
    assert_eq!(cm.hull_vertices, vec![8]);
    let h = m.shapes()[cm.shapes[0]].hull().expect("a hull");
    assert!((h.volume() - 0.001).abs() < 1e-9);
}

#[test]
fn every_path_convention_resolves() {
    let none = PackageResolver::new();
    // package:// through explicit package paths: a directory holding the
    // package, the package itself, and a directory searched for its
    // package.xml.
    let uri = "package://fixture_meshes/meshes/box.stl";
    let target = data("packages/fixture_meshes/meshes/box.stl");
    for dir in [data("packages"), data("packages/fixture_meshes"), data("")] {
        let r = none.clone().with_package_paths([dir.clone()]);
        let m = load_with(&mesh_arm(uri, ""), r, None).unwrap_or_else(|e| panic!("{dir:?}: {e}"));
        loaded_box(&m, &target);
    }
    // ROS 1: a package found by its package.xml name in a directory named otherwise.
    let r = PackageResolver::from_env_values(Some(data("ros1_ws/src").as_os_str()), None);
    let m = load_with(
        &mesh_arm("package://fixture_ros1/meshes/box.stl", ""),
        r,
        None,
    )
    .unwrap();
    loaded_box(&m, &data("ros1_ws/src/group/renamed_dir/meshes/box.stl"));
    // ROS 1, a list: the first entry has nothing, the second the package.
    let list = std::env::join_paths([data("packages"), data("ros1_ws")]).unwrap();
    let r = PackageResolver::from_env_values(Some(&list), None);
    load_with(
        &mesh_arm("package://fixture_ros1/meshes/box.stl", ""),
        r,
        None,
    )
    .unwrap();
    // ROS 2: PREFIX/share/NAME.
    let list = std::env::join_paths([data("nowhere"), data("ament_prefix")]).unwrap();
    let r = PackageResolver::from_env_values(None, Some(&list));
    let m = load_with(
        &mesh_arm("package://fixture_ros2/meshes/box.stl", ""),
        r,
        None,
    )
    .unwrap();
    loaded_box(&m, &data("ament_prefix/share/fixture_ros2/meshes/box.stl"));
    // file:// and an absolute plain path.
    let abs = std::fs::canonicalize(data("box_ascii.stl")).unwrap();
    let m = load_with(
        &mesh_arm(&format!("file://{}", abs.display()), ""),
        none.clone(),
        None,
    )
    .unwrap();
    loaded_box(&m, &abs);
    let m = load_with(
        &mesh_arm(&abs.display().to_string(), ""),
        none.clone(),
        None,
    )
    .unwrap();
    loaded_box(&m, &abs);
    // Relative to the URDF file's directory...
    let urdf_path = data("relative_arm.urdf");
    std::fs::write(&urdf_path, mesh_arm("box.obj", "")).unwrap();
    let m = Model::from_urdf_file(&urdf_path, &ChainSpec::new("a", "c"));
    std::fs::remove_file(&urdf_path).unwrap();
    loaded_box(&m.unwrap(), &data("box.obj"));
    // ...or to an explicit base directory; without one it is an error.
    let m = load_with(
        &mesh_arm("box_binary.stl", ""),
        none.clone(),
        Some(&data("")),
    )
    .unwrap();
    loaded_box(&m, &data("box_binary.stl"));
    let err = load_with(&mesh_arm("box_binary.stl", ""), none.clone(), None).unwrap_err();
    assert!(
        matches!(&err, UrdfError::MeshNotFound { source, .. }
            if matches!(**source, ResolveError::NoBaseDir { .. })),
        "{err:?}"
    );
}

#[test]
fn a_missing_mesh_names_the_link_the_path_and_every_place_looked() {
    let r = PackageResolver::from_env_values(
        Some(data("ros1_ws/src").as_os_str()),
        Some(data("ament_prefix").as_os_str()),
    )
    .with_package_paths([data("packages")]);
    let uri = "package://no_such_pkg/meshes/box.stl";
    let err = load_with(&mesh_arm(uri, ""), r, None).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("link `c`") && msg.contains(uri), "{msg}");
    for place in ["packages", "ros1_ws", "ament_prefix"] {
        assert!(msg.contains(place), "{msg} does not name {place}");
    }
    // The package found, the file not.
    let r = PackageResolver::new().with_package_paths([data("packages")]);
    let err = load_with(
        &mesh_arm("package://fixture_meshes/meshes/gone.stl", ""),
        r,
        None,
    )
    .unwrap_err();
    assert!(err.to_string().contains("gone.stl"), "{err}");
    // A corrupt file: the link, the path as written, the parser's message.
    let err = load_with(
        &mesh_arm("truncated.stl", ""),
        PackageResolver::new(),
        Some(&data("")),
    )
    .unwrap_err();
    assert!(
        matches!(&err, UrdfError::MeshFile { link, uri, .. } if link == "c" && uri == "truncated.stl"),
        "{err:?}"
    );
}

#[test]
fn mesh_scale_applies_per_axis() {
    let m = load_with(
        &mesh_arm("box_binary.stl", r#"scale="2 1 -1""#),
        PackageResolver::new(),
        Some(&data("")),
    )
    .unwrap();
    let h = m.shapes()[0].hull().unwrap();
    // The box 0.2 x 0.1 x 0.05 scaled to 0.4 x 0.1 x 0.05 (mirrored in z),
    // placed 0.5 m up the link.
    let top = h.support(&Vector3::z());
    let low = h.support(&-Vector3::z());
    let far = h.support(&Vector3::x());
    assert!(
        (top.z - 0.5).abs() < 1e-6 && (low.z - 0.45).abs() < 1e-6,
        "{top:?} {low:?}"
    );
    assert!((far.x - 0.4).abs() < 1e-6);
    assert!((h.volume() - 0.4 * 0.1 * 0.05).abs() < 1e-9);
}

/// Two boxes as hulls, sphere against box: GJK against closed forms; hulls
/// of random clouds against point-pair brute force.
#[test]
fn gjk_distances_match_closed_forms_and_brute_force() {
    let mut rng = Rng(17);
    let hull_box = |half: Vector3<f64>, pose: &Pose| -> Shape {
        let pts: Vec<Vector3<f64>> = (0..8)
            .map(|i| {
                pose.transform_point(&Vector3::new(
                    if i & 1 == 0 { -half.x } else { half.x },
                    if i & 2 == 0 { -half.y } else { half.y },
                    if i & 4 == 0 { -half.z } else { half.z },
                ))
            })
            .collect();
        Shape::new_detached(
            Geometry::ConvexHull(Arc::new(ConvexHull::new(&pts))),
            Pose::IDENTITY,
        )
    };
    for _ in 0..300 {
        let half = Vector3::new(
            rng.uniform(0.05, 0.3),
            rng.uniform(0.05, 0.3),
            rng.uniform(0.05, 0.3),
        );
        let pose = Pose::from_xyz_rpy(
            [
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
            ],
            [
                rng.uniform(-3.0, 3.0),
                rng.uniform(-1.5, 1.5),
                rng.uniform(-3.0, 3.0),
            ],
        );
        let c = Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        );
        let r = rng.uniform(0.01, 0.2);
        // Closed form: distance from the centre to the box in its frame, less r.
        let local = pose.inverse().transform_point(&c);
        let out = (local.abs() - half).map(|x| x.max(0.0)).norm();
        let truth = (out - r).max(0.0);
        let ball = Shape::new_detached(Geometry::Sphere { radius: r }, Pose::from_translation(c));
        for b in [
            Shape::new_detached(Geometry::Box { half }, pose),
            hull_box(half, &pose),
        ] {
            let d = shape_distance(&ball, &Pose::IDENTITY, &b, &Pose::IDENTITY);
            assert!((d - truth).abs() < 1e-8, "{d} vs {truth}");
        }
    }
    // Random clouds: the hull distance is at most the nearest point pair
    // and at least every separating gap along sampled directions.
    for _ in 0..100 {
        let off = Vector3::new(rng.uniform(0.3, 1.5), rng.uniform(-0.5, 0.5), 0.0);
        let cloud = |rng: &mut Rng, at: Vector3<f64>| -> Vec<Vector3<f64>> {
            (0..30)
                .map(|_| {
                    at + Vector3::new(
                        rng.uniform(-0.2, 0.2),
                        rng.uniform(-0.2, 0.2),
                        rng.uniform(-0.2, 0.2),
                    )
                })
                .collect()
        };
        let (pa, pb) = (cloud(&mut rng, Vector3::zeros()), cloud(&mut rng, off));
        let sa = Shape::new_detached(
            Geometry::ConvexHull(Arc::new(ConvexHull::new(&pa))),
            Pose::IDENTITY,
        );
        let sb = Shape::new_detached(
            Geometry::ConvexHull(Arc::new(ConvexHull::new(&pb))),
            Pose::IDENTITY,
        );
        let d = shape_distance(&sa, &Pose::IDENTITY, &sb, &Pose::IDENTITY);
        let nearest = pa
            .iter()
            .flat_map(|x| pb.iter().map(move |y| (x - y).norm()))
            .fold(f64::INFINITY, f64::min);
        assert!(d <= nearest + 1e-12, "{d} above the nearest pair {nearest}");
        let mut gap: f64 = 0.0;
        for i in 0..2000 {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / 2000.0;
            let s = (1.0 - z * z).sqrt();
            let phi = i as f64 * 2.399_963_229_728_653;
            let dir = Vector3::new(s * phi.cos(), s * phi.sin(), z);
            let amax = pa
                .iter()
                .map(|p| p.dot(&dir))
                .fold(f64::NEG_INFINITY, f64::max);
            let bmin = pb.iter().map(|p| p.dot(&dir)).fold(f64::INFINITY, f64::min);
            gap = gap.max(bmin - amax);
        }
        // 2,000 directions are 0.08 rad apart: the sampled gap falls short
        // of the distance by at most a few centimetres here.
        assert!(
            d >= gap - 1e-12 && d - gap < 0.03,
            "{d} vs separating gap {gap}"
        );
    }
}

#[test]
fn every_vendor_hull_contains_its_mesh() {
    let r = robot("ur5-ros");
    let meshes = r.arm.collision_meshes();
    assert_eq!(meshes.len(), 7, "base and six arm links");
    for m in meshes {
        assert!(m.path.is_file() && m.uri.starts_with("package://ur_description/"));
        for &s in &m.shapes {
            let h = r.arm.shapes()[s].hull().unwrap();
            assert!(h.is_solid());
            for v in &m.mesh.vertices {
                assert!(h.depth(v) >= -1e-9, "{}: a vertex outside the hull", m.link);
            }
        }
    }
}

/// The vendor UR5 at seeded random configurations: wherever the hulls are
/// free, so are the meshes (self and floor); the hulls claim more.
#[test]
fn vendor_hull_free_means_mesh_free() {
    let r = robot("ur5-ros");
    let model = &r.arm;
    let mut data = model.new_data();
    let mut rng = Rng(2024);
    let (mut hull_hits, mut mesh_hits) = (0, 0);
    for _ in 0..300 {
        let q = rng.config(model);
        forward_kinematics(model, &mut data, &q);
        let hull = check_self(model, &data) != Contact::Free;
        let mesh = check_self_exact(model, &data) != Contact::Free;
        assert!(
            hull || !mesh,
            "the meshes collide at {q:?}, the hulls do not"
        );
        let hull_f = check_floor(model, &data) != Contact::Free;
        let mesh_f = check_floor_exact(model, &data) != Contact::Free;
        assert_eq!(
            hull_f, mesh_f,
            "a hull's lowest vertex is its mesh's, at {q:?}"
        );
        hull_hits += hull as usize;
        mesh_hits += mesh as usize;
    }
    assert!(
        mesh_hits > 20 && hull_hits >= mesh_hits,
        "{hull_hits} / {mesh_hits}"
    );
    // At home the vendor arm is free, hulls and meshes.
    forward_kinematics(model, &mut data, r.home());
    assert_eq!(check_self(model, &data), Contact::Free);
    assert_eq!(check_floor(model, &data), Contact::Free);
}

#[test]
fn vendor_arm_is_the_dh_arm_turned_by_pi() {
    let dh = robot("ur5");
    let vendor = robot("ur5-ros");
    let (mut a, mut b) = (dh.arm.new_data(), vendor.arm.new_data());
    let turn = Pose::from_xyz_rpy([0.0; 3], [0.0, 0.0, std::f64::consts::PI]);
    let mut rng = Rng(5);
    for _ in 0..100 {
        let q = rng.config(&vendor.arm);
        let ta = turn.mul(forward_kinematics(&dh.arm, &mut a, &q));
        let tb = *forward_kinematics(&vendor.arm, &mut b, &q);
        let (dp, dr) = ta.distance(&tb);
        assert!(dp < 1e-9 && dr < 1e-8, "{dp} m, {dr} rad at {q:?}");
    }
    assert_eq!(vendor.config.presets, dh.config.presets);
    assert_eq!(vendor.home(), dh.home());
}

#[test]
fn srdf_pairs_are_skipped_and_unknown_links_are_errors() {
    let r = robot("ur5-ros");
    let srdf = r.srdf.as_ref().expect("robot.toml names the SRDF");
    assert_eq!(srdf.pairs.len(), 11);
    let model = &r.arm;
    let name = |s: u16| model.links()[model.shapes()[s as usize].link].name.as_str();
    let checked: Vec<(&str, &str)> = model
        .self_collision_pairs()
        .iter()
        .map(|&(i, k)| (name(i), name(k)))
        .collect();
    assert!(
        !checked.contains(&("wrist_1_link", "wrist_3_link")),
        "a `Never` pair of the SRDF"
    );
    assert!(checked.contains(&("forearm_link", "wrist_2_link")));
    // Without the SRDF, wrist 1 and wrist 3 are checked.
    let mut spec = ChainSpec::new("base_link", "tool0");
    spec.meshes.resolver =
        PackageResolver::new().with_package_paths([robots_dir().join("ur5-ros")]);
    let urdf = robots_dir().join("ur5-ros/ur5.urdf");
    let bare = Model::from_urdf_file(&urdf, &spec).unwrap();
    assert_eq!(
        bare.self_collision_pairs().len(),
        model.self_collision_pairs().len() + 1
    );
    // A link the URDF lacks: an error naming the file, the line and the link.
    let text = std::fs::read_to_string(robots_dir().join("ur5-ros/ur5.srdf"))
        .unwrap()
        .replace(
            r#"link1="wrist_1_link" link2="wrist_3_link""#,
            r#"link1="wrist_1_link" link2="wrist_9_link""#,
        );
    spec.srdf = Some(Srdf::parse(&text, Path::new("edited.srdf")).unwrap());
    let err = Model::from_urdf_file(&urdf, &spec).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, UrdfError::UnknownSrdfLink { link, .. } if link == "wrist_9_link")
            && msg.contains("edited.srdf"),
        "{msg}"
    );
    // A link of the URDF outside the chain is fine.
    let text = text.replace("wrist_9_link", "world");
    spec.srdf = Some(Srdf::parse(&text, Path::new("edited.srdf")).unwrap());
    Model::from_urdf_file(&urdf, &spec).unwrap();
    // Not an SRDF at all.
    assert!(
        Srdf::parse(
            "<robot><disable_collisions link1=\"a\"/></robot>",
            Path::new("x.srdf")
        )
        .is_err()
    );
}

/// A gripper hanging off the tip: a palm on a fixed joint, a finger on a
/// prismatic joint and a second finger mimicking it.
fn gripper_arm() -> String {
    r#"<robot name="g">
  <link name="a"/><link name="b"/><link name="c"/>
  <link name="palm"><collision><geometry><box size="0.1 0.1 0.02"/></geometry></collision></link>
  <link name="f1"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="f2"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="object"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="palm_joint" type="fixed"><parent link="c"/><child link="palm"/><origin xyz="0 0 0.1"/></joint>
  <joint name="finger1" type="prismatic"><parent link="palm"/><child link="f1"/><origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="0.01" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="finger2" type="prismatic"><parent link="palm"/><child link="f2"/><origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="-0.04" upper="-0.01" effort="1" velocity="1"/><mimic joint="finger1" multiplier="-1"/></joint>
  <joint name="loose" type="floating"><parent link="palm"/><child link="object"/></joint>
</robot>"#
        .to_string()
}

#[test]
fn links_off_the_chain_are_held_at_fixed_joint_values() {
    let text = gripper_arm();
    let center = |m: &Model, link: &str| {
        let li = m.link_index(link).unwrap();
        let s = m.shapes().iter().find(|s| s.link == li).unwrap();
        let mut d = m.new_data();
        forward_kinematics(m, &mut d, &vec![0.0; m.dof()]);
        d.body(s.body).transform_point(&s.bounding_sphere().0)
    };
    // Default: finger1 at 0 clamped to 0.01; finger2 follows it (-0.01).
    let m = Model::from_urdf_str(&text, &ChainSpec::new("a", "c")).unwrap();
    assert!((center(&m, "f1") - Vector3::new(0.01, 0.0, 0.65)).norm() < 1e-12);
    assert!((center(&m, "f2") - Vector3::new(-0.01, 0.0, 0.65)).norm() < 1e-12);
    assert!(m.warnings().contains(&Warning::FixedBranch {
        joint: "finger1".into(),
        value: 0.01
    }));
    assert!(m.warnings().contains(&Warning::IgnoredBranch {
        joint: "loose".into()
    }));
    assert!(m.link_index("object").is_none());
    // Given values.
    let mut spec = ChainSpec::new("a", "c");
    spec.fixed_joints.insert("finger1".into(), 0.03);
    let m = Model::from_urdf_str(&text, &spec).unwrap();
    assert!((center(&m, "f1").x - 0.03).abs() < 1e-12);
    assert!((center(&m, "f2").x + 0.03).abs() < 1e-12);
    // A joint on the chain held at a value is folded in: one joint fewer, the links beyond it
    // where that value puts them (j2 at 0.5 rad turns the palm, 0.1 m beyond j2, by 0.5 rad about y).
    let mut spec = ChainSpec::new("a", "c");
    spec.fixed_joints.insert("j2".into(), 0.5);
    let m = Model::from_urdf_str(&text, &spec).unwrap();
    assert_eq!(m.dof(), 1);
    assert_eq!(m.joints()[0].name, "j1");
    let palm = center(&m, "palm");
    let expect = Vector3::new(0.1 * 0.5f64.sin(), 0.0, 0.5 + 0.1 * 0.5f64.cos());
    assert!((palm - expect).norm() < 1e-12, "{palm:?}");
    // Bad values: out of limits (off the chain and on it), no such joint.
    for (joint, v) in [("finger1", 0.5), ("j2", 4.0), ("nope", 0.0)] {
        let mut spec = ChainSpec::new("a", "c");
        spec.fixed_joints.insert(joint.into(), v);
        let err = Model::from_urdf_str(&text, &spec).unwrap_err();
        assert!(
            matches!(&err, UrdfError::FixedJoint { joint: j, .. } if j == joint),
            "{err:?}"
        );
    }
}

#[test]
fn pairs_in_contact_everywhere_are_found_and_the_rest_stay() {
    // A thin post on the base: the balls of c, d and e meet it only at
    // some configurations. Then a big ball on the base around the second
    // joint, which d's ball (0.3 m from that joint) always meets and e's
    // ball (0.3 m further, folding back when j4 turns past 0.82 rad) only
    // sometimes.
    let urdf = r#"<robot name="p">
  <link name="a"><collision><origin xyz="0 0 0.5"/><geometry><cylinder radius="0.02" length="1.0"/></geometry></collision></link>
  <link name="b"/>
  <link name="c"><collision><origin xyz="0 0 0.3"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="d"><collision><origin xyz="0 0 0.0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="e"><collision><origin xyz="0 0 0.3"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="d"/><child link="e"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#;
    let model = Model::from_urdf_str(urdf, &ChainSpec::new("a", "e")).unwrap();
    assert!(always_in_contact(&model, 300, 9).is_empty());
    let urdf2 = urdf.replace(
        r#"<cylinder radius="0.02" length="1.0"/>"#,
        r#"<sphere radius="0.5"/>"#,
    );
    let model = Model::from_urdf_str(&urdf2, &ChainSpec::new("a", "e")).unwrap();
    let found = always_in_contact(&model, 300, 9);
    assert!(found.contains(&("a".into(), "d".into())), "{found:?}");
    assert!(!found.contains(&("a".into(), "e".into())), "{found:?}");
}

#[test]
fn obstacles_meet_hulls_where_the_meshes_are() {
    let r = robot("ur5-ros");
    let model = &r.arm;
    let mut data = model.new_data();
    forward_kinematics(model, &mut data, r.home());
    // A thin slab just above the highest point of the arm at home, then
    // touching it.
    let top = model
        .collision_meshes()
        .iter()
        .flat_map(|m| {
            m.mesh
                .vertices
                .iter()
                .map(|v| data.body(m.body).transform_point(v).z)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let slab = |z: f64| BoxObstacle {
        pose: Pose::from_translation(Vector3::new(0.0, 0.0, z + 0.01)),
        half: Vector3::new(2.0, 2.0, 0.01),
        min_body: 0,
    };
    assert_eq!(
        check_obstacles(model, &data, &[slab(top + 0.002)], 0.0),
        None
    );
    assert!(check_obstacles(model, &data, &[slab(top - 0.002)], 0.0).is_some());
    assert!(check_obstacles(model, &data, &[slab(top + 0.002)], 0.005).is_some());
}

#[test]
fn decomposition_is_opt_in_per_link_and_contains_the_mesh() {
    let dir = robots_dir().join("ur5-ros");
    let mut spec = ChainSpec::new("base_link", "tool0");
    spec.meshes.resolver = PackageResolver::new().with_package_paths([dir.clone()]);
    spec.meshes.decompose = Decompose::Links(vec!["upper_arm_link".into()]);
    let m = Model::from_urdf_file(dir.join("ur5.urdf"), &spec).unwrap();
    for cm in m.collision_meshes() {
        let pieces = cm.shapes.len();
        if cm.link == "upper_arm_link" {
            assert!(pieces > 1, "the upper arm is split");
            // Every vertex of the mesh is in some piece.
            for v in &cm.mesh.vertices {
                assert!(
                    cm.shapes
                        .iter()
                        .any(|&s| m.shapes()[s].hull().unwrap().depth(v) >= -1e-9)
                );
            }
        } else {
            assert_eq!(pieces, 1, "{}", cm.link);
        }
    }
    spec.meshes.decompose = Decompose::Links(vec!["no_link".into()]);
    assert!(matches!(
        Model::from_urdf_file(dir.join("ur5.urdf"), &spec),
        Err(UrdfError::UnknownDecomposeLink(l)) if l == "no_link"
    ));
}

#[test]
fn exact_mesh_check_sees_contact_containment_and_margins() {
    // Two copies of the box mesh as links of a model, placed by hand.
    let r = robot("ur5-ros");
    let meshes = r.arm.collision_meshes();
    let (a, b) = (&meshes[1], &meshes[4]); // shoulder and wrist 1
    let far = Pose::from_translation(Vector3::new(2.0, 0.0, 0.0));
    assert!(!meshes_within(a, &Pose::IDENTITY, b, &far, 0.0));
    assert!(
        meshes_within(a, &Pose::IDENTITY, a, &Pose::IDENTITY, 0.0),
        "a mesh meets itself"
    );
    // Shifted until the bounding boxes are 1 cm apart along x: within a
    // 2 cm margin, not within 0.
    let (_, ahi) = a.mesh.bounds();
    let (blo, _) = b.mesh.bounds();
    let gap = Pose::from_translation(Vector3::new(ahi.x - blo.x + 0.01, 0.0, 0.0));
    assert!(!meshes_within(a, &Pose::IDENTITY, b, &gap, 0.0));
    assert!(meshes_within(a, &Pose::IDENTITY, b, &gap, 0.05));
    // A small box deep inside a big one: no triangles meet, containment does.
    let nested = |at: &str| {
        format!(
            r#"<robot name="n">
  <link name="a"><collision><geometry><mesh filename="box_binary.stl" scale="10 10 10"/></geometry></collision></link>
  <link name="b"/><link name="c"/>
  <link name="d"><collision><origin xyz="{at}"/><geometry><mesh filename="box_ascii.stl"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="c"/><child link="d"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#
        )
    };
    for (at, inside) in [("0.5 0.3 0.2", true), ("3 0 0", false)] {
        let mut spec = ChainSpec::new("a", "d");
        spec.meshes.base_dir = Some(data(""));
        let m = Model::from_urdf_str(&nested(at), &spec).unwrap();
        let mut d = m.new_data();
        forward_kinematics(&m, &mut d, &[0.0, 0.0, 0.0]);
        let (x, y) = (&m.collision_meshes()[0], &m.collision_meshes()[1]);
        assert_eq!(
            meshes_within(x, d.body(0), y, d.body(3), 0.0),
            inside,
            "{at}"
        );
        assert_eq!(check_self_exact(&m, &d) != Contact::Free, inside, "{at}");
        assert_eq!(check_self(&m, &d) != Contact::Free, inside, "{at}: hulls");
    }
}
