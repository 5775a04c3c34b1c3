//! Small geometry: poses, base poses, 2-D convex distances and 3-D box overlap.
//!
//! Frames: the **world** frame is z up with the floor at z = 0. A [`BasePose`] places the mobile
//! base frame in the world (its origin on the floor, at the footprint's reference point). All
//! lengths are metres, all angles radians.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};

/// A planar pose of the mobile base in the world: position `(x, y)` (m) on the floor and heading
/// `yaw` (rad, about the world z axis, counter-clockwise from the world x axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BasePose {
    /// World x (m).
    pub x: f64,
    /// World y (m).
    pub y: f64,
    /// Heading (rad), wrapped into `(-π, π]` by the search.
    pub yaw: f64,
}

impl BasePose {
    /// A base pose.
    pub const fn new(x: f64, y: f64, yaw: f64) -> BasePose {
        BasePose { x, y, yaw }
    }

    /// The base frame in the world: translation `(x, y, 0)`, rotation `Rz(yaw)`.
    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.x, self.y, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw),
        )
    }

    /// Euclidean distance of the positions (m), heading ignored.
    pub fn distance(&self, other: &BasePose) -> f64 {
        // Not `hypot`: the ranking calls this for every candidate, and hypot's guard against
        // overflow, which base coordinates are far from, costs more than the square root.
        let (dx, dy) = (self.x - other.x, self.y - other.y);
        (dx * dx + dy * dy).sqrt()
    }

    /// A base-frame point `p` in world coordinates.
    pub(crate) fn to_world(self, p: Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.yaw.sin_cos();
        Vector2::new(self.x + c * p.x - s * p.y, self.y + s * p.x + c * p.y)
    }
}

/// The rotation `Rz(yaw) · Ry(pitch) · Rx(roll)` of URDF's `rpy = [roll, pitch, yaw]` (rad).
pub fn rpy_rotation(rpy: [f64; 3]) -> Rotation3<f64> {
    Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2])
}

/// The pose with translation `xyz` (m) and rotation `rpy` (rad, URDF convention).
pub fn xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_rotation_matrix(&rpy_rotation(rpy)),
    )
}

/// A pose as a 4 × 4 homogeneous matrix in row-major order.
pub fn row_major(pose: &Isometry3<f64>) -> [[f64; 4]; 4] {
    let m = pose.to_homogeneous();
    let mut out = [[0.0; 4]; 4];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = m[(i, j)];
        }
    }
    out
}

/// Wraps an angle (rad) into `(-π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut w = a.rem_euclid(t);
    if w > std::f64::consts::PI {
        w -= t;
    }
    w
}

/// The rotation angle (rad, in `[0, π]`) of `a⁻¹ · b`.
pub fn rotation_distance(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let t = (a.transpose() * b).trace();
    let c = ((t - 1.0) * 0.5).clamp(-1.0, 1.0);
    // acos loses precision near 0; fine for tolerances of a degree and up, and the refinement
    // reports the exact residuals.
    c.acos()
}

/// Distance (m) from point `p` to the segment `a..b` in the plane.
fn point_segment_distance(p: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let d = b - a;
    let l2 = d.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).norm()
}

/// The square cell of side `res` (m) whose lowest corner is `(x0, y0)`, counter-clockwise.
pub(crate) fn cell_square(x0: f64, y0: f64, res: f64) -> [Vector2<f64>; 4] {
    [
        Vector2::new(x0, y0),
        Vector2::new(x0 + res, y0),
        Vector2::new(x0 + res, y0 + res),
        Vector2::new(x0, y0 + res),
    ]
}

/// Whether convex polygon `poly` (vertices in order, either direction) contains `p`.
pub(crate) fn polygon_contains(poly: &[Vector2<f64>], p: Vector2<f64>) -> bool {
    let n = poly.len();
    let mut sign = 0.0f64;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let cross = (b - a).perp(&(p - a));
        if cross.abs() < 1e-15 {
            continue;
        }
        if sign == 0.0 {
            sign = cross.signum();
        } else if cross.signum() != sign {
            return false;
        }
    }
    true
}

