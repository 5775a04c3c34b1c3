//! `robot.toml`: a robot directory's description (see `docs/robot-format.md`).
//!
//! A robot directory holds a URDF and a `robot.toml` naming the arm's base
//! and tip links, the TCP, the home configuration, the floor, the allowed
//! collision pairs and, for a mobile manipulator, the base footprint and the
//! mount of the arm on the base. [`Robot::from_dir`] reads both and builds
//! the arm [`Model`] and, for mobile robots, the whole-body model with the
//! base's x, y and yaw joints in front of the arm.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::algorithm::{forward_kinematics, link_placement};
use crate::model::{ChainSpec, Decompose, JointKind, MeshOptions, Model, UrdfError};
use crate::resolve::PackageResolver;
use crate::spatial::Pose;
use crate::srdf::{Srdf, SrdfError};

/// A `robot.toml` or robot directory that cannot be used. Every variant
/// names the file and the field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// A file could not be read.
    #[error("cannot read `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax, an unknown or missing field, or a value of the wrong type.
    #[error("{path}: {message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// The parser's message (it names the field and the line).
        message: String,
    },
    /// A field has a value of the right type that is not allowed.
    #[error("{path}: field `{field}`: {message}")]
    Field {
        /// The file.
        path: PathBuf,
        /// The field, dotted (e.g. `mobile.footprint`).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The URDF named by the file cannot be turned into the chain.
    #[error("{path}: {source}")]
    Urdf {
        /// The URDF file.
        path: PathBuf,
        /// What is wrong with it.
        source: UrdfError,
    },
    /// The SRDF named by `srdf` cannot be read (the error names the file).
    #[error(transparent)]
    Srdf(#[from] SrdfError),
}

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
    pub fn pose(&self) -> Pose {
        Pose::from_xyz_rpy(self.xyz, self.rpy)
    }
}

/// The `[collision]` table.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CollisionConfig {
    /// Link pairs never checked against each other; `"floor"` names the floor.
    #[serde(default)]
    pub allowed: Vec<[String; 2]>,
    /// Clearance below which shapes count as colliding (m). Default 0.
    #[serde(default)]
    pub margin: f64,
    /// Convex decomposition of collision meshes: `true` for every mesh, or
    /// a list of link names. Default `false` (one hull per mesh).
    #[serde(default)]
    pub decompose: DecomposeSetting,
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

impl DecomposeSetting {
    /// The loader's setting.
    pub fn to_decompose(&self) -> Decompose {
        match self {
            DecomposeSetting::All(false) => Decompose::None,
            DecomposeSetting::All(true) => Decompose::All,
            DecomposeSetting::Links(l) => Decompose::Links(l.clone()),
        }
    }
}

/// The `[mobile]` table of a mobile manipulator.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MobileConfig {
    /// The URDF link at floor level that the base joints hang from (the
    /// world or odometry frame, z up, z = 0 on the floor).
    pub root_link: String,
    /// The URDF link of the mobile base body (after the x, y, yaw joints).
    pub base_link: String,
    /// The base footprint, a convex polygon in the base link's x-y plane
    /// (m), vertices in order.
    pub footprint: Vec<[f64; 2]>,
    /// The arm base frame in the mobile base frame. Must agree with the URDF.
    pub mount: XyzRpy,
}

/// The contents of `robot.toml`.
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
    /// Distance from the arm base frame origin down to the floor (m):
    /// the floor is the plane `z = -floor_below_base` of the arm base frame.
    pub floor_below_base: f64,
    /// Collision settings.
    #[serde(default)]
    pub collision: CollisionConfig,
    /// A MoveIt SRDF, relative to the robot directory: its
    /// `<disable_collisions>` pairs are never checked.
    #[serde(default)]
    pub srdf: Option<PathBuf>,
    /// Directories (relative to the robot directory) where `package://`
    /// mesh paths are looked up first (see [`PackageResolver`]).
    #[serde(default)]
    pub package_paths: Vec<PathBuf>,
    /// Values (rad or m) of moving joints off the chain, by joint name (see
    /// [`ChainSpec::fixed_joints`]).
    #[serde(default)]
    pub fixed_joints: BTreeMap<String, f64>,
    /// Present for mobile manipulators.
    #[serde(default)]
    pub mobile: Option<MobileConfig>,
    /// Sampling presets for table generation, by name. Their contents are
    /// defined by the table format (`docs/table-format.md`) and checked by
    /// the table tools.
    #[serde(default)]
    pub presets: toml::Table,
    /// The gripper's collision boxes in the TCP frame, read and checked by the
    /// query crate (`graspmap-query`, `docs/robot-format.md`); the kinematics
    /// and the tables do not use it.
    #[serde(default)]
    pub gripper: Option<toml::Table>,
}

