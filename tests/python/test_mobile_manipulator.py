"""A vendor mobile manipulator from Python: the PR2 as it ships (robots/pr2), its coarse table
made by table-gen, a plan whose every pose names every joint and its torso height; the mobile UR5
without base joints in its URDF (robots/mobile-ur5-planar) giving the same plan as
robots/mobile-ur5; and the torso of robots/mobile-ur5-lift chosen or held."""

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
    assert plan.held_joints == {}
    assert plan.torso_joint == "torso_lift_joint"
    assert robot.torso == pytest.approx({"joint": "torso_lift_joint", "lowest": 0.0, "highest": 0.33,
                                         "travel": 0.33})
    for p in (plan.pick, plan.place):
        config = p.configuration
        assert config["world_joint/x"] == p.base.x and config["world_joint/theta"] == p.base.yaw
        assert config["torso_lift_joint"] == p.torso and 0.0 <= p.torso <= 0.33
        assert p.lift == pytest.approx(p.torso, abs=1e-12)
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


SHELF = (REPO / "crates/query/tests/data/shelf.toml").read_text()


# The shelf's side grasp, by the TCP axis the robot's fingers close along (see shelf.toml).
SIDE_RPY = {"y": "[0.0, 1.5707963, 0.0]", "x": "[-1.5707963, 0.0, -1.5707963]"}


def shelf(height, fingers):
    """The shelf scene of crates/query/tests/data/shelf.toml, its top `height` m up, its side
    grasp closing the fingers horizontally for fingers along TCP `fingers` ("x" or "y")."""
    return (SHELF.replace("SIDE_RPY", SIDE_RPY[fingers]).replace("HALF", repr(height / 2))
            .replace("GRASP_Z", repr(height + 0.06)).replace("HEIGHT", repr(height)))


def test_the_torso_is_chosen_or_held_by_the_planner(tmp_path):
    """robots/mobile-ur5-lift: the shelf at 1.4 m is served with the torso chosen, not with it held
    at the bottom; a held value outside its limits is refused."""
    robot = graspmap.Robot.from_dir(REPO / "robots/mobile-ur5-lift")
    assert robot.torso["joint"] == "torso_lift_joint"
    table = graspmap.Table.open(
        written_dir(table_gen("--robot", REPO / "robots/mobile-ur5-lift", "--preset", "coarse",
                              "--out", tmp_path)), robot)
    path = tmp_path / "shelf.toml"
    path.write_text(shelf(1.4, "y"))
    scene = graspmap.Scene.from_file(path)
    chosen = graspmap.Planner(table, robot)
    plan = chosen.plan(scene)
    assert plan.mode == "single", plan.reason
    pick = plan.pick
    assert plan.torso_joint == "torso_lift_joint" and pick.torso == pick.configuration["torso_lift_joint"]
    lifted = chosen.arm_base_in_world(pick.base, pick.lift)
    np.testing.assert_allclose(lifted, pick.arm_base_in_world, atol=1e-12)
    assert lifted[2, 3] - chosen.arm_base_in_world(pick.base)[2, 3] == pytest.approx(pick.lift)
    held = graspmap.Planner(table, robot, torso=0.0)
    assert held.options["torso"] == 0.0
    assert held.plan(scene).mode == "none"
    with pytest.raises(graspmap.InvalidOptionError, match="torso"):
        graspmap.Planner(table, robot, torso=0.5)


