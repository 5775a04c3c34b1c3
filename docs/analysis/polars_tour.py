"""A tour of a grasp table in Polars: load, reachability index per node, coverage by height,
the widest β ranges, and a coverage plot.

    python docs/analysis/polars_tour.py TABLE_DIR [coverage.png]

TABLE_DIR is a table directory (tables/<robot>/<table-id>/), sharded or not; try the committed
tables/reference/mobile-ur5/<table-id>/. Columns and units: docs/table-format.md.
"""

import json
import math
import pathlib
import sys

import polars as pl


def load(d):
    """All parts of each file kind as one frame (a sharded table has grasps-K-of-N.parquet)."""
    grasps = pl.read_parquet(sorted(d.glob("grasps*.parquet")))
    nodes = pl.read_parquet(sorted(d.glob("nodes*.parquet")))
    betas = pl.read_parquet(sorted(d.glob("beta_ranges*.parquet")))
    manifest = json.loads((d / "manifest.json").read_text())
    return grasps, nodes, betas, manifest


def main():
    d = pathlib.Path(sys.argv[1])
    png = pathlib.Path(sys.argv[2]) if len(sys.argv) > 2 else None
    grasps, nodes, betas, manifest = load(d)
    print(f"table {manifest['table_id']} of {manifest['robot']}: "
          f"{grasps.height} poses at {nodes.height} nodes, "
          f"{grasps['reachable'].sum()} reachable ({grasps['reachable'].mean():.1%})")

    # Reachability index per node, computed from the grasps and checked against nodes.parquet.
    index = (grasps.group_by("node_id")
                   .agg(pl.col("reachable").mean().alias("index"))
                   .sort("node_id")
                   .join(nodes.select("node_id", "reachability_index"), on="node_id"))
    worst = (index["index"] - index["reachability_index"]).abs().max()
    print(f"reachability index per node: mean {index['index'].mean():.3f}, "
          f"largest difference from nodes.parquet {worst:.2e}")

    # Coverage by height: the paper's annulus R_min..R_max of reachable nodes at each height.
    cov = (nodes.with_columns(pl.col("z").round(2).alias("height"),
                              (pl.col("x") ** 2 + pl.col("y") ** 2).sqrt().alias("radius"))
                .group_by("height")
                .agg(pl.col("reachability_index").mean().alias("coverage"),
                     pl.col("radius").filter(pl.col("reachable_count") > 0).min().alias("r_min"),
                     pl.col("radius").filter(pl.col("reachable_count") > 0).max().alias("r_max"))
                .sort("height"))
    print("coverage by height (m):")
    for row in cov.iter_rows(named=True):
        r = "-" if row["r_min"] is None else f"{row['r_min']:.2f}..{row['r_max']:.2f}"
        print(f"  z {row['height']:+.2f}  coverage {row['coverage']:.2f}  annulus {r}")

    # The widest β ranges (the paper's Table 1 rows with the most freedom about x_n).
    step = manifest["sampling"]["orientations"].get("beta_step_deg")
    widest = (betas.with_columns(((pl.col("beta_max") - pl.col("beta_min")) * 180 / math.pi
                                  + (step or 0)).alias("width_deg"))
                   .sort(["width_deg", "node_id", "alpha"], descending=[True, False, False])
                   .head(5))
    print("widest beta ranges:")
    for row in widest.iter_rows(named=True):
        print(f"  node {row['node_id']} at ({row['x']:.2f}, {row['y']:.2f}, {row['z']:.2f}) "
              f"alpha {math.degrees(row['alpha']):.0f} deg: {row['width_deg']:.0f} deg")

    if png is not None:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        n = nodes.with_columns((pl.col("x") ** 2 + pl.col("y") ** 2).sqrt().alias("radius"))
        fig, ax = plt.subplots(figsize=(6, 4.5))
        sc = ax.scatter(n["radius"], n["z"], c=n["reachability_index"], cmap="viridis", s=14,
                        vmin=0, vmax=1)
        ax.set_xlabel("horizontal distance from the arm base axis (m)")
        ax.set_ylabel("height in the arm base frame (m)")
        ax.set_title(f"{manifest['robot']}: reachability index per node")
        fig.colorbar(sc, label="reachability index")
        fig.savefig(png, dpi=120, bbox_inches="tight")
        print(f"wrote {png}")


if __name__ == "__main__":
    main()
