//! The immutable kinematic model of a serial chain and its URDF loader.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};

use crate::collision::{Geometry, Shape};
use crate::data::Data;
use crate::decompose::{DecomposeOptions, decompose};
use crate::hull::ConvexHull;
use crate::mesh::{MeshError, TriMesh};
use crate::resolve::{PackageResolver, ResolveError};
use crate::spatial::{Pose, axis_angle_matrix, skew};
use crate::srdf::Srdf;
use graspmap_geometry::MeshBvh;

/// The largest number of moving joints a [`Model`] may have.
///
/// Fixed-size storage lets [`Data`] live on the stack and keeps the solver's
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
    fn new(axis: &Vector3<f64>, rot: &Matrix3<f64>) -> Option<FastJoint> {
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

/// Something the loader accepted but a user should hear about.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// A moving joint off the chain (a gripper finger, a camera mount): the
    /// links below it are attached rigidly to the chain body it hangs from,
    /// with the joint held at `value` (rad or m; see
    /// [`ChainSpec::fixed_joints`]).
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

/// A URDF that cannot be turned into a chain model. Every variant names the
/// element at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read.
    #[error("cannot read URDF `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The XML is not a URDF urdf-rs can parse.
    #[error("cannot parse URDF: {0}")]
    Parse(String),
    /// A link named by a joint or by the caller does not exist.
    #[error("link `{link}` is not in the URDF{}", context_suffix(.context))]
    MissingLink {
        /// The missing link.
        link: String,
        /// Who named it (for example "parent of joint `j2`" or "tip link").
        context: String,
    },
    /// Two links share a name.
    #[error("link `{0}` is defined twice")]
    DuplicateLink(String),
    /// Two joints share a name.
    #[error("joint `{0}` is defined twice")]
    DuplicateJoint(String),
    /// A link is the child of two joints, or the joints form a loop.
    #[error(
        "link `{link}` has more than one parent joint (`{first}` and `{second}`): URDF must be a tree"
    )]
    Cycle {
        /// The link with two parents.
        link: String,
        /// The first parent joint.
        first: String,
        /// The second parent joint.
        second: String,
    },
    /// The tip link is not below the base link.
    #[error("no chain from base link `{base}` down to tip link `{tip}`")]
    NotConnected {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// A number is NaN or infinite.
    #[error("{element}: `{field}` is {value}, expected a finite number")]
    NonFinite {
        /// The element, e.g. "joint `j2`" or "link `l3` collision 0".
        element: String,
        /// The attribute.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Mimic joints couple two joints; the chain model cannot express that.
    #[error("joint `{0}` is a mimic joint, which is not supported")]
    Mimic(String),
    /// Floating or planar joints on the chain.
    #[error(
        "joint `{joint}` has type `{kind}`, which is not supported on the chain (revolute, continuous, prismatic and fixed are)"
    )]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A joint axis of zero length.
    #[error("joint `{0}` has a zero axis")]
    ZeroAxis(String),
    /// Limits with `lower >= upper` on a revolute or prismatic joint.
    #[error(
        "joint `{joint}` has limits [{lower}, {upper}]: a revolute or prismatic joint needs lower < upper (is its <limit> missing?)"
    )]
    EmptyRange {
        /// The joint.
        joint: String,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// A collision primitive with a non-positive dimension.
    #[error("link `{link}` collision {index}: {what}")]
    BadShape {
        /// The link.
        link: String,
        /// Index of the `<collision>` element in the link.
        index: usize,
        /// What is wrong.
        what: String,
    },
    /// The chain has no moving joint, or more than [`MAX_DOF`].
    #[error("the chain from `{base}` to `{tip}` has {dof} moving joints; 1 to {max} are supported", max = MAX_DOF)]
    JointCount {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
        /// The number found.
        dof: usize,
    },
    /// An allowed-collision pair names a link that is not on the chain.
    #[error(
        "allowed collision pair names link `{0}`, which is not on the chain (use `floor` for the floor)"
    )]
    UnknownAllowedLink(String),
    /// A collision mesh file that cannot be found.
    #[error("link `{link}` collision {index}: mesh {source}")]
    MeshNotFound {
        /// The link.
        link: String,
        /// Index of the `<collision>` element in the link.
        index: usize,
        /// The path as written, where it was looked for.
        source: Box<ResolveError>,
    },
    /// A collision mesh file that cannot be read or parsed.
    #[error("link `{link}` collision {index} (`{uri}`): {source}")]
    MeshFile {
        /// The link.
        link: String,
        /// Index of the `<collision>` element in the link.
        index: usize,
        /// The path as written in the URDF.
        uri: String,
        /// What is wrong with the file (it names the resolved path).
        source: Box<MeshError>,
    },
    /// An SRDF `<disable_collisions>` names a link the URDF does not have.
    #[error("SRDF `{path}` line {line}: link `{link}` is not in the URDF")]
    UnknownSrdfLink {
        /// The SRDF file.
        path: PathBuf,
        /// The line of the element.
        line: usize,
        /// The unknown link.
        link: String,
    },
    /// A fixed joint value names no joint off the chain, or is out of limits.
    #[error("fixed joint `{joint}`: {what}")]
    FixedJoint {
        /// The joint.
        joint: String,
        /// What is wrong.
        what: String,
    },
    /// The decomposition names a link the URDF does not have.
    #[error("convex decomposition names link `{0}`, which is not in the URDF")]
    UnknownDecomposeLink(String),
}

