//! Collada (`.dae`): geometry of the visual scene, in metres, z up.

use std::collections::HashMap;

use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

use super::{Builder, ParseFailure, TriMesh, number};
use crate::spatial::axis_angle_matrix;
use crate::xml::{self, Element};

pub(crate) fn parse(text: &str) -> Result<TriMesh, ParseFailure> {
    let root = xml::parse(text).map_err(|e| ParseFailure::at(e.line, e.message))?;
    if root.name != "COLLADA" {
        return Err(ParseFailure::at(
            root.line,
            format!("root element is `{}`, expected `COLLADA`", root.name),
        ));
    }
    let asset = root.child("asset");
    let unit = match asset.and_then(|a| a.child("unit")) {
        Some(u) => match u.attr("meter") {
            Some(m) => {
                let v = number(m.trim(), u.line)?;
                if v <= 0.0 {
                    return Err(ParseFailure::at(
                        u.line,
                        format!("<unit meter=\"{m}\">: the unit must be > 0"),
                    ));
                }
                v
            }
            None => 1.0,
        },
        None => 1.0,
    };
    // The Collada default is Y_UP.
    let up = asset.and_then(|a| a.child("up_axis"));
    let up_rot = match up.map(|u| u.text.trim()).unwrap_or("Y_UP") {
        // Right, up, in: Z_UP is (+x, +z, -y), Y_UP (+x, +y, +z), X_UP (-y, +x, +z).
        "Z_UP" => Matrix3::identity(),
        "Y_UP" => Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
        "X_UP" => Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0),
        other => {
            return Err(ParseFailure::at(
                up.map(|u| u.line).unwrap_or(1),
                format!("<up_axis> is `{other}`, expected X_UP, Y_UP or Z_UP"),
            ));
        }
    };
    let mut top = Matrix4::identity();
    top.fixed_view_mut::<3, 3>(0, 0).copy_from(&(up_rot * unit));

    let all = root.descendants();
    let ids: HashMap<&str, &Element> = all
        .iter()
        .filter_map(|e| e.attr("id").map(|id| (id, *e)))
        .collect();
    let lookup = |url: &str, line: usize| -> Result<&Element, ParseFailure> {
        let id = url.strip_prefix('#').ok_or_else(|| {
            ParseFailure::at(
                line,
                format!("`{url}`: only local references (#id) are read"),
            )
        })?;
        ids.get(id)
            .copied()
            .ok_or_else(|| ParseFailure::at(line, format!("`{url}` names no element of the file")))
    };

    let mut out = Builder::default();
    let scene = match root
        .child("scene")
        .and_then(|s| s.child("instance_visual_scene"))
    {
        Some(inst) => Some(lookup(inst.attr("url").unwrap_or(""), inst.line)?),
        None => root
            .child("library_visual_scenes")
            .and_then(|l| l.child("visual_scene")),
    };
    match scene {
        Some(scene) => {
            for n in scene.children_named("node") {
                walk(n, &top, &lookup, &mut out, 0)?;
            }
        }
        None => {
            for g in all.iter().filter(|e| e.name == "geometry") {
                geometry(g, &top, &mut out)?;
            }
        }
    }
    Ok(out.finish())
}

fn floats(e: &Element) -> Result<Vec<f64>, ParseFailure> {
    e.text
        .split_whitespace()
        .map(|t| number(t, e.line))
        .collect()
}

fn indices(e: &Element) -> Result<Vec<usize>, ParseFailure> {
    e.text
        .split_whitespace()
        .map(|t| {
            t.parse::<usize>()
                .map_err(|_| ParseFailure::at(e.line, format!("`{t}` is not an index")))
        })
        .collect()
}

/// The local transform of a node: its transform elements in order.
fn node_transform(n: &Element) -> Result<Matrix4<f64>, ParseFailure> {
    let mut m = Matrix4::identity();
    for c in &n.children {
        let v = match c.name.as_str() {
            "matrix" | "translate" | "rotate" | "scale" => floats(c)?,
            "lookat" | "skew" => {
                return Err(ParseFailure::at(
                    c.line,
                    format!("<{}> transforms are not supported", c.name),
                ));
            }
            _ => continue,
        };
        let need = match c.name.as_str() {
            "matrix" => 16,
            "rotate" => 4,
            _ => 3,
        };
        if v.len() != need {
            return Err(ParseFailure::at(
                c.line,
                format!("<{}> needs {need} numbers, has {}", c.name, v.len()),
            ));
        }
        let t = match c.name.as_str() {
            "matrix" => Matrix4::from_row_slice(&v),
            "translate" => Matrix4::new_translation(&Vector3::new(v[0], v[1], v[2])),
            "scale" => Matrix4::new_nonuniform_scaling(&Vector3::new(v[0], v[1], v[2])),
            _ => {
                let axis = Vector3::new(v[0], v[1], v[2]);
                let norm = axis.norm();
                if norm < 1e-12 {
                    return Err(ParseFailure::at(c.line, "<rotate> about a zero axis"));
                }
                let r = axis_angle_matrix(&(axis / norm), v[3].to_radians());
                let mut t = Matrix4::identity();
                t.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
                t
            }
        };
        m *= t;
    }
    Ok(m)
}

