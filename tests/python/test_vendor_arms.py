"""The arm descriptions of example-robot-data (the PyPI wheel, pinned) sweep unedited with
`table-gen --urdf` and their own SRDF, without `--home`: the home is found from the SRDF's named
states, the zero pose or the search, and said on stderr. The Z1's SRDF disables none of the
pairs its meshes hold in contact everywhere: that run stops with a warning naming them, and the
SRDF that `--write-srdf` writes then sweeps.

The wheel (131 MB) is downloaded once into target/vendor/."""

import os
import pathlib
import subprocess
import sys
import zipfile

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
WHEEL = "example-robot-data==6.0.0"

# (name, URDF, base link, tip link, SRDF), paths under the wheel's robots/ folder.
ARMS = [
    ("ur5", "ur_description/urdf/ur5_robot.urdf", "base_link", "tool0", "ur_description/srdf/ur5.srdf"),
    ("panda", "panda_description/urdf/panda.urdf", "panda_link0", "panda_hand_tcp", "panda_description/srdf/panda.srdf"),
    ("kinova", "kinova_description/robots/kinova.urdf", "base", "j2s6s200_end_effector", "kinova_description/srdf/kinova.srdf"),
    ("xarm7", "xarm_description/urdf/xarm7.urdf", "world", "link_eef", "xarm_description/srdf/xarm7.srdf"),
]
Z1 = ("z1", "z1_description/urdf/z1.urdf", "world", "link06", "z1_description/srdf/z1.srdf")


@pytest.fixture(scope="module")
def share():
    """The wheel's `share` folder (holding `example-robot-data/`, the package of its
    `package://` paths)."""
    root = REPO / "target" / "vendor"
    share = root / "x" / "cmeel.prefix" / "share"
    if not (share / "example-robot-data").is_dir():
        root.mkdir(parents=True, exist_ok=True)
        subprocess.run(
            [sys.executable, "-m", "pip", "download", "-q", "--disable-pip-version-check",
             "--no-deps", WHEEL, "-d", str(root)],
            check=True,
        )
        (wheel,) = root.glob("example_robot_data-*.whl")
        with zipfile.ZipFile(wheel) as z:
            z.extractall(root / "x")
    return share


def sweep(share, out, urdf, base, tip, srdf, *extra):
    robots = share / "example-robot-data" / "robots"
    exe = os.environ.get("TABLE_GEN") or str(REPO / "target" / "debug" / "table-gen")
    cmd = [exe, "--urdf", str(robots / urdf), "--base-link", base, "--tip-link", tip,
           "--srdf", str(srdf if os.path.isabs(srdf) else robots / srdf),
           "--package-path", str(share), "--preset", "coarse", "--out", str(out), *extra]
    return subprocess.run(cmd, capture_output=True, text=True)


@pytest.mark.parametrize("name,urdf,base,tip,srdf", ARMS, ids=[a[0] for a in ARMS])
def test_a_vendor_arm_sweeps_without_a_home(share, tmp_path, name, urdf, base, tip, srdf):
    r = sweep(share, tmp_path, urdf, base, tip, srdf)
    assert r.returncode == 0, r.stderr
    assert "no --home given: home [" in r.stderr, r.stderr
    assert "table-gen: wrote " in r.stdout, r.stdout
    reached = int(r.stdout.split("reachable ")[1].split()[0])
    assert reached > 0, r.stdout


def test_the_kinova_state_is_turned_into_its_limits(share, tmp_path):
    name, urdf, base, tip, srdf = ARMS[2]
    r = sweep(share, tmp_path, urdf, base, tip, srdf, "--quiet")
    assert r.returncode == 0, r.stderr
    assert "named state `arm_up`" in r.stderr and "wrapped by whole turns" in r.stderr, r.stderr


def test_the_z1_srdf_is_named_and_the_written_one_sweeps(share, tmp_path):
    name, urdf, base, tip, srdf = Z1
    written = tmp_path / "z1.srdf"
    r = sweep(share, tmp_path / "out", urdf, base, tip, srdf, "--write-srdf", str(written))
    assert r.returncode == 2, r.stderr
    assert "the SRDF does not disable link00–link02" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()
    text = written.read_text()
    assert 'link1="link00" link2="link02" reason="Always"' in text, text
    assert "<group_state" in text, text
    r = sweep(share, tmp_path / "out", urdf, base, tip, written)
    assert r.returncode == 0, r.stderr
    assert "no --home given" in r.stderr and "named state" in r.stderr, r.stderr
