//! Collision checks along a path: the floor plane and self-collision, for
//! URDF primitives and for the convex hulls of collision meshes.
//!
//! Entry points: [`check_floor`], [`check_self`] and [`check_collisions`]
//! at a configuration; [`check_floor_at_tcp`] and [`check_self_at_tcp`] for
//! a TCP pose before any solve; [`check_obstacles`] against boxes of the
//! scene; [`shapes_within`] and [`shape_distance`] for one pair. The exact
//! checks of the meshes themselves are in [`exact`](crate::exact).
//!
//! # Design: specialised primitives, not a general library
//! The sweep checks every waypoint of every RMRC path, millions of times per
//! table, so a check must cost nanoseconds. A general narrow phase would
//! dominate the solver's cost, so this module uses closed-form primitives
//! instead:
//!
//! * **floor**: the exact lowest point of each shape (sphere, capsule,
//!   cylinder, box) against the plane `z = floor_z`, a handful of flops per
//!   shape;
//! * **self-collision**: spheres and capsules exactly, by segment–segment
//!   distance; a cylinder by the capsule of the same radius and axis that
//!   contains it (conservative by up to its radius beyond each flat end);
//!   a box against a sphere, capsule or cylinder exactly, by minimising the
//!   point–box distance along the other shape's segment (a convex function,
//!   so a golden-section search converges to within 1e-9 of the segment);
//!   box against box through the capsule bounding the smaller box. The self
//!   check is therefore exact or *conservative*: it never misses a contact,
//!   but may report one where a cylinder's flat end or a box's edge clears
//!   by a little. Model links with capsules (the URDF `<capsule>` element,
//!   read by urdf-rs) where that matters; the shipped robots do.
//!
//! # Meshes: convex hulls
//! A `<collision>` mesh becomes the convex hull of its vertices
//! ([`Geometry::ConvexHull`], built once at load time and shared behind an
//! `Arc`, so cloning a [`Model`] copies no vertex). A hull contains its
//! mesh, so a configuration free for the hulls is free for the meshes: the
//! checks stay conservative. A concave link (a gripper with open fingers)
//! can be split into convex pieces first ([`decompose`](mod@crate::decompose)).
//!
//! * **floor**: the hull's lowest vertex, after a test of its bounding
//!   capsule (most hulls clear the floor there without looking at a vertex);
//! * **pairs with a hull**: the bounding spheres, then the bounding capsules
//!   (a hull's capsule lies along the principal axis of its vertices), then
//!   GJK (the private `gjk` module) on the shapes' convex cores: a hull, a box or a
//!   cylinder through its support function, a sphere or capsule as its
//!   segment less its radius, so those are exact. GJK stops as soon as its
//!   lower bound clears the margin (free) or its upper bound is inside it
//!   (contact); a pair closer than [`HULL_SLACK`] counts as touching.
//!   Primitive pairs are checked first, through the code above, unchanged;
//! * **support of a hull**: a climb over the hull's vertex adjacency from
//!   the precomputed support of the nearest of 26 directions, a few dozen
//!   dot products for a hull of a few hundred vertices. It depends on the
//!   direction alone: no warm start carries over from one check to the
//!   next, so a check gives the same answer whatever thread or order ran it,
//!   and a check allocates nothing.
//!
//! Why not parry3d-f64: 0.25 is its last release on nalgebra (0.26 moved to
//! glam) and fits the workspace's nalgebra 0.34, so it was measured
//! (`benches/convex.rs`, feature `parry-peer`) on the vendor UR5's hulls:
//! the same hull vertices for every mesh and the same answers on every pair
//! query, but its contact test (`intersection_test`, a vertex scan for the
//! support) and its distance are several times slower than [`shapes_within`]
//! and [`shape_distance`], on the path that runs per waypoint; its hull
//! build is faster, which happens once per model. The figures are in
//! `docs/benchmarks.md`.
//!
//! # Pairs
//! Links on the same body or on adjacent bodies are never checked against
//! each other; more pairs can be allowed in the
//! [`ChainSpec`](crate::ChainSpec), by name or through an SRDF
//! ([`Srdf`](crate::Srdf)).

