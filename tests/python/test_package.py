"""The graspmap Python package (crates/python) against the base-pose CLI and Polars.

tests/run-all.sh installs the package into the test venv (maturin develop) before these run.
The CLI is the debug base-pose that run-all.sh builds (or BASE_POSE)."""

import json
import os
import pathlib
import subprocess
import sys
import threading

import numpy as np
import polars as pl
import pytest

import graspmap
from conftest import table_gen, written_dir

REPO = pathlib.Path(__file__).resolve().parents[2]
ROBOT = REPO / "robots/mobile-ur5"
TABLES = REPO / "tables/reference/mobile-ur5"
EXAMPLES = sorted((REPO / "docs/examples").glob("*.toml"))
BASE_POSE = pathlib.Path(os.environ.get("BASE_POSE", REPO / "target/debug/base-pose"))


def base_pose(*args):
    assert BASE_POSE.is_file(), f"{BASE_POSE} not built (tests/run-all.sh builds it)"
    return subprocess.run([str(BASE_POSE), *map(str, args)], cwd=REPO, capture_output=True, text=True)


def cli_error(out):
    """The message of a failed base-pose run, without its `base-pose: error: ` prefix."""
    assert out.returncode == 2, out
    # eprintln! ends the message with one newline (TOML's own messages hold more).
    assert out.stderr.startswith("base-pose: error: ") and out.stderr.endswith("\n"), out.stderr
    return out.stderr[len("base-pose: error: "):-1]


@pytest.fixture(scope="module")
def robot():
    return graspmap.Robot.from_dir(ROBOT)


@pytest.fixture(scope="module")
def table(robot):
    return graspmap.Table.open(TABLES, robot)


def without_timing(d):
    d = dict(d)
    d.pop("elapsed_ms")
    return d


CLI_CASES = [
    (scene, opts, flags)
    for scene in EXAMPLES
    for opts, flags in [
        ({}, []),
        ({"top": 3}, ["--top", "3"]),
        ({"refine": False}, ["--no-refine"]),
        ({"whole_body": False, "distance_weight": 0.5, "beta_weight": 0.3, "footprint_margin": 0.08},
         ["--no-whole-body", "--distance-weight", "0.5", "--beta-weight", "0.3", "--footprint-margin", "0.08"]),
    ]
]


@pytest.mark.parametrize("scene,opts,flags", CLI_CASES,
                         ids=[f"{s.stem}-{'-'.join(f.lstrip('-') for f in fl if f.startswith('--')) or 'default'}"
                              for s, _, fl in CLI_CASES])
def test_plans_equal_the_cli_json(robot, table, scene, opts, flags):
    out = base_pose("--table", TABLES, "--robot", ROBOT, "--scene", scene, "--json", *flags)
    assert out.returncode in (0, 1), out.stderr
    cli = json.loads(out.stdout)
    plan = graspmap.Planner(table, robot, **opts).plan(graspmap.Scene.from_file(scene))
    d = plan.to_dict()
    assert without_timing(d) == without_timing(cli)
    assert json.loads(plan.to_json())["stats"] == cli["stats"]
    # The attributes are the dict's values, as numpy arrays where the JSON has matrices.
    assert plan.mode == cli["mode"] and plan.reason == cli["reason"]
    assert (out.returncode == 0) == (plan.mode != "none")
    assert plan.stats == cli["stats"]
    assert len(plan.alternatives) == len(cli["alternatives"])
    for p, c in [(plan.pick, cli["pick"]), (plan.place, cli["place"])]:
        if c is None:
            assert p is None
            continue
        assert (p.base.x, p.base.y, p.base.yaw) == (c["base"]["x"], c["base"]["y"], c["base"]["yaw"])
        assert tuple(p.base) == (p.base.x, p.base.y, p.base.yaw)
        for key in ("arm_base_in_world", "hand_in_world", "hand_in_arm_base"):
            m = getattr(p, key)
            assert m.shape == (4, 4) and m.dtype == np.float64
            assert m.tolist() == c[key]
        assert p.grasp[0] == c["grasp"]["index"]
        assert p.table_row == (c["table"]["node_id"], c["table"]["orient_id"])
        assert p.score.total == c["score"]["total"]
        assert p.path_length == c["path_length"]
        assert p.to_dict() == c
        if c["q"] is None:
            assert p.q is None and p.whole_body is None
        else:
            assert p.q.shape == (6,) and p.q.tolist() == c["q"]
            assert list(plan.joint_names) == cli["joint_names"] == robot.joint_names
            assert p.joints == dict(zip(robot.joint_names, c["q"])) == c["joints"]
            assert p.residual == (c["residual"]["position"], c["residual"]["rotation"])
        if c["whole_body"] is not None:
            w = p.whole_body
            assert w.to_dict() == c["whole_body"]
            assert w.q.tolist() == c["whole_body"]["q"] and w.stop == c["whole_body"]["stop"]
            assert w.joints == dict(zip(robot.joint_names, c["whole_body"]["q"]))
            assert w.gain >= 0.0
    # The arm base frame of the answer is the planner's for that base pose.
    if plan.pick is not None:
        planner = graspmap.Planner(table, robot)
        assert np.array_equal(planner.arm_base_in_world(plan.pick.base), plan.pick.arm_base_in_world)