/// Whether the projections of two convex polygons onto the normals of `a`'s edges are separated.
fn separated_on_edges_of(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> bool {
    let n = a.len();
    for i in 0..n {
        let e = a[(i + 1) % n] - a[i];
        let axis = Vector2::new(-e.y, e.x);
        let (mut amin, mut amax) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in a {
            let d = axis.dot(v);
            amin = amin.min(d);
            amax = amax.max(d);
        }
        let (mut bmin, mut bmax) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in b {
            let d = axis.dot(v);
            bmin = bmin.min(d);
            bmax = bmax.max(d);
        }
        if amax < bmin || bmax < amin {
            return true;
        }
    }
    false
}

/// Distance (m) between two convex polygons; 0 when they overlap or touch.
pub fn convex_distance(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    if !separated_on_edges_of(a, b) && !separated_on_edges_of(b, a) {
        return 0.0;
    }
    let mut d = f64::INFINITY;
    for (p, q) in [(a, b), (b, a)] {
        let n = q.len();
        for v in p {
            for i in 0..n {
                d = d.min(point_segment_distance(*v, q[i], q[(i + 1) % n]));
            }
        }
    }
    d
}

/// Distance (m) from convex polygon `poly` to a disc; 0 when they overlap.
pub fn polygon_disc_distance(poly: &[Vector2<f64>], centre: Vector2<f64>, radius: f64) -> f64 {
    if polygon_contains(poly, centre) {
        return 0.0;
    }
    let n = poly.len();
    let mut d = f64::INFINITY;
    for i in 0..n {
        d = d.min(point_segment_distance(centre, poly[i], poly[(i + 1) % n]));
    }
    (d - radius).max(0.0)
}

/// An oriented box: centre (m), axes as the columns of `rot`, half extents (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obb {
    /// Centre (m).
    pub centre: Vector3<f64>,
    /// Box axes (columns) in the enclosing frame.
    pub rot: Matrix3<f64>,
    /// Half extents along the box axes (m).
    pub half: Vector3<f64>,
}

impl Obb {
    /// The box `local` (its frame and half extents in some body frame) placed by `body`.
    pub fn placed(body: &Isometry3<f64>, local: &Obb) -> Obb {
        let r = body.rotation.to_rotation_matrix().into_inner();
        Obb {
            centre: body.transform_point(&local.centre.into()).coords,
            rot: r * local.rot,
            half: local.half,
        }
    }

    /// The box with `by` (m) taken off every side (no half extent below 0).
    pub(crate) fn shrunk(&self, by: f64) -> Obb {
        Obb {
            half: self.half.map(|h| (h - by).max(0.0)),
            ..*self
        }
    }

    /// The lowest z of the box (m).
    pub fn lowest_z(&self) -> f64 {
        let row = self.rot.row(2);
        self.centre.z
            - self.half.x * row[0].abs()
            - self.half.y * row[1].abs()
            - self.half.z * row[2].abs()
    }

    /// Overlap depth (m) of two boxes along their least-overlapping separating-axis candidate
    /// (the 15 axes of the separating axis theorem); `None` when a gap separates them.
    pub fn penetration(&self, other: &Obb) -> Option<f64> {
        let a = &self.rot;
        let b = &other.rot;
        let t = other.centre - self.centre;
        let mut depth = f64::INFINITY;
        let mut test = |axis: Vector3<f64>| -> bool {
            let n = axis.norm();
            if n < 1e-9 {
                return true; // parallel edges: covered by the face axes
            }
            let axis = axis / n;
            let ra: f64 = (0..3)
                .map(|i| self.half[i] * a.column(i).dot(&axis).abs())
                .sum();
            let rb: f64 = (0..3)
                .map(|i| other.half[i] * b.column(i).dot(&axis).abs())
                .sum();
            let overlap = ra + rb - t.dot(&axis).abs();
            if overlap < 0.0 {
                return false;
            }
            depth = depth.min(overlap);
            true
        };
        for i in 0..3 {
            if !test(a.column(i).into_owned()) || !test(b.column(i).into_owned()) {
                return None;
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                if !test(a.column(i).cross(&b.column(j))) {
                    return None;
                }
            }
        }
        Some(depth)
    }

    /// The box grown by `margin` (m) along each of its axes: it holds every point within
    /// `margin` of the box.
    pub fn grown(&self, margin: f64) -> Obb {
        Obb {
            half: self.half.add_scalar(margin),
            ..*self
        }
    }

    /// The eight corners, in the enclosing frame.
    pub fn corners(&self) -> [Vector3<f64>; 8] {
        std::array::from_fn(|k| {
            let s = |bit: usize| if k & (1 << bit) == 0 { -1.0 } else { 1.0 };
            self.centre
                + self.rot
                    * Vector3::new(s(0) * self.half.x, s(1) * self.half.y, s(2) * self.half.z)
        })
    }

