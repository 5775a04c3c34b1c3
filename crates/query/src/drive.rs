//! The drive check of a query: whether, and how far, the base can drive from the start to a
//! candidate (and from a pick pose to a place pose), on the occupancy grid of
//! [`DriveGrid`](crate::path::DriveGrid).
//!
//! The grid covers the start, the object's poses padded by the reach, and the obstacles; it is
//! built on first use and its cells are classified as paths touch them, so [`Drive`] owns it for
//! the length of one query, with where each pose asked about joins it. [`Drive::length`] is the
//! one drive length of the crate: the search, the whole-body refinement and
//! [`Planner::drive_length`](crate::Planner::drive_length) all measure with it.

use std::collections::HashMap;

use nalgebra::Vector2;

use crate::context::Context;
use crate::geometry::BasePose;
use crate::lattice::{Lattice, Route};
use crate::path::DriveGrid;
use crate::task::Task;

/// Where a pose joins the grid: the free cell, the length (m) of the straight drive to it, and
/// the pose's position (m, world x-y).
pub(crate) type Joined = (usize, f64, Vector2<f64>);

/// The drive stage of one query: the grid, built on first use, and where each pose asked about
/// joins it; on a scene with a map, the lattice of base poses at their headings instead
/// ([`Lattice`]), with the routes found.
#[derive(Debug, Default)]
pub(crate) struct Drive {
    grid: Option<DriveGrid>,
    /// Where each pose joins the grid, by the bits of its (x, y, yaw): the start is asked once
    /// per candidate, a pick pose once per place pose paired with it.
    joined: HashMap<[u64; 3], Option<Joined>>,
    lattice: Option<Lattice>,
    /// The routes found on the lattice, by the bits of their ends.
    routes: HashMap<[u64; 6], Option<Route>>,
}

fn bits(p: &BasePose) -> [u64; 3] {
    [p.x.to_bits(), p.y.to_bits(), p.yaw.to_bits()]
}

impl Drive {
    fn grid(&mut self, cx: &Context<'_>, task: &Task<'_>) -> &mut DriveGrid {
        self.grid.get_or_insert_with(|| build_grid(cx, task))
    }

    /// Where `pose` joins the grid (a free cell), driving straight to it with the footprint
    /// clear (the object at the pick is not an obstacle of the drive).
    fn join(&mut self, cx: &Context<'_>, task: &Task<'_>, pose: &BasePose) -> Option<Joined> {
        let key = [pose.x.to_bits(), pose.y.to_bits(), pose.yaw.to_bits()];
        if let Some(&j) = self.joined.get(&key) {
            return j;
        }
        let margin = task.safety.footprint;
        let j = self
            .grid(cx, task)
            .connect(pose, 2.0, |p| task.footprint_clear(cx, p, margin, false))
            .map(|(cell, len)| (cell, len, Vector2::new(pose.x, pose.y)));
        self.joined.insert(key, j);
        j
    }

    /// On a scene with a map, the drive from `from` to `to` on the lattice (its waypoints and
    /// length), if there is one; `None` without a map.
    pub fn route(
        &mut self,
        cx: &Context<'_>,
        task: &Task<'_>,
        from: &BasePose,
        to: &BasePose,
    ) -> Option<Route> {
        let map = task.scene.map.as_ref()?;
        let key = {
            let (a, b) = (bits(from), bits(to));
            [a[0], a[1], a[2], b[0], b[1], b[2]]
        };
        if let Some(r) = self.routes.get(&key) {
            return r.clone();
        }
        let margin = task.safety.footprint;
        let lattice = self.lattice.get_or_insert_with(|| {
            let scene = task.scene;
            let mut ends = vec![Vector2::new(scene.start.x, scene.start.y)];
            ends.extend(
                std::iter::once(scene.object.pick)
                    .chain(scene.object.place)
                    .map(|p| p.translation.vector.xy()),
            );
            Lattice::new(
                map,
                &task.base_obstacles,
                &cx.robot.footprint,
                margin,
                &ends,
            )
        });
        let r = lattice.route(from, to, |p| task.footprint_clear(cx, p, margin, false));
        self.routes.insert(key, r.clone());
        r
    }

