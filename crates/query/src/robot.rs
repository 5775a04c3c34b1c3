//! The mobile robot as the query sees it: the arm mount on the base, the base footprint and the
//! gripper's collision boxes, taken from a robot directory's `robot.toml` as `graspmap-robot` reads
//! and checks it (`docs/robot-format.md`, sections `[mobile]` and `[gripper]`).

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Vector2, Vector3};

use crate::error::{Error, RobotError};
use crate::geometry::{Obb, rpy_rotation, xyz_rpy};

/// A collision box of the gripper, in the TCP frame.
#[derive(Clone, Debug, PartialEq)]
pub struct GripperBox {
    /// Name, used in reasons.
    pub name: String,
    /// The box in the TCP frame.
    pub obb: Obb,
}

/// Where a robot's footprint came from.
#[derive(Clone, Debug, PartialEq)]
pub enum FootprintSource {
    /// `robot.toml`'s `footprint` polygon.
    Polygon,
    /// `robot.toml`'s `robot_radius` (m), as its circumscribed 32-gon.
    Radius(f64),
    /// Neither given: derived from the collision geometry of these links (those that move with
    /// the base and not with the arm) projected onto the floor (the `kinematics` feature).
    Collision {
        /// The links.
        links: Vec<String>,
    },
}

/// A torso lift the query chooses: the prismatic joint between the base and the arm base that
/// moves the arm base straight up, which `robot.toml`'s `fixed_joints` leaves free
/// (`docs/robot-format.md`, `[mobile]`; the `kinematics` feature). A *lift* (m) is how far the
/// arm base stands above its lowest, where [`MobileRobot::mount`] puts it.
#[derive(Clone, Debug, PartialEq)]
pub struct TorsoLift {
    /// The joint's name in the URDF.
    pub joint: String,
    /// The joint's value (m) with the arm base at its lowest: one end of its limits.
    pub lowest: f64,
    /// The joint's value (m) with the arm base at its highest: the other end.
    pub highest: f64,
    /// How far (m) the arm base rises from the one to the other.
    pub travel: f64,
}

impl TorsoLift {
    /// The joint's value (m) that lifts the arm base `lift` (m) above its lowest.
    ///
    /// ```
    /// let t = graspmap_query::TorsoLift {
    ///     joint: "torso_lift_joint".into(), lowest: 0.0, highest: 0.31, travel: 0.31,
    /// };
    /// assert!((t.value(0.1) - 0.1).abs() < 1e-15 && (t.lift(0.31) - 0.31).abs() < 1e-15);
    /// ```
    pub fn value(&self, lift: f64) -> f64 {
        self.lowest + (self.highest - self.lowest) * (lift / self.travel)
    }

    /// The lift (m) of the arm base above its lowest at the joint's value `value` (m).
    pub fn lift(&self, value: f64) -> f64 {
        (value - self.lowest) / (self.highest - self.lowest) * self.travel
    }
}

/// What the query needs to know about a mobile manipulator.
#[derive(Clone, Debug)]
pub struct MobileRobot {
    /// Robot name (`robot.toml` `name`); the table's `graspmap.robot` must match it.
    pub name: String,
    /// The arm's name (`robot.toml`'s `arm` or `[arms.NAME]`; `"arm"` when the file names none).
    pub arm: String,
    /// The names of all the robot's arms, the top-level one of `robot.toml` first.
    pub arms: Vec<String>,
    /// The SHA-256 (lowercase hex) of the arm's settings text, which its tables'
    /// `robot_toml_sha256` give: how a table is matched to its arm.
    pub settings_sha256: String,
    /// The robot directory.
    pub dir: PathBuf,
    /// The base footprint, a convex polygon in the base frame (m), counter-clockwise.
    pub footprint: Vec<Vector2<f64>>,
    /// Where the footprint came from: `robot.toml`, or the base's collision geometry.
    pub footprint_source: FootprintSource,
    /// The arm base frame in the mobile base frame, with a [`torso`](MobileRobot::torso) at its
    /// lowest. Its rotation is a turn about z only.
    pub mount: Isometry3<f64>,
    /// The torso lift the query chooses, if the robot has one (the `kinematics` feature: without
    /// it the mount is taken as fixed).
    pub torso: Option<TorsoLift>,
    /// Height of the base body (m): the footprint is swept from the floor up to this height,
    /// taken as the height of the arm mount.
    pub base_height: f64,
    /// The gripper's boxes in the TCP frame; empty when `robot.toml` has no `[gripper]`.
    pub gripper: Vec<GripperBox>,
    /// The arm model and robot files (the `kinematics` feature): [`MobileRobot::kinematics`].
    #[cfg(feature = "kinematics")]
    pub(crate) kinematics: graspmap_robot::Robot,
}

