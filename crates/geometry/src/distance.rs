//! Closed-form distances between points, segments and boxes: the exact
//! narrow phase of spheres, capsules and boxes.

use nalgebra::Vector3;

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
#[inline]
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

/// Squared distance between segments `p1..q1` and `p2..q2` (Ericson,
/// *Real-Time Collision Detection*, 5.1.9), robust to degenerate segments.
#[inline]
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
}
