"""A vendor mobile manipulator from Python: the PR2 as it ships (robots/pr2), its coarse table
made by table-gen, a plan whose every pose names every joint; and the mobile UR5 without base
joints in its URDF (robots/mobile-ur5-planar) giving the same plan as robots/mobile-ur5."""

import pathlib

import numpy as np
import pytest

import graspmap
from conftest import table_gen, written_dir

REPO = pathlib.Path(__file__).resolve().parents[2]
TWO_TABLES = REPO / "docs/examples/two-tables.toml"


@pytest.fixture(scope="module")
def pr2(tmp_path_factory):
    out = tmp_path_factory.mktemp("pr2")
    table = written_dir(table_gen("--robot", REPO / "robots/pr2", "--preset", "coarse", "--out", out))
    robot = graspmap.Robot.from_dir(REPO / "robots/pr2")
    return robot, graspmap.Table.open(table, robot)


def test_the_pr2_plans_and_names_every_joint(pr2):
    robot, table = pr2
    assert len(robot.joint_names) == 7
    assert robot.footprint_source == "collision"
    assert "base_link" in robot.footprint_links
    # The footprint holds the base's 0.65 m body: its corners lie 0.3 to 0.5 m out.
    radii = np.hypot(robot.footprint[:, 0], robot.footprint[:, 1])
    assert 0.3 < radii.min() and radii.max() < 0.5, radii
    plan = graspmap.Planner(table, robot).plan(graspmap.Scene.from_file(TWO_TABLES))
    assert plan.mode in ("single", "two"), plan.reason
    assert plan.base_joint_names == ["world_joint/x", "world_joint/y", "world_joint/theta"]
    assert plan.held_joints == {"torso_lift_joint": 0.16}
    for p in (plan.pick, plan.place):
        config = p.configuration
        assert config["world_joint/x"] == p.base.x and config["world_joint/theta"] == p.base.yaw
        assert config["torso_lift_joint"] == 0.16
        assert [config[n] for n in plan.joint_names] == list(p.q)
        if p.whole_body is not None:
            w = p.whole_body.configuration
            assert w["world_joint/y"] == p.whole_body.base.y
    assert plan.to_dict()["pick"]["configuration"] == plan.pick.configuration


def test_a_virtual_base_plans_as_base_joints_in_the_urdf(tmp_path):
    planar_robot = graspmap.Robot.from_dir(REPO / "robots/mobile-ur5-planar")
    assert planar_robot.footprint_source == "collision"
    table = written_dir(table_gen("--robot", REPO / "robots/mobile-ur5-planar", "--preset", "coarse",
                                  "--out", tmp_path))
    ours = graspmap.Planner(graspmap.Table.open(table, planar_robot), planar_robot)
    explicit = graspmap.Robot.from_dir(REPO / "robots/mobile-ur5")
    theirs = graspmap.Planner(
        graspmap.Table.open(REPO / "tables/reference/mobile-ur5", explicit), explicit)
    scene = graspmap.Scene.from_file(TWO_TABLES)
    a, b = ours.plan(scene), theirs.plan(scene)
    assert a.mode == b.mode == "single"
    assert a.base_joint_names == ["base/x", "base/y", "base/theta"]
    assert b.base_joint_names == ["base_x_joint", "base_y_joint", "base_yaw_joint"]
    assert (a.pick.base.x, a.pick.base.y, a.pick.base.yaw) == pytest.approx(
        (b.pick.base.x, b.pick.base.y, b.pick.base.yaw), abs=1e-9)
    np.testing.assert_allclose(a.pick.q, b.pick.q, atol=1e-9)
