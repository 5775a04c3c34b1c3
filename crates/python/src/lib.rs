#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

use std::path::PathBuf;
use std::sync::Arc;

use graspmap_query as q;
use graspmap_table::{FileKind, TableReader};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

mod convert;
mod errors;
mod plan;
mod view;

use convert::{matrix, vector};
use plan::Plan;

/// A mobile manipulator as the planner sees it, read from a robot directory (robot.toml with a
/// `[mobile]` section, and the URDF it names; docs/robot-format.md).
///
/// Frames: the base frame is the `[mobile]` base link on the floor (x forward, z up); the arm
/// base frame is placed in it by `mount`. Lengths in metres, angles in radians.
#[pyclass(frozen, module = "graspmap")]
pub struct Robot {
    inner: Arc<q::MobileRobot>,
}

#[pymethods]
impl Robot {
    /// Reads and checks the robot directory `path` (robot.toml, the URDF, the `[mobile]` section):
    /// the arm robot.toml's top-level fields describe, or the arm named `arm` (`arm`, or
    /// `[arms.NAME]`; each arm plans on its own table). Raises RobotError naming the file and the
    /// field.
    #[staticmethod]
    #[pyo3(signature = (path, arm = None))]
    fn from_dir(py: Python<'_>, path: PathBuf, arm: Option<String>) -> PyResult<Robot> {
        let robot = py
            .detach(|| match &arm {
                None => q::MobileRobot::from_dir(&path),
                Some(arm) => q::MobileRobot::from_dir_arm(&path, arm),
            })
            .map_err(|e| errors::query(py, &e))?;
        Ok(Robot {
            inner: Arc::new(robot),
        })
    }

    /// Every arm of the robot directory `path`, the top-level one of robot.toml first: a list of
    /// Robot.
    #[staticmethod]
    fn all_arms(py: Python<'_>, path: PathBuf) -> PyResult<Vec<Robot>> {
        let arms = py
            .detach(|| q::MobileRobot::all_arms(&path))
            .map_err(|e| errors::query(py, &e))?;
        Ok(arms
            .into_iter()
            .map(|r| Robot { inner: Arc::new(r) })
            .collect())
    }

    /// The arm's name (robot.toml's `arm` or `[arms.NAME]`; "arm" when the file names none).
    #[getter]
    fn arm(&self) -> &str {
        &self.inner.arm
    }

    /// The names of all the robot's arms, the top-level one of robot.toml first.
    #[getter]
    fn arms(&self) -> Vec<String> {
        self.inner.arms.clone()
    }

    /// The robot's name (robot.toml `name`); a table's robot must be the same.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The robot directory.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.inner.dir.clone()
    }

    /// The arm's joint names, in the order of q.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner
            .joint_names()
            .into_iter()
            .map(str::to_owned)
            .collect()
    }

    /// The arm's joint limits as an (n, 2) array of [lower, upper] (rad or m; ±inf for a
    /// continuous joint).
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let limits = self.inner.joint_limits();
        let flat: Vec<f64> = limits.iter().flat_map(|&(lo, hi)| [lo, hi]).collect();
        numpy::PyArrayMethods::reshape(&PyArray1::from_vec(py, flat), [limits.len(), 2])
    }

    /// The base footprint: an (n, 2) array of the vertices of a convex polygon in the base
    /// frame (m), counter-clockwise.
    #[getter]
    fn footprint<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self
            .inner
            .footprint
            .iter()
            .flat_map(|p| [p.x, p.y])
            .collect();
        numpy::PyArrayMethods::reshape(
            &PyArray1::from_vec(py, flat),
            [self.inner.footprint.len(), 2],
        )
    }

    /// Where the footprint came from: "polygon" or "radius" (robot.toml), or "collision"
    /// (derived from the collision geometry of footprint_links, projected onto the floor).
    #[getter]
    fn footprint_source(&self) -> &'static str {
        match &self.inner.footprint_source {
            q::FootprintSource::Polygon => "polygon",
            q::FootprintSource::Radius(_) => "radius",
            q::FootprintSource::Collision { .. } => "collision",
        }
    }

    /// The links whose collision geometry gave a derived footprint; empty otherwise.
    #[getter]
    fn footprint_links(&self) -> Vec<String> {
        match &self.inner.footprint_source {
            q::FootprintSource::Collision { links } => links.clone(),
            _ => Vec::new(),
        }
    }

    /// The arm base frame in the base frame: a 4 × 4 homogeneous matrix (m), with a torso lift
    /// at its lowest.
    #[getter]
    fn mount<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.inner.mount)
    }

    /// The torso lift the planner chooses, or None: a dict with `joint` (the URDF's name),
    /// `lowest` and `highest` (its values in m with the arm base at its lowest and highest) and
    /// `travel` (m, how far the arm base rises between them).
    #[getter]
    fn torso<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.inner
            .torso
            .as_ref()
            .map(|t| {
                let d = PyDict::new(py);
                d.set_item("joint", &t.joint)?;
                d.set_item("lowest", t.lowest)?;
                d.set_item("highest", t.highest)?;
                d.set_item("travel", t.travel)?;
                Ok(d)
            })
            .transpose()
    }

    /// Height (m) of the base body, the height of the arm mount: obstacles below it count for
    /// the footprint.
    #[getter]
    fn base_height(&self) -> f64 {
        self.inner.base_height
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dir={:?}, dof={})",
            self.inner.name,
            self.inner.dir.display().to_string(),
            self.inner.dof()
        )
    }
}

