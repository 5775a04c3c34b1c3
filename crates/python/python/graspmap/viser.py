"""Serve a plan's or a table's 3D view with viser (``pip install graspmap[viser]``).

::

    import viser
    import graspmap.viser

    server = viser.ViserServer()
    graspmap.viser.show(server, plan.view_nodes())   # then open http://localhost:8080

Each node of the view becomes the scene node ``/<prefix>/<node name>``, placed relative to its
parent; meshes, point clouds and line segments in the view's colours, z up. The geometry is the
Rust view's (``Plan.view_nodes``)."""

from __future__ import annotations

from typing import Any, Dict, List

from graspmap._views import arrays, local_transforms, quaternion_wxyz

#: Size (m) of the points of ``table/nodes`` and the candidates.
POINT_SIZE = 0.015


def show(server: Any, nodes: List[Dict[str, Any]], *, prefix: str = "graspmap") -> List[Any]:
    """Adds ``nodes`` (``Plan.view_nodes()`` or ``Table.view_nodes()``) to ``server``'s scene
    under ``/prefix``; returns the handles, one per node and per geometry item."""
    scene = server.scene
    scene.set_up_direction("+z")
    handles = [scene.add_frame(f"/{prefix}", show_axes=False)]
    for node, local in local_transforms(nodes):
        name = f"/{prefix}/{node['name']}"
        pose = {"wxyz": tuple(quaternion_wxyz(local)), "position": tuple(local[:3, 3])}
        handles.append(scene.add_frame(name, show_axes=False, **pose))
        for i, item in enumerate(node["geometry"]):
            a = arrays(item)
            part = f"{name}/{item['kind']}{i}"
            if item["kind"] == "mesh":
                c = a["colour"]
                handles.append(
                    scene.add_mesh_simple(
                        part,
                        vertices=a["positions"],
                        faces=a["indices"],
                        color=tuple(int(v) for v in c[:3]),
                        opacity=float(c[3]) / 255.0 if c[3] < 255 else None,
                        flat_shading=True,
                        side="double",
                    )
                )
            elif item["kind"] == "points":
                handles.append(
                    scene.add_point_cloud(
                        part,
                        points=a["positions"],
                        colors=a["colours"][:, :3],
                        point_size=POINT_SIZE,
                    )
                )
            else:
                c = a["colour"]
                handles.append(
                    scene.add_line_segments(
                        part,
                        points=a["positions"].reshape(-1, 2, 3),
                        colors=tuple(int(v) for v in c[:3]),
                    )
                )
    return handles
