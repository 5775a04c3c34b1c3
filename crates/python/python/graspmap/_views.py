"""The node lists of ``Plan.view_nodes()`` and ``Table.view_nodes()`` as numpy arrays, with each
node's transform relative to its parent: what the Rerun and viser layers share. The geometry is
the Rust view's (``graspmap_view``); nothing here makes any."""

from __future__ import annotations

from typing import Any, Dict, Iterator, List, Tuple

import numpy as np


def parent_name(name: str) -> str:
    """The parent path of a node name: ``robot/pick`` for ``robot/pick/base_link``, ``""`` at the
    top."""
    return name.rsplit("/", 1)[0] if "/" in name else ""


def local_transforms(nodes: List[Dict[str, Any]]) -> Iterator[Tuple[Dict[str, Any], np.ndarray]]:
    """Each node with its 4 × 4 transform relative to the node its name's parent path names (the
    world when there is none): the hierarchy Rerun's entity paths and viser's scene names
    compose."""
    world = {n["name"]: np.asarray(n["world"], dtype=np.float64) for n in nodes}
    for n in nodes:
        up = world.get(parent_name(n["name"]))
        w = world[n["name"]]
        yield n, (w if up is None else np.linalg.inv(up) @ w)


def arrays(item: Dict[str, Any]) -> Dict[str, np.ndarray]:
    """One geometry item's bytes as arrays: ``positions`` (N × 3 float32), ``indices`` (M × 3
    uint32, meshes), ``colours`` (N × 4 uint8, points), ``colour`` (4 uint8, meshes and
    lines)."""
    out: Dict[str, np.ndarray] = {
        "positions": np.frombuffer(item["positions"], dtype="<f4").reshape(-1, 3)
    }
    if "indices" in item:
        out["indices"] = np.frombuffer(item["indices"], dtype="<u4").reshape(-1, 3)
    if "colours" in item:
        out["colours"] = np.frombuffer(item["colours"], dtype=np.uint8).reshape(-1, 4)
    if "colour" in item:
        out["colour"] = np.asarray(item["colour"], dtype=np.uint8)
    return out


def quaternion_wxyz(m: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of the rotation block of ``m`` (Shepperd's method)."""
    r = m[:3, :3]
    t = np.trace(r)
    if t > 0.0:
        s = 2.0 * np.sqrt(1.0 + t)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = 2.0 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif r[1, 1] > r[2, 2]:
        s = 2.0 * np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    q = np.asarray(q)
    return q / np.linalg.norm(q)