/// A grasp table, loaded for planning, with its rows readable as pyarrow Tables.
///
/// Table.open(path, robot) loads the table's index (graspmap_query::TableIndex): a feasibility
/// bit and a seed q per (node, orientation). Its rows are in the arm base frame (m, rad);
/// docs/table-format.md is the format.
#[pyclass(frozen, module = "graspmap")]
pub struct Table {
    inner: Arc<q::TableIndex>,
    /// The robot it was opened for.
    robot: Arc<q::MobileRobot>,
}

impl Table {
    /// The table in 3D (`graspmap_robot::table_view`) with the arm at home.
    fn view(&self, py: Python<'_>, poses: bool) -> PyResult<graspmap_view::View> {
        use graspmap_robot::table_view::{TableViewOptions, table_view};
        let dir = self.inner.dir().to_path_buf();
        let robot = Arc::clone(&self.robot);
        py.detach(|| {
            let reader = TableReader::open(&dir).map_err(|e| e.to_string())?;
            table_view(
                &reader,
                Some(robot.kinematics()),
                TableViewOptions { poses },
            )
            .map_err(|e| e.to_string())
        })
        .map_err(|e| {
            errors::raise(
                py,
                Some(q::ErrorKind::Table),
                e,
                Some(self.inner.dir().display().to_string()),
                None,
            )
        })
    }
}

fn columns_of(columns: &Option<Vec<String>>) -> Option<Vec<&str>> {
    columns
        .as_ref()
        .map(|c| c.iter().map(String::as_str).collect())
}

impl Table {
    /// Every batch of `kind` across the table's parts, with the table's schema (the table-level
    /// metadata: shard 1/1), read with the GIL released.
    fn read(
        &self,
        py: Python<'_>,
        kind: FileKind,
        columns: Option<Vec<String>>,
    ) -> PyResult<Py<PyAny>> {
        let dir = self.inner.dir().to_path_buf();
        let read = || -> Result<_, graspmap_table::ReadError> {
            let reader = TableReader::open(&dir)?;
            let names = columns_of(&columns);
            let batches = match &names {
                Some(names) => reader.projected(kind, names)?,
                None => reader.batches(kind),
            };
            let batches = batches.collect::<Result<Vec<_>, _>>()?;
            let full = kind.schema(reader.meta().n_joints());
            let fields: Vec<_> = full
                .fields()
                .iter()
                .filter(|f| {
                    names
                        .as_ref()
                        .is_none_or(|n| n.contains(&f.name().as_str()))
                })
                .cloned()
                .collect();
            let metadata: std::collections::HashMap<String, String> =
                reader.meta().to_key_values().into_iter().collect();
            let schema = Arc::new(arrow_schema::Schema::new_with_metadata(fields, metadata));
            Ok((schema, batches))
        };
        let (schema, batches) = py.detach(read).map_err(|e| errors::table(py, &dir, &e))?;
        // The batches carry their file's schema; the stream is of the table's.
        let batches = batches
            .into_iter()
            .map(|b| arrow_array::RecordBatch::try_new(schema.clone(), b.columns().to_vec()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| {
                errors::raise(
                    py,
                    Some(q::ErrorKind::Table),
                    format!("{}: {e}", dir.display()),
                    Some(dir.display().to_string()),
                    None,
                )
            })?;
        let stream = Py::new(py, convert::ArrowStream::new(schema, batches))?;
        Ok(py
            .import("pyarrow")?
            .call_method1("table", (stream,))?
            .unbind())
    }
}

#[pymethods]
impl Table {
    /// Opens the table at `path` for `robot`: a table directory, or a directory holding exactly
    /// one (tables/mobile-ur5). Reads the grasps' node_id, orient_id, reachable and q columns,
    /// across all shard parts, with the GIL released. The robot decides whether the table is
    /// used as rotationally symmetric about the arm base z axis (its first joint turning a full
    /// turn about it). Raises TableError.
    #[staticmethod]
    fn open(py: Python<'_>, path: PathBuf, robot: &Robot) -> PyResult<Table> {
        let arm_symmetry = robot.inner.symmetry();
        let index = py
            .detach(|| {
                let dir = q::find_table(&path)?;
                q::TableIndex::load(&dir, arm_symmetry)
            })
            .map_err(|e| errors::query(py, &e))?;
        Ok(Table {
            inner: Arc::new(index),
            robot: Arc::clone(&robot.inner),
        })
    }

