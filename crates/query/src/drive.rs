//! The drive check of a query: whether, and how far, the base can drive from the start to a
//! candidate (and from a pick pose to a place pose), on the occupancy grid of
//! [`DriveGrid`](crate::path::DriveGrid).
//!
//! The grid covers the start, the object's poses padded by the reach, and the obstacles; it is
//! built on first use and its cells are classified as paths touch them, so [`Drive`] owns it for
//! the length of one query, with where the start joins it.

use nalgebra::Vector2;

use crate::geometry::BasePose;
use crate::path::DriveGrid;
use crate::planner::Planner;
use crate::task::Task;

/// Where a pose joins the grid: the free cell, the length (m) of the straight drive to it, and
/// the pose's position (m, world x-y).
pub(crate) type Joined = (usize, f64, Vector2<f64>);

/// The drive stage of one query: the grid, built on first use, and where the start joins it.
#[derive(Debug, Default)]
pub(crate) struct Drive {
    grid: Option<DriveGrid>,
    start: Option<Option<Joined>>,
}

impl Drive {
    fn grid(&mut self, planner: &Planner<'_>, task: &Task<'_>) -> &mut DriveGrid {
        self.grid.get_or_insert_with(|| build_grid(planner, task))
    }

    /// Where `pose` joins the grid (a free cell), driving straight with the footprint checked.
    pub fn connect(
        &mut self,
        planner: &Planner<'_>,
        task: &Task<'_>,
        pose: &BasePose,
    ) -> Option<Joined> {
        let scene = task.scene;
        self.grid(planner, task)
            .connect(pose, 2.0, |p| planner.footprint_free(scene, p))
            .map(|(cell, len)| (cell, len, Vector2::new(pose.x, pose.y)))
    }

    /// Drive length (m) from the start to `base`; infinite when not drivable.
    pub fn length_from_start(
        &mut self,
        planner: &Planner<'_>,
        task: &Task<'_>,
        base: &BasePose,
    ) -> f64 {
        let start = match self.start {
            Some(s) => s,
            None => {
                let s = self.connect(planner, task, &task.scene.start);
                self.start = Some(s);
                s
            }
        };
        match (start, self.connect(planner, task, base)) {
            (Some(from), Some(to)) => self.between(planner, task, from, to),
            _ => f64::INFINITY,
        }
    }

    /// Drive length (m) between two joined poses; infinite when there is no path. The path on
    /// the grid runs between cell centres, which can make it up to a cell shorter than the
    /// straight line between the poses; no drive is, so the straight line bounds it below.
    pub fn between(
        &mut self,
        planner: &Planner<'_>,
        task: &Task<'_>,
        (from, len0, a): Joined,
        (to, len1, b): Joined,
    ) -> f64 {
        let on_grid = len0 + self.grid(planner, task).path_length(from, to) + len1;
        on_grid.max((b - a).norm())
    }
}

/// The grid over the start, the object's poses (padded by the largest ring radius, the
/// footprint's circumscribed radius, the mount offset and 0.5 m) and the obstacles, with cells
/// grown until it holds at most 250,000; a cell is blocked within the circumscribed radius plus
/// the margin of an obstacle in the base's height band.
fn build_grid(planner: &Planner<'_>, task: &Task<'_>) -> DriveGrid {
    let scene = task.scene;
    let robot = planner.robot();
    let reach = planner
        .index
        .rings()
        .iter()
        .map(|r| r.rho)
        .fold(0.0, f64::max);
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
    let mut res = planner.opts.grid_resolution;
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
        let scene = Scene::from_toml_str(BLOCK_ON_TABLE).unwrap();
        let task = Task::new(&planner, &scene);
        let mut drive = Drive::default();
        assert_eq!(drive.length_from_start(&planner, &task, &scene.start), 0.0);
        // Behind the table (centred at (1.5, 0), 0.8 m square): the drive goes round it.
        let behind = BasePose::new(2.6, 0.0, 0.0);
        let d = drive.length_from_start(&planner, &task, &behind);
        assert!(d.is_finite() && d > 2.6 + 0.1, "{d}");
        // On the table's centre: no cell to join.
        assert!(
            drive
                .length_from_start(&planner, &task, &BasePose::new(1.5, 0.0, 0.0))
                .is_infinite()
        );
    }
}
