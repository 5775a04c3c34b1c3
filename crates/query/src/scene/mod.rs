//! Scenes: the robot's start pose, the obstacles, the object with its pick and place poses and
//! its grasp set. The TOML form is documented field by field in `docs/scene-format.md`.
//!
//! World frame: z up, the floor at z = 0. Lengths in metres, angles in radians; `rpy` is URDF's
//! `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.

use std::path::Path;
use std::sync::Arc;

use nalgebra::{Isometry3, Unit, UnitQuaternion, Vector2, Vector3};

use crate::error::{Error, SceneError};
use crate::geometry::{BasePose, Obb};
use crate::map::OccupancyMap;

mod file;
pub mod mesh;

pub use mesh::MeshObstacle;

/// A scene to plan in.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The robot's start pose.
    pub start: BasePose,
    /// Obstacles (tables, shelves, walls, posts).
    pub obstacles: Vec<Obstacle>,
    /// The object to move.
    pub object: Object,
    /// Where the hand may hold the object.
    pub grasps: GraspSet,
    /// Margins and base tolerance this scene asks for, over the planner's options.
    pub safety: SceneSafety,
    /// The occupancy map of the floor, if the scene names one (`map`): its occupied cells (and
    /// unknown ones, unless it says otherwise) are obstacles for the footprint and the drive.
    /// Shared, so that scenes on one map hold it once ([`Scene::with_map`]).
    pub map: Option<std::sync::Arc<crate::map::OccupancyMap>>,
    /// What the distance term of the ranking measures (`rank_by`).
    pub rank_by: RankBy,
}

/// What the distance term of a query's ranking measures (a scene's `rank_by`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RankBy {
    /// `"straight"`: candidates are checked in the order of their scores by the straight-line
    /// distance (from the start; a place pose's from its pick pose), and the `top_k` found are
    /// ordered by their totals with their drive lengths. The paper's ranking.
    #[default]
    Straight,
    /// `"path"`: by the drive length itself, exactly: every answer's score counts its drive, and
    /// no candidate the search passed over has a lower one. Each candidate checked then costs a
    /// drive search; worth it where the drive goes round walls (a map).
    Path,
}

/// The margins and the base tolerance a scene asks for (its `[margins]` and `[base_tolerance]`
/// tables): each one given overrides the planner's option of the same name
/// ([`QueryOptions`](crate::QueryOptions)) for this scene; `None` keeps the option.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SceneSafety {
    /// Clearance (m) of the footprint from the obstacles (`margins.footprint`).
    pub footprint_margin: Option<f64>,
    /// Clearance (m) of the arm's links from the obstacles (`margins.arm`).
    pub arm_margin: Option<f64>,
    /// Clearance (m) of the gripper from the obstacles but the support (`margins.gripper`).
    pub gripper_margin: Option<f64>,
    /// The base error to tolerate (`base_tolerance.xy` in m, `base_tolerance.yaw_deg` in degrees).
    pub base_tolerance: Option<crate::BaseTolerance>,
}

/// A named obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Name, used in reasons and reports.
    pub name: String,
    /// Shape and placement.
    pub shape: ObstacleShape,
}

/// The solid shape of an obstacle, world frame.
#[derive(Clone, Debug, PartialEq)]
pub enum ObstacleShape {
    /// A box turned about the world z axis.
    Box {
        /// Centre (m).
        center: [f64; 3],
        /// Full extents along the box's own x, y, z (m).
        size: [f64; 3],
        /// Rotation about the world z axis (rad).
        yaw: f64,
    },
    /// A cylinder with a vertical axis.
    Cylinder {
        /// Centre (m), half-way up the axis.
        center: [f64; 3],
        /// Radius (m).
        radius: f64,
        /// Height along z (m).
        height: f64,
    },
    /// A mesh (`mesh = "table.stl"`), as its convex pieces.
    Mesh(MeshObstacle),
}

/// One convex part of an obstacle, as the 3-D checks take it: a box (a box obstacle, or a
/// cylinder's bounding box), or a convex piece of a mesh.
pub(crate) enum Part<'a> {
    Box(Obb),
    Hull(&'a graspmap_geometry::Collider),
}

impl ObstacleShape {
    /// Lowest and highest z (m).
    pub fn z_range(&self) -> (f64, f64) {
        match self {
            ObstacleShape::Box { center, size, .. } => {
                (center[2] - 0.5 * size[2], center[2] + 0.5 * size[2])
            }
            ObstacleShape::Cylinder { center, height, .. } => {
                (center[2] - 0.5 * height, center[2] + 0.5 * height)
            }
            ObstacleShape::Mesh(m) => m.z_range(),
        }
    }

