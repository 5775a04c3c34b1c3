//! Meshes themselves, triangle against triangle: a bounding-box tree
//! ([`MeshBvh`]) and the exact contact tests of meshes with meshes and with
//! shapes.
//!
//! Two meshes are in contact when two of their triangles come closer than
//! the margin (or intersect), or when one mesh lies inside the other (a
//! vertex of one inside the other by ray parity). Triangle pairs are pruned
//! by each mesh's tree. A shape against a mesh is tested by GJK against
//! each triangle the tree leaves, and by the same containment tests.
//!
//! The cost is that of the triangles near each other: fine for checking a
//! table's rows, far too slow for a sweep's every step, which is what the
//! hulls are for. Ray parity assumes a closed mesh; for an open one the
//! containment test may err, the triangle test does not.

use nalgebra::Vector3;

use crate::collide::{shape_distance, support_distance};
use crate::mesh::TriMesh;
use crate::shape::{Collider, Geometry};
use crate::spatial::Pose;

type V = Vector3<f64>;

/// An axis-aligned bounding-box tree over a mesh's triangles.
#[derive(Clone, Debug)]
pub struct MeshBvh {
    nodes: Vec<Node>,
    /// Triangle indices, each leaf a range of them.
    order: Vec<u32>,
}

#[derive(Clone, Debug)]
struct Node {
    lo: V,
    hi: V,
    /// Leaf: `start..start + count` of `order`; inner: children `start`
    /// and `start + 1`, `count == 0`.
    start: u32,
    count: u32,
}

const LEAF: usize = 4;

impl MeshBvh {
    /// Builds the tree (median splits along the longest axis).
    pub fn new(mesh: &TriMesh) -> MeshBvh {
        let n = mesh.triangles.len();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let cent: Vec<V> = (0..n)
            .map(|t| {
                let [a, b, c] = mesh.triangle(t);
                (a + b + c) / 3.0
            })
            .collect();
        let mut nodes = vec![Node {
            lo: V::zeros(),
            hi: V::zeros(),
            start: 0,
            count: 0,
        }];
        // (node, range start, range end)
        let mut stack = vec![(0usize, 0usize, n)];
        while let Some((ni, s, e)) = stack.pop() {
            let (mut lo, mut hi) = (V::repeat(f64::INFINITY), V::repeat(f64::NEG_INFINITY));
            for &t in &order[s..e] {
                for p in mesh.triangle(t as usize) {
                    lo = lo.inf(&p);
                    hi = hi.sup(&p);
                }
            }
            nodes[ni].lo = lo;
            nodes[ni].hi = hi;
            if e - s <= LEAF {
                nodes[ni].start = s as u32;
                nodes[ni].count = (e - s) as u32;
                continue;
            }
            let (mut clo, mut chi) = (V::repeat(f64::INFINITY), V::repeat(f64::NEG_INFINITY));
            for &t in &order[s..e] {
                clo = clo.inf(&cent[t as usize]);
                chi = chi.sup(&cent[t as usize]);
            }
            let axis = (chi - clo).imax();
            let mid = s + (e - s) / 2;
            order[s..e].select_nth_unstable_by(mid - s, |&x, &y| {
                cent[x as usize][axis]
                    .total_cmp(&cent[y as usize][axis])
                    .then(x.cmp(&y))
            });
            let left = nodes.len();
            nodes.push(Node {
                lo: V::zeros(),
                hi: V::zeros(),
                start: 0,
                count: 0,
            });
            nodes.push(Node {
                lo: V::zeros(),
                hi: V::zeros(),
                start: 0,
                count: 0,
            });
            nodes[ni].start = left as u32;
            nodes[ni].count = 0;
            stack.push((left, s, mid));
            stack.push((left + 1, mid, e));
        }
        MeshBvh { nodes, order }
    }

    fn leaf(&self, n: &Node) -> &[u32] {
        &self.order[n.start as usize..(n.start + n.count) as usize]
    }

    /// Every triangle whose box meets the box `lo..hi`.
    fn query_box(&self, lo: &V, hi: &V, out: &mut Vec<u32>) {
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i];
            if !boxes_meet(&n.lo, &n.hi, lo, hi, 0.0) {
                continue;
            }
            if n.count > 0 {
                out.extend_from_slice(self.leaf(n));
            } else {
                stack.push(n.start as usize);
                stack.push(n.start as usize + 1);
            }
        }
    }
}

