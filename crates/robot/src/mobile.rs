//! The mobile base of a mobile manipulator, resolved against its URDF: a virtual planar base in
//! front of the URDF's root link or three base joints in the URDF, the arm mount, the arm base
//! height, the footprint, and the whole-body model from the floor to the tip.

use std::collections::BTreeMap;

use graspmap_kinematics::{
    ChainSpec, JointKind, Model, PlanarBase, Pose, Srdf, TreeJoint, UrdfError, UrdfTree,
    forward_kinematics,
};
use nalgebra::{Vector2, Vector3};

use crate::config::{MobileConfig, RobotConfig, XyzRpy, check_mount};
use crate::error::RobotError;

/// The name of a virtual planar base's joint when neither `robot.toml` nor the SRDF names one
/// (MoveIt Setup Assistant's default).
pub const DEFAULT_VIRTUAL_JOINT: &str = "virtual_joint";

/// The frame a virtual planar base moves in when the SRDF does not name one (REP 105's `odom`).
pub const DEFAULT_PARENT_FRAME: &str = "odom";

/// Horizontal directions in which the base links' collision geometry is measured for a derived
/// footprint ([`FootprintSource::Collision`]).
pub const FOOTPRINT_DIRECTIONS: usize = 64;

/// Where a mobile base's footprint came from.
#[derive(Clone, Debug, PartialEq)]
pub enum FootprintSource {
    /// `robot.toml`'s `footprint` polygon.
    Polygon,
    /// `robot.toml`'s `robot_radius` (m), as its circumscribed polygon.
    Radius(f64),
    /// Derived from the collision geometry of these links (those that move with the base and
    /// not with the arm), projected onto the floor: the polygon of [`FOOTPRINT_DIRECTIONS`]
    /// supporting lines, which holds the projection: a polygonal outline with corners at least
    /// 2π/64 apart in direction is exact, a round one of radius `r` is overshot by at most
    /// `r · (1 / cos(π / 64) − 1)` (0.12 % of `r`).
    Collision {
        /// The links, in the URDF's order below the base link.
        links: Vec<String>,
    },
}

/// A torso lift: the prismatic joint between the base link and the arm base that moves the arm
/// base straight up, which `fixed_joints` leaves free for the query to choose within its limits.
/// A lift (m) is how far the arm base stands above its lowest.
#[derive(Clone, Debug, PartialEq)]
pub struct Torso {
    /// The joint's name in the URDF.
    pub joint: String,
    /// The joint's value (m) at which the arm base is lowest: one end of its limits.
    pub lowest: f64,
    /// The joint's value (m) at which the arm base is highest: the other end.
    pub highest: f64,
    /// How far (m) the arm base rises from the one to the other.
    pub travel: f64,
}

impl Torso {
    /// The joint's value (m) that lifts the arm base `lift` (m) above its lowest.
    pub fn value(&self, lift: f64) -> f64 {
        self.lowest + (self.highest - self.lowest) * (lift / self.travel)
    }

    /// The lift (m) of the arm base above its lowest at the joint's value `value` (m).
    pub fn lift(&self, value: f64) -> f64 {
        (value - self.lowest) / (self.highest - self.lowest) * self.travel
    }
}

/// The mobile base of a mobile manipulator.
#[derive(Clone, Debug)]
pub struct MobileBase {
    /// The footprint polygon, counter-clockwise, in the base link frame (m).
    pub footprint: Vec<[f64; 2]>,
    /// Where the footprint came from.
    pub footprint_source: FootprintSource,
    /// The base link: the mobile base body, moved by the base's x, y, yaw.
    pub base_link: String,
    /// The virtual planar base in front of the URDF's root link; `None` for base joints in the
    /// URDF.
    pub planar: Option<PlanarBase>,
    /// The arm base frame in the base link frame, with a [`torso`](MobileBase::torso) at its
    /// lowest.
    pub mount: Pose,
    /// Moving joints between the base link and the arm base held at one value (a torso lift),
    /// by name (rad or m): `robot.toml`'s `fixed_joints` for them.
    pub held: BTreeMap<String, f64>,
    /// The torso lift left to the query, if any.
    pub torso: Option<Torso>,
    /// The whole-body chain from the floor-level root to the tip: base x, base y, base yaw, the
    /// torso lift if there is one, then the arm joints (held joints folded in). Its floor is
    /// `z = 0`; the links that move with the base alone may touch it.
    pub model: Model,
}