    /// The convex parts the 3-D checks take (the arm, the gripper): the box itself, a
    /// cylinder's [`bounding_box`](ObstacleShape::bounding_box), or each piece of a mesh.
    pub(crate) fn parts(&self) -> impl Iterator<Item = Part<'_>> {
        let (boxed, pieces) = match self {
            ObstacleShape::Mesh(m) => (None, m.pieces()),
            _ => (Some(Part::Box(self.bounding_box())), &[][..]),
        };
        boxed
            .into_iter()
            .chain(pieces.iter().map(|p| Part::Hull(&p.collider)))
    }

    /// The part of the shape that reaches below height `z` (m): the shape itself, or the
    /// pieces of a mesh that do; `None` when nothing does. What of it stands in the base's band.
    pub(crate) fn below(&self, z: f64) -> Option<ObstacleShape> {
        match self {
            ObstacleShape::Mesh(m) => m.below(z).map(ObstacleShape::Mesh),
            _ => (self.z_range().0 < z).then(|| self.clone()),
        }
    }

    /// The top (m) of the shape where an object whose lowest point is `bottom` (m) and whose
    /// centre is `c` (world x-y) rests on it: within `tolerance` of its top, over its outline.
    pub(crate) fn rest_top(&self, bottom: f64, c: Vector2<f64>, tolerance: f64) -> Option<f64> {
        match self {
            ObstacleShape::Mesh(m) => m.rest_top(bottom, c, tolerance),
            _ => {
                let (_, top) = self.z_range();
                ((top - bottom).abs() <= tolerance && self.plan_point_distance(c) == 0.0)
                    .then_some(top)
            }
        }
    }

    /// The box, or the smallest vertical-axis box around the cylinder (3-D checks treat a
    /// cylinder as this box: conservative by at most `(√2 − 1) · radius` at the corners), or the
    /// world-aligned box around a mesh.
    pub fn bounding_box(&self) -> Obb {
        match *self {
            ObstacleShape::Mesh(ref m) => m.bounding_box(),
            ObstacleShape::Box { center, size, yaw } => Obb {
                centre: Vector3::from(center),
                rot: nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), yaw).into_inner(),
                half: Vector3::from(size) * 0.5,
            },
            ObstacleShape::Cylinder {
                center,
                radius,
                height,
            } => Obb {
                centre: Vector3::from(center),
                rot: nalgebra::Matrix3::identity(),
                half: Vector3::new(radius, radius, 0.5 * height),
            },
        }
    }

    /// Distance (m) in the floor plane from the shape's outline to convex polygon `poly` (world
    /// x-y); 0 when they overlap. Exact for boxes and cylinders; for a mesh, its pieces' shadows.
    pub fn plan_distance(&self, poly: &[Vector2<f64>]) -> f64 {
        match *self {
            ObstacleShape::Mesh(ref m) => m.plan_distance(poly),
            ObstacleShape::Box { center, size, yaw } => {
                let (s, c) = yaw.sin_cos();
                let (hx, hy) = (0.5 * size[0], 0.5 * size[1]);
                let corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)].map(|(x, y)| {
                    Vector2::new(center[0] + c * x - s * y, center[1] + s * x + c * y)
                });
                crate::geometry::convex_distance(poly, &corners)
            }
            ObstacleShape::Cylinder { center, radius, .. } => {
                crate::geometry::polygon_disc_distance(
                    poly,
                    Vector2::new(center[0], center[1]),
                    radius,
                )
            }
        }
    }

    /// Distance (m) in the floor plane from point `p` to the shape's outline; 0 inside.
    pub fn plan_point_distance(&self, p: Vector2<f64>) -> f64 {
        match *self {
            ObstacleShape::Mesh(ref m) => m.plan_point_distance(p),
            ObstacleShape::Box { center, size, yaw } => {
                let (s, c) = yaw.sin_cos();
                let d = p - Vector2::new(center[0], center[1]);
                let local = Vector2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
                let ex = (local.x.abs() - 0.5 * size[0]).max(0.0);
                let ey = (local.y.abs() - 0.5 * size[1]).max(0.0);
                (ex * ex + ey * ey).sqrt()
            }
            ObstacleShape::Cylinder { center, radius, .. } => {
                ((p - Vector2::new(center[0], center[1])).norm() - radius).max(0.0)
            }
        }
    }
}

/// The object: a box with its frame at its centre.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Name.
    pub name: String,
    /// Full extents along the object's own x, y, z (m).
    pub size: [f64; 3],
    /// The object frame in the world where it is picked.
    pub pick: Isometry3<f64>,
    /// The object frame in the world where it is placed; `None` for a pick-only query.
    pub place: Option<Isometry3<f64>>,
}

