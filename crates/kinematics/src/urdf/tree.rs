//! The URDF's link tree without its geometry — its root, the joints between
//! two links, one link's frame in another — and the planar base a mobile
//! manipulator's URDF does not have, put in front of its root link.

use std::collections::BTreeMap;

use crate::spatial::Pose;
use crate::urdf::UrdfError;
use crate::urdf::chain::{self, check_pose};

/// A planar joint in front of the URDF's root link, which the URDF does not
/// have: a mobile base's x, y and yaw, as MoveIt's `<virtual_joint
/// type="planar">` adds it ([`ChainSpec::planar_base`](super::ChainSpec)).
///
/// The model gets three joints: `name/x` (prismatic along x), `name/y`
/// (prismatic along y) and `name/theta` (continuous about z), MoveIt's names
/// for the planar joint's variables, from the frame `parent_frame` (a link the
/// model adds, the chain's base link) to the URDF's root link, with identity
/// origins: at zero the root link's frame is `parent_frame`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlanarBase {
    /// The planar joint's name.
    pub name: String,
    /// The frame the base moves in (`odom`, `world`): floor level, z up.
    pub parent_frame: String,
}

/// The travel of a [`PlanarBase`]'s x and y joints each way from the origin
/// (m): their limits are `±PLANAR_TRAVEL`.
pub const PLANAR_TRAVEL: f64 = 1.0e3;

impl PlanarBase {
    /// The names of its three joints in chain order: `name/x`, `name/y`,
    /// `name/theta`.
    pub fn joint_names(&self) -> [String; 3] {
        ["x", "y", "theta"].map(|v| format!("{}/{v}", self.name))
    }
}

/// `robot` with `base` in front of its root link.
pub(super) fn with_planar_base(
    robot: &urdf_rs::Robot,
    base: &PlanarBase,
) -> Result<urdf_rs::Robot, UrdfError> {
    let bad = |what: String| UrdfError::PlanarBase {
        name: base.name.clone(),
        what,
    };
    if base.name.trim().is_empty() || base.parent_frame.trim().is_empty() {
        return Err(bad("its name and parent frame must not be empty".into()));
    }
    let root = root_link(robot)?.to_owned();
    let [jx, jy, jt] = base.joint_names();
    let (lx, ly) = (jx.clone(), jy.clone());
    for link in [&base.parent_frame, &lx, &ly] {
        if robot.links.iter().any(|l| &l.name == link) {
            return Err(bad(format!(
                "the URDF already has a link `{link}`, which the base would add"
            )));
        }
    }
    for joint in [&jx, &jy, &jt] {
        if robot.joints.iter().any(|j| &j.name == joint) {
            return Err(bad(format!(
                "the URDF already has a joint `{joint}`, which the base would add"
            )));
        }
    }
    let link = |name: &str| urdf_rs::Link {
        name: name.to_owned(),
        inertial: Default::default(),
        visual: Vec::new(),
        collision: Vec::new(),
    };
    let joint = |name: &str, kind, parent: &str, child: &str, axis: [f64; 3]| urdf_rs::Joint {
        name: name.to_owned(),
        joint_type: kind,
        origin: Default::default(),
        parent: urdf_rs::LinkName {
            link: parent.to_owned(),
        },
        child: urdf_rs::LinkName {
            link: child.to_owned(),
        },
        axis: urdf_rs::Axis {
            xyz: urdf_rs::Vec3(axis),
        },
        limit: urdf_rs::JointLimit {
            lower: -PLANAR_TRAVEL,
            upper: PLANAR_TRAVEL,
            ..Default::default()
        },
        calibration: None,
        dynamics: None,
        mimic: None,
        safety_controller: None,
    };
    let mut out = robot.clone();
    out.links
        .extend([link(&base.parent_frame), link(&lx), link(&ly)]);
    use urdf_rs::JointType::{Continuous, Prismatic};
    out.joints.extend([
        joint(&jx, Prismatic, &base.parent_frame, &lx, [1.0, 0.0, 0.0]),
        joint(&jy, Prismatic, &lx, &ly, [0.0, 1.0, 0.0]),
        joint(&jt, Continuous, &ly, &root, [0.0, 0.0, 1.0]),
    ]);
    Ok(out)
}

/// The one link of `robot` that is no joint's child.
fn root_link(robot: &urdf_rs::Robot) -> Result<&str, UrdfError> {
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !robot.joints.iter().any(|j| j.child.link == *l))
        .collect();
    match roots.as_slice() {
        [one] => Ok(one),
        _ => Err(UrdfError::Roots(
            roots.iter().map(|r| (*r).to_owned()).collect(),
        )),
    }
}

/// One joint on the way down from one link to another.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TreeJoint {
    /// The joint's name.
    pub name: String,
    /// Its URDF type as written: `fixed`, `revolute`, `continuous`,
    /// `prismatic`, `floating`, `planar`.
    pub kind: String,
    /// Its child link.
    pub child: String,
}

impl TreeJoint {
    /// Whether it moves (any type but `fixed`).
    pub fn moves(&self) -> bool {
        self.kind != "fixed"
    }
}

