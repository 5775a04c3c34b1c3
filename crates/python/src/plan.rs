//! What a plan holds, as Python classes over the Rust values: each attribute is built when it is
//! read, so a plan costs Python nothing beyond what a caller looks at.

use std::sync::Arc;

use graspmap_query as q;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{json_to_py, matrix};
use crate::joints;

/// The plan's joint names (the arm's in `q` order, the base's, the held ones'), shared by a plan
/// and every pose read from it.
type Names = Arc<q::JointNames>;

/// A base pose on the floor, world frame: x, y (m) and yaw (rad) of the base frame.
#[pyclass(frozen, eq, module = "graspmap")]
#[derive(Clone, PartialEq)]
pub struct BasePose(pub q::BasePose);

#[pymethods]
impl BasePose {
    #[new]
    #[pyo3(signature = (x, y, yaw = 0.0))]
    fn new(x: f64, y: f64, yaw: f64) -> BasePose {
        BasePose(q::BasePose::new(x, y, yaw))
    }

    /// World x (m).
    #[getter]
    fn x(&self) -> f64 {
        self.0.x
    }

    /// World y (m).
    #[getter]
    fn y(&self) -> f64 {
        self.0.y
    }

    /// Heading about the world z axis (rad).
    #[getter]
    fn yaw(&self) -> f64 {
        self.0.yaw
    }

    /// The base frame in the world: a 4 × 4 homogeneous matrix.
    fn matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.0.isometry())
    }

    /// (x, y, yaw).
    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        (self.0.x, self.0.y, self.0.yaw)
            .into_pyobject(py)?
            .into_any()
            .try_iter()
            .map(Bound::into_any)
    }

    fn __repr__(&self) -> String {
        format!(
            "BasePose(x={}, y={}, yaw={})",
            self.0.x, self.0.y, self.0.yaw
        )
    }
}

/// The score of a base pose; lower is better: total = distance_weight * distance -
/// beta_weight * beta_width.
#[pyclass(frozen, module = "graspmap", get_all)]
pub struct Score {
    /// Distance term (m): the straight-line distance from the start while ranking; the drive
    /// length once the path is known.
    distance: f64,
    /// Width (rad) of the feasible β range around the grasp; for a common pose the mean of the
    /// pick's and the place's.
    beta_width: f64,
    /// The weighted total.
    total: f64,
}

#[pymethods]
impl Score {
    fn __repr__(&self) -> String {
        format!(
            "Score(distance={}, beta_width={}, total={})",
            self.distance, self.beta_width, self.total
        )
    }
}

/// The clearances as the CLI's JSON gives them (a dict).
fn clearance_dict<'py>(py: Python<'py>, c: &q::Clearances) -> PyResult<Bound<'py, PyAny>> {
    json_to_py(py, &c.to_json())
}

/// The base tolerance held as the CLI's JSON gives it (a dict), or None.
fn tolerance_dict<'py>(
    py: Python<'py>,
    t: Option<&q::ToleranceReport>,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    t.map(|t| json_to_py(py, &t.to_json())).transpose()
}

/// A returned pose refined off the table's grid with the whole-body model, the hand held on the
/// same grasp pose (docs/scene-format.md, "Whole-body refinement").
#[pyclass(frozen, module = "graspmap")]
pub struct WholeBody(q::WholeBody, Names);

#[pymethods]
impl WholeBody {
    /// The refined base pose (world frame).
    #[getter]
    fn base(&self) -> BasePose {
        BasePose(self.0.base)
    }

    /// The refined lift (m) of the arm base above its lowest by the torso; 0 without a torso.
    #[getter]
    fn lift(&self) -> f64 {
        self.0.lift
    }

    /// The refined torso lift's joint value (m), or None without a torso.
    #[getter]
    fn torso(&self) -> Option<f64> {
        self.0.torso
    }

