//! The chain itself: the URDF's link graph, the joints from the base link to
//! the tip link, and the links that hang off them.

use std::collections::{BTreeMap, HashMap, HashSet};

use nalgebra::Vector3;

use crate::model::{FastJoint, Joint, JointKind, Link, MAX_DOF};
use crate::spatial::{Pose, axis_angle_matrix, skew};
use crate::urdf::{ChainSpec, UrdfError, Warning};

/// The URDF's links and joints by name.
pub(super) struct Graph<'a> {
    pub(super) links: HashMap<&'a str, &'a urdf_rs::Link>,
    /// child link -> joint
    pub(super) parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
    /// link -> joints where it is the parent
    pub(super) children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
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

pub(super) fn check_finite(element: &str, field: &'static str, v: f64) -> Result<(), UrdfError> {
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

pub(super) fn check_pose(element: &str, p: &urdf_rs::Pose) -> Result<Pose, UrdfError> {
    for v in p.xyz.0 {
        check_finite(element, "origin xyz", v)?;
    }
    for v in p.rpy.0 {
        check_finite(element, "origin rpy", v)?;
    }
    Ok(Pose::from_xyz_rpy(p.xyz.0, p.rpy.0))
}

/// The link graph of `robot`: duplicate names, missing links and loops are errors.
pub(super) fn graph(robot: &urdf_rs::Robot) -> Result<Graph<'_>, UrdfError> {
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

/// The chain from the base link to the tip link: its moving joints (fixed
/// ones folded into their origins), its links with their bodies, and what
/// the model needs beside them.
pub(super) struct Chain<'a> {
    pub(super) joints: Vec<Joint>,
    pub(super) links: Vec<Link>,
    /// The tip link frame in the last body frame.
    pub(super) tip_offset: Pose,
    /// The sum of the joint origins' lengths and prismatic travel (m).
    pub(super) reach: f64,
    /// The links placed so far, by name.
    pub(super) on_chain: HashSet<&'a str>,
    /// The moving joints on the chain held at a [`ChainSpec::fixed_joints`]
    /// value, folded into the origins.
    pub(super) held: HashSet<&'a str>,
}

/// Walks the joints from `spec.base_link` to `spec.tip_link`: mimic,
/// floating and planar joints on the chain, empty ranges and more than
/// [`MAX_DOF`] moving joints are errors.
pub(super) fn walk<'a>(g: &Graph<'a>, spec: &'a ChainSpec) -> Result<Chain<'a>, UrdfError> {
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
    let mut held: HashSet<&str> = HashSet::new();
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
        if let Some(&value) = spec.fixed_joints.get(&j.name) {
            // Held at a value: folded into the origin as a fixed joint is.
            let (lo, hi) = if kind == JointKind::Continuous {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (j.limit.lower, j.limit.upper)
            };
            if !(value.is_finite() && value >= lo && value <= hi) {
                return Err(UrdfError::FixedJoint {
                    joint: j.name.clone(),
                    what: format!("{value} is outside its limits [{lo}, {hi}]"),
                });
            }
            held.insert(j.name.as_str());
            acc = acc.mul(&origin).mul(&branch_motion(j, value)?);
            links.push(Link {
                name: j.child.link.clone(),
                body: joints.len(),
                offset: acc,
            });
            continue;
        }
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
    Ok(Chain {
        joints,
        links,
        tip_offset: acc,
        reach,
        on_chain,
        held,
    })
}

/// Attaches the links that hang off the chain through fixed joints (in
/// either direction) or through moving joints off the chain, held fixed
/// ([`ChainSpec::fixed_joints`]), to the body they hang from.
pub(super) fn attach_branches<'a>(
    robot: &'a urdf_rs::Robot,
    g: &Graph<'a>,
    spec: &ChainSpec,
    links: &mut Vec<Link>,
    on_chain: &mut HashSet<&'a str>,
    held: &HashSet<&str>,
    warnings: &mut Vec<Warning>,
) -> Result<(), UrdfError> {
    let branch_values = branch_values(robot, on_chain, held, &spec.fixed_joints)?;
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
    Ok(())
}

/// The value each moving joint off the chain is held at: the caller's, a
/// mimic joint's from the joint it follows when that one is held too, or
/// 0 clamped into the limits.
fn branch_values<'a>(
    robot: &'a urdf_rs::Robot,
    on_chain: &HashSet<&str>,
    held: &HashSet<&str>,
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
    for (name, &v) in given.iter().filter(|(n, _)| !held.contains(n.as_str())) {
        let j = off
            .iter()
            .find(|j| &j.name == name)
            .ok_or_else(|| UrdfError::FixedJoint {
                joint: name.clone(),
                what: if robot.joints.iter().any(|j| &j.name == name) {
                    "is neither a moving joint off the chain nor one on it".into()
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
pub(super) fn branch_motion(j: &urdf_rs::Joint, value: f64) -> Result<Pose, UrdfError> {
    let axis = unit_axis(j)?;
    Ok(if j.joint_type == urdf_rs::JointType::Prismatic {
        Pose::from_translation(axis * value)
    } else {
        Pose::new(axis_angle_matrix(&axis, value), Vector3::zeros())
    })
}