use std::sync::Arc;

use nalgebra::Vector3;

use crate::data::Data;
use crate::gjk::{Bounds, Query, gjk};
use crate::hull::ConvexHull;
use crate::model::Model;
use crate::spatial::Pose;

/// Hull checks count shapes closer than this as touching (m): it covers the
/// rounding of hull construction and of GJK, so a check never calls a
/// contact free by a rounding error.
pub const HULL_SLACK: f64 = 1e-9;

/// A collision primitive in its own frame, or a convex hull.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Geometry {
    /// A sphere about the origin (radius in m).
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A capsule: the points within `radius` of the segment from
    /// `(0, 0, -length/2)` to `(0, 0, length/2)` (m).
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the axis segment, caps excluded (m).
        length: f64,
    },
    /// A cylinder along z, centred at the origin (m).
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length along z (m).
        length: f64,
    },
    /// A box centred at the origin (half extents along x, y, z in m).
    Box {
        /// Half extents (m).
        half: Vector3<f64>,
    },
    /// The convex hull of a collision mesh, or of one piece of its convex
    /// decomposition. Its vertices are in the **body** frame (the shape's
    /// `local` pose is the identity), so a check transforms nothing twice.
    ConvexHull(Arc<ConvexHull>),
}

/// A collision shape attached to a body of the chain.
#[derive(Clone, Debug)]
pub struct Shape {
    /// Index of the link it belongs to in [`Model::links`].
    pub link: usize,
    /// The body the link moves with.
    pub body: usize,
    /// The shape's frame in the body frame.
    pub local: Pose,
    /// The primitive.
    pub geometry: Geometry,
    // Bounding capsule in the body frame: segment a..b, radius (for a hull,
    // its capsule: the broad phase after the sphere).
    pub(crate) seg_a: Vector3<f64>,
    pub(crate) seg_b: Vector3<f64>,
    pub(crate) radius: f64,
    // Half extents when the shape is a box (tested exactly against segments).
    pub(crate) box_half: Option<Vector3<f64>>,
    // Bounding sphere of the bounding capsule, in the body frame: a cheap
    // first test of a pair.
    pub(crate) center: Vector3<f64>,
    pub(crate) bound: f64,
    // The body pose when the shape's place does not depend on `q` (the base
    // body's shapes, and those of the first body that lie on its rotation
    // axis); set by the model.
    pub(crate) fixed: Option<Pose>,
}

impl Shape {
    /// A shape on no body of a model (link 0, body 0), for
    /// [`shape_distance`] and tests. `local` is the shape's frame in its
    /// body frame (for a hull: the hull's vertices are mapped by it).
    pub fn new_detached(geometry: Geometry, local: Pose) -> Shape {
        match geometry {
            Geometry::ConvexHull(h) if local != Pose::IDENTITY => {
                let moved = h.map_rebuild(|v| local.transform_point(v));
                Shape::new(0, 0, Pose::IDENTITY, Geometry::ConvexHull(Arc::new(moved)))
            }
            g => Shape::new(0, 0, local, g),
        }
    }

    pub(crate) fn new(link: usize, body: usize, local: Pose, geometry: Geometry) -> Self {
        // The bounding capsule's axis in the shape frame: (axis unit, half
        // segment length, radius).
        let (axis, half, radius) = match &geometry {
            Geometry::ConvexHull(h) => {
                let c = h.center();
                let (ca, cb, cr) = h.capsule();
                return Self {
                    link,
                    body,
                    local,
                    seg_a: local.transform_point(&ca),
                    seg_b: local.transform_point(&cb),
                    radius: cr,
                    box_half: None,
                    center: local.transform_point(&c),
                    bound: h.radius(),
                    fixed: (body == 0).then_some(Pose::IDENTITY),
                    geometry,
                };
            }
            Geometry::Sphere { radius } => (Vector3::z(), 0.0, *radius),
            Geometry::Capsule { radius, length } => (Vector3::z(), 0.5 * length, *radius),
            Geometry::Cylinder { radius, length } => (Vector3::z(), 0.5 * length, *radius),
            Geometry::Box { half } => {
                let k = half.imax();
                let mut axis = Vector3::zeros();
                axis[k] = 1.0;
                let (a, b) = ((k + 1) % 3, (k + 2) % 3);
                (
                    axis,
                    half[k],
                    (half[a] * half[a] + half[b] * half[b]).sqrt(),
                )
            }
        };
        let d = local.rot * axis * half;
        let box_half = match &geometry {
            Geometry::Box { half } => Some(*half),
            _ => None,
        };
        Self {
            link,
            body,
            local,
            geometry,
            seg_a: local.pos - d,
            seg_b: local.pos + d,
            radius,
            box_half,
            center: local.pos,
            bound: half + radius,
            fixed: (body == 0).then_some(Pose::IDENTITY),
        }
    }