fn walk<'a>(
    n: &'a Element,
    parent: &Matrix4<f64>,
    lookup: &dyn Fn(&str, usize) -> Result<&'a Element, ParseFailure>,
    out: &mut Builder,
    depth: usize,
) -> Result<(), ParseFailure> {
    if depth > 64 {
        return Err(ParseFailure::at(
            n.line,
            "nodes nest more than 64 deep (an <instance_node> loop?)",
        ));
    }
    let t = parent * node_transform(n)?;
    for c in &n.children {
        match c.name.as_str() {
            "node" => walk(c, &t, lookup, out, depth + 1)?,
            "instance_node" => {
                let target = lookup(c.attr("url").unwrap_or(""), c.line)?;
                walk(target, &t, lookup, out, depth + 1)?;
            }
            "instance_geometry" => {
                let g = lookup(c.attr("url").unwrap_or(""), c.line)?;
                if g.name != "geometry" {
                    return Err(ParseFailure::at(
                        c.line,
                        format!("<instance_geometry> names a <{}>, not a <geometry>", g.name),
                    ));
                }
                geometry(g, &t, out)?;
            }
            _ => {}
        }
    }
    Ok(())
}

/// A `<source>`'s points: float array and accessor (count, stride, offset).
fn points(source: &Element) -> Result<Vec<Vector3<f64>>, ParseFailure> {
    let arr = source.child("float_array").ok_or_else(|| {
        ParseFailure::at(source.line, "<source> of positions has no <float_array>")
    })?;
    let values = floats(arr)?;
    let acc = source
        .child("technique_common")
        .and_then(|t| t.child("accessor"));
    let (count, stride, offset) = match acc {
        Some(a) => {
            let get = |k: &str, d: usize| -> Result<usize, ParseFailure> {
                a.attr(k).map_or(Ok(d), |v| {
                    v.trim().parse().map_err(|_| {
                        ParseFailure::at(a.line, format!("accessor {k}=\"{v}\" is not a count"))
                    })
                })
            };
            (
                get("count", values.len() / 3)?,
                get("stride", 3)?,
                get("offset", 0)?,
            )
        }
        None => (values.len() / 3, 3, 0),
    };
    if stride < 3 || offset + count.saturating_sub(1) * stride + 3 > values.len() && count > 0 {
        return Err(ParseFailure::at(
            arr.line,
            format!(
                "accessor wants {count} points of stride {stride} from offset {offset}, the array has {} values",
                values.len()
            ),
        ));
    }
    Ok((0..count)
        .map(|i| {
            let o = offset + i * stride;
            Vector3::new(values[o], values[o + 1], values[o + 2])
        })
        .collect())
}

