"""Benchmark of the Python package against the Rust crate on the same inputs, in the same run.

    cargo bench -p graspmap-query --bench query      # once: generates the paper-preset table
    pip install ./crates/python                      # the release build of the package
    python crates/python/benches/bench_planner.py

Plans the query bench's scene files (crates/query/benches/scenes/: 60 "single" and 60 "two"
scenes) with graspmap.Planner(table, robot) (the default options: RMRC and the whole-body
refinement) and with the Rust Planner::plan (the example plan_files, release build), and loads
the paper-preset mobile-ur5 table with graspmap.Table.open and with the Rust TableIndex::load.
The two sides alternate (Rust, Python, Rust, Python, ...) so that the machine's other work lands
on both. Per scene the fastest of all its plans counts (what the scene costs, without the
interruptions of a shared machine); per set the median over its scenes. Also printed: the
binding's own overhead per call, Python's wall time around plan() minus the Rust time inside
the same call (Plan.elapsed_ms).
"""

import argparse
import json
import pathlib
import platform
import statistics
import subprocess
import sys
import time

import graspmap

REPO = pathlib.Path(__file__).resolve().parents[3]
SCENES = REPO / "crates/query/benches/scenes"


def cpu_model():
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def rust_peer():
    subprocess.run(
        ["cargo", "build", "--release", "-q", "-p", "graspmap-query", "--example", "plan_files"],
        cwd=REPO, check=True)
    return REPO / "target/release/examples/plan_files"


def run_rust(exe, table, robot, files, rounds, loads):
    out = subprocess.run([str(exe), str(table), str(robot), str(rounds), str(loads)]
                         + [str(f) for f in files], cwd=REPO, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def run_python(table_path, robot, scenes, rounds, loads):
    load_s = []
    for _ in range(loads):
        t0 = time.perf_counter()
        table = graspmap.Table.open(table_path, robot)
        load_s.append(time.perf_counter() - t0)
    planner = graspmap.Planner(table, robot)
    wall = {f: [] for f, _ in scenes}
    overhead_us = []
    for _ in range(rounds):
        for f, scene in scenes:
            t0 = time.perf_counter()
            plan = planner.plan(scene)
            ms = (time.perf_counter() - t0) * 1e3
            wall[f].append(ms)
            overhead_us.append((ms - plan.elapsed_ms) * 1e3)
    return load_s, wall, overhead_us


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", default=str(REPO / "target/bench-tables/mobile-ur5"),
                    help="the paper-preset table, or the folder holding it (default: the query bench's)")
    ap.add_argument("--robot", default=str(REPO / "robots/mobile-ur5"))
    ap.add_argument("--rounds", type=int, default=3, help="plans of each scene per side and alternation")
    ap.add_argument("--loads", type=int, default=3, help="table loads per side and alternation")
    ap.add_argument("--alternations", type=int, default=2)
    args = ap.parse_args()

    files = {s: sorted(SCENES.glob(f"{s}-*.toml")) for s in ("single", "two")}
    all_files = files["single"] + files["two"]
    assert len(all_files) == 120, f"expected 120 scenes in {SCENES}"
    robot = graspmap.Robot.from_dir(args.robot)
    scenes = [(str(f), graspmap.Scene.from_file(f)) for f in all_files]
    exe = rust_peer()

    rust_load, py_load, overhead = [], [], []
    rust_ms = {str(f): [] for f in all_files}
    py_ms = {str(f): [] for f in all_files}
    for _ in range(args.alternations):
        r = run_rust(exe, args.table, args.robot, all_files, args.rounds, args.loads)
        rust_load += r["load_s"]
        for f, t in r["plan_ms"].items():
            rust_ms[f] += t
        load_s, wall, over = run_python(args.table, robot, scenes, args.rounds, args.loads)
        py_load += load_s
        for f, t in wall.items():
            py_ms[f] += t
        overhead += over

    print(f"graspmap {graspmap.__version__}, Python {platform.python_version()}, CPU {cpu_model()}")
    print(f"table: {graspmap.Table.open(args.table, robot)!r}")
    n = len(rust_load)
    print(f"table load: Rust TableIndex::load best {min(rust_load):.3f} s, median {statistics.median(rust_load):.3f} s; "
          f"Python Table.open best {min(py_load):.3f} s, median {statistics.median(py_load):.3f} s ({n} loads each); "
          f"ratio of bests {min(py_load) / min(rust_load):.3f}")
    for s in ("single", "two"):
        fs = [str(f) for f in files[s]]
        rb = [min(rust_ms[f]) for f in fs]
        pb = [min(py_ms[f]) for f in fs]
        ratios = sorted(p / r for p, r in zip(pb, rb))
        print(f"{s} scenes: per-scene best of {len(rust_ms[fs[0]])} median Rust {statistics.median(rb):.3f} ms, "
              f"Python {statistics.median(pb):.3f} ms, ratio of medians {statistics.median(pb) / statistics.median(rb):.3f}; "
              f"per-scene ratio median {statistics.median(ratios):.3f}, p90 {ratios[len(ratios) * 9 // 10]:.3f}")
    overhead.sort()
    print(f"binding overhead per plan() (Python wall minus the Rust time of the same call): median "
          f"{statistics.median(overhead):.1f} µs, p90 {overhead[len(overhead) * 9 // 10]:.1f} µs ({len(overhead)} calls)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
