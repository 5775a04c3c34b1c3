//! The drive on an occupancy map: a search over base poses (x, y, heading), the footprint at its
//! heading, as nav2's Smac planners search, instead of the disc of the footprint's circumscribed
//! radius that [`DriveGrid`](crate::path::DriveGrid) inflates obstacles by. A base 0.6 m long and
//! 0.5 m wide passes a 0.9 m door facing it; the disc (0.78 m across, plus margins) does not.
//!
//! # The lattice
//! States are the map's cells (in the map's own frame) times [`HEADINGS`] headings. A state is
//! free when no blocked cell meets its *mask*: the cells within the footprint margin plus half a
//! diagonal cell step of the footprint turned over the heading's whole bin (every 4° at most,
//! each turn's distance grown by the chord its vertices skip). The base is holonomic, as the paper's
//! (two prismatic joints and a revolute): a move goes to one of the 8 neighbouring cells at the
//! same heading (length: one cell, or √2), or turns to a neighbouring heading in place (costed
//! [`TURN_COST`] m per bin, not counted in the length). Two free neighbouring states hold the
//! whole move between them: each mask covers the half of the step next to its cell, and the
//! turns of both bins.
//!
//! # The search
//! Weighted A* (the heuristic times [`HEURISTIC_WEIGHT`], so a drive found is at most that many
//! times the lattice's shortest) from the drive's end back to its start, on cells of the region
//! about the drive's ends (their bounding box padded by [`REGION_PAD`] m, within the map). The
//! heuristic is the shortest 8-connected path to the start over the cells where the disc
//! inscribed in the footprint (grown by the margin) is clear, its diagonal steps costing 1.4
//! cells (below √2), by Dijkstra with Dial's buckets, once per start (the scene's start serves
//! every candidate): every lattice path's cells are such cells, so it never overestimates. The
//! ends join the lattice by a straight drive at their own heading (the footprint checked every
//! centimetre) to a free state whose cell is within half a diagonal of the point reached.
//!
//! The scene's obstacles in the base's height band (boxes, cylinders, the pieces of meshes that
//! reach into it) are drawn into the lattice's cells (every cell whose square meets their floor
//! outline is blocked), beside the map's blocked cells.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::f64::consts::{SQRT_2, TAU};
use std::hash::BuildHasherDefault;
use std::sync::{Arc, Mutex};

use nalgebra::Vector2;

use crate::geometry::{BasePose, cell_square, convex_distance};
use crate::map::OccupancyMap;
use crate::path::NEIGHBOURS;
use crate::scene::ObstacleShape;

/// Headings of the lattice (22.5° apart).
pub const HEADINGS: usize = 16;

/// The search's cost of turning by one heading bin (m).
pub const TURN_COST: f64 = 0.01;

/// The weight of the heuristic (weighted A*): a drive found is at most this many times the
/// shortest one on the lattice, for far fewer states searched than with 1.
pub const HEURISTIC_WEIGHT: f64 = 1.2;

/// How far (m) the search region reaches beyond the bounding box of a drive's ends.
pub const REGION_PAD: f64 = 3.0;

/// The longest straight drive (m) that joins an end to the lattice.
const JOIN_LENGTH: f64 = 1.0;

/// Per heading, the cells (di, dj) of a state's mask.
type Masks = Vec<Vec<(i32, i32)>>;

/// One drive: its waypoints (world x, y, yaw), the ends first and last, and its length (m):
/// the straight legs and the lattice moves (turns in place add no length).
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// Waypoints in order; consecutive ones differ by a straight move at one heading or by a
    /// turn in place.
    pub waypoints: Vec<BasePose>,
    /// Length (m).
    pub length: f64,
}

