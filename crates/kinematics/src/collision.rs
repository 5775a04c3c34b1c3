//! Collision checks of a chain along a path: the floor plane, self-collision
//! and box or convex obstacles, for URDF primitives and for the convex hulls of
//! collision meshes.
//!
//! Entry points: [`check_floor`], [`check_self`] and [`check_collisions`]
//! at a configuration; [`check_floor_at_tcp`] and [`check_self_at_tcp`] for
//! a TCP pose before any solve; [`check_obstacles`] against boxes of the
//! scene, [`check_convex_obstacles`] against convex pieces of its meshes.
//! The exact checks of the meshes themselves are in
//! [`exact`](crate::exact).
//!
//! A [`Shape`] is a [`Collider`] of `graspmap-geometry` attached to a body of
//! the chain (it dereferences to it, so its shape, bounds and pair tests are
//! the geometry crate's): the pair tests, their specialised primitives and
//! why they are not a general library are documented in
//! [`graspmap_geometry::collide`], which this module re-exports for one pair
//! ([`shapes_within`], [`shape_distance`]).
//!
//! * **floor**: the exact lowest point of each shape (sphere, capsule,
//!   cylinder, box) against the plane `z = floor_z`, a handful of flops per
//!   shape; a hull's lowest vertex, after a test of its bounding capsule
//!   (most hulls clear the floor there without looking at a vertex);
//! * **self-collision**: every pair of shapes of non-adjacent, non-allowed
//!   links, primitive pairs first, then pairs with a hull. Exact or
//!   *conservative*: never missing a contact, but possibly reporting one
//!   where a cylinder's flat end or a box's edge clears by a little. Model
//!   links with capsules (the URDF `<capsule>` element, read by urdf-rs)
//!   where that matters; the shipped robots do.
//!
//! # Meshes: convex hulls
//! A `<collision>` mesh becomes the convex hull of its vertices
//! ([`Geometry::ConvexHull`], built once at load time and shared behind an
//! `Arc`, so cloning a [`Model`] copies no vertex). A hull contains its
//! mesh, so a configuration free for the hulls is free for the meshes: the
//! checks stay conservative. A concave link (a gripper with open fingers)
//! can be split into convex pieces first ([`decompose`](mod@crate::decompose)).
//!
//! # Pairs
//! Links on the same body or on adjacent bodies are never checked against
//! each other; more pairs can be allowed in the
//! [`ChainSpec`](crate::ChainSpec), by name or through an SRDF
//! ([`Srdf`](crate::Srdf)).

use graspmap_geometry::{
    Collider, box_within, hull_pair_within, hulls_surely_within, primitives_within,
};
use nalgebra::Vector3;

pub use graspmap_geometry::distance::{
    point_box_distance_squared, segment_box_distance_squared, segment_distance_squared,
};
pub use graspmap_geometry::{Geometry, HULL_SLACK, shape_distance, shapes_within};

pub use crate::model::Shape;

use crate::data::Data;
use crate::model::Model;
use crate::spatial::Pose;

/// What a collision check found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// Nothing within the margin.
    Free,
    /// Shape `shape` (an index into [`Model::shapes`]) reaches below the floor.
    Floor {
        /// The shape.
        shape: u16,
    },
    /// Two shapes of non-adjacent links are within the margin.
    SelfCollision {
        /// The first shape.
        a: u16,
        /// The second shape.
        b: u16,
    },
}

/// Checks the shapes against the floor, from the body frames of the last
/// forward kinematics call. Returns the first shape below
/// `floor_z + margin`, if any. A hull is below when its lowest vertex is
/// (after a test of its bounding capsule that clears most hulls without
/// looking at a vertex).
#[inline]
pub fn check_floor(model: &Model, data: &Data) -> Contact {
    let Some(fz) = model.floor_z else {
        return Contact::Free;
    };
    let limit = fz + model.margin;
    let (prims, hulls) = model.floor_shapes.split_at(model.floor_prims);
    for &i in prims {
        let s = &model.shapes[i as usize];
        if s.lowest_z(&data.bodies[s.body]) < limit {
            return Contact::Floor { shape: i };
        }
    }
    for &i in hulls {
        let s = &model.shapes[i as usize];
        let body = &data.bodies[s.body];
        let (seg_a, seg_b, radius) = s.capsule();
        let za = body.transform_point(&seg_a).z;
        let zb = body.transform_point(&seg_b).z;
        if za.min(zb) - radius >= limit {
            continue;
        }
        if s.lowest_z(body) < limit {
            return Contact::Floor { shape: i };
        }
    }
    Contact::Free
}

