//! The robot with its models (feature `kinematics`).

use std::path::{Path, PathBuf};

use graspmap_kinematics::{
    ChainSpec, Decompose, JointKind, MeshOptions, Model, PackageResolver, Pose, Srdf, UrdfError,
    forward_kinematics, link_placement,
};

use crate::config::{DecomposeSetting, MobileConfig, RobotConfig, RobotDescription};
use crate::error::RobotError;

/// The mobile base of a mobile manipulator.
#[derive(Clone, Debug)]
pub struct MobileBase {
    /// The footprint polygon, counter-clockwise, in the base frame (m).
    pub footprint: Vec<[f64; 2]>,
    /// The arm base frame in the mobile base frame.
    pub mount: Pose,
    /// The whole-body chain from the root link (floor level) to the tip: base x, base y, base yaw,
    /// then the arm joints. Its floor is `z = 0`; the mobile base link may touch it.
    pub model: Model,
}

/// A robot directory: `robot.toml`, its URDF, and the models built from them.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The directory.
    pub dir: PathBuf,
    /// The checked `robot.toml`.
    pub config: RobotConfig,
    /// The bytes of `robot.toml` (for hashing).
    pub toml_text: String,
    /// The bytes of the URDF (for hashing).
    pub urdf_text: String,
    /// The SRDF named by `srdf`, if any (its `path` is the file read).
    pub srdf: Option<Srdf>,
    /// The arm: base link to tip link with the TCP, the floor and the allowed pairs.
    pub arm: Model,
    /// The mobile base, when `[mobile]` is present.
    pub mobile: Option<MobileBase>,
}

impl Robot {
    /// Reads `dir/robot.toml` ([`RobotDescription::from_dir`]) and the URDF it names
    /// ([`Robot::from_description`]). `package://` mesh paths are looked up in the
    /// `package_paths` of `robot.toml`, then in this process's `ROS_PACKAGE_PATH` and
    /// `AMENT_PREFIX_PATH`.
    ///
    /// # Errors
    ///
    /// The errors of both.
    pub fn from_dir(dir: impl AsRef<Path>) -> Result<Robot, RobotError> {
        Robot::from_description(RobotDescription::from_dir(dir)?)
    }

    /// [`Robot::from_dir`] with `resolver`'s search paths after those of `robot.toml`, instead of
    /// the process environment's.
    ///
    /// # Errors
    ///
    /// As [`Robot::from_dir`].
    pub fn from_dir_with(
        dir: impl AsRef<Path>,
        resolver: &PackageResolver,
    ) -> Result<Robot, RobotError> {
        Robot::from_description_with(RobotDescription::from_dir(dir)?, resolver)
    }

    /// Loads the URDF of a checked description and builds the models: the arm (the floor at
    /// `z = -floor_below_base`), and for a mobile manipulator the whole-body chain from
    /// `mobile.root_link` (the floor at `z = 0`). Checks what needs the URDF: the links, `home`
    /// against the arm's joints and limits, the allowed pairs' links, the three base joints, the
    /// mount and the floor height.
    ///
    /// # Errors
    ///
    /// [`RobotError::Io`] when the URDF cannot be read, [`RobotError::Urdf`] when it does not give
    /// the chain or a mesh is missing or unreadable, [`RobotError::Srdf`] for an unreadable SRDF,
    /// [`RobotError::Field`] naming the `robot.toml` field that disagrees with the URDF.
    pub fn from_description(description: RobotDescription) -> Result<Robot, RobotError> {
        Robot::from_description_with(description, &PackageResolver::from_env())
    }

    /// [`Robot::from_description`] with `resolver`'s search paths after those of `robot.toml`.
    ///
    /// # Errors
    ///
    /// As [`Robot::from_description`].
    pub fn from_description_with(
        description: RobotDescription,
        resolver: &PackageResolver,
    ) -> Result<Robot, RobotError> {
        let RobotDescription {
            dir,
            toml_path,
            toml_text,
            config,
        } = description;
        let field = |field: &str, message: String| RobotError::Field {
            path: toml_path.clone(),
            field: field.to_owned(),
            message,
        };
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
        spec.allowed_pairs = allowed;
        spec.margin = config.collision.margin;
        spec.srdf = srdf.clone();
        spec.fixed_joints = config.fixed_joints.clone();
        spec.meshes = MeshOptions {
            resolver,
            base_dir: urdf_path.parent().map(Path::to_owned),
            decompose: match &config.collision.decompose {
                DecomposeSetting::All(false) => Decompose::None,
                DecomposeSetting::All(true) => Decompose::All,
                DecomposeSetting::Links(links) => Decompose::Links(links.clone()),
            },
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
            if !(v >= j.lower && v <= j.upper) {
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
            dir,
            config,
            toml_text,
            urdf_text,
            srdf,
            arm,
            mobile,
        })
    }

    /// The home configuration of the arm (rad or m, chain order).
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
    // The arm's spec from the root link, with the floor at z = 0 and the base allowed on it.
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
    let identity = Pose::IDENTITY.rot;
    let along = |k: usize, axis: [f64; 3]| {
        let a = js[k].axis;
        (a.x - axis[0]).abs() < 1e-9 && (a.y - axis[1]).abs() < 1e-9 && (a.z - axis[2]).abs() < 1e-9
    };
    let ok = base_joints == 3
        && js[0].kind == JointKind::Prismatic
        && along(0, [1.0, 0.0, 0.0])
        && js[1].kind == JointKind::Prismatic
        && along(1, [0.0, 1.0, 0.0])
        && js[2].kind.is_rotational()
        && along(2, [0.0, 0.0, 1.0])
        && js[..3].iter().all(|j| j.origin.rot == identity);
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
        .expect("the arm base is on the whole-body chain");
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
        footprint: m.footprint.clone(),
        mount,
        model,
    })
}