def test_the_hand_pose_is_the_object_pose_times_the_grasp(robot, table):
    scene = graspmap.Scene.from_file(REPO / "docs/examples/two-tables.toml")
    plan = graspmap.Planner(table, robot).plan(scene)
    p = plan.pick
    # hand_in_world = arm_base_in_world · hand_in_arm_base, and arm base = base · mount.
    assert np.allclose(p.arm_base_in_world @ p.hand_in_arm_base, p.hand_in_world, atol=1e-12)
    assert np.allclose(p.base.matrix() @ robot.mount, p.arm_base_in_world, atol=1e-12)
    # The grasp is from above (rpy = [π, 0, 0]) at the object's centre, turned about z.
    assert np.allclose(p.hand_in_world[:3, 3], scene.pick[:3, 3], atol=1e-9)
    assert np.allclose(p.hand_in_world[:3, 2], [0.0, 0.0, -1.0], atol=1e-6)


def scene_dict():
    return {
        "start": {"x": 0.0, "y": 0.0},
        "obstacles": [{"name": "table", "center": [1.5, 0.0, 0.36], "size": (0.8, 0.8, 0.72)}],
        "object": {"name": "block", "size": np.array([0.05, 0.05, 0.12]), "pick": {"xyz": [1.2, 0.0, 0.78]}},
        "grasps": [{"rpy": [np.pi, 0, 0], "free_axis": [0, 0, 1], "step_deg": np.float32(10.0)}],
    }


def test_a_scene_from_a_dict_is_the_scene_from_its_toml(robot, table):
    toml = """
[start]
x = 0.0
y = 0.0
[[obstacles]]
name = "table"
center = [1.5, 0.0, 0.36]
size = [0.8, 0.8, 0.72]
[object]
name = "block"
size = [0.05, 0.05, 0.12]
pick = { xyz = [1.2, 0.0, 0.78] }
[[grasps]]
rpy = [3.141592653589793, 0.0, 0.0]
free_axis = [0.0, 0.0, 1.0]
step_deg = 10.0
"""
    a, b = graspmap.Scene.from_dict(scene_dict()), graspmap.Scene.from_toml(toml)
    assert a.pick_only and a.grasp_count == 36 == b.grasp_count
    assert a.obstacle_names == ["table"] and a.object_name == "block"
    assert np.array_equal(a.pick, b.pick) and a.place is None
    planner = graspmap.Planner(table, robot)
    assert without_timing(planner.plan(a).to_dict()) == without_timing(planner.plan(b).to_dict())
    c = graspmap.Scene.from_json(json.dumps({**scene_dict(), "object": {**scene_dict()["object"], "size": [0.05, 0.05, 0.12]},
                                             "grasps": [{"rpy": [np.pi, 0, 0], "free_axis": [0, 0, 1], "step_deg": 10.0}]}))
    assert without_timing(planner.plan(c).to_dict()) == without_timing(planner.plan(b).to_dict())


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