    /// Writes the table in 3D as a glTF binary (.glb) at `path`: the arm at home and one point
    /// per node coloured by its reachability index (the validator figures' scale), and with
    /// `poses` one point per reachable pose, off its node along its approach direction; what
    /// `table-validate --glb` writes (docs/analysis.md, "3D views"). Raises TableError for rows
    /// that do not read, graspmap.Error on an I/O error.
    #[pyo3(signature = (path, *, poses = false))]
    fn to_glb(&self, py: Python<'_>, path: PathBuf, poses: bool) -> PyResult<()> {
        let view = self.view(py, poses)?;
        view::write(py, &view, &path)
    }

    /// The 3D view of to_glb() as node dicts, as Plan.view_nodes() gives them.
    #[pyo3(signature = (*, poses = false))]
    fn view_nodes<'py>(
        &self,
        py: Python<'py>,
        poses: bool,
    ) -> PyResult<Bound<'py, pyo3::types::PyList>> {
        let view = self.view(py, poses)?;
        view::nodes(py, &view)
    }

    /// The table directory.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.inner.dir().to_path_buf()
    }

    /// The table id (graspmap.table_id).
    #[getter]
    fn table_id(&self) -> String {
        self.inner.info().table_id
    }

    /// The robot the table was made for (graspmap.robot).
    #[getter]
    fn robot_name(&self) -> String {
        self.inner.info().robot
    }

    /// The arm's joint names, in the order of the table's q.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.info().joint_names
    }

    /// Rows of the table marked reachable.
    #[getter]
    fn reachable_rows(&self) -> u64 {
        self.inner.reachable_rows()
    }

    /// Whether the table is used as rotationally symmetric about the arm base z axis.
    #[getter]
    fn symmetric(&self) -> bool {
        matches!(self.inner.symmetry(), q::Symmetry::FirstJointAboutZ { .. })
    }

    /// The table's default look-up tolerances: (position in m, rotation in rad).
    #[getter]
    fn default_tolerance(&self) -> (f64, f64) {
        let t = self.inner.default_tolerance();
        (t.position, t.rotation)
    }

    /// The rows of grasps.parquet (one per node and orientation, docs/table-format.md §7.1) as a
    /// pyarrow.Table, every shard part in order, read by graspmap-table's reader (the same
    /// checks as the planner's). `columns` picks columns by name. Needs pyarrow.
    #[pyo3(signature = (columns = None))]
    fn grasps(&self, py: Python<'_>, columns: Option<Vec<String>>) -> PyResult<Py<PyAny>> {
        self.read(py, FileKind::Grasps, columns)
    }

    /// The rows of nodes.parquet (one per grid node, §7.2) as a pyarrow.Table; see grasps().
    #[pyo3(signature = (columns = None))]
    fn nodes(&self, py: Python<'_>, columns: Option<Vec<String>>) -> PyResult<Py<PyAny>> {
        self.read(py, FileKind::Nodes, columns)
    }

    /// The rows of beta_ranges.parquet (runs of feasible β per node and α, §7.3) as a
    /// pyarrow.Table; see grasps().
    #[pyo3(signature = (columns = None))]
    fn beta_ranges(&self, py: Python<'_>, columns: Option<Vec<String>>) -> PyResult<Py<PyAny>> {
        self.read(py, FileKind::BetaRanges, columns)
    }

    fn __repr__(&self) -> String {
        let info = self.inner.info();
        format!(
            "Table(table_id={:?}, robot={:?}, reachable_rows={})",
            info.table_id,
            info.robot,
            self.inner.reachable_rows()
        )
    }
}