    /// The twelve edges as corner pairs (indices into [`Obb::corners`]).
    const EDGES: [(usize, usize); 12] = [
        (0, 1),
        (2, 3),
        (4, 5),
        (6, 7),
        (0, 2),
        (1, 3),
        (4, 6),
        (5, 7),
        (0, 4),
        (1, 5),
        (2, 6),
        (3, 7),
    ];

    /// The distance (m) from point `p` (enclosing frame) to the box; 0 inside.
    pub fn point_distance(&self, p: &Vector3<f64>) -> f64 {
        let local = self.rot.transpose() * (p - self.centre);
        let e = (local.abs() - self.half).map(|v| v.max(0.0));
        e.norm()
    }

    /// The distance (m) between two boxes; 0 when they touch or overlap. Exact: two disjoint
    /// convex polyhedra have a closest pair of points with a vertex of one of them, or one on an
    /// edge of each, so the distance is the least of the 16 vertex-to-box and 144 edge-to-edge
    /// distances.
    pub fn distance(&self, other: &Obb) -> f64 {
        if self.penetration(other).is_some() {
            return 0.0;
        }
        let (ca, cb) = (self.corners(), other.corners());
        let mut d = f64::INFINITY;
        for p in &ca {
            d = d.min(other.point_distance(p));
        }
        for p in &cb {
            d = d.min(self.point_distance(p));
        }
        for &(i, j) in &Obb::EDGES {
            for &(k, l) in &Obb::EDGES {
                d = d.min(segment_distance(&ca[i], &ca[j], &cb[k], &cb[l]));
            }
        }
        d
    }

    /// Whether the boxes are closer than `margin` (m): the grown-box overlap test first, which
    /// answers most pairs, then the exact [`Obb::distance`].
    pub fn within(&self, other: &Obb, margin: f64) -> bool {
        if margin <= 0.0 {
            return self.penetration(other).is_some();
        }
        self.grown(margin).penetration(other).is_some() && self.distance(other) < margin
    }
}

/// The distance (m) between segments `p1..q1` and `p2..q2` in space: the square root of
/// [`graspmap_geometry::distance::segment_distance_squared`] (Ericson, *Real-Time Collision
/// Detection*, 5.1.9), robust to degenerate segments.
pub fn segment_distance(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    graspmap_geometry::distance::segment_distance_squared(p1, q1, p2, q2).sqrt()
}

#[cfg(test)]
mod unit {
    use super::*;

    fn cube(centre: [f64; 3], rot: nalgebra::Rotation3<f64>) -> Obb {
        Obb {
            centre: Vector3::from(centre),
            rot: rot.into_inner(),
            half: Vector3::repeat(0.5),
        }
    }

