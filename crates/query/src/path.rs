//! Drivability of the base: a 2-D occupancy grid of the obstacles inflated by the footprint, and
//! shortest 8-connected paths on it.
//!
//! A cell is free when a disc of the footprint's circumscribed radius (plus the safety margin)
//! about its centre touches no obstacle: on a free cell the base may face any way, so it can turn
//! in place. Base poses next to a table are often closer than that radius to it; such a pose is
//! joined to the grid by driving straight, heading fixed, until the base reaches a free cell (its
//! real footprint checked every half cell on the way). The path length is the sum of those
//! straight legs and the grid path (m). A grid path is found by Dijkstra's algorithm over the
//! whole grid from one source (A* with a zero heuristic), so one search answers every goal.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::Vector2;

use crate::geometry::BasePose;

/// The occupancy grid.
#[derive(Clone, Debug)]
pub struct DriveGrid {
    origin: Vector2<f64>,
    resolution: f64,
    nx: usize,
    ny: usize,
    blocked: Vec<bool>,
}

/// Distances (m) from one source cell to every cell; infinite where unreachable.
#[derive(Clone, Debug)]
pub struct DistanceField {
    dist: Vec<f64>,
}

#[derive(Copy, Clone, PartialEq)]
struct Entry(f64, usize);

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(self.1.cmp(&other.1))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl DriveGrid {
    /// A grid over `[min, max]` (m, world x-y) with square cells of `resolution` (m); a cell is
    /// blocked when `clearance(centre) < inflate`.
    pub fn new(
        min: Vector2<f64>,
        max: Vector2<f64>,
        resolution: f64,
        inflate: f64,
        clearance: impl Fn(Vector2<f64>) -> f64,
    ) -> DriveGrid {
        let nx = (((max.x - min.x) / resolution).ceil() as usize).max(1);
        let ny = (((max.y - min.y) / resolution).ceil() as usize).max(1);
        let mut blocked = vec![false; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let c = min
                    + Vector2::new((i as f64 + 0.5) * resolution, (j as f64 + 0.5) * resolution);
                blocked[j * nx + i] = clearance(c) < inflate;
            }
        }
        DriveGrid {
            origin: min,
            resolution,
            nx,
            ny,
            blocked,
        }
    }

    /// Cell size (m).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Cells along x and y.
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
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

    /// Whether cell `c` is free.
    pub fn is_free(&self, c: usize) -> bool {
        !self.blocked[c]
    }

    /// Distances from cell `source` over free cells, 8-connected (diagonal steps `√2 ·
    /// resolution`, and only when both side cells are free, so paths do not cut corners).
    pub fn distances_from(&self, source: usize) -> DistanceField {
        let mut dist = vec![f64::INFINITY; self.nx * self.ny];
        if self.blocked[source] {
            return DistanceField { dist };
        }
        let mut heap = BinaryHeap::new();
        dist[source] = 0.0;
        heap.push(Entry(0.0, source));
        let (h, d) = (self.resolution, self.resolution * std::f64::consts::SQRT_2);
        while let Some(Entry(du, u)) = heap.pop() {
            if du > dist[u] {
                continue;
            }
            let (i, j) = ((u % self.nx) as isize, (u / self.nx) as isize);
            for (di, dj) in [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= self.nx as isize || b >= self.ny as isize {
                    continue;
                }
                let v = b as usize * self.nx + a as usize;
                if self.blocked[v] {
                    continue;
                }
                let step = if di != 0 && dj != 0 {
                    let side1 = j as usize * self.nx + a as usize;
                    let side2 = b as usize * self.nx + i as usize;
                    if self.blocked[side1] || self.blocked[side2] {
                        continue;
                    }
                    d
                } else {
                    h
                };
                let nd = du + step;
                if nd < dist[v] {
                    dist[v] = nd;
                    heap.push(Entry(nd, v));
                }
            }
        }
        DistanceField { dist }
    }

    /// Joins `pose` to a free cell: the cell itself when free, else the nearest free cell reached
    /// by driving straight in one of 16 directions with the heading fixed, while `footprint_free`
    /// holds every half cell and within `max_length` (m). Returns the cell and the straight length
    /// (m).
    pub fn connect(
        &self,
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

impl DistanceField {
    /// Distance (m) to cell `c`; infinite when unreachable.
    pub fn get(&self, c: usize) -> f64 {
        self.dist[c]
    }
}

#[cfg(test)]
mod unit {
    use super::*;

    #[test]
    fn dijkstra_goes_around_a_wall() {
        // A wall at x in [0.9, 1.1], y < 1.5, in a 3 m x 3 m grid with 0.1 m cells.
        let grid = DriveGrid::new(
            Vector2::new(0.0, 0.0),
            Vector2::new(3.0, 3.0),
            0.1,
            0.0,
            |p| {
                if p.x > 0.9 && p.x < 1.1 && p.y < 1.5 {
                    -1.0
                } else {
                    1.0
                }
            },
        );
        let a = grid.cell(Vector2::new(0.55, 0.55)).unwrap();
        let b = grid.cell(Vector2::new(1.55, 0.55)).unwrap();
        let f = grid.distances_from(a);
        // The shortest way round passes the wall's end at (1.0, 1.5): 2 · |(0.45, 0.95)| = 2.102
        // m; an 8-connected path is at most 8.3% longer than the straight line it follows, plus
        // four cells of slack: the blocked cells are wider than the wall and paths do not cut
        // their corners.
        let around = 2.0 * 0.45f64.hypot(0.95);
        let d = f.get(b);
        assert!(d >= around - 1e-9 && d <= around * 1.083 + 0.4, "{d}");
        let blocked = DriveGrid::new(
            Vector2::new(0.0, 0.0),
            Vector2::new(3.0, 3.0),
            0.1,
            0.0,
            |p| if p.x > 0.9 && p.x < 1.1 { -1.0 } else { 1.0 },
        );
        assert!(blocked.distances_from(a).get(b).is_infinite());
    }
}