/// A URDF's links and joints, read without loading any geometry: for
/// questions about the tree before a [`Model`](crate::Model) is built.
///
/// ```
/// use graspmap_kinematics::UrdfTree;
/// let tree = UrdfTree::parse(r#"<robot name="r">
///   <link name="base"/><link name="torso"/><link name="arm"/>
///   <joint name="lift" type="prismatic"><parent link="base"/><child link="torso"/>
///     <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
///     <limit lower="0" upper="0.3" effort="1" velocity="1"/></joint>
///   <joint name="mount" type="fixed"><parent link="torso"/><child link="arm"/>
///     <origin xyz="0.1 0 0.2"/></joint>
/// </robot>"#).unwrap();
/// assert_eq!(tree.root().unwrap(), "base");
/// let path = tree.joints_between("base", "arm").unwrap();
/// assert_eq!(path.iter().filter(|j| j.moves()).count(), 1);
/// let at = [("lift".to_string(), 0.25)].into_iter().collect();
/// let p = tree.placement("base", "arm", &at).unwrap();
/// assert!((p.pos.z - 0.95).abs() < 1e-12 && (p.pos.x - 0.1).abs() < 1e-12);
/// ```
#[derive(Clone, Debug)]
pub struct UrdfTree {
    pub(super) robot: urdf_rs::Robot,
}

impl UrdfTree {
    /// Parses URDF text; checks the tree (one parent per link, every joint's
    /// links present, no loop).
    ///
    /// # Errors
    ///
    /// [`UrdfError::Parse`] for text that is not a URDF, and the tree's
    /// errors ([`UrdfError::DuplicateLink`], [`UrdfError::MissingLink`],
    /// [`UrdfError::Cycle`], ...).
    pub fn parse(text: &str) -> Result<UrdfTree, UrdfError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Parse(e.to_string()))?;
        chain::graph(&robot)?;
        Ok(UrdfTree { robot })
    }

    /// The root link: the one link that is no joint's child.
    ///
    /// # Errors
    ///
    /// [`UrdfError::Roots`] when there are several (or none).
    pub fn root(&self) -> Result<&str, UrdfError> {
        root_link(&self.robot)
    }

    /// Whether the URDF has a link of this name.
    pub fn has_link(&self, name: &str) -> bool {
        self.robot.links.iter().any(|l| l.name == name)
    }

    /// The joints from `above` down to `link`, in order from `above`.
    ///
    /// # Errors
    ///
    /// [`UrdfError::MissingLink`] for a link the URDF does not have,
    /// [`UrdfError::NotBelow`] when `link` does not hang below `above`.
    pub fn joints_between(&self, above: &str, link: &str) -> Result<Vec<TreeJoint>, UrdfError> {
        Ok(self
            .path(above, link)?
            .into_iter()
            .map(|j| TreeJoint {
                name: j.name.clone(),
                kind: format!("{:?}", j.joint_type).to_lowercase(),
                child: j.child.link.clone(),
            })
            .collect())
    }

    /// The `<limit>` range `(lower, upper)` (rad or m) of the joint of this
    /// name, as written: `None` for a joint the URDF does not have, or one
    /// of a type without a range (fixed, continuous, floating, planar).
    pub fn joint_limits(&self, joint: &str) -> Option<(f64, f64)> {
        let j = self.robot.joints.iter().find(|j| j.name == joint)?;
        matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
        )
        .then_some((j.limit.lower, j.limit.upper))
    }

    /// `link` and every link below it, `link` first, then in the URDF's
    /// joint order, depth first.
    ///
    /// # Errors
    ///
    /// [`UrdfError::MissingLink`] for a link the URDF does not have.
    pub fn links_below(&self, link: &str) -> Result<Vec<String>, UrdfError> {
        if !self.has_link(link) {
            return Err(UrdfError::MissingLink {
                link: link.to_owned(),
                context: String::new(),
            });
        }
        let mut out = Vec::new();
        let mut stack = vec![link];
        while let Some(l) = stack.pop() {
            out.push(l.to_owned());
            let kids: Vec<&str> = self
                .robot
                .joints
                .iter()
                .filter(|j| j.parent.link == l)
                .map(|j| j.child.link.as_str())
                .collect();
            stack.extend(kids.into_iter().rev());
        }
        Ok(out)
    }

    /// The frame of `link` in the frame of `above`, with each moving joint
    /// between them at its value in `values` (rad or m, by joint name; 0
    /// when not listed).
    ///
    /// # Errors
    ///
    /// As [`UrdfTree::joints_between`]; [`UrdfError::NonFinite`] or
    /// [`UrdfError::ZeroAxis`] for a joint on the way with a bad origin or
    /// axis; [`UrdfError::UnsupportedJoint`] for a floating or planar one.
    pub fn placement(
        &self,
        above: &str,
        link: &str,
        values: &BTreeMap<String, f64>,
    ) -> Result<Pose, UrdfError> {
        let mut pose = Pose::IDENTITY;
        for j in self.path(above, link)? {
            let origin = check_pose(&format!("joint `{}`", j.name), &j.origin)?;
            let motion = match j.joint_type {
                urdf_rs::JointType::Fixed => Pose::IDENTITY,
                urdf_rs::JointType::Revolute
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Prismatic => {
                    chain::branch_motion(j, values.get(&j.name).copied().unwrap_or(0.0))?
                }
                ref other => {
                    return Err(UrdfError::UnsupportedJoint {
                        joint: j.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            pose = pose.mul(&origin).mul(&motion);
        }
        Ok(pose)
    }

    fn path(&self, above: &str, link: &str) -> Result<Vec<&urdf_rs::Joint>, UrdfError> {
        for (name, role) in [(above, "upper link"), (link, "lower link")] {
            if !self.has_link(name) {
                return Err(UrdfError::MissingLink {
                    link: name.to_owned(),
                    context: role.to_owned(),
                });
            }
        }
        let mut path = Vec::new();
        let mut cur = link;
        while cur != above {
            match self.robot.joints.iter().find(|j| j.child.link == cur) {
                Some(j) => {
                    path.push(j);
                    cur = &j.parent.link;
                }
                None => {
                    return Err(UrdfError::NotBelow {
                        above: above.to_owned(),
                        link: link.to_owned(),
                    });
                }
            }
        }
        path.reverse();
        Ok(path)
    }
}