    /// The arm base frame in the world at the refined base (4 × 4).
    #[getter]
    fn arm_base_in_world<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.0.arm_base_in_world)
    }

    /// The hand (TCP) frame in the arm base frame at the refined base (4 × 4).
    #[getter]
    fn hand_in_arm_base<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.0.hand_in_arm_base)
    }

    /// Arm joint values (rad) reaching the hand pose from the refined base.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        joints(py, &self.0.q)
    }

    /// Position (m) and rotation (rad) residuals of q.
    #[getter]
    fn residual(&self) -> (f64, f64) {
        self.0.residual
    }

    /// How much nearer (m) the refined base is to the ranking's goal than the table's pose.
    #[getter]
    fn gain(&self) -> f64 {
        self.0.gain
    }

    /// Drive length (m) to the refined pose, or None.
    #[getter]
    fn path_length(&self) -> Option<f64> {
        self.0.path_length
    }

    /// On a scene with a map, the drive to the refined pose as a list of (x, y, yaw)
    /// waypoints, or None.
    #[getter]
    fn drive(&self) -> Option<Vec<(f64, f64, f64)>> {
        waypoints(self.0.drive.as_deref())
    }

    /// Descent steps taken.
    #[getter]
    fn steps(&self) -> usize {
        self.0.steps
    }

    /// Why the descent stopped: "stationary", "joint_limit", "manipulability", "footprint",
    /// "arm_collision", "hand_lost", "undrivable", "base_tolerance" or "step_budget".
    #[getter]
    fn stop(&self) -> &'static str {
        self.0.stop.as_str()
    }

    /// The smallest clearances (m) and what to: a dict {"arm", "gripper", "footprint"}, each
    /// {"distance": m, "to": name} or None where there is nothing to measure.
    #[getter]
    fn clearance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        clearance_dict(py, &self.0.clearance)
    }

    /// The base tolerance this pose holds: a dict {"xy": m, "yaw_deg": deg, "max": {"xy",
    /// "yaw_deg"} or None}, or None without refinement.
    #[getter]
    fn base_tolerance<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        tolerance_dict(py, self.0.tolerance.as_ref())
    }

    /// The refinement as the CLI's JSON gives it (a dict).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.0.to_json(&self.1))
    }

    /// The refined joint values by joint name (the URDF's): a dict {name: rad}.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &q::plan::joints_by_name(&self.1.arm, &self.0.q))
    }

    /// The whole configuration by joint name: the base joints (the refined base's x, y, yaw),
    /// the torso lift, the held joints and the refined arm joints, a dict {name: m or rad}.
    #[getter]
    fn configuration<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(
            py,
            &self.1.configuration(&self.0.base, self.0.torso, &self.0.q),
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "WholeBody(base={}, gain={}, stop={:?})",
            BasePose(self.0.base).__repr__(),
            self.0.gain,
            self.0.stop.as_str()
        )
    }
}

/// One chosen base pose and how the arm serves it.
#[pyclass(frozen, module = "graspmap")]
pub struct Placement(q::Placement, Names);

