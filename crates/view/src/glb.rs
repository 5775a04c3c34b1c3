//! The glTF 2.0 binary writer: one JSON chunk, one binary chunk, no extension.
//!
//! Layout: every vertex array is one buffer view and one accessor (positions `VEC3` float with
//! their bounds, point colours `VEC4` normalized unsigned bytes, indices `SCALAR` unsigned int);
//! a mesh's triangles shared by several nodes are written once and referenced by each. Meshes
//! carry no normals: glTF readers shade such triangles flat (the specification's rule), which
//! suits CAD parts and boxes. One material per colour, `BLEND` where its alpha is below 255,
//! double-sided (a URDF mesh's winding is not always outward).

use std::collections::HashMap;
use std::sync::Arc;

use serde_json::{Value, json};

use crate::{Geometry, ROOT, Rgba, Triangles, View, Z_UP_TO_Y_UP};

pub(crate) const GLB_MAGIC: u32 = 0x4654_6C67; // "glTF"
pub(crate) const CHUNK_JSON: u32 = 0x4E4F_534A; // "JSON"
pub(crate) const CHUNK_BIN: u32 = 0x004E_4942; // "BIN\0"
const FLOAT: u32 = 5126;
const UNSIGNED_BYTE: u32 = 5121;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const POINTS: u32 = 0;
const LINES: u32 = 1;
const TRIANGLES: u32 = 4;

/// The JSON and binary chunks as they are built.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
    materials: Vec<Value>,
    material_of: HashMap<(Rgba, bool), usize>,
    meshes: Vec<Value>,
    /// Accessors (positions, indices) of triangles already written, by their `Arc`.
    triangles: HashMap<*const Triangles, (usize, usize)>,
}

impl Builder {
    /// Appends `bytes` as a buffer view (4-byte aligned) and returns its index.
    fn view(&mut self, bytes: &[u8], target: u32) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.views.push(json!({
            "buffer": 0,
            "byteOffset": offset,
            "byteLength": bytes.len(),
            "target": target,
        }));
        self.views.len() - 1
    }

    fn positions(&mut self, p: &[[f32; 3]]) -> usize {
        let mut bytes = Vec::with_capacity(12 * p.len());
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for v in p {
            for k in 0..3 {
                bytes.extend_from_slice(&v[k].to_le_bytes());
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        let view = self.view(&bytes, ARRAY_BUFFER);
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": FLOAT,
            "count": p.len(),
            "type": "VEC3",
            "min": lo,
            "max": hi,
        }));
        self.accessors.len() - 1
    }

    fn colours(&mut self, c: &[Rgba]) -> usize {
        let mut bytes = Vec::with_capacity(4 * c.len());
        for col in c {
            let l = col.linear();
            bytes.extend(l.map(|v| (v * 255.0).round().clamp(0.0, 255.0) as u8));
        }
        let view = self.view(&bytes, ARRAY_BUFFER);
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": UNSIGNED_BYTE,
            "normalized": true,
            "count": c.len(),
            "type": "VEC4",
        }));
        self.accessors.len() - 1
    }

    fn indices(&mut self, i: &[u32]) -> usize {
        let bytes: Vec<u8> = i.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, ELEMENT_ARRAY_BUFFER);
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": UNSIGNED_INT,
            "count": i.len(),
            "type": "SCALAR",
        }));
        self.accessors.len() - 1
    }

    /// The material of `colour`, blended when its alpha or `blend` says so.
    fn material(&mut self, colour: Rgba, blend: bool) -> usize {
        let blend = blend || colour.a < 255;
        if let Some(&m) = self.material_of.get(&(colour, blend)) {
            return m;
        }
        let mut m = json!({
            "pbrMetallicRoughness": {
                "baseColorFactor": colour.linear(),
                "metallicFactor": 0.0,
                "roughnessFactor": 0.8,
            },
            "doubleSided": true,
        });
        if blend {
            m["alphaMode"] = json!("BLEND");
        }
        self.materials.push(m);
        let i = self.materials.len() - 1;
        self.material_of.insert((colour, blend), i);
        i
    }

    fn primitive(&mut self, g: &Geometry) -> Value {
        match g {
            Geometry::Mesh { triangles, colour } => {
                let key = Arc::as_ptr(triangles);
                let (pos, idx) = match self.triangles.get(&key) {
                    Some(&a) => a,
                    None => {
                        let a = (
                            self.positions(&triangles.positions),
                            self.indices(&triangles.indices),
                        );
                        self.triangles.insert(key, a);
                        a
                    }
                };
                json!({
                    "attributes": { "POSITION": pos },
                    "indices": idx,
                    "material": self.material(*colour, false),
                    "mode": TRIANGLES,
                })
            }
            Geometry::Points { positions, colours } => {
                let pos = self.positions(positions);
                let col = self.colours(colours);
                // The points' colours are theirs; the material's factor is white.
                let blend = colours.iter().any(|c| c.a < 255);
                json!({
                    "attributes": { "POSITION": pos, "COLOR_0": col },
                    "material": self.material(Rgba::rgb(255, 255, 255), blend),
                    "mode": POINTS,
                })
            }
            Geometry::Lines { positions, colour } => {
                let pos = self.positions(positions);
                json!({
                    "attributes": { "POSITION": pos },
                    "material": self.material(*colour, false),
                    "mode": LINES,
                })
            }
        }
    }
}

