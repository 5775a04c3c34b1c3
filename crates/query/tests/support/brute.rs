//! A brute-force base-pose planner on a 1 cm grid, to measure the query's optimality gap with a
//! distance-only ranking (`w_β = 0`).
//!
//! It shares nothing with the search but the public checks of [`Planner`] (the footprint with
//! its margin, the drive on the occupancy grid) and the kinematics crate. Arm base positions `A`
//! are laid on a 1 cm grid in the floor plane around the hand, taken in order of a lower bound of
//! their base's distance from the start (`|A − start| − |mount offset|`) until that bound exceeds
//! the best found. At each `A` the arm base faces the hand and Levenberg–Marquardt from twelve
//! spread seeds looks for a configuration reaching every hand pose held, within the joint limits,
//! with manipulability at or above the solver's singular threshold, clear of the floor, itself and
//! the obstacles (the same boxes the query checks the arm against). With the arm's first joint
//! turning about the vertical over a full turn, the arm's pose in the world does not depend on
//! the base's yaw for a given `A`, so the base yaw is then searched every degree for a footprint
//! clear of the obstacles; the nearest such base that the start can drive to wins.
//!
//! Assumptions, which the scenes it is used on meet: the grasps are top-down with a free vertical
//! axis and the arm's last joint turns fully, so every turn of the grasp is reachable where one is
//! (the brute force holds grasp 0); the object at the pick does not reach into the base's height
//! band.

use graspmap_kinematics::{
    BoxObstacle, Contact, LmOptions, Model, Pose, RmrcOptions, Stop, check_collisions,
    check_obstacles, forward_kinematics, levenberg_marquardt, manipulability,
};
use graspmap_query::{BasePose, MobileRobot, Planner, Scene};

/// The query's options whose answers the brute force measures: distance-only ranking (the
/// optimality gap's definition) and the brute force's own checks, so no arm or gripper margin and
/// no base tolerance.
pub fn brute_force_options() -> graspmap_query::QueryOptions {
    graspmap_query::QueryOptions {
        weights: graspmap_query::Weights {
            distance: 1.0,
            beta: 0.0,
        },
        arm_margin: 0.0,
        gripper_margin: 0.0,
        base_tolerance: graspmap_query::BaseTolerance::NONE,
        ..graspmap_query::QueryOptions::default()
    }
}
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};

/// The best base pose found and its distance from the start (m).
pub struct BruteForce {
    pub base: BasePose,
    pub distance: f64,
    /// Arm base positions tried.
    pub positions: usize,
}

fn seeds() -> Vec<[f64; 6]> {
    use std::f64::consts::FRAC_PI_2;
    let mut out = Vec::new();
    for q2 in [-0.6, -1.5, -2.4] {
        for q3 in [1.4, -1.4] {
            for q5 in [-FRAC_PI_2, FRAC_PI_2] {
                out.push([0.0, q2, q3, -FRAC_PI_2, q5, 0.0]);
            }
        }
    }
    out
}

fn arm_config(
    model: &Model,
    hands_in_arm: &[Isometry3<f64>],
    obstacles: &[BoxObstacle],
    seeds: &[[f64; 6]],
) -> bool {
    let mut data = model.new_data();
    let singular = RmrcOptions::default().singular_threshold;
    hands_in_arm.iter().all(|hand| {
        let target = Pose::from_isometry(hand);
        seeds.iter().any(|seed| {
            let out = levenberg_marquardt(model, &mut data, seed, &target, &LmOptions::default());
            if out.stop != Stop::Reached {
                return false;
            }
            let q = out.q.to_vec();
            if !model.within_limits(&q, 0.0) || manipulability(model, &mut data, &q) < singular {
                return false;
            }
            forward_kinematics(model, &mut data, &q);
            matches!(check_collisions(model, &data), Contact::Free)
                && check_obstacles(model, &data, obstacles, 0.0).is_none()
        })
    })
}