TWO_TABLES = (REPO / "docs/examples/two-tables.toml").read_text()

BAD_SCENES = {
    "missing-file": None,
    "syntax": "[start\nx = 0.0\n",
    "unknown-field": TWO_TABLES.replace("yaw = 0.0\n", "yaw = 0.0\nz = 1.0\n", 1),
    "negative-size": TWO_TABLES.replace("size = [0.8, 0.6, 0.72]", "size = [0.8, -0.6, 0.72]", 1),
    "bad-shape": TWO_TABLES.replace('name = "left_table"', 'name = "left_table"\nshape = "cone"', 1),
    "no-grasps": TWO_TABLES.split("[[grasps]]")[0],
    "zero-axis": TWO_TABLES.replace("free_axis = [0.0, 0.0, 1.0]", "free_axis = [0.0, 0.0, 0.0]"),
    "tiny-step": TWO_TABLES.replace("step_deg = 10.0", "step_deg = 1e-9"),
    "far-away": TWO_TABLES.replace("x = 0.0", "x = 1e300", 1),
    "infinite": TWO_TABLES.replace("x = 0.0", "x = inf", 1),
    "nan": TWO_TABLES.replace("x = 0.0", "x = nan", 1),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
def test_bad_scenes_raise_scene_error_with_the_cli_message(tmp_path, robot, table, case):
    text = BAD_SCENES[case]
    path = tmp_path / "missing.toml" if text is None else write(tmp_path, "bad.toml", text)
    expected = cli_error(base_pose("--table", TABLES, "--robot", ROBOT, "--scene", path))
    with pytest.raises(graspmap.SceneError) as e:
        graspmap.Scene.from_file(path)
    assert str(e.value) == expected
    assert isinstance(e.value, graspmap.Error)
    assert e.value.path == str(path)


def test_a_scene_on_a_map_plans_and_a_bad_map_raises(tmp_path, robot, table):
    """docs/examples/room.toml names an occupancy map (map_server / nav2 YAML and PGM): the scene
    holds it, the plan keeps the footprints off its walls and drives through its door; a map
    with a bad field raises SceneError naming the file and the field, as base-pose exits 2."""
    scene = graspmap.Scene.from_file(REPO / "docs/examples/room.toml")
    m = scene.map
    assert m["size"] == [160, 120] and m["resolution"] == 0.05 and m["unknown"] == "occupied"
    assert m["origin"] == [-1.0, -1.0, 0.0] and m["memory_bytes"] == 160 * 120 * 5
    plan = graspmap.Planner(table, robot).plan(scene)
    assert plan.mode == "two", plan.reason
    # The drives as waypoints, the place's through the door (x from 3.0 to 3.1 m).
    pick, place = plan.pick, plan.place
    assert pick.drive[0] == (0.0, 0.0, 0.0) and pick.drive[-1] == (pick.base.x, pick.base.y, pick.base.yaw)
    assert place.drive[0] == pick.drive[-1]
    crossings = [(a, b) for a, b in zip(place.drive, place.drive[1:]) if (a[0] - 3.05) * (b[0] - 3.05) <= 0]
    assert len(crossings) == 1, place.drive
    (a, b), = crossings
    t = (3.05 - a[0]) / (b[0] - a[0]) if b[0] != a[0] else 0.0
    assert 1.4 < a[1] + t * (b[1] - a[1]) < 2.6, place.drive
    assert plan.to_dict()["place"]["drive"] == [list(w) for w in place.drive]
    assert graspmap.Scene.from_file(REPO / "docs/examples/two-tables.toml").map is None
    # The map with its resolution broken, beside a scene that names it.
    yaml = (REPO / "docs/examples/room-map.yaml").read_text().replace("resolution: 0.05", "resolution: -0.05")
    (tmp_path / "room-map.yaml").write_text(yaml)
    (tmp_path / "room-map.pgm").write_bytes((REPO / "docs/examples/room-map.pgm").read_bytes())
    bad = tmp_path / "room.toml"
    bad.write_text((REPO / "docs/examples/room.toml").read_text())
    with pytest.raises(graspmap.SceneError) as e:
        graspmap.Scene.from_file(bad)
    assert str(tmp_path / "room-map.yaml") in str(e.value) and "resolution" in str(e.value)
    assert cli_error(base_pose("--robot", ROBOT, "--table", TABLES, "--scene", bad)) == str(e.value)


def _box_stl(path, lo, hi):
    """A binary STL of the closed box from lo to hi (12 triangles)."""
    import struct
    v = lambda i: [hi[k] if i >> k & 1 else lo[k] for k in range(3)]
    faces = [(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4),
             (2, 6, 7), (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]
    data = b"\0" * 80 + struct.pack("<I", len(faces))
    for f in faces:
        data += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *v(i)) for i in f) + b"\0\0"
    path.write_bytes(data)


