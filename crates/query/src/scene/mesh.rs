//! Mesh obstacles: furniture from CAD or a scan (`[[obstacles]]` with `mesh = "table.stl"`).
//!
//! The mesh is read by the geometry crate's loaders (STL, OBJ, Collada), scaled, placed in the
//! world, split into its connected parts (triangles that share a vertex), and each part into
//! convex pieces by the geometry crate's convex decomposition
//! ([`mod@graspmap_geometry::decompose`]), whose union contains the part; a convex part is one
//! piece, its hull. Every check takes the
//! pieces: the arm's links and the gripper's boxes by GJK against each piece's hull, the
//! footprint against each piece's shadow on the floor (the convex outline of its vertices) for
//! the pieces that reach into the base's height band, so a base may stand under a table top that
//! is higher than it, between the legs. A table top's piece is where an object on it rests.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use graspmap_geometry::{
    Collider, ConvexHull, DecomposeOptions, Geometry, Pose, TriMesh, decompose,
};
use nalgebra::{Isometry3, Vector2, Vector3};

use crate::geometry::{Obb, convex_distance, polygon_contains};

/// Why a mesh file cannot be read: the geometry crate's error, re-exported on purpose (its
/// message names the file).
pub use graspmap_geometry::MeshError;

/// The default largest number of convex pieces each connected part of a mesh obstacle is split
/// into (`pieces`).
pub const DEFAULT_PIECES: usize = 8;

/// The most convex pieces a mesh obstacle may ask for.
pub const MAX_PIECES: usize = 256;

/// A mesh obstacle in the world: its convex pieces, shared (cloning copies no vertex).
#[derive(Clone, Debug)]
pub struct MeshObstacle {
    inner: Arc<Inner>,
}

#[derive(Debug)]
struct Inner {
    source: PathBuf,
    pieces: Vec<Piece>,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

/// One convex piece, world frame.
#[derive(Debug)]
pub(crate) struct Piece {
    /// The piece's hull, its vertices in the world (the collider's body frame is the world).
    pub collider: Collider,
    /// Its shadow on the floor: the convex outline of its vertices (world x-y), counter-clockwise.
    pub shadow: Vec<Vector2<f64>>,
    /// Its lowest and highest z (m).
    pub z: (f64, f64),
}

impl PartialEq for MeshObstacle {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.inner, &other.inner)
            || (self.inner.source == other.inner.source
                && self.inner.pieces.len() == other.inner.pieces.len()
                && self
                    .inner
                    .pieces
                    .iter()
                    .zip(&other.inner.pieces)
                    .all(|(a, b)| {
                        a.collider.hull().map(ConvexHull::vertices)
                            == b.collider.hull().map(ConvexHull::vertices)
                    }))
    }
}

impl MeshObstacle {
    /// Reads the mesh at `path` (STL, OBJ or Collada, by its extension), scales it by `scale`
    /// along its own axes, places its frame at `pose` in the world and splits each of its
    /// connected parts into at most `max_pieces` convex pieces.
    ///
    /// # Errors
    ///
    /// The file cannot be read, its format is unknown, it does not parse or holds no triangle.
    pub fn load(
        path: &Path,
        scale: [f64; 3],
        pose: &Isometry3<f64>,
        max_pieces: usize,
    ) -> Result<MeshObstacle, MeshError> {
        let mesh = TriMesh::from_file(path)?
            .scaled(scale)
            .transformed(&Pose::from_isometry(pose));
        Ok(MeshObstacle::from_world_mesh(
            &mesh,
            path.to_path_buf(),
            max_pieces,
        ))
    }

