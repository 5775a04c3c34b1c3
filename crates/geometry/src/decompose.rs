//! Opt-in convex decomposition of a concave collision mesh (a gripper with
//! open fingers, a U-shaped bracket), so that the space between its parts
//! is not counted as the link.
//!
//! [`decompose`] splits the mesh's triangles recursively by planes: each
//! triangle is clipped into the two sides (the pieces of a triangle cut by
//! a plane go to both), the cut face joins both sides as one more polygon
//! (the convex outline of the points where the plane meets the surface,
//! which covers the solid's cross-section), and each side gets the hull of
//! its part. The union of the pieces' hulls **contains the mesh**: every
//! point of every triangle lies in some piece, and, for a closed mesh, the
//! solid too (a piece's solid is bounded by its surface and its cut faces,
//! all among its polygons, so the hull of its polygons holds it). Without
//! the cut faces a later cut could leave a piece only part of its boundary
//! (a slab's underside between two cuts) and its hull flat, the solid above
//! it in no piece.
//!
//! Choice of plane: for each piece, planes across the three axes of the
//! body frame and the three principal axes of the piece's points, at
//! [`DecomposeOptions::planes_per_axis`] evenly spaced positions; the plane
//! that makes the two hulls' total volume smallest wins. The piece whose
//! best split saves the most volume is split first, as long as the saving
//! is at least [`DecomposeOptions::min_gain`] of its hull's volume (its
//! concavity, as far as one plane can tell) and the mesh has fewer than
//! [`DecomposeOptions::max_pieces`] pieces. A convex mesh saves nothing and
//! stays one hull.
//!
//! Cost: each split tries `6 × planes_per_axis` planes, two hulls each, so
//! loading is slower by about that factor times the number of splits; each
//! piece is then a shape of its own in every check. Figures for the shipped
//! robots are in `docs/benchmarks.md`.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::hull::ConvexHull;
use crate::mesh::TriMesh;

type V = Vector3<f64>;

/// Settings of [`decompose`].
#[derive(Clone, Debug, PartialEq)]
pub struct DecomposeOptions {
    /// At most this many pieces per mesh. Default 8.
    pub max_pieces: usize,
    /// A piece is split only when the best plane saves at least this share
    /// of its hull's volume. Default 0.1.
    pub min_gain: f64,
    /// Candidate plane positions along each of the six directions. Default 7.
    pub planes_per_axis: usize,
}

impl Default for DecomposeOptions {
    fn default() -> Self {
        Self {
            max_pieces: 8,
            min_gain: 0.1,
            planes_per_axis: 7,
        }
    }
}

struct Piece {
    polys: Vec<Vec<V>>,
    hull: ConvexHull,
    volume: f64,
    /// The best split: (volume saved, the two sides).
    best: Option<(f64, Box<(Piece, Piece)>)>,
}

fn points(polys: &[Vec<V>]) -> Vec<V> {
    let mut p: Vec<V> = polys.iter().flatten().copied().collect();
    p.sort_by(|a, b| {
        a.x.total_cmp(&b.x)
            .then(a.y.total_cmp(&b.y))
            .then(a.z.total_cmp(&b.z))
    });
    p.dedup();
    p
}

fn piece(polys: Vec<Vec<V>>) -> Option<Piece> {
    let pts = points(&polys);
    if pts.is_empty() {
        return None;
    }
    let hull = ConvexHull::new(&pts);
    let volume = hull.volume();
    Some(Piece {
        polys,
        hull,
        volume,
        best: None,
    })
}

/// Clips a convex polygon by the plane `n · x = d`: the parts below and
/// above (points on the plane go to both).
fn clip(poly: &[V], n: &V, d: f64) -> (Vec<V>, Vec<V>) {
    let (mut lo, mut hi) = (Vec::new(), Vec::new());
    let m = poly.len();
    for i in 0..m {
        let (p, q) = (poly[i], poly[(i + 1) % m]);
        let (sp, sq) = (n.dot(&p) - d, n.dot(&q) - d);
        if sp <= 0.0 {
            lo.push(p);
        }
        if sp >= 0.0 {
            hi.push(p);
        }
        if (sp < 0.0 && sq > 0.0) || (sp > 0.0 && sq < 0.0) {
            let x = p + (q - p) * (sp / (sp - sq));
            lo.push(x);
            hi.push(x);
        }
    }
    (lo, hi)
}