impl MobileBase {
    /// The names of the whole-body model's three base joints (x, y, yaw): `name/x`, `name/y`,
    /// `name/theta` for a virtual base, the URDF's joint names otherwise.
    pub fn base_joint_names(&self) -> [&str; 3] {
        let j = self.model.joints();
        [j[0].name.as_str(), j[1].name.as_str(), j[2].name.as_str()]
    }
}

/// The base's frames, worked out from the URDF's tree before any model is built.
pub(crate) struct Frames {
    /// The whole-body chain's base link: the root link of a base in the URDF, the virtual base's
    /// parent frame.
    root: String,
    planar: Option<PlanarBase>,
    base_link: String,
    mount: Pose,
    /// The arm base frame's height above the floor (m), with a torso at its highest.
    pub(crate) arm_height: f64,
    /// Moving joints between the base link and the arm base, held.
    pub(crate) held: BTreeMap<String, f64>,
    /// The one left free.
    torso: Option<Torso>,
    /// The links that move with the base and not with the arm.
    base_body: Vec<String>,
}

type FieldErr<'a> = &'a dyn Fn(&str, String) -> RobotError;

/// Resolves `[mobile]` against the URDF's tree and the SRDF.
pub(crate) fn frames(
    m: &MobileConfig,
    config: &RobotConfig,
    srdf: Option<&Srdf>,
    tree: &UrdfTree,
    field: FieldErr<'_>,
    urdf_err: &dyn Fn(UrdfError) -> RobotError,
) -> Result<Frames, RobotError> {
    // The arm's own links are the URDF's errors, as the arm model reports them.
    for (link, role) in [
        (&config.base_link, "base link"),
        (&config.tip_link, "tip link"),
    ] {
        if !tree.has_link(link) {
            return Err(urdf_err(UrdfError::MissingLink {
                link: link.clone(),
                context: role.to_owned(),
            }));
        }
    }
    let link_err =
        |name: &str, link: &str| field(name, format!("link `{link}` is not in the URDF"));
    let (root, planar, base_link) = match &m.root_link {
        Some(root) => {
            if !tree.has_link(root) {
                return Err(link_err("mobile.root_link", root));
            }
            let base = m.base_link.clone().expect("checked with the file");
            (root.clone(), None, base)
        }
        None => {
            let root = tree
                .root()
                .map_err(|e| field("mobile", format!("a virtual planar base needs {e}")))?;
            let from_srdf = srdf.and_then(Srdf::planar_base);
            let base_link = m
                .base_link
                .clone()
                .or_else(|| from_srdf.map(|v| v.child_link.clone()))
                .unwrap_or_else(|| root.to_owned());
            if base_link != root {
                let given = if m.base_link.is_some() {
                    "mobile.base_link"
                } else {
                    "srdf"
                };
                return Err(field(
                    given,
                    format!(
                        "a virtual planar base goes in front of the URDF's root link `{root}`, \
                         not `{base_link}` (or give `root_link` and three base joints in the URDF)"
                    ),
                ));
            }
            let name = m
                .virtual_joint
                .clone()
                .or_else(|| from_srdf.map(|v| v.name.clone()))
                .unwrap_or_else(|| DEFAULT_VIRTUAL_JOINT.to_owned());
            let parent_frame = from_srdf
                .map(|v| v.parent_frame.clone())
                .unwrap_or_else(|| DEFAULT_PARENT_FRAME.to_owned());
            if tree.has_link(&parent_frame) {
                return Err(field(
                    "mobile",
                    format!(
                        "the virtual base's parent frame `{parent_frame}` is a link of the URDF"
                    ),
                ));
            }
            let planar = PlanarBase { name, parent_frame };
            (planar.parent_frame.clone(), Some(planar), base_link)
        }
    };
    if !tree.has_link(&base_link) {
        return Err(link_err("mobile.base_link", &base_link));
    }
    let urdf_field = |name: &str, e: UrdfError| field(name, e.to_string());
    // The joints between the base link and the arm base: fixed, or held at a value.
    let to_arm = tree
        .joints_between(&base_link, &config.base_link)
        .map_err(|e| urdf_field("mobile.base_link", e))?;
    let mut held = BTreeMap::new();
    let mut lifts = Vec::new();
    for j in to_arm.iter().filter(|j| j.moves()) {
        match config.fixed_joints.get(&j.name) {
            Some(&v) => {
                held.insert(j.name.clone(), v);
            }
            None => lifts.push(j),
        }
    }
    let placed = |values: &BTreeMap<String, f64>| {
        tree.placement(&base_link, &config.base_link, values)
            .map_err(|e| urdf_field("mobile", e))
    };
    // The one joint left free must be a torso lift: prismatic, moving the arm base straight up.
    let torso = match lifts.as_slice() {
        [] => None,
        [j] => Some(torso_of(
            j,
            tree,
            &held,
            &base_link,
            &config.base_link,
            field,
        )?),
        [..] => {
            let names: Vec<&str> = lifts.iter().map(|j| j.name.as_str()).collect();
            return Err(field(
                "fixed_joints",
                format!(
                    "joints {} between the base link `{base_link}` and the arm base `{}` all \
                     move the arm base: one may be the torso lift the query chooses, the others \
                     must be held with `fixed_joints.NAME = ...` (rad or m)",
                    names.join(", "),
                    config.base_link
                ),
            ));
        }
    };
    let at = |lift: f64| {
        let mut values = held.clone();
        if let Some(t) = &torso {
            values.insert(t.joint.clone(), t.value(lift));
        }
        values
    };
    let top = torso.as_ref().map_or(0.0, |t| t.travel);
    let mount = placed(&at(0.0))?;
    let arm_height = match &m.root_link {
        Some(root) => {
            tree.placement(root, &config.base_link, &at(top))
                .map_err(|e| urdf_field("mobile.root_link", e))?
                .pos
                .z
        }
        None => mount.pos.z + top,
    };
    match &m.mount {
        Some(given) => {
            let (dp, dr) = mount.distance(&given.pose());
            if dp > 1e-6 || dr > 1e-6 {
                return Err(field(
                    "mobile.mount",
                    format!(
                        "disagrees with the URDF, which puts the arm base at xyz {:?} in `{}`",
                        [mount.pos.x, mount.pos.y, mount.pos.z],
                        base_link
                    ),
                ));
            }
        }
        None => {
            let from_urdf = |f: &str, msg: String| field(f, format!("taken from the URDF: {msg}"));
            check_mount(&xyz_rpy(&mount), "mobile.mount", &from_urdf)?;
        }
    }
    // The base body: below the base link, up to the first joint that moves the arm.
    let to_tip = tree
        .joints_between(&base_link, &config.tip_link)
        .map_err(|e| urdf_field("tip_link", e))?;
    let first = to_tip
        .iter()
        .find(|j| j.moves() && !held.contains_key(&j.name))
        .map(|j| j.child.clone());
    let all = tree
        .links_below(&base_link)
        .map_err(|e| urdf_field("mobile.base_link", e))?;
    let moving = match &first {
        Some(c) => tree.links_below(c).map_err(|e| urdf_field("mobile", e))?,
        None => Vec::new(),
    };
    let base_body = all.into_iter().filter(|l| !moving.contains(l)).collect();
    Ok(Frames {
        root,
        planar,
        base_link,
        mount,
        arm_height,
        held,
        torso,
        base_body,
    })
}

