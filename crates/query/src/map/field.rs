//! The distance field of a map: the exact Euclidean distance transform of its blocked cells.

use super::OccupancyMap;

/// The exact Euclidean distance transform of the blocked cells (Felzenszwalb and Huttenlocher,
/// "Distance Transforms of Sampled Functions", 2012): per cell the distance (m) from its centre
/// to the nearest blocked cell's centre, by the 1-D transform of the squared distances along
/// each column, then along each row.
pub(super) fn distance_field(map: &OccupancyMap) -> Vec<f32> {
    let blocked: Vec<bool> = map.cells.iter().map(|&c| map.blocks(c)).collect();
    let res = map.info.resolution;
    squared_distances(&blocked, map.width, map.height)
        .iter()
        .map(|&s| (s.sqrt() * res) as f32)
        .collect()
}

/// Per cell of a `w` × `h` grid (row by row), the squared distance in cells from its centre to
/// the nearest `blocked` cell's centre; infinite without one.
fn squared_distances(blocked: &[bool], w: usize, h: usize) -> Vec<f64> {
    let inf = f64::INFINITY;
    let mut g: Vec<f64> = blocked.iter().map(|&b| if b { 0.0 } else { inf }).collect();
    let n = w.max(h);
    let (mut f, mut d) = (vec![0.0; n], vec![0.0; n]);
    let (mut v, mut z) = (vec![0usize; n], vec![0.0; n + 1]);
    for i in 0..w {
        for j in 0..h {
            f[j] = g[j * w + i];
        }
        transform_1d(&f[..h], &mut d[..h], &mut v, &mut z);
        for j in 0..h {
            g[j * w + i] = d[j];
        }
    }
    for j in 0..h {
        f[..w].copy_from_slice(&g[j * w..(j + 1) * w]);
        transform_1d(&f[..w], &mut d[..w], &mut v, &mut z);
        g[j * w..(j + 1) * w].copy_from_slice(&d[..w]);
    }
    g
}

/// The squared distance transform of the samples `f` (infinite where nothing is) into `d`:
/// `d[q] = min over p of (q − p)² + f[p]`, by the lower envelope of parabolas.
fn transform_1d(f: &[f64], d: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let Some(first) = f.iter().position(|x| x.is_finite()) else {
        d.fill(f64::INFINITY);
        return;
    };
    let mut k = 0;
    v[0] = first;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in first + 1..n {
        if !f[q].is_finite() {
            continue;
        }
        loop {
            let p = v[k];
            let s = ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q - p) as f64);
            // z[0] is −∞, so k stays ≥ 0.
            if s <= z[k] {
                k -= 1;
                continue;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
            break;
        }
    }
    let mut k = 0;
    for (q, out) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        *out = dq * dq + f[p];
    }
}
