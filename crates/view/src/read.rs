//! Reading a glTF 2.0 binary back: its nodes by name, their world poses in z-up coordinates and
//! what their meshes hold. A reader for tests and tools, of the files [`View::to_glb`] writes and
//! of other writers' (any node transform: translation, rotation, scale, matrix).
//!
//! [`View::to_glb`]: crate::View::to_glb

use std::collections::HashMap;
use std::path::Path;

use graspmap_geometry::Pose;
use nalgebra::{Matrix3, Matrix4, Quaternion, UnitQuaternion, Vector3};
use serde_json::Value;

use crate::glb::{CHUNK_BIN, CHUNK_JSON, GLB_MAGIC};
use crate::{ViewError, Z_UP_TO_Y_UP};

/// One node of a [`Glb`].
#[derive(Clone, Debug)]
pub struct GlbNode {
    /// Its index in the file's `nodes`.
    pub index: usize,
    /// Its name (empty when the file gives none).
    pub name: String,
    /// Its world transform in glTF's frame (y up), column-major as glTF writes matrices.
    pub world: Matrix4<f64>,
    /// Its mesh's primitives: `(mode, vertex count)`, mode 0 points, 1 lines, 4 triangles.
    pub primitives: Vec<(u64, u64)>,
}

/// A parsed glTF 2.0 binary.
#[derive(Clone, Debug)]
pub struct Glb {
    /// The JSON chunk.
    pub json: Value,
    /// The binary chunk (empty without one).
    pub bin: Vec<u8>,
    /// The nodes of the default scene, in file order of their visit (parents before children).
    pub nodes: Vec<GlbNode>,
    by_name: HashMap<String, usize>,
}

fn bad(what: impl Into<String>) -> ViewError {
    ViewError::BadGlb(what.into())
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, ViewError> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes(s.try_into().expect("four bytes")))
        .ok_or_else(|| bad(format!("ends at byte {} inside a header", b.len())))
}

/// A node's local transform: `matrix`, or `translation · rotation · scale`.
fn local(node: &Value) -> Result<Matrix4<f64>, ViewError> {
    let nums = |key: &str, n: usize| -> Result<Option<Vec<f64>>, ViewError> {
        match node.get(key) {
            None => Ok(None),
            Some(v) => {
                let a: Option<Vec<f64>> = v
                    .as_array()
                    .map(|a| a.iter().filter_map(Value::as_f64).collect());
                match a {
                    Some(a) if a.len() == n => Ok(Some(a)),
                    _ => Err(bad(format!("node `{key}` is not {n} numbers"))),
                }
            }
        }
    };
    if let Some(m) = nums("matrix", 16)? {
        return Ok(Matrix4::from_column_slice(&m));
    }
    let mut out = Matrix4::identity();
    if let Some(s) = nums("scale", 3)? {
        out = Matrix4::new_nonuniform_scaling(&Vector3::new(s[0], s[1], s[2]));
    }
    if let Some(r) = nums("rotation", 4)? {
        let q = UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
        out = q.to_homogeneous() * out;
    }
    if let Some(t) = nums("translation", 3)? {
        out = Matrix4::new_translation(&Vector3::new(t[0], t[1], t[2])) * out;
    }
    Ok(out)
}

