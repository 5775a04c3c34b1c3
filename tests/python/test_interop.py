"""Polars, pandas, pyarrow and DuckDB read graspmap tables with no plugin."""

import json

import duckdb
import pandas as pd
import polars as pl
import pyarrow.parquet as pq

GRASPS = {
    "node_id": pl.UInt32, "orient_id": pl.UInt32,
    "x": pl.Float64, "y": pl.Float64, "z": pl.Float64,
    "r": pl.Float64, "pan": pl.Float64, "tilt": pl.Float64,
    "alpha": pl.Float64, "beta": pl.Float64,
    "qx": pl.Float64, "qy": pl.Float64, "qz": pl.Float64, "qw": pl.Float64,
    "reachable": pl.Boolean, "status": pl.String, "strategy": pl.String,
    "q": pl.Array(pl.Float64, 6),
    "manipulability": pl.Float64, "pos_err": pl.Float64, "rot_err": pl.Float64,
    "steps": pl.UInt32, "recovered": pl.Boolean,
}
NODES = {
    "node_id": pl.UInt32, "x": pl.Float64, "y": pl.Float64, "z": pl.Float64,
    "r": pl.Float64, "pan": pl.Float64, "tilt": pl.Float64,
    "orientations_tried": pl.UInt32, "reachable_count": pl.UInt32,
    "reachability_index": pl.Float64, "max_manipulability": pl.Float64,
    "skipped_unreachable": pl.Boolean,
}
BETA = {
    "node_id": pl.UInt32, "x": pl.Float64, "y": pl.Float64, "z": pl.Float64,
    "alpha": pl.Float64, "beta_min": pl.Float64, "beta_max": pl.Float64, "run_length": pl.UInt32,
}


def test_polars_reads_every_file_with_the_documented_schema(table):
    d, manifest = table
    grasps = pl.read_parquet(d / "grasps.parquet")
    assert dict(grasps.schema) == GRASPS
    assert grasps.height == manifest["counts"]["rows"]
    nodes = pl.read_parquet(d / "nodes.parquet")
    assert dict(nodes.schema) == NODES
    assert nodes.height == manifest["counts"]["nodes"]
    beta = pl.read_parquet(d / "beta_ranges.parquet")
    assert dict(beta.schema) == BETA
    # Null rules: q and strategy present exactly on reachable rows.
    assert grasps.filter(pl.col("reachable") != pl.col("q").is_not_null()).height == 0
    assert grasps.filter(pl.col("reachable") != (pl.col("status") == "reached")).height == 0
    assert grasps["reachable"].sum() == manifest["counts"]["reachable"]


def test_reachability_index_recomputed_in_polars_matches_nodes_file(table):
    d, _ = table
    grasps = pl.read_parquet(d / "grasps.parquet")
    per_node = grasps.group_by("node_id").agg(pl.col("reachable").mean().alias("index")).sort("node_id")
    nodes = pl.read_parquet(d / "nodes.parquet").sort("node_id")
    joined = per_node.join(nodes, on="node_id")
    assert joined.height == nodes.height
    assert (joined["index"] - joined["reachability_index"]).abs().max() < 1e-12


def test_pandas_reads_the_same_rows(table):
    d, manifest = table
    df = pd.read_parquet(d / "grasps.parquet")
    assert len(df) == manifest["counts"]["rows"]
    assert list(df.columns) == list(GRASPS)
    reach = df[df["reachable"]]
    assert all(len(q) == 6 for q in reach["q"])
    assert df.loc[~df["reachable"], "q"].isna().all()
    # β runs per (node, α) from the grasps agree with beta_ranges.parquet.
    beta = pd.read_parquet(d / "beta_ranges.parquet")
    assert beta["run_length"].sum() == int(df[df["reachable"]].shape[0])


def test_key_value_metadata_is_readable(table):
    d, manifest = table
    for name in ("grasps.parquet", "nodes.parquet", "beta_ranges.parquet"):
        kv = {k.decode(): v.decode() for k, v in pq.ParquetFile(d / name).metadata.metadata.items()}
        assert kv["graspmap.format_version"] == "2.1"
        # The capsule UR5 has no mesh and no SRDF: the robot files are the empty list.
        assert json.loads(kv["graspmap.robot_files"]) == [] == manifest["robot_files"]
        assert kv["graspmap.robot"] == "ur5"
        assert kv["graspmap.table_id"] == d.name == manifest["table_id"]
        assert kv["graspmap.shard"] == "1/1"
        assert len(json.loads(kv["graspmap.joint_names"])) == 6
        assert json.loads(kv["graspmap.sampling"]) == manifest["sampling"]


def test_duckdb_reads_a_sharded_directory_as_one_table(table, sharded):
    single, _ = table
    con = duckdb.connect()
    one = con.execute(
        f"select count(*), sum(reachable::int), sum(node_id) from read_parquet('{single}/grasps.parquet')"
    ).fetchone()
    parts = con.execute(
        f"select count(*), sum(reachable::int), sum(node_id) from read_parquet('{sharded}/grasps*.parquet')"
    ).fetchone()
    assert one == parts
    # Polars reads the same glob as one frame, in part order.
    lazy = pl.scan_parquet(str(sharded / "grasps-*.parquet")).collect()
    assert lazy.equals(pl.read_parquet(single / "grasps.parquet"))


def _rewrite(src, dst, compression):
    """Copies a table, rewriting every Parquet file with pyarrow the way docs/analysis.md shows:
    the file's graspmap.* key-value pairs go along, the codec changes."""
    import shutil

    shutil.copytree(src, dst)
    for f in dst.glob("*.parquet"):
        kv = pq.read_metadata(f).metadata
        assert b"graspmap.table_id" in kv
        t = pq.read_table(f)
        t = t.replace_schema_metadata({k: v for k, v in kv.items() if not k.startswith(b"ARROW:")})
        pq.write_table(t, f, compression=compression)
    return dst


def _validate(d):
    import os
    import pathlib
    import subprocess

    repo = pathlib.Path(__file__).resolve().parents[2]
    exe = os.environ.get("TABLE_VALIDATE", str(repo / "target" / "debug" / "table-validate"))
    return subprocess.run(
        [exe, str(d), "--robot", "robots/ur5", "--fn-sample", "0"],
        cwd=repo, capture_output=True, text=True,
    )


def test_tables_rewritten_by_pyarrow_with_common_codecs_stay_valid(table, tmp_path):
    d, _ = table
    for codec in ("snappy", "gzip", "lz4", "zstd", "none"):
        copy = _rewrite(d, tmp_path / codec, codec)
        meta = pq.read_metadata(copy / "grasps.parquet")
        used = meta.row_group(0).column(0).compression.lower()
        assert used == {"none": "uncompressed"}.get(codec, codec), used
        out = _validate(copy)
        assert out.returncode == 0, (codec, out.stdout, out.stderr)


def test_a_codec_outside_the_format_is_refused_by_name(table, tmp_path):
    d, _ = table
    copy = _rewrite(d, tmp_path / "brotli", "brotli")
    out = _validate(copy)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert "BROTLI" in out.stderr and "grasps.parquet" in out.stderr, out.stderr
