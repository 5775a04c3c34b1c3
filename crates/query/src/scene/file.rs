//! The scene file's form (TOML, or JSON with the same fields) and its checks: each value in
//! range, each error naming the file and the field (`obstacles[2].size`).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::{Unit, Vector3};
use serde::Deserialize;

use super::mesh::{self, MeshObstacle};
use super::{
    Grasp, GraspSet, MAX_LENGTH, MIN_STEP_DEG, Object, Obstacle, ObstacleShape, RankBy, Scene,
    SceneSafety,
};
use crate::error::SceneError;
use crate::geometry::{BasePose, xyz_rpy};
use crate::map::{OccupancyMap, UnknownCells};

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
    /// A scene from a JSON value (the fields of the TOML form).
    pub(super) fn parse_value(value: serde_json::Value) -> Result<Scene, SceneError> {
        let file = serde_path_to_error::deserialize(value).map_err(|e| json_error(e, None))?;
        Scene::check(file, None)
    }

    /// A scene from JSON text, read from `path` if given.
    pub(super) fn parse_json(text: &str, path: Option<PathBuf>) -> Result<Scene, SceneError> {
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

    /// A scene from TOML text, read from `path` if given.
    pub(super) fn parse(text: &str, path: Option<PathBuf>) -> Result<Scene, SceneError> {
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
            let mesh_field = [
                ("mesh", o.mesh.is_some()),
                ("scale", o.scale.is_some()),
                ("xyz", o.xyz.is_some()),
                ("rpy", o.rpy.is_some()),
                ("pieces", o.pieces.is_some()),
            ]
            .iter()
            .find_map(|&(name, given)| given.then_some(name));
            if kind != "mesh"
                && let Some(field) = mesh_field
            {
                return Err(c.err(
                    f(field),
                    format!(
                        "belongs to a mesh obstacle (mesh = \"FILE\"), not to shape = {kind:?}"
                    ),
                ));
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
                    let shape_field = [
                        ("center", o.center.is_some()),
                        ("size", o.size.is_some()),
                        ("yaw", o.yaw.is_some()),
                        ("radius", o.radius.is_some()),
                        ("height", o.height.is_some()),
                    ]
                    .iter()
                    .find_map(|&(name, given)| given.then_some(name));
                    if let Some(field) = shape_field {
                        return Err(c.err(
                            f(field),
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
}
