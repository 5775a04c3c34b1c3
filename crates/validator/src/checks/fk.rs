//! The stored solutions against the robot: forward kinematics of each stored `q` reaches the
//! row's target within the tolerance, the arm there is free of floor and self-collision, and
//! the stored manipulability is the one at `q`.

use graspmap_kinematics::{
    Contact, Data, Model, Pose, check_floor, check_self, forward_kinematics, manipulability,
};
use graspmap_table::GraspRow;
use rayon::prelude::*;

use super::Line;
use super::robot::RobotCheck;
use crate::findings::{Issue, IssueKind};
use crate::options::Options;
use crate::report::Tolerance;

/// Relative slack on the tolerances of the forward-kinematics check: FK recomputed by another
/// program may differ from the solver's last iterate by rounding.
pub const TOLERANCE_SLACK: f64 = 1e-9;

/// Relative tolerance of the stored manipulability against the one recomputed at `q`
/// (plus 1e-12 absolute).
pub const MANIPULABILITY_RTOL: f64 = 1e-6;

/// Running maxima of the FK errors.
#[derive(Default)]
pub(crate) struct FkStats {
    /// Reachable rows whose `q` passed the row checks.
    pub candidates: u64,
    /// Rows checked.
    pub checked: u64,
    /// Largest position error (m).
    pub max_pos: f64,
    /// Largest rotation error (rad).
    pub max_rot: f64,
}

impl FkStats {
    /// Counts one checked row with its errors.
    pub fn record(&mut self, dp: f64, dr: f64) {
        self.checked += 1;
        self.max_pos = self.max_pos.max(dp);
        self.max_rot = self.max_rot.max(dr);
    }
}

/// The FK check of the seeded sample of reachable rows (`--sample`), in table order; the
/// findings go with the statistics into `stats`.
pub(crate) fn check_sample(
    model: &Model,
    mut rows: Vec<GraspRow>,
    tol: &Tolerance,
    stats: &mut FkStats,
) -> Vec<Issue> {
    rows.sort_by_key(|r| (r.node_id, r.orient_id));
    let results: Vec<_> = rows
        .par_iter()
        .map_init(
            || model.new_data(),
            |data, row| check_fk(model, data, row, tol),
        )
        .collect();
    let mut issues = Vec::new();
    for (issue, dp, dr) in results {
        stats.record(dp, dr);
        issues.extend(issue);
    }
    issues
}

/// Forward kinematics, collisions and manipulability of a reachable row's stored `q`. Returns
/// the first broken rule and the position and rotation errors of FK(q) against the target.
pub(crate) fn check_fk(
    model: &Model,
    data: &mut Data,
    row: &GraspRow,
    tol: &Tolerance,
) -> (Option<Issue>, f64, f64) {
    let q = row
        .q
        .as_deref()
        .expect("only reachable rows with q are checked");
    let r = row.rotation;
    let target = Pose::from_quaternion([r.x, r.y, r.z, r.w], row.position);
    let (broken, dp, dr) = check_solution(model, data, q, &target, tol);
    let issue = |(kind, message)| Some(Issue::row(kind, row.node_id, row.orient_id, message));
    if let Some(b) = broken {
        return (issue(b), dp, dr);
    }
    if let Some(stored) = row.manipulability {
        let w = manipulability(model, data, q);
        if (w - stored).abs() > MANIPULABILITY_RTOL * w.abs() + 1e-12 {
            let m = format!("stored manipulability {stored:.6e}, at q it is {w:.6e}");
            return (issue((IssueKind::Manipulability, m)), dp, dr);
        }
    }
    (None, dp, dr)
}

/// The checks of a solution `q` of `target` (the TCP pose in the arm base frame) that a stored
/// row's `q` must pass and the false-negative estimate's solutions too: forward kinematics
/// within the tolerance (relative slack [`TOLERANCE_SLACK`]), then no floor or self-collision.
/// Returns the first rule broken (kind and message) and the position and rotation errors; FK at
/// `q` stays in `data`.
pub(crate) fn check_solution(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    target: &Pose,
    tol: &Tolerance,
) -> (Option<(IssueKind, String)>, f64, f64) {
    let at = *forward_kinematics(model, data, q);
    let (dp, dr) = at.distance(target);
    let over = |err: f64, tol: f64| err > tol * (1.0 + TOLERANCE_SLACK) + 1e-15;
    if over(dp, tol.pos) || over(dr, tol.rot) {
        let p = at.pos;
        let m = format!(
            "FK(q) puts the TCP at ({:.4}, {:.4}, {:.4}), {dp:.3e} m and {dr:.3e} rad from the target (tolerance {:.1e} m, {:.1e} rad)",
            p.x, p.y, p.z, tol.pos, tol.rot
        );
        return (Some((IssueKind::FkMismatch, m)), dp, dr);
    }
    let link = |shape: u16| {
        let link = model.shapes()[shape as usize].link;
        model.links()[link].name.clone()
    };
    let contact = match check_floor(model, data) {
        Contact::Free => check_self(model, data),
        floor => floor,
    };
    let broken = match contact {
        Contact::Free => None,
        Contact::Floor { shape } => Some((
            IssueKind::Collision,
            format!("at q, link {} reaches below the floor", link(shape)),
        )),
        Contact::SelfCollision { a, b } => Some((
            IssueKind::Collision,
            format!("at q, links {} and {} collide", link(a), link(b)),
        )),
    };
    (broken, dp, dr)
}

/// The tolerances of the FK check and of the false-negative search: the options, else the
/// table's solver settings, else the RMRC defaults.
pub(crate) fn tolerance(options: &Options, solver: &serde_json::Value) -> Tolerance {
    let from_solver = |key: &str| solver.get(key).and_then(serde_json::Value::as_f64);
    let (sp, sr) = (from_solver("tol_pos"), from_solver("tol_rot"));
    let defaults = graspmap_kinematics::RmrcOptions::default();
    let source = if options.tol_pos.is_some() || options.tol_rot.is_some() {
        "options"
    } else if sp.is_some() || sr.is_some() {
        "solver settings"
    } else {
        "default"
    };
    Tolerance {
        pos: options.tol_pos.or(sp).unwrap_or(defaults.tol_pos),
        rot: options.tol_rot.or(sr).unwrap_or(defaults.tol_rot),
        source,
    }
}

/// The report's lines of this family.
pub(crate) fn lines(robot: &RobotCheck, stats: &FkStats) -> Vec<Line> {
    let skip = robot.skip_reason();
    vec![
        Line::ran(
            "fk",
            &[IssueKind::FkMismatch],
            format!(
                "FK of {} of {} stored q against their targets",
                stats.checked, stats.candidates
            ),
        )
        .skipped_for(skip.clone()),
        Line::ran(
            "collision",
            &[IssueKind::Collision],
            "floor and self-collision at the checked q",
        )
        .skipped_for(skip.clone()),
        Line::ran(
            "manipulability",
            &[IssueKind::Manipulability],
            "stored manipulability against the one at the checked q",
        )
        .skipped_for(skip),
    ]
}
