//! 3D views of grasp tables and base-pose plans, written as glTF 2.0 binary (`.glb`).
//!
//! A [`View`] is a tree of named nodes. Each node has a pose in its parent's frame and any number
//! of [`Geometry`] items: triangle meshes of one colour, point clouds coloured per point, and line
//! segments of one colour. [`View::to_glb`] writes it as one self-contained glTF 2.0 binary file
//! that Blender, three.js (`docs/viewer/index.html`), Rerun and every other glTF reader open;
//! [`Glb`] reads such a file back (a test's independent route to a node's world pose).
//!
//! # Frames and units
//!
//! Everything is in metres, in the robotics convention: x forward, y left, **z up**. glTF is y
//! up. The conversion is made in one place: the file's one root node, `world`, carries the
//! rotation [`Z_UP_TO_Y_UP`] (−90° about x, taking z up to y up and y to −z); every node below it
//! is in z-up coordinates. [`Glb::world_pose`] removes it again.
//!
//! # Names
//!
//! A node's name is its full path (`robot/pick/upper_arm_link`, `scene/table`, `table/nodes`), so
//! a viewer's outline can toggle a part and a reader can find a node by name. Names are unique:
//! [`View::add`] refuses a name already used.
//!
//! # Colours
//!
//! Colours are given as sRGB bytes with an alpha ([`Rgba`]), as a figure would give them, and
//! written as glTF's linear factors; an alpha below 255 makes the material blended (a faint
//! pose).
//!
//! ```
//! use graspmap_geometry::Pose;
//! use graspmap_view::{Geometry, Rgba, Triangles, View};
//! use nalgebra::Vector3;
//!
//! let mut view = View::new();
//! let scene = view.group(None, "scene").unwrap();
//! let table = Triangles::cuboid(Vector3::new(0.4, 0.3, 0.01));
//! view.add(
//!     Some(scene),
//!     "scene/table",
//!     Pose::from_xyz_rpy([1.0, 0.0, 0.74], [0.0; 3]),
//!     vec![Geometry::mesh(table, Rgba::rgb(150, 110, 70))],
//! )
//! .unwrap();
//! let glb = view.to_glb();
//! let back = graspmap_view::Glb::from_bytes(&glb).unwrap();
//! let pose = back.world_pose("scene/table").unwrap();
//! assert!((pose.pos - Vector3::new(1.0, 0.0, 0.74)).norm() < 1e-12);
//! ```

mod colour;
mod glb;
mod read;
mod shapes;

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use graspmap_geometry::Pose;
use nalgebra::{Matrix3, Vector3};

pub use colour::{Rgba, UNREACHABLE, reachability_colour, viridis};
pub use read::{Glb, GlbNode};
pub use shapes::Triangles;

/// The rotation of the file's root node `world`: z-up coordinates (robotics) to glTF's y up.
/// It takes `(x, y, z)` to `(x, z, −y)`.
pub const Z_UP_TO_Y_UP: Matrix3<f64> = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0);

/// The name of the file's root node, which holds [`Z_UP_TO_Y_UP`].
pub const ROOT: &str = "world";

/// Errors of building, writing and reading views.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ViewError {
    /// Two nodes were given one name.
    #[error("the view already has a node named `{0}`")]
    DuplicateName(String),
    /// A node name is empty or the root's.
    #[error("`{0}` cannot name a node (empty, or the root's name `world`)")]
    BadName(String),
    /// Geometry whose numbers are not finite, or whose indices point past its vertices.
    #[error("node `{node}`: {what}")]
    BadGeometry {
        /// The node.
        node: String,
        /// What is wrong.
        what: String,
    },
    /// The file could not be written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The bytes are not a glTF 2.0 binary this crate reads.
    #[error("not a glTF 2.0 binary: {0}")]
    BadGlb(String),
}

/// Identifies a node of a [`View`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct NodeId(usize);

/// What a node shows.
#[derive(Clone, Debug)]
pub enum Geometry {
    /// Triangles of one colour, in the node's frame. Shared triangles (one `Arc`) are written
    /// once, whatever number of nodes show them.
    Mesh {
        /// The triangles (m, node frame).
        triangles: Arc<Triangles>,
        /// Their colour.
        colour: Rgba,
    },
    /// Points coloured one by one, in the node's frame.
    Points {
        /// Positions (m, node frame).
        positions: Vec<[f32; 3]>,
        /// One colour per position.
        colours: Vec<Rgba>,
    },
    /// Line segments of one colour, in the node's frame: positions `2k` and `2k + 1` are the ends
    /// of segment `k`.
    Lines {
        /// Segment ends (m, node frame).
        positions: Vec<[f32; 3]>,
        /// Their colour.
        colour: Rgba,
    },
}