fn boxes_meet(alo: &V, ahi: &V, blo: &V, bhi: &V, m: f64) -> bool {
    (0..3).all(|k| alo[k] <= bhi[k] + m && blo[k] <= ahi[k] + m)
}

/// The box around `lo..hi` mapped by `t`.
fn moved_box(t: &Pose, lo: &V, hi: &V) -> (V, V) {
    let c = t.transform_point(&((lo + hi) * 0.5));
    let h = (hi - lo) * 0.5;
    let r = t.rot.abs() * h;
    (c - r, c + r)
}

/// Whether two meshes, their bodies at `pa` and `pb`, come closer than
/// `margin` (m) or meet: a triangle pair within the margin (or crossing), or
/// one mesh inside the other.
pub fn meshes_within(
    (ma, ta): (&TriMesh, &MeshBvh),
    pa: &Pose,
    (mb, tb): (&TriMesh, &MeshBvh),
    pb: &Pose,
    margin: f64,
) -> bool {
    let rel = pa.inverse().mul(pb); // b's body frame in a's
    let m = margin.max(0.0);
    let mut stack = vec![(0usize, 0usize)];
    let mut tri_b: Vec<[V; 3]> = Vec::new();
    while let Some((i, k)) = stack.pop() {
        let (na, nb) = (&ta.nodes[i], &tb.nodes[k]);
        let (blo, bhi) = moved_box(&rel, &nb.lo, &nb.hi);
        if !boxes_meet(&na.lo, &na.hi, &blo, &bhi, m) {
            continue;
        }
        match (na.count > 0, nb.count > 0) {
            (true, true) => {
                tri_b.clear();
                tri_b.extend(
                    tb.leaf(nb)
                        .iter()
                        .map(|&t| mb.triangle(t as usize).map(|p| rel.transform_point(&p))),
                );
                for &t in ta.leaf(na) {
                    let x = ma.triangle(t as usize);
                    for y in &tri_b {
                        let d = triangle_distance(&x, y);
                        if d == 0.0 || d < m {
                            return true;
                        }
                    }
                }
            }
            (false, true) => {
                stack.push((na.start as usize, k));
                stack.push((na.start as usize + 1, k));
            }
            (true, false) => {
                stack.push((i, nb.start as usize));
                stack.push((i, nb.start as usize + 1));
            }
            (false, false) => {
                // Descend the larger box.
                if (na.hi - na.lo).norm_squared() >= (nb.hi - nb.lo).norm_squared() {
                    stack.push((na.start as usize, k));
                    stack.push((na.start as usize + 1, k));
                } else {
                    stack.push((i, nb.start as usize));
                    stack.push((i, nb.start as usize + 1));
                }
            }
        }
    }
    // No triangles near each other: one inside the other, or apart.
    let inv = rel.inverse();
    inside_mesh(mb, tb, &inv.transform_point(&ma.vertices[0]))
        || inside_mesh(ma, ta, &rel.transform_point(&mb.vertices[0]))
}

/// Whether `p` (mesh frame) is inside the closed mesh, by the parity of a
/// ray's crossings.
pub fn inside_mesh(mesh: &TriMesh, bvh: &MeshBvh, p: &V) -> bool {
    let root = &bvh.nodes[0];
    if (0..3).any(|k| p[k] < root.lo[k] || p[k] > root.hi[k]) {
        return false;
    }
    // A direction unlikely to graze an edge of a CAD mesh.
    let d = V::new(0.577_215_664_9, 0.316_227_766_0, 0.752_693_199_1).normalize();
    let inv = d.map(|x| 1.0 / x);
    let mut crossings = 0u32;
    let mut stack = vec![0usize];
    while let Some(i) = stack.pop() {
        let n = &bvh.nodes[i];
        if !ray_hits_box(p, &inv, &n.lo, &n.hi) {
            continue;
        }
        if n.count > 0 {
            for &t in bvh.leaf(n) {
                if ray_hits_triangle(p, &d, &mesh.triangle(t as usize)) {
                    crossings += 1;
                }
            }
        } else {
            stack.push(n.start as usize);
            stack.push(n.start as usize + 1);
        }
    }
    crossings % 2 == 1
}