fn context_suffix(c: &str) -> String {
    if c.is_empty() {
        String::new()
    } else {
        format!(" ({c})")
    }
}

/// Which collision meshes are split into convex pieces rather than
/// bounded by one hull (see the `decompose` module).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Decompose {
    /// One hull per mesh (the default).
    #[default]
    None,
    /// Every mesh.
    All,
    /// The meshes of these links.
    Links(Vec<String>),
}

impl Decompose {
    fn applies_to(&self, link: &str) -> bool {
        match self {
            Decompose::None => false,
            Decompose::All => true,
            Decompose::Links(l) => l.iter().any(|n| n == link),
        }
    }
}

/// How `<collision>` meshes are found and turned into convex shapes.
#[derive(Clone, Debug, Default)]
pub struct MeshOptions {
    /// Where `package://` paths are looked up. Default: nowhere (use
    /// [`PackageResolver::from_env`] for the ROS environment).
    pub resolver: PackageResolver,
    /// The directory relative mesh paths are resolved against. Set by
    /// [`Model::from_urdf_file`] to the URDF's directory when `None`;
    /// [`Model::from_urdf_str`] fails on a relative path without it.
    pub base_dir: Option<PathBuf>,
    /// Which meshes are decomposed. Default: none.
    pub decompose: Decompose,
    /// Settings of the decomposition.
    pub decomposition: DecomposeOptions,
}

/// What to build from a URDF: the chain's ends, the tool offset, the floor
/// and the collision pairs to skip.
#[derive(Clone, Debug)]
pub struct ChainSpec {
    /// The chain's base link; its frame is the model's base frame.
    pub base_link: String,
    /// The chain's tip link (for an arm, the flange).
    pub tip_link: String,
    /// The tool centre point in the tip link frame.
    pub tcp: Pose,
    /// Height of the floor plane in the base frame (m); `None` disables the
    /// floor check. The floor is the plane `z = floor_z` with free space above.
    pub floor_z: Option<f64>,
    /// Link pairs never checked against each other; the name `floor` stands
    /// for the floor plane.
    pub allowed_pairs: Vec<(String, String)>,
    /// Clearance below which two shapes, or a shape and the floor, count as
    /// colliding (m). Zero means touching is allowed.
    pub margin: f64,
    /// A MoveIt SRDF whose `<disable_collisions>` pairs are never checked.
    /// Its links must be links of the URDF; those outside the model are
    /// ignored.
    pub srdf: Option<Srdf>,
    /// Values (rad or m) of moving joints off the chain, by joint name; the
    /// links below them are attached rigidly at these values. A joint not
    /// listed is held at 0 clamped into its limits (a mimic joint whose
    /// joint is held follows it).
    pub fixed_joints: BTreeMap<String, f64>,
    /// Collision meshes: paths and convex decomposition.
    pub meshes: MeshOptions,
}