impl Geometry {
    /// A mesh of `triangles` in `colour`.
    pub fn mesh(triangles: impl Into<Arc<Triangles>>, colour: Rgba) -> Geometry {
        Geometry::Mesh {
            triangles: triangles.into(),
            colour,
        }
    }

    /// The three axes of the node's frame as lines `length` long (m): x red, y green, z blue.
    pub fn axes(length: f64) -> Vec<Geometry> {
        let l = length as f32;
        [
            ([l, 0.0, 0.0], Rgba::rgb(230, 40, 40)),
            ([0.0, l, 0.0], Rgba::rgb(40, 200, 40)),
            ([0.0, 0.0, l], Rgba::rgb(40, 80, 230)),
        ]
        .into_iter()
        .map(|(end, colour)| Geometry::Lines {
            positions: vec![[0.0; 3], end],
            colour,
        })
        .collect()
    }

    /// A polyline through `points` (m, node frame) in `colour`, as segments.
    pub fn polyline(points: &[Vector3<f64>], colour: Rgba) -> Geometry {
        let mut positions = Vec::with_capacity(2 * points.len().saturating_sub(1));
        for w in points.windows(2) {
            positions.push(f32x3(&w[0]));
            positions.push(f32x3(&w[1]));
        }
        Geometry::Lines { positions, colour }
    }

    fn check(&self, node: &str) -> Result<(), ViewError> {
        let bad = |what: String| ViewError::BadGeometry {
            node: node.to_owned(),
            what,
        };
        let finite = |p: &[[f32; 3]]| p.iter().flatten().all(|v| v.is_finite());
        match self {
            Geometry::Mesh { triangles, .. } => {
                if !finite(&triangles.positions) {
                    return Err(bad("a mesh vertex is not finite".into()));
                }
                let n = triangles.positions.len();
                if !triangles.indices.len().is_multiple_of(3) {
                    return Err(bad("mesh indices are not whole triangles".into()));
                }
                if let Some(i) = triangles.indices.iter().find(|&&i| i as usize >= n) {
                    return Err(bad(format!("mesh index {i} is past its {n} vertices")));
                }
            }
            Geometry::Points { positions, colours } => {
                if !finite(positions) {
                    return Err(bad("a point is not finite".into()));
                }
                if positions.len() != colours.len() {
                    return Err(bad(format!(
                        "{} points but {} colours",
                        positions.len(),
                        colours.len()
                    )));
                }
            }
            Geometry::Lines { positions, .. } => {
                if !finite(positions) {
                    return Err(bad("a line end is not finite".into()));
                }
                if !positions.len().is_multiple_of(2) {
                    return Err(bad("line ends are not whole segments".into()));
                }
            }
        }
        Ok(())
    }

    fn is_empty(&self) -> bool {
        match self {
            Geometry::Mesh { triangles, .. } => triangles.indices.is_empty(),
            Geometry::Points { positions, .. } | Geometry::Lines { positions, .. } => {
                positions.is_empty()
            }
        }
    }
}

/// `v` as `f32`s (the precision of glTF's vertex data).
pub fn f32x3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// One node of a [`View`].
#[derive(Clone, Debug)]
pub struct Node {
    /// The node's full name (`robot/pick/base_link`).
    pub name: String,
    /// Its parent; `None` for a node right below the root `world`.
    pub parent: Option<NodeId>,
    /// Its pose in the parent's frame (z up; m).
    pub pose: Pose,
    /// What it shows.
    pub geometry: Vec<Geometry>,
}

/// A tree of named nodes below the root `world` (see the [crate doc](crate)).
#[derive(Clone, Debug, Default)]
pub struct View {
    nodes: Vec<Node>,
    by_name: HashMap<String, NodeId>,
}

impl View {
    /// An empty view.
    pub fn new() -> View {
        View::default()
    }

    /// Adds node `name` below `parent` (below the root for `None`) at `pose` in the parent's
    /// frame, showing `geometry` (empty items are dropped).
    ///
    /// # Errors
    ///
    /// [`ViewError::DuplicateName`], [`ViewError::BadName`], or [`ViewError::BadGeometry`] for
    /// geometry that is not finite or whose indices point past its vertices.
    pub fn add(
        &mut self,
        parent: Option<NodeId>,
        name: impl Into<String>,
        pose: Pose,
        geometry: Vec<Geometry>,
    ) -> Result<NodeId, ViewError> {
        let name = name.into();
        if name.is_empty() || name == ROOT {
            return Err(ViewError::BadName(name));
        }
        if self.by_name.contains_key(&name) {
            return Err(ViewError::DuplicateName(name));
        }
        for g in &geometry {
            g.check(&name)?;
        }
        if !pose
            .pos
            .iter()
            .chain(pose.rot.iter())
            .all(|v| v.is_finite())
        {
            return Err(ViewError::BadGeometry {
                node: name,
                what: "its pose is not finite".into(),
            });
        }
        let id = NodeId(self.nodes.len());
        self.by_name.insert(name.clone(), id);
        self.nodes.push(Node {
            name,
            parent,
            pose,
            geometry: geometry.into_iter().filter(|g| !g.is_empty()).collect(),
        });
        Ok(id)
    }