    /// Drive length (m) from `from` to `to`: the straight drives to and from the grid and the
    /// shortest path on it; infinite when either pose cannot join the grid or no path joins
    /// them. The path on the grid runs between cell centres, which can make it up to a cell
    /// shorter than the straight line between the poses; no drive is, so the straight line bounds
    /// it below. On a scene with a map, the length of the lattice's route ([`Drive::route`]).
    pub fn length(
        &mut self,
        cx: &Context<'_>,
        task: &Task<'_>,
        from: &BasePose,
        to: &BasePose,
    ) -> f64 {
        if task.scene.map.is_some() {
            let straight = (Vector2::new(to.x, to.y) - Vector2::new(from.x, from.y)).norm();
            return self
                .route(cx, task, from, to)
                .map_or(f64::INFINITY, |r| r.length.max(straight));
        }
        let (Some((a, len0, pa)), Some((b, len1, pb))) =
            (self.join(cx, task, from), self.join(cx, task, to))
        else {
            return f64::INFINITY;
        };
        let on_grid = len0 + self.grid(cx, task).path_length(a, b) + len1;
        on_grid.max((pb - pa).norm())
    }

    /// Drive length (m) from the scene's start to `base`; infinite when not drivable.
    pub fn length_from_start(&mut self, cx: &Context<'_>, task: &Task<'_>, base: &BasePose) -> f64 {
        self.length(cx, task, &task.scene.start, base)
    }
}

/// The grid over the start, the object's poses (padded by the largest ring radius, the
/// footprint's circumscribed radius, the mount offset and 0.5 m) and the obstacles, with cells
/// grown until it holds at most 250,000; a cell is blocked within the circumscribed radius plus
/// the margin of an obstacle in the base's height band.
fn build_grid(cx: &Context<'_>, task: &Task<'_>) -> DriveGrid {
    let scene = task.scene;
    let robot = cx.robot;
    let reach = cx.index.rings().iter().map(|r| r.rho).fold(0.0, f64::max);
    let pad =
        reach + robot.circumscribed_radius() + robot.mount.translation.vector.xy().norm() + 0.5;
    let mut lo = Vector2::new(scene.start.x, scene.start.y);
    let mut hi = lo;
    let mut grow = |p: Vector2<f64>, r: f64| {
        lo = lo.inf(&(p - Vector2::repeat(r)));
        hi = hi.sup(&(p + Vector2::repeat(r)));
    };
    grow(Vector2::new(scene.start.x, scene.start.y), pad);
    for pose in std::iter::once(scene.object.pick).chain(scene.object.place) {
        grow(pose.translation.vector.xy(), pad);
    }
    for o in &scene.obstacles {
        let b = o.shape.bounding_box();
        let r = b.half.xy().norm();
        grow(b.centre.xy(), r);
    }
    let mut res = cx.opts.grid_resolution;
    while ((hi.x - lo.x) / res) * ((hi.y - lo.y) / res) > 250_000.0 {
        res *= 1.5;
    }
    let inflate = robot.circumscribed_radius() + task.safety.footprint;
    DriveGrid::new(lo, hi, res, inflate, task.base_obstacles.clone())
}

#[cfg(all(test, feature = "kinematics"))]
mod unit {
    use super::*;
    use crate::QueryOptions;
    use crate::scene::Scene;
    use crate::testing::{BLOCK_ON_TABLE, fixture};

    #[test]
    fn the_drive_to_a_free_pose_is_at_least_the_straight_line_and_into_the_table_is_blocked() {
        let f = fixture();
        let planner = f.planner(QueryOptions::default());
        let cx = planner.context();
        let scene = Scene::from_toml_str(BLOCK_ON_TABLE).unwrap();
        let task = Task::new(&cx, &scene);
        let mut drive = Drive::default();
        assert_eq!(drive.length_from_start(&cx, &task, &scene.start), 0.0);
        // Behind the table (centred at (1.5, 0), 0.8 m square): the drive goes round it.
        let behind = BasePose::new(2.6, 0.0, 0.0);
        let d = drive.length_from_start(&cx, &task, &behind);
        assert!(d.is_finite() && d > 2.6 + 0.1, "{d}");
        // On the table's centre: no cell to join.
        assert!(
            drive
                .length_from_start(&cx, &task, &BasePose::new(1.5, 0.0, 0.0))
                .is_infinite()
        );
    }
}