impl MobileRobot {
    /// Reads the robot directory `dir` through [`graspmap_robot::RobotDescription`] (which checks
    /// `robot.toml` whole, the footprint's convexity and the mount among it) and, with the
    /// `kinematics` feature, loads the arm model from its URDF ([`graspmap_robot::Robot`]).
    ///
    /// # Errors
    ///
    /// An [`Error`] of kind [`ErrorKind::Robot`](crate::ErrorKind::Robot) naming the file and
    /// field: a directory that does not load (`graspmap-robot`'s checks: a footprint that is not
    /// a convex polygon, a mount that tilts the arm base, a gripper box with a non-positive size,
    /// a URDF that does not give the chain, ...), or no `[mobile]` section.
    pub fn from_dir(dir: impl AsRef<Path>) -> Result<MobileRobot, Error> {
        Ok(Self::read(dir.as_ref(), None)?)
    }

    /// The arm `arm` of the robot in `dir`, by its name in `robot.toml` (the top-level `arm`, or
    /// `[arms.NAME]`: `docs/robot-format.md`), as [`MobileRobot::from_dir`] reads the top-level
    /// one. Each arm plans on its own table.
    ///
    /// # Errors
    ///
    /// As [`MobileRobot::from_dir`], and an [`Error`] of kind
    /// [`ErrorKind::Robot`](crate::ErrorKind::Robot) naming `arms` for an arm the file does not
    /// have.
    pub fn from_dir_arm(dir: impl AsRef<Path>, arm: &str) -> Result<MobileRobot, Error> {
        Ok(Self::read(dir.as_ref(), Some(arm))?)
    }

    /// Every arm of the robot in `dir`, the top-level one of `robot.toml` first (one for a robot
    /// without `[arms.NAME]`).
    ///
    /// # Errors
    ///
    /// As [`MobileRobot::from_dir_arm`].
    pub fn all_arms(dir: impl AsRef<Path>) -> Result<Vec<MobileRobot>, Error> {
        let first = Self::read(dir.as_ref(), None)?;
        let mut out = Vec::with_capacity(first.arms.len());
        for name in first.arms.iter().skip(1) {
            out.push(Self::read(dir.as_ref(), Some(name))?);
        }
        out.insert(0, first);
        Ok(out)
    }

    fn read(dir: &Path, arm: Option<&str>) -> Result<MobileRobot, RobotError> {
        let file = graspmap_robot::RobotDescription::from_dir(dir)?;
        // The file's top-level arm first.
        let arms = file.config.arm_names();
        let description = match arm {
            Some(arm) => file.with_arm(arm)?,
            None => file,
        };
        let config = &description.config;
        let arm = config.arm_name().to_owned();
        let settings_sha256 = graspmap_table::sha256_hex(description.toml_text.as_bytes());
        if config.mobile.is_none() {
            return Err(RobotError::Invalid {
                path: description.toml_path.clone(),
                field: "mobile".to_string(),
                problem: "missing: base-pose selection needs a mobile robot (footprint and mount)"
                    .to_string(),
            });
        }
        let gripper = config
            .gripper
            .iter()
            .flat_map(|g| &g.boxes)
            .map(|b| GripperBox {
                name: b.name.clone(),
                obb: Obb {
                    centre: Vector3::from(b.center),
                    rot: rpy_rotation(b.rpy).into_inner(),
                    half: Vector3::from(b.size) * 0.5,
                },
            })
            .collect();
        let (name, dir) = (config.name.clone(), description.dir.clone());
        // With the kinematics, the URDF fills in what robot.toml leaves to it (the mount, a
        // footprint from the collision geometry); without, robot.toml must give them.
        #[cfg(feature = "kinematics")]
        let (kinematics, footprint, mount, footprint_source, torso) = {
            let robot = graspmap_robot::Robot::from_description(description)?;
            let base = robot.mobile.as_ref().expect("[mobile] loads a mobile base");
            let m = robot.config.mobile.as_ref().expect("[mobile] is present");
            let source = match &base.footprint_source {
                graspmap_robot::FootprintSource::Polygon => FootprintSource::Polygon,
                graspmap_robot::FootprintSource::Radius(r) => FootprintSource::Radius(*r),
                graspmap_robot::FootprintSource::Collision { links } => {
                    FootprintSource::Collision {
                        links: links.clone(),
                    }
                }
            };
            let mount = m.mount.expect("filled in when the robot is loaded");
            let footprint = base.footprint.clone();
            let torso = base.torso.as_ref().map(|t| TorsoLift {
                joint: t.joint.clone(),
                lowest: t.lowest,
                highest: t.highest,
                travel: t.travel,
            });
            (robot, footprint, mount, source, torso)
        };
        #[cfg(not(feature = "kinematics"))]
        let (footprint, mount, footprint_source, torso) = {
            let mobile = config.mobile.as_ref().expect("checked above");
            let path = &description.toml_path;
            let needs = |field: &str, what: &str| RobotError::Invalid {
                path: path.clone(),
                field: field.to_string(),
                problem: format!(
                    "missing: without the `kinematics` feature the query cannot take {what} \
                     from the URDF"
                ),
            };
            if mobile.footprint.is_empty() {
                return Err(needs("mobile.footprint", "the footprint"));
            }
            let mount = mobile
                .mount
                .ok_or_else(|| needs("mobile.mount", "the mount"))?;
            let source = match mobile.robot_radius {
                Some(r) => FootprintSource::Radius(r),
                None => FootprintSource::Polygon,
            };
            (mobile.footprint.clone(), mount, source, None)
        };
        let robot = MobileRobot {
            name,
            arm,
            arms,
            settings_sha256,
            dir,
            footprint: footprint.iter().map(|p| Vector2::new(p[0], p[1])).collect(),
            footprint_source,
            mount: xyz_rpy(mount.xyz, mount.rpy),
            torso,
            base_height: mount.xyz[2],
            gripper,
            #[cfg(feature = "kinematics")]
            kinematics,
        };
        Ok(robot)
    }

