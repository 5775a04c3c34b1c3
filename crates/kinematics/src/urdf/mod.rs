//! The URDF loader, split the way pinocchio's parser is: the chain
//! ([`chain`](self) walks the joints from base to tip and attaches the links
//! hanging off them), its collision geometry (meshes, hulls,
//! decomposition), the collision pairs, and the errors and warnings.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::decompose::DecomposeOptions;
use crate::model::Model;
use crate::resolve::PackageResolver;
use crate::spatial::Pose;
use crate::srdf::Srdf;

mod chain;
mod error;
mod geometry;
mod pairs;
mod tree;

pub use crate::model::Warning;
pub use error::UrdfError;
pub use tree::{PLANAR_TRAVEL, PlanarBase, TreeJoint, UrdfTree};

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
    pub(crate) fn applies_to(&self, link: &str) -> bool {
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
    /// joint is held follows it). A moving joint *on* the chain listed here
    /// is held too: folded into the chain as a fixed joint at its value (a
    /// torso lift held at one height), so it is not one of the model's
    /// joints.
    pub fixed_joints: BTreeMap<String, f64>,
    /// Collision meshes: paths and convex decomposition.
    pub meshes: MeshOptions,
    /// A planar base in front of the URDF's root link, which the URDF does
    /// not have (a mobile base's x, y, yaw); `base_link` must then be its
    /// `parent_frame`. Default none.
    pub planar_base: Option<PlanarBase>,
}

impl ChainSpec {
    /// A spec with identity TCP, no floor, no allowed pairs, zero margin, no
    /// SRDF, no fixed joint values, default mesh options and no planar base.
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
            planar_base: None,
        }
    }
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

    /// [`Model::from_urdf_str`] on a URDF already parsed, for several chains of one file
    /// (an arm and its whole-body chain) read once.
    pub fn from_urdf_tree(tree: &UrdfTree, spec: &ChainSpec) -> Result<Model, UrdfError> {
        build(&tree.robot, spec, spec.meshes.base_dir.as_deref())
    }
}

/// Builds the model of `spec`'s chain from a parsed URDF, its mesh paths
/// relative to `base_dir`.
fn build(
    robot: &urdf_rs::Robot,
    spec: &ChainSpec,
    base_dir: Option<&Path>,
) -> Result<Model, UrdfError> {
    let with_base;
    let robot = match &spec.planar_base {
        None => robot,
        Some(base) => {
            if spec.base_link != base.parent_frame {
                return Err(UrdfError::PlanarBase {
                    name: base.name.clone(),
                    what: format!(
                        "the chain starts at `{}`, not at its parent frame `{}`",
                        spec.base_link, base.parent_frame
                    ),
                });
            }
            with_base = tree::with_planar_base(robot, base)?;
            &with_base
        }
    };
    let g = chain::graph(robot)?;
    let chain::Chain {
        joints,
        mut links,
        tip_offset,
        mut reach,
        mut on_chain,
        held,
    } = chain::walk(&g, spec)?;
    let tip_link = links.len() - 1;
    let mut warnings = Vec::new();
    chain::attach_branches(
        robot,
        &g,
        spec,
        &mut links,
        &mut on_chain,
        &held,
        &mut warnings,
    )?;
    let (mut shapes, meshes) = geometry::collision_shapes(&g, &links, spec, base_dir)?;
    let allowed = pairs::allowed(&g, &links, spec)?;
    let self_pairs = pairs::self_pairs(&shapes, &allowed.links);
    pairs::fix_on_axis(&mut shapes, &joints);
    let floor_shapes = pairs::floor_shapes(&shapes, &joints, spec, &allowed.floor);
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
