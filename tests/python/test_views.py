"""3D views from the CLI and the package: the same bytes from both, read back by an independent
reader (glb.py) — the hand node on the JSON's hand_in_world, the table's points one per node
and per reachable pose — and the Rerun and viser layers over the same node lists."""

import json
import os
import pathlib
import socket
import subprocess
import sys

import numpy as np
import pytest

import graspmap
import graspmap.rerun
import graspmap.viser

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from glb import Glb  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[2]
BASE_POSE = pathlib.Path(os.environ.get("BASE_POSE", REPO / "target/debug/base-pose"))
TABLE_VALIDATE = pathlib.Path(
    os.environ.get("TABLE_VALIDATE", REPO / "target/debug/table-validate")
)
TABLE = REPO / "tables/reference/mobile-ur5"
EXAMPLES = ["two-tables.toml", "far-table.toml", "room.toml", "mesh-table.toml"]


@pytest.fixture(scope="module")
def planner():
    robot = graspmap.Robot.from_dir(REPO / "robots/mobile-ur5")
    table = graspmap.Table.open(TABLE, robot)
    return graspmap.Planner(table, robot), table


@pytest.mark.parametrize("example", EXAMPLES)
def test_the_cli_and_the_package_write_one_view_with_the_hand_on_the_grasp(
    example, planner, tmp_path
):
    cli = tmp_path / "cli.glb"
    out = subprocess.run(
        [str(BASE_POSE), "--table", str(TABLE), "--robot", "robots/mobile-ur5", "--scene",
         f"docs/examples/{example}", "--json", "--glb", str(cli)],
        cwd=REPO, capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stderr
    answer = json.loads(out.stdout)
    plan = planner[0].plan(graspmap.Scene.from_file(REPO / "docs/examples" / example))
    py = tmp_path / "py.glb"
    plan.to_glb(py)
    assert py.read_bytes() == cli.read_bytes(), "the package writes what the CLI writes"
    glb = Glb(cli.read_bytes())
    for phase in ("pick", "place"):
        if answer.get(phase) is None:
            continue
        want = np.array(answer[phase]["hand_in_world"])
        got = glb.z_up(f"hand/{phase}")
        assert np.abs(got[:3, 3] - want[:3, 3]).max() < 1e-5, (example, phase)
        assert np.abs(got[:3, :3] - want[:3, :3]).max() < 1e-4, (example, phase)
        # The robot stands at the returned (whole-body) base.
        wb = answer[phase]["whole_body"]["base"]
        base = glb.z_up(f"robot/{phase}/mobile_base")
        assert abs(base[0, 3] - wb["x"]) < 1e-9 and abs(base[1, 3] - wb["y"]) < 1e-9
    # Every obstacle of the scene is a node of triangles.
    scene = graspmap.Scene.from_file(REPO / "docs/examples" / example)
    for name in scene.obstacle_names:
        prims = glb.primitives(f"scene/{name}")
        assert prims and prims[0]["mode"] == 4, name
    # The view's node list (for Rerun and viser) names the file's nodes.
    names = {n["name"] for n in plan.view_nodes()}
    assert names == set(glb.world) - {"world"}


def test_the_table_view_has_a_point_per_node_and_per_reachable_pose(planner, tmp_path):
    _, table = planner
    cli = tmp_path / "cli.glb"
    out = subprocess.run(
        [str(TABLE_VALIDATE), str(table.dir), "--robot", "robots/mobile-ur5", "--quiet",
         "--fn-sample", "0", "--glb", str(cli), "--glb-poses"],
        cwd=REPO, capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    py = tmp_path / "py.glb"
    table.to_glb(py, poses=True)
    assert py.read_bytes() == cli.read_bytes()
    glb = Glb(cli.read_bytes())
    nodes = table.nodes().to_pandas()
    (points,) = glb.primitives("table/nodes")
    assert points["mode"] == 0
    xyz = glb.accessor(points["attributes"]["POSITION"])
    assert len(xyz) == len(nodes)
    assert np.abs(xyz - nodes[["x", "y", "z"]].to_numpy()).max() < 1e-6
    (poses,) = glb.primitives("table/poses")
    assert glb.json["accessors"][poses["attributes"]["POSITION"]]["count"] == table.reachable_rows
    # The home arm is drawn: its links' nodes under robot/home.
    assert any(n.startswith("robot/home/") for n in glb.world)


def test_rerun_records_every_node_of_the_view(planner, tmp_path):
    import rerun as rr

    plan = planner[0].plan(graspmap.Scene.from_file(REPO / "docs/examples/room.toml"))
    nodes = plan.view_nodes()
    rec = rr.RecordingStream("graspmap-test")
    path = tmp_path / "plan.rrd"
    rec.save(str(path))
    logged = graspmap.rerun.log(nodes, recording=rec)
    rec.flush()
    assert logged == sum(len(n["geometry"]) for n in nodes)
    # Rerun's own reader lists the entities.
    out = subprocess.run(
        [sys.executable, "-m", "rerun", "rrd", "print", str(path)],
        capture_output=True, text=True, env={**os.environ, "RERUN_ANALYTICS": "0"},
    )
    assert out.returncode == 0, out.stderr
    for entity in ("/graspmap/hand/pick", "/graspmap/scene/map", "/graspmap/drive/pick"):
        assert entity in out.stdout, entity
    assert "Mesh3D" in out.stdout and "Points3D" in out.stdout and "LineStrips3D" in out.stdout


def test_viser_serves_every_node_of_the_view(planner):
    import viser

    _, table = planner
    nodes = table.view_nodes(poses=False)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)
    try:
        handles = graspmap.viser.show(server, nodes)
        assert len(handles) == 1 + len(nodes) + sum(len(n["geometry"]) for n in nodes)
        names = {h.name for h in handles}
        assert "/graspmap/table/nodes" in names and "/graspmap/table/nodes/points0" in names
        # The point cloud holds the nodes, placed as the view places them (the identity here).
        cloud = next(h for h in handles if h.name == "/graspmap/table/nodes/points0")
        assert len(cloud.points) == len(table.nodes())
    finally:
        server.stop()