/// The mobile base of a mobile manipulator.
#[derive(Clone, Debug)]
pub struct MobileBase {
    /// The footprint polygon, counter-clockwise, in the base frame (m).
    pub footprint: Vec<[f64; 2]>,
    /// The arm base frame in the mobile base frame.
    pub mount: Pose,
    /// The whole-body chain from the root link (floor level) to the tip: base
    /// x, base y, base yaw, then the arm joints. Its floor is `z = 0`.
    pub model: Model,
}

/// A robot directory: `robot.toml`, its URDF, and the models built from them.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The directory.
    pub dir: PathBuf,
    /// The parsed `robot.toml`.
    pub config: RobotConfig,
    /// The bytes of `robot.toml` (for hashing).
    pub toml_text: String,
    /// The bytes of the URDF (for hashing).
    pub urdf_text: String,
    /// The SRDF named by `srdf`, if any (its `path` is the file read).
    pub srdf: Option<Srdf>,
    /// The arm: base link to tip link with the TCP, floor and allowed pairs.
    pub arm: Model,
    /// The mobile base, when `[mobile]` is present.
    pub mobile: Option<MobileBase>,
}

impl Robot {
    /// Reads `dir/robot.toml` and the URDF it names. `package://` mesh paths
    /// are looked up in the `package_paths` of `robot.toml`, then in this
    /// process's `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`.
    pub fn from_dir(dir: impl AsRef<Path>) -> Result<Robot, RobotError> {
        Self::from_dir_with(dir, &PackageResolver::from_env())
    }

    /// [`Robot::from_dir`] with `resolver`'s search paths after those of
    /// `robot.toml` (instead of the process environment's).
    pub fn from_dir_with(
        dir: impl AsRef<Path>,
        resolver: &PackageResolver,
    ) -> Result<Robot, RobotError> {
        let dir = dir.as_ref().to_path_buf();
        let toml_path = dir.join("robot.toml");
        let toml_text = std::fs::read_to_string(&toml_path).map_err(|source| RobotError::Io {
            path: toml_path.clone(),
            source,
        })?;
        Self::from_parts(&dir, &toml_path, toml_text, resolver)
    }

