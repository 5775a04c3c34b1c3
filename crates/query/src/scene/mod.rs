//! Scenes: the robot's start pose, the obstacles, the object with its pick and place poses and
//! its grasp set. The TOML form is documented field by field in `docs/scene-format.md`.
//!
//! World frame: z up, the floor at z = 0. Lengths in metres, angles in radians; `rpy` is URDF's
//! `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Isometry3, Unit, UnitQuaternion, Vector2, Vector3};
use serde::Deserialize;

use crate::error::{Error, SceneError};
use crate::geometry::{BasePose, Obb, xyz_rpy};
use crate::map::{OccupancyMap, UnknownCells};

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
    pub(crate) fn parts(&self) -> Vec<Part<'_>> {
        match self {
            ObstacleShape::Mesh(m) => m.pieces().iter().map(|p| Part::Hull(&p.collider)).collect(),
            _ => vec![Part::Box(self.bounding_box())],
        }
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

// ---- The TOML form ----------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    start: StartFile,
    #[serde(default)]
    obstacles: Vec<ObstacleFile>,
    object: ObjectFile,
    grasps: Vec<GraspFile>,
    #[serde(default)]
    margins: Option<MarginsFile>,
    #[serde(default)]
    base_tolerance: Option<ToleranceFile>,
    #[serde(default)]
    map: Option<MapFile>,
    #[serde(default)]
    rank_by: Option<String>,
}