impl ChainSpec {
    /// A spec with identity TCP, no floor, no allowed pairs, zero margin, no
    /// SRDF, no fixed joint values and default mesh options.
    pub fn new(base_link: impl Into<String>, tip_link: impl Into<String>) -> Self {
        Self {
            base_link: base_link.into(),
            tip_link: tip_link.into(),
            tcp: Pose::IDENTITY,
            floor_z: None,
            allowed_pairs: Vec::new(),
            margin: 0.0,
            srdf: None,
            fixed_joints: BTreeMap::new(),
            meshes: MeshOptions::default(),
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
/// and give each its own [`Data`] from [`Model::new_data`].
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
    /// Loads the chain `spec.base_link → spec.tip_link` from a URDF file;
    /// relative mesh paths are resolved against the file's directory unless
    /// [`MeshOptions::base_dir`] says otherwise.
    pub fn from_urdf_file(path: impl AsRef<Path>, spec: &ChainSpec) -> Result<Model, UrdfError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| UrdfError::Io {
            path: path.to_owned(),
            source,
        })?;
        let robot =
            urdf_rs::read_from_string(&text).map_err(|e| UrdfError::Parse(e.to_string()))?;
        let dir = path.parent().map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        });
        let base = spec.meshes.base_dir.as_deref().or(dir);
        build(&robot, spec, base)
    }

    /// Loads the chain `spec.base_link → spec.tip_link` from URDF text.
    ///
    /// Fixed joints are folded into constant transforms; links attached to
    /// the chain through fixed joints (in either direction), or through
    /// moving joints off the chain held at fixed values
    /// ([`ChainSpec::fixed_joints`]), move with the body they hang from and
    /// contribute their collision shapes. Collision meshes are loaded and
    /// bounded by their convex hulls (or decomposed, [`MeshOptions`]);
    /// relative mesh paths need [`MeshOptions::base_dir`]. Visuals and
    /// inertials are ignored.
    ///
    /// ```
    /// use graspmap_kinematics::{ChainSpec, Model};
    /// let urdf = r#"<robot name="r">
    ///   <link name="a"/><link name="b"/>
    ///   <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    ///     <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    /// </robot>"#;
    /// let model = Model::from_urdf_str(urdf, &ChainSpec::new("a", "b")).unwrap();
    /// assert_eq!(model.dof(), 1);
    /// ```
    pub fn from_urdf_str(urdf: &str, spec: &ChainSpec) -> Result<Model, UrdfError> {
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| UrdfError::Parse(e.to_string()))?;
        build(&robot, spec, spec.meshes.base_dir.as_deref())
    }

    /// A fresh per-thread workspace for this model.
    pub fn new_data(&self) -> Data {
        Data::new(self)
    }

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
    /// (`floor` names the floor plane), as [`ChainSpec::allowed_pairs`] does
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

struct Graph<'a> {
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    /// child link -> joint
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
    /// link -> joints where it is the parent
    children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
}

/// The joint's `<axis xyz>` as a unit vector in the joint frame; a non-finite or zero axis is an
/// error naming the joint.
fn unit_axis(j: &urdf_rs::Joint) -> Result<Vector3<f64>, UrdfError> {
    let element = format!("joint `{}`", j.name);
    let ax = j.axis.xyz.0;
    for v in ax {
        check_finite(&element, "axis xyz", v)?;
    }
    let axis = Vector3::new(ax[0], ax[1], ax[2]);
    let norm = axis.norm();
    if norm < 1e-12 {
        return Err(UrdfError::ZeroAxis(j.name.clone()));
    }
    Ok(axis / norm)
}