def test_a_mesh_obstacle_plans_as_its_box_and_rank_by_is_read(tmp_path, robot, table):
    """A scene's table given as an STL mesh (mesh, scale, xyz) plans as the same table given as a
    box; rank_by = "path" is read, and an unknown rank_by raises SceneError naming the field."""
    _box_stl(tmp_path / "cube.stl", [-0.5] * 3, [0.5] * 3)
    text = (REPO / "docs/examples/far-table.toml").read_text()
    meshed = text.replace(
        'name = "left_table"\ncenter = [1.5, 1.0, 0.36]\nsize = [0.8, 0.6, 0.72]',
        'name = "left_table"\nmesh = "cube.stl"\nscale = [0.8, 0.6, 0.72]\nxyz = [1.5, 1.0, 0.36]',
    )
    assert meshed != text
    (tmp_path / "mesh.toml").write_text(meshed)
    planner = graspmap.Planner(table, robot)
    boxes = planner.plan(graspmap.Scene.from_file(REPO / "docs/examples/far-table.toml"))
    mesh = planner.plan(graspmap.Scene.from_file(tmp_path / "mesh.toml"))
    assert mesh.mode == boxes.mode == "two"
    for a, b in [(boxes.pick, mesh.pick), (boxes.place, mesh.place)]:
        assert (a.base.x, a.base.y, a.base.yaw) == (b.base.x, b.base.y, b.base.yaw)
    ranked = graspmap.Scene.from_toml('rank_by = "path"\n' + text)
    assert ranked.rank_by == "path" and graspmap.Scene.from_toml(text).rank_by == "straight"
    assert planner.plan(ranked).mode == "two"
    with pytest.raises(graspmap.SceneError) as e:
        graspmap.Scene.from_toml('rank_by = "time"\n' + text)
    assert "rank_by" in str(e.value)


def test_bad_dict_scenes_name_the_field(robot):
    cases = {
        "obstacles[0].size": lambda d: d["obstacles"][0].update(size=[0.8, -0.8, 0.72]),
        "object.pick.xyz[0]": lambda d: d["object"]["pick"].update(xyz=[float("nan"), 0.0, 0.78]),
        "grasps[0].free_axis": lambda d: d["grasps"][0].update(free_axis={1, 2, 3}),
        "start": lambda d: d["start"].pop("y"),
        "obstacles[0].colour": lambda d: d["obstacles"][0].update(colour="red"),
    }
    for field, edit in cases.items():
        d = scene_dict()
        edit(d)
        with pytest.raises(graspmap.SceneError) as e:
            graspmap.Scene.from_dict(d)
        assert field in str(e.value), (field, str(e.value))
        assert str(e.value).startswith("<scene>: ")
    with pytest.raises(TypeError):
        graspmap.Scene.from_dict([1, 2, 3])