    /// The obstacle of a mesh whose vertices are in the world (m), named `source`: each of its
    /// connected parts split into at most `max_pieces` convex pieces. A mesh without triangles
    /// has no piece.
    pub(crate) fn from_world_mesh(
        mesh: &TriMesh,
        source: PathBuf,
        max_pieces: usize,
    ) -> MeshObstacle {
        let opts = DecomposeOptions {
            max_pieces: max_pieces.max(1),
            ..DecomposeOptions::default()
        };
        let pieces: Vec<Piece> = components(mesh)
            .iter()
            .flat_map(|part| decompose(part, &opts))
            .map(|hull| {
                let vertices = hull.vertices();
                let z = vertices
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |z, v| {
                        (z.0.min(v.z), z.1.max(v.z))
                    });
                let shadow = convex_outline(vertices.iter().map(|v| v.xy()).collect());
                Piece {
                    collider: Collider::placed(
                        Pose::IDENTITY,
                        Geometry::ConvexHull(Arc::new(hull)),
                    ),
                    shadow,
                    z,
                }
            })
            .collect();
        MeshObstacle::of_pieces(source, pieces)
    }

    fn of_pieces(source: PathBuf, pieces: Vec<Piece>) -> MeshObstacle {
        let (mut lo, mut hi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for p in &pieces {
            for v in p.collider.hull().map_or(&[][..], ConvexHull::vertices) {
                lo = lo.inf(v);
                hi = hi.sup(v);
            }
        }
        MeshObstacle {
            inner: Arc::new(Inner {
                source,
                pieces,
                lo,
                hi,
            }),
        }
    }

    /// The mesh file it was read from.
    pub fn source(&self) -> &Path {
        &self.inner.source
    }

    /// The number of convex pieces.
    pub fn piece_count(&self) -> usize {
        self.inner.pieces.len()
    }

    /// Each piece's vertices (world frame, m): the convex hull of that piece.
    pub fn piece_vertices(&self) -> impl Iterator<Item = &[Vector3<f64>]> {
        self.inner
            .pieces
            .iter()
            .filter_map(|p| p.collider.hull().map(ConvexHull::vertices))
    }

    /// Whether some piece has a volume: not every vertex in one plane.
    pub fn encloses_volume(&self) -> bool {
        self.inner
            .pieces
            .iter()
            .any(|p| p.collider.hull().is_some_and(ConvexHull::is_solid))
    }

    pub(crate) fn pieces(&self) -> &[Piece] {
        &self.inner.pieces
    }

    /// Lowest and highest z (m).
    pub fn z_range(&self) -> (f64, f64) {
        (self.inner.lo.z, self.inner.hi.z)
    }

    /// The world-aligned box around every piece.
    pub fn bounding_box(&self) -> Obb {
        let (lo, hi) = (self.inner.lo, self.inner.hi);
        Obb {
            centre: (lo + hi) * 0.5,
            rot: nalgebra::Matrix3::identity(),
            half: ((hi - lo) * 0.5).sup(&Vector3::zeros()),
        }
    }

    /// The pieces whose lowest point is below `z` (m), as an obstacle of their own; `None` when
    /// there is none: what of the mesh reaches into a band above the floor.
    pub(crate) fn below(&self, z: f64) -> Option<MeshObstacle> {
        if self.inner.pieces.iter().all(|p| p.z.0 < z) {
            return Some(self.clone());
        }
        let pieces: Vec<Piece> = self
            .inner
            .pieces
            .iter()
            .filter(|p| p.z.0 < z)
            .map(|p| Piece {
                collider: p.collider.clone(),
                shadow: p.shadow.clone(),
                z: p.z,
            })
            .collect();
        (!pieces.is_empty()).then(|| MeshObstacle::of_pieces(self.inner.source.clone(), pieces))
    }

    /// Distance (m) in the floor plane from the pieces' shadows to convex polygon `poly` (world
    /// x-y); 0 when one overlaps it.
    pub fn plan_distance(&self, poly: &[Vector2<f64>]) -> f64 {
        self.inner
            .pieces
            .iter()
            .map(|p| convex_distance(poly, &p.shadow))
            .fold(f64::INFINITY, f64::min)
    }

    /// Distance (m) in the floor plane from point `p` to the pieces' shadows; 0 inside one.
    pub fn plan_point_distance(&self, p: Vector2<f64>) -> f64 {
        self.plan_distance(&[p])
    }

    /// The top (m) of the highest piece whose top lies within `tolerance` of `bottom` and whose
    /// shadow holds `c`: where an object of lowest point `bottom` and centre `c` rests on it.
    pub(crate) fn rest_top(&self, bottom: f64, c: Vector2<f64>, tolerance: f64) -> Option<f64> {
        self.inner
            .pieces
            .iter()
            .filter(|p| (p.z.1 - bottom).abs() <= tolerance && polygon_contains(&p.shadow, c))
            .map(|p| p.z.1)
            .fold(None, |best: Option<f64>, t| {
                Some(best.map_or(t, |b| b.max(t)))
            })
    }
}

/// The connected parts of `mesh`: triangles sharing a vertex position (as the loaders give
/// them, exactly) are one part. CAD furniture is often a few closed parts (a top, four legs),
/// each convex, so each is then one piece, its own hull.
fn components(mesh: &TriMesh) -> Vec<TriMesh> {
    use std::collections::HashMap;
    // `+ 0.0` makes -0.0 the same position as 0.0.
    let key = |v: &Vector3<f64>| {
        [
            (v.x + 0.0).to_bits(),
            (v.y + 0.0).to_bits(),
            (v.z + 0.0).to_bits(),
        ]
    };
    let mut first: HashMap<[u64; 3], usize> = HashMap::new();
    // Union-find over the welded vertices.
    let welded: Vec<usize> = mesh
        .vertices
        .iter()
        .map(|v| {
            let n = first.len();
            *first.entry(key(v)).or_insert(n)
        })
        .collect();
    let mut parent: Vec<usize> = (0..first.len()).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for t in &mesh.triangles {
        let a = root(&mut parent, welded[t[0] as usize]);
        for &k in &t[1..] {
            let b = root(&mut parent, welded[k as usize]);
            parent[b] = a;
        }
    }
    let mut index: HashMap<usize, usize> = HashMap::new();
    let mut parts: Vec<TriMesh> = Vec::new();
    for t in &mesh.triangles {
        let r = root(&mut parent, welded[t[0] as usize]);
        let n = parts.len();
        let k = *index.entry(r).or_insert(n);
        if k == parts.len() {
            parts.push(TriMesh::default());
        }
        let part = &mut parts[k];
        let base = part.vertices.len() as u32;
        part.vertices
            .extend(t.iter().map(|&i| mesh.vertices[i as usize]));
        part.triangles.push([base, base + 1, base + 2]);
    }
    parts
}