#[pymethods]
impl Placement {
    /// "pick" or "place".
    #[getter]
    fn phase(&self) -> &'static str {
        self.0.phase.as_str()
    }

    /// The base pose (world frame).
    #[getter]
    fn base(&self) -> BasePose {
        BasePose(self.0.base)
    }

    /// The arm base frame in the world (4 × 4).
    #[getter]
    fn arm_base_in_world<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.0.arm_base_in_world)
    }

    /// The hand (TCP) frame in the world (4 × 4).
    #[getter]
    fn hand_in_world<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.0.hand_in_world)
    }

    /// The hand (TCP) frame in the arm base frame (4 × 4): the table's target.
    #[getter]
    fn hand_in_arm_base<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.0.hand_in_arm_base)
    }

    /// The grasp: its index in the scene's grasp list and its turn (rad) about the free axis.
    #[getter]
    fn grasp(&self) -> (usize, f64) {
        self.0.grasp
    }

    /// The answering table row: (node_id, orient_id).
    #[getter]
    fn table_row(&self) -> (u32, u32) {
        (self.0.lookup.node_id, self.0.lookup.orient_id)
    }

    /// Distance (m) from the hand position to the answering node, and rotation (rad) from its
    /// orientation sample to the hand's.
    #[getter]
    fn lookup_error(&self) -> (f64, f64) {
        (self.0.lookup.position_error, self.0.lookup.rotation_error)
    }

    /// (β_min, β_max) in rad of the feasible β run at the answering node and α, or None.
    #[getter]
    fn beta_range(&self) -> Option<(f64, f64)> {
        self.0.beta_range
    }

    /// The score terms.
    #[getter]
    fn score(&self) -> Score {
        let s = self.0.score;
        Score {
            distance: s.distance,
            beta_width: s.beta_width,
            total: s.total,
        }
    }

    /// Arm joint values (rad) reaching hand_in_arm_base, refined by RMRC from the table's q;
    /// None without refinement.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.0.q.as_deref().map(|v| joints(py, v))
    }

    /// Position (m) and rotation (rad) residuals of q, or None.
    #[getter]
    fn residual(&self) -> Option<(f64, f64)> {
        self.0.residual
    }

    /// Drive length (m) to this pose (from the start for the first pose, from the pick for the
    /// place of a two-pose plan), or None.
    #[getter]
    fn path_length(&self) -> Option<f64> {
        self.0.path_length
    }

    /// On a scene with a map, the drive to this pose (from the start, or from the pick pose for
    /// the place of a two-pose plan) as a list of (x, y, yaw) waypoints (m, rad), each leg a
    /// straight move at one heading or a turn in place; None without a map.
    #[getter]
    fn drive(&self) -> Option<Vec<(f64, f64, f64)>> {
        waypoints(self.0.drive.as_deref())
    }

    /// The whole-body refinement of this pose, or None.
    #[getter]
    fn whole_body(&self) -> Option<WholeBody> {
        self.0
            .whole_body
            .clone()
            .map(|w| WholeBody(w, Arc::clone(&self.1)))
    }

    /// The smallest clearances (m) and what to: a dict {"arm", "gripper", "footprint"}, each
    /// {"distance": m, "to": name} or None where there is nothing to measure.
    #[getter]
    fn clearance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        clearance_dict(py, &self.0.clearance)
    }

    /// The base tolerance this pose holds: a dict {"xy": m, "yaw_deg": deg, "max": {"xy",
    /// "yaw_deg"} or None}, or None without refinement.
    #[getter]
    fn base_tolerance<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        tolerance_dict(py, self.0.tolerance.as_ref())
    }

    /// The placement as the CLI's JSON gives it (a dict).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.0.to_json(&self.1))
    }

    /// The joint values of q by joint name (the URDF's): a dict {name: rad}, or None without
    /// refinement.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.0
            .q
            .as_deref()
            .map(|v| json_to_py(py, &q::plan::joints_by_name(&self.1.arm, v)))
            .transpose()
    }

    /// The whole configuration by joint name: the base joints (this pose's x, y, yaw), the torso
    /// lift, the held joints and q's, a dict {name: m or rad}; None without refinement.
    #[getter]
    fn configuration<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.0
            .q
            .as_deref()
            .map(|v| json_to_py(py, &self.1.configuration(&self.0.base, self.0.torso, v)))
            .transpose()
    }

    /// How far (m) the torso lifts the arm base above its lowest at this pose; 0 without a torso.
    #[getter]
    fn lift(&self) -> f64 {
        self.0.lift
    }

    /// The torso lift's joint value (m) at this pose, or None without a torso.
    #[getter]
    fn torso(&self) -> Option<f64> {
        self.0.torso
    }

    fn __repr__(&self) -> String {
        format!(
            "Placement(phase={:?}, base={}, grasp={:?})",
            self.0.phase.as_str(),
            BasePose(self.0.base).__repr__(),
            self.0.grasp
        )
    }
}