fn geometry(g: &Element, t: &Matrix4<f64>, out: &mut Builder) -> Result<(), ParseFailure> {
    let Some(mesh) = g.child("mesh") else {
        // <convex_mesh>, <spline>, <brep>: no triangles to read.
        return Err(ParseFailure::at(
            g.line,
            "geometry without a <mesh> (convex_mesh, spline and brep are not supported)",
        ));
    };
    let sources: HashMap<&str, &Element> = mesh
        .children_named("source")
        .filter_map(|s| s.attr("id").map(|id| (id, s)))
        .collect();
    let source_points = |url: &str, line: usize| -> Result<Vec<Vector3<f64>>, ParseFailure> {
        let id = url.trim_start_matches('#');
        let s = sources.get(id).ok_or_else(|| {
            ParseFailure::at(line, format!("`{url}` names no <source> of the mesh"))
        })?;
        points(s)
    };
    let vertices = mesh.child("vertices");
    let positions_of_vertices = |v: &Element| -> Result<Vec<Vector3<f64>>, ParseFailure> {
        let input = v
            .children_named("input")
            .find(|i| i.attr("semantic") == Some("POSITION"))
            .ok_or_else(|| ParseFailure::at(v.line, "<vertices> without a POSITION input"))?;
        source_points(input.attr("source").unwrap_or(""), input.line)
    };
    let lin = t.fixed_view::<3, 3>(0, 0).into_owned();
    let mirrored = lin.determinant() < 0.0;
    for prim in &mesh.children {
        let kind = prim.name.as_str();
        if !matches!(
            kind,
            "triangles" | "polylist" | "polygons" | "trifans" | "tristrips"
        ) {
            continue;
        }
        let inputs: Vec<&Element> = prim.children_named("input").collect();
        let mut stride = 1;
        let mut pos: Option<(usize, Vec<Vector3<f64>>)> = None;
        for i in &inputs {
            let off: usize = i
                .attr("offset")
                .unwrap_or("0")
                .trim()
                .parse()
                .map_err(|_| ParseFailure::at(i.line, "input offset is not a number"))?;
            stride = stride.max(off + 1);
            match i.attr("semantic") {
                Some("VERTEX") => {
                    let url = i.attr("source").unwrap_or("");
                    let v = vertices
                        .filter(|v| v.attr("id") == Some(url.trim_start_matches('#')))
                        .ok_or_else(|| {
                            ParseFailure::at(
                                i.line,
                                format!("`{url}` names no <vertices> of the mesh"),
                            )
                        })?;
                    pos = Some((off, positions_of_vertices(v)?));
                }
                Some("POSITION") if pos.is_none() => {
                    pos = Some((off, source_points(i.attr("source").unwrap_or(""), i.line)?));
                }
                _ => {}
            }
        }
        let Some((off, pts)) = pos else {
            return Err(ParseFailure::at(
                prim.line,
                format!("<{kind}> has no VERTEX input"),
            ));
        };
        // Each point transformed once per instance, then merged.
        let mut ids: Vec<Option<u32>> = vec![None; pts.len()];
        let mut id_of = |k: usize, line: usize, out: &mut Builder| -> Result<u32, ParseFailure> {
            let p = pts.get(k).ok_or_else(|| {
                ParseFailure::at(
                    line,
                    format!("vertex index {k} is out of range ({} points)", pts.len()),
                )
            })?;
            Ok(*ids[k].get_or_insert_with(|| {
                let h = t * Vector4::new(p.x, p.y, p.z, 1.0);
                out.vertex(Vector3::new(h.x, h.y, h.z))
            }))
        };
        let emit = |poly: &[u32], out: &mut Builder| {
            if mirrored {
                let rev: Vec<u32> = poly.iter().rev().copied().collect();
                out.polygon(&rev);
            } else {
                out.polygon(poly);
            }
        };
        let tuple_vertices = |p: &Element| -> Result<Vec<usize>, ParseFailure> {
            let idx = indices(p)?;
            if idx.len() % stride != 0 {
                return Err(ParseFailure::at(
                    p.line,
                    format!(
                        "{} indices is not a whole number of {stride}-index vertices",
                        idx.len()
                    ),
                ));
            }
            Ok(idx.chunks(stride).map(|c| c[off]).collect())
        };
        let ps: Vec<&Element> = match kind {
            // <ph>: the outer <p> covers its holes.
            "polygons" => prim
                .children
                .iter()
                .filter_map(|c| match c.name.as_str() {
                    "p" => Some(c),
                    "ph" => c.child("p"),
                    _ => None,
                })
                .collect(),
            _ => prim.children_named("p").collect(),
        };
        match kind {
            "triangles" => {
                for p in &ps {
                    let v = tuple_vertices(p)?;
                    if v.len() % 3 != 0 {
                        return Err(ParseFailure::at(
                            p.line,
                            format!("{} vertices is not a whole number of triangles", v.len()),
                        ));
                    }
                    for tri in v.chunks(3) {
                        let a = [
                            id_of(tri[0], p.line, out)?,
                            id_of(tri[1], p.line, out)?,
                            id_of(tri[2], p.line, out)?,
                        ];
                        emit(&a, out);
                    }
                }
            }
            "polylist" => {
                let vc = prim
                    .child("vcount")
                    .ok_or_else(|| ParseFailure::at(prim.line, "<polylist> without <vcount>"))?;
                let counts = indices(vc)?;
                let p = ps
                    .first()
                    .ok_or_else(|| ParseFailure::at(prim.line, "<polylist> without <p>"))?;
                let v = tuple_vertices(p)?;
                let total: usize = counts.iter().sum();
                if total != v.len() {
                    return Err(ParseFailure::at(
                        vc.line,
                        format!("<vcount> adds up to {total} vertices, <p> has {}", v.len()),
                    ));
                }
                let mut at = 0;
                for &n in &counts {
                    let poly = v[at..at + n]
                        .iter()
                        .map(|&k| id_of(k, p.line, out))
                        .collect::<Result<Vec<u32>, _>>()?;
                    emit(&poly, out);
                    at += n;
                }
            }
            "polygons" | "trifans" => {
                for p in &ps {
                    let poly = tuple_vertices(p)?
                        .iter()
                        .map(|&k| id_of(k, p.line, out))
                        .collect::<Result<Vec<u32>, _>>()?;
                    emit(&poly, out);
                }
            }
            _ => {
                // tristrips: every three consecutive vertices, alternating
                // orientation.
                for p in &ps {
                    let v = tuple_vertices(p)?
                        .iter()
                        .map(|&k| id_of(k, p.line, out))
                        .collect::<Result<Vec<u32>, _>>()?;
                    for k in 2..v.len() {
                        let tri = if k % 2 == 0 {
                            [v[k - 2], v[k - 1], v[k]]
                        } else {
                            [v[k - 1], v[k - 2], v[k]]
                        };
                        emit(&tri, out);
                    }
                }
            }
        }
    }
    Ok(())
}