/// The convex outline of `points` (counter-clockwise, no three in a line); a single point or a
/// segment when they are degenerate.
pub(crate) fn convex_outline(points: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    let flat: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
    graspmap_geometry::outline_2d(&flat)
        .iter()
        .map(|&i| points[i])
        .collect()
}

#[cfg(test)]
mod unit {
    use super::*;

    /// A closed box mesh from `lo` to `hi` (12 triangles, outward).
    pub(crate) fn box_mesh(mesh: &mut TriMesh, lo: [f64; 3], hi: [f64; 3]) {
        let base = mesh.vertices.len() as u32;
        for i in 0..8 {
            mesh.vertices.push(Vector3::new(
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ));
        }
        for [a, b, c] in [
            [0, 2, 3],
            [0, 3, 1],
            [4, 5, 7],
            [4, 7, 6],
            [0, 1, 5],
            [0, 5, 4],
            [2, 6, 7],
            [2, 7, 3],
            [0, 4, 6],
            [0, 6, 2],
            [1, 3, 7],
            [1, 7, 5],
        ] {
            mesh.triangles.push([base + a, base + b, base + c]);
        }
    }

    #[test]
    fn the_outline_of_a_square_and_its_inner_points_is_the_square() {
        let mut pts: Vec<Vector2<f64>> = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
            .iter()
            .map(|&(x, y)| Vector2::new(x, y))
            .collect();
        pts.extend([
            Vector2::new(0.5, 0.5),
            Vector2::new(0.5, 0.0),
            Vector2::new(0.2, 0.7),
        ]);
        let hull = convex_outline(pts);
        assert_eq!(hull.len(), 4, "{hull:?}");
        // Counter-clockwise: a positive area.
        let area: f64 = (0..4)
            .map(|i| hull[i].perp(&hull[(i + 1) % 4]))
            .sum::<f64>()
            * 0.5;
        assert!((area - 1.0).abs() < 1e-12, "{area}");
    }

    #[test]
    fn a_table_mesh_splits_into_its_top_and_legs_and_a_low_base_fits_under_its_top() {
        // A 1.0 × 0.6 m top 4 cm thick at 0.72 m on four 4 cm legs.
        let mut mesh = TriMesh::default();
        box_mesh(&mut mesh, [-0.5, -0.3, 0.72], [0.5, 0.3, 0.76]);
        for (x, y) in [(-0.46, -0.26), (0.46, -0.26), (-0.46, 0.26), (0.46, 0.26)] {
            box_mesh(
                &mut mesh,
                [x - 0.02, y - 0.02, 0.0],
                [x + 0.02, y + 0.02, 0.72],
            );
        }
        let table = MeshObstacle::from_world_mesh(&mesh, "table".into(), DEFAULT_PIECES);
        // Five closed parts, each convex: five pieces, each its part's hull.
        assert_eq!(table.piece_count(), 5);
        let (lo, hi) = table.z_range();
        assert!(lo.abs() < 1e-12 && (hi - 0.76).abs() < 1e-12);
        // The pieces are the parts: the top's and the legs' volumes.
        let volume: f64 = table
            .pieces()
            .iter()
            .filter_map(|p| p.collider.hull().map(ConvexHull::volume))
            .sum();
        let exact = 1.0 * 0.6 * 0.04 + 4.0 * 0.04 * 0.04 * 0.72;
        assert!((volume - exact).abs() < 1e-9, "{volume} vs {exact}");
        // A square 0.3 m footprint in the middle, under the top: clear of the legs below 0.4 m,
        // not of the whole table.
        let square: Vec<Vector2<f64>> =
            [(-0.15, -0.15), (0.15, -0.15), (0.15, 0.15), (-0.15, 0.15)]
                .iter()
                .map(|&(x, y)| Vector2::new(x, y))
                .collect();
        assert_eq!(table.plan_distance(&square), 0.0);
        let legs = table.below(0.4).unwrap();
        assert_eq!(legs.piece_count(), 4);
        let d = legs.plan_distance(&square);
        // The nearest leg's inner corner is at (0.44, 0.24), the square's at (0.15, 0.15).
        assert!((d - 0.29f64.hypot(0.09)).abs() < 1e-9, "{d}");
        assert!(table.below(0.0).is_none());
        // The object rests on the top, over the top's shadow only.
        assert_eq!(
            table.rest_top(0.76, Vector2::new(0.1, 0.1), 0.005),
            Some(0.76)
        );
        assert_eq!(table.rest_top(0.76, Vector2::new(0.7, 0.1), 0.005), None);
    }
}
