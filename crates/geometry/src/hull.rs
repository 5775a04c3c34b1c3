//! Convex hulls of point sets (quickhull) with a fast support function.
//!
//! [`ConvexHull::new`] builds the hull of a point cloud in `O(n log n)`
//! expected time. The hull keeps its vertices (a subset of the input
//! points), the triangles of its surface with their outward planes, and the
//! vertex adjacency of that surface, over which [`ConvexHull::support`]
//! climbs: on a convex polytope a vertex no neighbour of which is further
//! along a direction is the furthest of all, so the support of a hull of a
//! few hundred vertices costs a few dozen dot products instead of hundreds.
//! The climb starts from the precomputed support of the direction's octant
//! diagonal, so the result depends on the direction alone (no state carried
//! from call to call: a check gives the same answer whatever ran before).
//!
//! Containment is checked after construction: every input point must lie
//! inside every face plane (within a tolerance of `1e-9` of the cloud's
//! size). A point that the construction lost to rounding is added to the
//! vertex set and the support falls back to a scan of all vertices, so the
//! vertex set's hull contains the input in every case.

use nalgebra::Vector3;

/// The convex hull of a point set.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexHull {
    vertices: Vec<Vector3<f64>>,
    faces: Vec<[u32; 3]>,
    /// Outward unit normal and offset of each face: `n · x <= d` inside.
    planes: Vec<(Vector3<f64>, f64)>,
    /// Vertex adjacency (CSR): neighbours of `i` are
    /// `adj[adj_start[i]..adj_start[i + 1]]`.
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    /// The neighbours' positions in the order of `adj`, so that a climb step
    /// reads one run of memory.
    adj_pos: Vec<Vector3<f64>>,
    /// Support vertex of each of the 27 directions `(sx, sy, sz)` with
    /// `s ∈ {-1, 0, 1}`, the start of a climb (index `9 (sx+1) + 3 (sy+1) +
    /// (sz+1)`; the zero direction unused).
    start: [u32; 27],
    /// Whether the support climbs the adjacency (false: it scans).
    climb: bool,
    center: Vector3<f64>,
    radius: f64,
    /// A point deep inside and its depth (see [`ConvexHull::inner`]).
    inner: (Vector3<f64>, f64),
    /// A capsule containing the hull: segment ends and radius.
    capsule: (Vector3<f64>, Vector3<f64>, f64),
}

/// Below this many vertices the support scans them all.
const SCAN_BELOW: usize = 24;