    /// The hull, when the shape is one.
    pub fn hull(&self) -> Option<&ConvexHull> {
        match &self.geometry {
            Geometry::ConvexHull(h) => Some(h),
            _ => None,
        }
    }

    /// The shape's bounding sphere in the body frame: centre (m) and radius
    /// (m). The broad phase of every pair check.
    pub fn bounding_sphere(&self) -> (Vector3<f64>, f64) {
        (self.center, self.bound)
    }

    /// The lowest `z` of the shape (m) when its body is at `body` (a frame
    /// in the base frame). Exact for every primitive; for a hull, its lowest
    /// vertex.
    pub fn lowest_z(&self, body: &Pose) -> f64 {
        // Only the z row of the shape's placement matters.
        let row = body.rot.row(2);
        let cz = row.dot(&self.local.pos.transpose()) + body.pos.z;
        let rz = row * self.local.rot; // z components of the shape's axes
        match &self.geometry {
            Geometry::ConvexHull(h) => {
                let down = -body.rot.row(2).transpose();
                let v = h.support(&down);
                row.dot(&v.transpose()) + body.pos.z
            }
            Geometry::Sphere { radius } => cz - radius,
            Geometry::Capsule { radius, length } => cz - 0.5 * length * rz[2].abs() - radius,
            Geometry::Cylinder { radius, length } => {
                let uz = rz[2];
                cz - 0.5 * length * uz.abs() - radius * (1.0 - uz * uz).max(0.0).sqrt()
            }
            Geometry::Box { half } => {
                cz - half.x * rz[0].abs() - half.y * rz[1].abs() - half.z * rz[2].abs()
            }
        }
    }
}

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
        let za = body.transform_point(&s.seg_a).z;
        let zb = body.transform_point(&s.seg_b).z;
        if za.min(zb) - s.radius >= limit {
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
            let d = to_tcp_distance(&model.tcp_offset, &s.center) + s.bound;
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
                let lowest_center = lowest_z_turning(&body, j.origin, &j.axis, &s.center);
                if lowest_center - s.bound < limit {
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
            let radius = match s.geometry {
                Geometry::Sphere { .. } | Geometry::Capsule { .. } => s.radius,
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
            if highest(&s.seg_a).min(highest(&s.seg_b)) - radius < limit {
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
/// claims a contact when GJK's upper bound of the distance is below the
/// margin less that motion, or, when the motion is larger than the margin,
/// when one of the two shapes shrunk by the difference (a hull scaled about
/// its centre so that it stays inside its own erosion, a primitive with its
/// radius or half extents reduced) still overlaps the other.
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
        let d = to_tcp_distance(&model.tcp_offset, &tool.center) + tool.bound;
        let moved = tol_pos + tol_rot * d;
        let hit = if a.hull().is_some() || b.hull().is_some() {
            hulls_surely_within(a, &pa, b, &pb, model.margin, moved)
        } else {
            shapes_collide(a, &pa, b, &pb, model.margin - moved)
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
        if shapes_collide(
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

/// Whether two primitives, their bodies at `pa` and `pb`, come within `margin`.
fn shapes_collide(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose, margin: f64) -> bool {
    // Bounding spheres apart: most pairs of a chain, most of the time.
    let reach = a.bound + b.bound + margin;
    if (pa.transform_point(&a.center) - pb.transform_point(&b.center)).norm_squared()
        >= reach * reach
    {
        return false;
    }
    // A box against a swept sphere is tested exactly; the smaller of two
    // boxes is bounded by its capsule.
    let (boxed, other, pbox, pother) = match (a.box_half, b.box_half) {
        (Some(ha), Some(hb)) => {
            if ha.norm() >= hb.norm() {
                (a, b, pa, pb)
            } else {
                (b, a, pb, pa)
            }
        }
        (Some(_), None) => (a, b, pa, pb),
        (None, Some(_)) => (b, a, pb, pa),
        (None, None) => {
            let r = a.radius + b.radius + margin;
            if r <= 0.0 {
                // A negative margin deeper than the radii: no claim.
                return false;
            }
            let d2 = segment_distance_squared(
                &pa.transform_point(&a.seg_a),
                &pa.transform_point(&a.seg_b),
                &pb.transform_point(&b.seg_a),
                &pb.transform_point(&b.seg_b),
            );
            return d2 < r * r;
        }
    };
    let half = boxed.box_half.expect("boxed shape is a box");
    // The other shape's segment in the box frame.
    let to_box = pbox.mul(&boxed.local).inverse().mul(pother);
    let p = to_box.transform_point(&other.seg_a);
    let q = to_box.transform_point(&other.seg_b);
    let r = other.radius + margin;
    if r <= 0.0 {
        return false;
    }
    segment_box_distance_squared(&p, &q, &half) < r * r
}

/// The convex core of a shape in its body frame, for GJK: the shape is the
/// core grown by a radius (spheres and capsules: their segment; other
/// shapes: themselves, radius 0).
#[derive(Clone, Copy)]
enum Core<'a> {
    /// `c + s · (v - c)` for the hull's vertices `v`.
    Hull {
        hull: &'a ConvexHull,
        c: Vector3<f64>,
        s: f64,
    },
    Segment {
        a: Vector3<f64>,
        b: Vector3<f64>,
    },
    Box {
        local: Pose,
        half: Vector3<f64>,
    },
    Cylinder {
        local: Pose,
        radius: f64,
        half_len: f64,
    },
}

impl Core<'_> {
    #[inline]
    fn support(&self, d: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Core::Hull { hull, c, s } => {
                let v = hull.support(d);
                if *s == 1.0 { v } else { c + (v - c) * *s }
            }
            Core::Segment { a, b } => {
                if a.dot(d) >= b.dot(d) {
                    *a
                } else {
                    *b
                }
            }
            Core::Box { local, half } => {
                let l = local.rot.transpose() * d;
                let p = Vector3::new(
                    half.x.copysign(l.x),
                    half.y.copysign(l.y),
                    half.z.copysign(l.z),
                );
                local.transform_point(&p)
            }
            Core::Cylinder {
                local,
                radius,
                half_len,
            } => {
                let l = local.rot.transpose() * d;
                let r = (l.x * l.x + l.y * l.y).sqrt();
                let (x, y) = if r > 1e-300 {
                    (radius * l.x / r, radius * l.y / r)
                } else {
                    (0.0, 0.0)
                };
                local.transform_point(&Vector3::new(x, y, half_len.copysign(l.z)))
            }
        }
    }

    fn center(&self) -> Vector3<f64> {
        match self {
            Core::Hull { hull, c, s } => c + (hull.center() - c) * *s,
            Core::Segment { a, b } => (a + b) * 0.5,
            Core::Box { local, .. } | Core::Cylinder { local, .. } => local.pos,
        }
    }

    /// This core with the shape (core grown by `radius`) eroded by `e > 0`:
    /// a core and radius inside the erosion, if the shape is thick enough.
    fn eroded(self, radius: f64, e: f64) -> Option<(Self, f64)> {
        if radius > e {
            return Some((self, radius - e));
        }
        if radius > 0.0 {
            return None;
        }
        match self {
            Core::Hull { hull, .. } => {
                let (c, depth) = hull.inner();
                (depth > e).then_some((
                    Core::Hull {
                        hull,
                        c,
                        s: 1.0 - e / depth,
                    },
                    0.0,
                ))
            }
            Core::Segment { .. } => None,
            Core::Box { local, half } => (half.min() > e).then(|| {
                (
                    Core::Box {
                        local,
                        half: half.add_scalar(-e),
                    },
                    0.0,
                )
            }),
            Core::Cylinder {
                local,
                radius,
                half_len,
            } => (radius > e && half_len > e).then_some((
                Core::Cylinder {
                    local,
                    radius: radius - e,
                    half_len: half_len - e,
                },
                0.0,
            )),
        }
    }
}

/// The core and radius of a shape.
fn core_of(s: &Shape) -> (Core<'_>, f64) {
    match &s.geometry {
        Geometry::ConvexHull(h) => (
            Core::Hull {
                hull: h,
                c: h.center(),
                s: 1.0,
            },
            0.0,
        ),
        Geometry::Sphere { radius } | Geometry::Capsule { radius, .. } => (
            Core::Segment {
                a: s.seg_a,
                b: s.seg_b,
            },
            *radius,
        ),
        Geometry::Box { half } => (
            Core::Box {
                local: s.local,
                half: *half,
            },
            0.0,
        ),
        Geometry::Cylinder { radius, length } => (
            Core::Cylinder {
                local: s.local,
                radius: *radius,
                half_len: 0.5 * length,
            },
            0.0,
        ),
    }
}

/// GJK bounds of the distance between two cores, `a`'s body at `pa` and
/// `b`'s at `pb` (in A's body frame).
#[inline]
fn core_bounds(a: &Core<'_>, pa: &Pose, b: &Core<'_>, pb: &Pose, query: Query) -> Bounds {
    let rel = pa.inverse().mul(pb);
    let rt = rel.rot.transpose();
    gjk(
        |d: &Vector3<f64>| a.support(d),
        |d: &Vector3<f64>| rel.rot * b.support(&(rt * d)) + rel.pos,
        a.center() - rel.transform_point(&b.center()),
        query,
    )
}

/// Whether the bounding spheres of two shapes come within `margin`.
#[inline]
fn spheres_within(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose, margin: f64) -> bool {
    let reach = a.bound + b.bound + margin;
    reach > 0.0
        && (pa.transform_point(&a.center) - pb.transform_point(&b.center)).norm_squared()
            < reach * reach
}

/// Whether the bounding capsules of two shapes come within `margin`.
#[inline]
fn capsules_within(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose, margin: f64) -> bool {
    let r = a.radius + b.radius + margin;
    r > 0.0
        && segment_distance_squared(
            &pa.transform_point(&a.seg_a),
            &pa.transform_point(&a.seg_b),
            &pb.transform_point(&b.seg_a),
            &pb.transform_point(&b.seg_b),
        ) < r * r
}

/// A pair with a hull at a configuration: conservative, a contact unless
/// GJK's lower bound clears `margin` (at least [`HULL_SLACK`]).
fn hull_pair_within(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose, margin: f64) -> bool {
    let m = margin.max(0.0) + HULL_SLACK;
    if !spheres_within(a, pa, b, pb, m) || !capsules_within(a, pa, b, pb, m) {
        return false;
    }
    let (ca, ra) = core_of(a);
    let (cb, rb) = core_of(b);
    let t = ra + rb + m;
    core_bounds(&ca, pa, &cb, pb, Query::Below(t)).lower < t
}

/// A pair with a hull whose contact must hold however the shapes move by up
/// to `moved` (m) relative to each other (see [`check_self_at_tcp`]).
fn hulls_surely_within(
    a: &Shape,
    pa: &Pose,
    b: &Shape,
    pb: &Pose,
    margin: f64,
    moved: f64,
) -> bool {
    let m = margin - moved;
    if !spheres_within(a, pa, b, pb, m) || !capsules_within(a, pa, b, pb, m) {
        return false;
    }
    let (ca, ra) = core_of(a);
    let (cb, rb) = core_of(b);
    if m > 0.0 {
        let t = ra + rb + m;
        return core_bounds(&ca, pa, &cb, pb, Query::Below(t)).upper < t;
    }
    let e = -m;
    let shrunk = match ca.eroded(ra, e) {
        Some((ca2, ra2)) => Some((ca2, ra2, cb, rb)),
        None => cb.eroded(rb, e).map(|(cb2, rb2)| (ca, ra, cb2, rb2)),
    };
    let Some((ca, ra, cb, rb)) = shrunk else {
        return false;
    };
    // Overlap of the shrunk pair: distance below the radii, or zero.
    let t = (ra + rb).max(f64::MIN_POSITIVE);
    core_bounds(&ca, pa, &cb, pb, Query::Below(t)).upper < t
}

/// A hull against a box obstacle (`to_box`: the hull's body frame in the
/// box frame), conservative like [`hull_pair_within`].
fn hull_box_within(h: &ConvexHull, to_box: &Pose, half: &Vector3<f64>, margin: f64) -> bool {
    let m = margin.max(0.0) + HULL_SLACK;
    let c = to_box.transform_point(&h.center());
    let r = h.radius() + m;
    if point_box_distance_squared(&c, half) >= r * r {
        return false;
    }
    let boxed = Core::Box {
        local: Pose::IDENTITY,
        half: *half,
    };
    let hull = Core::Hull {
        hull: h,
        c: h.center(),
        s: 1.0,
    };
    core_bounds(&boxed, &Pose::IDENTITY, &hull, to_box, Query::Below(m)).lower < m
}

/// The distance (m) from shape `s`, its body at `ps` in some frame, to a
/// convex set given by its support function in that frame (`center` a point
/// of it).
pub(crate) fn shape_support_distance(
    s: &Shape,
    ps: &Pose,
    support: &dyn Fn(&Vector3<f64>) -> Vector3<f64>,
    center: Vector3<f64>,
) -> f64 {
    let (c, r) = core_of(s);
    let rt = ps.rot.transpose();
    let b = gjk(
        |d: &Vector3<f64>| ps.rot * c.support(&(rt * d)) + ps.pos,
        support,
        ps.transform_point(&c.center()) - center,
        Query::Distance,
    );
    (b.upper - r).max(0.0)
}

/// Whether two shapes, their bodies at `pa` and `pb` (in one frame), are in
/// contact as [`check_self`] tests a pair: closer than `margin` (m), by the
/// specialised primitive tests for two primitives and by GJK after the
/// bounding spheres for a pair with a hull (where shapes closer than
/// [`HULL_SLACK`] count as touching). Conservative: never free where the
/// shapes are within the margin.
///
/// ```
/// use graspmap_kinematics::{collision::shapes_within, Geometry, Pose, Shape};
/// let a = Shape::new_detached(Geometry::Sphere { radius: 0.1 }, Pose::IDENTITY);
/// let b = Shape::new_detached(Geometry::Sphere { radius: 0.1 }, Pose::from_xyz_rpy([0.25, 0.0, 0.0], [0.0; 3]));
/// assert!(!shapes_within(&a, &Pose::IDENTITY, &b, &Pose::IDENTITY, 0.0));
/// assert!(shapes_within(&a, &Pose::IDENTITY, &b, &Pose::IDENTITY, 0.06));
/// ```
pub fn shapes_within(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose, margin: f64) -> bool {
    if a.hull().is_some() || b.hull().is_some() {
        hull_pair_within(a, pa, b, pb, margin)
    } else {
        shapes_collide(a, pa, b, pb, margin)
    }
}

/// The distance between two shapes (m), their bodies at `pa` and `pb` (in
/// one frame): 0 when they touch or overlap. GJK on their convex cores
/// (spheres and capsules are segments less their radius; cylinders, boxes
/// and hulls by their support functions), converged to about `1e-10` of
/// the distance. For tests and tools; the checks themselves stop as soon as
/// the answer is known.
///
/// ```
/// use graspmap_kinematics::{collision::shape_distance, Geometry, Pose, Shape};
/// let ball = Shape::new_detached(Geometry::Sphere { radius: 0.1 }, Pose::IDENTITY);
/// let slab = Shape::new_detached(
///     Geometry::Box { half: nalgebra::Vector3::new(1.0, 1.0, 0.05) },
///     Pose::from_xyz_rpy([0.0, 0.0, -0.5], [0.0, 0.0, 0.0]),
/// );
/// let d = shape_distance(&ball, &Pose::IDENTITY, &slab, &Pose::IDENTITY);
/// assert!((d - 0.35).abs() < 1e-9);
/// ```
pub fn shape_distance(a: &Shape, pa: &Pose, b: &Shape, pb: &Pose) -> f64 {
    let (ca, ra) = core_of(a);
    let (cb, rb) = core_of(b);
    let bounds = core_bounds(&ca, pa, &cb, pb, Query::Distance);
    (bounds.upper - ra - rb).max(0.0)
}

/// Squared distance from point `p` to the box `[-half, half]` (box frame).
#[inline]
pub fn point_box_distance_squared(p: &Vector3<f64>, half: &Vector3<f64>) -> f64 {
    let mut d2 = 0.0;
    for i in 0..3 {
        let excess = p[i].abs() - half[i];
        if excess > 0.0 {
            d2 += excess * excess;
        }
    }
    d2
}

/// Squared distance from segment `p..q` to the box `[-half, half]` (box
/// frame). The distance from a point to a convex set is convex along a line,
/// so a golden-section search over the segment parameter finds the minimum;
/// 44 iterations shrink the bracket below 1e-9 of the segment length.
pub fn segment_box_distance_squared(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    half: &Vector3<f64>,
) -> f64 {
    let d = q - p;
    let f = |t: f64| point_box_distance_squared(&(p + d * t), half);
    let (fa, fb) = (f(0.0), f(1.0));
    if fa == 0.0 || fb == 0.0 || d.norm_squared() < 1e-24 {
        return fa.min(fb);
    }
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut x1 = hi - INV_PHI * (hi - lo);
    let mut x2 = lo + INV_PHI * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..44 {
        if f1 == 0.0 || f2 == 0.0 {
            return 0.0;
        }
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - INV_PHI * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + INV_PHI * (hi - lo);
            f2 = f(x2);
        }
    }
    f1.min(f2).min(fa).min(fb)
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
/// Each shape is tested through its bounding sphere, then its bounding capsule against the
/// exact box (`segment_box_distance_squared`): exact for spheres and capsules,
/// conservative for cylinders and box-shaped links (see the module doc). A
/// hull is tested by GJK against the box, after their bounding spheres.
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
            // The bounding sphere first: most shapes are far from most boxes.
            let c = to_box.transform_point(&s.center);
            let r = s.bound + margin.max(0.0) + HULL_SLACK;
            if point_box_distance_squared(&c, &ob.half) >= r * r {
                continue;
            }
            if let Some(h) = s.hull() {
                // The bounding capsule first.
                let p = to_box.transform_point(&s.seg_a);
                let q = to_box.transform_point(&s.seg_b);
                let r = s.radius + margin.max(0.0) + HULL_SLACK;
                if segment_box_distance_squared(&p, &q, &ob.half) >= r * r {
                    continue;
                }
                if hull_box_within(h, &to_box, &ob.half, margin) {
                    return Some((i, k));
                }
                continue;
            }
            let p = to_box.transform_point(&s.seg_a);
            let q = to_box.transform_point(&s.seg_b);
            let r = s.radius + margin;
            if segment_box_distance_squared(&p, &q, &ob.half) < r * r {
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

/// Squared distance between segments `p1..q1` and `p2..q2` (Ericson,
/// *Real-Time Collision Detection*, 5.1.9), robust to degenerate segments.
pub fn segment_distance_squared(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    const EPS: f64 = 1e-18;
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    let (s, t);
    if a <= EPS && e <= EPS {
        return r.dot(&r);
    }
    if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    (c1 - c2).norm_squared()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(p1: &Vector3<f64>, q1: &Vector3<f64>, p2: &Vector3<f64>, q2: &Vector3<f64>) -> f64 {
        let mut best = f64::INFINITY;
        let n = 400;
        for i in 0..=n {
            let a = p1 + (q1 - p1) * (i as f64 / n as f64);
            for k in 0..=n {
                let b = p2 + (q2 - p2) * (k as f64 / n as f64);
                best = best.min((a - b).norm_squared());
            }
        }
        best
    }

    #[test]
    fn segment_distance_matches_brute_force() {
        let cases = [
            (
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.5, 1.0, 0.0],
                [0.5, 2.0, 0.0],
                1.0,
            ),
            (
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [3.0, 0.0, 0.0],
                1.0,
            ),
            (
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 1.0],
                [1.0, 1.0, 1.0],
                2.0,
            ),
            (
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
                2.0,
            ),
            (
                [0.0, 0.0, 0.0],
                [1.0, 1.0, 1.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.3],
                f64::NAN,
            ),
        ];
        for (p1, q1, p2, q2, expected) in cases {
            let v = |a: [f64; 3]| Vector3::new(a[0], a[1], a[2]);
            let d = segment_distance_squared(&v(p1), &v(q1), &v(p2), &v(q2));
            let b = brute(&v(p1), &v(q1), &v(p2), &v(q2));
            assert!(d <= b + 1e-12 && b - d < 1e-4, "{d} vs brute {b}");
            if expected.is_finite() {
                assert!((d - expected).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn lowest_points_are_exact() {
        let tilt = Pose::from_xyz_rpy([0.0, 0.0, 1.0], [std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
        // A lying cylinder: lowest point is its radius below the centre.
        let s = Shape::new(
            0,
            1,
            Pose::IDENTITY,
            Geometry::Cylinder {
                radius: 0.1,
                length: 2.0,
            },
        );
        assert!((s.lowest_z(&tilt) - 0.9).abs() < 1e-12);
        // Upright: half the length.
        let up = Pose::from_xyz_rpy([0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
        assert!((s.lowest_z(&up) - 0.0).abs() < 1e-12);
        let c = Shape::new(
            0,
            1,
            Pose::IDENTITY,
            Geometry::Capsule {
                radius: 0.1,
                length: 2.0,
            },
        );
        assert!((c.lowest_z(&up) + 0.1).abs() < 1e-12);
        let b = Shape::new(
            0,
            1,
            Pose::IDENTITY,
            Geometry::Box {
                half: Vector3::new(0.1, 0.2, 0.3),
            },
        );
        let yaw45 = Pose::from_xyz_rpy([0.0, 0.0, 1.0], [std::f64::consts::FRAC_PI_4, 0.0, 0.0]);
        let expect = 1.0 - (0.2 + 0.3) * std::f64::consts::FRAC_1_SQRT_2;
        assert!((b.lowest_z(&yaw45) - expect).abs() < 1e-12);
    }

    #[test]
    fn segment_box_distance_matches_sampling() {
        let half = Vector3::new(0.3, 0.25, 0.2);
        let cases = [
            (
                Vector3::new(-1.0, 0.0, 0.5),
                Vector3::new(1.0, 0.0, 0.5),
                0.09,
            ),
            (
                Vector3::new(0.5, 0.5, 0.5),
                Vector3::new(0.6, 0.9, 1.0),
                f64::NAN,
            ),
            (
                Vector3::new(-1.0, -1.0, 0.0),
                Vector3::new(1.0, 1.0, 0.0),
                0.0,
            ),
            (
                Vector3::new(0.4, 0.0, 0.0),
                Vector3::new(0.4, 0.0, 0.0),
                0.01,
            ),
        ];
        for (p, q, expect) in cases {
            let d = segment_box_distance_squared(&p, &q, &half);
            let sampled = (0..=10_000)
                .map(|i| point_box_distance_squared(&(p + (q - p) * (i as f64 / 10_000.0)), &half))
                .fold(f64::INFINITY, f64::min);
            assert!(
                d <= sampled + 1e-12 && sampled - d < 1e-6,
                "{d} vs {sampled}"
            );
            if expect.is_finite() {
                assert!((d - expect).abs() < 1e-9, "{d} vs {expect}");
            }
        }
    }

    #[test]
    fn bounding_capsule_contains_box_corners() {
        let half = Vector3::new(0.1, 0.4, 0.2);
        let s = Shape::new(0, 1, Pose::IDENTITY, Geometry::Box { half });
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let p = Vector3::new(sx * half.x, sy * half.y, sz * half.z);
                    let d2 = segment_distance_squared(&p, &p, &s.seg_a, &s.seg_b);
                    assert!(d2.sqrt() <= s.radius + 1e-12);
                }
            }
        }
    }
}
