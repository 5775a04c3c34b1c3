//! `robot.toml`, parsed and checked whole (`docs/robot-format.md`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use graspmap_table::Sampling;
use serde::Deserialize;

use crate::error::RobotError;
use crate::polygon::convex_ccw;

/// `xyz` (m) and `rpy` (rad) as in URDF.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct XyzRpy {
    /// Translation (m).
    #[serde(default)]
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad): `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    #[serde(default)]
    pub rpy: [f64; 3],
}

impl XyzRpy {
    /// The transform.
    #[cfg(feature = "kinematics")]
    pub fn pose(&self) -> graspmap_kinematics::Pose {
        graspmap_kinematics::Pose::from_xyz_rpy(self.xyz, self.rpy)
    }

    /// The rotated z axis, `R · e_z`: `[0, 0, 1]` when the transform does not tilt.
    pub fn z_axis(&self) -> [f64; 3] {
        let [roll, pitch, yaw] = self.rpy;
        let (sr, cr) = roll.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        let (sy, cy) = yaw.sin_cos();
        [cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr]
    }
}

/// The `[collision]` table.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CollisionConfig {
    /// Link pairs never checked against each other; `"floor"` names the floor.
    #[serde(default)]
    pub allowed: Vec<[String; 2]>,
    /// Clearance below which shapes count as colliding (m), ≥ 0. Default 0.
    #[serde(default)]
    pub margin: f64,
    /// Convex decomposition of collision meshes: `true` for every mesh, or a list of link names.
    /// Default `false` (one convex hull per mesh).
    #[serde(default)]
    pub decompose: DecomposeSetting,
    /// What to do with an SRDF `<disable_collisions>` pair that names a link the URDF does not
    /// have (an SRDF of another release of the robot). Default [`UnknownSrdfLinks::Error`].
    #[serde(default)]
    pub srdf_unknown_links: UnknownSrdfLinks,
}

/// `[collision] srdf_unknown_links = "error" | "skip"`.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum UnknownSrdfLinks {
    /// Refuse the robot, naming the SRDF's line and the link (a typo, or the wrong SRDF).
    #[default]
    Error,
    /// Leave those pairs out, as MoveIt does, and name the links in
    /// [`Robot::srdf_skipped`](crate::Robot::srdf_skipped).
    Skip,
}

/// `[collision] decompose = true | false | ["link", ...]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum DecomposeSetting {
    /// Every mesh, or none.
    All(bool),
    /// The meshes of these links.
    Links(Vec<String>),
}

impl Default for DecomposeSetting {
    fn default() -> Self {
        DecomposeSetting::All(false)
    }
}

/// The `[mobile]` table of a mobile manipulator.
///
/// The base is either **virtual** (no `root_link`): a planar joint (x, y, yaw) that the URDF does
/// not have, put in front of its root link as MoveIt's `<virtual_joint type="planar">` does; or
/// **in the URDF** (`root_link` given): three joints from `root_link` to `base_link`, prismatic
/// along x, prismatic along y, revolute about z. What the URDF gives (the base link, the mount,
/// the footprint) may be left out and is then taken from it when the robot is loaded.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MobileConfig {
    /// The URDF link at floor level that the base joints hang from (the world or odometry frame,
    /// z up, z = 0 on the floor), for a base in the URDF; `None` for a virtual planar base.
    #[serde(default)]
    pub root_link: Option<String>,
    /// The URDF link of the mobile base body: after the x, y, yaw joints of a base in the URDF
    /// (then required); the URDF's root link for a virtual base (by default the SRDF's planar
    /// `<virtual_joint>`'s `child_link`, else the root link). For a virtual base its origin is on
    /// the floor (REP 120's `base_footprint`).
    #[serde(default)]
    pub base_link: Option<String>,
    /// The virtual planar joint's name, whose variables are `name/x`, `name/y`, `name/theta`
    /// (MoveIt's). Default: the SRDF's planar `<virtual_joint>`'s, else `virtual_joint`.
    #[serde(default)]
    pub virtual_joint: Option<String>,
    /// The base footprint, a convex polygon in the base link's x-y plane (m); counter-clockwise
    /// once loaded, whichever direction the file gives. From a radius (`robot_radius`), the
    /// regular [`RADIUS_SIDES`]-gon circumscribed about the circle; with neither, empty until the
    /// robot is loaded, which derives it from the base links' collision geometry.
    #[serde(default)]
    pub footprint: Vec<[f64; 2]>,
    /// A round base's radius (m) about the base link's origin, nav2's `robot_radius`: instead of
    /// `footprint`, which it becomes once loaded.
    #[serde(default)]
    pub robot_radius: Option<f64>,
    /// The arm base frame in the mobile base frame: a turn about z only (the tables assume the
    /// arm base z axis is vertical), above the floor. Must agree with the URDF; taken from it
    /// when left out.
    #[serde(default)]
    pub mount: Option<XyzRpy>,
}

