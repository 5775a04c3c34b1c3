//! Triangle meshes from the files URDF `<mesh>` elements name: STL (binary
//! and ASCII), Collada (`.dae`) and Wavefront OBJ.
//!
//! Entry points: [`TriMesh::from_file`] (format from the file extension,
//! case-insensitive) and [`TriMesh::from_bytes`].
//!
//! * **STL**: binary when the size is `84 + 50·n` for the triangle count `n`
//!   in the header, ASCII otherwise (`solid … facet … outer loop … vertex`;
//!   a loop of more than three vertices is fan-triangulated). Units are
//!   whatever the file was written in: URDF convention is metres, and the
//!   URDF `scale` converts others.
//! * **Collada**: the `<unit meter>` factor and the `<up_axis>` (`Z_UP` is
//!   the URDF convention; `Y_UP` and `X_UP` are turned so that the file's up
//!   axis becomes `z`, following the Collada specification's right/up/in
//!   axes); the node hierarchy of the scene's `<visual_scene>` (or every
//!   geometry once, when the file has no scene) with `<matrix>`,
//!   `<translate>`, `<rotate>` and `<scale>` applied in document order and
//!   `<instance_node>` followed; `<triangles>`, `<polylist>`, `<polygons>`
//!   (holes of `<ph>` ignored: the outer boundary covers them), `<trifans>`
//!   and `<tristrips>`, with `<vertices>` and `<source>` accessors of any
//!   stride. Materials, normals and texture coordinates are ignored.
//! * **OBJ**: `v` and `f` (`v`, `v/vt`, `v//vn`, `v/vt/vn`, negative indices
//!   counted back from the last vertex); polygons are fan-triangulated;
//!   every other statement is ignored.
//!
//! Identical vertices are merged (exact equality), since STL repeats each
//! vertex for every triangle that uses it. A file with no triangle is an
//! error, as is any number that does not parse, an index out of range or a
//! truncated binary STL: the error names the file and, for text formats,
//! the line.
//!
//! Note on the up axis: ROS viewers read Collada through assimp and some
//! reset the root transform that carries its up-axis rotation, so a mesh
//! that is not `Z_UP` can look different there; check such a mesh against
//! its visual.

mod collada;
mod obj;
mod stl;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::spatial::Pose;

/// A triangle mesh: vertices (m, in the mesh's own frame) and triangles as
/// vertex index triples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// The vertices.
    pub vertices: Vec<Vector3<f64>>,
    /// The triangles, indices into [`TriMesh::vertices`].
    pub triangles: Vec<[u32; 3]>,
}

/// The mesh file formats read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MeshFormat {
    /// STL, binary or ASCII.
    Stl,
    /// Collada (`.dae`).
    Collada,
    /// Wavefront OBJ.
    Obj,
}

impl MeshFormat {
    /// The format named by a file extension (`stl`, `dae`, `obj`, any case).
    pub fn from_path(path: &Path) -> Option<MeshFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "stl" => Some(MeshFormat::Stl),
            "dae" => Some(MeshFormat::Collada),
            "obj" => Some(MeshFormat::Obj),
            _ => None,
        }
    }
}

/// A mesh file that cannot be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The file could not be read.
    #[error("cannot read mesh `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The extension is none of `stl`, `dae`, `obj`.
    #[error("mesh `{path}`: unknown format (expected a .stl, .dae or .obj file)")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The contents do not parse.
    #[error("mesh `{path}`{}: {message}", line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The line, for text formats.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The file parses but holds no triangle.
    #[error("mesh `{path}` has no triangles")]
    Empty {
        /// The file.
        path: PathBuf,
    },
}

/// A parse failure inside one of the format readers, before the path is
/// attached.
pub(crate) struct ParseFailure {
    pub line: Option<usize>,
    pub message: String,
}

impl ParseFailure {
    pub(crate) fn at(line: usize, message: impl Into<String>) -> Self {
        Self {
            line: Some(line),
            message: message.into(),
        }
    }
    pub(crate) fn new(message: impl Into<String>) -> Self {
        Self {
            line: None,
            message: message.into(),
        }
    }
}

/// Builds a mesh, merging identical vertices.
#[derive(Default)]
pub(crate) struct Builder {
    mesh: TriMesh,
    index: HashMap<[u64; 3], u32>,
}

