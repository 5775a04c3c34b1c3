//! Distance between convex shapes given by support functions (GJK).
//!
//! The Gilbert–Johnson–Keerthi iteration on the Minkowski difference
//! `A − B`: each step finds the point `v` of the current simplex closest to
//! the origin, and the support point `w` of `A − B` along `−v`. Then `|v|`
//! is an upper bound of the distance and `v·w / |v|` a lower bound, so a
//! query "closer than `m`?" stops as soon as either bound decides it, most
//! often after one or two steps for shapes far apart or deep in contact.
//! The closest point of a simplex is found by Voronoi-region tests (Ericson,
//! *Real-Time Collision Detection*, 5.1.5 and 9.5), keeping only the
//! vertices that span it.
//!
//! Everything here is on the stack; no state carries over between calls.

use nalgebra::Vector3;

type V = Vector3<f64>;

/// Lower and upper bounds of a distance (m).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bounds {
    pub lower: f64,
    pub upper: f64,
}

/// When to stop.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Query {
    /// As soon as the bounds say whether the distance is below `m`.
    Below(f64),
    /// At convergence.
    Distance,
}

const MAX_ITER: usize = 64;

/// GJK between the shapes whose support functions (a point of the shape
/// furthest along a direction, any length) are `sa` and `sb`, starting
/// from direction `v0` (the difference of two points of `A` and `B`, e.g.
/// their centres).
pub(crate) fn gjk<A, B>(sa: A, sb: B, v0: V, query: Query) -> Bounds
where
    A: Fn(&V) -> V,
    B: Fn(&V) -> V,
{
    let mut v = if v0.norm_squared() > 1e-30 {
        v0
    } else {
        V::x()
    };
    let mut s = [V::zeros(); 4];
    let mut n = 0usize;
    let mut lower = 0.0f64;
    let mut upper = f64::INFINITY;
    for _ in 0..MAX_ITER {
        let w = sa(&-v) - sb(&v);
        let vv = v.norm_squared();
        let vn = vv.sqrt();
        let vw = v.dot(&w);
        if vw > 0.0 {
            lower = lower.max(vw / vn);
        }
        if let Query::Below(m) = query
            && lower >= m
        {
            return Bounds { lower, upper };
        }
        // Converged: w adds nothing along v.
        if n > 0 && (vv - vw <= 1e-10 * vv || s[..n].contains(&w)) {
            return Bounds {
                lower,
                upper: upper.min(vn),
            };
        }
        s[n] = w;
        n += 1;
        let (c, m) = closest(&mut s, n);
        n = m;
        v = c;
        let d = v.norm();
        upper = upper.min(d);
        if n == 4 || d <= 1e-13 {
            // The origin is in the simplex: the shapes overlap.
            return Bounds {
                lower: 0.0,
                upper: 0.0,
            };
        }
        if let Query::Below(m) = query
            && upper < m
        {
            return Bounds { lower, upper };
        }
        if upper - lower <= 1e-12 + 1e-10 * upper {
            return Bounds { lower, upper };
        }
    }
    Bounds { lower, upper }
}

/// The point of the simplex `s[..n]` (newest last) closest to the origin;
/// `s` is reduced to the vertices that span it. Returns the point and the
/// new count (4 when the origin is inside a tetrahedron).
fn closest(s: &mut [V; 4], n: usize) -> (V, usize) {
    match n {
        1 => (s[0], 1),
        2 => segment(s),
        3 => triangle(s),
        _ => tetrahedron(s),
    }
}

fn segment(s: &mut [V; 4]) -> (V, usize) {
    let (a, b) = (s[0], s[1]);
    let ab = b - a;
    let t = -a.dot(&ab);
    if t <= 0.0 {
        return (a, 1);
    }
    let l = ab.norm_squared();
    if t >= l {
        s[0] = b;
        return (b, 1);
    }
    (a + ab * (t / l), 2)
}

