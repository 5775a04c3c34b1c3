"""A planner in Python: load the robot and its table once, then plan scenes.

    pip install ./crates/python
    python docs/examples/planner.py

Run from the repository root; it uses the committed reference table of robots/mobile-ur5 and
the example scenes beside this file. Frames and units: docs/python.md.
"""

import pathlib

import numpy as np

import graspmap

REPO = pathlib.Path(__file__).resolve().parents[2]

robot = graspmap.Robot.from_dir(REPO / "robots/mobile-ur5")
# A table directory, or a folder holding exactly one.
table = graspmap.Table.open(REPO / "tables/reference/mobile-ur5", robot)
planner = graspmap.Planner(table, robot, top=2)

# The paper's first simulation: one base pose serves the pick and the place.
plan = planner.plan(graspmap.Scene.from_file(REPO / "docs/examples/two-tables.toml"))
print(f"mode: {plan.mode}  ({plan.elapsed_ms:.1f} ms)")
for p in (plan.pick, plan.place):
    b = p.base
    print(f"  {p.phase:<5} base x {b.x:.3f} m  y {b.y:.3f} m  yaw {np.degrees(b.yaw):.1f}°  "
          f"q {np.round(p.q, 3)}")
    # The hand pose in the world is the arm base frame times the hand in the arm base frame.
    assert np.allclose(p.arm_base_in_world @ p.hand_in_arm_base, p.hand_in_world)
    if p.whole_body is not None:
        w = p.whole_body
        print(f"        whole body: base x {w.base.x:.3f} m  y {w.base.y:.3f} m, "
              f"{w.gain:.3f} m nearer ({w.stop})")

# A scene built as data: the block on a table in front of the robot, picked from above.
scene = graspmap.Scene.from_dict({
    "start": {"x": 0.0, "y": 0.0, "yaw": 0.0},
    "obstacles": [{"name": "table", "center": [1.5, 0.0, 0.36], "size": [0.8, 0.8, 0.72]}],
    "object": {"name": "block", "size": [0.05, 0.05, 0.12], "pick": {"xyz": [1.2, 0.0, 0.78]}},
    "grasps": [{"rpy": [np.pi, 0.0, 0.0], "free_axis": [0.0, 0.0, 1.0], "step_deg": 10.0}],
})
pick_only = planner.plan(scene)
print(f"pick only: mode {pick_only.mode}, drive {pick_only.pick.path_length:.2f} m, "
      f"{len(pick_only.alternatives)} alternative(s)")

# No answer is a plan too, with the reason; bad input is an exception.
shelf = planner.plan(graspmap.Scene.from_file(REPO / "docs/examples/high-shelf.toml"))
print(f"high shelf: mode {shelf.mode}: {shelf.reason}")
try:
    graspmap.Scene.from_dict({"start": {"x": 0.0}})
except graspmap.SceneError as e:
    print(f"bad scene: {e}")