def test_bad_robots_and_tables_raise_their_kind_with_the_cli_message(tmp_path, robot, table):
    scene = REPO / "docs/examples/two-tables.toml"
    # A robot without [mobile], and a robot directory that does not exist.
    for bad in (REPO / "robots/ur5", tmp_path / "no-robot"):
        expected = cli_error(base_pose("--table", TABLES, "--robot", bad, "--scene", scene))
        with pytest.raises(graspmap.RobotError) as e:
            graspmap.Robot.from_dir(bad)
        assert str(e.value) == expected
    # No table, several tables, a broken table file.
    empty = tmp_path / "empty"
    empty.mkdir()
    several = tmp_path / "several"
    for name in ("a", "b"):
        (several / name).mkdir(parents=True)
        (several / name / "manifest.json").write_text("{}")
    broken = tmp_path / "broken"
    broken.mkdir()
    for f in table_dir_files():
        (broken / f.name).write_bytes(f.read_bytes())
    (broken / "nodes.parquet").write_bytes(b"not parquet")
    for bad in (empty, several, broken, tmp_path / "missing"):
        expected = cli_error(base_pose("--table", bad, "--robot", ROBOT, "--scene", scene))
        with pytest.raises(graspmap.TableError) as e:
            graspmap.Table.open(bad, robot)
        assert str(e.value) == expected
        assert e.value.path is not None
    # A table of another robot's files: a stale table.
    stale = tmp_path / "stale-robot"
    stale.mkdir()
    for f in ROBOT.iterdir():
        if f.is_file():
            (stale / f.name).write_bytes(f.read_bytes())
    with open(stale / "robot.toml", "a") as f:
        f.write("\n# edited\n")
    expected = cli_error(base_pose("--table", TABLES, "--robot", stale, "--scene", scene))
    with pytest.raises(graspmap.TableMismatchError) as e:
        graspmap.Planner(table, graspmap.Robot.from_dir(stale))
    assert str(e.value) == expected and "stale" in expected


def table_dir_files():
    (d,) = [p for p in TABLES.iterdir() if p.is_dir()]
    return [f for f in d.iterdir() if f.is_file()]


@pytest.mark.parametrize("option,value,field", [
    ("top", 0, "top_k"), ("top", -1, "top_k"), ("beam", 0, "beam"), ("max_checks", -5, "max_checks"),
    ("seeds_per_candidate", 0, "seeds_per_candidate"), ("footprint_margin", -0.1, "footprint_margin"),
    ("support_tolerance", float("nan"), "support_tolerance"), ("grid_resolution", 0.0, "grid_resolution"),
    ("uniform_yaw_step", -1.0, "uniform_yaw_step"), ("distance_weight", float("inf"), "weights.distance"),
    ("beta_weight", float("nan"), "weights.beta"), ("position_tolerance", 0.0, "tolerance.position"),
    ("rotation_tolerance", -0.1, "tolerance.rotation"), ("height_tolerance", -0.01, "height_tolerance"),
    ("arm_margin", -0.1, "arm_margin"), ("gripper_margin", float("nan"), "gripper_margin"),
    ("base_tolerance_xy", 1.0, "base_tolerance.xy"), ("base_tolerance_yaw", -0.1, "base_tolerance.yaw"),
])
def test_invalid_options_raise_invalid_option_error(robot, table, option, value, field):
    with pytest.raises(graspmap.InvalidOptionError) as e:
        graspmap.Planner(table, robot, **{option: value})
    assert e.value.field == field
    assert str(e.value).startswith(f"option {field}: ")


def test_the_cli_names_the_same_option_error(robot, table):
    scene = REPO / "docs/examples/two-tables.toml"
    expected = cli_error(base_pose("--table", TABLES, "--robot", ROBOT, "--scene", scene, "--top", "0"))
    with pytest.raises(graspmap.InvalidOptionError) as e:
        graspmap.Planner(table, robot, top=0)
    assert str(e.value) == expected