/// The torso lift of joint `j`, the one moving joint between the base link and the arm base that
/// `fixed_joints` leaves free; an error naming `fixed_joints` unless it is prismatic, has limits,
/// and moves the arm base straight up without turning it.
fn torso_of(
    j: &TreeJoint,
    tree: &UrdfTree,
    held: &BTreeMap<String, f64>,
    base_link: &str,
    arm_base: &str,
    field: FieldErr<'_>,
) -> Result<Torso, RobotError> {
    let refuse = |why: String| {
        field(
            "fixed_joints",
            format!(
                "joint `{}` ({}) between the base link `{base_link}` and the arm base \
                 `{arm_base}` moves the arm base, and {why}: hold it at one value with \
                 `fixed_joints.{} = ...` (rad or m). The query chooses only a torso lift: a \
                 prismatic joint that moves the arm base straight up",
                j.name, j.kind, j.name
            ),
        )
    };
    if j.kind != "prismatic" {
        return Err(refuse("is not prismatic".to_owned()));
    }
    let Some((lower, upper)) = tree.joint_limits(&j.name) else {
        return Err(refuse("has no limits".to_owned()));
    };
    let at = |v: f64| {
        let mut values = held.clone();
        values.insert(j.name.clone(), v);
        tree.placement(base_link, arm_base, &values)
            .map_err(|e| field("mobile", e.to_string()))
    };
    let (lo, hi) = (at(lower)?, at(upper)?);
    let d = hi.pos - lo.pos;
    let (_, turn) = lo.distance(&hi);
    let scale = d.norm().max(1.0);
    if d.xy().norm() > 1e-9 * scale || turn > 1e-9 {
        return Err(refuse(format!(
            "over its limits [{lower}, {upper}] it moves the arm base by {:?} in the base \
             link frame, not straight up",
            [d.x, d.y, d.z]
        )));
    }
    if d.z.abs() <= 1e-9 {
        return Err(refuse(format!(
            "its limits [{lower}, {upper}] do not move the arm base"
        )));
    }
    let (lowest, highest) = if d.z > 0.0 {
        (lower, upper)
    } else {
        (upper, lower)
    };
    Ok(Torso {
        joint: j.name.clone(),
        lowest,
        highest,
        travel: d.z.abs(),
    })
}

