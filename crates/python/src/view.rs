//! 3D views from Python: `Plan.to_glb`, `Table.to_glb`, and the node lists the `graspmap.rerun`
//! and `graspmap.viser` layers draw (one scene description, the Rust one).

use std::path::Path;

use graspmap_view::{Geometry, View};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use crate::errors;

/// Writes `view` to `path` (atomically); an I/O failure raises graspmap.Error naming the file.
pub fn write(py: Python<'_>, view: &View, path: &Path) -> PyResult<()> {
    py.detach(|| view.write_glb(path)).map_err(|e| {
        errors::raise(
            py,
            None,
            e.to_string(),
            Some(path.display().to_string()),
            None,
        )
    })
}

/// `view` as a list of dicts, parents before children: `name`, `parent` (a name or None),
/// `world` (the 4 × 4 world transform, z up, row-major nested lists) and `geometry`, a list of
/// dicts with `kind` ("mesh", "points" or "lines"), `positions` (float32 x, y, z bytes, node
/// frame, m), for a mesh `indices` (uint32 bytes, three per triangle), for points `colours`
/// (uint8 sRGB r, g, b, a bytes, one per point), for a mesh and lines `colour` (r, g, b, a).
pub fn nodes<'py>(py: Python<'py>, view: &View) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for (node, world) in view.nodes().iter().zip(view.world_poses()) {
        let d = PyDict::new(py);
        d.set_item("name", &node.name)?;
        d.set_item("parent", node.parent.map(|p| view.node(p).name.clone()))?;
        let m = world.to_isometry().to_homogeneous();
        let rows: Vec<Vec<f64>> = (0..4)
            .map(|r| (0..4).map(|c| m[(r, c)]).collect())
            .collect();
        d.set_item("world", rows)?;
        let geometry = PyList::empty(py);
        for g in &node.geometry {
            let item = PyDict::new(py);
            let floats = |p: &[[f32; 3]]| -> Vec<u8> {
                p.iter().flatten().flat_map(|v| v.to_le_bytes()).collect()
            };
            match g {
                Geometry::Mesh { triangles, colour } => {
                    item.set_item("kind", "mesh")?;
                    item.set_item("positions", PyBytes::new(py, &floats(&triangles.positions)))?;
                    let idx: Vec<u8> = triangles
                        .indices
                        .iter()
                        .flat_map(|v| v.to_le_bytes())
                        .collect();
                    item.set_item("indices", PyBytes::new(py, &idx))?;
                    item.set_item("colour", (colour.r, colour.g, colour.b, colour.a))?;
                }
                Geometry::Points { positions, colours } => {
                    item.set_item("kind", "points")?;
                    item.set_item("positions", PyBytes::new(py, &floats(positions)))?;
                    let c: Vec<u8> = colours.iter().flat_map(|c| [c.r, c.g, c.b, c.a]).collect();
                    item.set_item("colours", PyBytes::new(py, &c))?;
                }
                Geometry::Lines { positions, colour } => {
                    item.set_item("kind", "lines")?;
                    item.set_item("positions", PyBytes::new(py, &floats(positions)))?;
                    item.set_item("colour", (colour.r, colour.g, colour.b, colour.a))?;
                }
            }
            geometry.append(item)?;
        }
        d.set_item("geometry", geometry)?;
        out.append(d)?;
    }
    Ok(out)
}