fn split(polys: &[Vec<V>], n: &V, d: f64) -> (Vec<Vec<V>>, Vec<Vec<V>>) {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    // The points of the polygons on the plane: where the cut meets the surface.
    let mut cut = Vec::new();
    for p in polys {
        // A polygon touching the plane at a vertex or an edge leaves those
        // points on the other side too: harmless, they are on the plane.
        let (lo, hi) = clip(p, n, d);
        if !lo.is_empty() && !hi.is_empty() {
            cut.extend(lo.iter().filter(|x| hi.contains(x)).copied());
        }
        if !lo.is_empty() {
            a.push(lo);
        }
        if !hi.is_empty() {
            b.push(hi);
        }
    }
    // The cut face: the solid's cross-section is bounded by the cut points,
    // so their convex outline in the plane covers it. Both sides get it as a
    // polygon of their surface, so that a later cut of either side, through
    // the cross-section, still finds surface there (a piece whose surface is
    // only a table top's underside would otherwise leave out the solid above
    // it, bounded by cut faces alone).
    if let Some(cap) = outline_in_plane(&cut, n) {
        a.push(cap.clone());
        b.push(cap);
    }
    (a, b)
}

/// The convex outline, in order, of points lying in a plane of normal `n`;
/// `None` for fewer than three points off one line.
fn outline_in_plane(pts: &[V], n: &V) -> Option<Vec<V>> {
    let u = if n.x.abs() < 0.9 { V::x() } else { V::y() };
    let u = (u - n * n.dot(&u)).normalize();
    let v = n.cross(&u);
    let flat: Vec<[f64; 2]> = pts.iter().map(|x| [u.dot(x), v.dot(x)]).collect();
    let outline = crate::hull::outline_2d(&flat);
    (outline.len() >= 3).then(|| outline.iter().map(|&i| pts[i]).collect())
}

/// The six directions tried: the axes and the principal axes of `pts`.
fn directions(pts: &[V]) -> [V; 6] {
    let mean = pts.iter().sum::<V>() / pts.len() as f64;
    let mut cov = Matrix3::zeros();
    for p in pts {
        let r = p - mean;
        cov += r * r.transpose();
    }
    let eig = SymmetricEigen::new(cov);
    let e = |k: usize| {
        let v: V = eig.eigenvectors.column(k).into_owned();
        if v.iter().all(|x| x.is_finite()) && v.norm() > 0.5 {
            v.normalize()
        } else {
            V::ith(k, 1.0)
        }
    };
    [V::x(), V::y(), V::z(), e(0), e(1), e(2)]
}

fn find_best(p: &mut Piece, opts: &DecomposeOptions) {
    if p.volume <= 0.0 {
        return;
    }
    let pts = p.hull.vertices().to_vec();
    let mut best: Option<(f64, Box<(Piece, Piece)>)> = None;
    for n in directions(&pts) {
        let (lo, hi) = pts
            .iter()
            .map(|x| n.dot(x))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        for j in 0..opts.planes_per_axis {
            let d = lo + (hi - lo) * (j + 1) as f64 / (opts.planes_per_axis + 1) as f64;
            let (a, b) = split(&p.polys, &n, d);
            let (Some(a), Some(b)) = (piece(a), piece(b)) else {
                continue;
            };
            let saved = p.volume - a.volume - b.volume;
            if best.as_ref().is_none_or(|(s, _)| saved > *s) {
                best = Some((saved, Box::new((a, b))));
            }
        }
    }
    p.best = best.filter(|(s, _)| *s >= opts.min_gain * p.volume);
}

