//! Stage 1 of a query: what the scene asks, before any base pose is considered.
//!
//! The concrete grasps, for each phase (pick, place) the hand pose in the world of every grasp
//! and whether the gripper is free there (its pose does not depend on the base), the obstacles
//! that reach into the base's height band, and the object at the pick as an obstacle of the
//! footprint.

use graspmap_geometry::{Collider, Geometry, Pose, shapes_within};
use nalgebra::{Isometry3, Vector2};

use crate::BaseTolerance;
use crate::context::Context;
use crate::geometry::{BasePose, Obb};
use crate::options::QueryOptions;
use crate::plan::{Clearance, Phase};
use crate::scene::{GraspInstance, ObstacleShape, Part, Scene};

/// How far (m) the footprint's clearance report looks for the map's nearest blocked cell.
const MAP_CLEARANCE_REACH: f64 = 2.0;

/// The margins (m) and the base tolerance in force for one query: the scene's where it gives
/// them, the cx's options otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(not(feature = "kinematics"), allow(dead_code))]
pub(crate) struct Safety {
    pub footprint: f64,
    pub arm: f64,
    pub gripper: f64,
    pub tolerance: BaseTolerance,
}

impl Safety {
    /// The scene's margins over the options'.
    pub fn of(opts: &QueryOptions, scene: &Scene) -> Safety {
        let s = &scene.safety;
        Safety {
            footprint: s.footprint_margin.unwrap_or(opts.footprint_margin),
            arm: s.arm_margin.unwrap_or(opts.arm_margin),
            gripper: s.gripper_margin.unwrap_or(opts.gripper_margin),
            tolerance: s.base_tolerance.unwrap_or(opts.base_tolerance),
        }
    }
}

/// The hand poses of one phase and the gripper check at each.
#[derive(Clone, Debug, Default)]
pub(crate) struct PhaseTask {
    /// The hand (TCP) pose in the world per grasp; empty for the place of a pick-only scene.
    pub hands: Vec<Isometry3<f64>>,
    /// Per grasp: the gripper keeps clear of the obstacles at that hand pose.
    pub gripper_free: Vec<bool>,
    /// Grasps whose gripper is free.
    pub gripper_free_count: usize,
    /// The obstacle (or `"floor"`) the gripper hits at the first grasp that hits one.
    pub first_gripper_hit: Option<String>,
}

impl PhaseTask {
    /// The hand height (m) of the first grasp in the arm base frame; NaN without grasps.
    pub fn first_hand_height(&self, cx: &Context<'_>) -> f64 {
        self.hands.first().map_or(f64::NAN, |h| cx.hand_height(h))
    }
}

/// Everything of one query that does not depend on the candidate.
pub(crate) struct Task<'s> {
    pub scene: &'s Scene,
    /// The margins and base tolerance in force.
    pub safety: Safety,
    /// Per phase, the obstacle the object rests on (`None`: the floor, or no such phase).
    pub supports: [Option<usize>; 2],
    pub grasps: Vec<GraspInstance>,
    phases: [PhaseTask; 2],
    /// Obstacles that reach into the base's height band (below the mount height).
    pub base_obstacles: Vec<ObstacleShape>,
    /// The names of `base_obstacles`, in their order.
    base_obstacle_names: Vec<&'s str>,
    /// Per base obstacle, a disc around its floor outline (world x-y centre, radius in m): what
    /// a footprint check skips the exact distance by.
    base_discs: Vec<(Vector2<f64>, f64)>,
    /// The object at the pick as a cylinder, when it reaches into the base's height band.
    pub object_at_pick: Option<ObstacleShape>,
}

