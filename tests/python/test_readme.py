"""Every command in the README is run here (or listed below with the reason it is not), so the
README cannot rot. `cargo run [--release] -p PKG [--features F] --bin BIN -- ARGS` runs the
debug binary that tests/run-all.sh built, in a scratch directory that links the repository's
robots/ and docs/, so the walk-through's outputs (tables/, figures/) land there."""

import os
import pathlib
import re
import shlex
import subprocess

REPO = pathlib.Path(__file__).resolve().parents[2]

# Commands not run by this test, and why.
NOT_RUN = {
    "bash tests/run-all.sh": "the test command itself; CI runs it",
    "pip install ./crates/python": "run-all.sh installs the package (maturin develop) before these tests",
    "cargo bench -p graspmap-kinematics --bench kinematics": "benchmarks are not tests",
    "cargo bench -p graspmap-table-gen --bench sweep": "benchmarks are not tests",
    "cargo bench -p graspmap-query --bench query": "benchmarks are not tests",
    "python crates/python/benches/bench_planner.py": "benchmarks are not tests",
}


def sh_commands(text):
    blocks = re.findall(r"```sh\n(.*?)```", text, flags=re.S)
    return [line.strip() for b in blocks for line in b.splitlines() if line.strip()]


def readme_commands():
    return sh_commands((REPO / "README.md").read_text())


def mobile_manipulator_commands():
    """The commands of docs/bring-your-own-robot.md's "A mobile manipulator" section."""
    text = (REPO / "docs" / "bring-your-own-robot.md").read_text()
    section = text.split("## A mobile manipulator", 1)[1].split("\n## ", 1)[0]
    return sh_commands(section)


def debug_binary(cmd):
    m = re.match(r"cargo run (?:--release )?-p \S+ (?:--features \S+ )?--bin (\S+) -- (.*)", cmd)
    assert m, f"README command not understood by this test: {cmd}"
    return REPO / "target" / "debug" / m.group(1), m.group(2)


def test_every_readme_command_runs(tmp_path):
    for name in ("robots", "docs"):
        os.symlink(REPO / name, tmp_path / name)
    ran = 0
    for cmd in readme_commands():
        if cmd in NOT_RUN:
            continue
        exe, args = debug_binary(cmd)
        assert exe.is_file(), f"{exe} not built (tests/run-all.sh builds it)"
        # bash expands the README's globs (tables/mobile-ur5/v2-*) as a user's shell would.
        out = subprocess.run(["bash", "-c", f"{shlex.quote(str(exe))} {args}"], cwd=tmp_path,
                             capture_output=True, text=True)
        assert out.returncode == 0, f"{cmd}\n{out.stdout}\n{out.stderr}"
        ran += 1
        if "base-pose" in cmd:
            want = "mode: two" if "room.toml" in cmd else "mode: single"
            assert want in out.stdout, out.stdout
    assert ran >= 5
    assert list((tmp_path / "figures").glob("*.png")), "the validator wrote no figures"
    assert (tmp_path / "room.glb").read_bytes()[:4] == b"glTF", "base-pose --glb wrote no view"
    assert list((tmp_path / "tables" / "ur5").iterdir())


def test_every_robot_readme_command_runs(tmp_path):
    """The commands of each robot directory's README.md (robots/pr2, robots/tiago): their tables
    made and a plan found."""
    for name in ("robots", "docs"):
        os.symlink(REPO / name, tmp_path / name)
    planned = []
    for readme in sorted((REPO / "robots").glob("*/README.md")):
        for cmd in sh_commands(readme.read_text()):
            exe, args = debug_binary(cmd)
            out = subprocess.run(["bash", "-c", f"{shlex.quote(str(exe))} {args}"], cwd=tmp_path,
                                 capture_output=True, text=True)
            assert out.returncode == 0, f"{readme}: {cmd}\n{out.stdout}\n{out.stderr}"
            if "base-pose" in cmd:
                assert re.search(r"^mode: (single|two)", out.stdout, flags=re.M), out.stdout
                planned.append(readme.parent.name)
    assert planned == ["pr2", "tiago"], planned


def test_every_mobile_manipulator_command_runs(tmp_path):
    """The PR2 walk-through: a table per arm, then a plan with the arm that serves best, whose
    every pose names every joint."""
    import json

    for name in ("robots", "docs"):
        os.symlink(REPO / name, tmp_path / name)
    cmds = mobile_manipulator_commands()
    assert len(cmds) == 3, cmds
    for cmd in cmds:
        exe, args = debug_binary(cmd)
        out = subprocess.run(["bash", "-c", f"{shlex.quote(str(exe))} {args}"], cwd=tmp_path,
                             capture_output=True, text=True)
        assert out.returncode == 0, f"{cmd}\n{out.stdout}\n{out.stderr}"
    assert "derived from the collision geometry" in out.stderr, out.stderr
    plan = json.loads(out.stdout)
    assert plan["mode"] in ("single", "two"), plan["reason"]
    assert plan["base_joint_names"] == ["world_joint/x", "world_joint/y", "world_joint/theta"]
    assert plan["held_joints"] == {}
    assert plan["torso_joint"] == "torso_lift_joint"
    assert plan["arm"] in ("right", "left")
    assert list((tmp_path / "tables" / "pr2-left").iterdir())
    for phase in ("pick", "place"):
        p = plan[phase]
        config = p["configuration"]
        assert config["world_joint/x"] == p["base"]["x"]
        assert config["world_joint/theta"] == p["base"]["yaw"]
        assert config["torso_lift_joint"] == p["torso"] and 0.0 <= p["torso"] <= 0.33
        assert [config[n] for n in plan["joint_names"]] == p["q"]