class Pinocchio:
    """A robot of robots/ as pinocchio and coal build it from the same URDF and SRDF (robot.toml
    names them), on a planar root joint: the arm's collision meshes against the rest of the
    robot (the SRDF's pairs and adjacent links left out, as MoveIt does), the floor and a
    scene's boxes. `plan` names the arm's and the base's joints."""

    def __init__(self, name, scene, plan):
        import tomllib

        import coal
        import pinocchio as pin

        self.pin = pin
        robot = REPO / "robots" / name
        config = tomllib.loads((robot / "robot.toml").read_text())
        urdf = str(robot / config["urdf"])
        self.fixed = config.get("fixed_joints", {})
        self.base = plan.base_joint_names
        self.model = pin.buildModelFromUrdf(urdf, pin.JointModelPlanar())
        self.data = self.model.createData()
        self.geom = pin.buildGeomFromUrdf(self.model, urdf, pin.GeometryType.COLLISION,
                                          package_dirs=[str(robot)])
        for ob in tomllib.loads(scene.read_text()).get("obstacles", []):
            place = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, ob.get("yaw", 0.0)), np.array(ob["center"]))
            self.geom.addGeometryObject(pin.GeometryObject(ob["name"], 0, 0, place, coal.Box(*ob["size"])))
        floor = coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
        self.geom.addGeometryObject(pin.GeometryObject("floor", 0, 0, pin.SE3.Identity(), floor))
        self.geom.addAllCollisionPairs()
        pin.removeCollisionPairs(self.model, self.geom, str(robot / config["srdf"]))
        shoulder = self.model.getJointId(plan.joint_names[0])

        def in_arm(j):
            while j > 0 and j != shoulder:
                j = self.model.parents[j]
            return j == shoulder

        parents = self.model.parents
        keep = []
        for cp in list(self.geom.collisionPairs):
            a, b = (self.geom.geometryObjects[i].parentJoint for i in (cp.first, cp.second))
            if not (in_arm(a) or in_arm(b)):
                continue
            if in_arm(a) and in_arm(b) and (a == b or parents[a] == b or parents[b] == a):
                continue
            keep.append((cp.first, cp.second))
        self.geom.removeAllCollisionPairs()
        for a, b in keep:
            self.geom.addCollisionPair(pin.CollisionPair(a, b))
        self.gdata = pin.GeometryData(self.geom)
        self.tool = self.model.getFrameId(config["tip_link"])
        self.tcp = pin.SE3(pin.rpy.rpyToMatrix(*config["tcp"]["rpy"]), np.array(config["tcp"]["xyz"]))

    def q(self, config):
        """pinocchio's q for a configuration by name; the joints it does not name at robot.toml's
        fixed_joints, else at 0 clamped into their limits (graspmap's rule)."""
        model, q = self.model, self.pin.neutral(self.model)
        x, y, theta = self.base
        for j in range(1, model.njoints):
            name, jm = model.names[j], model.joints[j]
            i = jm.idx_q
            if name == "root_joint":
                th = config[theta]
                q[i:i + 4] = [config[x], config[y], np.cos(th), np.sin(th)]
                continue
            v = config.get(name, self.fixed.get(name))
            if jm.nq == 2:
                v = v or 0.0
                q[i:i + 2] = [np.cos(v), np.sin(v)]
            elif jm.nq == 1:
                lo, hi = model.lowerPositionLimit[i], model.upperPositionLimit[i]
                q[i] = v if v is not None else min(max(0.0, lo), hi)
        return q

    def hand(self, config):
        self.pin.framesForwardKinematics(self.model, self.data, self.q(config))
        return self.data.oMf[self.tool] * self.tcp

    def contacts(self, config):
        self.pin.computeCollisions(self.model, self.data, self.geom, self.gdata, self.q(config), False)
        objs = self.geom.geometryObjects
        return [(objs[cp.first].name, objs[cp.second].name)
                for k, cp in enumerate(self.geom.collisionPairs)
                if self.gdata.collisionResults[k].isCollision()]

    def check(self, plan, key):
        """Every pose of `plan` (the table's and the refined): the hand on the grasp by FK of the
        named joints, no contact; how many were checked."""
        plan, checked = plan.to_dict(), 0
        for phase in ("pick", "place"):
            p = plan[phase]
            if p is None:
                continue
            for at in (p, p["whole_body"]):
                if at is None:
                    continue
                hand = self.hand(at["configuration"])
                want = np.array(p["hand_in_world"])
                assert np.linalg.norm(hand.translation - want[:3, 3]) < 1e-4, (key, phase)
                assert np.linalg.norm(hand.rotation - want[:3, :3]) < 1e-3, (key, phase)
                assert self.contacts(at["configuration"]) == [], (key, phase)
                checked += 1
        return checked


