//! The immutable kinematic model of a serial chain and its URDF loader.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};

use crate::collision::{Geometry, Shape};
use crate::data::Data;
use crate::spatial::{Pose, skew};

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
    /// A link whose collision geometry is only meshes: it gets no shape and
    /// is not collision-checked.
    MeshOnlyLink {
        /// The link's name.
        link: String,
    },
    /// Links hanging off the chain through moving joints that are not part
    /// of it (for example gripper fingers): ignored entirely.
    IgnoredBranch {
        /// The joint leading off the chain.
        joint: String,
    },
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::MeshOnlyLink { link } => write!(
                f,
                "link `{link}` has only mesh collision geometry: it gets no collision shape"
            ),
            Warning::IgnoredBranch { joint } => write!(
                f,
                "joint `{joint}` leads off the chain: the links below it are ignored"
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
}

fn context_suffix(c: &str) -> String {
    if c.is_empty() {
        String::new()
    } else {
        format!(" ({c})")
    }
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
}

impl ChainSpec {
    /// A spec with identity TCP, no floor, no allowed pairs and zero margin.
    pub fn new(base_link: impl Into<String>, tip_link: impl Into<String>) -> Self {
        Self {
            base_link: base_link.into(),
            tip_link: tip_link.into(),
            tcp: Pose::IDENTITY,
            floor_z: None,
            allowed_pairs: Vec::new(),
            margin: 0.0,
        }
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
    pub(crate) self_pairs: Vec<(u16, u16)>,
    pub(crate) floor_shapes: Vec<u16>,
    pub(crate) floor_z: Option<f64>,
    pub(crate) margin: f64,
    pub(crate) warnings: Vec<Warning>,
    pub(crate) reach: f64,
}

impl Model {
    /// Loads the chain `spec.base_link → spec.tip_link` from a URDF file.
    pub fn from_urdf_file(path: impl AsRef<Path>, spec: &ChainSpec) -> Result<Model, UrdfError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| UrdfError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_urdf_str(&text, spec)
    }

    /// Loads the chain `spec.base_link → spec.tip_link` from URDF text.
    ///
    /// Fixed joints are folded into constant transforms; links attached to
    /// the chain through fixed joints (in either direction) move with the
    /// body they hang from and contribute their collision shapes. Visuals,
    /// inertials and mesh files are ignored.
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
        build(&robot, spec)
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
    /// [`Model::shapes`]).
    pub fn self_collision_pairs(&self) -> &[(u16, u16)] {
        &self.self_pairs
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

    /// Lower joint limits (rad or m).
    pub fn lower_limits(&self) -> impl Iterator<Item = f64> + '_ {
        self.joints.iter().map(|j| j.lower)
    }

    /// Upper joint limits (rad or m).
    pub fn upper_limits(&self) -> impl Iterator<Item = f64> + '_ {
        self.joints.iter().map(|j| j.upper)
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
        m.self_pairs = self_pairs;
        m.floor_shapes = floor_shapes;
        m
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

fn build(robot: &urdf_rs::Robot, spec: &ChainSpec) -> Result<Model, UrdfError> {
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
        let ax = j.axis.xyz.0;
        for v in ax {
            check_finite(&element, "axis xyz", v)?;
        }
        let axis = Vector3::new(ax[0], ax[1], ax[2]);
        let norm = axis.norm();
        if norm < 1e-12 {
            return Err(UrdfError::ZeroAxis(j.name.clone()));
        }
        let axis = axis / norm;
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

    // Links attached to chain links through fixed joints, in either direction.
    let mut stack: Vec<usize> = (0..links.len()).collect();
    while let Some(li) = stack.pop() {
        let name = links[li].name.clone();
        let (body, offset) = (links[li].body, links[li].offset);
        if let Some(kids) = g.children.get(name.as_str()) {
            for j in kids {
                if on_chain.contains(j.child.link.as_str()) {
                    continue;
                }
                if j.joint_type == urdf_rs::JointType::Fixed {
                    let o = check_pose(&format!("joint `{}`", j.name), &j.origin)?;
                    on_chain.insert(j.child.link.as_str());
                    links.push(Link {
                        name: j.child.link.clone(),
                        body,
                        offset: offset.mul(&o),
                    });
                    stack.push(links.len() - 1);
                } else {
                    warnings.push(Warning::IgnoredBranch {
                        joint: j.name.clone(),
                    });
                }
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
    let mut shapes = Vec::new();
    for (li, link) in links.iter().enumerate() {
        let ul = g.links[link.name.as_str()];
        let mut meshes = 0;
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
                urdf_rs::Geometry::Mesh { .. } => {
                    meshes += 1;
                    continue;
                }
            };
            shapes.push(Shape::new(li, link.body, local, geometry));
        }
        if meshes > 0 && meshes == ul.collision.len() {
            warnings.push(Warning::MeshOnlyLink {
                link: link.name.clone(),
            });
        }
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
            if s.box_half.is_none() && on_axis(&s.seg_a) && on_axis(&s.seg_b) {
                s.fixed = Some(j0.origin);
            }
        }
    }
    let floor_shapes = shapes
        .iter()
        .enumerate()
        .filter(|(_, s)| s.body != 0 && !floor_allowed.contains(&s.link))
        .map(|(i, _)| i as u16)
        .collect();
    let tcp_offset = tip_offset.mul(&spec.tcp);
    reach += tip_offset.pos.norm() + spec.tcp.pos.norm();

    Ok(Model {
        name: robot.name.clone(),
        joints,
        links,
        tip_link,
        tip_offset,
        tcp_offset,
        tcp: spec.tcp,
        shapes,
        self_pairs,
        floor_shapes,
        floor_z: spec.floor_z,
        margin: spec.margin,
        warnings,
        reach,
    })
}