fn ray_hits_box(o: &V, inv: &V, lo: &V, hi: &V) -> bool {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        let a = (lo[k] - o[k]) * inv[k];
        let b = (hi[k] - o[k]) * inv[k];
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    t0 <= t1
}

/// Möller–Trumbore, hits at `t > 0`.
fn ray_hits_triangle(o: &V, d: &V, t: &[V; 3]) -> bool {
    let e1 = t[1] - t[0];
    let e2 = t[2] - t[0];
    let p = d.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-300 {
        return false;
    }
    let inv = 1.0 / det;
    let s = o - t[0];
    let u = s.dot(&p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(&e1);
    let v = d.dot(&q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    e2.dot(&q) * inv > 0.0
}

/// The distance between two triangles (m), 0 when they meet.
pub fn triangle_distance(x: &[V; 3], y: &[V; 3]) -> f64 {
    for k in 0..3 {
        if segment_meets_triangle(&x[k], &x[(k + 1) % 3], y)
            || segment_meets_triangle(&y[k], &y[(k + 1) % 3], x)
        {
            return 0.0;
        }
    }
    let mut best = f64::INFINITY;
    for k in 0..3 {
        best = best.min(point_triangle_distance_squared(&x[k], y));
        best = best.min(point_triangle_distance_squared(&y[k], x));
        for m in 0..3 {
            best = best.min(crate::distance::segment_distance_squared(
                &x[k],
                &x[(k + 1) % 3],
                &y[m],
                &y[(m + 1) % 3],
            ));
        }
    }
    best.sqrt()
}

/// Whether segment `p..q` meets triangle `t` (a crossing of its plane
/// inside it; a segment in the triangle's plane meets it when it crosses an
/// edge, which the edge–edge distance finds).
fn segment_meets_triangle(p: &V, q: &V, t: &[V; 3]) -> bool {
    let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
    let dp = n.dot(&(p - t[0]));
    let dq = n.dot(&(q - t[0]));
    if dp * dq > 0.0 || (dp == 0.0 && dq == 0.0) {
        return false;
    }
    let x = p + (q - p) * (dp / (dp - dq));
    // Inside by edge signs.
    let s0 = n.dot(&(t[1] - t[0]).cross(&(x - t[0])));
    let s1 = n.dot(&(t[2] - t[1]).cross(&(x - t[1])));
    let s2 = n.dot(&(t[0] - t[2]).cross(&(x - t[2])));
    s0 >= 0.0 && s1 >= 0.0 && s2 >= 0.0 || s0 <= 0.0 && s1 <= 0.0 && s2 <= 0.0
}

/// Squared distance from `p` to triangle `t` (Ericson 5.1.5).
pub(crate) fn point_triangle_distance_squared(p: &V, t: &[V; 3]) -> f64 {
    let (a, b, c) = (t[0], t[1], t[2]);
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.norm_squared();
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return bp.norm_squared();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (p - (a + ab * v)).norm_squared();
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return cp.norm_squared();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (p - (a + ac * w)).norm_squared();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).norm_squared();
    }
    let denom = va + vb + vc;
    if denom.abs() < 1e-300 {
        // Degenerate: the nearest edge.
        return [(a, b), (b, c), (a, c)]
            .iter()
            .map(|(u, v)| crate::distance::segment_distance_squared(p, p, u, v))
            .fold(f64::INFINITY, f64::min);
    }
    let inv = 1.0 / denom;
    (p - (a + ab * (vb * inv) + ac * (vc * inv))).norm_squared()
}