/// Sides of the polygon that stands for a round base ([`MobileConfig::robot_radius`]).
pub const RADIUS_SIDES: usize = 32;

/// The regular `sides`-gon circumscribed about the circle of radius `r` (m) about the origin,
/// counter-clockwise from a vertex on +x: it holds the circle, and no point of it is farther
/// from the circle than `r · (1 / cos(π / sides) − 1)` (0.5 % of `r` for 32 sides).
pub fn circumscribed_polygon(r: f64, sides: usize) -> Vec<[f64; 2]> {
    let step = std::f64::consts::TAU / sides as f64;
    let corner = r / (0.5 * step).cos();
    (0..sides)
        .map(|i| {
            let a = step * i as f64;
            [corner * a.cos(), corner * a.sin()]
        })
        .collect()
}

/// One collision box of the gripper.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GripperBox {
    /// Name, used in reasons.
    pub name: String,
    /// Centre in the TCP frame (m).
    pub center: [f64; 3],
    /// Full size along the box's own axes (m), positive.
    pub size: [f64; 3],
    /// Orientation in the TCP frame (rad, URDF convention). Default none.
    #[serde(default)]
    pub rpy: [f64; 3],
}

/// The `[gripper]` table: the gripper's collision boxes in the TCP frame, checked against the
/// scene by the query crate at every grasp (the tables do not use them).
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GripperConfig {
    /// The boxes.
    pub boxes: Vec<GripperBox>,
}

/// The name of the arm that `robot.toml`'s top-level fields describe when `arm` does not name it.
pub const DEFAULT_ARM: &str = "arm";

/// One more arm of the robot, `[arms.NAME]`: the fields of the top-level arm that differ for it.
/// Loaded with [`RobotDescription::with_arm`]; one table per arm.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// The arm's base link: its frame is the arm base frame of its table.
    pub base_link: String,
    /// The arm's tip link.
    pub tip_link: String,
    /// The tool centre point in the tip link frame. Default identity.
    #[serde(default)]
    pub tcp: XyzRpy,
    /// The home configuration of the arm's joints (rad or m, chain order).
    pub home: Vec<f64>,
    /// As the top-level `floor_below_base`, for this arm; default the top-level value (for a
    /// mobile manipulator, the URDF's).
    #[serde(default)]
    pub floor_below_base: Option<f64>,
    /// The joints held while this arm works (the other arm's, a torso held at one value), by
    /// name: instead of the top-level `fixed_joints`.
    #[serde(default)]
    pub fixed_joints: BTreeMap<String, f64>,
    /// The gripper's collision boxes of this arm; none when left out.
    #[serde(default)]
    pub gripper: Option<GripperConfig>,
}

/// The contents of `robot.toml`, checked (see [`RobotDescription::from_dir`]).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// Robot name, used in table paths.
    pub name: String,
    /// The URDF file, relative to the robot directory.
    pub urdf: PathBuf,
    /// The arm's base link: its frame is the arm base frame of the tables.
    pub base_link: String,
    /// The arm's tip link (the flange).
    pub tip_link: String,
    /// The tool centre point in the tip link frame. Default identity.
    #[serde(default)]
    pub tcp: XyzRpy,
    /// The home configuration of the arm joints (rad or m, chain order).
    pub home: Vec<f64>,
    /// Distance from the arm base frame origin down to the floor (m): the floor is the plane
    /// `z = -floor_below_base` of the arm base frame. Required without `[mobile]`; for a mobile
    /// manipulator it must agree with the URDF and is taken from it when left out (filled in once
    /// the robot is loaded: [`Robot::floor_below_base`](crate::Robot::floor_below_base)).
    #[serde(default)]
    pub floor_below_base: Option<f64>,
    /// Collision settings.
    #[serde(default)]
    pub collision: CollisionConfig,
    /// A MoveIt SRDF, relative to the robot directory: its `<disable_collisions>` pairs are never
    /// checked.
    #[serde(default)]
    pub srdf: Option<PathBuf>,
    /// Directories, relative to the robot directory, where `package://NAME/...` mesh paths are
    /// looked up first (before `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`).
    #[serde(default)]
    pub package_paths: Vec<PathBuf>,
    /// Values (rad or m) at which moving joints off the chain (gripper fingers, a camera mount)
    /// hold their links, by joint name; default each joint's zero clamped into its limits.
    #[serde(default)]
    pub fixed_joints: BTreeMap<String, f64>,
    /// Present for mobile manipulators.
    #[serde(default)]
    pub mobile: Option<MobileConfig>,
    /// The gripper's collision boxes.
    #[serde(default)]
    pub gripper: Option<GripperConfig>,
    /// Sampling presets for table generation, by name (`docs/table-format.md` §2.4), each checked
    /// by [`Sampling::validate`].
    #[serde(default)]
    pub presets: BTreeMap<String, Sampling>,
    /// The name of the arm the top-level fields describe; default [`DEFAULT_ARM`]. Once an arm of
    /// [`arms`](RobotConfig::arms) is loaded, its name.
    #[serde(default)]
    pub arm: Option<String>,
    /// The robot's other arms by name (`[arms.NAME]`).
    #[serde(default)]
    pub arms: BTreeMap<String, ArmConfig>,
    /// Set by [`RobotDescription::with_arm`] when it loaded an arm of `[arms.NAME]` rather than
    /// the file's top-level one: its name (not a field of the file).
    #[serde(skip)]
    pub other_arm: Option<String>,
}