impl Object {
    /// The object's box at `pose`.
    pub fn obb(&self, pose: &Isometry3<f64>) -> Obb {
        Obb::placed(
            pose,
            &Obb {
                centre: Vector3::zeros(),
                rot: nalgebra::Matrix3::identity(),
                half: Vector3::from(self.size) * 0.5,
            },
        )
    }
}

/// One grasp of the grasp set: a TCP pose in the object frame, optionally free to turn.
#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    /// The TCP frame in the object frame.
    pub pose: Isometry3<f64>,
    /// An axis of the object frame (through its origin) the grasp may turn about, and the step
    /// (rad) over a full turn; `None` for a fixed grasp.
    pub free: Option<(Unit<Vector3<f64>>, f64)>,
}

/// A concrete grasp: one turn of one [`Grasp`].
#[derive(Clone, Debug, PartialEq)]
pub struct GraspInstance {
    /// Index into [`GraspSet::grasps`].
    pub source: usize,
    /// The turn about the free axis (rad); 0 for a fixed grasp.
    pub turn: f64,
    /// The TCP frame in the object frame.
    pub pose: Isometry3<f64>,
}

/// The grasp set of the object.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct GraspSet {
    /// The grasps, in the scene's order.
    pub grasps: Vec<Grasp>,
}

impl GraspSet {
    /// Every concrete grasp: each fixed grasp once, each free grasp at `turn = i · step` for
    /// `i = 0 … ⌈2π/step⌉ − 1`, turned about its axis through the object origin:
    /// `pose(turn) = Rot(axis, turn) · pose`.
    pub fn instances(&self) -> Vec<GraspInstance> {
        let mut out = Vec::new();
        for (source, g) in self.grasps.iter().enumerate() {
            match g.free {
                None => out.push(GraspInstance {
                    source,
                    turn: 0.0,
                    pose: g.pose,
                }),
                Some((axis, step)) => {
                    let n = ((std::f64::consts::TAU / step) - 1e-9).ceil().max(1.0) as usize;
                    for i in 0..n {
                        let turn = i as f64 * step;
                        let rot = UnitQuaternion::from_axis_angle(&axis, turn);
                        out.push(GraspInstance {
                            source,
                            turn,
                            pose: Isometry3::from_parts(Default::default(), rot) * g.pose,
                        });
                    }
                }
            }
        }
        out
    }
}

/// The largest coordinate or extent (m) a scene may hold. Far beyond any room, it keeps the
/// drive grid's and the search's arithmetic finite.
pub const MAX_LENGTH: f64 = 10_000.0;

/// The smallest turn step (deg) of a free grasp: 3,600 concrete grasps per full turn.
pub const MIN_STEP_DEG: f64 = 0.1;