    #[test]
    fn box_distances_are_the_analytic_ones() {
        let id = nalgebra::Rotation3::identity();
        // Face to face, 0.3 m apart.
        let a = cube([0.0, 0.0, 0.0], id);
        assert!((a.distance(&cube([1.3, 0.0, 0.0], id)) - 0.3).abs() < 1e-12);
        // Corner to corner.
        let d = a.distance(&cube([1.3, 1.4, 1.5], id));
        assert!((d - (0.09f64 + 0.16 + 0.25).sqrt()).abs() < 1e-12, "{d}");
        // Edge to edge, crossed: a cube turned 45° about x has its top edge along x at
        // z = √2/2, one turned 45° about y at height 2 its bottom edge along y at 2 − √2/2; no
        // vertex is nearest.
        let about_x =
            nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_4);
        let about_y =
            nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_4);
        let (lo, hi) = (
            cube([0.0, 0.0, 0.0], about_x),
            cube([0.0, 0.0, 2.0], about_y),
        );
        let d = lo.distance(&hi);
        assert!((d - (2.0 - std::f64::consts::SQRT_2)).abs() < 1e-12, "{d}");
        assert!(lo.within(&hi, d + 1e-6) && !lo.within(&hi, d - 1e-6));
        // Overlapping boxes touch.
        assert_eq!(a.distance(&cube([0.9, 0.2, 0.0], about_x)), 0.0);
        assert!(a.within(&cube([0.9, 0.2, 0.0], about_x), 0.0));
        // A point's distance to a box.
        assert!((a.point_distance(&Vector3::new(0.5, 0.9, 0.0)) - 0.4).abs() < 1e-12);
    }

    #[test]
    fn segment_distances_are_the_analytic_ones() {
        let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        // Crossed segments 1 m apart, parallel ones, and a degenerate one (a point).
        assert!(
            (segment_distance(
                &v(-1.0, 0.0, 0.0),
                &v(1.0, 0.0, 0.0),
                &v(0.0, -1.0, 1.0),
                &v(0.0, 1.0, 1.0)
            ) - 1.0)
                .abs()
                < 1e-12
        );
        assert!(
            (segment_distance(
                &v(0.0, 0.0, 0.0),
                &v(1.0, 0.0, 0.0),
                &v(2.0, 0.5, 0.0),
                &v(3.0, 0.5, 0.0)
            ) - 1.25f64.sqrt())
            .abs()
                < 1e-12
        );
        assert!(
            (segment_distance(
                &v(0.0, 2.0, 0.0),
                &v(0.0, 2.0, 0.0),
                &v(-1.0, 0.0, 0.0),
                &v(1.0, 0.0, 0.0)
            ) - 2.0)
                .abs()
                < 1e-12
        );
    }

    fn square(cx: f64, cy: f64, h: f64) -> Vec<Vector2<f64>> {
        vec![
            Vector2::new(cx - h, cy - h),
            Vector2::new(cx + h, cy - h),
            Vector2::new(cx + h, cy + h),
            Vector2::new(cx - h, cy + h),
        ]
    }

    #[test]
    fn polygon_distances_match_hand_computed_values() {
        let a = square(0.0, 0.0, 1.0);
        assert_eq!(convex_distance(&a, &square(1.5, 0.0, 1.0)), 0.0);
        assert!((convex_distance(&a, &square(3.5, 0.0, 1.0)) - 1.5).abs() < 1e-12);
        // Corner to corner along the diagonal.
        let d = convex_distance(&a, &square(3.0, 3.0, 1.0));
        assert!((d - 2.0f64.sqrt()).abs() < 1e-12);
        assert!((polygon_disc_distance(&a, Vector2::new(3.0, 0.0), 0.5) - 1.5).abs() < 1e-12);
        assert_eq!(polygon_disc_distance(&a, Vector2::new(0.2, 0.1), 0.1), 0.0);
    }

    fn inside(b: &Obb, p: Vector3<f64>) -> bool {
        let l = b.rot.transpose() * (p - b.centre);
        (0..3).all(|i| l[i].abs() <= b.half[i])
    }

    #[test]
    fn box_overlap_agrees_with_point_sampling() {
        // Seeded boxes; a point of one box inside the other proves overlap, so the separating
        // axis test must then report a depth. Near-touching pairs are common at these sizes.
        let mut s = 1u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut overlapping = 0;
        for _ in 0..300 {
            let mut random_box = |spread: f64| Obb {
                centre: Vector3::new(rnd(), rnd(), rnd()) * spread,
                rot: Rotation3::from_euler_angles(rnd() * 6.3, rnd() * 6.3, rnd() * 6.3)
                    .into_inner(),
                half: Vector3::new(0.1 + rnd() * 0.4, 0.05 + rnd() * 0.3, 0.1 + rnd() * 0.2),
            };
            let a = random_box(1.0);
            let b = random_box(1.0);
            let n = 8;
            let mut hit = false;
            for i in 0..=n {
                for j in 0..=n {
                    for k in 0..=n {
                        let f = |t: usize| 2.0 * t as f64 / n as f64 - 1.0;
                        let l = Vector3::new(f(i) * a.half.x, f(j) * a.half.y, f(k) * a.half.z);
                        hit |= inside(&b, a.centre + a.rot * l);
                    }
                }
            }
            if hit {
                overlapping += 1;
                assert!(a.penetration(&b).is_some(), "{a:?} {b:?}");
            }
        }
        assert!(overlapping > 30, "{overlapping}");
        let unit = Obb {
            centre: Vector3::zeros(),
            rot: Matrix3::identity(),
            half: Vector3::new(0.5, 0.5, 0.5),
        };
        let shifted = Obb {
            centre: Vector3::new(0.9, 0.0, 0.0),
            ..unit
        };
        assert!((unit.penetration(&shifted).unwrap() - 0.1).abs() < 1e-12);
        // Edge against edge: B turned 45° about z and x sits off A's corner edge; the face axes
        // overlap but an edge-edge axis separates them.
        let r = (Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_4)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_4))
        .into_inner();
        let edge = Obb {
            centre: Vector3::new(1.1, 1.1, 0.0),
            rot: r,
            half: Vector3::new(0.5, 0.5, 0.5),
        };
        let gap = 1.1 * std::f64::consts::SQRT_2 - 0.5f64.hypot(0.5) - 0.5;
        assert!(gap > 0.0);
        assert!(unit.penetration(&edge).is_none());
    }

    #[test]
    fn wrap_angle_is_in_half_open_interval() {
        use std::f64::consts::PI;
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
    }
}