/// The lattice of one query on one map: its region, the blocked cells, the masks, and what the
/// searches learnt (state freedom, heuristics per goal).
#[derive(Debug)]
pub(crate) struct Lattice {
    res: f64,
    /// The map frame: origin (world) and (sin, cos) of its yaw.
    origin: Vector2<f64>,
    sin_cos: (f64, f64),
    map_yaw: f64,
    /// The region's first cell (map cell indices) and size.
    i0: usize,
    j0: usize,
    w: usize,
    h: usize,
    blocked: Vec<bool>,
    /// Per heading, the cells (di, dj) of the mask.
    masks: Arc<Masks>,
    /// Per state: 0 not known, 1 free, 2 blocked.
    state: Vec<u8>,
    /// The heuristic (m) per cell, per goal cell.
    heuristics: HashMap<usize, Arc<Vec<f32>>>,
    /// Cells where the inscribed disc of the grown footprint is clear.
    disc_free: Vec<bool>,
    /// Cells free at every heading without looking at their masks: the nearest blocked cell's
    /// centre lies farther than any mask cell's, and every mask cell lies in the region.
    open: Vec<bool>,
    /// The search's cost (m) and parent per state it reached, cleared before each search: a
    /// search reaches a small share of the region's states, which would cost more to lay out
    /// and reset as arrays than to hash.
    reached: HashMap<usize, (f64, u32), BuildHasherDefault<StateHash>>,
}

