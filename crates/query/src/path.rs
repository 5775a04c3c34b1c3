//! Drivability of the base: a 2-D occupancy grid of the obstacles inflated by the footprint, and
//! shortest 8-connected paths on it.
//!
//! A cell is free when a disc of the footprint's circumscribed radius (plus the safety margin)
//! about its centre touches no obstacle: on a free cell the base may face any way, so it can turn
//! in place. Base poses next to a table are often closer than that radius to it; such a pose is
//! joined to the grid by driving straight, heading fixed, until the base reaches a free cell (its
//! real footprint checked every half cell on the way). The path length is the sum of those
//! straight legs and the grid path (m). Grid paths are found by A* with the octile distance as
//! heuristic (admissible and consistent on an 8-connected grid), and a cell's occupancy is
//! computed the first time a search touches it, so a query pays for the cells near its paths
//! only.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::Vector2;

use crate::geometry::BasePose;
use crate::scene::ObstacleShape;

const UNKNOWN: u8 = 0;
const FREE: u8 = 1;
const BLOCKED: u8 = 2;

/// The occupancy grid.
#[derive(Debug)]
pub struct DriveGrid {
    origin: Vector2<f64>,
    resolution: f64,
    nx: usize,
    ny: usize,
    inflate: f64,
    obstacles: Vec<ObstacleShape>,
    /// Per cell: not yet classified, free or blocked (classified on first use).
    state: Vec<u8>,
}

