//! The immutable kinematic model of a serial chain; its URDF loader is the
//! [`urdf`](crate::urdf) module.

use std::path::PathBuf;
use std::sync::Arc;

use std::ops::Deref;

use graspmap_geometry::{Collider, Geometry, MeshBvh};
use nalgebra::{Matrix3, Vector3};

use crate::mesh::TriMesh;
use crate::spatial::Pose;

/// The largest number of moving joints a [`Model`] may have.
///
/// Fixed-size storage lets [`Data`](crate::Data) live on the stack and keeps the solver's
/// hot loop free of allocation. 12 covers a 3-dof base carrying a 7-dof arm
/// with room to spare.
pub const MAX_DOF: usize = 12;

/// The kind of a moving joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis; `q` in radians, limited.
    Revolute,
    /// Rotation about the axis; `q` in radians, unlimited (URDF `continuous`).
    Continuous,
    /// Translation along the axis; `q` in metres.
    Prismatic,
}

impl JointKind {
    /// `true` for revolute and continuous joints.
    pub fn is_rotational(self) -> bool {
        !matches!(self, JointKind::Prismatic)
    }
}

/// One moving joint of the chain.
#[derive(Clone, Debug)]
pub struct Joint {
    /// The URDF joint name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// The joint frame at `q = 0` in the frame of the previous body
    /// (fixed joints in between are folded in).
    pub origin: Pose,
    /// Unit joint axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Lower limit (rad or m); `-inf` for continuous joints.
    pub lower: f64,
    /// Upper limit (rad or m); `+inf` for continuous joints.
    pub upper: f64,
    /// Index of the URDF child link of this joint in [`Model::links`].
    pub child_link: usize,
    // Precomputed for FK: origin.rot, origin.rot·[a]×, origin.rot·[a]×².
    pub(crate) r_a: Matrix3<f64>,
    pub(crate) r_b: Matrix3<f64>,
    pub(crate) r_c: Matrix3<f64>,
    pub(crate) origin_axis: Vector3<f64>,
    // The same motion for the common case of an axis along ±x, ±y or ±z of
    // the joint frame, which forward kinematics evaluates with fewer
    // products (`None` otherwise).
    pub(crate) fast: Option<FastJoint>,
}

impl Joint {
    /// `v` (rad or m) when it lies within the limits; for a revolute joint with finite limits
    /// outside them, its lowest copy a whole number of turns away that does; `None` when there
    /// is none.
    pub(crate) fn copy_within_limits(&self, v: f64) -> Option<f64> {
        if v >= self.lower && v <= self.upper {
            return Some(v);
        }
        if !(self.kind.is_rotational() && self.lower.is_finite() && self.upper.is_finite()) {
            return None;
        }
        let tau = std::f64::consts::TAU;
        let up = v + ((self.lower - v) / tau).ceil() * tau;
        (up <= self.upper).then_some(up)
    }
}

/// A joint whose axis is `axis_sign · e_axis` in its own frame; its origin
/// rotation is kept as a signed column permutation where it is one (URDF
/// `rpy` in multiples of π/2, as DH-derived descriptions have).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FastJoint {
    pub(crate) axis: u8,
    pub(crate) axis_sign: f64,
    pub(crate) origin: OriginRot,
}

/// The rotation of a joint origin: column `c` is `sign[c] · e_perm[c]`, or
/// a general matrix.
#[derive(Clone, Copy, Debug)]
pub(crate) enum OriginRot {
    Permutation { perm: [u8; 3], sign: [f64; 3] },
    General(Matrix3<f64>),
}

impl FastJoint {
    pub(crate) fn new(axis: &Vector3<f64>, rot: &Matrix3<f64>) -> Option<FastJoint> {
        const EPS: f64 = 1e-12;
        let k = (0..3).find(|&k| (axis[k].abs() - 1.0).abs() < EPS)?;
        if (0..3).any(|i| i != k && axis[i].abs() > EPS) {
            return None;
        }
        let mut perm = [0u8; 3];
        let mut sign = [0.0; 3];
        let mut permutation = true;
        for c in 0..3 {
            let col = rot.column(c);
            match (0..3).find(|&r| (col[r].abs() - 1.0).abs() < EPS) {
                Some(r) if (0..3).all(|i| i == r || col[i].abs() < EPS) => {
                    perm[c] = r as u8;
                    sign[c] = col[r].signum();
                }
                _ => permutation = false,
            }
        }
        Some(FastJoint {
            axis: k as u8,
            axis_sign: axis[k].signum(),
            origin: if permutation {
                OriginRot::Permutation { perm, sign }
            } else {
                OriginRot::General(*rot)
            },
        })
    }
}