def test_options_are_the_documented_defaults(robot, table):
    planner = graspmap.Planner(table, robot)
    o = planner.options
    # The signature help() and inspect show holds the defaults a planner gets.
    import inspect
    params = inspect.signature(graspmap.Planner).parameters
    assert list(params)[:2] == ["table", "robot"]
    for name, p in list(params.items())[2:]:
        assert p.kind == inspect.Parameter.KEYWORD_ONLY, name
        expected = None if name in ("position_tolerance", "rotation_tolerance") else o[name]
        assert p.default == expected, (name, p.default, expected)
    assert (o["distance_weight"], o["beta_weight"], o["top"], o["refine"], o["whole_body"]) == (1.0, 0.1, 1, True, True)
    assert (o["position_tolerance"], o["rotation_tolerance"]) == table.default_tolerance == planner.tolerance
    p = graspmap.Planner(table, robot, position_tolerance=0.2)
    assert p.tolerance == (0.2, table.default_tolerance[1])


def test_margins_and_tolerance_reach_the_plan(robot, table):
    scene = graspmap.Scene.from_file(REPO / "docs/examples/two-tables.toml")
    plan = graspmap.Planner(table, robot, arm_margin=0.05, max_tolerance=True).plan(scene)
    pick = plan.pick
    d = pick.to_dict()
    assert pick.clearance == d["clearance"] and pick.base_tolerance == d["base_tolerance"]
    assert pick.base_tolerance["xy"] == 0.03 and pick.base_tolerance["max"]["xy"] >= 0.03
    wb = pick.whole_body
    assert wb.clearance["arm"]["distance"] >= 0.05 - 1e-9
    assert wb.base_tolerance == d["whole_body"]["base_tolerance"]
    off = graspmap.Planner(table, robot, base_tolerance_xy=0.0, base_tolerance_yaw=0.0).plan(scene)
    assert off.pick.base_tolerance["xy"] == 0.0 and off.pick.base_tolerance["max"] is None
    unrefined = graspmap.Planner(table, robot, refine=False).plan(scene)
    assert unrefined.pick.base_tolerance is None and unrefined.pick.clearance["arm"] is None


@pytest.fixture(scope="module")
def sharded_mobile(tmp_path_factory):
    """The coarse mobile-ur5 table built as three shards in one directory."""
    out = tmp_path_factory.mktemp("sharded-mobile")
    for k in ("1/3", "2/3", "3/3"):
        stdout = table_gen("--robot", "robots/mobile-ur5", "--preset", "coarse", "--out", str(out), "--quiet",
                           "--shard", k)
    return written_dir(stdout)


def polars_read(kind, d):
    return pl.read_parquet(sorted(d.glob(f"{kind}*.parquet")))


@pytest.mark.parametrize("kind", ["grasps", "nodes", "beta_ranges"])
def test_table_rows_equal_polars_reading_of_the_files(robot, table, sharded_mobile, kind):
    # The reference table, and a three-part table (every part, in order).
    parts = graspmap.Table.open(sharded_mobile, robot)
    for t, d in [(table, pathlib.Path(table.dir)), (parts, sharded_mobile)]:
        arrow = getattr(t, kind)()
        assert arrow.schema.metadata[b"graspmap.table_id"].decode() == t.table_id
        assert arrow.schema.metadata[b"graspmap.shard"] == b"1/1"
        ours = pl.from_arrow(arrow)
        theirs = polars_read(kind, d)
        assert ours.schema == theirs.schema
        assert ours.height == theirs.height > 0
        assert ours.equals(theirs, null_equal=True)
    # A projection keeps the file's column order.
    cols = table.grasps(columns=["q", "node_id"])
    assert cols.column_names == ["node_id", "q"]
    with pytest.raises(graspmap.TableError, match="column"):
        table.grasps(columns=["no_such_column"])


