"""Log a plan's or a table's 3D view to a Rerun recording (``pip install graspmap[rerun]``).

::

    import rerun as rr
    import graspmap.rerun

    rr.init("pick", spawn=True)          # or rr.save("pick.rrd")
    graspmap.rerun.log(plan.view_nodes())

Each node of the view becomes the entity ``<prefix>/<node name>`` (``graspmap/robot/pick/
base_link``) with its transform relative to its parent; meshes are ``Mesh3D``, points
``Points3D``, lines ``LineStrips3D``, in the view's colours. The prefix entity holds the
z-up view coordinates. The geometry is the Rust view's (``Plan.view_nodes``)."""

from __future__ import annotations

from typing import Any, Dict, List, Optional

from graspmap._views import arrays, local_transforms

#: Radius (m) of the points of ``table/nodes`` and the candidates in the recording.
POINT_RADIUS = 0.008


def log(
    nodes: List[Dict[str, Any]],
    *,
    prefix: str = "graspmap",
    recording: Optional[Any] = None,
) -> int:
    """Logs ``nodes`` (``Plan.view_nodes()`` or ``Table.view_nodes()``) under ``prefix`` as static
    entities of ``recording`` (the global one when None). Returns the number of entities with
    geometry logged."""
    import rerun as rr

    kw = {"recording": recording} if recording is not None else {}
    rr.log(prefix, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, **kw)
    logged = 0
    for node, local in local_transforms(nodes):
        path = f"{prefix}/{node['name']}"
        rr.log(
            path,
            rr.Transform3D(translation=local[:3, 3], mat3x3=local[:3, :3]),
            static=True,
            **kw,
        )
        items = node["geometry"]
        for i, item in enumerate(items):
            a = arrays(item)
            entity = path if len(items) == 1 else f"{path}/{item['kind']}{i}"
            if item["kind"] == "mesh":
                archetype = rr.Mesh3D(
                    vertex_positions=a["positions"],
                    triangle_indices=a["indices"],
                    albedo_factor=a["colour"],
                )
            elif item["kind"] == "points":
                archetype = rr.Points3D(a["positions"], colors=a["colours"], radii=POINT_RADIUS)
            else:
                archetype = rr.LineStrips3D(a["positions"].reshape(-1, 2, 3), colors=a["colour"])
            rr.log(entity, archetype, static=True, **kw)
            logged += 1
    return logged