/// A URDF link that moves rigidly with one body of the chain.
#[derive(Clone, Debug)]
pub struct Link {
    /// The URDF link name.
    pub name: String,
    /// The body it is attached to: 0 is the chain's base link, `i ≥ 1` is
    /// the child of moving joint `i - 1`.
    pub body: usize,
    /// The link frame in the body frame.
    pub offset: Pose,
}

/// A collision shape attached to a body of the chain: a [`Collider`] in the
/// body's frame, with the link and body it belongs to.
///
/// It dereferences to its [`Collider`], so `shape.local`, `shape.geometry`,
/// [`Collider::lowest_z`] and the pair tests ([`shapes_within`](graspmap_geometry::shapes_within),
/// [`shape_distance`](graspmap_geometry::shape_distance)) take it as they are.
#[derive(Clone, Debug)]
pub struct Shape {
    /// Index of the link it belongs to in [`Model::links`].
    pub link: usize,
    /// The body the link moves with.
    pub body: usize,
    collider: Collider,
    // The body pose when the shape's place does not depend on `q` (the base
    // body's shapes, and those of the first body that lie on its rotation
    // axis); set by the model.
    pub(crate) fixed: Option<Pose>,
}

impl Deref for Shape {
    type Target = Collider;

    #[inline]
    fn deref(&self) -> &Collider {
        &self.collider
    }
}

impl Shape {
    /// A shape on no body of a model (link 0, body 0), for
    /// [`shape_distance`](graspmap_geometry::shape_distance) and tests. `local` is the shape's frame in its
    /// body frame (for a hull: the hull's vertices are mapped by it).
    pub fn new_detached(geometry: Geometry, local: Pose) -> Shape {
        Shape::attached(0, 0, Collider::new(geometry, local))
    }

    pub(crate) fn new(link: usize, body: usize, local: Pose, geometry: Geometry) -> Self {
        Shape::attached(link, body, Collider::placed(local, geometry))
    }

    fn attached(link: usize, body: usize, collider: Collider) -> Self {
        Shape {
            link,
            body,
            collider,
            fixed: (body == 0).then_some(Pose::IDENTITY),
        }
    }

    /// The placed shape.
    pub fn collider(&self) -> &Collider {
        &self.collider
    }
}

/// Something the loader accepted but a user should hear about.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// A moving joint off the chain (a gripper finger, a camera mount): the
    /// links below it are attached rigidly to the chain body it hangs from,
    /// with the joint held at `value` (rad or m; see
    /// [`ChainSpec::fixed_joints`](crate::ChainSpec::fixed_joints)).
    FixedBranch {
        /// The joint leading off the chain.
        joint: String,
        /// The value it is held at.
        value: f64,
    },
    /// A floating or planar joint off the chain: the links below it are
    /// ignored (they are not part of the arm's mechanism).
    IgnoredBranch {
        /// The joint leading off the chain.
        joint: String,
    },
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::FixedBranch { joint, value } => write!(
                f,
                "joint `{joint}` leads off the chain: the links below it are attached rigidly, the joint held at {value}"
            ),
            Warning::IgnoredBranch { joint } => write!(
                f,
                "joint `{joint}` (floating or planar) leads off the chain: the links below it are ignored"
            ),
        }
    }
}

/// A collision mesh of the model: where it came from and what it became.
#[derive(Clone, Debug)]
pub struct CollisionMesh {
    /// The link.
    pub link: String,
    /// Index of the `<collision>` element in the link.
    pub index: usize,
    /// The path as written in the URDF.
    pub uri: String,
    /// The file it resolved to (hash it to detect a changed mesh).
    pub path: PathBuf,
    /// The URDF `scale`.
    pub scale: [f64; 3],
    /// The body the link moves with.
    pub body: usize,
    /// The mesh in the body frame (m), scaled and placed.
    pub mesh: Arc<TriMesh>,
    /// Indices into [`Model::shapes`] of its convex pieces (one hull unless
    /// decomposed).
    pub shapes: Vec<usize>,
    /// Vertices of each piece's hull, in the order of `shapes`.
    pub hull_vertices: Vec<usize>,
    pub(crate) bvh: Arc<MeshBvh>,
}

impl CollisionMesh {
    /// The mesh and its bounding-box tree, for the exact tests of
    /// [`graspmap_geometry::bvh`].
    pub fn tree(&self) -> (&TriMesh, &MeshBvh) {
        (&self.mesh, &self.bvh)
    }
}