    fn from_parts(
        dir: &Path,
        toml_path: &Path,
        toml_text: String,
        resolver: &PackageResolver,
    ) -> Result<Robot, RobotError> {
        let config: RobotConfig = toml::from_str(&toml_text).map_err(|e| RobotError::Toml {
            path: toml_path.to_owned(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        let field = |field: &str, message: String| RobotError::Field {
            path: toml_path.to_owned(),
            field: field.to_owned(),
            message,
        };
        let finite3 = |name: &str, v: &[f64; 3]| -> Result<(), RobotError> {
            match v.iter().find(|x| !x.is_finite()) {
                Some(x) => Err(field(name, format!("{x} is not a finite number"))),
                None => Ok(()),
            }
        };
        finite3("tcp.xyz", &config.tcp.xyz)?;
        finite3("tcp.rpy", &config.tcp.rpy)?;
        if !config.floor_below_base.is_finite() {
            return Err(field("floor_below_base", "must be a finite number".into()));
        }
        if !(config.collision.margin.is_finite() && config.collision.margin >= 0.0) {
            return Err(field(
                "collision.margin",
                format!("{} must be ≥ 0", config.collision.margin),
            ));
        }
        let urdf_path = dir.join(&config.urdf);
        let urdf_text = std::fs::read_to_string(&urdf_path).map_err(|source| RobotError::Io {
            path: urdf_path.clone(),
            source,
        })?;
        let urdf_err = |source| RobotError::Urdf {
            path: urdf_path.clone(),
            source,
        };
        let allowed: Vec<(String, String)> = config
            .collision
            .allowed
            .iter()
            .map(|[a, b]| (a.clone(), b.clone()))
            .collect();
        for (name, v) in &config.fixed_joints {
            if !v.is_finite() {
                return Err(field(
                    &format!("fixed_joints.{name}"),
                    format!("{v} is not a finite number"),
                ));
            }
        }
        if let DecomposeSetting::Links(l) = &config.collision.decompose
            && l.is_empty()
        {
            return Err(field(
                "collision.decompose",
                "an empty list: name links, or use true or false".into(),
            ));
        }
        let srdf = match &config.srdf {
            Some(p) => Some(Srdf::from_file(dir.join(p))?),
            None => None,
        };
        let resolver = resolver
            .clone()
            .with_package_paths(config.package_paths.iter().map(|p| dir.join(p)));
        let mut spec = ChainSpec::new(config.base_link.clone(), config.tip_link.clone());
        spec.tcp = config.tcp.pose();
        spec.floor_z = Some(-config.floor_below_base);
        spec.allowed_pairs = allowed.clone();
        spec.margin = config.collision.margin;
        spec.srdf = srdf.clone();
        spec.fixed_joints = config.fixed_joints.clone();
        spec.meshes = MeshOptions {
            resolver,
            base_dir: urdf_path.parent().map(Path::to_owned),
            decompose: config.collision.decompose.to_decompose(),
            ..MeshOptions::default()
        };
        let arm = Model::from_urdf_str(&urdf_text, &spec).map_err(urdf_err)?;
        if config.home.len() != arm.dof() {
            return Err(field(
                "home",
                format!(
                    "has {} values but the arm has {} joints",
                    config.home.len(),
                    arm.dof()
                ),
            ));
        }
        for (j, &v) in arm.joints().iter().zip(&config.home) {
            if !(v.is_finite() && v >= j.lower && v <= j.upper) {
                return Err(field(
                    "home",
                    format!(
                        "joint `{}` = {v} is outside its limits [{}, {}]",
                        j.name, j.lower, j.upper
                    ),
                ));
            }
        }
        let mobile = match &config.mobile {
            None => None,
            Some(m) => Some(mobile_base(
                m, &config, &urdf_text, &spec, &field, &urdf_err,
            )?),
        };
        Ok(Robot {
            dir: dir.to_owned(),
            config,
            toml_text,
            urdf_text,
            srdf,
            arm,
            mobile,
        })
    }

    /// The home configuration of the arm.
    pub fn home(&self) -> &[f64] {
        &self.config.home
    }
}

fn mobile_base(
    m: &MobileConfig,
    config: &RobotConfig,
    urdf_text: &str,
    arm_spec: &ChainSpec,
    field: &dyn Fn(&str, String) -> RobotError,
    urdf_err: &dyn Fn(UrdfError) -> RobotError,
) -> Result<MobileBase, RobotError> {
    let footprint = convex_ccw(&m.footprint).map_err(|msg| field("mobile.footprint", msg))?;
    for (name, v) in [
        ("mobile.mount.xyz", &m.mount.xyz),
        ("mobile.mount.rpy", &m.mount.rpy),
    ] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(field(name, "values must be finite numbers".into()));
        }
    }
    let mut spec = arm_spec.clone();
    spec.base_link = m.root_link.clone();
    spec.floor_z = Some(0.0);
    spec.allowed_pairs
        .push((m.base_link.clone(), "floor".into()));
    let model = Model::from_urdf_str(urdf_text, &spec).map_err(urdf_err)?;
    // The base must be x, y (prismatic) and yaw (revolute about z).
    let arm_dof = config.home.len();
    let base_joints = model.dof().saturating_sub(arm_dof);
    let js = model.joints();
    let ok = base_joints == 3
        && js[0].kind == JointKind::Prismatic
        && (js[0].axis - nalgebra::Vector3::x()).norm() < 1e-9
        && js[1].kind == JointKind::Prismatic
        && (js[1].axis - nalgebra::Vector3::y()).norm() < 1e-9
        && js[2].kind.is_rotational()
        && (js[2].axis - nalgebra::Vector3::z()).norm() < 1e-9
        && js[0].origin.rot == Pose::IDENTITY.rot
        && js[1].origin.rot == Pose::IDENTITY.rot
        && js[2].origin.rot == Pose::IDENTITY.rot;
    if !ok {
        return Err(field(
            "mobile.root_link",
            format!(
                "the chain from `{}` must start with three joints: prismatic along x, prismatic along y, \
                 revolute about z (found {} joints before the arm)",
                m.root_link, base_joints
            ),
        ));
    }
    let mut data = model.new_data();
    forward_kinematics(&model, &mut data, &vec![0.0; model.dof()]);
    let base_idx = model.link_index(&m.base_link).ok_or_else(|| {
        field(
            "mobile.base_link",
            format!("link `{}` is not on the chain", m.base_link),
        )
    })?;
    if model.links()[base_idx].body != 3 {
        return Err(field(
            "mobile.base_link",
            format!(
                "link `{}` must be the body moved by the base yaw joint",
                m.base_link
            ),
        ));
    }
    let arm_idx = model
        .link_index(&config.base_link)
        .expect("arm base is on the whole-body chain");
    let t_wb = link_placement(&model, &data, base_idx);
    let t_wa = link_placement(&model, &data, arm_idx);
    let mount_urdf = t_wb.inverse().mul(&t_wa);
    let mount = m.mount.pose();
    let (dp, dr) = mount_urdf.distance(&mount);
    if dp > 1e-6 || dr > 1e-6 {
        return Err(field(
            "mobile.mount",
            format!(
                "disagrees with the URDF, which puts the arm base at xyz {:?} in `{}`",
                [mount_urdf.pos.x, mount_urdf.pos.y, mount_urdf.pos.z],
                m.base_link
            ),
        ));
    }
    if (t_wa.pos.z - config.floor_below_base).abs() > 1e-6 {
        return Err(field(
            "floor_below_base",
            format!(
                "is {} but the URDF puts the arm base {} m above the floor (root link `{}`)",
                config.floor_below_base, t_wa.pos.z, m.root_link
            ),
        ));
    }
    Ok(MobileBase {
        footprint,
        mount,
        model,
    })
}

/// Checks a polygon is finite, simple and convex with non-zero area, and
/// returns it counter-clockwise.
fn convex_ccw(poly: &[[f64; 2]]) -> Result<Vec<[f64; 2]>, String> {
    if poly.len() < 3 {
        return Err(format!("needs at least 3 vertices, has {}", poly.len()));
    }
    if poly.iter().flatten().any(|v| !v.is_finite()) {
        return Err("vertices must be finite numbers".into());
    }
    let n = poly.len();
    let cross = |i: usize| {
        let (a, b, c) = (poly[i], poly[(i + 1) % n], poly[(i + 2) % n]);
        (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
    };
    let signs: Vec<f64> = (0..n).map(cross).collect();
    let pos = signs.iter().all(|&s| s > 0.0);
    let neg = signs.iter().all(|&s| s < 0.0);
    let area2: f64 = (0..n)
        .map(|i| poly[i][0] * poly[(i + 1) % n][1] - poly[(i + 1) % n][0] * poly[i][1])
        .sum();
    // All turns one way and a total turn of one revolution (area sign matches).
    if !(pos && area2 > 0.0 || neg && area2 < 0.0) {
        return Err(
            "must be a convex polygon with vertices in order and no repeated points".into(),
        );
    }
    let mut out = poly.to_vec();
    if neg {
        out.reverse();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::convex_ccw;

    #[test]
    fn footprint_orientation_is_normalised() {
        let cw = [[0.3, 0.25], [0.3, -0.25], [-0.3, -0.25], [-0.3, 0.25]];
        let ccw = convex_ccw(&cw).unwrap();
        assert_eq!(ccw[0], [-0.3, 0.25]);
        assert!(convex_ccw(&[[0.0, 0.0], [1.0, 0.0]]).is_err());
        // A bow tie is not convex.
        assert!(convex_ccw(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]).is_err());
    }
}