/// Checks the shapes of the last two bodies against the floor with the TCP
/// at `tcp` (a pose in the base frame), without any configuration: the TCP
/// pose fixes the last body's pose, so a target whose tool body would lie
/// below the floor is infeasible for every `q`. When the last joint is a
/// rotation, the body before it turns about that joint's axis, fixed by the
/// TCP pose too: a shape of that body is below the floor for every angle
/// when one of the points of its segment (the bounding capsule's, which lies
/// inside the shape) is, even at its highest on the circle it turns on, lower
/// than the floor by the radius (spheres and capsules) or at all (other
/// primitives). A cheap rejection for samplers; the other bodies are not
/// checked.
///
/// A solver accepts a TCP within `tol_pos` (m) and `tol_rot` (rad) of a
/// target, so a contact is claimed only when it holds for every TCP pose
/// that close: each shape must be below the floor by more than the farthest
/// its points can move, `tol_pos + tol_rot · d` for a point `d` metres from
/// the TCP. With zero tolerances the check is for `tcp` exactly.
pub fn check_floor_at_tcp(model: &Model, tcp: &Pose, tol_pos: f64, tol_rot: f64) -> Contact {
    let Some(fz) = model.floor_z else {
        return Contact::Free;
    };
    let last = model.dof();
    let to_tcp = model.tcp_offset.inverse();
    let body = tcp.mul(&to_tcp);
    let limit = fz + model.margin;
    let turning = model.joints.last().filter(|j| j.kind.is_rotational());
    for &i in &model.floor_shapes {
        let s = &model.shapes[i as usize];
        if s.body == last {
            let (center, bound) = s.bounding_sphere();
            let d = to_tcp_distance(&model.tcp_offset, &center) + bound;
            if s.lowest_z(&body) + tol_pos + tol_rot * d < limit {
                return Contact::Floor { shape: i };
            }
        }
        if let Some(j) = turning
            && s.body + 1 == last
        {
            if let Some(h) = s.hull() {
                // Hull vertices are points of the shape: one below the floor
                // at its highest on its circle is below at every angle.
                // Skipped when the bounding sphere clears the floor at its
                // lowest on the circle.
                let reach = |p: &Vector3<f64>| {
                    let u = j.origin.rot.transpose() * (p - j.origin.pos);
                    model.tcp_offset.pos.norm() + u.norm()
                };
                let (center, bound) = s.bounding_sphere();
                let lowest_center = lowest_z_turning(&body, j.origin, &j.axis, &center);
                if lowest_center - bound < limit {
                    for v in h.vertices() {
                        let top = highest_z_turning(&body, j.origin, &j.axis, v)
                            + tol_pos
                            + tol_rot * reach(v);
                        if top < limit {
                            return Contact::Floor { shape: i };
                        }
                    }
                }
                continue;
            }
            let (seg_a, seg_b, capsule_radius) = s.capsule();
            let radius = match s.geometry {
                Geometry::Sphere { .. } | Geometry::Capsule { .. } => capsule_radius,
                _ => 0.0,
            };
            // A point of this body is |u| from the last body's origin (u in
            // the joint frame), which is |tcp_offset.pos| from the TCP.
            let reach = |p: &Vector3<f64>| {
                let u = j.origin.rot.transpose() * (p - j.origin.pos);
                model.tcp_offset.pos.norm() + u.norm()
            };
            let highest = |p: &Vector3<f64>| {
                highest_z_turning(&body, j.origin, &j.axis, p) + tol_pos + tol_rot * reach(p)
            };
            if highest(&seg_a).min(highest(&seg_b)) - radius < limit {
                return Contact::Floor { shape: i };
            }
        }
    }
    Contact::Free
}

