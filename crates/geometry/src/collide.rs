//! Pair tests of placed shapes ([`Collider`]): contact within a margin and
//! distance.
//!
//! # Design: specialised primitives, not a general library
//! A sweep checks every waypoint of every RMRC path, millions of times per
//! table, so a pair test must cost nanoseconds. A general narrow phase
//! would dominate the solver's cost, so these tests use closed-form
//! primitives where they can:
//!
//! * spheres and capsules exactly, by segment–segment distance; a cylinder
//!   by the capsule of the same radius and axis that contains it
//!   (conservative by up to its radius beyond each flat end); a box against
//!   a sphere, capsule or cylinder exactly, by minimising the point–box
//!   distance along the other shape's segment (a convex function, so a
//!   golden-section search converges to within 1e-9 of the segment); box
//!   against box through the capsule bounding the smaller box. A test is
//!   therefore exact or *conservative*: it never misses a contact, but may
//!   report one where a cylinder's flat end or a box's edge clears by a
//!   little.
//! * **pairs with a hull**: the bounding spheres, then the bounding capsules
//!   (a hull's capsule lies along the principal axis of its vertices), then
//!   GJK (the private `gjk` module) on the shapes' convex cores: a hull, a
//!   box or a cylinder through its support function, a sphere or capsule as
//!   its segment less its radius, so those are exact. GJK stops as soon as
//!   its lower bound clears the margin (free) or its upper bound is inside
//!   it (contact); a pair closer than [`HULL_SLACK`] counts as touching.
//! * **a shape against a box obstacle** ([`box_within`], the query's arm check against a
//!   scene): the bounding sphere, then the bounding capsule against the exact box, which
//!   decides for spheres and capsules; a cylinder, a box or a hull the capsule does not clear
//!   goes on to GJK against the box, so that a box-shaped finger above a table top is not
//!   refused by its capsule's caps. Exact to [`HULL_SLACK`].
//! * **support of a hull**: a climb over the hull's vertex adjacency from
//!   the precomputed support of the nearest of 26 directions, a few dozen
//!   dot products for a hull of a few hundred vertices. It depends on the
//!   direction alone: no warm start carries over from one test to the
//!   next, so a test gives the same answer whatever thread or order ran it,
//!   and a test allocates nothing.
//!
//! Why not parry3d-f64: 0.25 is its last release on nalgebra (0.26 moved to
//! glam) and fits the workspace's nalgebra 0.34, so it was measured
//! (`graspmap-kinematics`' `benches/convex.rs`, feature `parry-peer`) on the
//! vendor UR5's hulls: the same hull vertices for every mesh and the same
//! answers on every pair query, but its contact test (`intersection_test`, a
//! vertex scan for the support) and its distance are several times slower
//! than [`shapes_within`] and [`shape_distance`]; its hull build is faster,
//! which happens once per model. The figures are in `docs/benchmarks.md`.

use nalgebra::Vector3;

use crate::distance::{
    point_box_distance_squared, segment_box_distance_squared, segment_distance_squared,
};
use crate::gjk::{Bounds, Query, gjk};
use crate::hull::ConvexHull;
use crate::shape::{Collider, Geometry, HULL_SLACK};
use crate::spatial::Pose;

