//! The safety report of a returned pose: its smallest clearances and the base tolerance it holds
//! ([`Clearances`], [`ToleranceReport`]).

use nalgebra::Isometry3;

use crate::context::Context;
use crate::geometry::BasePose;
use crate::plan::{Clearances, Phase, ToleranceReport};
use crate::task::Task;

/// The clearances of the pose `base` serving `phase` with the arm base lifted `lift` (m), the
/// hand at `hand` (world) and the arm at `q`, and the report of the base tolerance it was checked to hold (`held`; with
/// [`QueryOptions::max_tolerance`](crate::QueryOptions), the largest one too).
pub(crate) fn safety_at(
    cx: &Context<'_>,
    task: &Task<'_>,
    phase: Phase,
    base: &BasePose,
    lift: f64,
    hand: &Isometry3<f64>,
    q: Option<&[f64]>,
    held: Option<crate::BaseTolerance>,
) -> (Clearances, Option<ToleranceReport>) {
    let with_object = phase == Phase::Pick;
    let support = task.supports[phase.index()];
    let mut clearance = Clearances {
        arm: None,
        gripper: crate::task::gripper_clearance(cx, task.scene, hand, support),
        footprint: task.footprint_clearance(cx, base, with_object),
    };
    let mut tolerance = None;
    #[cfg(feature = "kinematics")]
    if let Some(q) = q {
        clearance.arm = crate::tolerance::arm_clearance(cx, task, base, lift, q);
        tolerance = held.map(|held| {
            let max = cx.opts.max_tolerance.then(|| {
                let (unit, known) = if held.is_none() {
                    (crate::BaseTolerance::default(), 0.0)
                } else {
                    (held, 1.0)
                };
                crate::tolerance::max_tolerance(
                    cx,
                    task,
                    base,
                    lift,
                    hand,
                    q,
                    with_object,
                    &unit,
                    known,
                )
            });
            ToleranceReport { held, max }
        });
    }
    #[cfg(not(feature = "kinematics"))]
    let _ = (q, held, lift, &mut clearance, &mut tolerance);
    (clearance, tolerance)
}
