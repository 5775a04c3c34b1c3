//! glTF binaries written by a view, read back: the layout the specification asks for, world poses
//! against nalgebra's composition, shared meshes written once.

use std::sync::Arc;

use graspmap_geometry::Pose;
use graspmap_view::{Geometry, Glb, Rgba, Triangles, View, Z_UP_TO_Y_UP};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

fn sample() -> (View, Vec<(&'static str, Isometry3<f64>)>) {
    let mut v = View::new();
    let a_iso = Isometry3::from_parts(
        Translation3::new(1.0, -2.0, 0.5),
        UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1),
    );
    let b_local = Isometry3::from_parts(
        Translation3::new(0.1, 0.2, -0.3),
        UnitQuaternion::from_euler_angles(-1.0, 0.5, 2.5),
    );
    let shared = Arc::new(Triangles::cuboid(Vector3::new(0.1, 0.2, 0.3)));
    let a = v
        .add(
            None,
            "robot/a",
            Pose::from_isometry(&a_iso),
            vec![Geometry::mesh(shared.clone(), Rgba::rgb(200, 10, 10))],
        )
        .unwrap();
    v.add(
        Some(a),
        "robot/a/b",
        Pose::from_isometry(&b_local),
        vec![
            Geometry::mesh(shared.clone(), Rgba::rgb(200, 10, 10).with_alpha(80)),
            Geometry::Points {
                positions: vec![[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]],
                colours: vec![Rgba::rgb(1, 2, 3), Rgba::rgb(4, 5, 6)],
            },
        ],
    )
    .unwrap();
    v.add(
        None,
        "lines",
        Pose::IDENTITY,
        vec![Geometry::polyline(
            &[Vector3::zeros(), Vector3::x(), Vector3::new(1.0, 1.0, 0.0)],
            Rgba::rgb(0, 0, 0),
        )],
    )
    .unwrap();
    (v, vec![("robot/a", a_iso), ("robot/a/b", a_iso * b_local)])
}

#[test]
fn the_binary_has_the_layout_of_the_specification() {
    let (v, _) = sample();
    let bytes = v.to_glb();
    assert_eq!(&bytes[0..4], b"glTF");
    assert_eq!(u32::from_le_bytes(bytes[4..8].try_into().unwrap()), 2);
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
        bytes.len()
    );
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    assert_eq!(&bytes[16..20], b"JSON");
    assert_eq!(json_len % 4, 0, "chunks are 4-byte aligned");
    let bin_at = 20 + json_len;
    let bin_len = u32::from_le_bytes(bytes[bin_at..bin_at + 4].try_into().unwrap()) as usize;
    assert_eq!(&bytes[bin_at + 4..bin_at + 8], b"BIN\0");
    assert_eq!(bin_at + 8 + bin_len, bytes.len());
    let g = Glb::from_bytes(&bytes).unwrap();
    assert_eq!(g.json["buffers"][0]["byteLength"], bin_len);
    // Every buffer view inside the buffer, every accessor aligned to its component size, and
    // positions carry the bounds the specification requires.
    for view in g.json["bufferViews"].as_array().unwrap() {
        let end = view["byteOffset"].as_u64().unwrap() + view["byteLength"].as_u64().unwrap();
        assert!(end as usize <= bin_len);
        assert_eq!(view["byteOffset"].as_u64().unwrap() % 4, 0);
    }
    let positions: Vec<_> = g.json["accessors"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|a| a["type"] == "VEC3")
        .collect();
    assert!(
        positions
            .iter()
            .all(|a| a["min"].is_array() && a["max"].is_array())
    );
    // The cuboid shared by two nodes is one positions accessor, with the points' and the line's.
    assert_eq!(positions.len(), 3);
    let mats = g.json["materials"].as_array().unwrap();
    assert_eq!(
        mats.iter().filter(|m| m["alphaMode"] == "BLEND").count(),
        1,
        "the faint copy alone is blended"
    );
}

#[test]
fn world_poses_read_back_are_the_composed_poses() {
    let (v, expected) = sample();
    let g = Glb::from_bytes(&v.to_glb()).unwrap();
    // The root turns z up into y up: the raw matrix of a node is Rx(−90°) times its z-up pose.
    let raw = g.node("robot/a").unwrap().world;
    let a = expected[0].1.to_homogeneous();
    let mut root = nalgebra::Matrix4::identity();
    root.fixed_view_mut::<3, 3>(0, 0).copy_from(&Z_UP_TO_Y_UP);
    assert!((raw - root * a).norm() < 1e-12);
    // z up in the world is y up in glTF.
    let up = root * nalgebra::Vector4::new(0.0, 0.0, 1.0, 0.0);
    assert!((up - nalgebra::Vector4::new(0.0, 1.0, 0.0, 0.0)).norm() < 1e-15);
    for (name, iso) in expected {
        let p = g.world_pose(name).unwrap();
        let want = Pose::from_isometry(&iso);
        assert!((p.pos - want.pos).norm() < 1e-12, "{name}");
        assert!((p.rot - want.rot).norm() < 1e-12, "{name}");
        let id = v.find(name).unwrap();
        assert!((v.world_pose(id).pos - want.pos).norm() < 1e-12);
        let i = v.nodes().iter().position(|n| n.name == name).unwrap();
        assert!((v.world_poses()[i].pos - want.pos).norm() < 1e-12);
    }
    let b = g.node("robot/a/b").unwrap();
    assert_eq!(b.primitives, vec![(4, 8), (0, 2)]);
    assert_eq!(
        g.positions("robot/a/b", 0),
        vec![[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]]
    );
    assert_eq!(g.positions("lines", 1).len(), 4);
}

#[test]
fn bad_bytes_are_named() {
    let (v, _) = sample();
    let mut bytes = v.to_glb();
    for (cut, want) in [(3, "header"), (bytes.len() - 1, "says")] {
        let e = Glb::from_bytes(&bytes[..cut]).unwrap_err().to_string();
        assert!(e.contains(want), "{e}");
    }
    bytes[0] = b'x';
    assert!(
        Glb::from_bytes(&bytes)
            .unwrap_err()
            .to_string()
            .contains("magic")
    );
}