/// The distance (m) of the last body's point `p` (body frame) from the TCP.
fn to_tcp_distance(tcp_offset: &Pose, p: &Vector3<f64>) -> f64 {
    (p - tcp_offset.pos).norm()
}

/// The highest `z` over all angles `q` of the point `p` of a joint's parent
/// body, when the child body is at `child`: the parent is at
/// `child · (origin.rot · R(axis, q), origin.pos)⁻¹`, so `p` turns on a
/// circle about the axis.
fn highest_z_turning(child: &Pose, origin: Pose, axis: &Vector3<f64>, p: &Vector3<f64>) -> f64 {
    // `p` in the joint frame after the rotation, then the z row of the
    // child's rotation: z(q) = c + b·(R(a, -q) u).
    let u = origin.rot.transpose() * (p - origin.pos);
    let b = child.rot.row(2).transpose();
    let along = axis * axis.dot(&u);
    let perp = u - along;
    let (cos_part, sin_part) = (b.dot(&perp), b.dot(&axis.cross(&u)));
    child.pos.z + b.dot(&along) + cos_part.hypot(sin_part)
}

/// The lowest `z` over all angles of the point `p` of a joint's parent body
/// (see [`highest_z_turning`]).
fn lowest_z_turning(child: &Pose, origin: Pose, axis: &Vector3<f64>, p: &Vector3<f64>) -> f64 {
    let u = origin.rot.transpose() * (p - origin.pos);
    let b = child.rot.row(2).transpose();
    let along = axis * axis.dot(&u);
    let perp = u - along;
    let (cos_part, sin_part) = (b.dot(&perp), b.dot(&axis.cross(&u)));
    child.pos.z + b.dot(&along) - cos_part.hypot(sin_part)
}

/// Checks the shapes of the last body with the TCP at `tcp` (a pose in the
/// base frame) against the shapes whose place depends on no joint: those of
/// the base body, and those of the first body that lie on the first joint's
/// rotation axis (a sphere or the segment of a capsule or cylinder on the
/// axis turns into itself). The TCP pose fixes the last body's pose, so a
/// target that collides here collides for every `q`, as [`check_self`]
/// would find. A cheap rejection for samplers, like [`check_floor_at_tcp`],
/// and like it claiming a contact only when it holds for every TCP pose
/// within `tol_pos` (m) and `tol_rot` (rad) of `tcp`: the pair must overlap
/// by more than the tool shape's points can move. A pair with a hull
/// claims a contact as [`hulls_surely_within`] does.
pub fn check_self_at_tcp(model: &Model, tcp: &Pose, tol_pos: f64, tol_rot: f64) -> Contact {
    let last = model.dof();
    let body = tcp.mul(&model.tcp_offset.inverse());
    for &(i, k) in &model.self_pairs {
        let (a, b) = (&model.shapes[i as usize], &model.shapes[k as usize]);
        let (pa, pb, tool) = match (a.body == last, b.body == last, a.fixed, b.fixed) {
            (true, false, _, Some(pb)) => (body, pb, a),
            (false, true, Some(pa), _) => (pa, body, b),
            _ => continue,
        };
        let (center, bound) = tool.bounding_sphere();
        let d = to_tcp_distance(&model.tcp_offset, &center) + bound;
        let moved = tol_pos + tol_rot * d;
        let hit = if a.hull().is_some() || b.hull().is_some() {
            hulls_surely_within(a, &pa, b, &pb, model.margin, moved)
        } else {
            primitives_within(a, &pa, b, &pb, model.margin - moved)
        };
        if hit {
            return Contact::SelfCollision { a: i, b: k };
        }
    }
    Contact::Free
}