/// A scene to plan in: the robot's start pose, the obstacles, the object with its pick and
/// (optional) place poses, and its grasp set (docs/scene-format.md).
///
/// World frame: z up, the floor at z = 0; metres and radians; rpy = [roll, pitch, yaw] with
/// R = Rz(yaw) Ry(pitch) Rx(roll) as in URDF.
#[pyclass(frozen, module = "graspmap")]
pub struct Scene {
    inner: q::Scene,
}

fn scene_result(py: Python<'_>, r: Result<q::Scene, q::Error>) -> PyResult<Scene> {
    r.map(|inner| Scene { inner })
        .map_err(|e| errors::query(py, &e))
}

#[pymethods]
impl Scene {
    /// Reads a scene file: TOML, or JSON when the name ends in .json. Raises SceneError naming
    /// the file and the field.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
        scene_result(py, q::Scene::from_file(&path))
    }

    /// Parses a scene from TOML text (the scene file format).
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Scene> {
        scene_result(py, q::Scene::from_toml_str(text))
    }

    /// Parses a scene from JSON text: the fields of the TOML form as a JSON object.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Scene> {
        scene_result(py, q::Scene::from_json_str(text))
    }

    /// A scene from a dict with the fields of the TOML form, e.g.
    /// {"start": {"x": 0.0, "y": 0.0}, "object": {...}, "grasps": [{...}]}. Values may be
    /// dicts, lists, tuples, str, int, float, bool, None and numpy arrays or scalars.
    #[staticmethod]
    fn from_dict(py: Python<'_>, scene: &Bound<'_, PyDict>) -> PyResult<Scene> {
        let value = convert::py_to_json(scene.as_any(), "")?;
        scene_result(py, q::Scene::from_json_value(value))
    }

    /// The robot's start pose (world frame).
    #[getter]
    fn start(&self) -> plan::BasePose {
        plan::BasePose(self.inner.start)
    }

    /// The obstacles' names, in the scene's order.
    #[getter]
    fn obstacle_names(&self) -> Vec<String> {
        self.inner
            .obstacles
            .iter()
            .map(|o| o.name.clone())
            .collect()
    }

    /// The object's name.
    #[getter]
    fn object_name(&self) -> &str {
        &self.inner.object.name
    }

    /// Whether the scene has no place pose (a pick-only query).
    #[getter]
    fn pick_only(&self) -> bool {
        self.inner.object.place.is_none()
    }

    /// The object frame in the world where it is picked: a 4 × 4 homogeneous matrix.
    #[getter]
    fn pick<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.inner.object.pick)
    }

    /// The object frame in the world where it is placed (4 × 4), or None.
    #[getter]
    fn place<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.inner
            .object
            .place
            .as_ref()
            .map(|p| matrix(py, p))
            .transpose()
    }

    /// Concrete grasps of the grasp set (free grasps expanded over their turns).
    #[getter]
    fn grasp_count(&self) -> usize {
        self.inner.grasps.instances().len()
    }

    /// What the ranking's distance term measures (`rank_by`): "straight" or "path".
    #[getter]
    fn rank_by(&self) -> &'static str {
        match self.inner.rank_by {
            q::RankBy::Straight => "straight",
            q::RankBy::Path => "path",
        }
    }

    /// The scene's occupancy map (`map`), or None: a dict of `source` (its YAML file),
    /// `resolution` (m), `origin` ([x, y, yaw]), `size` ([cells per row, rows]), `unknown`
    /// ("occupied" or "free") and `memory_bytes`.
    #[getter]
    fn map<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.inner
            .map
            .as_ref()
            .map(|m| {
                let d = PyDict::new(py);
                d.set_item("source", m.source().map(|p| p.to_path_buf()))?;
                d.set_item("resolution", m.info().resolution)?;
                d.set_item("origin", m.info().origin.to_vec())?;
                let (w, h) = m.size();
                d.set_item("size", vec![w, h])?;
                let unknown = match m.unknown_cells() {
                    q::map::UnknownCells::Occupied => "occupied",
                    q::map::UnknownCells::Free => "free",
                };
                d.set_item("unknown", unknown)?;
                d.set_item("memory_bytes", m.memory_bytes())?;
                Ok(d)
            })
            .transpose()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(object={:?}, obstacles={}, pick_only={})",
            self.inner.object.name,
            self.inner.obstacles.len(),
            self.inner.object.place.is_none()
        )
    }
}