/// Ericson 5.1.5 with the query point at the origin.
fn triangle(s: &mut [V; 4]) -> (V, usize) {
    let (a, b, c) = (s[0], s[1], s[2]);
    let ab = b - a;
    let ac = c - a;
    let ap = -a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, 1);
    }
    let bp = -b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        s[0] = b;
        return (b, 1);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let t = d1 / (d1 - d3);
        return (a + ab * t, 2);
    }
    let cp = -c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        s[0] = c;
        return (c, 1);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let t = d2 / (d2 - d6);
        s[1] = c;
        return (a + ac * t, 2);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        s[0] = b;
        s[1] = c;
        return (b + (c - b) * t, 2);
    }
    let denom = va + vb + vc;
    if denom.abs() < 1e-300 {
        // A degenerate triangle: its closest edge.
        return best_edge(s, [a, b, c]);
    }
    let inv = 1.0 / denom;
    (a + ab * (vb * inv) + ac * (vc * inv), 3)
}

fn best_edge(s: &mut [V; 4], p: [V; 3]) -> (V, usize) {
    let mut best = (f64::INFINITY, V::zeros(), [V::zeros(); 4], 0);
    for (i, k) in [(0, 1), (1, 2), (0, 2)] {
        let mut t = [p[i], p[k], V::zeros(), V::zeros()];
        let (c, m) = segment(&mut t);
        let d = c.norm_squared();
        if d < best.0 {
            best = (d, c, t, m);
        }
    }
    *s = best.2;
    (best.1, best.3)
}