def test_the_pr2_answers_hold_by_pinocchio_and_coal(pr2, tmp_path):
    """Every PR2 configuration returned for shelves at 0.3, 0.8 and 1.4 m and for the two-tables
    task, set by joint name in pinocchio: its hand on the grasp, its right arm's meshes clear
    of the robot's own meshes, the floor and the scene (coal)."""
    robot, table = pr2
    planner = graspmap.Planner(table, robot)
    scenes = {}
    for h in (0.3, 0.8, 1.4):
        path = tmp_path / f"shelf-{h}.toml"
        path.write_text(shelf(h, "x"))
        scenes[h] = path
    scenes["two tables"] = TWO_TABLES
    answered, checked = [], 0
    for key, path in scenes.items():
        plan = planner.plan(graspmap.Scene.from_file(path))
        if plan.mode == "none":
            continue
        answered.append(key)
        pin_robot = Pinocchio("pr2", path, plan)
        checked += pin_robot.check(plan, key)
        # The check can fail: the same pose with the arm folded across the chest meets the
        # tucked left arm.
        folded = dict(r_shoulder_pan_joint=0.7, r_shoulder_lift_joint=0.0, r_upper_arm_roll_joint=0.0,
                      r_elbow_flex_joint=-2.1, r_forearm_roll_joint=0.0, r_wrist_flex_joint=-1.0,
                      r_wrist_roll_joint=0.0)
        bad = dict(plan.pick.configuration, **folded)
        assert any(a.startswith("l_") or b.startswith("l_") for a, b in pin_robot.contacts(bad)), key
    assert answered == [0.3, 0.8, 1.4, "two tables"], answered
    assert checked >= 8


def two_tables_held_above(above):
    """docs/examples/two-tables.toml with the block grasped from above `above` m over its centre
    (for TIAGo, whose fingers reach 0.10 m beyond its TCP)."""
    text = TWO_TABLES.read_text()
    grasp = "xyz = [0.0, 0.0, 0.0]\nrpy = [3.14159265, 0.0, 0.0]"
    assert grasp in text
    return text.replace(grasp, grasp.replace("0.0]\n", f"{above}]\n", 1))


def test_tiago_answers_hold_by_pinocchio_and_coal(tmp_path):
    """robots/tiago (PAL's TIAGo with its parallel gripper, from the vendor's files): shelves at
    0.3, 0.8 and 1.4 m and the two-tables task with the block held 7 cm above its centre are
    planned, the torso chosen (raised for 1.4 m); every configuration, set by joint name in
    pinocchio, has its hand on the grasp and its arm clear of the body, the floor and the scene."""
    table = written_dir(table_gen("--robot", REPO / "robots/tiago", "--preset", "coarse",
                                  "--out", tmp_path / "tables"))
    robot = graspmap.Robot.from_dir(REPO / "robots/tiago")
    assert robot.torso["joint"] == "torso_lift_joint" and robot.torso["travel"] == pytest.approx(0.35)
    planner = graspmap.Planner(graspmap.Table.open(table, robot), robot)
    scenes = {}
    for h in (0.3, 0.8, 1.4):
        scenes[h] = tmp_path / f"shelf-{h}.toml"
        scenes[h].write_text(shelf(h, "x"))
    scenes["two tables"] = tmp_path / "two-tables.toml"
    scenes["two tables"].write_text(two_tables_held_above(0.07))
    checked = 0
    for key, path in scenes.items():
        plan = planner.plan(graspmap.Scene.from_file(path))
        assert plan.mode != "none", (key, plan.reason)
        assert plan.base_joint_names == ["virtual_joint/x", "virtual_joint/y", "virtual_joint/theta"]
        if key == 1.4:
            assert plan.pick.torso > 0.2
        checked += Pinocchio("tiago", path, plan).check(plan, key)
    assert checked >= 8


def pr2_gripper(side):
    """The PR2's gripper links by box name and its finger joints open 0.5 rad (side "r" or "l")."""
    links = {"palm": "palm", "finger_left": "l_finger", "finger_right": "r_finger",
             "tip_left": "l_finger_tip", "tip_right": "r_finger_tip"}
    links = {box: f"{side}_gripper_{link}_link" for box, link in links.items()}
    fingers = {f"{side}_gripper_{f}_joint": 0.5 for f in ("l_finger", "r_finger", "l_finger_tip", "r_finger_tip")}
    return links, fingers


TIAGO_GRIPPER = ({"palm": "gripper_link", "finger_left": "gripper_left_finger_link",
                  "finger_right": "gripper_right_finger_link"},
                 {"gripper_left_finger_joint": 0.045, "gripper_right_finger_joint": 0.045})


