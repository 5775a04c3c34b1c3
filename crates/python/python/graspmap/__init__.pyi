"""Type stubs of graspmap (the extension module graspmap._graspmap).

Frames and units: the world frame of a scene is z up with the floor at z = 0; lengths in
metres, angles in radians; 4 x 4 arrays are homogeneous transforms (rotation rows and the
translation, last row [0, 0, 0, 1]).
"""

import os
import pathlib
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, "os.PathLike[str]"]
_Array = npt.NDArray[np.float64]

__version__: str

class Error(Exception):
    """Any error of graspmap: bad input (a scene, a robot, a table) or an invalid option."""

    path: Optional[str]
    """The file or directory at fault, or None."""
    field: Optional[str]
    """The field or option at fault (a dotted path such as 'obstacles[2].size'), or None."""

class SceneError(Error):
    """A scene that cannot be read or used."""

class RobotError(Error):
    """A robot directory that cannot be used: robot.toml or the URDF it names."""

class TableError(Error):
    """A table that cannot be read."""

class TableMismatchError(Error):
    """A table that does not belong to the robot (another robot, other joints, stale)."""

class InvalidOptionError(Error):
    """A planner option out of its range."""

class Robot:
    """A mobile manipulator read from a robot directory (robot.toml with [mobile], the URDF)."""

    @staticmethod
    def from_dir(path: _Path, arm: Optional[str] = None) -> "Robot":
        """Reads and checks the robot directory: its top-level arm, or the arm named. Raises RobotError."""
    @staticmethod
    def all_arms(path: _Path) -> List["Robot"]:
        """Every arm of the robot directory, the top-level one of robot.toml first."""
    @property
    def arm(self) -> str:
        """The arm's name (robot.toml `arm` or `[arms.NAME]`; "arm" when none is named)."""
    @property
    def arms(self) -> List[str]:
        """The names of all the robot's arms, the top-level one first."""
    @property
    def name(self) -> str:
        """The robot's name (robot.toml `name`)."""
    @property
    def dir(self) -> pathlib.Path:
        """The robot directory."""
    @property
    def joint_names(self) -> List[str]:
        """The arm's joint names, in the order of q."""
    @property
    def joint_limits(self) -> _Array:
        """(n, 2) array of [lower, upper] joint limits (rad or m; ±inf when continuous)."""
    @property
    def footprint(self) -> _Array:
        """(n, 2) vertices of the convex footprint in the base frame (m), counter-clockwise."""
    @property
    def footprint_source(self) -> str:
        """"polygon" or "radius" (robot.toml), or "collision" (derived from footprint_links' collision geometry)."""
    @property
    def footprint_links(self) -> List[str]:
        """The links whose collision geometry gave a derived footprint; [] otherwise."""
    @property
    def mount(self) -> _Array:
        """The arm base frame in the base frame (4 x 4, m)."""
    @property
    def base_height(self) -> float:
        """Height (m) of the base body (the arm mount)."""
    @property
    def torso(self) -> Optional[Dict[str, Any]]:
        """The torso lift the planner chooses: {"joint", "lowest", "highest", "travel"} (m), or None."""

class Table:
    """A grasp table loaded for planning; its rows readable as pyarrow Tables."""

    @staticmethod
    def open(path: _Path, robot: Robot) -> "Table":
        """Opens a table directory, or a directory holding exactly one. Raises TableError."""
    @property
    def dir(self) -> pathlib.Path:
        """The table directory."""
    @property
    def table_id(self) -> str:
        """The table id."""
    @property
    def robot_name(self) -> str:
        """The robot the table was made for."""
    @property
    def joint_names(self) -> List[str]:
        """The joint names, in the order of the table's q."""
    @property
    def reachable_rows(self) -> int:
        """Rows marked reachable."""
    @property
    def symmetric(self) -> bool:
        """Whether the table is used as rotationally symmetric about the arm base z axis."""
    @property
    def default_tolerance(self) -> Tuple[float, float]:
        """Default look-up tolerances: (position in m, rotation in rad)."""
    def grasps(self, columns: Optional[Sequence[str]] = None) -> Any:
        """grasps rows (pyarrow.Table), every shard part, optionally only `columns`."""
    def nodes(self, columns: Optional[Sequence[str]] = None) -> Any:
        """nodes rows (pyarrow.Table)."""
    def beta_ranges(self, columns: Optional[Sequence[str]] = None) -> Any:
        """beta_ranges rows (pyarrow.Table)."""
    def to_glb(self, path: _Path, *, poses: bool = False) -> None:
        """Writes the table in 3D (.glb): the arm at home, a point per node coloured by its
        reachability index, with `poses` a point per reachable pose (what table-validate --glb
        writes)."""
    def view_nodes(self, *, poses: bool = False) -> List[Dict[str, Any]]:
        """The 3D view of to_glb() as node dicts (see Plan.view_nodes)."""