fn check_finite(element: &str, field: &'static str, v: f64) -> Result<(), UrdfError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(UrdfError::NonFinite {
            element: element.to_owned(),
            field,
            value: v,
        })
    }
}

fn check_pose(element: &str, p: &urdf_rs::Pose) -> Result<Pose, UrdfError> {
    for v in p.xyz.0 {
        check_finite(element, "origin xyz", v)?;
    }
    for v in p.rpy.0 {
        check_finite(element, "origin rpy", v)?;
    }
    Ok(Pose::from_xyz_rpy(p.xyz.0, p.rpy.0))
}

fn graph(robot: &urdf_rs::Robot) -> Result<Graph<'_>, UrdfError> {
    let mut links = HashMap::new();
    for l in &robot.links {
        if links.insert(l.name.as_str(), l).is_some() {
            return Err(UrdfError::DuplicateLink(l.name.clone()));
        }
    }
    let mut names = HashSet::new();
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for j in &robot.joints {
        if !names.insert(j.name.as_str()) {
            return Err(UrdfError::DuplicateJoint(j.name.clone()));
        }
        for (link, role) in [(&j.parent.link, "parent"), (&j.child.link, "child")] {
            if !links.contains_key(link.as_str()) {
                return Err(UrdfError::MissingLink {
                    link: link.clone(),
                    context: format!("{role} of joint `{}`", j.name),
                });
            }
        }
        if let Some(first) = parent_joint.insert(j.child.link.as_str(), j) {
            return Err(UrdfError::Cycle {
                link: j.child.link.clone(),
                first: first.name.clone(),
                second: j.name.clone(),
            });
        }
        children.entry(j.parent.link.as_str()).or_default().push(j);
    }
    // With one parent per link, a loop is a set of links none of which
    // reaches a root. Walk up from each link with a step bound.
    for l in &robot.links {
        let mut cur = l.name.as_str();
        for _ in 0..=robot.links.len() {
            match parent_joint.get(cur) {
                Some(j) => cur = j.parent.link.as_str(),
                None => break,
            }
        }
        if parent_joint.contains_key(cur) {
            let j = parent_joint[cur];
            return Err(UrdfError::Cycle {
                link: cur.to_owned(),
                first: j.name.clone(),
                second: j.name.clone(),
            });
        }
    }
    Ok(Graph {
        links,
        parent_joint,
        children,
    })
}