def test_a_sharded_table_plans_as_the_whole_table(robot, sharded_mobile):
    # Its parts, and the same table built whole: the same index and the same plans.
    whole_dir = written_dir(table_gen("--robot", "robots/mobile-ur5", "--preset", "coarse", "--out",
                                      str(sharded_mobile.parent.parent / "whole"), "--quiet"))
    parts, whole = graspmap.Table.open(sharded_mobile, robot), graspmap.Table.open(whole_dir, robot)
    assert len(list(sharded_mobile.glob("grasps-*-of-3.parquet"))) == 3
    assert parts.reachable_rows == polars_read("grasps", sharded_mobile)["reachable"].sum() == whole.reachable_rows
    assert parts.table_id == whole.table_id and parts.joint_names == robot.joint_names
    scene = graspmap.Scene.from_file(REPO / "docs/examples/two-tables.toml")
    a = graspmap.Planner(parts, robot).plan(scene).to_dict()
    b = graspmap.Planner(whole, robot).plan(scene).to_dict()
    assert without_timing(a) == without_timing(b)


def test_robot_attributes(robot):
    assert robot.name == "mobile-ur5" and len(robot.joint_names) == 6
    assert robot.joint_limits.shape == (6, 2) and (robot.joint_limits[:, 0] < robot.joint_limits[:, 1]).all()
    fp = robot.footprint
    assert fp.shape[1] == 2 and len(fp) >= 3
    # Counter-clockwise: positive shoelace area.
    area = 0.5 * np.sum(fp[:, 0] * np.roll(fp[:, 1], -1) - np.roll(fp[:, 0], -1) * fp[:, 1])
    assert area > 0
    assert robot.mount.shape == (4, 4) and robot.mount[2, 3] == robot.base_height


def test_help_explains_units_and_frames():
    doc = graspmap.Planner.__doc__
    for words in ("metres", "radians", "world frame", "distance_weight", "GIL"):
        assert words in doc, words
    text = subprocess.run([sys.executable, "-c", "import graspmap; help(graspmap.Planner)"],
                          capture_output=True, text=True, check=True).stdout
    assert "Frames and units" in text and "plan(self, /, scene)" in text


def test_the_stubs_name_every_public_class_and_function():
    stubs = (pathlib.Path(graspmap.__file__).parent / "__init__.pyi").read_text()
    assert (pathlib.Path(graspmap.__file__).parent / "py.typed").is_file()
    for name in graspmap.__all__:
        if name == "__version__":
            continue
        if isinstance(getattr(graspmap, name), type):
            assert f"class {name}" in stubs, name
        else:
            assert f"def {name}(" in stubs, name


@pytest.mark.parametrize("call", ["plan", "open"])
def test_another_thread_runs_python_while_one_plans_or_loads(robot, table, call):
    """While one thread is inside plan() (or Table.open), the main thread runs Python.

    The switch interval is set far above the call's length, so that the interpreter never takes
    the GIL from a thread that holds it: the main thread can run while the other is inside the
    call only if the call released the GIL."""
    scene = graspmap.Scene.from_file(REPO / "docs/examples/far-table.toml")
    planner = graspmap.Planner(table, robot, top=3)
    state = {"phase": "before", "results": []}

    def work():
        for _ in range(3):
            state["phase"] = "inside"
            if call == "plan":
                state["results"].append(planner.plan(scene))
            else:
                state["results"].append(graspmap.Table.open(TABLES, robot))
            state["phase"] = "between"
        state["phase"] = "done"

    ticks = 0
    old = sys.getswitchinterval()
    sys.setswitchinterval(30.0)
    try:
        t = threading.Thread(target=work)
        t.start()
        while state["phase"] != "done":
            if state["phase"] == "inside":
                ticks += 1
            # Sleeping hands the GIL back at once, so the worker never waits for this thread.
            threading.Event().wait(0.0005)
        t.join()
    finally:
        sys.setswitchinterval(old)
    assert ticks > 0, "the main thread never ran while the other was inside the call"
    if call == "plan":
        dicts = [without_timing(p.to_dict()) for p in state["results"]]
        assert dicts[0] == dicts[1] == dicts[2] == without_timing(planner.plan(scene).to_dict())
        assert state["results"][0].mode == "two"


