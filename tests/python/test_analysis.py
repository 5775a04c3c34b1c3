"""The analysis scripts of docs/analysis/ run against the committed reference table."""

import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[2]


def reference_table():
    tables = [p for p in (REPO / "tables/reference/mobile-ur5").iterdir() if (p / "manifest.json").is_file()]
    assert len(tables) == 1
    return tables[0]


def run(script, *args):
    out = subprocess.run([sys.executable, str(REPO / "docs/analysis" / script), *map(str, args)],
                         capture_output=True, text=True, cwd=REPO)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_polars_tour_computes_and_plots(tmp_path):
    png = tmp_path / "coverage.png"
    out = run("polars_tour.py", reference_table(), png)
    assert "of mobile-ur5: 10368 poses at 144 nodes" in out
    # The index recomputed from grasps.parquet agrees with nodes.parquet.
    assert "largest difference from nodes.parquet 0.00e+00" in out
    assert out.count("  z ") >= 10 and "annulus" in out
    assert "widest beta ranges:" in out
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_pandas_tour_agrees_with_polars():
    table = reference_table()
    pl_out = run("polars_tour.py", table)
    pd_out = run("pandas_tour.py", table)
    pick = lambda text: [l for l in text.splitlines() if l.startswith("reachability index")]
    assert pick(pl_out) == pick(pd_out)
    assert "best-conditioned pose" in pd_out