/// Convex pieces whose hulls together contain `mesh` (see the module doc).
/// A convex mesh, or one no plane improves by `min_gain`, gives one hull.
///
/// ```
/// use graspmap_geometry::{decompose, DecomposeOptions, ConvexHull, TriMesh};
/// use nalgebra::Vector3;
/// // Two unit cubes 3 m apart, as one mesh: two pieces, not one long hull.
/// let mut mesh = TriMesh::default();
/// for off in [0.0, 3.0] {
///     let base = mesh.vertices.len() as u32;
///     for i in 0..8 {
///         mesh.vertices.push(Vector3::new(off + (i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64));
///     }
///     for [a, b, c] in [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
///                       [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]] {
///         mesh.triangles.push([base + a, base + b, base + c]);
///     }
/// }
/// let pieces = decompose(&mesh, &DecomposeOptions::default());
/// let volume: f64 = pieces.iter().map(ConvexHull::volume).sum();
/// assert!(pieces.len() >= 2 && volume < 2.5, "{} pieces, {volume} m³", pieces.len());
/// ```
pub fn decompose(mesh: &TriMesh, opts: &DecomposeOptions) -> Vec<ConvexHull> {
    let polys: Vec<Vec<V>> = (0..mesh.triangles.len())
        .map(|t| mesh.triangle(t).to_vec())
        .collect();
    let Some(mut first) = piece(polys) else {
        return Vec::new();
    };
    if opts.max_pieces > 1 {
        find_best(&mut first, opts);
    }
    let mut pieces = vec![first];
    while pieces.len() < opts.max_pieces.max(1) {
        let pick = pieces
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.best.as_ref().map(|(s, _)| (i, *s)))
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
        let Some((i, _)) = pick else {
            break;
        };
        let p = pieces.swap_remove(i);
        let (_, sides) = p.best.expect("picked for its split");
        let (mut a, mut b) = *sides;
        if pieces.len() + 2 < opts.max_pieces {
            find_best(&mut a, opts);
            find_best(&mut b, opts);
        }
        // Keep the order deterministic: the new pieces where the old one was.
        pieces.insert(i.min(pieces.len()), b);
        pieces.insert(i.min(pieces.len()), a);
    }
    pieces.into_iter().map(|p| p.hull).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// A closed U: a base slab and two arms.
    fn u_shape() -> TriMesh {
        boxes(&[
            (V::new(0.0, 0.0, 0.0), V::new(1.0, 0.2, 0.2)),
            (V::new(0.0, 0.0, 0.2), V::new(0.2, 0.2, 1.0)),
            (V::new(0.8, 0.0, 0.2), V::new(1.0, 0.2, 1.0)),
        ])
    }

    /// The closed boxes `(lo, hi)` as one mesh.
    fn boxes(boxes: &[(V, V)]) -> TriMesh {
        let mut mesh = TriMesh::default();
        for &(lo, hi) in boxes {
            let base = mesh.vertices.len() as u32;
            for i in 0..8 {
                mesh.vertices.push(V::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                ));
            }
            for [a, b, c] in [
                [0, 1, 3],
                [0, 3, 2],
                [4, 6, 7],
                [4, 7, 5],
                [0, 4, 5],
                [0, 5, 1],
                [2, 3, 7],
                [2, 7, 6],
                [0, 2, 6],
                [0, 6, 4],
                [1, 5, 7],
                [1, 7, 3],
            ] {
                mesh.triangles.push([base + a, base + b, base + c]);
            }
        }
        mesh
    }

    #[test]
    fn pieces_contain_the_u_and_cut_its_gap() {
        let mesh = u_shape();
        let pieces = decompose(&mesh, &DecomposeOptions::default());
        let single = ConvexHull::new(&mesh.vertices).volume();
        let total: f64 = pieces.iter().map(ConvexHull::volume).sum();
        assert!(pieces.len() >= 3, "{} pieces", pieces.len());
        assert!(total < 0.6 * single, "{total} vs one hull {single}");
        // Every point of the solid U (sampled) is in some piece.
        let inside_u = |p: &V| {
            p.y > 0.0
                && p.y < 0.2
                && ((p.z > 0.0 && p.z < 0.2 && p.x > 0.0 && p.x < 1.0)
                    || (p.z >= 0.2
                        && p.z < 1.0
                        && (p.x > 0.0 && p.x < 0.2 || p.x > 0.8 && p.x < 1.0)))
        };
        let mut r = SplitMix64::new(4);
        let mut n = 0;
        for _ in 0..20_000 {
            let p = V::new(
                r.uniform(0.0, 1.0),
                r.uniform(0.0, 0.2),
                r.uniform(0.0, 1.0),
            );
            if inside_u(&p) {
                n += 1;
                assert!(
                    pieces.iter().any(|h| h.depth(&p) >= -1e-9),
                    "{p:?} is in no piece"
                );
            }
        }
        assert!(n > 1000);
        // The gap between the arms is mostly free.
        let gap = V::new(0.5, 0.1, 0.7);
        assert!(pieces.iter().all(|h| h.depth(&gap) < 0.0));
    }

    #[test]
    fn pieces_contain_a_table_top_cut_across_its_legs() {
        // A top 4 cm thick on four legs: cuts below the top, across it and between the legs
        // leave pieces whose only surface would be the top's underside, without the cut faces.
        let mut parts = vec![(V::new(-0.5, -0.3, 0.72), V::new(0.5, 0.3, 0.76))];
        for (x, y) in [(-0.46, -0.26), (0.46, -0.26), (-0.46, 0.26), (0.46, 0.26)] {
            parts.push((
                V::new(x - 0.02, y - 0.02, 0.0),
                V::new(x + 0.02, y + 0.02, 0.72),
            ));
        }
        let mesh = boxes(&parts);
        let opts = DecomposeOptions {
            max_pieces: 16,
            ..DecomposeOptions::default()
        };
        let pieces = decompose(&mesh, &opts);
        assert!(pieces.len() >= 5, "{} pieces", pieces.len());
        let mut r = SplitMix64::new(9);
        for &(lo, hi) in &parts {
            for _ in 0..3_000 {
                let p = V::new(
                    r.uniform(lo.x, hi.x),
                    r.uniform(lo.y, hi.y),
                    r.uniform(lo.z, hi.z),
                );
                assert!(
                    pieces.iter().any(|h| h.depth(&p) >= -1e-9),
                    "{p:?} is in no piece"
                );
            }
        }
    }

    #[test]
    fn a_convex_mesh_stays_one_hull() {
        let mut mesh = u_shape();
        mesh.triangles.truncate(12);
        mesh.vertices.truncate(8);
        let pieces = decompose(&mesh, &DecomposeOptions::default());
        assert_eq!(pieces.len(), 1);
    }
}