/// Selects base poses for a mobile manipulator from a grasp table (the search of Cho's "Pose
/// Selection of a Mobile Manipulator for a Pick and Place Task", made exact).
///
///     planner = graspmap.Planner(table, robot, distance_weight=1.0, beta_weight=0.1, top=1)
///     plan = planner.plan(scene)
///
/// Frames and units: poses are in the world frame of the scene (z up, floor at z = 0) unless
/// named otherwise (arm_base_in_world, hand_in_arm_base); lengths in metres, angles in radians,
/// joint values in the URDF's units (rad for revolute joints). A base pose is (x, y, yaw) of
/// the base frame on the floor.
///
/// Options (keywords; the defaults are graspmap_query::QueryOptions's):
///
/// - distance_weight (per m, 1.0) and beta_weight (per rad, 0.1): the ranking score is
///   distance_weight * drive distance - beta_weight * width of the feasible β range; lower
///   is better.
/// - footprint_margin (m, 0.05): clearance kept between the footprint and every obstacle.
/// - arm_margin (m, 0.02): clearance kept between the arm's links and every obstacle.
/// - gripper_margin (m, 0.01): clearance kept between the gripper and every obstacle but the
///   object's support (and the floor unless the object stands on it).
/// - base_tolerance_xy (m, 0.03) and base_tolerance_yaw (rad, 3°): the base error a returned
///   pose must tolerate, ± along and across the heading and ± in yaw; 0 and 0 turn it off.
/// - max_tolerance (False): also report the largest base tolerance each pose holds.
/// - support_tolerance (m, 0.01): how deep the gripper may touch the object's support.
/// - position_tolerance (m) and rotation_tolerance (rad): how far a hand pose may be from the
///   table sample that answers it; None: the table's default_tolerance.
/// - height_tolerance (m): height window of the table's rings that generate candidates;
///   None: half the radius step plus half the tilt arc at the largest radius.
/// - top (1): answers to return, the best and top - 1 alternatives.
/// - refine (True): refine each pose by RMRC from the table's q and check the arm against
///   the obstacles; without it plans carry no q.
/// - whole_body (True): refine each returned pose off the table's grid with the whole-body
///   model (needs refine).
/// - grid_resolution (m, 0.05): cell size of the drive occupancy grid.
/// - uniform_yaw_step (rad, 10°): approach-direction step for uniform-scheme tables.
/// - beam (6): valid pick poses paired with place poses in the two-pose search.
/// - max_checks (400): RMRC refinements per phase before giving up.
/// - seeds_per_candidate (4): distinct table seeds (IK branches) tried per candidate.
/// - torso (None): hold the robot's torso lift at this joint value (m) instead of choosing it
///   for each pose (Robot.torso gives its limits).
///
/// Raises TableMismatchError when the table is not the robot's (another robot, other joints,
/// a stale table) and InvalidOptionError for an option out of range. A planner is immutable
/// and may be shared between threads; plan() releases the GIL.
#[pyclass(frozen, module = "graspmap")]
pub struct Planner {
    inner: q::Planner<'static>,
}