/// Whether shape `s`, its body at `ps`, comes closer than `margin` (m) to
/// the mesh with tree `bvh`, its body at `pm`, or meets it: GJK of the shape
/// against each triangle near it, then the containment tests (the shape's
/// centre inside the mesh, or a mesh vertex inside the shape).
pub fn collider_mesh_within(
    s: &Collider,
    ps: &Pose,
    (mesh, bvh): (&TriMesh, &MeshBvh),
    pm: &Pose,
    margin: f64,
) -> bool {
    let margin = margin.max(0.0);
    let rel = pm.inverse().mul(ps); // the shape's body frame in the mesh's
    let (c, r) = s.bounding_sphere();
    let c = rel.transform_point(&c);
    let reach = V::repeat(r + margin);
    let mut tris = Vec::new();
    bvh.query_box(&(c - reach), &(c + reach), &mut tris);
    for &t in &tris {
        let tri = mesh.triangle(t as usize);
        let support = |d: &V| -> V {
            let mut best = tri[0];
            for p in &tri[1..] {
                if p.dot(d) > best.dot(d) {
                    best = *p;
                }
            }
            best
        };
        // The shape as seen from the mesh frame: distance to the triangle.
        let d = support_distance(s, &rel, &support, (tri[0] + tri[1] + tri[2]) / 3.0);
        if d == 0.0 || d < margin {
            return true;
        }
    }
    // Containment: the shape's centre inside the mesh, or a mesh vertex
    // inside the shape.
    if inside_mesh(mesh, bvh, &rel.transform_point(&s.local.pos)) {
        return true;
    }
    let v = rel.inverse().transform_point(&mesh.vertices[0]);
    let probe = Collider::new(
        Geometry::Sphere {
            radius: f64::MIN_POSITIVE,
        },
        Pose::from_translation(v),
    );
    shape_distance(s, &Pose::IDENTITY, &probe, &Pose::IDENTITY) == 0.0
}

/// GJK distance between two point sets' hulls given as support functions,
/// for the tests of this module.
#[cfg(test)]
fn point_sets_distance(a: &[V], b: &[V]) -> f64 {
    use crate::gjk::{Query, gjk};
    let s = |pts: &[V], d: &V| -> V {
        *pts.iter()
            .max_by(|x, y| x.dot(d).total_cmp(&y.dot(d)))
            .unwrap()
    };
    gjk(|d| s(a, d), |d| s(b, d), a[0] - b[0], Query::Distance).upper
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn triangle_distance_matches_gjk_of_the_triangles() {
        // Two triangles are convex: their distance is GJK's.
        let mut r = SplitMix64::new(3);
        let mut meets = 0;
        for _ in 0..2000 {
            let mut tri = |off: f64| -> [V; 3] {
                [0, 1, 2].map(|_| {
                    V::new(
                        r.uniform(-0.5, 0.5) + off,
                        r.uniform(-0.5, 0.5),
                        r.uniform(-0.5, 0.5),
                    )
                })
            };
            let (x, y) = (tri(0.0), tri(0.6));
            let d = triangle_distance(&x, &y);
            let g = point_sets_distance(&x, &y);
            if d == 0.0 {
                meets += 1;
                assert!(g < 1e-9, "meet by edges, GJK says {g}");
            } else {
                assert!((d - g).abs() < 1e-7, "{d} vs GJK {g}");
            }
        }
        assert!(meets > 20 && meets < 1900, "{meets}");
    }

    #[test]
    fn ray_parity_finds_the_inside_of_a_cube() {
        let mut b = crate::mesh::Builder::default();
        let c: Vec<u32> = (0..8)
            .map(|i| {
                b.vertex(V::new(
                    (i & 1) as f64,
                    (i >> 1 & 1) as f64,
                    (i >> 2 & 1) as f64,
                ))
            })
            .collect();
        for [p, q, r, s] in [
            [0, 1, 3, 2],
            [4, 6, 7, 5],
            [0, 4, 5, 1],
            [2, 3, 7, 6],
            [0, 2, 6, 4],
            [1, 5, 7, 3],
        ] {
            b.polygon(&[c[p], c[q], c[r], c[s]]);
        }
        let mesh = b.finish();
        let bvh = MeshBvh::new(&mesh);
        let mut r = SplitMix64::new(1);
        for _ in 0..500 {
            let p = V::new(
                r.uniform(-0.5, 1.5),
                r.uniform(-0.5, 1.5),
                r.uniform(-0.5, 1.5),
            );
            let inside = (0..3).all(|k| p[k] > 0.0 && p[k] < 1.0);
            assert_eq!(inside_mesh(&mesh, &bvh, &p), inside, "{p:?}");
        }
    }
}