fn tetrahedron(s: &mut [V; 4]) -> (V, usize) {
    let p = *s;
    // Faces with the vertex opposite each.
    let faces = [(0, 1, 2, 3), (0, 1, 3, 2), (0, 2, 3, 1), (1, 2, 3, 0)];
    let mut inside = true;
    let mut best = (f64::INFINITY, V::zeros(), [V::zeros(); 4], 0usize);
    let vol = (p[1] - p[0]).dot(&(p[2] - p[0]).cross(&(p[3] - p[0])));
    let scale = (p[1] - p[0])
        .norm()
        .max((p[2] - p[0]).norm())
        .max((p[3] - p[0]).norm());
    let degenerate = vol.abs() <= 1e-14 * scale * scale * scale;
    for (i, k, m, o) in faces {
        let n = (p[k] - p[i]).cross(&(p[m] - p[i]));
        let side_origin = -n.dot(&p[i]);
        let side_other = n.dot(&(p[o] - p[i]));
        let outside =
            degenerate || side_origin * side_other < 0.0 || side_origin == 0.0 && side_other == 0.0;
        if outside {
            inside = false;
            let mut t = [p[i], p[k], p[m], V::zeros()];
            let (c, cnt) = triangle(&mut t);
            let d = c.norm_squared();
            if d < best.0 {
                best = (d, c, t, cnt);
            }
        }
    }
    if inside {
        return (V::zeros(), 4);
    }
    *s = best.2;
    (best.1, best.3)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    fn support_of(pts: &[V]) -> impl Fn(&V) -> V + '_ {
        move |d: &V| {
            *pts.iter()
                .max_by(|a, b| a.dot(d).total_cmp(&b.dot(d)))
                .unwrap()
        }
    }

    /// Distance between two point sets' hulls by brute force over their
    /// vertex–vertex, vertex–edge and vertex–face features is hard; sample
    /// instead: the distance between the sets themselves bounds it above,
    /// and for two boxes the closed form checks it exactly.
    #[test]
    fn box_box_distance_matches_closed_form() {
        let mut r = SplitMix64::new(5);
        for _ in 0..300 {
            // Two axis-aligned boxes: the distance is the norm of the gaps.
            let ca = V::new(
                r.uniform(-1.0, 1.0),
                r.uniform(-1.0, 1.0),
                r.uniform(-1.0, 1.0),
            );
            let cb = V::new(
                r.uniform(-1.0, 1.0),
                r.uniform(-1.0, 1.0),
                r.uniform(-1.0, 1.0),
            );
            let ha = V::new(
                r.uniform(0.05, 0.4),
                r.uniform(0.05, 0.4),
                r.uniform(0.05, 0.4),
            );
            let hb = V::new(
                r.uniform(0.05, 0.4),
                r.uniform(0.05, 0.4),
                r.uniform(0.05, 0.4),
            );
            let corners = |c: V, h: V| -> Vec<V> {
                (0..8)
                    .map(|i| {
                        c + V::new(
                            if i & 1 == 0 { -h.x } else { h.x },
                            if i & 2 == 0 { -h.y } else { h.y },
                            if i & 4 == 0 { -h.z } else { h.z },
                        )
                    })
                    .collect()
            };
            let (pa, pb) = (corners(ca, ha), corners(cb, hb));
            let gap = (cb - ca).abs() - ha - hb;
            let truth = gap.map(|g| g.max(0.0)).norm();
            let b = gjk(support_of(&pa), support_of(&pb), ca - cb, Query::Distance);
            assert!(
                b.lower <= truth + 1e-9 && b.upper >= truth - 1e-9 && b.upper - truth < 1e-8,
                "{b:?} vs {truth}"
            );
            for m in [truth * 0.9, truth * 1.1 + 1e-6] {
                let q = gjk(support_of(&pa), support_of(&pb), ca - cb, Query::Below(m));
                let claimed_below = q.upper < m;
                let claimed_above = q.lower >= m;
                assert!(claimed_below || claimed_above || (q.upper - q.lower) < 1e-9);
                if claimed_below {
                    assert!(truth < m + 1e-9);
                }
                if claimed_above {
                    assert!(truth >= m - 1e-9);
                }
            }
        }
    }

    #[test]
    fn point_cloud_distance_is_bracketed_by_sampling() {
        // Random clouds: the hull distance is at most the smallest
        // point–point distance, and at least the gap along the line of
        // centres' separating direction found by brute force over many
        // directions.
        let mut r = SplitMix64::new(11);
        for _ in 0..100 {
            let off = V::new(
                r.uniform(0.0, 2.0),
                r.uniform(-1.0, 1.0),
                r.uniform(-1.0, 1.0),
            );
            let pa: Vec<V> = (0..20)
                .map(|_| {
                    V::new(
                        r.uniform(-0.3, 0.3),
                        r.uniform(-0.3, 0.3),
                        r.uniform(-0.3, 0.3),
                    )
                })
                .collect();
            let pb: Vec<V> = (0..20)
                .map(|_| {
                    off + V::new(
                        r.uniform(-0.3, 0.3),
                        r.uniform(-0.3, 0.3),
                        r.uniform(-0.3, 0.3),
                    )
                })
                .collect();
            let b = gjk(support_of(&pa), support_of(&pb), -off, Query::Distance);
            let pp = pa
                .iter()
                .flat_map(|x| pb.iter().map(move |y| (x - y).norm()))
                .fold(f64::INFINITY, f64::min);
            assert!(b.upper <= pp + 1e-12);
            // Separating-axis lower bound over sampled directions.
            let mut sep: f64 = 0.0;
            for i in 0..4000 {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / 4000.0;
                let rr = (1.0 - z * z).sqrt();
                let phi = i as f64 * 2.399_963_229_728_653;
                let d = V::new(rr * phi.cos(), rr * phi.sin(), z);
                let amax = pa
                    .iter()
                    .map(|p| p.dot(&d))
                    .fold(f64::NEG_INFINITY, f64::max);
                let bmin = pb.iter().map(|p| p.dot(&d)).fold(f64::INFINITY, f64::min);
                sep = sep.max(bmin - amax);
            }
            assert!(b.upper >= sep - 1e-12, "{b:?} below separation {sep}");
            assert!(b.upper - sep < 0.02, "{b:?} far from separation {sep}");
        }
    }
}
