"""The viewer page (docs/viewer/index.html) in a real browser: headless Chromium opens the page
with the shipped examples' views served on localhost, reports the model loaded with every node
of the file and no console error, and its screenshot shows the robot's and the scene's colours.

Chromium is Debian's package (`apt-get install chromium`; .ci/run installs it). Without it the
test is skipped, unless GRASPMAP_REQUIRE_BROWSER=1 (set by .ci/run), when it fails. The
screenshots are kept in target/viewer-shots/ (docs/ has one of each kind)."""

import functools
import http.server
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import threading

import numpy as np
import pytest
from PIL import Image

import graspmap

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from glb import Glb  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[2]
SHOTS = REPO / "target/viewer-shots"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# The flags a closed network needs (no background connections, no first-run dialogs) and
# software WebGL (SwiftShader): the machine's own rule for headless Chromium.
FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--window-size=1200,800",
    "--virtual-time-budget=20000", "--enable-logging=stderr", "--v=0",
]

if CHROMIUM is None:
    if os.environ.get("GRASPMAP_REQUIRE_BROWSER") == "1":
        raise RuntimeError("GRASPMAP_REQUIRE_BROWSER=1 but no chromium on PATH")
    pytest.skip("no chromium on PATH (apt-get install chromium)", allow_module_level=True)


@pytest.fixture(scope="module")
def served():
    """A localhost server of a directory holding the page and the examples' views."""
    root = pathlib.Path(tempfile.mkdtemp(prefix="graspmap-viewer-"))
    for f in ("index.html", "viewer.js"):
        shutil.copy(REPO / "docs/viewer" / f, root / f)
    robot = graspmap.Robot.from_dir(REPO / "robots/mobile-ur5")
    table = graspmap.Table.open(REPO / "tables/reference/mobile-ur5", robot)
    planner = graspmap.Planner(table, robot)
    for name in ("two-tables", "room"):
        scene = graspmap.Scene.from_file(REPO / f"docs/examples/{name}.toml")
        planner.plan(scene).to_glb(root / f"{name}.glb")
    table.to_glb(root / "table.glb", poses=True)
    handler = functools.partial(QuietHandler, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield root, f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    shutil.rmtree(root)


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def chromium(*args):
    profile = tempfile.mkdtemp(prefix="graspmap-chromium-")
    try:
        return subprocess.run(
            [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
            capture_output=True, text=True, timeout=180,
        )
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def console_errors(dom, stderr):
    """The page's console errors: the count the page keeps of console.error calls
    (`data-errors`), and the uncaught exceptions Chromium logs (its CONSOLE lines give every
    level as INFO, so console.error is told by the page, not by the log)."""
    counted = re.search(r'<body[^>]*data-errors="(\d+)"', dom)
    uncaught = [line for line in stderr.splitlines() if "CONSOLE" in line and "Uncaught" in line]
    return ([f"{counted.group(1)} console.error calls"] if counted else []) + uncaught


def open_page(served, name):
    """The page's state, its status line, the console errors and the screenshot (RGB array)."""
    root, url = served
    page = f"{url}/index.html?file={name}.glb"
    dom = chromium("--dump-dom", page)
    state = re.search(r'<body[^>]*data-state="(\w+)"', dom.stdout)
    status = re.search(r'<div id="status">([^<]*)</div>', dom.stdout)
    SHOTS.mkdir(parents=True, exist_ok=True)
    shot = SHOTS / f"{name}.png"
    taken = chromium(f"--screenshot={shot}", page)
    assert shot.is_file(), taken.stderr[-2000:]
    pixels = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    return (
        state.group(1) if state else None,
        status.group(1) if status else "",
        console_errors(dom.stdout, dom.stderr) + console_errors("", taken.stderr),
        pixels,
        Glb((root / f"{name}.glb").read_bytes()),
    )


def count(pixels, rule):
    """Pixels of the 3D viewport (right of the node tree) that satisfy `rule(r, g, b)`."""
    view = pixels[:, 280:, :]
    r, g, b = view[..., 0], view[..., 1], view[..., 2]
    return int(rule(r, g, b).sum())


def grey(r, g, b):
    """The robot's grey, shaded (darker than the floor and the background)."""
    hi = np.maximum(np.maximum(r, g), b)
    lo = np.minimum(np.minimum(r, g), b)
    return (hi - lo < 16) & (lo > 70) & (hi < 212)


@pytest.mark.parametrize("name", ["two-tables", "room"])
def test_the_page_shows_a_plan(served, name):
    state, status, errors, pixels, glb = open_page(served, name)
    assert state == "loaded", status
    assert errors == []
    # Every node of the file is loaded (the page counts the glTF nodes it placed).
    assert f"loaded {len(glb.json['nodes'])} nodes" in status, status
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 200, "not blank"
    # The robot's grey, the tables' brown, the footprint-refused candidates' red.
    assert count(pixels, grey) > 1500
    brown = lambda r, g, b: (r > g + 15) & (g > b + 10) & (r - b > 45) & (r < 235)  # noqa: E731
    assert count(pixels, brown) > 3000
    red = lambda r, g, b: (r > 170) & (g < 90) & (b < 90)  # noqa: E731
    assert count(pixels, red) > 20


def test_the_page_shows_a_table(served):
    state, status, errors, pixels, glb = open_page(served, "table")
    assert state == "loaded", status
    assert errors == []
    assert f"loaded {len(glb.json['nodes'])} nodes" in status, status
    # The nodes in viridis (blues to greens to yellow) beside the grey arm.
    assert count(pixels, grey) > 1000
    viridis = lambda r, g, b: (g > r + 25) & (np.abs(g - b) < 120) & (b > 20)  # noqa: E731
    assert count(pixels, viridis) > 300


def test_a_missing_file_and_a_broken_one_are_reported_by_the_page(served):
    root, url = served
    dom = chromium("--dump-dom", f"{url}/index.html?file=missing.glb")
    assert re.search(r'<body[^>]*data-state="error"', dom.stdout), dom.stdout[-1500:]
    # A file cut short: the loader's error reaches the page's state.
    (root / "broken.glb").write_bytes((root / "room.glb").read_bytes()[:5000])
    dom = chromium("--dump-dom", f"{url}/index.html?file=broken.glb")
    assert re.search(r'<body[^>]*data-state="error"', dom.stdout), dom.stdout[-1500:]
    # The console-error count is read: a page that logs one is caught.
    (root / "noisy.html").write_text(
        (root / "index.html").read_text().replace(
            '<script src="viewer.js"></script>',
            '<script src="viewer.js"></script><script>console.error("a test error")</script>',
        )
    )
    dom = chromium("--dump-dom", f"{url}/noisy.html?file=room.glb")
    assert console_errors(dom.stdout, dom.stderr) == ["1 console.error calls"]