impl<'s> Task<'s> {
    /// The task of `scene` for `cx`'s robot and options.
    pub fn new(cx: &Context<'_>, scene: &'s Scene) -> Task<'s> {
        let robot = cx.robot;
        let safety = Safety::of(cx.opts, scene);
        let grasps = scene.grasps.instances();
        let mut phases = [PhaseTask::default(), PhaseTask::default()];
        let mut supports = [None, None];
        for (phase, object_pose) in [
            (Phase::Pick, Some(scene.object.pick)),
            (Phase::Place, scene.object.place),
        ] {
            let Some(object_pose) = object_pose else {
                continue;
            };
            let out = &mut phases[phase.index()];
            out.hands = grasps.iter().map(|g| object_pose * g.pose).collect();
            let support = scene.support_of(&object_pose, cx.opts.support_tolerance);
            supports[phase.index()] = support;
            for hand in &out.hands {
                let hit = gripper_hit(cx, scene, hand, support, safety.gripper);
                if hit.is_none() {
                    out.gripper_free_count += 1;
                } else if out.first_gripper_hit.is_none() {
                    out.first_gripper_hit = hit.clone();
                }
                out.gripper_free.push(hit.is_none());
            }
        }
        let (base_obstacles, base_obstacle_names): (Vec<ObstacleShape>, Vec<&str>) = scene
            .obstacles
            .iter()
            .filter_map(|o| Some((o.shape.below(robot.base_height)?, o.name.as_str())))
            .unzip();
        let t = scene.object.pick.translation.vector;
        let s = scene.object.size;
        let object_at_pick = (t.z - 0.5 * s[2].max(s[0]).max(s[1]) < robot.base_height).then_some(
            ObstacleShape::Cylinder {
                center: [t.x, t.y, t.z],
                radius: 0.5 * s[0].hypot(s[1]),
                height: s[2],
            },
        );
        let base_discs = base_obstacles
            .iter()
            .map(|o| {
                let b = o.bounding_box();
                // The box's floor outline lies within its half diagonal of the centre, whatever
                // its turn about z (a tilted mesh box: its half extents' full norm).
                let reach = if b.rot[(2, 2)] == 1.0 {
                    b.half.xy().norm()
                } else {
                    b.half.norm()
                };
                (b.centre.xy(), reach)
            })
            .collect();
        Task {
            scene,
            safety,
            supports,
            grasps,
            phases,
            base_obstacles,
            base_obstacle_names,
            base_discs,
            object_at_pick,
        }
    }

    /// Whether the footprint at `base`, grown by `margin` (m), keeps clear of every obstacle in
    /// the base's height band and, with `with_object`, of the object at the pick: the one
    /// footprint rule of a query (the checks, the base tolerance, the whole-body refinement and
    /// the drive all apply it). Touching counts as a hit.
    pub fn footprint_clear(
        &self,
        cx: &Context<'_>,
        base: &BasePose,
        margin: f64,
        with_object: bool,
    ) -> bool {
        let poly = cx.robot.footprint_at(base, margin);
        // A disc around the grown footprint: an obstacle whose disc it does not meet is clear.
        let centre = Vector2::new(base.x, base.y);
        let reach = poly.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max);
        self.base_obstacles
            .iter()
            .zip(&self.base_discs)
            .all(|(s, (c, r))| (c - centre).norm() > r + reach || s.plan_distance(&poly) > 0.0)
            && self
                .object_at_pick
                .iter()
                .filter(|_| with_object)
                .all(|s| s.plan_distance(&poly) > 0.0)
            && self
                .scene
                .map
                .as_ref()
                .is_none_or(|m| m.polygon_clear(&poly))
    }

    /// The footprint's smallest clearance at `base` (without its margin) to what
    /// [`Task::footprint_clear`] checks it against; `None` when there is nothing.
    pub fn footprint_clearance(
        &self,
        cx: &Context<'_>,
        base: &BasePose,
        with_object: bool,
    ) -> Option<Clearance> {
        let poly = cx.robot.footprint_at(base, 0.0);
        let object = self.object_at_pick.iter().filter(|_| with_object);
        // The map's nearest blocked cell within a reach the report cares for.
        let map = self
            .scene
            .map
            .as_ref()
            .and_then(|m| m.polygon_distance(&poly, MAP_CLEARANCE_REACH))
            .map(|d| (d, "map"));
        self.base_obstacles
            .iter()
            .zip(self.base_obstacle_names.iter().copied())
            .chain(object.map(|s| (s, "object")))
            .map(|(s, to)| (s.plan_distance(&poly), to))
            .chain(map)
            .fold(None, |best: Option<Clearance>, (distance, to)| {
                if best.as_ref().is_none_or(|b| distance < b.distance) {
                    Some(Clearance {
                        distance,
                        to: to.to_string(),
                    })
                } else {
                    best
                }
            })
    }

    /// The hand poses and gripper checks of `phase`.
    pub fn phase(&self, phase: Phase) -> &PhaseTask {
        &self.phases[phase.index()]
    }

    /// The hand pose in the world of grasp `grasp` at `phase`.
    pub fn hand(&self, phase: Phase, grasp: usize) -> &Isometry3<f64> {
        &self.phases[phase.index()].hands[grasp]
    }

    /// Whether the gripper is free at grasp `grasp` of `phase`.
    pub fn gripper_free(&self, phase: Phase, grasp: usize) -> bool {
        self.phases[phase.index()].gripper_free[grasp]
    }
}

/// The first obstacle the gripper hits at `hand` (world), ignoring the object and letting the
/// gripper touch the support (obstacle index `support`, or the floor without one) by the support
/// tolerance; every other obstacle, and the floor when it is not the support, must keep `margin`
/// (m) away.
fn gripper_hit(
    cx: &Context<'_>,
    scene: &Scene,
    hand: &Isometry3<f64>,
    support: Option<usize>,
    margin: f64,
) -> Option<String> {
    let allow = cx.opts.support_tolerance;
    for b in &cx.robot.gripper {
        let obb = Obb::placed(hand, &b.obb);
        let floor_clear = if support.is_none() { -allow } else { margin };
        if obb.lowest_z() < floor_clear {
            return Some("floor".to_string());
        }
        for (i, o) in scene.obstacles.iter().enumerate() {
            let on_support = Some(i) == support;
            let hit = o.shape.parts().any(|part| match part {
                Part::Box(other) if on_support => {
                    obb.penetration(&other).is_some_and(|depth| depth > allow)
                }
                Part::Box(other) => obb.within(&other, margin),
                // A mesh support lets the box sink by the tolerance: the box shrunk by it on
                // every side must stay clear of every piece.
                Part::Hull(piece) if on_support => obb_within_hull(&obb.shrunk(allow), piece, 0.0),
                Part::Hull(piece) => obb_within_hull(&obb, piece, margin),
            });
            if hit {
                return Some(o.name.clone());
            }
        }
    }
    None
}