    /// The arm's joint names in the order of `q`: the URDF's names (the `kinematics` feature).
    #[cfg(feature = "kinematics")]
    pub fn joint_names(&self) -> Vec<&str> {
        self.kinematics
            .arm
            .joints()
            .iter()
            .map(|j| j.name.as_str())
            .collect()
    }

    /// The arm's joint limits `(lower, upper)` in the order of `q` (rad or m; ±∞ for a
    /// continuous joint; the `kinematics` feature).
    #[cfg(feature = "kinematics")]
    pub fn joint_limits(&self) -> Vec<(f64, f64)> {
        self.kinematics
            .arm
            .joints()
            .iter()
            .map(|j| (j.lower, j.upper))
            .collect()
    }

    /// The number of the arm's joints, the length of every `q` (the `kinematics` feature).
    #[cfg(feature = "kinematics")]
    pub fn dof(&self) -> usize {
        self.kinematics.arm.dof()
    }

    /// The arm's rotational symmetry, to load its table with ([`TableIndex::load`]): a first
    /// joint revolute or continuous about the arm base z axis (within 1e-9) over at least 2π
    /// gives [`Symmetry::FirstJointAboutZ`], anything else [`Symmetry::None`] (the `kinematics`
    /// feature).
    ///
    /// [`TableIndex::load`]: crate::TableIndex::load
    /// [`Symmetry::FirstJointAboutZ`]: crate::Symmetry::FirstJointAboutZ
    /// [`Symmetry::None`]: crate::Symmetry::None
    #[cfg(feature = "kinematics")]
    pub fn symmetry(&self) -> crate::Symmetry {
        crate::Symmetry::detect(&self.kinematics.arm)
    }

    /// The arm model and the robot's files as `graspmap-robot` loaded them (the `kinematics`
    /// feature), exposed on purpose for tools that check answers independently (forward
    /// kinematics of a returned `q`, collision checks of their own). Planning needs none of it;
    /// its types are those of `graspmap-robot` and `graspmap-kinematics`, which may change
    /// between releases where this crate's own API does not.
    #[cfg(feature = "kinematics")]
    pub fn kinematics(&self) -> &graspmap_robot::Robot {
        &self.kinematics
    }

    /// The arm base height above the floor (m), with a torso at its lowest.
    pub fn arm_base_height(&self) -> f64 {
        self.mount.translation.z
    }

    /// The mount's turn about z (rad).
    pub fn mount_yaw(&self) -> f64 {
        let r: Matrix3<f64> = self.mount.rotation.to_rotation_matrix().into_inner();
        r[(1, 0)].atan2(r[(0, 0)])
    }

    /// Radius (m) of the smallest disc about the base origin that holds the footprint.
    pub fn circumscribed_radius(&self) -> f64 {
        self.footprint.iter().map(|p| p.norm()).fold(0.0, f64::max)
    }

    /// The footprint at `base` in world coordinates, grown by `margin` (m) along each vertex's
    /// outward bisector (a convex polygon that holds every point within `margin` of the
    /// footprint's edges).
    pub fn footprint_at(&self, base: &crate::BasePose, margin: f64) -> Vec<Vector2<f64>> {
        let n = self.footprint.len();
        (0..n)
            .map(|i| {
                let p = self.footprint[i];
                let grown = if margin > 0.0 {
                    let prev = self.footprint[(i + n - 1) % n];
                    let next = self.footprint[(i + 1) % n];
                    let n1 = outward_normal(prev, p);
                    let n2 = outward_normal(p, next);
                    let bis = n1 + n2;
                    let cos_half = (bis.norm() * 0.5).max(1e-6);
                    p + bis.normalize() * (margin / cos_half)
                } else {
                    p
                };
                base.to_world(grown)
            })
            .collect()
    }
}

/// The outward unit normal of edge `a → b` of a counter-clockwise polygon.
fn outward_normal(a: Vector2<f64>, b: Vector2<f64>) -> Vector2<f64> {
    let e = (b - a).normalize();
    Vector2::new(e.y, -e.x)
}
