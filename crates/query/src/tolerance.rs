//! Margins and the base tolerance (feature `kinematics`): whether a grasp stays feasible when the
//! base stops a little off the pose it was sent to, and the clearances of a returned pose.
//!
//! A real base ends its drive within a few centimetres and degrees of its goal. For a returned
//! base pose, its hand pose in the world and its arm configuration `q`, [`holds`] moves the base
//! to the corners of the tolerance box — a box of ±`xy` along and across the heading and ±`yaw`
//! about the vertical, centred on the pose; its centre is the pose itself, checked already — the
//! ones that put the hand farthest from the arm base first, and at each one
//! solves the arm for the same hand pose in the world by RMRC from `q` without the
//! manipulability recovery (so the solution stays on `q`'s branch: the motion a controller
//! makes from `q` to correct the error), and requires what a returned pose passes: RMRC reaches
//! the hand (within the joint limits, never below the singular threshold on its way, clear of
//! the floor and of itself, and of the robot's body below a held torso lift), the manipulability
//! at the solution is at least the singular threshold, the arm keeps its margin from the
//! obstacles, and the footprint its margin.
//!
//! [`may_hold`] runs the part of these checks that needs no solve — the reach bounds and the
//! footprint at every corner — before a candidate's refinement and at every step of the
//! whole-body descent.

use nalgebra::Isometry3;

use graspmap_kinematics::{
    BoxObstacle, ConvexObstacle, Data, Geometry, Model, Pose, RmrcOptions, Shape, Stop,
    check_convex_obstacles, check_obstacles, forward_kinematics, manipulability, rmrc,
    shape_distance,
};

use crate::BaseTolerance;
use crate::context::Context;
use crate::geometry::{BasePose, Obb};
use crate::plan::Clearance;
use crate::scene::Part;
use crate::task::Task;

/// The points of the tolerance box in units of its half-widths (along the heading, across it,
/// yaw): its 8 corners (its centre is the pose itself).
const BOX_POINTS: [[f64; 3]; 8] = [
    [1.0, 1.0, 1.0],
    [1.0, 1.0, -1.0],
    [1.0, -1.0, 1.0],
    [1.0, -1.0, -1.0],
    [-1.0, 1.0, 1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [-1.0, -1.0, -1.0],
];

/// The iteration budget of a re-solve. The box's points lie a few centimetres and degrees from
/// the solved pose, two or three waypoints of RMRC's; a target just beyond the reach would
/// otherwise take the query's whole budget (120) to be given up.
const RESOLVE_STEPS: u32 = 20;

/// The largest multiple of the box [`max_tolerance`] tries.
const MAX_SCALE: f64 = 4.0;

/// `base` moved by `u` (units of the half-widths of `tol`, along and across its heading, yaw).
pub(crate) fn perturbed(base: &BasePose, u: [f64; 3], tol: &BaseTolerance) -> BasePose {
    let (s, c) = base.yaw.sin_cos();
    let (dx, dy) = (u[0] * tol.xy, u[1] * tol.xy);
    BasePose::new(
        base.x + c * dx - s * dy,
        base.y + s * dx + c * dy,
        base.yaw + u[2] * tol.yaw,
    )
}

/// The RMRC settings of the re-solve: the query's, without the recovery that would jump to
/// another branch.
fn resolve_options() -> RmrcOptions {
    RmrcOptions {
        recovery: false,
        max_steps: RESOLVE_STEPS,
        ..RmrcOptions::default()
    }
}

/// The scene's obstacles in one frame as the arm checks take them: boxes (a cylinder as its
/// bounding box) and the convex pieces of meshes, each knowing its obstacle's index in the scene.
pub(crate) struct ArmObstacles<'s> {
    boxes: Vec<BoxObstacle>,
    box_of: Vec<usize>,
    hulls: Vec<ConvexObstacle<'s>>,
    hull_of: Vec<usize>,
}