@pytest.mark.parametrize("name, arm, gripper", [("pr2", None, pr2_gripper("r")),
                                                ("pr2", "left", pr2_gripper("l")),
                                                ("tiago", None, TIAGO_GRIPPER)])
def test_the_gripper_boxes_hold_the_gripper_meshes(name, arm, gripper):
    """A robot's gripper boxes, in its TCP frame, against the gripper's collision geometry as
    pinocchio and coal place it with the fingers open: each box holds its link's vertices (or
    box corners) and lies within 1.5 mm of their bounds."""
    import tomllib

    import pinocchio as pin

    robot = REPO / "robots" / name
    config = tomllib.loads((robot / "robot.toml").read_text())
    urdf = str(robot / config["urdf"])
    config = config if arm is None else config["arms"][arm]
    links, fingers = gripper
    model = pin.buildModelFromUrdf(urdf)
    geom = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.COLLISION, package_dirs=[str(robot)])
    data, gdata = model.createData(), pin.GeometryData(geom)
    q = pin.neutral(model)
    for joint, value in fingers.items():
        q[model.joints[model.getJointId(joint)].idx_q] = value
    pin.framesForwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, geom, gdata)
    tcp = data.oMf[model.getFrameId(config["tip_link"])] * pin.SE3(
        pin.rpy.rpyToMatrix(*config["tcp"]["rpy"]), np.array(config["tcp"]["xyz"]))
    boxes = {b["name"]: b for b in config["gripper"]["boxes"]}
    assert sorted(boxes) == sorted(links)
    for box, link in links.items():
        [k] = [k for k, g in enumerate(geom.geometryObjects) if g.name.rsplit("_", 1)[0] == link]
        shape = geom.geometryObjects[k].geometry
        if hasattr(shape, "halfSide"):
            v = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * shape.halfSide
        else:
            v = np.array(shape.vertices())
        place = tcp.inverse() * gdata.oMg[k]
        v = v @ place.rotation.T + place.translation
        centre, half = np.array(boxes[box]["center"]), np.array(boxes[box]["size"]) / 2
        lo, hi = v.min(axis=0) - (centre - half), (centre + half) - v.max(axis=0)
        assert (lo >= 0).all() and (hi >= 0).all(), (box, lo, hi)
        assert (lo < 1.5e-3).all() and (hi < 1.5e-3).all(), (box, lo, hi)


def test_the_pr2_plans_with_the_arm_that_serves_best(pr2, tmp_path):
    """One table per arm (table-gen --arm left for [arms.left]); plan_with_arms returns the best
    of the arms' plans and names its arm."""
    right_robot, right_table = pr2
    arms = graspmap.Robot.all_arms(REPO / "robots/pr2")
    assert [r.arm for r in arms] == ["right", "left"] == right_robot.arms
    left_robot = graspmap.Robot.from_dir(REPO / "robots/pr2", arm="left")
    assert left_robot.joint_names[0] == "l_shoulder_pan_joint"
    with pytest.raises(graspmap.RobotError, match="no arm `middle`"):
        graspmap.Robot.from_dir(REPO / "robots/pr2", arm="middle")
    left_dir = written_dir(table_gen("--robot", REPO / "robots/pr2", "--arm", "left", "--preset",
                                     "coarse", "--out", tmp_path))
    assert left_dir.parent.name == "pr2-left"
    with pytest.raises(graspmap.TableMismatchError):
        graspmap.Planner(graspmap.Table.open(left_dir, right_robot), right_robot)
    planners = [graspmap.Planner(right_table, right_robot),
                graspmap.Planner(graspmap.Table.open(left_dir, left_robot), left_robot)]
    scene = graspmap.Scene.from_file(TWO_TABLES)
    each = [p.plan(scene) for p in planners]
    best = graspmap.plan_with_arms(planners, scene)
    rank = {"single": 0, "two": 1, "none": 2}
    k = min(range(2), key=lambda i: (rank[each[i].mode], each[i].total or float("inf")))
    assert best.arm == ["right", "left"][k] and best.total == each[k].total
    assert best.to_dict()["arm"] == best.arm
    assert best.pick.configuration is not None