class Scene:
    """A scene: start pose, obstacles, object with pick and place poses, grasp set."""

    @staticmethod
    def from_file(path: _Path) -> "Scene":
        """Reads a TOML scene file, or JSON when the name ends in .json. Raises SceneError."""
    @staticmethod
    def from_toml(text: str) -> "Scene":
        """Parses a scene from TOML text."""
    @staticmethod
    def from_json(text: str) -> "Scene":
        """Parses a scene from JSON text (the fields of the TOML form)."""
    @staticmethod
    def from_dict(scene: Dict[str, Any]) -> "Scene":
        """A scene from a dict with the fields of the TOML form."""
    @property
    def start(self) -> "BasePose":
        """The robot's start pose (world frame)."""
    @property
    def obstacle_names(self) -> List[str]:
        """The obstacles' names."""
    @property
    def object_name(self) -> str:
        """The object's name."""
    @property
    def pick_only(self) -> bool:
        """Whether the scene has no place pose."""
    @property
    def pick(self) -> _Array:
        """The object frame in the world at the pick (4 x 4)."""
    @property
    def place(self) -> Optional[_Array]:
        """The object frame in the world at the place (4 x 4), or None."""
    @property
    def grasp_count(self) -> int:
        """Concrete grasps (free grasps expanded)."""
    @property
    def map(self) -> Optional[Dict[str, Any]]:
        """The scene's occupancy map (`map`), or None: source, resolution, origin, size, unknown, memory_bytes."""

class BasePose:
    """A base pose on the floor, world frame: x, y (m), yaw (rad)."""

    def __init__(self, x: float, y: float, yaw: float = 0.0) -> None: ...
    @property
    def x(self) -> float: ...
    @property
    def y(self) -> float: ...
    @property
    def yaw(self) -> float: ...
    def matrix(self) -> _Array:
        """The base frame in the world (4 x 4)."""
    def __iter__(self) -> Iterator[float]: ...

class Score:
    """total = distance_weight * distance - beta_weight * beta_width; lower is better."""

    distance: float
    beta_width: float
    total: float

class WholeBody:
    """A returned pose refined off the table's grid with the whole-body model."""

    @property
    def base(self) -> BasePose: ...
    @property
    def lift(self) -> float:
        """The refined lift (m) of the arm base above its lowest; 0 without a torso."""
    @property
    def torso(self) -> Optional[float]:
        """The refined torso lift's joint value (m), or None."""
    @property
    def arm_base_in_world(self) -> _Array: ...
    @property
    def hand_in_arm_base(self) -> _Array: ...
    @property
    def q(self) -> _Array:
        """Arm joint values (rad) at the refined base."""
    @property
    def joints(self) -> Dict[str, float]:
        """q by joint name (the URDF's)."""
    @property
    def configuration(self) -> Dict[str, float]:
        """The base joints (the refined base's x, y, yaw), the torso, the held joints and q, by joint name."""
    @property
    def residual(self) -> Tuple[float, float]:
        """Position (m) and rotation (rad) residuals of q."""
    @property
    def gain(self) -> float:
        """How much nearer (m) the refined base is to the ranking's goal."""
    @property
    def path_length(self) -> Optional[float]: ...
    @property
    def drive(self) -> Optional[List[Tuple[float, float, float]]]:
        """On a scene with a map, the drive to the refined pose as (x, y, yaw) waypoints."""
    @property
    def steps(self) -> int: ...
    @property
    def stop(self) -> str:
        """Why the descent stopped."""
    @property
    def clearance(self) -> Dict[str, Optional[Dict[str, Any]]]:
        """Smallest clearances: {"arm", "gripper", "footprint"} -> {"distance": m, "to": name} or None."""
    @property
    def base_tolerance(self) -> Optional[Dict[str, Any]]:
        """The base tolerance held: {"xy": m, "yaw_deg": deg, "max": {...} or None}, or None."""
    def to_dict(self) -> Dict[str, Any]: ...

class Placement:
    """One chosen base pose and how the arm serves it."""

    @property
    def phase(self) -> str:
        """'pick' or 'place'."""
    @property
    def base(self) -> BasePose: ...
    @property
    def lift(self) -> float:
        """How far (m) the torso lifts the arm base above its lowest; 0 without a torso."""
    @property
    def torso(self) -> Optional[float]:
        """The torso lift's joint value (m) at this pose, or None."""
    @property
    def arm_base_in_world(self) -> _Array: ...
    @property
    def hand_in_world(self) -> _Array: ...
    @property
    def hand_in_arm_base(self) -> _Array: ...
    @property
    def grasp(self) -> Tuple[int, float]:
        """(index in the scene's grasps, turn in rad about the free axis)."""
    @property
    def table_row(self) -> Tuple[int, int]:
        """(node_id, orient_id) of the answering table row."""
    @property
    def lookup_error(self) -> Tuple[float, float]:
        """(position error in m, rotation error in rad) of the look-up."""
    @property
    def beta_range(self) -> Optional[Tuple[float, float]]:
        """(β_min, β_max) in rad, or None."""
    @property
    def score(self) -> Score: ...
    @property
    def q(self) -> Optional[_Array]:
        """Arm joint values (rad), refined by RMRC; None without refinement."""
    @property
    def joints(self) -> Optional[Dict[str, float]]:
        """q by joint name (the URDF's); None without refinement."""
    @property
    def configuration(self) -> Optional[Dict[str, float]]:
        """The base joints (this pose's x, y, yaw), the torso, the held joints and q, by joint name; None without refinement."""
    @property
    def residual(self) -> Optional[Tuple[float, float]]: ...
    @property
    def path_length(self) -> Optional[float]:
        """Drive length (m) to this pose, or None."""
    @property
    def drive(self) -> Optional[List[Tuple[float, float, float]]]:
        """On a scene with a map, the drive to this pose as (x, y, yaw) waypoints (m, rad); None without a map."""
    @property
    def whole_body(self) -> Optional[WholeBody]: ...
    @property
    def clearance(self) -> Dict[str, Optional[Dict[str, Any]]]:
        """Smallest clearances: {"arm", "gripper", "footprint"} -> {"distance": m, "to": name} or None."""
    @property
    def base_tolerance(self) -> Optional[Dict[str, Any]]:
        """The base tolerance held: {"xy": m, "yaw_deg": deg, "max": {...} or None}, or None."""
    def to_dict(self) -> Dict[str, Any]: ...

