"""The same tour in pandas (with pyarrow): reachability index per node, coverage by height, the
widest β ranges, and the joint values of the best-conditioned pose.

    python docs/analysis/pandas_tour.py TABLE_DIR
"""

import json
import math
import pathlib
import sys

import numpy as np
import pandas as pd


def main():
    d = pathlib.Path(sys.argv[1])
    grasps = pd.concat([pd.read_parquet(p) for p in sorted(d.glob("grasps*.parquet"))])
    nodes = pd.concat([pd.read_parquet(p) for p in sorted(d.glob("nodes*.parquet"))])
    betas = pd.concat([pd.read_parquet(p) for p in sorted(d.glob("beta_ranges*.parquet"))])
    manifest = json.loads((d / "manifest.json").read_text())
    print(f"table {manifest['table_id']}: {len(grasps)} poses, {int(grasps['reachable'].sum())} reachable")

    index = grasps.groupby("node_id")["reachable"].mean()
    stored = nodes.set_index("node_id")["reachability_index"]
    print(f"reachability index per node: mean {index.mean():.3f}, "
          f"largest difference from nodes.parquet {float((index - stored).abs().max()):.2e}")

    nodes = nodes.assign(height=nodes["z"].round(2), radius=np.hypot(nodes["x"], nodes["y"]))
    cov = nodes.groupby("height")["reachability_index"].mean()
    print("coverage by height (m):")
    for h, c in cov.items():
        print(f"  z {h:+.2f}  coverage {c:.2f}")

    step = manifest["sampling"]["orientations"].get("beta_step_deg") or 0
    betas = betas.assign(width_deg=np.degrees(betas["beta_max"] - betas["beta_min"]) + step)
    top = betas.sort_values(["width_deg", "node_id", "alpha"], ascending=[False, True, True]).head(5)
    print("widest beta ranges:")
    for _, row in top.iterrows():
        print(f"  node {int(row['node_id'])} alpha {math.degrees(row['alpha']):.0f} deg: {row['width_deg']:.0f} deg")

    reach = grasps[grasps["reachable"]]
    best = reach.loc[reach["manipulability"].idxmax()]
    q = np.asarray(best["q"])  # a fixed-size list arrives as a numpy array
    print(f"best-conditioned pose: node {best['node_id']} orientation {best['orient_id']}, "
          f"manipulability {best['manipulability']:.4f}, q = {np.round(q, 3).tolist()}")


if __name__ == "__main__":
    main()