/// `pose` as `xyz` and `rpy` (URDF convention).
fn xyz_rpy(pose: &Pose) -> XyzRpy {
    let r = &pose.rot;
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let (roll, yaw) = if r[(2, 0)].abs() < 1.0 - 1e-12 {
        (r[(2, 1)].atan2(r[(2, 2)]), r[(1, 0)].atan2(r[(0, 0)]))
    } else {
        (0.0, (-r[(0, 1)]).atan2(r[(1, 1)]))
    };
    XyzRpy {
        xyz: [pose.pos.x, pose.pos.y, pose.pos.z],
        rpy: [roll, pitch, yaw],
    }
}

/// Builds the whole-body model of `frames` and the footprint, and fills `m`'s fields the URDF
/// gave (base link, mount, footprint).
pub(crate) fn build(
    frames: Frames,
    m: &mut MobileConfig,
    tree: &UrdfTree,
    arm_spec: &ChainSpec,
    arm_dof: usize,
    field: FieldErr<'_>,
    urdf_err: &dyn Fn(UrdfError) -> RobotError,
) -> Result<MobileBase, RobotError> {
    let Frames {
        root,
        planar,
        base_link,
        mount,
        arm_height: _,
        held,
        torso,
        base_body,
    } = frames;
    // The arm's spec from the root, the floor at z = 0, the base body allowed on it.
    let mut spec = arm_spec.clone();
    spec.base_link = root.clone();
    spec.planar_base = planar.clone();
    spec.floor_z = Some(0.0);
    spec.fixed_joints
        .extend(held.iter().map(|(k, v)| (k.clone(), *v)));
    spec.allowed_pairs
        .extend(base_body.iter().map(|l| (l.clone(), "floor".to_owned())));
    let model = Model::from_urdf_tree(tree, &spec).map_err(urdf_err)?;
    let js = model.joints();
    let along = |k: usize, axis: [f64; 3]| {
        let a = js[k].axis;
        (a - Vector3::from(axis)).norm() < 1e-9
    };
    let base_joints = model.dof().saturating_sub(arm_dof);
    let lift = usize::from(torso.is_some());
    let ok = base_joints == 3 + lift
        && js[0].kind == JointKind::Prismatic
        && along(0, [1.0, 0.0, 0.0])
        && js[1].kind == JointKind::Prismatic
        && along(1, [0.0, 1.0, 0.0])
        && js[2].kind.is_rotational()
        && along(2, [0.0, 0.0, 1.0])
        && js[..3].iter().all(|j| j.origin.rot == Pose::IDENTITY.rot)
        && torso.as_ref().is_none_or(|t| js[3].name == t.joint);
    if !ok {
        return Err(field(
            "mobile.root_link",
            format!(
                "the chain from `{root}` must start with three joints: prismatic along x, \
                 prismatic along y, revolute about z (found {} joints before the arm{})",
                base_joints - lift,
                if lift == 1 { " and the torso lift" } else { "" }
            ),
        ));
    }
    let base_idx = model.link_index(&base_link).ok_or_else(|| {
        field(
            "mobile.base_link",
            format!("link `{base_link}` is not on the chain"),
        )
    })?;
    if model.links()[base_idx].body != 3 {
        return Err(field(
            "mobile.base_link",
            format!("link `{base_link}` must be the body moved by the base yaw joint"),
        ));
    }
    let (footprint, footprint_source) = match (m.robot_radius, m.footprint.is_empty()) {
        (Some(r), _) => (m.footprint.clone(), FootprintSource::Radius(r)),
        (None, false) => (m.footprint.clone(), FootprintSource::Polygon),
        (None, true) => derived_footprint(&model, &base_link, &base_body, field)?,
    };
    m.base_link = Some(base_link.clone());
    m.mount = Some(xyz_rpy(&mount));
    m.footprint = footprint.clone();
    Ok(MobileBase {
        footprint,
        footprint_source,
        base_link,
        planar,
        mount,
        held,
        torso,
        model,
    })
}

