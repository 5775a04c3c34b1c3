//! Triangle meshes of the primitives, hulls and meshes a robot and a scene are made of.

use std::f64::consts::{PI, TAU};

use graspmap_geometry::{ConvexHull, Geometry as Shape, Pose, TriMesh};
use nalgebra::Vector3;

use crate::f32x3;

/// Segments around a cylinder, a capsule or a sphere's equator.
const SEGMENTS: usize = 24;

/// An indexed triangle mesh (m), counter-clockwise seen from outside.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Triangles {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Three vertex indices per triangle.
    pub indices: Vec<u32>,
}

impl Triangles {
    /// The box of half extents `half` (m) about the origin.
    pub fn cuboid(half: Vector3<f64>) -> Triangles {
        let mut t = Triangles::default();
        for i in 0..8u32 {
            let s = |bit: u32| if i & bit != 0 { 1.0 } else { -1.0 };
            t.push(&Vector3::new(s(1) * half.x, s(2) * half.y, s(4) * half.z));
        }
        // Each face's corners in turn, two triangles, wound to face out (vertex bit 1: +x,
        // 2: +y, 4: +z).
        const FACES: [[u32; 4]; 6] = [
            [0, 2, 6, 4], // −x
            [1, 5, 7, 3], // +x
            [0, 4, 5, 1], // −y
            [2, 3, 7, 6], // +y
            [0, 1, 3, 2], // −z
            [4, 6, 7, 5], // +z
        ];
        for [a, b, c, d] in FACES {
            t.indices.extend([a, c, b, a, d, c]);
        }
        t
    }

    /// The cylinder of `radius` (m) along z from `−length/2` to `length/2`.
    pub fn cylinder(radius: f64, length: f64) -> Triangles {
        let mut t = Triangles::default();
        let h = 0.5 * length;
        for k in 0..SEGMENTS {
            let a = TAU * k as f64 / SEGMENTS as f64;
            let (s, c) = a.sin_cos();
            t.push(&Vector3::new(radius * c, radius * s, -h));
            t.push(&Vector3::new(radius * c, radius * s, h));
        }
        let bottom = t.push(&Vector3::new(0.0, 0.0, -h));
        let top = t.push(&Vector3::new(0.0, 0.0, h));
        let n = SEGMENTS as u32;
        for k in 0..n {
            let (b0, t0) = (2 * k, 2 * k + 1);
            let (b1, t1) = (2 * ((k + 1) % n), 2 * ((k + 1) % n) + 1);
            t.indices
                .extend([b0, b1, t1, b0, t1, t0, bottom, b1, b0, top, t0, t1]);
        }
        t
    }

    /// The sphere of `radius` (m) about the origin.
    pub fn sphere(radius: f64) -> Triangles {
        Triangles::capsule(radius, 0.0)
    }

    /// The capsule of `radius` (m) about the segment from `(0, 0, −length/2)` to
    /// `(0, 0, length/2)`.
    pub fn capsule(radius: f64, length: f64) -> Triangles {
        let mut t = Triangles::default();
        let quarter = SEGMENTS / 4;
        let h = 0.5 * length;
        // Latitude rings from the south pole to the north: the southern hemisphere shifted down
        // by half the axis, the northern up (a sphere's equator once).
        let mut rings = Vec::new();
        for i in 0..=quarter {
            rings.push((-0.5 * PI + 0.5 * PI * i as f64 / quarter as f64, -h));
        }
        for i in usize::from(h == 0.0)..=quarter {
            rings.push((0.5 * PI * i as f64 / quarter as f64, h));
        }
        for &(lat, dz) in &rings {
            let (sl, cl) = lat.sin_cos();
            for k in 0..SEGMENTS {
                let (s, c) = (TAU * k as f64 / SEGMENTS as f64).sin_cos();
                t.push(&Vector3::new(
                    radius * cl * c,
                    radius * cl * s,
                    radius * sl + dz,
                ));
            }
        }
        let n = SEGMENTS as u32;
        for r in 0..rings.len() as u32 - 1 {
            for k in 0..n {
                let a = r * n + k;
                let b = r * n + (k + 1) % n;
                let (c, d) = (a + n, b + n);
                t.indices.extend([a, b, d, a, d, c]);
            }
        }
        t
    }