/// Checks an arm mount on a mobile base: finite, no tilt, above the floor.
pub(crate) fn check_mount(
    mount: &XyzRpy,
    name: &str,
    field: &dyn Fn(&str, String) -> RobotError,
) -> Result<(), RobotError> {
    let xyz = format!("{name}.xyz");
    let rpy = format!("{name}.rpy");
    for (f, v) in [(&xyz, &mount.xyz), (&rpy, &mount.rpy)] {
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(field(f, format!("{x} is not a finite number")));
        }
    }
    let z = mount.z_axis();
    if (z[2] - 1.0).abs() > 1e-9 {
        return Err(field(
            &rpy,
            "tilts the arm base: the tables assume its z axis is vertical (roll = pitch = 0)"
                .into(),
        ));
    }
    if mount.xyz[2] <= 0.0 {
        return Err(field(
            &xyz,
            "the arm base must be above the floor (z > 0)".into(),
        ));
    }
    Ok(())
}

/// A robot directory's `robot.toml`, read and checked, with the text it was read from.
#[derive(Clone, Debug)]
pub struct RobotDescription {
    /// The robot directory.
    pub dir: PathBuf,
    /// `dir/robot.toml`.
    pub toml_path: PathBuf,
    /// The bytes of `robot.toml` (hashed into table ids).
    pub toml_text: String,
    /// The checked contents.
    pub config: RobotConfig,
}

impl RobotDescription {
    /// Reads `dir/robot.toml` and checks every field, presets included (a typo in a preset that
    /// a run does not use is reported all the same). Reads no other file.
    ///
    /// # Errors
    ///
    /// [`RobotError::Io`] when the file cannot be read, [`RobotError::Toml`] for syntax, a
    /// missing, unknown or mistyped field (with its line), [`RobotError::Field`] for a value out
    /// of its range, naming the dotted field.
    pub fn from_dir(dir: impl AsRef<Path>) -> Result<RobotDescription, RobotError> {
        let dir = dir.as_ref().to_path_buf();
        let toml_path = dir.join("robot.toml");
        let toml_text = std::fs::read_to_string(&toml_path).map_err(|source| RobotError::Io {
            path: toml_path.clone(),
            source,
        })?;
        let config = RobotConfig::parse(&toml_text, &toml_path)?;
        Ok(RobotDescription {
            dir,
            toml_path,
            toml_text,
            config,
        })
    }

    /// The URDF file: `urdf` resolved against the robot directory.
    pub fn urdf_path(&self) -> PathBuf {
        self.dir.join(&self.config.urdf)
    }