/// The 8 neighbours of a grid cell, as (column, row) steps: the sides first, then the corners.
pub(crate) const NEIGHBOURS: [(i32, i32); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// A search entry: the priority (m; the least first) and the cell or state.
#[derive(Copy, Clone, PartialEq)]
pub(crate) struct Entry(pub f64, pub usize);

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl DriveGrid {
    /// A grid over `[min, max]` (m, world x-y) with square cells of `resolution` (m); a cell is
    /// blocked when its centre is closer than `inflate` (m) to an obstacle's outline.
    pub fn new(
        min: Vector2<f64>,
        max: Vector2<f64>,
        resolution: f64,
        inflate: f64,
        obstacles: Vec<ObstacleShape>,
    ) -> DriveGrid {
        let nx = (((max.x - min.x) / resolution).ceil() as usize).max(1);
        let ny = (((max.y - min.y) / resolution).ceil() as usize).max(1);
        DriveGrid {
            origin: min,
            resolution,
            nx,
            ny,
            inflate,
            obstacles,
            state: vec![UNKNOWN; nx * ny],
        }
    }

    /// The cell holding world point `p`, if inside the grid.
    pub fn cell(&self, p: Vector2<f64>) -> Option<usize> {
        let d = (p - self.origin) / self.resolution;
        if d.x < 0.0 || d.y < 0.0 {
            return None;
        }
        let (i, j) = (d.x as usize, d.y as usize);
        (i < self.nx && j < self.ny).then_some(j * self.nx + i)
    }

    /// Whether cell `c` is free (computed on first use, then kept).
    pub fn is_free(&mut self, c: usize) -> bool {
        let state = &mut self.state;
        if state[c] == UNKNOWN {
            let (i, j) = (c % self.nx, c / self.nx);
            let centre = self.origin
                + Vector2::new(
                    (i as f64 + 0.5) * self.resolution,
                    (j as f64 + 0.5) * self.resolution,
                );
            let blocked = self
                .obstacles
                .iter()
                .any(|o| o.plan_point_distance(centre) < self.inflate);
            state[c] = if blocked { BLOCKED } else { FREE };
        }
        state[c] == FREE
    }

    /// Length (m) of the shortest 8-connected path over free cells from cell `from` to cell `to`
    /// (diagonal steps `√2 · resolution`, and only when both side cells are free, so paths do not
    /// cut corners); infinite when there is none.
    pub fn path_length(&mut self, from: usize, to: usize) -> f64 {
        if !self.is_free(from) || !self.is_free(to) {
            return f64::INFINITY;
        }
        let (h, d) = (self.resolution, self.resolution * std::f64::consts::SQRT_2);
        let nx = self.nx;
        let (ti, tj) = ((to % nx) as f64, (to / nx) as f64);
        let heuristic = |c: usize| {
            let dx = ((c % nx) as f64 - ti).abs();
            let dy = ((c / nx) as f64 - tj).abs();
            h * dx.max(dy) + (d - h) * dx.min(dy)
        };
        let mut g = vec![f64::INFINITY; self.nx * self.ny];
        let mut heap = BinaryHeap::new();
        g[from] = 0.0;
        heap.push(Entry(heuristic(from), from));
        while let Some(Entry(f, u)) = heap.pop() {
            if u == to {
                return g[u];
            }
            if f > g[u] + heuristic(u) + 1e-12 {
                continue;
            }
            let (i, j) = ((u % self.nx) as isize, (u / self.nx) as isize);
            for (di, dj) in NEIGHBOURS {
                let (di, dj) = (di as isize, dj as isize);
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= self.nx as isize || b >= self.ny as isize {
                    continue;
                }
                let v = b as usize * self.nx + a as usize;
                if !self.is_free(v) {
                    continue;
                }
                let step = if di != 0 && dj != 0 {
                    let side1 = j as usize * self.nx + a as usize;
                    let side2 = b as usize * self.nx + i as usize;
                    if !self.is_free(side1) || !self.is_free(side2) {
                        continue;
                    }
                    d
                } else {
                    h
                };
                let ng = g[u] + step;
                if ng < g[v] {
                    g[v] = ng;
                    heap.push(Entry(ng + heuristic(v), v));
                }
            }
        }
        f64::INFINITY
    }

    /// Joins `pose` to a free cell: the cell itself when free, else the nearest free cell reached
    /// by driving straight in one of 16 directions with the heading fixed, while `footprint_free`
    /// holds every half cell and within `max_length` (m). Returns the cell and the straight length
    /// (m).
    pub fn connect(
        &mut self,
        pose: &BasePose,
        max_length: f64,
        footprint_free: impl Fn(&BasePose) -> bool,
    ) -> Option<(usize, f64)> {
        let here = self.cell(Vector2::new(pose.x, pose.y))?;
        if self.is_free(here) {
            return Some((here, 0.0));
        }
        let step = 0.5 * self.resolution;
        let mut best: Option<(usize, f64)> = None;
        for k in 0..16 {
            let a = f64::from(k) * std::f64::consts::TAU / 16.0;
            let dir = Vector2::new(a.cos(), a.sin());
            let mut t = step;
            while t <= max_length && best.is_none_or(|(_, b)| t < b) {
                let p = BasePose::new(pose.x + t * dir.x, pose.y + t * dir.y, pose.yaw);
                if !footprint_free(&p) {
                    break;
                }
                match self.cell(Vector2::new(p.x, p.y)) {
                    None => break,
                    Some(c) if self.is_free(c) => {
                        best = Some((c, t));
                        break;
                    }
                    Some(_) => {}
                }
                t += step;
            }
        }
        best
    }
}

#[cfg(test)]
mod unit {
    use super::*;

    fn wall(x: f64, y_max: f64) -> ObstacleShape {
        // A wall x in [x − 0.1, x + 0.1], y in [−1, y_max], as a box.
        ObstacleShape::Box {
            center: [x, 0.5 * (y_max - 1.0), 0.5],
            size: [0.2, y_max + 1.0, 1.0],
            yaw: 0.0,
        }
    }

    #[test]
    fn a_star_goes_around_a_wall() {
        // A wall at x in [0.9, 1.1], y < 1.5, in a 3 m x 3 m grid with 0.1 m cells.
        let mut grid = DriveGrid::new(
            Vector2::new(0.0, 0.0),
            Vector2::new(3.0, 3.0),
            0.1,
            1e-9,
            vec![wall(1.0, 1.5)],
        );
        let a = grid.cell(Vector2::new(0.55, 0.55)).unwrap();
        let b = grid.cell(Vector2::new(1.55, 0.55)).unwrap();
        // The shortest way round passes the wall's end at (1.0, 1.5): 2 · |(0.45, 0.95)| = 2.102
        // m; an 8-connected path is at most 8.3% longer than the straight line it follows, plus
        // four cells of slack: the blocked cells are wider than the wall and paths do not cut
        // their corners.
        let around = 2.0 * 0.45f64.hypot(0.95);
        let d = grid.path_length(a, b);
        assert!(d >= around - 1e-9 && d <= around * 1.083 + 0.4, "{d}");
        // Symmetric, and zero to itself.
        assert!((grid.path_length(b, a) - d).abs() < 1e-9);
        assert_eq!(grid.path_length(a, a), 0.0);
        let mut blocked = DriveGrid::new(
            Vector2::new(0.0, 0.0),
            Vector2::new(3.0, 3.0),
            0.1,
            1e-9,
            vec![wall(1.0, 3.5)],
        );
        assert!(blocked.path_length(a, b).is_infinite());
    }
}