    /// The triangles of `mesh`.
    pub fn from_mesh(mesh: &TriMesh) -> Triangles {
        Triangles {
            positions: mesh.vertices.iter().map(f32x3).collect(),
            indices: mesh.triangles.iter().flatten().copied().collect(),
        }
    }

    /// The surface of a collision shape in its own frame (a hull's in its body frame, where
    /// its vertices are); `None` for a shape the geometry crate gained after this one (drawn as
    /// nothing rather than as something it is not).
    pub fn from_shape(shape: &Shape) -> Option<Triangles> {
        Some(match shape {
            Shape::Sphere { radius } => Triangles::sphere(*radius),
            Shape::Capsule { radius, length } => Triangles::capsule(*radius, *length),
            Shape::Cylinder { radius, length } => Triangles::cylinder(*radius, *length),
            Shape::Box { half } => Triangles::cuboid(*half),
            Shape::ConvexHull(h) => Triangles::from_hull(h),
            _ => return None,
        })
    }

    /// The faces of a convex hull (its vertices' frame).
    pub fn from_hull(hull: &ConvexHull) -> Triangles {
        Triangles {
            positions: hull.vertices().iter().map(f32x3).collect(),
            indices: hull.faces().iter().flatten().copied().collect(),
        }
    }

    /// These triangles moved by `pose`.
    pub fn transformed(mut self, pose: &Pose) -> Triangles {
        for p in &mut self.positions {
            let v = pose.transform_point(&Vector3::new(
                f64::from(p[0]),
                f64::from(p[1]),
                f64::from(p[2]),
            ));
            *p = f32x3(&v);
        }
        self
    }

    /// Appends `other`'s triangles.
    pub fn append(&mut self, other: &Triangles) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.indices.len() / 3
    }

    /// Whether there is no triangle.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    fn push(&mut self, v: &Vector3<f64>) -> u32 {
        self.positions.push(f32x3(v));
        (self.positions.len() - 1) as u32
    }
}

#[cfg(test)]
mod unit {
    use super::*;

    /// The enclosed volume by the divergence theorem: positive when every triangle faces out.
    fn volume(t: &Triangles) -> f64 {
        let v = |i: u32| {
            let p = t.positions[i as usize];
            Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
        };
        t.indices
            .chunks(3)
            .map(|c| v(c[0]).dot(&v(c[1]).cross(&v(c[2]))) / 6.0)
            .sum()
    }

    #[test]
    fn primitives_enclose_their_analytic_volume_facing_out() {
        let b = Triangles::cuboid(Vector3::new(0.1, 0.2, 0.3));
        assert!((volume(&b) - 0.048).abs() < 1e-8);
        // Polygonal approximations lie inside the true solids, within the chord's loss.
        let (r, l) = (0.1, 0.4);
        let cyl = volume(&Triangles::cylinder(r, l));
        let exact = PI * r * r * l;
        assert!(cyl < exact && cyl > 0.98 * exact, "{cyl} vs {exact}");
        let sph = volume(&Triangles::sphere(r));
        let exact = 4.0 / 3.0 * PI * r.powi(3);
        assert!(sph < exact && sph > 0.95 * exact, "{sph} vs {exact}");
        let cap = volume(&Triangles::capsule(r, l));
        let exact = PI * r * r * l + 4.0 / 3.0 * PI * r.powi(3);
        assert!(cap < exact && cap > 0.96 * exact, "{cap} vs {exact}");
    }

    #[test]
    fn a_capsule_reaches_its_ends_and_radius() {
        let c = Triangles::capsule(0.05, 0.3);
        let z: Vec<f32> = c.positions.iter().map(|p| p[2]).collect();
        let max = z.iter().copied().fold(f32::MIN, f32::max);
        let min = z.iter().copied().fold(f32::MAX, f32::min);
        assert!((max - 0.2).abs() < 1e-6 && (min + 0.2).abs() < 1e-6);
        assert!(c.positions.iter().all(|p| p[0].hypot(p[1]) <= 0.05 + 1e-6));
    }
}
