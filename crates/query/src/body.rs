//! The robot's own body against the arm at a base pose: what the table cannot know when a moving
//! joint between the base and the arm base (a torso lift, held at one value or chosen by the
//! query) keeps the body below it out of the arm's sweep, and the floor at a torso height other
//! than the table's. Checked on the whole-body model (base x, y, yaw, the torso lift if the query
//! chooses one, then the arm), its self-collision pairs being the SRDF's or the auto-disabled
//! ones like the arm's.

use graspmap_kinematics::{Contact, Data, Model, check_collisions, forward_kinematics};

use crate::context::Context;
use crate::geometry::BasePose;

/// The whole-body check of one candidate's solutions, with its workspace.
pub(crate) struct BodyCheck<'a> {
    model: &'a Model,
    data: Data,
    q: Vec<f64>,
    /// The torso lift's joint, if the query chooses it: its conversion from a lift.
    torso: Option<&'a crate::robot::TorsoLift>,
}

impl<'a> BodyCheck<'a> {
    /// The check for the robot of `cx`; `None` when the table already sweeps the whole body (the
    /// arm's base is rigid with the mobile base, so the arm model carries the base body) or there
    /// is no whole-body model.
    pub(crate) fn new(cx: &'a Context<'_>) -> Option<BodyCheck<'a>> {
        let robot = &cx.robot.kinematics;
        let mobile = robot.mobile.as_ref()?;
        let torso = cx.robot.torso.as_ref();
        let arm = &robot.arm;
        if mobile.model.dof() != arm.dof() + 3 + usize::from(torso.is_some())
            || (mobile.held.is_empty() && torso.is_none())
        {
            return None;
        }
        Some(BodyCheck {
            model: &mobile.model,
            data: mobile.model.new_data(),
            q: vec![0.0; mobile.model.dof()],
            torso,
        })
    }

    /// Whether the arm at `q` on the base at `base`, its base lifted `lift` (m), touches the
    /// robot's body or the floor.
    pub(crate) fn hits(&mut self, base: &BasePose, lift: f64, q: &[f64]) -> bool {
        self.q[..3].copy_from_slice(&[base.x, base.y, base.yaw]);
        let arm = match self.torso {
            Some(t) => {
                self.q[3] = t.value(lift);
                4
            }
            None => 3,
        };
        self.q[arm..].copy_from_slice(q);
        forward_kinematics(self.model, &mut self.data, &self.q);
        !matches!(check_collisions(self.model, &self.data), Contact::Free)
    }
}