/// The footprint of the base body's collision geometry projected onto the floor, in the base
/// link frame: the polygon of [`FOOTPRINT_DIRECTIONS`] supporting lines.
fn derived_footprint(
    model: &Model,
    base_link: &str,
    base_body: &[String],
    field: FieldErr<'_>,
) -> Result<(Vec<[f64; 2]>, FootprintSource), RobotError> {
    let mut data = model.new_data();
    forward_kinematics(model, &mut data, &vec![0.0; model.dof()]);
    let base_idx = model.link_index(base_link).expect("checked on the chain");
    let base = graspmap_kinematics::link_placement(model, &data, base_idx).inverse();
    let links = model.links();
    let shapes: Vec<_> = model
        .shapes()
        .iter()
        .filter(|s| base_body.contains(&links[s.link].name))
        .collect();
    let named: Vec<String> = base_body
        .iter()
        .filter(|l| shapes.iter().any(|s| &links[s.link].name == *l))
        .cloned()
        .collect();
    if shapes.is_empty() {
        return Err(field(
            "mobile.footprint",
            format!(
                "missing, and the links that move with the base ({}) have no collision \
                 geometry to derive it from: give `footprint` (a convex polygon) or `robot_radius`",
                base_body.join(", ")
            ),
        ));
    }
    let n = FOOTPRINT_DIRECTIONS;
    let dirs: Vec<Vector2<f64>> = (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            Vector2::new(a.cos(), a.sin())
        })
        .collect();
    // Each shape's body frame in the base link frame, then the support value of the
    // projection along each direction.
    let placed: Vec<_> = shapes
        .iter()
        .map(|s| (base.mul(data.body(s.body)), s))
        .collect();
    let h: Vec<f64> = dirs
        .iter()
        .map(|d| {
            placed
                .iter()
                .map(|(to_base, s)| {
                    let dir = to_base.rot.transpose() * Vector3::new(d.x, d.y, 0.0);
                    let p = to_base.transform_point(&s.support_point(&dir));
                    d.x * p.x + d.y * p.y
                })
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    // Consecutive supporting lines meet at the polygon's corners.
    let mut poly: Vec<[f64; 2]> = Vec::with_capacity(n);
    for k in 0..n {
        let (a, b) = (dirs[k], dirs[(k + 1) % n]);
        let det = a.x * b.y - a.y * b.x;
        let (ha, hb) = (h[k], h[(k + 1) % n]);
        let p = [(ha * b.y - hb * a.y) / det, (a.x * hb - b.x * ha) / det];
        let scale = p[0].abs().max(p[1].abs()).max(1.0);
        let same = |q: &[f64; 2]| (q[0] - p[0]).abs().max((q[1] - p[1]).abs()) <= 1e-9 * scale;
        let repeats =
            poly.last().is_some_and(same) || (k == n - 1 && poly.first().is_some_and(same));
        if !repeats {
            poly.push(p);
        }
    }
    let poly = crate::convex_ccw(&poly).map_err(|msg| {
        field(
            "mobile.footprint",
            format!(
                "derived from the collision geometry of {}: {msg}",
                named.join(", ")
            ),
        )
    })?;
    Ok((poly, FootprintSource::Collision { links: named }))
}