impl<'s> ArmObstacles<'s> {
    /// The obstacles of `scene` placed by `world_to_frame` (world to the chain's base frame),
    /// checked against the bodies from index `min_body` up.
    pub fn new(
        scene: &'s crate::scene::Scene,
        world_to_frame: &Isometry3<f64>,
        min_body: usize,
    ) -> ArmObstacles<'s> {
        let to_frame = Pose::from_isometry(world_to_frame);
        let mut out = ArmObstacles {
            boxes: Vec::new(),
            box_of: Vec::new(),
            hulls: Vec::new(),
            hull_of: Vec::new(),
        };
        for (i, o) in scene.obstacles.iter().enumerate() {
            for part in o.shape.parts() {
                match part {
                    Part::Box(b) => {
                        let placed = Obb::placed(world_to_frame, &b);
                        out.boxes.push(BoxObstacle {
                            pose: Pose::new(placed.rot, placed.centre),
                            half: placed.half,
                            min_body,
                        });
                        out.box_of.push(i);
                    }
                    Part::Hull(shape) => {
                        // A piece's body frame is the world.
                        out.hulls.push(ConvexObstacle {
                            pose: to_frame,
                            shape,
                            min_body,
                        });
                        out.hull_of.push(i);
                    }
                }
            }
        }
        out
    }

    /// Whether a shape of `model`, its bodies where the last forward kinematics put them, comes
    /// within `margin` (m) of an obstacle.
    pub fn hit(&self, model: &Model, data: &Data, margin: f64) -> bool {
        check_obstacles(model, data, &self.boxes, margin).is_some()
            || check_convex_obstacles(model, data, &self.hulls, margin).is_some()
    }

    /// The smallest distance (m) from a shape of `model` (bodies where the last forward
    /// kinematics put them) to an obstacle, with that obstacle's index in the scene.
    pub fn nearest(&self, model: &Model, data: &Data) -> Option<(f64, usize)> {
        let mut best: Option<(f64, usize)> = None;
        let mut keep = |d: f64, i: usize| {
            if best.is_none_or(|(b, _)| d < b) {
                best = Some((d, i));
            }
        };
        for (ob, &i) in self.boxes.iter().zip(&self.box_of) {
            let boxed = Shape::new_detached(Geometry::Box { half: ob.half }, Pose::IDENTITY);
            for s in model.shapes().iter().filter(|s| s.body >= ob.min_body) {
                keep(shape_distance(s, data.body(s.body), &boxed, &ob.pose), i);
            }
        }
        for (ob, &i) in self.hulls.iter().zip(&self.hull_of) {
            for s in model.shapes().iter().filter(|s| s.body >= ob.min_body) {
                keep(shape_distance(s, data.body(s.body), ob.shape, &ob.pose), i);
            }
        }
        best
    }
}

/// The scene's obstacles in the arm base frame (`world_to_arm`), checked against the bodies from
/// index 1 up (body 0, the arm base link and what hangs from it by fixed joints, stands on the
/// base, whose footprint check covers it), and with a torso lift from body 0 (the torso top and
/// what it carries, a head, rise above the base's height band).
pub(crate) fn arm_obstacles<'s>(
    cx: &Context<'_>,
    task: &Task<'s>,
    world_to_arm: &Isometry3<f64>,
) -> ArmObstacles<'s> {
    ArmObstacles::new(
        task.scene,
        world_to_arm,
        usize::from(cx.robot.torso.is_none()),
    )
}

/// A hand pose in the arm base frame as the kinematics crate's pose.
pub(crate) fn target_pose(hand: &Isometry3<f64>) -> Pose {
    Pose::new(
        hand.rotation.to_rotation_matrix().into_inner(),
        hand.translation.vector,
    )
}

/// The checks of [`holds`] that need no `q` and no solve, for the hands `hands` (world) held
/// from one base, hand `i` with the arm base lifted `lifts[i]` (m): at every point of the box each hand pose lies within the arm's reach bounds and
/// the footprint keeps its margin. A candidate that fails them fails [`holds`] on every branch,
/// and is refused before its refinement.
pub(crate) fn may_hold(
    cx: &Context<'_>,
    task: &Task<'_>,
    base: &BasePose,
    hands: &[Isometry3<f64>],
    lifts: &[f64],
    with_object: bool,
    tol: &BaseTolerance,
) -> bool {
    if tol.is_none() {
        return true;
    }
    let opts = resolve_options();
    let reached = BOX_POINTS.iter().all(|&u| {
        let at = perturbed(base, u, tol);
        hands.iter().zip(lifts).all(|(hand, &lift)| {
            let world_to_arm = cx.arm_base_in_world(&at, lift).inverse();
            let target = target_pose(&(world_to_arm * hand));
            cx.reach
                .as_ref()
                .is_none_or(|reach| reach.admits(&target, opts.tol_pos, opts.tol_rot))
        })
    });
    if !reached {
        return false;
    }
    // The footprints across the box lie within `xy·√2 + yaw·r` of the footprint at its centre
    // (r: the footprint's circumscribed radius): one check of the footprint grown by that much
    // clears them all, and most candidates stand far from every obstacle.
    let sweep = tol.xy * std::f64::consts::SQRT_2 + tol.yaw * cx.robot.circumscribed_radius();
    let grown = task.safety.footprint + sweep;
    task.footprint_clear(cx, base, grown, with_object)
        || BOX_POINTS.iter().all(|&u| {
            task.footprint_clear(
                cx,
                &perturbed(base, u, tol),
                task.safety.footprint,
                with_object,
            )
        })
}

