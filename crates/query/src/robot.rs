//! The mobile robot as the query sees it: the arm mount on the base, the base footprint and the
//! gripper's collision boxes, read from a robot directory's `robot.toml` (`docs/robot-format.md`,
//! sections `[mobile]` and `[gripper]`).

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Vector2, Vector3};
use serde::Deserialize;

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

/// What the query needs to know about a mobile manipulator.
#[derive(Clone, Debug)]
pub struct MobileRobot {
    /// Robot name (`robot.toml` `name`); the table's `graspmap.robot` must match it.
    pub name: String,
    /// The robot directory.
    pub dir: PathBuf,
    /// The base footprint, a convex polygon in the base frame (m), counter-clockwise.
    pub footprint: Vec<Vector2<f64>>,
    /// The arm base frame in the mobile base frame. Its rotation is a turn about z only.
    pub mount: Isometry3<f64>,
    /// Height of the base body (m): the footprint is swept from the floor up to this height,
    /// taken as the height of the arm mount.
    pub base_height: f64,
    /// The gripper's boxes in the TCP frame; empty when `robot.toml` has no `[gripper]`.
    pub gripper: Vec<GripperBox>,
    /// The arm model and robot files (the `kinematics` feature).
    #[cfg(feature = "kinematics")]
    pub kinematics: graspmap_kinematics::Robot,
}

#[derive(Deserialize)]
struct RobotFile {
    name: String,
    mobile: Option<MobileFile>,
    #[serde(default)]
    gripper: Option<GripperFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MobileFile {
    #[allow(dead_code)]
    root_link: String,
    #[allow(dead_code)]
    base_link: String,
    footprint: Vec<[f64; 2]>,
    mount: MountFile,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MountFile {
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GripperFile {
    boxes: Vec<GripperBoxFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GripperBoxFile {
    name: String,
    center: [f64; 3],
    size: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
}

impl MobileRobot {
    /// Reads `dir/robot.toml` (and, with the `kinematics` feature, the arm model from its URDF).
    ///
    /// # Errors
    ///
    /// An [`Error`] of kind [`ErrorKind::Robot`](crate::ErrorKind::Robot) naming the file and
    /// field: no `[mobile]` section, a footprint that is not a convex polygon of at least three
    /// vertices, a mount that tilts the arm base, a gripper box with a non-positive size.
    pub fn from_dir(dir: impl AsRef<Path>) -> Result<MobileRobot, Error> {
        Ok(Self::read(dir.as_ref())?)
    }

    fn read(dir: &Path) -> Result<MobileRobot, RobotError> {
        let path = dir.join("robot.toml");
        let text = std::fs::read_to_string(&path).map_err(|source| RobotError::Io {
            path: path.clone(),
            source,
        })?;
        let file: RobotFile = toml::from_str(&text).map_err(|e| RobotError::Parse {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let invalid = |field: &str, problem: &str| RobotError::Invalid {
            path: path.clone(),
            field: field.to_string(),
            problem: problem.to_string(),
        };
        let mobile = file.mobile.ok_or_else(|| {
            invalid(
                "mobile",
                "missing: base-pose selection needs a mobile robot (footprint and mount)",
            )
        })?;
        let mut footprint: Vec<Vector2<f64>> = mobile
            .footprint
            .iter()
            .map(|p| Vector2::new(p[0], p[1]))
            .collect();
        if footprint.len() < 3
            || footprint
                .iter()
                .any(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(invalid(
                "mobile.footprint",
                "needs at least three finite [x, y] vertices",
            ));
        }
        let n = footprint.len();
        let area: f64 = (0..n)
            .map(|i| footprint[i].perp(&footprint[(i + 1) % n]))
            .sum::<f64>()
            * 0.5;
        if area.abs() < 1e-9 {
            return Err(invalid("mobile.footprint", "has zero area"));
        }
        if area < 0.0 {
            footprint.reverse();
        }
        for i in 0..n {
            let (a, b, c) = (footprint[i], footprint[(i + 1) % n], footprint[(i + 2) % n]);
            if (b - a).perp(&(c - b)) < -1e-12 {
                return Err(invalid("mobile.footprint", "is not convex"));
            }
        }
        let m = &mobile.mount;
        if m.xyz.iter().chain(&m.rpy).any(|v| !v.is_finite()) {
            return Err(invalid("mobile.mount", "must be finite numbers"));
        }
        let tilt = rpy_rotation(m.rpy) * Vector3::z();
        if (tilt - Vector3::z()).norm() > 1e-9 {
            return Err(invalid(
                "mobile.mount.rpy",
                "tilts the arm base: the tables assume its z axis is vertical (roll = pitch = 0)",
            ));
        }
        if m.xyz[2] <= 0.0 {
            return Err(invalid(
                "mobile.mount.xyz",
                "the arm base must be above the floor (z > 0)",
            ));
        }
        let mut gripper = Vec::new();
        for (i, b) in file.gripper.iter().flat_map(|g| &g.boxes).enumerate() {
            let field = format!("gripper.boxes[{i}]");
            if b.center.iter().chain(&b.rpy).any(|v| !v.is_finite()) {
                return Err(invalid(&field, "must be finite numbers"));
            }
            if !b.size.iter().all(|&s| s.is_finite() && s > 0.0) {
                return Err(invalid(&format!("{field}.size"), "must be positive"));
            }
            gripper.push(GripperBox {
                name: b.name.clone(),
                obb: Obb {
                    centre: Vector3::from(b.center),
                    rot: rpy_rotation(b.rpy).into_inner(),
                    half: Vector3::from(b.size) * 0.5,
                },
            });
        }
        #[cfg(feature = "kinematics")]
        let kinematics = graspmap_kinematics::Robot::from_dir(dir)?;
        Ok(MobileRobot {
            name: file.name,
            dir: dir.to_path_buf(),
            footprint,
            mount: xyz_rpy(m.xyz, m.rpy),
            base_height: m.xyz[2],
            gripper,
            #[cfg(feature = "kinematics")]
            kinematics,
        })
    }

    /// The arm base height above the floor (m).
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