/// A pose as glTF's `translation` and `rotation` (quaternion x, y, z, w).
fn trs(rot: &nalgebra::Matrix3<f64>, pos: &nalgebra::Vector3<f64>) -> (Value, Value) {
    let q = nalgebra::UnitQuaternion::from_matrix(rot);
    let c = q.coords;
    (json!([pos.x, pos.y, pos.z]), json!([c.x, c.y, c.z, c.w]))
}

pub(crate) fn write(view: &View) -> Vec<u8> {
    let mut b = Builder::default();
    let n = view.nodes.len();
    // Node 0 is the root; node k + 1 is the view's node k.
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n + 1];
    for (k, node) in view.nodes.iter().enumerate() {
        let parent = node.parent.map_or(0, |p| p.0 + 1);
        children[parent].push(k + 1);
    }
    let (_, root_rotation) = trs(&Z_UP_TO_Y_UP, &nalgebra::Vector3::zeros());
    let mut nodes = vec![json!({ "name": ROOT, "rotation": root_rotation })];
    for node in &view.nodes {
        let (t, r) = trs(&node.pose.rot, &node.pose.pos);
        let mut v = json!({ "name": node.name });
        if node.pose.pos != nalgebra::Vector3::zeros() {
            v["translation"] = t;
        }
        if node.pose.rot != nalgebra::Matrix3::identity() {
            v["rotation"] = r;
        }
        if !node.geometry.is_empty() {
            let primitives: Vec<Value> = node.geometry.iter().map(|g| b.primitive(g)).collect();
            b.meshes
                .push(json!({ "name": node.name, "primitives": primitives }));
            v["mesh"] = json!(b.meshes.len() - 1);
        }
        nodes.push(v);
    }
    for (k, c) in children.into_iter().enumerate() {
        if !c.is_empty() {
            nodes[k]["children"] = json!(c);
        }
    }
    while !b.bin.len().is_multiple_of(4) {
        b.bin.push(0);
    }
    let mut doc = json!({
        "asset": {
            "version": "2.0",
            "generator": concat!("graspmap-view ", env!("CARGO_PKG_VERSION")),
        },
        "scene": 0,
        "scenes": [{ "name": "graspmap", "nodes": [0] }],
        "nodes": nodes,
    });
    for (key, list) in [
        ("meshes", b.meshes),
        ("materials", b.materials),
        ("accessors", b.accessors),
        ("bufferViews", b.views),
    ] {
        if !list.is_empty() {
            doc[key] = Value::Array(list);
        }
    }
    if !b.bin.is_empty() {
        doc["buffers"] = json!([{ "byteLength": b.bin.len() }]);
    }
    let mut text = serde_json::to_vec(&doc).expect("a JSON value serializes");
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let bin_chunk = if b.bin.is_empty() { 0 } else { 8 + b.bin.len() };
    let total = 12 + 8 + text.len() + bin_chunk;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(&GLB_MAGIC.to_le_bytes());
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(&text);
    if !b.bin.is_empty() {
        out.extend_from_slice(&(b.bin.len() as u32).to_le_bytes());
        out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
        out.extend_from_slice(&b.bin);
    }
    out
}