#[pymethods]
impl Planner {
    #[new]
    // The defaults as literals for help() and inspect (the expressions below would show as
    // `...`); tests/python/test_package.py checks they are the options a default planner has.
    #[pyo3(
        text_signature = "(table, robot, *, distance_weight=1.0, beta_weight=0.1, \
        footprint_margin=0.05, arm_margin=0.02, gripper_margin=0.01, base_tolerance_xy=0.03, \
        base_tolerance_yaw=0.05235987755982989, max_tolerance=False, support_tolerance=0.01, \
        position_tolerance=None, \
        rotation_tolerance=None, height_tolerance=None, top=1, refine=True, whole_body=True, \
        grid_resolution=0.05, uniform_yaw_step=0.17453292519943295, beam=6, max_checks=400, \
        seeds_per_candidate=4, torso=None)"
    )]
    #[pyo3(signature = (
        table,
        robot,
        *,
        distance_weight = q::Weights::default().distance,
        beta_weight = q::Weights::default().beta,
        footprint_margin = q::QueryOptions::default().footprint_margin,
        arm_margin = q::QueryOptions::default().arm_margin,
        gripper_margin = q::QueryOptions::default().gripper_margin,
        base_tolerance_xy = q::QueryOptions::default().base_tolerance.xy,
        base_tolerance_yaw = q::QueryOptions::default().base_tolerance.yaw,
        max_tolerance = false,
        support_tolerance = q::QueryOptions::default().support_tolerance,
        position_tolerance = None,
        rotation_tolerance = None,
        height_tolerance = None,
        top = 1,
        refine = true,
        whole_body = true,
        grid_resolution = q::QueryOptions::default().grid_resolution,
        uniform_yaw_step = q::QueryOptions::default().uniform_yaw_step,
        beam = q::QueryOptions::default().beam as i64,
        max_checks = q::QueryOptions::default().max_checks as i64,
        seeds_per_candidate = q::QueryOptions::default().seeds_per_candidate as i64,
        torso = None,
    ))]
    fn new(
        py: Python<'_>,
        table: &Table,
        robot: &Robot,
        distance_weight: f64,
        beta_weight: f64,
        footprint_margin: f64,
        arm_margin: f64,
        gripper_margin: f64,
        base_tolerance_xy: f64,
        base_tolerance_yaw: f64,
        max_tolerance: bool,
        support_tolerance: f64,
        position_tolerance: Option<f64>,
        rotation_tolerance: Option<f64>,
        height_tolerance: Option<f64>,
        top: i64,
        refine: bool,
        whole_body: bool,
        grid_resolution: f64,
        uniform_yaw_step: f64,
        beam: i64,
        max_checks: i64,
        seeds_per_candidate: i64,
        torso: Option<f64>,
    ) -> PyResult<Planner> {
        // Counts below 0 are out of range as 0 is for the options that need one at least;
        // max_checks = 0 is valid (give up at once), a negative one is not.
        let count = |option: &str, v: i64| -> PyResult<usize> {
            usize::try_from(v).map_err(|_| {
                errors::raise(
                    py,
                    Some(q::ErrorKind::InvalidOption),
                    format!("option {option}: must be a whole number ≥ 0 (got {v})"),
                    None,
                    Some(option.to_owned()),
                )
            })
        };
        let tolerance = match (position_tolerance, rotation_tolerance) {
            (None, None) => None,
            (p, r) => {
                let d = table.inner.default_tolerance();
                Some(q::LookupTolerance {
                    position: p.unwrap_or(d.position),
                    rotation: r.unwrap_or(d.rotation),
                })
            }
        };
        let opts = q::QueryOptions {
            weights: q::Weights {
                distance: distance_weight,
                beta: beta_weight,
            },
            footprint_margin,
            arm_margin,
            gripper_margin,
            base_tolerance: q::BaseTolerance {
                xy: base_tolerance_xy,
                yaw: base_tolerance_yaw,
            },
            max_tolerance,
            support_tolerance,
            tolerance,
            height_tolerance,
            top_k: count("top_k", top)?,
            refine,
            whole_body,
            grid_resolution,
            uniform_yaw_step,
            beam: count("beam", beam)?,
            max_checks: count("max_checks", max_checks)?,
            seeds_per_candidate: count("seeds_per_candidate", seeds_per_candidate)?,
            torso,
        };
        let inner = q::Planner::shared(table.inner.clone(), robot.inner.clone(), opts)
            .map_err(|e| errors::query(py, &e))?;
        Ok(Planner { inner })
    }

    /// Plans `scene`: pick only when the object has no place pose, else pick and place (one
    /// common base pose when one serves both with the same grasp, else two poses with the
    /// drives start -> pick -> place). Returns a Plan; a scene with no answer is a Plan with
    /// mode "none" and a reason, not an exception. Releases the GIL while it runs.
    fn plan(&self, py: Python<'_>, scene: &Scene) -> Plan {
        let planner = &self.inner;
        let scene = &scene.inner;
        let plan = py.detach(|| planner.plan(scene));
        let origin = plan::Origin {
            planners: vec![planner.clone()],
            scene: scene.clone(),
        };
        Plan::new(plan, origin)
    }

    /// The look-up tolerances in use: (position in m, rotation in rad).
    #[getter]
    fn tolerance(&self) -> (f64, f64) {
        let t = self.inner.tolerance();
        (t.position, t.rotation)
    }

    /// The options in use, as a dict of the keyword arguments (top as given, tolerances
    /// resolved).
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = self.inner.options();
        let t = self.inner.tolerance();
        let d = PyDict::new(py);
        d.set_item("distance_weight", o.weights.distance)?;
        d.set_item("beta_weight", o.weights.beta)?;
        d.set_item("footprint_margin", o.footprint_margin)?;
        d.set_item("arm_margin", o.arm_margin)?;
        d.set_item("gripper_margin", o.gripper_margin)?;
        d.set_item("base_tolerance_xy", o.base_tolerance.xy)?;
        d.set_item("base_tolerance_yaw", o.base_tolerance.yaw)?;
        d.set_item("max_tolerance", o.max_tolerance)?;
        d.set_item("support_tolerance", o.support_tolerance)?;
        d.set_item("position_tolerance", t.position)?;
        d.set_item("rotation_tolerance", t.rotation)?;
        d.set_item("height_tolerance", o.height_tolerance)?;
        d.set_item("top", o.top_k)?;
        d.set_item("refine", o.refine)?;
        d.set_item("whole_body", o.whole_body)?;
        d.set_item("grid_resolution", o.grid_resolution)?;
        d.set_item("uniform_yaw_step", o.uniform_yaw_step)?;
        d.set_item("beam", o.beam)?;
        d.set_item("max_checks", o.max_checks)?;
        d.set_item("seeds_per_candidate", o.seeds_per_candidate)?;
        d.set_item("torso", o.torso)?;
        Ok(d)
    }

    /// The arm base frame in the world for base pose `base` (4 × 4), the arm base lifted `lift`
    /// (m) above its lowest by the torso (a Placement's `lift`; 0 without a torso).
    #[pyo3(signature = (base, lift = 0.0))]
    fn arm_base_in_world<'py>(
        &self,
        py: Python<'py>,
        base: &plan::BasePose,
        lift: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.inner.arm_base_in_world(&base.0, lift))
    }

    fn __repr__(&self) -> String {
        format!(
            "Planner(table={:?}, robot={:?})",
            self.inner.index().info().table_id,
            self.inner.robot().name
        )
    }
}