/// A ranked alternative answer: a pick pose, a place pose (None for pick-only scenes) and the
/// pair's total score.
#[pyclass(frozen, module = "graspmap")]
pub struct Alternative(q::Alternative, Names);

#[pymethods]
impl Alternative {
    /// The pick pose.
    #[getter]
    fn pick(&self) -> Placement {
        Placement(self.0.pick.clone(), Arc::clone(&self.1))
    }

    /// The place pose, or None.
    #[getter]
    fn place(&self) -> Option<Placement> {
        self.0
            .place
            .clone()
            .map(|p| Placement(p, Arc::clone(&self.1)))
    }

    /// Total score of the pair.
    #[getter]
    fn total(&self) -> f64 {
        self.0.total
    }
}

/// The answer to a query (Planner.plan).
///
/// mode is "single" (one base pose for pick and place, or a pick-only answer), "two" (two poses
/// with drives start -> pick -> place) or "none" (nothing feasible: see reason). to_dict() is
/// exactly the JSON of `base-pose --json` for the same inputs.
#[pyclass(frozen, module = "graspmap")]
pub struct Plan(Arc<q::Plan>, Names, Arc<Origin>);

/// What made a plan: the planners (one per arm) and the scene, for its 3D view.
pub struct Origin {
    /// The planners the plan was chosen from.
    pub planners: Vec<q::Planner<'static>>,
    /// The scene planned.
    pub scene: q::Scene,
}

impl Plan {
    /// The Python plan of a Rust plan made by `origin`.
    pub fn new(plan: q::Plan, origin: Origin) -> Plan {
        let names = Arc::new(plan.joint_names.clone());
        Plan(Arc::new(plan), names, Arc::new(origin))
    }

    /// The plan in 3D (`graspmap_query::view`).
    fn view(&self, py: Python<'_>, candidates: bool) -> PyResult<graspmap_view::View> {
        let origin = &self.2;
        let plan = &self.0;
        let planner = q::view::planner_for(&origin.planners, plan);
        py.detach(|| {
            let looks = q::view::looks(planner.robot());
            let options = q::view::ViewOptions { candidates };
            q::view::plan_view(planner, &origin.scene, plan, &looks, options)
        })
        .map_err(|e| crate::errors::raise(py, None, e.to_string(), None, None))
    }

    fn names(&self) -> Names {
        Arc::clone(&self.1)
    }
}

#[pymethods]
impl Plan {
    /// Writes the plan in 3D as a glTF binary (.glb) at `path`: the scene, the robot at each
    /// pose (faint at the table's pose, solid at the whole body's), the grasp and hand frames, the
    /// start, the drive and, with `candidates`, every candidate of each phase's grasp coloured
    /// by score or by the check that refused it; what `base-pose --glb` writes
    /// (docs/analysis.md, "3D views"). Written atomically; raises graspmap.Error on an I/O error.
    #[pyo3(signature = (path, *, candidates = true))]
    fn to_glb(&self, py: Python<'_>, path: std::path::PathBuf, candidates: bool) -> PyResult<()> {
        let view = self.view(py, candidates)?;
        crate::view::write(py, &view, &path)
    }