/// Whether the grasp at `hand` (world) that `q` reaches from `base`, the arm base lifted `lift`
/// (m), stays feasible across the box `tol` (see the module doc); `with_object`: the footprint keeps clear of the object at the
/// pick too. Always true for [`BaseTolerance::NONE`].
pub(crate) fn holds(
    cx: &Context<'_>,
    task: &Task<'_>,
    base: &BasePose,
    lift: f64,
    hand: &Isometry3<f64>,
    q: &[f64],
    with_object: bool,
    tol: &BaseTolerance,
) -> bool {
    if tol.is_none() {
        return true;
    }
    let model = &cx.robot.kinematics.arm;
    let mut data = model.new_data();
    let opts = resolve_options();
    // The box's bases, those that put the hand farthest from the arm base first: where the
    // grasp is lost, it is lost there, and the check ends at its first failure.
    let mut points: [(f64, BasePose, Isometry3<f64>); 8] = BOX_POINTS.map(|u| {
        let b = perturbed(base, u, tol);
        let world_to_arm = cx.arm_base_in_world(&b, lift).inverse();
        let reach = (world_to_arm * hand).translation.vector.norm();
        (reach, b, world_to_arm)
    });
    points.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut body = crate::body::BodyCheck::new(cx);
    points.iter().all(|(_, b, world_to_arm)| {
        if !task.footprint_clear(cx, b, task.safety.footprint, with_object) {
            return false;
        }
        let target = target_pose(&(world_to_arm * hand));
        if let Some(reach) = &cx.reach
            && !reach.admits(&target, opts.tol_pos, opts.tol_rot)
        {
            return false;
        }
        let out = rmrc(model, &mut data, q, &target, &opts);
        if out.stop != Stop::Reached
            || manipulability(model, &mut data, &out.q) < opts.singular_threshold
        {
            return false;
        }
        if body.as_mut().is_some_and(|c| c.hits(b, lift, &out.q)) {
            return false;
        }
        forward_kinematics(model, &mut data, &out.q);
        !arm_obstacles(cx, task, world_to_arm).hit(model, &data, task.safety.arm)
    })
}

/// The largest multiple of `unit` (at most 4 times it, to 1 % of it) that the pose holds
/// ([`holds`]), given that it holds `known` times it (0 when nothing is known).
pub(crate) fn max_tolerance(
    cx: &Context<'_>,
    task: &Task<'_>,
    base: &BasePose,
    lift: f64,
    hand: &Isometry3<f64>,
    q: &[f64],
    with_object: bool,
    unit: &BaseTolerance,
    known: f64,
) -> BaseTolerance {
    let ok = |s: f64| holds(cx, task, base, lift, hand, q, with_object, &unit.scaled(s));
    if ok(MAX_SCALE) {
        return unit.scaled(MAX_SCALE);
    }
    let (mut lo, mut hi) = (known, MAX_SCALE);
    while hi - lo > 0.01 {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    unit.scaled(lo)
}

/// The arm's smallest clearance at `q` from `base` (the arm base lifted `lift`, m) to the scene's
/// obstacles (the bodies [`arm_obstacles`] checks), by GJK on the collision shapes and the
/// obstacles' boxes and mesh pieces; `None` without obstacles or shapes.
pub(crate) fn arm_clearance(
    cx: &Context<'_>,
    task: &Task<'_>,
    base: &BasePose,
    lift: f64,
    q: &[f64],
) -> Option<Clearance> {
    let model = &cx.robot.kinematics.arm;
    let mut data = model.new_data();
    forward_kinematics(model, &mut data, q);
    let world_to_arm = cx.arm_base_in_world(base, lift).inverse();
    let (distance, i) = arm_obstacles(cx, task, &world_to_arm).nearest(model, &data)?;
    Some(Clearance {
        distance,
        to: task.scene.obstacles[i].name.clone(),
    })
}