impl Scene {
    /// Reads and checks a scene file: TOML, or JSON when the name ends in `.json` (the same
    /// fields, [`Scene::from_json_str`]).
    ///
    /// # Errors
    ///
    /// An [`Error`] of kind [`ErrorKind::Scene`](crate::ErrorKind::Scene) when the file cannot be
    /// read, for TOML syntax, a missing or unknown field or a wrong type, and for a value out of
    /// its range; each names the file and the field.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Scene, Error> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        Ok(if json {
            Scene::parse_json(&text, Some(path.to_path_buf()))?
        } else {
            Scene::parse(&text, Some(path.to_path_buf()))?
        })
    }

    /// The scene on `map`, instead of the map it names if any: a planner that answers many
    /// scenes on one map reads it, and builds its distance field, once
    /// ([`OccupancyMap::load`]).
    ///
    /// # Errors
    ///
    /// An [`Error`] of kind [`ErrorKind::Scene`](crate::ErrorKind::Scene) when the map does not
    /// cover the scene's start.
    pub fn with_map(mut self, map: Arc<OccupancyMap>) -> Result<Scene, Error> {
        if map.cell_at(self.start.x, self.start.y).is_none() {
            return Err(SceneError::Invalid {
                path: map.source().map(Path::to_path_buf),
                field: "map".into(),
                problem: format!(
                    "the map does not cover the start ({}, {})",
                    self.start.x, self.start.y
                ),
            }
            .into());
        }
        self.map = Some(map);
        Ok(self)
    }

    /// Parses and checks a scene from TOML text (see [`Scene::from_file`]).
    ///
    /// ```
    /// let scene = graspmap_query::Scene::from_toml_str(r#"
    ///     [start]
    ///     x = 0.0
    ///     y = 0.0
    ///     [object]
    ///     name = "block"
    ///     size = [0.05, 0.05, 0.12]
    ///     pick = { xyz = [1.0, 0.0, 0.78] }
    ///     [[grasps]]
    ///     rpy = [3.14159265, 0.0, 0.0]
    ///     free_axis = [0.0, 0.0, 1.0]
    ///     step_deg = 30.0
    /// "#).unwrap();
    /// assert_eq!(scene.grasps.instances().len(), 12);
    /// ```
    ///
    /// # Errors
    ///
    /// As [`Scene::from_file`], without a path.
    pub fn from_toml_str(text: &str) -> Result<Scene, Error> {
        Ok(Scene::parse(text, None)?)
    }

    /// Parses and checks a scene from JSON text: the fields, types and checks of the TOML form
    /// (`docs/scene-format.md`), as a JSON object (`{"start": {"x": 0.0, "y": 0.0}, ...}`).
    ///
    /// ```
    /// use graspmap_query::{ErrorKind, Scene};
    /// let scene = Scene::from_json_str(r#"{
    ///     "start": {"x": 0.0, "y": 0.0},
    ///     "object": {"name": "block", "size": [0.05, 0.05, 0.12], "pick": {"xyz": [1.0, 0.0, 0.78]}},
    ///     "grasps": [{"rpy": [3.14159265, 0.0, 0.0], "free_axis": [0.0, 0.0, 1.0], "step_deg": 30.0}]
    /// }"#)?;
    /// assert_eq!(scene.grasps.instances().len(), 12);
    /// // A bad field is named by its path, as in a TOML scene.
    /// let err = Scene::from_json_str(r#"{"start": {"x": 0.0}}"#).unwrap_err();
    /// assert_eq!(err.kind(), ErrorKind::Scene);
    /// assert_eq!(err.to_string(), "<scene>: start: missing field `y` at line 1 column 20");
    /// # Ok::<(), graspmap_query::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As [`Scene::from_file`], without a path: JSON syntax, a missing or unknown field or a
    /// wrong type (naming the field's path, `obstacles[0].size`), a value out of its range.
    pub fn from_json_str(text: &str) -> Result<Scene, Error> {
        Ok(Scene::parse_json(text, None)?)
    }

    /// Checks a scene given as a JSON value (see [`Scene::from_json_str`]): what a program that
    /// builds its scenes as data, or a binding that converts its own dictionaries, hands over.
    ///
    /// ```
    /// use graspmap_query::Scene;
    /// let value = serde_json::json!({
    ///     "start": {"x": 0.0, "y": 0.0, "yaw": 0.5},
    ///     "obstacles": [{"name": "table", "center": [1.0, 0.0, 0.36], "size": [0.8, 0.8, 0.72]}],
    ///     "object": {"name": "block", "size": [0.05, 0.05, 0.12], "pick": {"xyz": [1.0, 0.0, 0.78]}},
    ///     "grasps": [{"rpy": [3.14159265, 0.0, 0.0]}]
    /// });
    /// let scene = Scene::from_json_value(value.clone())?;
    /// assert_eq!(scene.start.yaw, 0.5);
    /// assert_eq!(scene.obstacles[0].name, "table");
    /// let mut bad = value;
    /// bad["obstacles"][0]["size"][1] = serde_json::json!(-0.8);
    /// let err = Scene::from_json_value(bad).unwrap_err();
    /// assert_eq!(err.field(), Some("obstacles[0].size"));
    /// # Ok::<(), graspmap_query::Error>(())
    /// ```
    ///
    /// # Errors
    ///
    /// As [`Scene::from_json_str`].
    pub fn from_json_value(value: serde_json::Value) -> Result<Scene, Error> {
        Ok(Scene::parse_value(value)?)
    }

    /// The obstacle the object rests on at `pose`: the highest obstacle whose top lies within
    /// `tolerance` (m) of the object's lowest point and whose outline contains the object's
    /// centre in the floor plane. `None` when the object stands on the floor or floats.
    pub fn support_of(&self, pose: &Isometry3<f64>, tolerance: f64) -> Option<usize> {
        let bottom = self.object.obb(pose).lowest_z();
        let c = Vector2::new(pose.translation.x, pose.translation.y);
        let mut best: Option<(usize, f64)> = None;
        for (i, o) in self.obstacles.iter().enumerate() {
            if let Some(top) = o.shape.rest_top(bottom, c, tolerance)
                && best.is_none_or(|(_, t)| top > t)
            {
                best = Some((i, top));
            }
        }
        best.map(|(i, _)| i)
    }
}