    /// The 3D view of to_glb() as a list of node dicts (name, parent, world 4 × 4 z-up
    /// transform, geometry with float32 positions as bytes), parents first: what the
    /// graspmap.rerun and graspmap.viser layers draw.
    #[pyo3(signature = (*, candidates = true))]
    fn view_nodes<'py>(
        &self,
        py: Python<'py>,
        candidates: bool,
    ) -> PyResult<Bound<'py, pyo3::types::PyList>> {
        let view = self.view(py, candidates)?;
        crate::view::nodes(py, &view)
    }

    /// "single", "two" or "none".
    #[getter]
    fn mode(&self) -> &'static str {
        self.0.mode.as_str()
    }

    /// Why nothing was found (mode "none"), or why one pose was not possible (mode "two");
    /// else None.
    #[getter]
    fn reason(&self) -> Option<String> {
        self.0.reason.as_ref().map(ToString::to_string)
    }

    /// The pick pose, or None.
    #[getter]
    fn pick(&self) -> Option<Placement> {
        self.0.pick.clone().map(|p| Placement(p, self.names()))
    }

    /// The place pose, or None (pick-only scenes, no answer).
    #[getter]
    fn place(&self) -> Option<Placement> {
        self.0.place.clone().map(|p| Placement(p, self.names()))
    }

    /// Further answers in rank order (top - 1 at most).
    #[getter]
    fn alternatives(&self) -> Vec<Alternative> {
        self.0
            .alternatives
            .iter()
            .cloned()
            .map(|a| Alternative(a, self.names()))
            .collect()
    }

    /// The arm that serves the plan, by its name in robot.toml.
    #[getter]
    fn arm(&self) -> &str {
        &self.0.arm
    }

    /// The total score of the answer (pick and place together), or None without one.
    #[getter]
    fn total(&self) -> Option<f64> {
        self.0.total
    }

    /// The arm's joint names (the URDF's), in the order of every q of the plan.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.0.joint_names.arm.clone()
    }

    /// The base's three joint names (the URDF's, or a virtual planar base's name/x, name/y,
    /// name/theta), the variables of a base pose's x, y and yaw.
    #[getter]
    fn base_joint_names(&self) -> Vec<String> {
        self.0.joint_names.base.clone()
    }

    /// The torso lift's joint name (the URDF's) whose value each pose gives (Placement.torso),
    /// or None without one.
    #[getter]
    fn torso_joint(&self) -> Option<String> {
        self.0.joint_names.torso.clone()
    }

    /// Joints between the base and the arm base held at one value (a torso lift): a dict
    /// {name: m or rad}.
    #[getter]
    fn held_joints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.0.joint_names.held_by_name())
    }

    /// Wall time (ms) of the search in Rust, table loading excluded.
    #[getter]
    fn elapsed_ms(&self) -> f64 {
        self.0.elapsed_ms
    }

    /// Search counters: grasps, candidates, feasible, footprint_rejected, arm_rejected,
    /// tolerance_rejected, refinements, out_of_reach.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.0.stats;
        let d = PyDict::new(py);
        d.set_item("grasps", s.grasps)?;
        d.set_item("candidates", s.candidates)?;
        d.set_item("feasible", s.feasible)?;
        d.set_item("footprint_rejected", s.footprint_rejected)?;
        d.set_item("arm_rejected", s.arm_rejected)?;
        d.set_item("tolerance_rejected", s.tolerance_rejected)?;
        d.set_item("refinements", s.refinements)?;
        d.set_item("out_of_reach", s.out_of_reach)?;
        Ok(d)
    }

    /// The plan as a dict: exactly what `base-pose --json` prints for the same inputs (keys
    /// mode, reason, elapsed_ms, pick, place, alternatives, stats; docs/scene-format.md).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.0.to_json())
    }

    /// The plan as JSON text, as `base-pose --json` prints it.
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.0.to_json())
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Plan(mode={:?}, pick={}, place={}, elapsed_ms={:.3})",
            self.0.mode.as_str(),
            self.0
                .pick
                .as_ref()
                .map_or("None".to_owned(), |p| BasePose(p.base).__repr__()),
            self.0
                .place
                .as_ref()
                .map_or("None".to_owned(), |p| BasePose(p.base).__repr__()),
            self.0.elapsed_ms
        )
    }
}

/// Adds the plan classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<BasePose>()?;
    m.add_class::<Score>()?;
    m.add_class::<WholeBody>()?;
    m.add_class::<Placement>()?;
    m.add_class::<Alternative>()?;
    m.add_class::<Plan>()?;
    Ok(())
}

/// Waypoints as (x, y, yaw) tuples.
fn waypoints(drive: Option<&[q::BasePose]>) -> Option<Vec<(f64, f64, f64)>> {
    drive.map(|w| w.iter().map(|p| (p.x, p.y, p.yaw)).collect())
}