/// Whether two primitives (no hull), their bodies at `pa` and `pb`, come
/// within `margin` (m), by the specialised tests of the module doc:
/// conservative for cylinders and boxes, exact for spheres and capsules.
#[inline]
pub fn primitives_within(a: &Collider, pa: &Pose, b: &Collider, pb: &Pose, margin: f64) -> bool {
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
fn core_of(s: &Collider) -> (Core<'_>, f64) {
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
fn spheres_within(a: &Collider, pa: &Pose, b: &Collider, pb: &Pose, margin: f64) -> bool {
    let reach = a.bound + b.bound + margin;
    reach > 0.0
        && (pa.transform_point(&a.center) - pb.transform_point(&b.center)).norm_squared()
            < reach * reach
}

/// Whether the bounding capsules of two shapes come within `margin`.
#[inline]
fn capsules_within(a: &Collider, pa: &Pose, b: &Collider, pb: &Pose, margin: f64) -> bool {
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
#[inline]
pub fn hull_pair_within(a: &Collider, pa: &Pose, b: &Collider, pb: &Pose, margin: f64) -> bool {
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
/// to `moved` (m) relative to each other: GJK's upper bound of the distance
/// below the margin less that motion, or, when the motion is larger than
/// the margin, one of the two shapes shrunk by the difference (a hull
/// scaled about its centre so that it stays inside its own erosion, a
/// primitive with its radius or half extents reduced) still overlapping the
/// other.
pub fn hulls_surely_within(
    a: &Collider,
    pa: &Pose,
    b: &Collider,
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
pub fn support_distance(
    s: &Collider,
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
/// contact as a robot's self-collision check tests a pair: closer than `margin` (m), by the
/// specialised primitive tests for two primitives and by GJK after the
/// bounding spheres for a pair with a hull (where shapes closer than
/// [`HULL_SLACK`] count as touching). Conservative: never free where the
/// shapes are within the margin.
///
/// ```
/// use graspmap_geometry::{Collider, Geometry, Pose, shapes_within};
/// let a = Collider::new(Geometry::Sphere { radius: 0.1 }, Pose::IDENTITY);
/// let b = Collider::new(Geometry::Sphere { radius: 0.1 }, Pose::from_xyz_rpy([0.25, 0.0, 0.0], [0.0; 3]));
/// assert!(!shapes_within(&a, &Pose::IDENTITY, &b, &Pose::IDENTITY, 0.0));
/// assert!(shapes_within(&a, &Pose::IDENTITY, &b, &Pose::IDENTITY, 0.06));
/// ```
pub fn shapes_within(a: &Collider, pa: &Pose, b: &Collider, pb: &Pose, margin: f64) -> bool {
    if a.hull().is_some() || b.hull().is_some() {
        hull_pair_within(a, pa, b, pb, margin)
    } else {
        primitives_within(a, pa, b, pb, margin)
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
/// use graspmap_geometry::{Collider, Geometry, Pose, shape_distance};
/// let ball = Collider::new(Geometry::Sphere { radius: 0.1 }, Pose::IDENTITY);
/// let slab = Collider::new(
///     Geometry::Box { half: nalgebra::Vector3::new(1.0, 1.0, 0.05) },
///     Pose::from_xyz_rpy([0.0, 0.0, -0.5], [0.0, 0.0, 0.0]),
/// );
/// let d = shape_distance(&ball, &Pose::IDENTITY, &slab, &Pose::IDENTITY);
/// assert!((d - 0.35).abs() < 1e-9);
/// ```
pub fn shape_distance(a: &Collider, pa: &Pose, b: &Collider, pb: &Pose) -> f64 {
    let (ca, ra) = core_of(a);
    let (cb, rb) = core_of(b);
    let bounds = core_bounds(&ca, pa, &cb, pb, Query::Distance);
    (bounds.upper - ra - rb).max(0.0)
}

/// Whether shape `s`, its body at `to_box` in the frame of the box
/// `[-half, half]`, comes within `margin` (m) of the box: the bounding
/// sphere first, then the bounding capsule against the exact box, which
/// decides for spheres and capsules; a cylinder, a box or a hull the capsule
/// does not clear is decided by GJK against the box (where shapes closer than
/// [`HULL_SLACK`] count as touching).
///
/// A box-shaped finger 2 cm above a table top is clear of it, though its
/// bounding capsule, which reaches its half-diagonal beyond each end, is not:
///
/// ```
/// use graspmap_geometry::{Collider, Geometry, Pose, box_within};
/// use nalgebra::Vector3;
/// let finger = Collider::new(
///     Geometry::Box { half: Vector3::new(0.005, 0.025, 0.055) },
///     Pose::from_xyz_rpy([0.0, 0.0, 0.075], [0.0; 3]),
/// );
/// let table = Vector3::new(0.4, 0.3, 0.01); // its top at z = 0.01
/// assert!(!box_within(&finger, &Pose::IDENTITY, &table, 0.0));
/// assert!(!box_within(&finger, &Pose::IDENTITY, &table, 0.0099));
/// assert!(box_within(&finger, &Pose::IDENTITY, &table, 0.0101));
/// ```
#[inline]
pub fn box_within(s: &Collider, to_box: &Pose, half: &Vector3<f64>, margin: f64) -> bool {
    // The bounding sphere first: most shapes are far from most boxes.
    let c = to_box.transform_point(&s.center);
    let r = s.bound + margin.max(0.0) + HULL_SLACK;
    if point_box_distance_squared(&c, half) >= r * r {
        return false;
    }
    if let Some(h) = s.hull() {
        // The bounding capsule first.
        let p = to_box.transform_point(&s.seg_a);
        let q = to_box.transform_point(&s.seg_b);
        let r = s.radius + margin.max(0.0) + HULL_SLACK;
        if segment_box_distance_squared(&p, &q, half) >= r * r {
            return false;
        }
        return hull_box_within(h, to_box, half, margin);
    }
    let p = to_box.transform_point(&s.seg_a);
    let q = to_box.transform_point(&s.seg_b);
    let r = s.radius + margin;
    if segment_box_distance_squared(&p, &q, half) >= r * r {
        return false;
    }
    match s.geometry {
        // The capsule is the shape (a sphere: one of length 0).
        Geometry::Sphere { .. } | Geometry::Capsule { .. } => true,
        // A cylinder or a box (a hull was decided above).
        _ => {
            let m = margin.max(0.0) + HULL_SLACK;
            let boxed = Core::Box {
                local: Pose::IDENTITY,
                half: *half,
            };
            let (core, radius) = core_of(s);
            let t = radius + m;
            core_bounds(&boxed, &Pose::IDENTITY, &core, to_box, Query::Below(t)).lower < t
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Points on the surface of a box or cylinder shape, in its body frame, and the farthest any
    /// surface point lies from the nearest of them (m).
    fn surface_samples(s: &Collider, n: usize) -> (Vec<Vector3<f64>>, f64) {
        let mut points = Vec::new();
        let grid = |k: usize| -1.0 + 2.0 * k as f64 / (n - 1) as f64;
        let gap = match s.geometry {
            Geometry::Box { half } => {
                for i in 0..n {
                    for j in 0..n {
                        let (u, v) = (grid(i), grid(j));
                        for sign in [-1.0, 1.0] {
                            points.push(Vector3::new(sign, u, v));
                            points.push(Vector3::new(u, sign, v));
                            points.push(Vector3::new(u, v, sign));
                        }
                    }
                }
                for p in &mut points {
                    *p = p.component_mul(&half);
                }
                let step = 2.0 * half.max() / (n - 1) as f64;
                step * std::f64::consts::FRAC_1_SQRT_2
            }
            Geometry::Cylinder { radius, length } => {
                let turns = 4 * n;
                for i in 0..n {
                    let z = 0.5 * length * grid(i);
                    for k in 0..turns {
                        let a = std::f64::consts::TAU * k as f64 / turns as f64;
                        points.push(Vector3::new(radius * a.cos(), radius * a.sin(), z));
                        for sign in [-1.0, 1.0] {
                            let r = radius * i as f64 / (n - 1) as f64;
                            points.push(Vector3::new(
                                r * a.cos(),
                                r * a.sin(),
                                sign * 0.5 * length,
                            ));
                        }
                    }
                }
                let along = length / (n - 1) as f64;
                let around = std::f64::consts::TAU * radius / turns as f64;
                let across = radius / (n - 1) as f64;
                0.5 * along.max(across).hypot(around)
            }
            _ => unreachable!("a box or a cylinder"),
        };
        let points = points.iter().map(|p| s.local.transform_point(p)).collect();
        (points, gap)
    }

    #[test]
    fn a_box_or_cylinder_against_a_box_obstacle_is_decided_by_its_distance() {
        // Truth: the least point–box distance (closed form) over a dense sample of the shape's
        // surface is an upper bound of the distance, and less the sampling gap a lower one
        // (the distance to a convex set is 1-Lipschitz).
        let mut rng = SplitMix64::new(20261223);
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
        let (mut decided, mut capsule_only) = (0, 0);
        for case in 0..1500 {
            let geometry = if case % 2 == 0 {
                Geometry::Box {
                    half: Vector3::new(u(0.005, 0.1), u(0.005, 0.1), u(0.005, 0.1)),
                }
            } else {
                Geometry::Cylinder {
                    radius: u(0.005, 0.06),
                    length: u(0.01, 0.2),
                }
            };
            let local = Pose::from_xyz_rpy(
                [u(-0.05, 0.05), u(-0.05, 0.05), u(-0.05, 0.05)],
                [u(-3.2, 3.2), u(-1.6, 1.6), u(-3.2, 3.2)],
            );
            let s = Collider::new(geometry, local);
            let half = Vector3::new(u(0.05, 0.5), u(0.05, 0.5), u(0.05, 0.5));
            // The body somewhere about the box, often just beyond one of its faces.
            let axis = case % 3;
            let mut at = [u(-0.6, 0.6), u(-0.6, 0.6), u(-0.6, 0.6)];
            at[axis] = (half[axis] + u(-0.02, 0.15)).copysign(u(-1.0, 1.0));
            let to_box = Pose::from_xyz_rpy(at, [u(-3.2, 3.2), u(-1.6, 1.6), u(-3.2, 3.2)]);
            let margin = u(0.0, 0.03);
            let (points, gap) = surface_samples(&s, 24);
            let upper = points
                .iter()
                .map(|p| point_box_distance_squared(&to_box.transform_point(p), &half).sqrt())
                .fold(f64::INFINITY, f64::min);
            let within = box_within(&s, &to_box, &half, margin);
            if upper < margin {
                assert!(within, "case {case}: {upper} < margin {margin}, said clear");
                decided += 1;
            } else if upper - gap > margin + 1e-9 {
                assert!(
                    !within,
                    "case {case}: {} > margin {margin}, said within",
                    upper - gap
                );
                decided += 1;
                let p = to_box.transform_point(&s.seg_a);
                let q = to_box.transform_point(&s.seg_b);
                let r = s.radius + margin;
                if segment_box_distance_squared(&p, &q, &half) < r * r {
                    capsule_only += 1;
                }
            }
        }
        // Most cases are decided by the truth, and some are clear though their bounding
        // capsule is not (the cases the capsule alone would refuse).
        assert!(decided > 1200, "{decided}");
        assert!(capsule_only > 20, "{capsule_only}");
    }
}