fn build(
    robot: &urdf_rs::Robot,
    spec: &ChainSpec,
    base_dir: Option<&Path>,
) -> Result<Model, UrdfError> {
    let g = graph(robot)?;
    for (name, role) in [(&spec.base_link, "base link"), (&spec.tip_link, "tip link")] {
        if !g.links.contains_key(name.as_str()) {
            return Err(UrdfError::MissingLink {
                link: name.clone(),
                context: role.to_owned(),
            });
        }
    }
    // Walk up from the tip to the base.
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut cur = spec.tip_link.as_str();
    while cur != spec.base_link {
        match g.parent_joint.get(cur) {
            Some(j) => {
                path.push(j);
                cur = j.parent.link.as_str();
            }
            None => {
                return Err(UrdfError::NotConnected {
                    base: spec.base_link.clone(),
                    tip: spec.tip_link.clone(),
                });
            }
        }
    }
    path.reverse();

    let mut warnings = Vec::new();
    let mut joints: Vec<Joint> = Vec::new();
    let mut links: Vec<Link> = vec![Link {
        name: spec.base_link.clone(),
        body: 0,
        offset: Pose::IDENTITY,
    }];
    // Transform from the current body frame to the current link frame.
    let mut acc = Pose::IDENTITY;
    let mut reach = 0.0;
    let mut on_chain: HashSet<&str> = HashSet::new();
    on_chain.insert(spec.base_link.as_str());
    for j in &path {
        let element = format!("joint `{}`", j.name);
        if j.mimic.is_some() {
            return Err(UrdfError::Mimic(j.name.clone()));
        }
        let origin = check_pose(&element, &j.origin)?;
        on_chain.insert(j.child.link.as_str());
        let kind = match j.joint_type {
            urdf_rs::JointType::Fixed => {
                acc = acc.mul(&origin);
                links.push(Link {
                    name: j.child.link.clone(),
                    body: joints.len(),
                    offset: acc,
                });
                continue;
            }
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(UrdfError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        };
        let axis = unit_axis(j)?;
        let (lower, upper) = if kind == JointKind::Continuous {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            check_finite(&element, "limit lower", j.limit.lower)?;
            check_finite(&element, "limit upper", j.limit.upper)?;
            if j.limit.lower >= j.limit.upper {
                return Err(UrdfError::EmptyRange {
                    joint: j.name.clone(),
                    lower: j.limit.lower,
                    upper: j.limit.upper,
                });
            }
            (j.limit.lower, j.limit.upper)
        };
        let origin = acc.mul(&origin);
        reach += origin.pos.norm();
        if kind == JointKind::Prismatic {
            reach += lower.abs().max(upper.abs());
        }
        let k = skew(&axis);
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            origin,
            axis,
            lower,
            upper,
            child_link: links.len(),
            r_a: origin.rot,
            r_b: origin.rot * k,
            r_c: origin.rot * k * k,
            origin_axis: origin.rot * axis,
            fast: FastJoint::new(&axis, &origin.rot),
        });
        links.push(Link {
            name: j.child.link.clone(),
            body: joints.len(),
            offset: Pose::IDENTITY,
        });
        acc = Pose::IDENTITY;
    }
    let dof = joints.len();
    if dof == 0 || dof > MAX_DOF {
        return Err(UrdfError::JointCount {
            base: spec.base_link.clone(),
            tip: spec.tip_link.clone(),
            dof,
        });
    }
    let tip_link = links.len() - 1;
    let tip_offset = acc;

    // Links attached to chain links through fixed joints (in either
    // direction) or through moving joints off the chain, held fixed.
    let branch_values = branch_values(robot, &on_chain, &spec.fixed_joints)?;
    let mut stack: Vec<usize> = (0..links.len()).collect();
    while let Some(li) = stack.pop() {
        let name = links[li].name.clone();
        let (body, offset) = (links[li].body, links[li].offset);
        if let Some(kids) = g.children.get(name.as_str()) {
            for j in kids {
                if on_chain.contains(j.child.link.as_str()) {
                    continue;
                }
                let motion = match j.joint_type {
                    urdf_rs::JointType::Fixed => Pose::IDENTITY,
                    urdf_rs::JointType::Floating | urdf_rs::JointType::Planar => {
                        warnings.push(Warning::IgnoredBranch {
                            joint: j.name.clone(),
                        });
                        continue;
                    }
                    _ => {
                        let value = branch_values[j.name.as_str()];
                        warnings.push(Warning::FixedBranch {
                            joint: j.name.clone(),
                            value,
                        });
                        branch_motion(j, value)?
                    }
                };
                let o = check_pose(&format!("joint `{}`", j.name), &j.origin)?;
                on_chain.insert(j.child.link.as_str());
                links.push(Link {
                    name: j.child.link.clone(),
                    body,
                    offset: offset.mul(&o).mul(&motion),
                });
                stack.push(links.len() - 1);
            }
        }
        // Upwards through a fixed parent joint (only the base body can have
        // one that is not on the chain).
        if let Some(j) = g.parent_joint.get(name.as_str()) {
            let parent = j.parent.link.as_str();
            if j.joint_type == urdf_rs::JointType::Fixed && !on_chain.contains(parent) {
                let o = check_pose(&format!("joint `{}`", j.name), &j.origin)?;
                on_chain.insert(parent);
                links.push(Link {
                    name: parent.to_owned(),
                    body,
                    offset: offset.mul(&o.inverse()),
                });
                stack.push(links.len() - 1);
            }
        }
    }

    // Collision shapes.
    if let Decompose::Links(names) = &spec.meshes.decompose {
        for n in names {
            if !g.links.contains_key(n.as_str()) {
                return Err(UrdfError::UnknownDecomposeLink(n.clone()));
            }
        }
    }
    let mut shapes = Vec::new();
    let mut meshes: Vec<CollisionMesh> = Vec::new();
    // Each file (and scale) is read once, whatever number of elements name it.
    let mut files: HashMap<(PathBuf, [u64; 3]), Arc<TriMesh>> = HashMap::new();
    for (li, link) in links.iter().enumerate() {
        let ul = g.links[link.name.as_str()];
        for (ci, c) in ul.collision.iter().enumerate() {
            let element = format!("link `{}` collision {ci}", link.name);
            let local = link.offset.mul(&check_pose(&element, &c.origin)?);
            let bad = |what: String| UrdfError::BadShape {
                link: link.name.clone(),
                index: ci,
                what,
            };
            let positive = |field: &'static str, v: f64| -> Result<f64, UrdfError> {
                check_finite(&element, field, v)?;
                if v > 0.0 {
                    Ok(v)
                } else {
                    Err(bad(format!("{field} is {v}, expected > 0")))
                }
            };
            let geometry = match &c.geometry {
                urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere {
                    radius: positive("radius", *radius)?,
                },
                urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
                    radius: positive("radius", *radius)?,
                    length: positive("length", *length)?,
                },
                urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
                    radius: positive("radius", *radius)?,
                    length: positive("length", *length)?,
                },
                urdf_rs::Geometry::Box { size } => Geometry::Box {
                    half: Vector3::new(
                        0.5 * positive("size x", size.0[0])?,
                        0.5 * positive("size y", size.0[1])?,
                        0.5 * positive("size z", size.0[2])?,
                    ),
                },
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
                    for v in scale {
                        check_finite(&element, "mesh scale", v)?;
                        if v == 0.0 {
                            return Err(bad("mesh scale has a zero component".into()));
                        }
                    }
                    let path =
                        spec.meshes
                            .resolver
                            .resolve(filename, base_dir)
                            .map_err(|source| UrdfError::MeshNotFound {
                                link: link.name.clone(),
                                index: ci,
                                source: Box::new(source),
                            })?;
                    let key = (path.clone(), scale.map(f64::to_bits));
                    let raw = match files.get(&key) {
                        Some(m) => m.clone(),
                        None => {
                            let m = TriMesh::from_file(&path).map_err(|source| {
                                UrdfError::MeshFile {
                                    link: link.name.clone(),
                                    index: ci,
                                    uri: filename.clone(),
                                    source: Box::new(source),
                                }
                            })?;
                            let m = Arc::new(m.scaled(scale));
                            files.insert(key, m.clone());
                            m
                        }
                    };
                    let placed = Arc::new((*raw).clone().transformed(&local));
                    let hulls = if spec.meshes.decompose.applies_to(&link.name) {
                        decompose(&placed, &spec.meshes.decomposition)
                    } else {
                        vec![ConvexHull::new(&placed.vertices)]
                    };
                    let first = shapes.len();
                    let hull_vertices = hulls.iter().map(|h| h.vertices().len()).collect();
                    for h in hulls {
                        shapes.push(Shape::new(
                            li,
                            link.body,
                            Pose::IDENTITY,
                            Geometry::ConvexHull(Arc::new(h)),
                        ));
                    }
                    meshes.push(CollisionMesh {
                        link: link.name.clone(),
                        index: ci,
                        uri: filename.clone(),
                        path,
                        scale,
                        body: link.body,
                        bvh: Arc::new(MeshBvh::new(&placed)),
                        mesh: placed,
                        shapes: (first..shapes.len()).collect(),
                        hull_vertices,
                    });
                    continue;
                }
            };
            shapes.push(Shape::new(li, link.body, local, geometry));
        }
    }
    if shapes.len() > u16::MAX as usize {
        return Err(UrdfError::BadShape {
            link: links[shapes[u16::MAX as usize].link].name.clone(),
            index: 0,
            what: format!(
                "the model has {} collision shapes, at most {} are supported",
                shapes.len(),
                u16::MAX
            ),
        });
    }

    // Pairs to check.
    let mut allowed_self: HashSet<(usize, usize)> = HashSet::new();
    let mut floor_allowed: HashSet<usize> = HashSet::new();
    for (a, b) in &spec.allowed_pairs {
        let find = |n: &str| -> Result<Option<usize>, UrdfError> {
            if n == "floor" {
                return Ok(None);
            }
            links
                .iter()
                .position(|l| l.name == n)
                .map(Some)
                .ok_or_else(|| UrdfError::UnknownAllowedLink(n.to_owned()))
        };
        match (find(a)?, find(b)?) {
            (Some(x), Some(y)) => {
                allowed_self.insert((x.min(y), x.max(y)));
            }
            (Some(x), None) | (None, Some(x)) => {
                floor_allowed.insert(x);
            }
            (None, None) => {}
        }
    }
    if let Some(srdf) = &spec.srdf {
        for p in &srdf.pairs {
            for name in [&p.link1, &p.link2] {
                if !g.links.contains_key(name.as_str()) {
                    return Err(UrdfError::UnknownSrdfLink {
                        path: srdf.path.clone(),
                        line: p.line,
                        link: name.clone(),
                    });
                }
            }
            // Links of the URDF outside the model have no shapes to skip.
            let find = |n: &str| links.iter().position(|l| l.name == n);
            if let (Some(x), Some(y)) = (find(&p.link1), find(&p.link2)) {
                allowed_self.insert((x.min(y), x.max(y)));
            }
        }
    }
    let mut self_pairs = Vec::new();
    for i in 0..shapes.len() {
        for k in i + 1..shapes.len() {
            let (si, sk) = (&shapes[i], &shapes[k]);
            if si.body.abs_diff(sk.body) < 2 {
                continue;
            }
            let key = (si.link.min(sk.link), si.link.max(sk.link));
            if allowed_self.contains(&key) {
                continue;
            }
            self_pairs.push((i as u16, k as u16));
        }
    }
    // Shapes of the first body on the first joint's rotation axis keep their
    // place for every q: their body pose at q = 0 stands for all.
    if let Some(j0) = joints.first()
        && j0.kind.is_rotational()
    {
        let on_axis = |p: &Vector3<f64>| p.cross(&j0.axis).norm() <= 1e-12;
        for s in shapes.iter_mut().filter(|s| s.body == 1) {
            let (seg_a, seg_b, _) = s.capsule();
            if s.box_half().is_none() && s.hull().is_none() && on_axis(&seg_a) && on_axis(&seg_b) {
                s.fixed = Some(j0.origin);
            }
        }
    }
    // A shape of the first body turning about a vertical axis keeps its
    // height at every q: one that clears the floor at q = 0 always does.
    let never_low = |s: &Shape| -> bool {
        let (Some(j0), Some(fz)) = (joints.first(), spec.floor_z) else {
            return false;
        };
        s.body == 1
            && j0.kind.is_rotational()
            && (j0.origin.rot * j0.axis).xy().norm() <= 1e-12
            && s.lowest_z(&j0.origin) >= fz + spec.margin
    };
    let floor_shapes: Vec<u16> = shapes
        .iter()
        .enumerate()
        .filter(|(_, s)| s.body != 0 && !floor_allowed.contains(&s.link) && !never_low(s))
        .map(|(i, _)| i as u16)
        .collect();
    let tcp_offset = tip_offset.mul(&spec.tcp);
    reach += tip_offset.pos.norm() + spec.tcp.pos.norm();

    let mut model = Model {
        name: robot.name.clone(),
        joints,
        links,
        tip_link,
        tip_offset,
        tcp_offset,
        tcp: spec.tcp,
        shapes,
        self_pairs: Vec::new(),
        self_prims: 0,
        floor_shapes: Vec::new(),
        floor_prims: 0,
        meshes,
        floor_z: spec.floor_z,
        margin: spec.margin,
        warnings,
        reach,
    };
    model.set_pairs(self_pairs, floor_shapes);
    Ok(model)
}