/// Checks every non-adjacent, non-allowed shape pair (conservatively, see
/// the module doc) from the body frames of the last forward kinematics call.
/// Primitive pairs come first, then pairs with a hull (GJK after the
/// bounding spheres).
#[inline]
pub fn check_self(model: &Model, data: &Data) -> Contact {
    let (prims, hulls) = model.self_pairs.split_at(model.self_prims);
    for &(i, k) in prims {
        let (a, b) = (&model.shapes[i as usize], &model.shapes[k as usize]);
        if primitives_within(
            a,
            &data.bodies[a.body],
            b,
            &data.bodies[b.body],
            model.margin,
        ) {
            return Contact::SelfCollision { a: i, b: k };
        }
    }
    for &(i, k) in hulls {
        let (a, b) = (&model.shapes[i as usize], &model.shapes[k as usize]);
        if hull_pair_within(
            a,
            &data.bodies[a.body],
            b,
            &data.bodies[b.body],
            model.margin,
        ) {
            return Contact::SelfCollision { a: i, b: k };
        }
    }
    Contact::Free
}

/// A box obstacle in the chain's base frame, for [`check_obstacles`]: the world
/// around the arm (tables, shelves, walls, the body the arm stands on).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxObstacle {
    /// The box frame in the chain's base frame (the box is centred on its origin).
    pub pose: Pose,
    /// Half extents along the box's own x, y, z (m).
    pub half: Vector3<f64>,
    /// Only shapes of bodies with index `>= min_body` are checked against this
    /// box (body 0 is the fixed base, body `i` moves with joint `i`): a
    /// mounting body that the first links rest on sets 2 here.
    pub min_body: usize,
}

/// Checks the shapes against box obstacles, from the body frames of the last
/// forward kinematics call. Returns the first `(shape, obstacle)` pair (indices
/// into [`Model::shapes`] and `obstacles`) closer than `margin`, if any.
///
/// Each shape is tested as [`box_within`] tests one: its bounding sphere, then its bounding
/// capsule against the exact box, which decides for spheres and capsules; a cylinder, a
/// box-shaped link or a hull the capsule does not clear is decided by GJK against the box.
pub fn check_obstacles(
    model: &Model,
    data: &Data,
    obstacles: &[BoxObstacle],
    margin: f64,
) -> Option<(usize, usize)> {
    for (k, ob) in obstacles.iter().enumerate() {
        let inv = ob.pose.inverse();
        for (i, s) in model.shapes.iter().enumerate() {
            if s.body < ob.min_body {
                continue;
            }
            let to_box = inv.mul(&data.bodies[s.body]);
            if box_within(s, &to_box, &ob.half, margin) {
                return Some((i, k));
            }
        }
    }
    None
}

/// A convex obstacle for [`check_convex_obstacles`]: a convex shape placed in the chain's base
/// frame, as one piece of a scene mesh's convex decomposition is (a table from CAD, a scanned
/// shelf).
#[derive(Clone, Copy, Debug)]
pub struct ConvexObstacle<'a> {
    /// The shape's body frame in the chain's base frame.
    pub pose: Pose,
    /// The shape, in its body frame.
    pub shape: &'a Collider,
    /// As [`BoxObstacle::min_body`].
    pub min_body: usize,
}

/// Checks the shapes against convex obstacles, from the body frames of the last forward
/// kinematics call, as [`check_obstacles`] checks boxes: the first `(shape, obstacle)` pair
/// closer than `margin`, by the bounding spheres, then GJK ([`shapes_within`]).
pub fn check_convex_obstacles(
    model: &Model,
    data: &Data,
    obstacles: &[ConvexObstacle<'_>],
    margin: f64,
) -> Option<(usize, usize)> {
    for (k, ob) in obstacles.iter().enumerate() {
        for (i, s) in model.shapes.iter().enumerate() {
            if s.body >= ob.min_body
                && shapes_within(s, &data.bodies[s.body], ob.shape, &ob.pose, margin)
            {
                return Some((i, k));
            }
        }
    }
    None
}

/// Floor first, then self-collision.
pub fn check_collisions(model: &Model, data: &Data) -> Contact {
    match check_floor(model, data) {
        Contact::Free => check_self(model, data),
        c => c,
    }
}
