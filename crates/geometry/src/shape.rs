//! Shapes: the primitives and convex hulls every collision test takes, and
//! [`Collider`], a shape placed in its body frame with its bounds.

use std::sync::Arc;

use nalgebra::Vector3;

use crate::hull::ConvexHull;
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

/// A convex shape placed in the frame of whatever carries it (a robot's
/// body, a scene object), with the bounds every pair test starts from.
///
/// The frame it is placed in is called its *body frame*: every pair test
/// takes the body frame's pose of each shape. For a hull the vertices are
/// in the body frame already and `local` is the identity.
#[derive(Clone, Debug)]
pub struct Collider {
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
}

impl Collider {
    /// A shape at `local` in its body frame. A hull is mapped by `local`
    /// (its vertices then lie in the body frame and `local` becomes the
    /// identity), so it may be placed like a primitive.
    ///
    /// ```
    /// use graspmap_geometry::{Collider, Geometry, Pose};
    /// let ball = Collider::new(Geometry::Sphere { radius: 0.1 }, Pose::from_xyz_rpy([0.0, 0.0, 1.0], [0.0; 3]));
    /// assert!((ball.lowest_z(&Pose::IDENTITY) - 0.9).abs() < 1e-12);
    /// ```
    pub fn new(geometry: Geometry, local: Pose) -> Collider {
        match geometry {
            Geometry::ConvexHull(h) if local != Pose::IDENTITY => {
                let moved = h.map_rebuild(|v| local.transform_point(v));
                Collider::placed(Pose::IDENTITY, Geometry::ConvexHull(Arc::new(moved)))
            }
            g => Collider::placed(local, g),
        }
    }

    /// A shape at `local`, a hull's vertices taken as they are (in the body
    /// frame, mapped by `local` for the bounds only): what a robot's loader
    /// builds, its hulls already in the body frame.
    pub fn placed(local: Pose, geometry: Geometry) -> Self {
        // The bounding capsule's axis in the shape frame: (axis unit, half
        // segment length, radius).
        let (axis, half, radius) = match &geometry {
            Geometry::ConvexHull(h) => {
                let c = h.center();
                let (ca, cb, cr) = h.capsule();
                return Self {
                    local,
                    seg_a: local.transform_point(&ca),
                    seg_b: local.transform_point(&cb),
                    radius: cr,
                    box_half: None,
                    center: local.transform_point(&c),
                    bound: h.radius(),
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
            local,
            geometry,
            seg_a: local.pos - d,
            seg_b: local.pos + d,
            radius,
            box_half,
            center: local.pos,
            bound: half + radius,
        }
    }

    /// The hull, when the shape is one.
    #[inline]
    pub fn hull(&self) -> Option<&ConvexHull> {
        match &self.geometry {
            Geometry::ConvexHull(h) => Some(h),
            _ => None,
        }
    }

    /// The shape's bounding sphere in the body frame: centre (m) and radius
    /// (m). The broad phase of every pair check.
    #[inline]
    pub fn bounding_sphere(&self) -> (Vector3<f64>, f64) {
        (self.center, self.bound)
    }

    /// The shape's bounding capsule in the body frame: the segment `a..b`
    /// and the radius (m). Exact for spheres and capsules; for a hull, the
    /// capsule along the principal axis of its vertices. The segment lies
    /// inside the shape.
    #[inline]
    pub fn capsule(&self) -> (Vector3<f64>, Vector3<f64>, f64) {
        (self.seg_a, self.seg_b, self.radius)
    }

    /// The half extents when the shape is a box (m).
    #[inline]
    pub fn box_half(&self) -> Option<Vector3<f64>> {
        self.box_half
    }

    /// The lowest `z` of the shape (m) when its body is at `body` (a frame
    /// in the base frame). Exact for every primitive; for a hull, its lowest
    /// vertex.
    #[inline]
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

    /// The shape's farthest point along `d` in the body frame (its support
    /// point), exact for every geometry; `d` is any non-zero direction in
    /// the body frame.
    ///
    /// ```
    /// use graspmap_geometry::{Collider, Geometry, Pose};
    /// use nalgebra::Vector3;
    /// let can = Collider::new(Geometry::Cylinder { radius: 0.1, length: 0.4 }, Pose::IDENTITY);
    /// let p = can.support_point(&Vector3::new(1.0, 0.0, 1.0));
    /// assert!((p - Vector3::new(0.1, 0.0, 0.2)).norm() < 1e-12);
    /// ```
    pub fn support_point(&self, d: &Vector3<f64>) -> Vector3<f64> {
        let l = self.local.rot.transpose() * d;
        let unit = |v: Vector3<f64>| {
            let n = v.norm();
            if n > 0.0 { v / n } else { Vector3::zeros() }
        };
        let end = |half_len: f64| Vector3::new(0.0, 0.0, half_len.copysign(l.z));
        let p = match &self.geometry {
            Geometry::ConvexHull(h) => return h.support(d),
            Geometry::Sphere { radius } => unit(l) * *radius,
            Geometry::Capsule { radius, length } => end(0.5 * length) + unit(l) * *radius,
            Geometry::Cylinder { radius, length } => {
                end(0.5 * length) + unit(Vector3::new(l.x, l.y, 0.0)) * *radius
            }
            Geometry::Box { half } => Vector3::new(
                half.x.copysign(l.x),
                half.y.copysign(l.y),
                half.z.copysign(l.z),
            ),
        };
        self.local.transform_point(&p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distance::segment_distance_squared;

    #[test]
    fn lowest_points_are_exact() {
        let tilt = Pose::from_xyz_rpy([0.0, 0.0, 1.0], [std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
        // A lying cylinder: lowest point is its radius below the centre.
        let s = Collider::placed(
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
        let c = Collider::placed(
            Pose::IDENTITY,
            Geometry::Capsule {
                radius: 0.1,
                length: 2.0,
            },
        );
        assert!((c.lowest_z(&up) + 0.1).abs() < 1e-12);
        let b = Collider::placed(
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
    fn bounding_capsule_contains_box_corners() {
        let half = Vector3::new(0.1, 0.4, 0.2);
        let s = Collider::placed(Pose::IDENTITY, Geometry::Box { half });
        let (a, b, r) = s.capsule();
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let p = Vector3::new(sx * half.x, sy * half.y, sz * half.z);
                    let d2 = segment_distance_squared(&p, &p, &a, &b);
                    assert!(d2.sqrt() <= r + 1e-12);
                }
            }
        }
    }
}