/// `map = "room.yaml"` or `map = { file = "room.yaml", unknown = "free" }`.
#[derive(Deserialize)]
#[serde(untagged)]
enum MapFile {
    File(String),
    Table(MapTable),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapTable {
    file: String,
    #[serde(default)]
    unknown: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MarginsFile {
    #[serde(default)]
    footprint: Option<f64>,
    #[serde(default)]
    arm: Option<f64>,
    #[serde(default)]
    gripper: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ToleranceFile {
    xy: f64,
    yaw_deg: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StartFile {
    x: f64,
    y: f64,
    #[serde(default)]
    yaw: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleFile {
    name: String,
    #[serde(default)]
    shape: Option<String>,
    #[serde(default)]
    center: Option<[f64; 3]>,
    #[serde(default)]
    size: Option<[f64; 3]>,
    #[serde(default)]
    yaw: Option<f64>,
    #[serde(default)]
    radius: Option<f64>,
    #[serde(default)]
    height: Option<f64>,
    #[serde(default)]
    mesh: Option<String>,
    #[serde(default)]
    scale: Option<ScaleFile>,
    #[serde(default)]
    xyz: Option<[f64; 3]>,
    #[serde(default)]
    rpy: Option<[f64; 3]>,
    #[serde(default)]
    pieces: Option<usize>,
}

/// A mesh's `scale`: one factor, or one per axis.
#[derive(Deserialize)]
#[serde(untagged)]
enum ScaleFile {
    All(f64),
    Axes([f64; 3]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PoseFile {
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    name: String,
    size: [f64; 3],
    pick: PoseFile,
    #[serde(default)]
    place: Option<PoseFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspFile {
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default)]
    rpy: [f64; 3],
    #[serde(default)]
    free_axis: Option<[f64; 3]>,
    #[serde(default)]
    step_deg: Option<f64>,
}

/// A JSON scene's deserialization error, its field path (`obstacles[0].size`) before the
/// message.
fn json_error(
    e: serde_path_to_error::Error<serde_json::Error>,
    path: Option<PathBuf>,
) -> SceneError {
    let field = e.path().to_string();
    let inner = e.inner().to_string();
    SceneError::Parse {
        path,
        message: if field == "." {
            inner
        } else {
            format!("{field}: {inner}")
        },
    }
}

/// The largest coordinate or extent (m) a scene may hold. Far beyond any room, it keeps the
/// drive grid's and the search's arithmetic finite.
pub const MAX_LENGTH: f64 = 10_000.0;

/// The smallest turn step (deg) of a free grasp: 3,600 concrete grasps per full turn.
pub const MIN_STEP_DEG: f64 = 0.1;

struct Check<'a> {
    path: &'a Option<PathBuf>,
}

impl Check<'_> {
    fn err(&self, field: impl Into<String>, problem: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            path: self.path.clone(),
            field: field.into(),
            problem: problem.into(),
        }
    }

    fn finite(&self, field: &str, v: &[f64]) -> Result<(), SceneError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(self.err(field, "must be finite numbers"))
        }
    }

    /// Finite, and within [`MAX_LENGTH`] of 0: a position or an extent (m).
    fn length(&self, field: &str, v: &[f64]) -> Result<(), SceneError> {
        self.finite(field, v)?;
        if v.iter().all(|x| x.abs() <= MAX_LENGTH) {
            Ok(())
        } else {
            Err(self.err(
                field,
                format!("must be within ±{MAX_LENGTH} m (a scene is at most a building)"),
            ))
        }
    }

    fn positive(&self, field: &str, v: &[f64]) -> Result<(), SceneError> {
        self.length(field, v)?;
        if v.iter().all(|&x| x > 0.0) {
            Ok(())
        } else {
            Err(self.err(field, "must be positive"))
        }
    }
}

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
        let file = serde_path_to_error::deserialize(value).map_err(|e| json_error(e, None))?;
        Ok(Scene::check(file, None)?)
    }

    fn parse_json(text: &str, path: Option<PathBuf>) -> Result<Scene, SceneError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let file =
            serde_path_to_error::deserialize(&mut de).map_err(|e| json_error(e, path.clone()))?;
        // Text after the object.
        de.end().map_err(|e| SceneError::Parse {
            path: path.clone(),
            message: e.to_string(),
        })?;
        Scene::check(file, path)
    }

    fn parse(text: &str, path: Option<PathBuf>) -> Result<Scene, SceneError> {
        let file: SceneFile = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: path.clone(),
            message: e.to_string(),
        })?;
        Scene::check(file, path)
    }

    fn check(file: SceneFile, path: Option<PathBuf>) -> Result<Scene, SceneError> {
        let c = Check { path: &path };
        c.length("start", &[file.start.x, file.start.y])?;
        c.finite("start.yaw", &[file.start.yaw])?;
        let mut obstacles = Vec::new();
        for (i, o) in file.obstacles.iter().enumerate() {
            let f = |name: &str| format!("obstacles[{i}].{name}");
            if o.name.trim().is_empty() {
                return Err(c.err(f("name"), "must not be empty"));
            }
            let kind = o
                .shape
                .as_deref()
                .unwrap_or(if o.mesh.is_some() { "mesh" } else { "box" });
            if kind != "mesh" {
                if let Some(field) = [
                    ("mesh", o.mesh.is_some()),
                    ("scale", o.scale.is_some()),
                    ("xyz", o.xyz.is_some()),
                    ("rpy", o.rpy.is_some()),
                    ("pieces", o.pieces.is_some()),
                ]
                .iter()
                .find_map(|&(name, given)| given.then_some(name))
                {
                    return Err(c.err(
                        f(field),
                        format!(
                            "belongs to a mesh obstacle (mesh = \"FILE\"), not to shape = {kind:?}"
                        ),
                    ));
                }
            }
            let center = match (kind, o.center) {
                ("mesh", _) => [0.0; 3],
                (_, Some(center)) => center,
                (_, None) => {
                    return Err(c.err(f("center"), format!("missing (a {kind} needs center)")));
                }
            };
            c.length(&f("center"), &center)?;
            let shape = match kind {
                "mesh" => {
                    if o.center.is_some()
                        || o.size.is_some()
                        || o.yaw.is_some()
                        || o.radius.is_some()
                        || o.height.is_some()
                    {
                        return Err(c.err(
                            f("center"),
                            "a mesh obstacle is placed by xyz and rpy and sized by scale, not by center, size, yaw, radius or height",
                        ));
                    }
                    let file = o
                        .mesh
                        .as_deref()
                        .filter(|m| !m.trim().is_empty())
                        .ok_or_else(|| {
                            c.err(f("mesh"), "missing (shape = \"mesh\" needs the mesh file)")
                        })?;
                    let scale = match o.scale {
                        None => [1.0; 3],
                        Some(ScaleFile::All(k)) => [k; 3],
                        Some(ScaleFile::Axes(k)) => k,
                    };
                    c.positive(&f("scale"), &scale)?;
                    let xyz = o.xyz.unwrap_or_default();
                    let rpy = o.rpy.unwrap_or_default();
                    c.length(&f("xyz"), &xyz)?;
                    c.finite(&f("rpy"), &rpy)?;
                    let pieces = o.pieces.unwrap_or(mesh::DEFAULT_PIECES);
                    if !(1..=mesh::MAX_PIECES).contains(&pieces) {
                        return Err(c.err(
                            f("pieces"),
                            format!("must be an integer in [1, {}]", mesh::MAX_PIECES),
                        ));
                    }
                    let dir = path
                        .as_deref()
                        .and_then(Path::parent)
                        .unwrap_or(Path::new(""));
                    let m = MeshObstacle::load(&dir.join(file), scale, &xyz_rpy(xyz, rpy), pieces)
                        .map_err(|e| c.err(f("mesh"), e.to_string()))?;
                    if !m.encloses_volume() {
                        return Err(c.err(
                            f("mesh"),
                            format!(
                                "{}: its triangles enclose no volume (flat or degenerate)",
                                m.source().display()
                            ),
                        ));
                    }
                    let b = m.bounding_box();
                    let far = (b.centre.abs() + b.half).max();
                    if !far.is_finite() || far > MAX_LENGTH {
                        return Err(c.err(
                            f("mesh"),
                            format!(
                                "{} reaches beyond ±{MAX_LENGTH} m once scaled and placed",
                                m.source().display()
                            ),
                        ));
                    }
                    ObstacleShape::Mesh(m)
                }
                "box" => {
                    if o.radius.is_some() || o.height.is_some() {
                        return Err(c.err(
                            f("radius"),
                            "radius and height belong to shape = \"cylinder\"; a box has size",
                        ));
                    }
                    let size = o
                        .size
                        .ok_or_else(|| c.err(f("size"), "missing (a box needs size)"))?;
                    c.positive(&f("size"), &size)?;
                    let yaw = o.yaw.unwrap_or(0.0);
                    c.finite(&f("yaw"), &[yaw])?;
                    ObstacleShape::Box { center, size, yaw }
                }
                "cylinder" => {
                    if o.size.is_some() || o.yaw.is_some() {
                        return Err(c.err(
                            f("size"),
                            "size and yaw belong to shape = \"box\"; a cylinder has radius and height",
                        ));
                    }
                    let radius = o
                        .radius
                        .ok_or_else(|| c.err(f("radius"), "missing (a cylinder needs radius)"))?;
                    let height = o
                        .height
                        .ok_or_else(|| c.err(f("height"), "missing (a cylinder needs height)"))?;
                    c.positive(&f("radius"), &[radius])?;
                    c.positive(&f("height"), &[height])?;
                    ObstacleShape::Cylinder {
                        center,
                        radius,
                        height,
                    }
                }
                other => {
                    return Err(c.err(
                        f("shape"),
                        format!(
                            "unknown shape {other:?}; expected \"box\", \"cylinder\" or \"mesh\""
                        ),
                    ));
                }
            };
            if file.obstacles[..i].iter().any(|p| p.name == o.name) {
                return Err(c.err(f("name"), format!("duplicate obstacle name {:?}", o.name)));
            }
            obstacles.push(Obstacle {
                name: o.name.clone(),
                shape,
            });
        }
        let ob = &file.object;
        if ob.name.trim().is_empty() {
            return Err(c.err("object.name", "must not be empty"));
        }
        c.positive("object.size", &ob.size)?;
        c.length("object.pick.xyz", &ob.pick.xyz)?;
        c.finite("object.pick.rpy", &ob.pick.rpy)?;
        if let Some(p) = &ob.place {
            c.length("object.place.xyz", &p.xyz)?;
            c.finite("object.place.rpy", &p.rpy)?;
        }
        if file.grasps.is_empty() {
            return Err(c.err(
                "grasps",
                "the grasp set is empty: give at least one [[grasps]]",
            ));
        }
        let mut grasps = Vec::new();
        for (i, g) in file.grasps.iter().enumerate() {
            let f = |name: &str| format!("grasps[{i}].{name}");
            c.length(&f("xyz"), &g.xyz)?;
            c.finite(&f("rpy"), &g.rpy)?;
            let free = match (g.free_axis, g.step_deg) {
                (None, None) => None,
                (None, Some(_)) => {
                    return Err(c.err(f("step_deg"), "given without free_axis"));
                }
                (Some(axis), step) => {
                    c.finite(&f("free_axis"), &axis)?;
                    let v = Vector3::from(axis);
                    if v.norm() < 1e-9 {
                        return Err(c.err(f("free_axis"), "must not be the zero vector"));
                    }
                    let step = step.unwrap_or(10.0);
                    if !(step.is_finite() && (MIN_STEP_DEG..=360.0).contains(&step)) {
                        return Err(
                            c.err(f("step_deg"), format!("must be in [{MIN_STEP_DEG}, 360]"))
                        );
                    }
                    Some((Unit::new_normalize(v), step.to_radians()))
                }
            };
            grasps.push(Grasp {
                pose: xyz_rpy(g.xyz, g.rpy),
                free,
            });
        }
        let mut safety = SceneSafety::default();
        if let Some(m) = &file.margins {
            for (field, v, out) in [
                (
                    "margins.footprint",
                    m.footprint,
                    &mut safety.footprint_margin,
                ),
                ("margins.arm", m.arm, &mut safety.arm_margin),
                ("margins.gripper", m.gripper, &mut safety.gripper_margin),
            ] {
                if let Some(v) = v {
                    if !(0.0..=crate::options::MAX_MARGIN).contains(&v) {
                        return Err(c.err(
                            field,
                            format!("must be a number in [0, {}] m", crate::options::MAX_MARGIN),
                        ));
                    }
                    *out = Some(v);
                }
            }
        }
        if let Some(t) = &file.base_tolerance {
            use crate::options::{MAX_TOLERANCE_XY, MAX_TOLERANCE_YAW_DEG};
            if !(0.0..=MAX_TOLERANCE_XY).contains(&t.xy) {
                return Err(c.err(
                    "base_tolerance.xy",
                    format!("must be a number in [0, {MAX_TOLERANCE_XY}] m"),
                ));
            }
            if !(0.0..=MAX_TOLERANCE_YAW_DEG).contains(&t.yaw_deg) {
                return Err(c.err(
                    "base_tolerance.yaw_deg",
                    format!("must be a number in [0, {MAX_TOLERANCE_YAW_DEG}] degrees"),
                ));
            }
            safety.base_tolerance = Some(crate::BaseTolerance {
                xy: t.xy,
                yaw: t.yaw_deg.to_radians(),
            });
        }
        let start = BasePose::new(file.start.x, file.start.y, file.start.yaw);
        let map = match &file.map {
            None => None,
            Some(m) => {
                let (name, unknown) = match m {
                    MapFile::File(f) => (f.as_str(), None),
                    MapFile::Table(t) => (t.file.as_str(), t.unknown.as_deref()),
                };
                let unknown = match unknown {
                    None | Some("occupied") => UnknownCells::Occupied,
                    Some("free") => UnknownCells::Free,
                    Some(other) => {
                        return Err(c.err(
                            "map.unknown",
                            format!("{other:?}: expected \"occupied\" or \"free\""),
                        ));
                    }
                };
                if name.trim().is_empty() {
                    return Err(c.err("map", "empty: the map's YAML file"));
                }
                let dir = path
                    .as_deref()
                    .and_then(Path::parent)
                    .unwrap_or(Path::new(""));
                let map = OccupancyMap::read(&dir.join(name), unknown)?;
                if map.cell_at(start.x, start.y).is_none() {
                    return Err(c.err(
                        "map",
                        format!(
                            "{} does not cover the start ({}, {})",
                            dir.join(name).display(),
                            start.x,
                            start.y
                        ),
                    ));
                }
                Some(Arc::new(map))
            }
        };
        let rank_by = match file.rank_by.as_deref() {
            None | Some("straight") => RankBy::Straight,
            Some("path") => RankBy::Path,
            Some(other) => {
                return Err(c.err(
                    "rank_by",
                    format!("must be \"straight\" or \"path\", not {other:?}"),
                ));
            }
        };
        Ok(Scene {
            safety,
            map,
            rank_by,
            start,
            obstacles,
            object: Object {
                name: ob.name.clone(),
                size: ob.size,
                pick: xyz_rpy(ob.pick.xyz, ob.pick.rpy),
                place: ob.place.as_ref().map(|p| xyz_rpy(p.xyz, p.rpy)),
            },
            grasps: GraspSet { grasps },
        })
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