/// The joint values `q` of `v` as a numpy array (helper of the plan classes).
pub(crate) fn joints<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    vector(py, v)
}

/// Plans `scene` with each planner of `planners` (one per arm of a robot, each on its arm's table)
/// and returns the best of their plans (Plan.arm names the arm): one common pose before two
/// poses before none, then the lower total; of equals the earlier planner's. Releases the GIL.
#[pyfunction]
fn plan_with_arms(
    py: Python<'_>,
    planners: Vec<PyRef<'_, Planner>>,
    scene: &Scene,
) -> PyResult<Plan> {
    if planners.is_empty() {
        return Err(errors::raise(
            py,
            Some(q::ErrorKind::InvalidOption),
            "plan_with_arms: give at least one planner".to_owned(),
            None,
            Some("planners".to_owned()),
        ));
    }
    let inner: Vec<q::Planner<'static>> = planners.iter().map(|p| p.inner.clone()).collect();
    let scene = &scene.inner;
    let plan = py.detach(|| q::plan_with_arms(&inner, scene));
    let origin = plan::Origin {
        planners: inner,
        scene: scene.clone(),
    };
    Ok(Plan::new(plan, origin))
}

/// The graspmap Python package: `Robot`, `Table`, `Scene`, `Planner` and what a plan holds.
#[pymodule]
fn _graspmap(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<Robot>()?;
    m.add_class::<Table>()?;
    m.add_class::<Scene>()?;
    m.add_class::<Planner>()?;
    m.add_function(wrap_pyfunction!(plan_with_arms, m)?)?;
    plan::register(m)?;
    m.add_class::<convert::ArrowStream>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