    /// The description of the arm `name`. The top-level arm's own name gives it unchanged; an
    /// arm of `[arms.NAME]` gives the description with that arm's `base_link`, `tip_link`,
    /// `tcp`, `home`, `fixed_joints`, `gripper` and (when it has one) `floor_below_base` in
    /// place of the top-level ones, which become `arms.OLD` (`OLD`: the top-level arm's name).
    /// For a mobile manipulator `mobile.mount`, which describes the top-level arm, is then taken
    /// from the URDF. Its `toml_text`, which a table's `robot_toml_sha256` digests, is the
    /// file's text followed by the line `# arm: NAME`, so that the tables of two arms differ.
    ///
    /// # Errors
    ///
    /// [`RobotError::Field`] naming `arms` for an arm the file does not have.
    pub fn with_arm(mut self, name: &str) -> Result<RobotDescription, RobotError> {
        let c = &mut self.config;
        if name == c.arm_name() {
            return Ok(self);
        }
        let Some(arm) = c.arms.remove(name) else {
            return Err(RobotError::Field {
                path: self.toml_path.clone(),
                field: "arms".into(),
                message: format!(
                    "no arm `{name}`: the robot's arms are {}",
                    c.arm_names().join(", ")
                ),
            });
        };
        // The top-level arm becomes one of the others.
        let top = ArmConfig {
            base_link: std::mem::take(&mut c.base_link),
            tip_link: std::mem::take(&mut c.tip_link),
            tcp: c.tcp,
            home: std::mem::take(&mut c.home),
            floor_below_base: c.floor_below_base,
            fixed_joints: std::mem::take(&mut c.fixed_joints),
            gripper: c.gripper.take(),
        };
        c.arms.insert(c.arm_name().to_owned(), top);
        c.base_link = arm.base_link;
        c.tip_link = arm.tip_link;
        c.tcp = arm.tcp;
        c.home = arm.home;
        c.fixed_joints = arm.fixed_joints;
        c.gripper = arm.gripper;
        c.floor_below_base = match (arm.floor_below_base, &c.mobile) {
            (Some(f), _) => Some(f),
            (None, Some(_)) => None,
            (None, None) => c.floor_below_base,
        };
        if let Some(m) = &mut c.mobile {
            m.mount = None;
        }
        c.arm = Some(name.to_owned());
        c.other_arm = Some(name.to_owned());
        self.toml_text.push_str(&format!("\n# arm: {name}\n"));
        Ok(self)
    }
}