impl Glb {
    /// Reads the file at `path`.
    ///
    /// # Errors
    ///
    /// [`ViewError::Io`], or [`ViewError::BadGlb`] for bytes that are not a glTF 2.0 binary.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Glb, ViewError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| ViewError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Glb::from_bytes(&bytes)
    }

    /// Parses `bytes`.
    ///
    /// # Errors
    ///
    /// [`ViewError::BadGlb`] naming what is wrong: the header, a chunk, the JSON, a node's
    /// transform, a node index past the list or a cycle.
    pub fn from_bytes(bytes: &[u8]) -> Result<Glb, ViewError> {
        if u32_at(bytes, 0)? != GLB_MAGIC {
            return Err(bad("the magic is not `glTF`"));
        }
        if u32_at(bytes, 4)? != 2 {
            return Err(bad(format!("version {}, expected 2", u32_at(bytes, 4)?)));
        }
        let total = u32_at(bytes, 8)? as usize;
        if total != bytes.len() {
            return Err(bad(format!(
                "the header says {total} bytes, the file has {}",
                bytes.len()
            )));
        }
        let (mut json, mut bin) = (None, Vec::new());
        let mut at = 12;
        while at < bytes.len() {
            let len = u32_at(bytes, at)? as usize;
            let kind = u32_at(bytes, at + 4)?;
            let data = bytes
                .get(at + 8..at + 8 + len)
                .ok_or_else(|| bad(format!("a chunk at byte {at} runs past the end")))?;
            match kind {
                CHUNK_JSON => {
                    json = Some(
                        serde_json::from_slice::<Value>(data)
                            .map_err(|e| bad(format!("the JSON chunk: {e}")))?,
                    )
                }
                CHUNK_BIN => bin = data.to_vec(),
                _ => {}
            }
            at += 8 + len;
        }
        let json = json.ok_or_else(|| bad("no JSON chunk"))?;
        if json["asset"]["version"].as_str() != Some("2.0") {
            return Err(bad("asset.version is not \"2.0\""));
        }
        let list: &[Value] = json["nodes"].as_array().map_or(&[], Vec::as_slice);
        let scene = json["scene"].as_u64().unwrap_or(0) as usize;
        let roots: Vec<usize> = json["scenes"][scene]["nodes"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|v| v.as_u64())
                    .map(|v| v as usize)
                    .collect()
            })
            .unwrap_or_default();
        let mut nodes = Vec::new();
        let mut seen = vec![false; list.len()];
        let mut stack: Vec<(usize, Matrix4<f64>)> = roots
            .iter()
            .rev()
            .map(|&r| (r, Matrix4::identity()))
            .collect();
        while let Some((i, parent)) = stack.pop() {
            let node = list
                .get(i)
                .ok_or_else(|| bad(format!("node {i} is past the {} nodes", list.len())))?;
            if std::mem::replace(&mut seen[i], true) {
                return Err(bad(format!(
                    "node {i} is reached twice (a cycle or a shared child)"
                )));
            }
            let world = parent * local(node)?;
            let primitives = match node["mesh"].as_u64() {
                None => Vec::new(),
                Some(m) => json["meshes"][m as usize]["primitives"]
                    .as_array()
                    .ok_or_else(|| bad(format!("mesh {m} has no primitives")))?
                    .iter()
                    .map(|p| {
                        let pos = p["attributes"]["POSITION"].as_u64().unwrap_or(u64::MAX);
                        let count = json["accessors"][pos as usize]["count"].as_u64();
                        (p["mode"].as_u64().unwrap_or(4), count.unwrap_or(0))
                    })
                    .collect(),
            };
            if let Some(c) = node["children"].as_array() {
                for k in c.iter().rev().filter_map(Value::as_u64) {
                    stack.push((k as usize, world));
                }
            }
            nodes.push(GlbNode {
                index: i,
                name: node["name"].as_str().unwrap_or_default().to_owned(),
                world,
                primitives,
            });
        }
        let by_name = nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.name.clone(), i))
            .collect();
        Ok(Glb {
            json,
            bin,
            nodes,
            by_name,
        })
    }

    /// The node named `name`.
    pub fn node(&self, name: &str) -> Option<&GlbNode> {
        self.by_name.get(name).map(|&i| &self.nodes[i])
    }

    /// The world pose of node `name` in z-up coordinates (the root's [`Z_UP_TO_Y_UP`] taken
    /// off); `None` without such a node or when its transform scales.
    pub fn world_pose(&self, name: &str) -> Option<Pose> {
        let m = self.node(name)?.world;
        let rot: Matrix3<f64> = Z_UP_TO_Y_UP.transpose() * m.fixed_view::<3, 3>(0, 0);
        let pos = Z_UP_TO_Y_UP.transpose() * m.fixed_view::<3, 1>(0, 3);
        let orthonormal = (rot.transpose() * rot - Matrix3::identity()).norm() < 1e-6;
        orthonormal.then(|| Pose::new(rot, pos))
    }

    /// The positions of node `name`'s primitives of `mode` (0 points, 1 lines, 4 triangles) in
    /// the node's frame (m).
    pub fn positions(&self, name: &str, mode: u64) -> Vec<[f32; 3]> {
        let mut out = Vec::new();
        let Some(node) = self.node(name) else {
            return out;
        };
        let Some(m) = self.json["nodes"][node.index]["mesh"].as_u64() else {
            return out;
        };
        for p in self.json["meshes"][m as usize]["primitives"]
            .as_array()
            .into_iter()
            .flatten()
        {
            if p["mode"].as_u64().unwrap_or(4) != mode {
                continue;
            }
            let Some(a) = p["attributes"]["POSITION"].as_u64() else {
                continue;
            };
            let acc = &self.json["accessors"][a as usize];
            let view = &self.json["bufferViews"][acc["bufferView"].as_u64().unwrap_or(0) as usize];
            let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
                + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
            let count = acc["count"].as_u64().unwrap_or(0) as usize;
            let stride = view["byteStride"].as_u64().unwrap_or(12) as usize;
            for k in 0..count {
                let at = start + k * stride;
                let Some(b) = self.bin.get(at..at + 12) else {
                    break;
                };
                let f = |j: usize| f32::from_le_bytes(b[4 * j..4 * j + 4].try_into().unwrap());
                out.push([f(0), f(1), f(2)]);
            }
        }
        out
    }
}