    /// Adds an empty node `name` at the parent's frame: a group to toggle.
    ///
    /// # Errors
    ///
    /// As [`View::add`].
    pub fn group(
        &mut self,
        parent: Option<NodeId>,
        name: impl Into<String>,
    ) -> Result<NodeId, ViewError> {
        self.add(parent, name, Pose::IDENTITY, Vec::new())
    }

    /// The node named `name`.
    pub fn find(&self, name: &str) -> Option<NodeId> {
        self.by_name.get(name).copied()
    }

    /// The nodes, in the order they were added.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Node `id`.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.0]
    }

    /// The world pose (z up) of node `id`: its poses composed up to the root.
    pub fn world_pose(&self, id: NodeId) -> Pose {
        let node = &self.nodes[id.0];
        match node.parent {
            Some(p) => self.world_pose(p).mul(&node.pose),
            None => node.pose,
        }
    }

    /// Every node's world pose (z up), in the order of [`View::nodes`]: one pass, since a
    /// node's parent was added before it.
    pub fn world_poses(&self) -> Vec<Pose> {
        let mut out: Vec<Pose> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let pose = match node.parent {
                Some(p) => out[p.0].mul(&node.pose),
                None => node.pose,
            };
            out.push(pose);
        }
        out
    }

    /// Writes the view as a glTF 2.0 binary (see the [crate doc](crate)).
    pub fn to_glb(&self) -> Vec<u8> {
        glb::write(self)
    }

    /// Writes [`View::to_glb`] to `path`, through a temporary file in its directory renamed into
    /// place, so that a failed write leaves no half-written file.
    ///
    /// # Errors
    ///
    /// [`ViewError::Io`] naming the file.
    pub fn write_glb(&self, path: impl AsRef<Path>) -> Result<(), ViewError> {
        let path = path.as_ref();
        let io = |source| ViewError::Io {
            path: path.display().to_string(),
            source,
        };
        let name = path.file_name().ok_or_else(|| {
            io(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a file name",
            ))
        })?;
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".{}.tmp", std::process::id()));
        let tmp = path.with_file_name(tmp_name);
        let bytes = self.to_glb();
        let written = std::fs::write(&tmp, &bytes).and_then(|()| std::fs::rename(&tmp, path));
        if written.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        written.map_err(io)
    }
}

#[cfg(test)]
mod unit {
    use super::*;

    #[test]
    fn names_are_unique_and_not_the_roots() {
        let mut v = View::new();
        v.group(None, "a").unwrap();
        assert!(matches!(
            v.group(None, "a"),
            Err(ViewError::DuplicateName(_))
        ));
        assert!(matches!(v.group(None, "world"), Err(ViewError::BadName(_))));
        assert!(matches!(v.group(None, ""), Err(ViewError::BadName(_))));
    }

    #[test]
    fn bad_geometry_is_refused_naming_the_node() {
        let mut v = View::new();
        let t = Triangles {
            positions: vec![[0.0; 3]; 3],
            indices: vec![0, 1, 3],
        };
        let e = v
            .add(
                None,
                "m",
                Pose::IDENTITY,
                vec![Geometry::mesh(t, Rgba::rgb(1, 2, 3))],
            )
            .unwrap_err();
        assert!(e.to_string().contains("`m`") && e.to_string().contains("index 3"));
        let p = Geometry::Points {
            positions: vec![[f32::NAN, 0.0, 0.0]],
            colours: vec![Rgba::rgb(0, 0, 0)],
        };
        assert!(v.add(None, "p", Pose::IDENTITY, vec![p]).is_err());
        assert!(v.find("m").is_none() && v.find("p").is_none());
    }

    #[test]
    fn a_write_that_fails_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("missing").join("v.glb");
        let e = View::new().write_glb(&path).unwrap_err();
        assert!(e.to_string().contains("v.glb"), "{e}");
        let path = dir.path().join("v.glb");
        View::new().write_glb(&path).unwrap();
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("v.glb")]);
    }
}