impl ConvexHull {
    /// The convex hull of `points` (at least one point, all finite).
    /// Coplanar, collinear or coincident inputs give a flat hull whose
    /// vertices are the extreme points (no faces, so no volume).
    ///
    /// ```
    /// use graspmap_geometry::ConvexHull;
    /// use nalgebra::Vector3;
    /// // A cube's corners and its centre: the centre is not a hull vertex.
    /// let mut pts: Vec<_> = (0..8)
    ///     .map(|i| Vector3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64))
    ///     .collect();
    /// pts.push(Vector3::new(0.5, 0.5, 0.5));
    /// let h = ConvexHull::new(&pts);
    /// assert_eq!(h.vertices().len(), 8);
    /// assert_eq!(h.support(&Vector3::new(1.0, 2.0, 3.0)), Vector3::new(1.0, 1.0, 1.0));
    /// ```
    pub fn new(points: &[Vector3<f64>]) -> ConvexHull {
        assert!(!points.is_empty(), "the hull of no points");
        let (faces, mut vertices, planes) = match quickhull(points) {
            Some(h) => h,
            None => (Vec::new(), flat_extremes(points), Vec::new()),
        };
        let mut climb = !faces.is_empty();
        // Containment check; a lost point joins the vertex set.
        let (lo, hi) = bounds(points);
        let tol = 1e-9 * (hi - lo).norm().max(1e-12);
        if !planes.is_empty() {
            for p in points {
                if planes.iter().any(|(n, d)| n.dot(p) - d > tol) {
                    vertices.push(*p);
                    climb = false;
                }
            }
        }
        let n = vertices.len();
        // Adjacency from the face edges.
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(faces.len() * 6);
        for f in &faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                pairs.push((a, b));
                pairs.push((b, a));
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut adj_start = vec![0u32; n + 1];
        for &(a, _) in &pairs {
            adj_start[a as usize + 1] += 1;
        }
        for i in 0..n {
            adj_start[i + 1] += adj_start[i];
        }
        let adj: Vec<u32> = pairs.iter().map(|&(_, b)| b).collect();
        let adj_pos: Vec<Vector3<f64>> = adj.iter().map(|&b| vertices[b as usize]).collect();
        let (vlo, vhi) = bounds(&vertices);
        let center = (vlo + vhi) * 0.5;
        let radius = vertices
            .iter()
            .map(|v| (v - center).norm())
            .fold(0.0, f64::max);
        let mut hull = ConvexHull {
            vertices,
            faces,
            planes,
            adj_start,
            adj,
            adj_pos,
            start: [0; 27],
            climb: climb && n >= SCAN_BELOW,
            center,
            radius,
            inner: (center, f64::NEG_INFINITY),
            capsule: (center, center, radius),
        };
        hull.capsule = bounding_capsule(&hull.vertices, center, radius);
        let mean = hull.vertices.iter().sum::<Vector3<f64>>() / n as f64;
        hull.inner = [center, mean]
            .iter()
            .map(|p| (*p, hull.depth(p)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("two candidates");
        for (o, s) in hull.start.iter_mut().enumerate() {
            let d = Vector3::new(
                (o / 9) as f64 - 1.0,
                (o / 3 % 3) as f64 - 1.0,
                (o % 3) as f64 - 1.0,
            );
            *s = scan(&hull.vertices, &d) as u32;
        }
        hull
    }

    /// The hull's vertices (m, in the frame of the input points).
    #[inline]
    pub fn vertices(&self) -> &[Vector3<f64>] {
        &self.vertices
    }

    /// The triangles of the hull's surface, outward-facing (counter-clockwise
    /// seen from outside), indices into [`ConvexHull::vertices`]. Empty for a
    /// flat hull.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// The outward unit normal `n` and offset `d` of each face: a point `x`
    /// is inside the hull when `n · x <= d` for every face.
    pub fn planes(&self) -> &[(Vector3<f64>, f64)] {
        &self.planes
    }

    /// Centre of a sphere that contains the hull (m).
    #[inline]
    pub fn center(&self) -> Vector3<f64> {
        self.center
    }

    /// Radius of that sphere (m).
    #[inline]
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// A capsule that contains the hull: the ends of its segment (along the
    /// principal axis of the vertices) and its radius (m). The broad phase
    /// of the checks, tighter than the sphere for a long link.
    #[inline]
    pub fn capsule(&self) -> (Vector3<f64>, Vector3<f64>, f64) {
        self.capsule
    }

    /// A point inside the hull and its depth (m, the distance to the
    /// nearest face plane; `-inf` for a flat hull): the hull scaled by
    /// `1 - e / depth` about this point lies inside the hull eroded by `e`.
    #[inline]
    pub fn inner(&self) -> (Vector3<f64>, f64) {
        self.inner
    }

    /// Whether the hull has volume (at least four points not in a plane).
    pub fn is_solid(&self) -> bool {
        !self.faces.is_empty()
    }

    /// The index of a vertex furthest along `d` (any length, not zero).
    #[inline]
    pub fn support_index(&self, d: &Vector3<f64>) -> usize {
        if !self.climb {
            return scan(&self.vertices, d);
        }
        // The start: the nearest of the 26 directions, each component
        // rounded to -1, 0 or 1 against 0.4 of the largest.
        let m = d.x.abs().max(d.y.abs()).max(d.z.abs()) * 0.4;
        let class = |x: f64| -> usize {
            if x > m {
                2
            } else if x < -m {
                0
            } else {
                1
            }
        };
        let mut cur = self.start[9 * class(d.x) + 3 * class(d.y) + class(d.z)] as usize;
        let mut best = self.vertices[cur].dot(d);
        loop {
            let mut next = cur;
            let (s, e) = (
                self.adj_start[cur] as usize,
                self.adj_start[cur + 1] as usize,
            );
            for (k, p) in self.adj_pos[s..e].iter().enumerate() {
                let v = p.dot(d);
                if v > best {
                    best = v;
                    next = self.adj[s + k] as usize;
                }
            }
            if next == cur {
                return cur;
            }
            cur = next;
        }
    }

    /// A vertex furthest along `d`.
    #[inline]
    pub fn support(&self, d: &Vector3<f64>) -> Vector3<f64> {
        self.vertices[self.support_index(d)]
    }

    /// How deep `p` lies inside the hull (m): the distance to the nearest
    /// face plane, negative outside (a lower bound of the distance to the
    /// surface then). `-inf` for a flat hull.
    pub fn depth(&self, p: &Vector3<f64>) -> f64 {
        if self.planes.is_empty() {
            return f64::NEG_INFINITY;
        }
        self.planes
            .iter()
            .map(|(n, d)| d - n.dot(p))
            .fold(f64::INFINITY, f64::min)
    }

    /// The volume of the hull (m³), 0 for a flat one.
    pub fn volume(&self) -> f64 {
        let c = self.center;
        self.faces
            .iter()
            .map(|f| {
                let [a, b, d] = f.map(|i| self.vertices[i as usize] - c);
                a.dot(&b.cross(&d)) / 6.0
            })
            .sum()
    }

    /// The hull with every vertex mapped by `f` (a rigid motion or a
    /// scaling, so that the mapped vertices are the hull of the mapped
    /// points).
    pub(crate) fn map_rebuild(&self, f: impl Fn(&Vector3<f64>) -> Vector3<f64>) -> ConvexHull {
        let pts: Vec<Vector3<f64>> = self.vertices.iter().map(f).collect();
        ConvexHull::new(&pts)
    }
}

/// A capsule around `vs` along their principal axis; the bounding sphere
/// (`center`, `radius`) when the capsule would be no thinner.
fn bounding_capsule(
    vs: &[Vector3<f64>],
    center: Vector3<f64>,
    radius: f64,
) -> (Vector3<f64>, Vector3<f64>, f64) {
    let sphere = (center, center, radius);
    if vs.len() < 2 {
        return sphere;
    }
    let mean = vs.iter().sum::<Vector3<f64>>() / vs.len() as f64;
    let mut cov = nalgebra::Matrix3::zeros();
    for v in vs {
        let r = v - mean;
        cov += r * r.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let axis: Vector3<f64> = eig.eigenvectors.column(eig.eigenvalues.imax()).into_owned();
    if !axis.iter().all(|x| x.is_finite()) || axis.norm() < 0.5 {
        return sphere;
    }
    let axis = axis.normalize();
    // Radius: the farthest vertex from the axis line (a hair more, for the
    // rounding of the square roots below).
    let rho = |v: &Vector3<f64>| {
        let r = v - mean;
        (r - axis * r.dot(&axis)).norm()
    };
    let r = vs.iter().map(rho).fold(0.0, f64::max) * (1.0 + 1e-12) + 1e-12;
    // Segment ends: the tightest that still hold every vertex.
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vs {
        let t = (v - mean).dot(&axis);
        let s = (r * r - rho(v).powi(2)).max(0.0).sqrt();
        t0 = t0.min(t + s);
        t1 = t1.max(t - s);
    }
    let (t0, t1) = if t0 > t1 {
        let m = 0.5 * (t0 + t1);
        (m, m)
    } else {
        (t0, t1)
    };
    if r >= radius {
        return sphere;
    }
    (mean + axis * t0, mean + axis * t1, r)
}

#[inline]
fn scan(vs: &[Vector3<f64>], d: &Vector3<f64>) -> usize {
    let mut best = f64::NEG_INFINITY;
    let mut at = 0;
    for (i, v) in vs.iter().enumerate() {
        let x = v.dot(d);
        if x > best {
            best = x;
            at = i;
        }
    }
    at
}

fn bounds(points: &[Vector3<f64>]) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = points[0];
    let mut hi = points[0];
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

/// The extreme points of a cloud that spans less than three dimensions:
/// the ends of a segment, or the corners of the convex polygon (a 2-D
/// monotone chain in the cloud's plane). Points off that plane by the
/// rounding tolerance of quickhull (`1e-10` of the cloud's size) are
/// projected onto it.
fn flat_extremes(points: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let (lo, hi) = bounds(points);
    let size = (hi - lo).norm();
    if size == 0.0 {
        return vec![points[0]];
    }
    // Two far points, then the point furthest from their line.
    let a = points[scan(points, &(hi - lo))];
    let b = points[scan(points, &(lo - hi))];
    let (a, b) = if (b - a).norm() > 0.0 {
        (a, b)
    } else {
        (lo, hi)
    };
    let ab = (b - a).normalize();
    let far = points
        .iter()
        .max_by(|p, q| {
            let d = |x: &Vector3<f64>| ((x - a) - ab * (x - a).dot(&ab)).norm_squared();
            d(p).total_cmp(&d(q))
        })
        .expect("non-empty");
    let off = (far - a) - ab * (far - a).dot(&ab);
    if off.norm() <= 1e-10 * size {
        // Collinear: the two ends along the line.
        let lo_i = scan(points, &-ab);
        let hi_i = scan(points, &ab);
        return vec![points[lo_i], points[hi_i]];
    }
    let u = ab;
    let w = off.normalize();
    let flat: Vec<[f64; 2]> = points
        .iter()
        .map(|p| [(p - a).dot(&u), (p - a).dot(&w)])
        .collect();
    outline_2d(&flat).iter().map(|&i| points[i]).collect()
}

/// The convex outline of points in a plane, by Andrew's monotone chain: the indices of its
/// vertices in counter-clockwise order, no three in a line (points on an edge, and repeated
/// points, are left out); the two ends when the points are collinear, one point when they are
/// all one.
///
/// ```
/// use graspmap_geometry::outline_2d;
/// let square = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.5], [1.0, 1.0], [0.0, 1.0], [0.5, 0.0]];
/// assert_eq!(outline_2d(&square), vec![0, 1, 3, 4]);
/// ```
pub fn outline_2d(points: &[[f64; 2]]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&m, &n| {
        let (m, n) = (points[m], points[n]);
        m[0].total_cmp(&n[0]).then(m[1].total_cmp(&n[1]))
    });
    let cross = |o: usize, p: usize, r: usize| {
        let (o, p, r) = (points[o], points[p], points[r]);
        (p[0] - o[0]) * (r[1] - o[1]) - (p[1] - o[1]) * (r[0] - o[0])
    };
    let mut chain: Vec<usize> = Vec::new();
    for pass in 0..2 {
        let start = chain.len();
        for k in 0..order.len() {
            let p = if pass == 0 {
                order[k]
            } else {
                order[order.len() - 1 - k]
            };
            while chain.len() >= start + 2
                && cross(chain[chain.len() - 2], chain[chain.len() - 1], p) <= 0.0
            {
                chain.pop();
            }
            chain.push(p);
        }
        chain.pop();
    }
    if chain.is_empty() && !order.is_empty() {
        // Every point the same.
        chain.push(order[0]);
    }
    chain
}

struct Face {
    v: [u32; 3],
    n: Vector3<f64>,
    d: f64,
    /// Neighbour across edge `v[k] → v[k + 1]`.
    nb: [usize; 3],
    outside: Vec<u32>,
    alive: bool,
}

type Hull3 = (Vec<[u32; 3]>, Vec<Vector3<f64>>, Vec<(Vector3<f64>, f64)>);

/// Quickhull; `None` when the points span less than three dimensions.
fn quickhull(points: &[Vector3<f64>]) -> Option<Hull3> {
    let (lo, hi) = bounds(points);
    let size = (hi - lo).norm();
    if size == 0.0 {
        return None;
    }
    let eps = 1e-10 * size;
    // Initial tetrahedron: the widest pair of axis extremes, then the point
    // furthest from their line, then the point furthest from that plane.
    let mut ext = [0usize; 6];
    for (i, p) in points.iter().enumerate() {
        for k in 0..3 {
            if p[k] < points[ext[2 * k]][k] {
                ext[2 * k] = i;
            }
            if p[k] > points[ext[2 * k + 1]][k] {
                ext[2 * k + 1] = i;
            }
        }
    }
    let mut best = (0.0, 0, 0);
    for i in 0..6 {
        for k in i + 1..6 {
            let d = (points[ext[i]] - points[ext[k]]).norm_squared();
            if d > best.0 {
                best = (d, ext[i], ext[k]);
            }
        }
    }
    let (i0, i1) = (best.1, best.2);
    let (a, b) = (points[i0], points[i1]);
    let ab = (b - a).normalize();
    let mut i2 = usize::MAX;
    let mut dmax = eps;
    for (i, p) in points.iter().enumerate() {
        let r = p - a;
        let d = (r - ab * r.dot(&ab)).norm();
        if d > dmax {
            dmax = d;
            i2 = i;
        }
    }
    if i2 == usize::MAX {
        return None;
    }
    let c = points[i2];
    let n = (b - a).cross(&(c - a)).normalize();
    let mut i3 = usize::MAX;
    let mut dmax = eps;
    for (i, p) in points.iter().enumerate() {
        let d = (p - a).dot(&n).abs();
        if d > dmax {
            dmax = d;
            i3 = i;
        }
    }
    if i3 == usize::MAX {
        return None;
    }

    let mut faces: Vec<Face> = Vec::new();
    let make = |v: [u32; 3]| -> Face {
        let [p, q, r] = v.map(|i| points[i as usize]);
        let n = (q - p).cross(&(r - p)).normalize();
        Face {
            v,
            n,
            d: n.dot(&p),
            nb: [usize::MAX; 3],
            outside: Vec::new(),
            alive: true,
        }
    };
    let (i0, i1, i2, i3) = (i0 as u32, i1 as u32, i2 as u32, i3 as u32);
    // Orient the base so the fourth point is behind it.
    let base = if (points[i3 as usize] - a).dot(&n) > 0.0 {
        [i0, i2, i1]
    } else {
        [i0, i1, i2]
    };
    let [p, q, r] = base;
    faces.push(make([p, q, r]));
    faces.push(make([p, i3, q]));
    faces.push(make([q, i3, r]));
    faces.push(make([r, i3, p]));
    link_all(&mut faces);

    // Assign points to the face they are furthest above.
    let tet = [i0, i1, i2, i3];
    for (i, pt) in points.iter().enumerate() {
        if tet.contains(&(i as u32)) {
            continue;
        }
        let mut best = (eps, usize::MAX);
        for (fi, f) in faces.iter().enumerate() {
            let d = f.n.dot(pt) - f.d;
            if d > best.0 {
                best = (d, fi);
            }
        }
        if best.1 != usize::MAX {
            faces[best.1].outside.push(i as u32);
        }
    }

    let mut visible: Vec<usize> = Vec::new();
    let mut horizon: Vec<(u32, u32, usize)> = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut mark: Vec<u32> = vec![0; faces.len()];
    let mut round = 0u32;
    let mut fi = 0;
    while fi < faces.len() {
        if !faces[fi].alive || faces[fi].outside.is_empty() {
            fi += 1;
            continue;
        }
        // The eye: the furthest outside point of this face.
        let f = &faces[fi];
        let eye = *f
            .outside
            .iter()
            .max_by(|&&x, &&y| {
                (f.n.dot(&points[x as usize]) - f.d)
                    .total_cmp(&(f.n.dot(&points[y as usize]) - f.d))
            })
            .expect("non-empty");
        let e = points[eye as usize];
        // Visible faces, by a search from this one.
        round += 1;
        mark.resize(faces.len(), 0);
        visible.clear();
        stack.clear();
        stack.push(fi);
        mark[fi] = round;
        while let Some(g) = stack.pop() {
            visible.push(g);
            for k in 0..3 {
                let h = faces[g].nb[k];
                if mark[h] != round && faces[h].n.dot(&e) - faces[h].d > eps {
                    mark[h] = round;
                    stack.push(h);
                }
            }
        }
        // Horizon: edges of visible faces whose neighbour is not visible.
        horizon.clear();
        for &g in &visible {
            for k in 0..3 {
                let h = faces[g].nb[k];
                if mark[h] != round {
                    horizon.push((faces[g].v[k], faces[g].v[(k + 1) % 3], h));
                }
            }
        }
        // The horizon must be one simple loop; if rounding made it anything
        // else, drop this eye (the containment check catches the point).
        let mut starts: Vec<u32> = horizon.iter().map(|h| h.0).collect();
        starts.sort_unstable();
        if starts.windows(2).any(|w| w[0] == w[1]) {
            let fo = &mut faces[fi].outside;
            fo.retain(|&x| x != eye);
            continue;
        }
        // New faces from each horizon edge to the eye.
        let first_new = faces.len();
        for &(a, b, across) in &horizon {
            let mut nf = make([a, b, eye]);
            nf.nb[0] = across;
            let idx = faces.len();
            // The old neighbour now faces the new face.
            let o = &mut faces[across];
            for k in 0..3 {
                if o.v[k] == b && o.v[(k + 1) % 3] == a {
                    o.nb[k] = idx;
                }
            }
            faces.push(nf);
        }
        // Link the new faces with each other: face (a, b, eye) meets
        // (b, c, eye) across b → eye and (z, a, eye) across eye → a.
        let new = first_new..faces.len();
        for i in new.clone() {
            let (a, b) = (faces[i].v[0], faces[i].v[1]);
            for k in new.clone() {
                if faces[k].v[0] == b {
                    faces[i].nb[1] = k;
                }
                if faces[k].v[1] == a {
                    faces[i].nb[2] = k;
                }
            }
        }
        // Reassign the visible faces' outside points.
        let mut orphans: Vec<u32> = Vec::new();
        for &g in &visible {
            faces[g].alive = false;
            orphans.append(&mut faces[g].outside);
        }
        for pt in orphans {
            if pt == eye {
                continue;
            }
            let p = points[pt as usize];
            let mut best = (eps, usize::MAX);
            for k in new.clone() {
                let d = faces[k].n.dot(&p) - faces[k].d;
                if d > best.0 {
                    best = (d, k);
                }
            }
            if best.1 != usize::MAX {
                faces[best.1].outside.push(pt);
            }
        }
        // Faces before `fi` have empty outside sets, except the ones just
        // made, which are after it.
    }

    // Compact: hull vertices renumbered in order of first use.
    let mut remap: Vec<u32> = vec![u32::MAX; points.len()];
    let mut vertices = Vec::new();
    let mut out_faces = Vec::new();
    let mut planes = Vec::new();
    for f in faces.iter().filter(|f| f.alive) {
        let v = f.v.map(|i| {
            let r = &mut remap[i as usize];
            if *r == u32::MAX {
                *r = vertices.len() as u32;
                vertices.push(points[i as usize]);
            }
            *r
        });
        out_faces.push(v);
        planes.push((f.n, f.d));
    }
    Some((out_faces, vertices, planes))
}

/// Sets every face's neighbours from shared edges (for the first four).
fn link_all(faces: &mut [Face]) {
    for i in 0..faces.len() {
        for k in 0..3 {
            let (a, b) = (faces[i].v[k], faces[i].v[(k + 1) % 3]);
            for j in 0..faces.len() {
                if j == i {
                    continue;
                }
                for m in 0..3 {
                    if faces[j].v[m] == b && faces[j].v[(m + 1) % 3] == a {
                        faces[i].nb[k] = j;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    fn cloud(seed: u64, n: usize) -> Vec<Vector3<f64>> {
        let mut r = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                Vector3::new(
                    r.uniform(-1.0, 1.0),
                    r.uniform(-0.5, 0.5),
                    r.uniform(-0.2, 0.3),
                )
            })
            .collect()
    }

    #[test]
    fn hull_contains_its_points_and_support_is_the_maximum() {
        for seed in 0..20 {
            let pts = cloud(seed, 50 + 40 * seed as usize);
            let h = ConvexHull::new(&pts);
            assert!(h.is_solid());
            for p in &pts {
                assert!(h.depth(p) >= -1e-9, "point outside the hull");
            }
            // Every hull vertex is an input point.
            for v in h.vertices() {
                assert!(pts.contains(v));
            }
            // Euler: V - E + F = 2 for a triangulated sphere.
            let e = h.faces().len() * 3 / 2;
            assert_eq!(h.vertices().len() + h.faces().len(), e + 2);
            let mut r = SplitMix64::new(seed + 100);
            for _ in 0..200 {
                let d = Vector3::new(
                    r.uniform(-1.0, 1.0),
                    r.uniform(-1.0, 1.0),
                    r.uniform(-1.0, 1.0),
                );
                let best = pts
                    .iter()
                    .map(|p| p.dot(&d))
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!((h.support(&d).dot(&d) - best).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_bounding_capsule_holds_every_vertex() {
        for seed in 0..10 {
            let mut pts = cloud(seed, 300);
            for p in &mut pts {
                p.x *= 3.0; // long along x
            }
            let h = ConvexHull::new(&pts);
            let (a, b, r) = h.capsule();
            assert!(r < h.radius() * 0.5, "a long cloud gets a thin capsule");
            for v in h.vertices() {
                let ab = b - a;
                let t = if ab.norm_squared() > 0.0 {
                    ((v - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                assert!((v - (a + ab * t)).norm() <= r + 1e-12);
            }
        }
    }

    #[test]
    fn points_on_a_sphere_are_all_vertices() {
        let n = 500;
        let pts: Vec<Vector3<f64>> = (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = i as f64 * 2.399_963_229_728_653;
                Vector3::new(r * phi.cos(), r * phi.sin(), z)
            })
            .collect();
        let h = ConvexHull::new(&pts);
        assert_eq!(h.vertices().len(), n);
        assert!(h.climb);
        let vol = h.volume();
        let ball = 4.0 / 3.0 * std::f64::consts::PI;
        assert!(vol < ball && vol > 0.97 * ball, "{vol}");
    }

    #[test]
    fn flat_and_tiny_clouds_keep_their_extremes() {
        let square = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(1.0, 1.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.5, 0.5, 0.0),
        ];
        let h = ConvexHull::new(&square);
        assert!(!h.is_solid());
        assert_eq!(
            h.support(&Vector3::new(1.0, 1.0, 0.3)),
            Vector3::new(1.0, 1.0, 0.0)
        );
        let one = ConvexHull::new(&[Vector3::new(1.0, 2.0, 3.0)]);
        assert_eq!(one.support(&Vector3::x()), Vector3::new(1.0, 2.0, 3.0));
        // A big flat disc of points: every boundary point stays reachable.
        let disc: Vec<Vector3<f64>> = (0..400)
            .map(|i| {
                let a = i as f64 * 0.0157;
                let r = if i % 2 == 0 { 1.0 } else { 0.5 };
                Vector3::new(r * a.cos(), r * a.sin(), 0.0)
            })
            .collect();
        let h = ConvexHull::new(&disc);
        for p in disc.iter().step_by(2) {
            assert!((h.support(p).dot(p) - p.dot(p)).abs() < 1e-9);
        }
    }

    #[test]
    fn duplicate_and_grid_points_are_handled() {
        // A 5×5×5 grid: many coplanar points on each face.
        let mut pts = Vec::new();
        for i in 0..5 {
            for k in 0..5 {
                for m in 0..5 {
                    pts.push(Vector3::new(i as f64, k as f64, m as f64) * 0.1);
                    pts.push(Vector3::new(i as f64, k as f64, m as f64) * 0.1);
                }
            }
        }
        let h = ConvexHull::new(&pts);
        for p in &pts {
            assert!(h.depth(p) >= -1e-9);
        }
        assert!((h.volume() - 0.064).abs() < 1e-12, "{}", h.volume());
    }
}
