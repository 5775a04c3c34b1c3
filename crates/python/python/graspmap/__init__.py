"""graspmap: base-pose selection for a mobile manipulator from a grasp look-up table.

    import graspmap
    robot = graspmap.Robot.from_dir("robots/mobile-ur5")
    table = graspmap.Table.open("tables/reference/mobile-ur5", robot)
    planner = graspmap.Planner(table, robot)
    plan = planner.plan(graspmap.Scene.from_file("docs/examples/two-tables.toml"))

Frames and units: the world frame of the scene is z up with the floor at z = 0; lengths in
metres, angles in radians. See help(graspmap.Planner) and docs/python.md.
"""

from ._graspmap import (
    Alternative,
    ArrowStream,
    BasePose,
    Error,
    InvalidOptionError,
    Placement,
    Plan,
    Planner,
    Robot,
    RobotError,
    Scene,
    SceneError,
    Score,
    Table,
    TableError,
    TableMismatchError,
    WholeBody,
    __version__,
    plan_with_arms,
)

__all__ = [
    "Alternative",
    "ArrowStream",
    "BasePose",
    "Error",
    "InvalidOptionError",
    "Placement",
    "Plan",
    "Planner",
    "Robot",
    "RobotError",
    "Scene",
    "SceneError",
    "Score",
    "Table",
    "TableError",
    "TableMismatchError",
    "WholeBody",
    "__version__",
    "plan_with_arms",
]