/// The value each moving joint off the chain is held at: the caller's, a
/// mimic joint's from the joint it follows when that one is held too, or
/// 0 clamped into the limits.
fn branch_values<'a>(
    robot: &'a urdf_rs::Robot,
    on_chain: &HashSet<&str>,
    given: &BTreeMap<String, f64>,
) -> Result<HashMap<&'a str, f64>, UrdfError> {
    let moving = |j: &urdf_rs::Joint| {
        matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Prismatic
        )
    };
    // Joints off the chain: child not on it (a chain joint's child is).
    let off: Vec<&urdf_rs::Joint> = robot
        .joints
        .iter()
        .filter(|j| moving(j) && !on_chain.contains(j.child.link.as_str()))
        .collect();
    let limits = |j: &urdf_rs::Joint| {
        if j.joint_type == urdf_rs::JointType::Continuous {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (
                j.limit.lower.min(j.limit.upper),
                j.limit.upper.max(j.limit.lower),
            )
        }
    };
    for (name, &v) in given {
        let j = off
            .iter()
            .find(|j| &j.name == name)
            .ok_or_else(|| UrdfError::FixedJoint {
                joint: name.clone(),
                what: if robot.joints.iter().any(|j| &j.name == name) {
                    "is not a moving joint off the chain".into()
                } else {
                    "is not a joint of the URDF".into()
                },
            })?;
        let (lo, hi) = limits(j);
        if !(v.is_finite() && v >= lo && v <= hi) {
            return Err(UrdfError::FixedJoint {
                joint: name.clone(),
                what: format!("{v} is outside its limits [{lo}, {hi}]"),
            });
        }
    }
    let mut out: HashMap<&str, f64> = HashMap::new();
    for j in &off {
        if let Some(&v) = given.get(&j.name) {
            out.insert(j.name.as_str(), v);
        }
    }
    // Mimic joints follow a held joint (chains of mimics resolve in a few
    // passes); the rest take 0 clamped into their limits.
    for _ in 0..off.len() {
        for j in &off {
            if out.contains_key(j.name.as_str()) {
                continue;
            }
            if let Some(m) = &j.mimic
                && let Some(&v) = out.get(m.joint.as_str())
            {
                let (lo, hi) = limits(j);
                let value =
                    (m.multiplier.unwrap_or(1.0) * v + m.offset.unwrap_or(0.0)).clamp(lo, hi);
                out.insert(j.name.as_str(), value);
            }
        }
    }
    for j in &off {
        let (lo, hi) = limits(j);
        out.entry(j.name.as_str()).or_insert(0.0f64.clamp(lo, hi));
    }
    Ok(out)
}

/// The motion of a moving joint held at `value`.
fn branch_motion(j: &urdf_rs::Joint, value: f64) -> Result<Pose, UrdfError> {
    let axis = unit_axis(j)?;
    Ok(if j.joint_type == urdf_rs::JointType::Prismatic {
        Pose::from_translation(axis * value)
    } else {
        Pose::new(axis_angle_matrix(&axis, value), Vector3::zeros())
    })
}