/// The nearest base pose to the start from which the arm holds every hand of `hands` (world),
/// searching arm base positions within `radius` (m) of every hand, every centimetre, the base
/// yaw every degree.
pub fn nearest_base(
    planner: &Planner<'_>,
    robot: &MobileRobot,
    scene: &Scene,
    hands: &[Isometry3<f64>],
    radius: f64,
) -> Option<BruteForce> {
    nearest_base_every(planner, robot, scene, hands, radius, 0.01, 1.0)
}

/// [`nearest_base`] with arm base positions every `step` (m) and the base yaw every `yaw_deg`
/// degrees: each base pose of that grid is an arm base position and a yaw about it.
pub fn nearest_base_every(
    planner: &Planner<'_>,
    robot: &MobileRobot,
    scene: &Scene,
    hands: &[Isometry3<f64>],
    radius: f64,
    step: f64,
    yaw_deg: f64,
) -> Option<BruteForce> {
    let model = &robot.kinematics().arm;
    let mount = robot.mount;
    let mount_xy = mount.translation.vector.xy();
    let h = hands[0].translation.vector.xy();
    let start = Vector2::new(scene.start.x, scene.start.y);
    let n = (radius / step).ceil() as i64;
    let mut grid: Vec<(f64, Vector2<f64>)> = Vec::new();
    for i in -n..=n {
        for j in -n..=n {
            let a = h + Vector2::new(i as f64 * step, j as f64 * step);
            if hands
                .iter()
                .all(|w| (a - w.translation.vector.xy()).norm() <= radius)
            {
                grid.push(((a - start).norm() - mount_xy.norm(), a));
            }
        }
    }
    grid.sort_by(|x, y| x.0.total_cmp(&y.0));
    let seeds = seeds();
    let mut best: Option<BruteForce> = None;
    let mut positions = 0;
    for (bound, a) in grid {
        if best.as_ref().is_some_and(|b| bound >= b.distance) {
            break;
        }
        positions += 1;
        // The arm base at `a`, facing the hand.
        let facing = (h - a).y.atan2((h - a).x);
        let arm_base = Isometry3::from_parts(
            Translation3::new(a.x, a.y, mount.translation.z),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), facing),
        );
        let to_arm = arm_base.inverse();
        let hands_in_arm: Vec<Isometry3<f64>> = hands.iter().map(|w| to_arm * w).collect();
        let obstacles: Vec<BoxObstacle> = scene
            .obstacles
            .iter()
            .map(|o| {
                let b = o.shape.bounding_box();
                let pose = to_arm
                    * Isometry3::from_parts(b.centre.into(), UnitQuaternion::from_matrix(&b.rot));
                BoxObstacle {
                    pose: Pose::from_isometry(&pose),
                    half: b.half,
                    min_body: 1,
                }
            })
            .collect();
        if !arm_config(model, &hands_in_arm, &obstacles, &seeds) {
            continue;
        }
        // The base yaw every degree: the base centre turns about `a` by the mount offset.
        let mut here: Option<(f64, BasePose)> = None;
        let yaws = (360.0 / yaw_deg).round() as u32;
        for k in 0..yaws {
            let yaw = (f64::from(k) * yaw_deg).to_radians();
            let (s, c) = yaw.sin_cos();
            let centre = a - Vector2::new(
                c * mount_xy.x - s * mount_xy.y,
                s * mount_xy.x + c * mount_xy.y,
            );
            let base = BasePose::new(centre.x, centre.y, yaw);
            let d = (centre - start).norm();
            if here.is_some_and(|(b, _)| d >= b) || !planner.footprint_free(scene, &base) {
                continue;
            }
            here = Some((d, base));
        }
        let Some((d, base)) = here else { continue };
        if best.as_ref().is_some_and(|b| d >= b.distance) {
            continue;
        }
        if planner.drive_length(scene, &scene.start, &base).is_none() {
            continue;
        }
        best = Some(BruteForce {
            base,
            distance: d,
            positions,
        });
    }
    best.map(|b| BruteForce { positions, ..b })
}
