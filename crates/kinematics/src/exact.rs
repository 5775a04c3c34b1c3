//! The exact collision check of the meshes themselves, for re-checks and
//! tests: triangle against triangle, not hull against hull.
//!
//! [`check_self_exact`] and [`check_floor_exact`] take the same pairs and
//! floor shapes as [`check_self`](crate::check_self) and
//! [`check_floor`](crate::check_floor), but test the collision meshes
//! triangle by triangle, by the tests of [`graspmap_geometry::bvh`]: two
//! meshes by [`meshes_within`], a primitive against a mesh by
//! [`collider_mesh_within`], two primitives as
//! [`check_self`](crate::check_self) does. The floor test of a mesh is its
//! lowest vertex.
//!
//! The cost is that of the triangles near each other: fine for checking a
//! table's rows, far too slow for a sweep's every step, which is what the
//! hulls are for.

use graspmap_geometry::bvh::collider_mesh_within;
pub use graspmap_geometry::bvh::{MeshBvh, inside_mesh, triangle_distance};
use graspmap_geometry::shapes_within;

use crate::collision::Contact;
use crate::data::Data;
use crate::model::{CollisionMesh, Model};
use crate::spatial::Pose;

/// Whether two collision meshes, their bodies at `pa` and `pb`, come closer
/// than `margin` (m) or meet: [`graspmap_geometry::meshes_within`] on their
/// triangles and trees.
pub fn meshes_within(
    a: &CollisionMesh,
    pa: &Pose,
    b: &CollisionMesh,
    pb: &Pose,
    margin: f64,
) -> bool {
    graspmap_geometry::meshes_within(a.tree(), pa, b.tree(), pb, margin)
}

/// The self-collision check of [`check_self`](crate::check_self) with the
/// meshes themselves in place of their hulls (see the module doc).
/// Returns the first pair in contact (for meshes, the first shapes of the
/// two meshes).
pub fn check_self_exact(model: &Model, data: &Data) -> Contact {
    let mut mesh_of: Vec<Option<usize>> = vec![None; model.shapes.len()];
    for (mi, m) in model.meshes.iter().enumerate() {
        for &s in &m.shapes {
            mesh_of[s] = Some(mi);
        }
    }
    let mut done: std::collections::HashSet<(usize, usize)> = Default::default();
    for &(i, k) in &model.self_pairs {
        let (a, b) = (&model.shapes[i as usize], &model.shapes[k as usize]);
        let (pa, pb) = (&data.bodies[a.body], &data.bodies[b.body]);
        let hit = match (mesh_of[i as usize], mesh_of[k as usize]) {
            (Some(x), Some(y)) => {
                if !done.insert((x.min(y), x.max(y))) {
                    continue;
                }
                meshes_within(&model.meshes[x], pa, &model.meshes[y], pb, model.margin)
            }
            (Some(x), None) => {
                if !done.insert((x, usize::MAX - k as usize)) {
                    continue;
                }
                collider_mesh_within(b, pb, model.meshes[x].tree(), pa, model.margin)
            }
            (None, Some(y)) => {
                if !done.insert((y, usize::MAX - i as usize)) {
                    continue;
                }
                collider_mesh_within(a, pa, model.meshes[y].tree(), pb, model.margin)
            }
            (None, None) => shapes_within(a, pa, b, pb, model.margin),
        };
        if hit {
            return Contact::SelfCollision { a: i, b: k };
        }
    }
    Contact::Free
}

/// The floor check of [`check_floor`](crate::check_floor) with each mesh's
/// lowest vertex in place of its hull's (the same point unless the mesh is
/// decomposed; here every vertex is looked at).
pub fn check_floor_exact(model: &Model, data: &Data) -> Contact {
    let Some(fz) = model.floor_z else {
        return Contact::Free;
    };
    let limit = fz + model.margin;
    for &i in &model.floor_shapes {
        let s = &model.shapes[i as usize];
        let body = &data.bodies[s.body];
        let low = match model
            .meshes
            .iter()
            .find(|m| m.shapes.contains(&(i as usize)))
        {
            Some(m) => {
                let row = body.rot.row(2);
                m.mesh
                    .vertices
                    .iter()
                    .map(|v| row.dot(&v.transpose()) + body.pos.z)
                    .fold(f64::INFINITY, f64::min)
            }
            None => s.lowest_z(body),
        };
        if low < limit {
            return Contact::Floor { shape: i };
        }
    }
    Contact::Free
}