def test_the_example_runs():
    out = subprocess.run([sys.executable, str(REPO / "docs/examples/planner.py")], cwd=REPO,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "mode: single" in out.stdout


ODD_VALUES = [None, True, -1, 0, 2**70, -0.0, 1e300, -1e-300, float("nan"), float("inf"), "", "box",
              "cylinder", [], [0.0], [1.0, 2.0, 3.0, 4.0], [-1.0, -1.0, -1.0], {}, {"xyz": [0, 0, 0]},
              np.zeros(3), np.float32(0.5), np.int64(7), (0.1, 0.1, 0.1), [[1.0]]]


def mutate(d, rng):
    """`d` with one value somewhere replaced by an odd one, or one key removed or added."""
    paths = []

    def walk(v, path):
        paths.append(path)
        if isinstance(v, dict):
            for k, x in v.items():
                walk(x, path + [k])
        elif isinstance(v, list):
            for i, x in enumerate(v):
                walk(x, path + [i])

    walk(d, [])
    path = paths[rng.integers(len(paths))]
    if not path:
        return d
    parent = d
    for k in path[:-1]:
        parent = parent[k]
    action = rng.integers(4)
    if action == 0 and isinstance(parent, dict):
        del parent[path[-1]]
    elif action == 1 and isinstance(parent, dict):
        parent["extra"] = 1.0
    else:
        parent[path[-1]] = ODD_VALUES[rng.integers(len(ODD_VALUES))]
    return d


def plain_scene():
    d = json.loads(json.dumps({**scene_dict(), "object": {**scene_dict()["object"], "size": [0.05, 0.05, 0.12]},
                               "grasps": [{"rpy": [np.pi, 0, 0], "free_axis": [0, 0, 1], "step_deg": 30.0}]}))
    d["obstacles"].append({"name": "post", "shape": "cylinder", "center": [0.5, -1.0, 0.5], "radius": 0.1,
                           "height": 1.0})
    d["object"]["place"] = {"xyz": [1.3, 0.3, 0.78], "rpy": [0.0, 0.0, 1.0]}
    return d


def test_random_bad_inputs_raise_graspmap_errors_and_never_panic(robot, table):
    """Seeded mutations of a valid scene (missing, extra and odd values anywhere): each either
    raises a graspmap.Error or plans; nothing else escapes (a Rust panic would arrive as
    pyo3_runtime.PanicException, a BaseException)."""
    rng = np.random.default_rng(7)
    fast = graspmap.Planner(table, robot, refine=False)
    full = graspmap.Planner(table, robot)
    outcomes = {"error": 0, "planned": 0}
    for i in range(300):
        d = plain_scene()
        for _ in range(1 + rng.integers(3)):
            d = mutate(d, rng)
        try:
            scene = graspmap.Scene.from_dict(d)
        except graspmap.SceneError as e:
            assert str(e).startswith("<scene>: "), str(e)
            outcomes["error"] += 1
            continue
        except BaseException as e:  # noqa: B036 - a panic is a BaseException
            pytest.fail(f"{type(e).__name__} for {d!r}: {e}")
        plan = (full if i % 10 == 0 else fast).plan(scene)
        assert plan.mode in ("single", "two", "none")
        json.dumps(plan.to_dict())
        outcomes["planned"] += 1
    assert outcomes["error"] > 50 and outcomes["planned"] > 20, outcomes
    # Deep nesting is refused, not followed down the stack.
    deep = []
    for _ in range(100_000):
        deep = [deep]
    with pytest.raises(graspmap.SceneError, match="nested deeper"):
        graspmap.Scene.from_dict({"start": deep})
