//! The robot's own body against the arm at a base pose: what the table cannot know when a moving
//! joint between the base and the arm base (a torso lift, held at one value) keeps the body below
//! it out of the arm's sweep. Checked on the whole-body model (base x, y, yaw, then the arm), its
//! self-collision pairs being the SRDF's or the auto-disabled ones like the arm's.

use graspmap_kinematics::{Contact, Data, Model, check_collisions, forward_kinematics};

use crate::context::Context;
use crate::geometry::BasePose;

/// The whole-body check of one candidate's solutions, with its workspace.
pub(crate) struct BodyCheck<'a> {
    model: &'a Model,
    data: Data,
    q: Vec<f64>,
}

impl<'a> BodyCheck<'a> {
    /// The check for the robot of `cx`; `None` when the table already sweeps the whole body (the
    /// arm's base is rigid with the mobile base, so the arm model carries the base body) or there
    /// is no whole-body model.
    pub(crate) fn new(cx: &'a Context<'_>) -> Option<BodyCheck<'a>> {
        let robot = &cx.robot.kinematics;
        let mobile = robot.mobile.as_ref()?;
        let arm = &robot.arm;
        if mobile.model.dof() != arm.dof() + 3 || mobile.held.is_empty() {
            return None;
        }
        Some(BodyCheck {
            model: &mobile.model,
            data: mobile.model.new_data(),
            q: vec![0.0; mobile.model.dof()],
        })
    }

    /// Whether the arm at `q` on the base at `base` touches the robot's body or the floor.
    pub(crate) fn hits(&mut self, base: &BasePose, q: &[f64]) -> bool {
        self.q[..3].copy_from_slice(&[base.x, base.y, base.yaw]);
        self.q[3..].copy_from_slice(q);
        forward_kinematics(self.model, &mut self.data, &self.q);
        !matches!(check_collisions(self.model, &self.data), Contact::Free)
    }
}