/// A search entry: `f`, then the larger `g` first among equal `f` (deeper states first, which
/// keeps the search off the plateaus of equal headings).
#[derive(Copy, Clone, PartialEq)]
struct Open(f64, f64, usize);

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then(self.1.total_cmp(&other.1))
            .then(other.2.cmp(&self.2))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Lattice {
    /// The lattice about `ends` (world x-y), on `map`, with the scene's `obstacles` in the base's
    /// band, for a footprint (robot frame, counter-clockwise) grown by `margin` (m).
    pub fn new(
        map: &OccupancyMap,
        obstacles: &[ObstacleShape],
        footprint: &[Vector2<f64>],
        margin: f64,
        ends: &[Vector2<f64>],
    ) -> Lattice {
        let info = map.info();
        let res = info.resolution;
        let (s, c) = info.origin[2].sin_cos();
        let origin = Vector2::new(info.origin[0], info.origin[1]);
        let to_local = |p: Vector2<f64>| {
            let d = p - origin;
            Vector2::new(c * d.x + s * d.y, -s * d.x + c * d.y)
        };
        let (mw, mh) = map.size();
        let (mut lo, mut hi) = (to_local(ends[0]), to_local(ends[0]));
        for e in ends {
            let p = to_local(*e);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        let cell = |v: f64, n: usize| ((v / res).floor().max(0.0) as usize).min(n);
        let (i0, i1) = (cell(lo.x - REGION_PAD, mw), cell(hi.x + REGION_PAD, mw - 1));
        let (j0, j1) = (cell(lo.y - REGION_PAD, mh), cell(hi.y + REGION_PAD, mh - 1));
        let (w, h) = (
            (i1 + 1).saturating_sub(i0).max(1),
            (j1 + 1).saturating_sub(j0).max(1),
        );
        // The region's blocked cells and distance field (m, from each cell's centre to the
        // nearest blocked centre), the map's own; then the obstacles' outlines, each new blocked
        // cell lowering the field about it as far as the field is read (the disc and the masks'
        // reach).
        let masks = cached_masks(footprint, margin, res);
        // The inscribed disc's radius about the base origin, grown by the margin.
        let disc = inscribed_radius(footprint).unwrap_or(0.0) + margin;
        let cells = masks.iter().flatten();
        let span = cells
            .clone()
            .map(|&(di, dj)| di.abs().max(dj.abs()))
            .max()
            .unwrap_or(0) as usize;
        let far = cells
            .map(|&(di, dj)| f64::from(di).hypot(f64::from(dj)))
            .fold(0.0, f64::max)
            * res;
        let mut blocked = vec![false; w * h];
        let mut field = vec![0.0f32; w * h];
        for jj in 0..h {
            for ii in 0..w {
                let (b, d) = map.grid_cell(i0 + ii, j0 + jj);
                blocked[jj * w + ii] = b;
                field[jj * w + ii] = d;
            }
        }
        let reach = disc.max(far) + res;
        let around = (reach / res).ceil() as i64;
        for o in obstacles {
            let b = o.bounding_box();
            let r = b.half.xy().norm();
            let p = to_local(b.centre.xy());
            let range = |v: f64, first: usize, n: usize| {
                let a = ((v - r) / res).floor() - first as f64;
                let z = ((v + r) / res).floor() - first as f64;
                (
                    a.max(0.0) as usize,
                    (z.max(-1.0) + 1.0).min(n as f64) as usize,
                )
            };
            let (ia, ib) = range(p.x, i0, w);
            let (ja, jb) = range(p.y, j0, h);
            for jj in ja..jb {
                for ii in ia..ib {
                    if blocked[jj * w + ii] {
                        continue;
                    }
                    let (x0, y0) = ((i0 + ii) as f64 * res, (j0 + jj) as f64 * res);
                    // The cell's square in the world.
                    let square = cell_square(x0, y0, res)
                        .map(|q| origin + Vector2::new(c * q.x - s * q.y, s * q.x + c * q.y));
                    if o.plan_distance(&square) > 0.0 {
                        continue;
                    }
                    blocked[jj * w + ii] = true;
                    for dj in -around..=around {
                        for di in -around..=around {
                            let (a, b) = (ii as i64 + di, jj as i64 + dj);
                            if a < 0 || b < 0 || a >= w as i64 || b >= h as i64 {
                                continue;
                            }
                            let d = ((di * di + dj * dj) as f64).sqrt() * res;
                            let k = b as usize * w + a as usize;
                            field[k] = field[k].min(d as f32);
                        }
                    }
                }
            }
        }
        // A cell is disc-free when its centre is at least `disc` from every blocked cell's
        // centre. A free state's mask holds the disc grown by half a diagonal, so no blocked
        // square comes within `disc` of its cell's centre, nor any blocked centre: every free
        // state's cell is disc-free, as the heuristic needs. (The field is the map's, over all
        // its cells: at least as near a blocked cell as the region's own would be.)
        let disc_free: Vec<bool> = field.iter().map(|&d| f64::from(d) >= disc).collect();
        // Open: every mask cell nearer than the nearest blocked centre (with a hair for the
        // field's f32 rounding), and inside the region.
        let open: Vec<bool> = (0..w * h)
            .map(|k| {
                let (i, j) = (k % w, k / w);
                f64::from(field[k]) > far + 1e-4
                    && i >= span
                    && j >= span
                    && i + span < w
                    && j + span < h
            })
            .collect();
        Lattice {
            res,
            origin,
            sin_cos: (s, c),
            map_yaw: info.origin[2],
            i0,
            j0,
            w,
            h,
            blocked,
            masks,
            state: vec![0; w * h * HEADINGS],
            heuristics: HashMap::new(),
            disc_free,
            open,
            reached: HashMap::default(),
        }
    }

    /// The search's cost (m) of state `s`: infinite when not reached.
    fn cost(&self, s: usize) -> f64 {
        self.reached.get(&s).map_or(f64::INFINITY, |r| r.0)
    }

    /// The region cell holding world point `p`, if inside.
    fn cell_of(&self, p: Vector2<f64>) -> Option<usize> {
        let (s, c) = self.sin_cos;
        let d = p - self.origin;
        let u = Vector2::new(c * d.x + s * d.y, -s * d.x + c * d.y) / self.res;
        let (i, j) = (u.x.floor() - self.i0 as f64, u.y.floor() - self.j0 as f64);
        if i < 0.0 || j < 0.0 || i >= self.w as f64 || j >= self.h as f64 {
            return None;
        }
        Some(j as usize * self.w + i as usize)
    }

    /// The world centre of region cell `k`.
    fn centre(&self, k: usize) -> Vector2<f64> {
        let (s, c) = self.sin_cos;
        let (i, j) = ((k % self.w + self.i0) as f64, (k / self.w + self.j0) as f64);
        let (x, y) = ((i + 0.5) * self.res, (j + 0.5) * self.res);
        self.origin + Vector2::new(c * x - s * y, s * x + c * y)
    }

    /// The heading bin nearest world yaw `yaw`.
    fn bin(&self, yaw: f64) -> usize {
        let a = (yaw - self.map_yaw).rem_euclid(TAU);
        ((a / TAU * HEADINGS as f64).round() as usize) % HEADINGS
    }

    /// The world yaw of bin `k`.
    fn yaw(&self, k: usize) -> f64 {
        crate::geometry::wrap_angle(self.map_yaw + k as f64 * TAU / HEADINGS as f64)
    }

    fn free(&mut self, cell: usize, k: usize) -> bool {
        if self.open[cell] {
            return true;
        }
        let s = cell * HEADINGS + k;
        if self.state[s] == 0 {
            let (i, j) = ((cell % self.w) as i32, (cell / self.w) as i32);
            let clear = self.masks[k].iter().all(|&(di, dj)| {
                let (a, b) = (i + di, j + dj);
                a >= 0
                    && b >= 0
                    && a < self.w as i32
                    && b < self.h as i32
                    && !self.blocked[b as usize * self.w + a as usize]
            });
            self.state[s] = if clear { 1 } else { 2 };
        }
        self.state[s] == 1
    }

    /// The heuristic to goal cell `goal` (computed on first use): the shortest 8-connected path
    /// over the disc-free cells with straight steps of 5 and diagonal ones of 7 units of a fifth
    /// of a cell (7/5 < √2, so it never exceeds the lattice's path), by Dial's buckets.
    fn heuristic(&mut self, goal: usize) -> Arc<Vec<f32>> {
        let (w, h, res) = (self.w, self.h, self.res);
        let disc_free = &self.disc_free;
        self.heuristics
            .entry(goal)
            .or_insert_with(|| Arc::new(chamfer_distances(disc_free, w, h, goal, res)))
            .clone()
    }

    /// Joins `pose` to a free state: the nearest cell's state at the nearest heading when free,
    /// else by a straight drive at the pose's heading (the exact footprint `clear` every
    /// centimetre) in one of 16 directions, up to [`JOIN_LENGTH`]. Returns the state and the
    /// straight leg's end.
    fn join(
        &mut self,
        pose: &BasePose,
        clear: &impl Fn(&BasePose) -> bool,
    ) -> Option<(usize, usize, BasePose)> {
        let k = self.bin(pose.yaw);
        let here = self.cell_of(Vector2::new(pose.x, pose.y))?;
        if self.free(here, k) {
            return Some((here, k, *pose));
        }
        let step = 0.01;
        let mut best: Option<(usize, usize, BasePose, f64)> = None;
        for dir in 0..16 {
            let a = f64::from(dir) * TAU / 16.0;
            let u = Vector2::new(a.cos(), a.sin());
            let mut t = step;
            while t <= JOIN_LENGTH && best.as_ref().is_none_or(|b| t < b.3) {
                let p = BasePose::new(pose.x + t * u.x, pose.y + t * u.y, pose.yaw);
                if !clear(&p) {
                    break;
                }
                let Some(cell) = self.cell_of(Vector2::new(p.x, p.y)) else {
                    break;
                };
                if self.free(cell, k) {
                    best = Some((cell, k, p, t));
                    break;
                }
                t += step;
            }
        }
        best.map(|(c, k, p, _)| (c, k, p))
    }

    /// The drive from `from` to `to` on the lattice, if there is one; `clear` is the exact
    /// footprint check of a pose (with the margin).
    pub fn route(
        &mut self,
        from: &BasePose,
        to: &BasePose,
        clear: impl Fn(&BasePose) -> bool,
    ) -> Option<Route> {
        let (sc, sk, sp) = self.join(from, &clear)?;
        let (gc, gk, gp) = self.join(to, &clear)?;
        // The search runs from `to` back to `from` (the moves are reversible), so that the
        // heuristic is to `from`: the start of the scene for every candidate, computed once.
        let hcell = self.heuristic(sc);
        if !hcell[gc].is_finite() {
            return None;
        }
        let index = |c: usize, k: usize| c * HEADINGS + k;
        let start = index(gc, gk);
        let goal = index(sc, sk);
        self.reached.clear();
        self.reached.insert(start, (0.0, u32::MAX));
        let mut heap = BinaryHeap::new();
        heap.push(Open(HEURISTIC_WEIGHT * f64::from(hcell[gc]), 0.0, start));
        let mut found = false;
        while let Some(Open(_, gu, u)) = heap.pop() {
            if gu > self.cost(u) + 1e-12 {
                continue;
            }
            if u == goal {
                found = true;
                break;
            }
            let (cell, k) = (u / HEADINGS, u % HEADINGS);
            let (i, j) = ((cell % self.w) as i32, (cell / self.w) as i32);
            let mut next = [(0usize, 0.0f64); 10];
            let mut m = 0;
            for (di, dj) in NEIGHBOURS {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= self.w as i32 || b >= self.h as i32 {
                    continue;
                }
                let v = b as usize * self.w + a as usize;
                let len = if di != 0 && dj != 0 { SQRT_2 } else { 1.0 } * self.res;
                next[m] = (index(v, k), len);
                m += 1;
            }
            for dk in [1, HEADINGS - 1] {
                next[m] = (index(cell, (k + dk) % HEADINGS), TURN_COST);
                m += 1;
            }
            for &(v, step) in &next[..m] {
                let (vc, vk) = (v / HEADINGS, v % HEADINGS);
                let hv = f64::from(hcell[vc]);
                let ng = gu + step;
                if !hv.is_finite() || ng >= self.cost(v) - 1e-12 || !self.free(vc, vk) {
                    continue;
                }
                self.reached.insert(v, (ng, u as u32));
                heap.push(Open(ng + HEURISTIC_WEIGHT * hv, ng, v));
            }
        }
        if !found {
            return None;
        }
        // The states from `from`'s back to `to`'s by the parents, then the waypoints: the legs'
        // ends, the states where the move changes, and the ends.
        let mut states = vec![goal];
        while let Some(&(_, p)) = self.reached.get(states.last().unwrap())
            && p != u32::MAX
        {
            states.push(p as usize);
        }
        // The lattice's length: its moves, turns in place adding none.
        let lattice_len: f64 = states
            .windows(2)
            .map(|w| {
                if w[0] % HEADINGS != w[1] % HEADINGS {
                    0.0
                } else {
                    (self.centre(w[1] / HEADINGS) - self.centre(w[0] / HEADINGS)).norm()
                }
            })
            .sum();
        let pose_of = |s: usize| {
            let c = self.centre(s / HEADINGS);
            BasePose::new(c.x, c.y, self.yaw(s % HEADINGS))
        };
        let mut waypoints = vec![*from];
        let mut length = (Vector2::new(sp.x, sp.y) - Vector2::new(from.x, from.y)).norm();
        if sp != *from {
            waypoints.push(sp);
        }
        let kind = |a: usize, b: usize| {
            if a % HEADINGS != b % HEADINGS {
                // A turn, by its direction.
                let up = (b % HEADINGS + HEADINGS - a % HEADINGS) % HEADINGS == 1;
                (0i32, 0i32, if up { 1 } else { -1 })
            } else {
                let (ca, cb) = ((a / HEADINGS) as i32, (b / HEADINGS) as i32);
                let w = self.w as i32;
                (cb % w - ca % w, cb / w - ca / w, 0)
            }
        };
        for (n, &s) in states.iter().enumerate() {
            let turn_here =
                n == 0 || n + 1 == states.len() || kind(states[n - 1], s) != kind(s, states[n + 1]);
            if turn_here {
                waypoints.push(pose_of(s));
            }
        }
        // From the end state to the goal leg's end and the goal itself.
        length += lattice_len;
        length += (Vector2::new(gp.x, gp.y) - self.centre(gc)).norm();
        length += (Vector2::new(sp.x, sp.y) - self.centre(sc)).norm();
        length += (Vector2::new(to.x, to.y) - Vector2::new(gp.x, gp.y)).norm();
        if gp != *to {
            waypoints.push(gp);
        }
        waypoints.push(*to);
        Some(Route { waypoints, length })
    }
}

/// The shortest 8-connected path (m) from every cell of a `w` × `h` grid of cells `res` wide to
/// cell `goal` over the cells `free` holds, straight steps costing 5 and diagonal ones 7 in units
/// of `res / 5` (a lower bound of the path with steps of `res` and `√2 res`); infinite where no
/// path reaches. Dijkstra with Dial's buckets: the costs are small integers, so a ring of 8
/// buckets replaces the heap.
fn chamfer_distances(free: &[bool], w: usize, h: usize, goal: usize, res: f64) -> Vec<f32> {
    const STRAIGHT: u32 = 5;
    const DIAGONAL: u32 = 7;
    let mut d = vec![u32::MAX; w * h];
    let mut buckets: [Vec<usize>; 8] = Default::default();
    d[goal] = 0;
    buckets[0].push(goal);
    let mut pending = 1usize;
    let mut cur = 0u32;
    while pending > 0 {
        let mut bucket = std::mem::take(&mut buckets[(cur % 8) as usize]);
        pending -= bucket.len();
        for u in bucket.drain(..) {
            if d[u] != cur {
                continue;
            }
            let (i, j) = ((u % w) as i32, (u / w) as i32);
            for (di, dj) in NEIGHBOURS {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= w as i32 || b >= h as i32 {
                    continue;
                }
                let v = b as usize * w + a as usize;
                let nd = cur
                    + if di != 0 && dj != 0 {
                        DIAGONAL
                    } else {
                        STRAIGHT
                    };
                if free[v] && nd < d[v] {
                    d[v] = nd;
                    buckets[(nd % 8) as usize].push(v);
                    pending += 1;
                }
            }
        }
        // Keep the bucket's allocation.
        buckets[(cur % 8) as usize] = bucket;
        cur += 1;
    }
    let unit = res / f64::from(STRAIGHT);
    d.iter()
        .map(|&k| {
            if k == u32::MAX {
                f32::INFINITY
            } else {
                let x = f64::from(k) * unit;
                // Stored as f32, rounded down: the heuristic stays a lower bound.
                next_down(x as f32, x)
            }
        })
        .collect()
}

/// The hash of a lattice state's index: Fibonacci hashing, one multiplication (the indices are
/// the search's own, not an adversary's).
#[derive(Default)]
struct StateHash(u64);

impl std::hash::Hasher for StateHash {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_usize(&mut self, i: usize) {
        self.0 = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

/// The largest `f32` at most `x` (`x ≥ 0`): `r` rounded to nearest may be above it.
fn next_down(r: f32, x: f64) -> f32 {
    if f64::from(r) <= x {
        r
    } else {
        f32::from_bits(r.to_bits() - 1)
    }
}

/// The radius (m) of the largest disc about the origin inside the convex `footprint`: its least
/// distance to an edge's line; `None` when the origin is not inside.
fn inscribed_radius(footprint: &[Vector2<f64>]) -> Option<f64> {
    if !crate::geometry::polygon_contains(footprint, Vector2::zeros()) {
        return None;
    }
    let n = footprint.len();
    Some(
        (0..n)
            .map(|k| {
                let (a, b) = (footprint[k], footprint[(k + 1) % n]);
                let e = (b - a).normalize();
                (a.x * e.y - a.y * e.x).abs()
            })
            .fold(f64::INFINITY, f64::min),
    )
}

/// The masks of a footprint, margin and cell size, computed once per process: a planner answers
/// many scenes with one robot on one map.
fn cached_masks(footprint: &[Vector2<f64>], margin: f64, res: f64) -> Arc<Masks> {
    type Key = Vec<u64>;
    static CACHE: Mutex<Vec<(Key, Arc<Masks>)>> = Mutex::new(Vec::new());
    let mut key: Key = vec![margin.to_bits(), res.to_bits()];
    key.extend(
        footprint
            .iter()
            .flat_map(|p| [p.x.to_bits(), p.y.to_bits()]),
    );
    let mut cache = CACHE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some((_, m)) = cache.iter().find(|(k, _)| *k == key) {
        return m.clone();
    }
    let m = Arc::new(masks(footprint, margin, res));
    // A handful of robots and margins at most; the oldest goes beyond 16.
    if cache.len() >= 16 {
        cache.remove(0);
    }
    cache.push((key, m.clone()));
    m
}

/// Per heading, the cells (offsets from the state's cell, in the map frame) met by the
/// footprint grown by `margin` and half a diagonal step, turned over the heading's bin.
fn masks(footprint: &[Vector2<f64>], margin: f64, res: f64) -> Masks {
    let radius = footprint.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let bin = TAU / HEADINGS as f64;
    // Turns every 4° or finer; each turn's polygon grown by the largest chord a vertex skips
    // between two of them.
    let steps = ((bin.to_degrees() / 4.0).ceil() as usize).max(1);
    let dt = bin / steps as f64;
    let chord = 2.0 * radius * (0.5 * dt).sin();
    let grow = margin + 0.5 * SQRT_2 * res + chord;
    let reach = ((radius + grow) / res).ceil() as i32 + 1;
    // Cells wholly within the disc inscribed in the footprint (about the origin, when it is
    // inside) grown by `grow` are in every mask, cells beyond the circumscribed disc grown by it
    // in none; only the ring between needs the distances.
    let outer = radius + grow;
    let inner = inscribed_radius(footprint).map_or(0.0, |r| r + grow);
    (0..HEADINGS)
        .map(|k| {
            let mut cells = Vec::new();
            let polys: Vec<Vec<Vector2<f64>>> = (0..=steps)
                .map(|t| {
                    let a = k as f64 * bin - 0.5 * bin + t as f64 * dt;
                    let (s, c) = a.sin_cos();
                    footprint
                        .iter()
                        .map(|p| Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y))
                        .collect()
                })
                .collect();
            for dj in -reach..=reach {
                for di in -reach..=reach {
                    // The cell's square about the state's cell centre (origin): its nearest and
                    // farthest points from the origin.
                    let (x0, y0) = ((di as f64 - 0.5) * res, (dj as f64 - 0.5) * res);
                    let near = |a: f64| {
                        if a > 0.0 {
                            a
                        } else if a + res < 0.0 {
                            -(a + res)
                        } else {
                            0.0
                        }
                    };
                    let far = |a: f64| a.abs().max((a + res).abs());
                    if near(x0).hypot(near(y0)) > outer {
                        continue;
                    }
                    if far(x0).hypot(far(y0)) < inner {
                        cells.push((di, dj));
                        continue;
                    }
                    let square = cell_square(x0, y0, res);
                    // Within `grow` of a turn of the footprint: its exact offset, corners
                    // rounded (a mitred offset would reach further at the corners).
                    if polys.iter().any(|p| convex_distance(p, &square) <= grow) {
                        cells.push((di, dj));
                    }
                }
            }
            cells
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{Cell, MapInfo, MapMode, UnknownCells};

    /// 6 m × 4 m at 5 cm from (0, 0): a wall at x from 3.0 to 3.1 with a door from y = 1.55 to
    /// 2.45 (0.9 m).
    fn door_map(width: f64) -> OccupancyMap {
        let (w, h) = (120, 80);
        let (lo, hi) = (2.0 - 0.5 * width, 2.0 + 0.5 * width);
        let mut cells = Vec::new();
        for row in 0..h {
            let y = (h - 1 - row) as f64 * 0.05 + 0.025;
            for col in 0..w {
                let x = col as f64 * 0.05 + 0.025;
                let wall = (3.0..3.1).contains(&x) && !(lo..hi).contains(&y);
                cells.push(if wall { Cell::Occupied } else { Cell::Free });
            }
        }
        let info = MapInfo {
            image: "door.pgm".into(),
            resolution: 0.05,
            origin: [0.0, 0.0, 0.0],
            negate: false,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: MapMode::Trinary,
        };
        OccupancyMap::from_cells(&cells, w, info, UnknownCells::Occupied).unwrap()
    }

    fn rectangle(l: f64, w: f64) -> Vec<Vector2<f64>> {
        [(-l, -w), (l, -w), (l, w), (-l, w)]
            .map(|(x, y)| Vector2::new(0.5 * x, 0.5 * y))
            .to_vec()
    }

    #[test]
    fn a_base_passes_a_door_narrower_than_its_disc_facing_it() {
        let map = door_map(0.9);
        let fp = rectangle(0.6, 0.5);
        let ends = [Vector2::new(1.5, 2.0), Vector2::new(4.5, 2.0)];
        let mut lat = Lattice::new(&map, &[], &fp, 0.05, &ends);
        let door = lat.cell_of(Vector2::new(3.05, 2.0)).unwrap();
        // The cells taken as open at every heading are those whose masks meet no blocked cell.
        let opened = (0..lat.w * lat.h).filter(|&c| lat.open[c]).count();
        assert!(3 * opened > lat.w * lat.h, "{opened}");
        for c in (0..lat.w * lat.h).filter(|&c| lat.open[c]) {
            let (i, j) = ((c % lat.w) as i32, (c / lat.w) as i32);
            for mask in lat.masks.iter() {
                assert!(mask.iter().all(|&(di, dj)| {
                    let (a, b) = (i + di, j + dj);
                    a >= 0
                        && b >= 0
                        && (a as usize) < lat.w
                        && (b as usize) < lat.h
                        && !lat.blocked[b as usize * lat.w + a as usize]
                }));
            }
        }
        assert!(!lat.open[door]);
        assert!(lat.free(door, 0), "facing the door");
        assert!(!lat.free(door, HEADINGS / 4), "across the door");
        let clear = |p: &BasePose| {
            let (s, c) = p.yaw.sin_cos();
            let poly: Vec<Vector2<f64>> = fp
                .iter()
                .map(|v| Vector2::new(p.x + c * v.x - s * v.y, p.y + s * v.x + c * v.y))
                .collect();
            map.polygon_clear(&poly)
        };
        let from = BasePose::new(1.5, 2.0, 1.0);
        let to = BasePose::new(4.5, 2.0, -2.0);
        let route = lat.route(&from, &to, clear).expect("through the door");
        assert_eq!(route.waypoints.first(), Some(&from));
        assert_eq!(route.waypoints.last(), Some(&to));
        assert!(
            route.length >= 3.0 - 1e-9 && route.length < 3.3,
            "{}",
            route.length
        );
        // Walled up, no route.
        let closed = door_map(0.0);
        let mut lat = Lattice::new(&closed, &[], &fp, 0.05, &ends);
        assert!(lat.route(&from, &to, |_| true).is_none());
        // A post in the doorway, a scene obstacle the map does not have: no route either, and
        // the cells taken as open about it still have masks clear of it.
        let post = ObstacleShape::Cylinder {
            center: [3.05, 2.0, 0.5],
            radius: 0.15,
            height: 1.0,
        };
        let mut lat = Lattice::new(&map, &[post], &fp, 0.05, &ends);
        assert!(lat.blocked[lat.cell_of(Vector2::new(3.05, 2.0)).unwrap()]);
        for c in (0..lat.w * lat.h).filter(|&c| lat.open[c]) {
            let (i, j) = ((c % lat.w) as i32, (c / lat.w) as i32);
            for mask in lat.masks.iter() {
                assert!(mask.iter().all(|&(di, dj)| {
                    let (a, b) = ((i + di) as usize, (j + dj) as usize);
                    !lat.blocked[b * lat.w + a]
                }));
            }
        }
        assert!(lat.route(&from, &to, |_| true).is_none());
    }

    #[test]
    fn the_heuristic_is_a_close_lower_bound_of_the_grid_path() {
        // Random walls on a 60 × 40 grid: the 5/7 distances against Dijkstra with steps of 1 and
        // √2 cells.
        let (w, h, res) = (60, 40, 0.05);
        let mut state = 11u64;
        let free: Vec<bool> = (0..w * h)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                !(state >> 33).is_multiple_of(7)
            })
            .collect();
        let goal = 20 * w + 30;
        let fast = chamfer_distances(&free, w, h, goal, res);
        let mut exact = vec![f64::INFINITY; w * h];
        let mut heap = BinaryHeap::new();
        exact[goal] = 0.0;
        heap.push(crate::path::Entry(0.0, goal));
        while let Some(crate::path::Entry(du, u)) = heap.pop() {
            if du > exact[u] {
                continue;
            }
            let (i, j) = ((u % w) as i32, (u / w) as i32);
            for (di, dj) in NEIGHBOURS {
                let (a, b) = (i + di, j + dj);
                if a < 0
                    || b < 0
                    || a >= w as i32
                    || b >= h as i32
                    || !free[b as usize * w + a as usize]
                {
                    continue;
                }
                let v = b as usize * w + a as usize;
                let nd = du + if di != 0 && dj != 0 { SQRT_2 } else { 1.0 } * res;
                if nd < exact[v] {
                    exact[v] = nd;
                    heap.push(crate::path::Entry(nd, v));
                }
            }
        }
        let mut reached = 0;
        for k in 0..w * h {
            assert_eq!(fast[k].is_finite(), exact[k].is_finite(), "cell {k}");
            if exact[k].is_finite() {
                reached += 1;
                let f = f64::from(fast[k]);
                assert!(
                    f <= exact[k] && f >= 0.98 * exact[k] - 1e-9,
                    "cell {k}: {f} vs {}",
                    exact[k]
                );
            }
        }
        assert!(reached > w * h / 2, "{reached}");
    }
}