/// The immutable model of a serial chain: joints, limits, fixed transforms
/// and collision shapes. `Send + Sync`: share one `&Model` between threads
/// and give each its own [`Data`](crate::Data) from [`Model::new_data`].
#[derive(Clone, Debug)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) links: Vec<Link>,
    pub(crate) tip_link: usize,
    /// Tip link frame in the last body frame.
    pub(crate) tip_offset: Pose,
    /// TCP in the last body frame (tip offset · tcp).
    pub(crate) tcp_offset: Pose,
    pub(crate) tcp: Pose,
    pub(crate) shapes: Vec<Shape>,
    /// Primitive pairs first, then pairs with a hull.
    pub(crate) self_pairs: Vec<(u16, u16)>,
    pub(crate) self_prims: usize,
    /// Primitives first, then hulls.
    pub(crate) floor_shapes: Vec<u16>,
    pub(crate) floor_prims: usize,
    pub(crate) meshes: Vec<CollisionMesh>,
    pub(crate) floor_z: Option<f64>,
    pub(crate) margin: f64,
    pub(crate) warnings: Vec<Warning>,
    pub(crate) reach: f64,
}

impl Model {
    /// The URDF robot name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of moving joints (the length of `q`).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints in chain order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Every link that moves with the chain (the base link first).
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of the tip link in [`Model::links`].
    pub fn tip_link(&self) -> usize {
        self.tip_link
    }

    /// The TCP in the tip link frame.
    pub fn tcp(&self) -> &Pose {
        &self.tcp
    }

    /// The collision shapes.
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// The shape pairs checked for self-collision (indices into
    /// [`Model::shapes`]): pairs of primitives first, then pairs with a hull.
    pub fn self_collision_pairs(&self) -> &[(u16, u16)] {
        &self.self_pairs
    }

    /// The shapes checked against the floor (indices into [`Model::shapes`]).
    pub fn floor_checked_shapes(&self) -> &[u16] {
        &self.floor_shapes
    }

    /// Every collision mesh loaded, in link order.
    pub fn collision_meshes(&self) -> &[CollisionMesh] {
        &self.meshes
    }

    /// The floor height in the base frame (m), if the floor is checked.
    pub fn floor_z(&self) -> Option<f64> {
        self.floor_z
    }

    /// Collision clearance (m).
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// What the loader accepted with a remark.
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }

    /// Whether `q` lies within the joint limits (inclusive), with slack `tol`.
    pub fn within_limits(&self, q: &[f64], tol: f64) -> bool {
        q.len() == self.dof()
            && self
                .joints
                .iter()
                .zip(q)
                .all(|(j, &v)| v.is_finite() && v >= j.lower - tol && v <= j.upper + tol)
    }

    /// This model with more link pairs never checked against each other
    /// (`floor` names the floor plane), as [`ChainSpec::allowed_pairs`](crate::ChainSpec::allowed_pairs) does
    /// at load time. Names that are not links of the chain are ignored.
    pub fn with_allowed_pairs(&self, pairs: &[(String, String)]) -> Model {
        let mut m = self.clone();
        let link_of = |shape: u16| m.links[m.shapes[shape as usize].link].name.as_str();
        let allowed = |a: &str, b: &str| {
            pairs
                .iter()
                .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
        };
        let self_pairs = m
            .self_pairs
            .iter()
            .copied()
            .filter(|&(i, k)| !allowed(link_of(i), link_of(k)))
            .collect();
        let floor_shapes = m
            .floor_shapes
            .iter()
            .copied()
            .filter(|&i| !allowed(link_of(i), "floor"))
            .collect();
        m.set_pairs(self_pairs, floor_shapes);
        m
    }

    /// Stores the pairs and floor shapes, primitives first.
    pub(crate) fn set_pairs(&mut self, mut pairs: Vec<(u16, u16)>, mut floor: Vec<u16>) {
        let is_hull = |i: u16| self.shapes[i as usize].hull().is_some();
        pairs.sort_by_key(|&(i, k)| is_hull(i) || is_hull(k));
        floor.sort_by_key(|&i| is_hull(i));
        self.self_prims = pairs
            .iter()
            .filter(|&&(i, k)| !is_hull(i) && !is_hull(k))
            .count();
        self.floor_prims = floor.iter().filter(|&&i| !is_hull(i)).count();
        self.self_pairs = pairs;
        self.floor_shapes = floor;
    }

    /// An upper bound on the distance from the base frame origin to the TCP
    /// (m) over all configurations: the sum of the fixed link lengths plus
    /// the prismatic travel. Cheap reach rejection for samplers.
    pub fn reach_bound(&self) -> f64 {
        self.reach
    }
}