impl Builder {
    pub(crate) fn vertex(&mut self, p: Vector3<f64>) -> u32 {
        // +0.0 and -0.0 are the same point.
        let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
        let n = self.mesh.vertices.len() as u32;
        *self.index.entry(key).or_insert_with(|| {
            self.mesh.vertices.push(p);
            n
        })
    }

    /// A triangle of vertex ids; degenerate ones (a repeated vertex) are dropped.
    pub(crate) fn triangle(&mut self, a: u32, b: u32, c: u32) {
        if a != b && b != c && a != c {
            self.mesh.triangles.push([a, b, c]);
        }
    }

    /// Fan-triangulates a polygon of vertex ids.
    pub(crate) fn polygon(&mut self, ids: &[u32]) {
        for k in 1..ids.len().saturating_sub(1) {
            self.triangle(ids[0], ids[k], ids[k + 1]);
        }
    }

    pub(crate) fn finish(self) -> TriMesh {
        self.mesh
    }
}

impl TriMesh {
    /// Reads a mesh file; the format comes from its extension.
    ///
    /// ```
    /// use graspmap_geometry::mesh::TriMesh;
    /// let dir = std::env::temp_dir().join(format!("graspmap-doc-mesh-{}", std::process::id()));
    /// std::fs::create_dir_all(&dir).unwrap();
    /// let path = dir.join("tri.obj");
    /// std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    /// let mesh = TriMesh::from_file(&path).unwrap();
    /// assert_eq!((mesh.vertices.len(), mesh.triangles.len()), (3, 1));
    /// std::fs::remove_dir_all(&dir).unwrap();
    /// ```
    pub fn from_file(path: impl AsRef<Path>) -> Result<TriMesh, MeshError> {
        let path = path.as_ref();
        let format = MeshFormat::from_path(path).ok_or_else(|| MeshError::UnknownFormat {
            path: path.to_owned(),
        })?;
        let bytes = std::fs::read(path).map_err(|source| MeshError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_bytes(&bytes, format, path)
    }

    /// Parses mesh bytes of a known format; `path` only names the source in
    /// errors.
    pub fn from_bytes(bytes: &[u8], format: MeshFormat, path: &Path) -> Result<TriMesh, MeshError> {
        let parsed = match format {
            MeshFormat::Stl => stl::parse(bytes),
            MeshFormat::Obj => text(bytes).and_then(obj::parse),
            MeshFormat::Collada => text(bytes).and_then(collada::parse),
        };
        let mesh = parsed.map_err(|f| MeshError::Parse {
            path: path.to_owned(),
            line: f.line,
            message: f.message,
        })?;
        if mesh.triangles.is_empty() {
            return Err(MeshError::Empty {
                path: path.to_owned(),
            });
        }
        Ok(mesh)
    }

    /// The mesh with every vertex scaled per axis (URDF `<mesh scale>`). A
    /// negative scale mirrors the mesh; triangles are reversed then, so
    /// their orientation stays consistent.
    pub fn scaled(mut self, scale: [f64; 3]) -> TriMesh {
        for v in &mut self.vertices {
            v.x *= scale[0];
            v.y *= scale[1];
            v.z *= scale[2];
        }
        if scale[0] * scale[1] * scale[2] < 0.0 {
            for t in &mut self.triangles {
                t.swap(1, 2);
            }
        }
        self
    }

    /// The mesh with every vertex mapped by `pose`.
    pub fn transformed(mut self, pose: &Pose) -> TriMesh {
        for v in &mut self.vertices {
            *v = pose.transform_point(v);
        }
        self
    }

    /// The corners of the axis-aligned bounding box (m): `(min, max)`.
    pub fn bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for v in &self.vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        (lo, hi)
    }

    /// The three corners of triangle `t`.
    pub fn triangle(&self, t: usize) -> [Vector3<f64>; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }
}

fn text(bytes: &[u8]) -> Result<&str, ParseFailure> {
    // A UTF-8 byte-order mark is allowed.
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        ParseFailure::at(line, "not UTF-8 text")
    })
}

/// Parses one finite number of a text format.
pub(crate) fn number(tok: &str, line: usize) -> Result<f64, ParseFailure> {
    match tok.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(ParseFailure::at(
            line,
            format!("`{tok}` is not a finite number"),
        )),
    }
}