impl RobotConfig {
    /// Parses and checks `robot.toml` text; `path` names the file in errors.
    ///
    /// # Errors
    ///
    /// As [`RobotDescription::from_dir`].
    pub fn parse(text: &str, path: &Path) -> Result<RobotConfig, RobotError> {
        let mut config: RobotConfig = toml::from_str(text).map_err(|e| RobotError::Toml {
            path: path.to_owned(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        config.check(path)?;
        Ok(config)
    }

    /// The name of the arm the top-level fields describe (`arm`, else [`DEFAULT_ARM`]).
    pub fn arm_name(&self) -> &str {
        self.arm.as_deref().unwrap_or(DEFAULT_ARM)
    }

    /// The robot's arms by name: the top-level arm's (the one loaded), then those of
    /// `[arms.NAME]` in name order.
    pub fn arm_names(&self) -> Vec<String> {
        let mut names = vec![self.arm_name().to_owned()];
        names.extend(self.arms.keys().cloned());
        names
    }

    /// Checks the ranges of every field; normalises the footprint to counter-clockwise.
    fn check(&mut self, path: &Path) -> Result<(), RobotError> {
        let field = |field: &str, message: String| RobotError::Field {
            path: path.to_owned(),
            field: field.to_owned(),
            message,
        };
        let finite = |name: &str, v: &[f64]| -> Result<(), RobotError> {
            match v.iter().find(|x| !x.is_finite()) {
                Some(x) => Err(field(name, format!("{x} is not a finite number"))),
                None => Ok(()),
            }
        };
        for (name, value) in [
            ("name", &self.name),
            ("base_link", &self.base_link),
            ("tip_link", &self.tip_link),
        ] {
            if value.trim().is_empty() {
                return Err(field(name, "must not be empty".into()));
            }
        }
        finite("tcp.xyz", &self.tcp.xyz)?;
        finite("tcp.rpy", &self.tcp.rpy)?;
        finite("home", &self.home)?;
        if self.home.is_empty() {
            return Err(field("home", "must list the arm's joint values".into()));
        }
        match self.floor_below_base {
            Some(f) => finite("floor_below_base", &[f])?,
            None if self.mobile.is_none() => {
                return Err(field(
                    "floor_below_base",
                    "missing: the distance from the arm base down to the floor (m)".into(),
                ));
            }
            None => {}
        }
        let margin = self.collision.margin;
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(field("collision.margin", format!("{margin} must be ≥ 0")));
        }
        for (name, v) in &self.fixed_joints {
            finite(&format!("fixed_joints.{name}"), &[*v])?;
        }
        if let DecomposeSetting::Links(links) = &self.collision.decompose
            && links.is_empty()
        {
            return Err(field(
                "collision.decompose",
                "an empty list: name links, or use true or false".into(),
            ));
        }
        for (i, [a, b]) in self.collision.allowed.iter().enumerate() {
            if a == b {
                return Err(field(
                    &format!("collision.allowed[{i}]"),
                    format!("pairs `{a}` with itself"),
                ));
            }
        }
        if let Some(m) = &mut self.mobile {
            match (m.robot_radius, m.footprint.is_empty()) {
                (Some(_), false) => {
                    return Err(field(
                        "mobile.robot_radius",
                        "given with `footprint`: give one of them".into(),
                    ));
                }
                (Some(r), true) => {
                    if !(r.is_finite() && r > 0.0) {
                        return Err(field(
                            "mobile.robot_radius",
                            format!("{r} must be a positive number (m)"),
                        ));
                    }
                    m.footprint = circumscribed_polygon(r, RADIUS_SIDES);
                }
                // Neither: derived from the collision geometry once the URDF is loaded.
                (None, true) => {}
                (None, false) => {
                    m.footprint =
                        convex_ccw(&m.footprint).map_err(|msg| field("mobile.footprint", msg))?;
                }
            }
            for (name, value) in [
                ("mobile.root_link", &m.root_link),
                ("mobile.base_link", &m.base_link),
                ("mobile.virtual_joint", &m.virtual_joint),
            ] {
                if value.as_ref().is_some_and(|v| v.trim().is_empty()) {
                    return Err(field(name, "must not be empty".into()));
                }
            }
            if m.root_link.is_some() {
                if m.base_link.is_none() {
                    return Err(field(
                        "mobile.base_link",
                        "missing: with `root_link`, name the link the three base joints move"
                            .into(),
                    ));
                }
                if m.virtual_joint.is_some() {
                    return Err(field(
                        "mobile.virtual_joint",
                        "given with `root_link`: a base in the URDF has no virtual joint".into(),
                    ));
                }
            }
            if let Some(mount) = &m.mount {
                check_mount(mount, "mobile.mount", &field)?;
            }
        }
        check_boxes(self.gripper.as_ref(), "gripper", &field)?;
        if self.arm.as_ref().is_some_and(|a| a.trim().is_empty()) {
            return Err(field("arm", "must not be empty".into()));
        }
        for (name, arm) in &self.arms {
            let at = |f: &str| format!("arms.{name}.{f}");
            if name.trim().is_empty() || name == self.arm_name() {
                return Err(field(
                    "arms",
                    format!("`{name}`: an arm's name must be new and not empty"),
                ));
            }
            for (f, value) in [("base_link", &arm.base_link), ("tip_link", &arm.tip_link)] {
                if value.trim().is_empty() {
                    return Err(field(&at(f), "must not be empty".into()));
                }
            }
            finite(&at("tcp.xyz"), &arm.tcp.xyz)?;
            finite(&at("tcp.rpy"), &arm.tcp.rpy)?;
            finite(&at("home"), &arm.home)?;
            if arm.home.is_empty() {
                return Err(field(
                    &at("home"),
                    "must list the arm's joint values".into(),
                ));
            }
            if let Some(f) = arm.floor_below_base {
                finite(&at("floor_below_base"), &[f])?;
            }
            for (j, v) in &arm.fixed_joints {
                finite(&at(&format!("fixed_joints.{j}")), &[*v])?;
            }
            check_boxes(arm.gripper.as_ref(), &at("gripper"), &field)?;
        }
        for (name, sampling) in &self.presets {
            sampling
                .validate()
                .map_err(|e| field(&format!("presets.{name}.{}", e.field()), e.to_string()))?;
        }
        Ok(())
    }
}

/// Checks a gripper's boxes (`at`: the dotted field of the gripper): finite, positive sizes.
fn check_boxes(
    gripper: Option<&GripperConfig>,
    at: &str,
    field: &dyn Fn(&str, String) -> RobotError,
) -> Result<(), RobotError> {
    for (i, b) in gripper.iter().flat_map(|g| &g.boxes).enumerate() {
        let name = format!("{at}.boxes[{i}]");
        for (f, v) in [("center", &b.center), ("rpy", &b.rpy)] {
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(field(
                    &format!("{name}.{f}"),
                    format!("{x} is not a finite number"),
                ));
            }
        }
        if !b.size.iter().all(|&s| s.is_finite() && s > 0.0) {
            return Err(field(
                &format!("{name}.size"),
                format!("{:?} must be positive", b.size),
            ));
        }
    }
    Ok(())
}