/// The gripper's smallest clearance at `hand` (world) to the obstacles but the support, and to
/// the floor unless it is the support; `None` without gripper boxes or anything to measure.
pub(crate) fn gripper_clearance(
    cx: &Context<'_>,
    scene: &Scene,
    hand: &Isometry3<f64>,
    support: Option<usize>,
) -> Option<Clearance> {
    let mut best: Option<Clearance> = None;
    let mut keep = |distance: f64, to: &str| {
        if best.as_ref().is_none_or(|b| distance < b.distance) {
            best = Some(Clearance {
                distance,
                to: to.to_string(),
            });
        }
    };
    for b in &cx.robot.gripper {
        let obb = Obb::placed(hand, &b.obb);
        if support.is_some() {
            keep(obb.lowest_z().max(0.0), "floor");
        }
        for (i, o) in scene.obstacles.iter().enumerate() {
            if Some(i) == support {
                continue;
            }
            for part in o.shape.parts() {
                let d = match part {
                    Part::Box(other) => obb.distance(&other),
                    Part::Hull(piece) => {
                        let (shape, pose) = obb_collider(&obb);
                        graspmap_geometry::shape_distance(&shape, &pose, piece, &Pose::IDENTITY)
                    }
                };
                keep(d, &o.name);
            }
        }
    }
    best
}

/// A box as a collider and its pose (world), for the pair tests against a mesh's pieces.
fn obb_collider(obb: &Obb) -> (Collider, Pose) {
    (
        Collider::new(Geometry::Box { half: obb.half }, Pose::IDENTITY),
        Pose::new(obb.rot, obb.centre),
    )
}

/// Whether box `obb` (world) comes within `margin` (m) of a mesh piece (world).
fn obb_within_hull(obb: &Obb, piece: &Collider, margin: f64) -> bool {
    let (shape, pose) = obb_collider(obb);
    shapes_within(&shape, &pose, piece, &Pose::IDENTITY, margin)
}

#[cfg(all(test, feature = "kinematics"))]
mod unit {
    use super::*;
    use crate::QueryOptions;
    use crate::testing::{BLOCK_ON_TABLE, fixture};

    #[test]
    fn hand_poses_compose_the_object_pose_and_the_grasp() {
        let f = fixture();
        let planner = f.planner(QueryOptions::default());
        let cx = planner.context();
        let scene = Scene::from_toml_str(BLOCK_ON_TABLE).unwrap();
        let task = Task::new(&cx, &scene);
        assert_eq!(task.grasps.len(), 36);
        assert!(task.phase(Phase::Place).hands.is_empty());
        for (g, hand) in task.grasps.iter().zip(&task.phase(Phase::Pick).hands) {
            // The grasp turns about the object's z axis through its centre: the TCP sits at the
            // block's centre, pointing down, whatever the turn.
            assert!(
                (hand.translation.vector - scene.object.pick.translation.vector).norm() < 1e-12
            );
            let z = hand.rotation * nalgebra::Vector3::z();
            assert!(
                (z.z + 1.0).abs() < 1e-6,
                "grasp {} turn {}: {z:?}",
                g.source,
                g.turn
            );
        }
        // The block rests on the table, which the gripper may touch by the support tolerance.
        assert_eq!(task.phase(Phase::Pick).gripper_free_count, 36);
        // The table reaches into the base's band; the block on it does not.
        assert_eq!(task.base_obstacles.len(), 1);
        assert!(task.object_at_pick.is_none());
    }

    #[test]
    fn a_lid_over_the_object_is_the_first_gripper_hit() {
        let f = fixture();
        let planner = f.planner(QueryOptions::default());
        let cx = planner.context();
        let text = BLOCK_ON_TABLE.replace(
            "[object]",
            "[[obstacles]]\nname = \"lid\"\ncenter = [1.2, 0.0, 0.9]\nsize = [0.4, 0.4, 0.05]\n[object]",
        );
        let scene = Scene::from_toml_str(&text).unwrap();
        let task = Task::new(&cx, &scene);
        let pick = task.phase(Phase::Pick);
        assert_eq!(pick.gripper_free_count, 0);
        assert!(pick.gripper_free.iter().all(|free| !free));
        assert_eq!(pick.first_gripper_hit.as_deref(), Some("lid"));
    }
}
