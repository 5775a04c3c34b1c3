//! The footprint polygon's check.

/// Checks that `poly` is a convex polygon — finite vertices in order (either direction), at least
/// three, no repeated consecutive vertex, no reflex turn, winding once around its inside, non-zero
/// area — and returns it counter-clockwise. Vertices on a straight edge are allowed.
///
/// ```
/// use graspmap_robot::convex_ccw;
/// let cw = [[0.3, 0.25], [0.3, -0.25], [-0.3, -0.25], [-0.3, 0.25]];
/// assert_eq!(convex_ccw(&cw).unwrap()[0], [-0.3, 0.25]);
/// // A bow tie turns both ways.
/// assert!(convex_ccw(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]).is_err());
/// ```
///
/// # Errors
///
/// A message saying which rule is broken.
pub fn convex_ccw(poly: &[[f64; 2]]) -> Result<Vec<[f64; 2]>, String> {
    let n = poly.len();
    if n < 3 {
        return Err(format!("needs at least 3 vertices, has {n}"));
    }
    if poly.iter().flatten().any(|v| !v.is_finite()) {
        return Err("vertices must be finite numbers".into());
    }
    let scale = poly
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-300);
    let edge = |i: usize| {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        [b[0] - a[0], b[1] - a[1]]
    };
    if let Some(i) = (0..n).find(|&i| edge(i)[0].hypot(edge(i)[1]) <= 1e-12 * scale) {
        return Err(format!(
            "vertices {i} and {} are the same point",
            (i + 1) % n
        ));
    }
    // Signed turn at each vertex; a convex polygon turns one way only and by one revolution in all.
    let mut total = 0.0;
    let (mut left, mut right) = (false, false);
    for i in 0..n {
        let (e1, e2) = (edge(i), edge((i + 1) % n));
        let cross = e1[0] * e2[1] - e1[1] * e2[0];
        let dot = e1[0] * e2[0] + e1[1] * e2[1];
        let turn = cross.atan2(dot);
        let tol = 1e-12;
        left |= turn > tol;
        right |= turn < -tol;
        total += turn;
    }
    let area2: f64 = (0..n)
        .map(|i| poly[i][0] * poly[(i + 1) % n][1] - poly[(i + 1) % n][0] * poly[i][1])
        .sum();
    if (left && right) || (total.abs() - std::f64::consts::TAU).abs() > 1e-6 {
        return Err("must be a convex polygon with its vertices in order".into());
    }
    if area2.abs() <= 1e-12 * scale * scale {
        return Err("has zero area".into());
    }
    let mut out = poly.to_vec();
    if total < 0.0 {
        out.reverse();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::convex_ccw;

    #[test]
    fn convex_polygons_pass_in_either_direction() {
        let ccw = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(convex_ccw(&ccw).unwrap(), ccw);
        let mut cw = ccw;
        cw.reverse();
        assert_eq!(convex_ccw(&cw).unwrap(), ccw);
        // A vertex in the middle of an edge changes nothing.
        let mid = [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(convex_ccw(&mid).is_ok());
    }

    #[test]
    fn non_convex_polygons_are_refused() {
        // A pentagram turns one way at every vertex but winds twice.
        let star: Vec<[f64; 2]> = (0..5)
            .map(|k| {
                let a = std::f64::consts::TAU * f64::from(2 * k) / 5.0;
                [a.cos(), a.sin()]
            })
            .collect();
        assert!(convex_ccw(&star).is_err());
        // A reflex vertex.
        let dart = [[0.0, 0.0], [2.0, 1.0], [0.0, 2.0], [0.5, 1.0]];
        assert!(convex_ccw(&dart).is_err());
        assert!(convex_ccw(&[[0.0, 0.0], [1.0, 0.0]]).is_err());
        assert!(convex_ccw(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).is_err());
        assert!(convex_ccw(&[[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).is_err());
        assert!(convex_ccw(&[[0.0, 0.0], [f64::NAN, 0.0], [0.0, 1.0]]).is_err());
    }
}