class Alternative:
    """A ranked alternative answer."""

    @property
    def pick(self) -> Placement: ...
    @property
    def place(self) -> Optional[Placement]: ...
    @property
    def total(self) -> float: ...

class Plan:
    """The answer to a query; to_dict() is exactly base-pose --json."""

    @property
    def mode(self) -> str:
        """'single', 'two' or 'none'."""
    @property
    def arm(self) -> str:
        """The arm that serves the plan, by its name in robot.toml."""
    @property
    def total(self) -> Optional[float]:
        """The answer's total score, or None."""
    @property
    def torso_joint(self) -> Optional[str]:
        """The torso lift's joint name whose value each pose gives, or None."""
    @property
    def reason(self) -> Optional[str]: ...
    @property
    def pick(self) -> Optional[Placement]: ...
    @property
    def place(self) -> Optional[Placement]: ...
    @property
    def alternatives(self) -> List[Alternative]: ...
    @property
    def joint_names(self) -> List[str]:
        """The arm's joint names (the URDF's), in the order of every q."""
    @property
    def base_joint_names(self) -> List[str]:
        """The base's x, y, yaw joint names (the URDF's, or a virtual base's name/x, name/y, name/theta)."""
    @property
    def held_joints(self) -> Dict[str, float]:
        """Joints between the base and the arm base held at one value (a torso lift), by name."""
    @property
    def elapsed_ms(self) -> float:
        """Wall time (ms) of the search in Rust."""
    @property
    def stats(self) -> Dict[str, int]: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def to_json(self) -> str: ...
    def to_glb(self, path: _Path, *, candidates: bool = True) -> None:
        """Writes the plan in 3D (.glb): the scene, the robot at each pose, the grasp and hand
        frames, the start, the drive and the candidates (what base-pose --glb writes)."""
    def view_nodes(self, *, candidates: bool = True) -> List[Dict[str, Any]]:
        """The 3D view of to_glb() as node dicts, parents first: name, parent, world (4 x 4, z
        up), geometry (kind "mesh", "points" or "lines"; float32 positions as bytes; uint32
        indices; uint8 sRGB colours). graspmap.rerun and graspmap.viser draw them."""

class Planner:
    """Selects base poses from a grasp table; see help(graspmap.Planner) for units and frames."""

    def __init__(
        self,
        table: Table,
        robot: Robot,
        *,
        distance_weight: float = 1.0,
        beta_weight: float = 0.1,
        footprint_margin: float = 0.05,
        arm_margin: float = 0.02,
        gripper_margin: float = 0.01,
        base_tolerance_xy: float = 0.03,
        base_tolerance_yaw: float = 0.05235987755982989,
        max_tolerance: bool = False,
        support_tolerance: float = 0.01,
        position_tolerance: Optional[float] = None,
        rotation_tolerance: Optional[float] = None,
        height_tolerance: Optional[float] = None,
        top: int = 1,
        refine: bool = True,
        whole_body: bool = True,
        grid_resolution: float = 0.05,
        uniform_yaw_step: float = 0.17453292519943295,
        beam: int = 6,
        max_checks: int = 400,
        seeds_per_candidate: int = 4,
        torso: Optional[float] = None,
    ) -> None: ...
    def plan(self, scene: Scene) -> Plan:
        """Plans the scene; releases the GIL while it runs."""
    @property
    def tolerance(self) -> Tuple[float, float]: ...
    @property
    def options(self) -> Dict[str, Any]: ...
    def arm_base_in_world(self, base: BasePose, lift: float = 0.0) -> _Array: ...

def plan_with_arms(planners: List[Planner], scene: Scene) -> Plan:
    """The best plan of the planners of a robot's arms (Plan.arm names the arm)."""

class ArrowStream:
    """An Arrow C stream (the PyCapsule interface), read once."""

    def __arrow_c_stream__(self, requested_schema: Optional[object] = None) -> object: ...
