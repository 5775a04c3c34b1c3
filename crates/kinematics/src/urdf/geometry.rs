//! The chain's collision geometry: each `<collision>` element of its links
//! becomes a shape on the link's body; a mesh is loaded once per file and
//! scale and bounded by its convex hull, or by the hulls of its convex
//! pieces.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use graspmap_geometry::MeshBvh;
use nalgebra::Vector3;

use crate::collision::{Geometry, Shape};
use crate::decompose::decompose;
use crate::hull::ConvexHull;
use crate::mesh::TriMesh;
use crate::model::{CollisionMesh, Link};
use crate::spatial::Pose;
use crate::urdf::chain::{Graph, check_finite, check_pose};
use crate::urdf::{ChainSpec, Decompose, UrdfError};

/// The collision shapes of `links` and the meshes they came from. Relative
/// mesh paths are resolved against `base_dir`; an unknown link to decompose,
/// a bad primitive, a mesh that cannot be found or read, and more shapes
/// than a `u16` indexes are errors.
pub(super) fn collision_shapes(
    g: &Graph<'_>,
    links: &[Link],
    spec: &ChainSpec,
    base_dir: Option<&Path>,
) -> Result<(Vec<Shape>, Vec<CollisionMesh>), UrdfError> {
    if let Decompose::Links(names) = &spec.meshes.decompose {
        for n in names {
            if !g.links.contains_key(n.as_str()) {
                return Err(UrdfError::UnknownDecomposeLink(n.clone()));
            }
        }
    }
    let mut shapes = Vec::new();
    let mut meshes: Vec<CollisionMesh> = Vec::new();
    // Each file (and scale) is read once, whatever number of elements name it.
    let mut files: HashMap<(PathBuf, [u64; 3]), Arc<TriMesh>> = HashMap::new();
    for (li, link) in links.iter().enumerate() {
        let ul = g.links[link.name.as_str()];
        for (ci, c) in ul.collision.iter().enumerate() {
            let element = format!("link `{}` collision {ci}", link.name);
            let local = link.offset.mul(&check_pose(&element, &c.origin)?);
            let bad = |what: String| UrdfError::BadShape {
                link: link.name.clone(),
                index: ci,
                what,
            };
            let positive = |field: &'static str, v: f64| -> Result<f64, UrdfError> {
                check_finite(&element, field, v)?;
                if v > 0.0 {
                    Ok(v)
                } else {
                    Err(bad(format!("{field} is {v}, expected > 0")))
                }
            };
            let geometry = match &c.geometry {
                urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere {
                    radius: positive("radius", *radius)?,
                },
                urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
                    radius: positive("radius", *radius)?,
                    length: positive("length", *length)?,
                },
                urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
                    radius: positive("radius", *radius)?,
                    length: positive("length", *length)?,
                },
                urdf_rs::Geometry::Box { size } => Geometry::Box {
                    half: Vector3::new(
                        0.5 * positive("size x", size.0[0])?,
                        0.5 * positive("size y", size.0[1])?,
                        0.5 * positive("size z", size.0[2])?,
                    ),
                },
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
                    for v in scale {
                        check_finite(&element, "mesh scale", v)?;
                        if v == 0.0 {
                            return Err(bad("mesh scale has a zero component".into()));
                        }
                    }
                    let path =
                        spec.meshes
                            .resolver
                            .resolve(filename, base_dir)
                            .map_err(|source| UrdfError::MeshNotFound {
                                link: link.name.clone(),
                                index: ci,
                                source: Box::new(source),
                            })?;
                    let key = (path.clone(), scale.map(f64::to_bits));
                    let raw = match files.get(&key) {
                        Some(m) => m.clone(),
                        None => {
                            let m = TriMesh::from_file(&path).map_err(|source| {
                                UrdfError::MeshFile {
                                    link: link.name.clone(),
                                    index: ci,
                                    uri: filename.clone(),
                                    source: Box::new(source),
                                }
                            })?;
                            let m = Arc::new(m.scaled(scale));
                            files.insert(key, m.clone());
                            m
                        }
                    };
                    let placed = Arc::new((*raw).clone().transformed(&local));
                    let hulls = if spec.meshes.decompose.applies_to(&link.name) {
                        decompose(&placed, &spec.meshes.decomposition)
                    } else {
                        vec![ConvexHull::new(&placed.vertices)]
                    };
                    let first = shapes.len();
                    let hull_vertices = hulls.iter().map(|h| h.vertices().len()).collect();
                    for h in hulls {
                        shapes.push(Shape::new(
                            li,
                            link.body,
                            Pose::IDENTITY,
                            Geometry::ConvexHull(Arc::new(h)),
                        ));
                    }
                    meshes.push(CollisionMesh {
                        link: link.name.clone(),
                        index: ci,
                        uri: filename.clone(),
                        path,
                        scale,
                        body: link.body,
                        bvh: Arc::new(MeshBvh::new(&placed)),
                        mesh: placed,
                        shapes: (first..shapes.len()).collect(),
                        hull_vertices,
                    });
                    continue;
                }
            };
            shapes.push(Shape::new(li, link.body, local, geometry));
        }
    }
    if shapes.len() > u16::MAX as usize {
        return Err(UrdfError::BadShape {
            link: links[shapes[u16::MAX as usize].link].name.clone(),
            index: 0,
            what: format!(
                "the model has {} collision shapes, at most {} are supported",
                shapes.len(),
                u16::MAX
            ),
        });
    }
    Ok((shapes, meshes))
}
