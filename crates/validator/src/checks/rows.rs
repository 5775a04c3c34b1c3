//! The checks of one `grasps` row that need no robot, in order: finite values, `reachable`
//! against `q`, the other row rules of spec §7.1, the target columns, the joint limits. The
//! first broken rule is the row's one finding. Rows that do not decode are decoded around, so
//! that one bad row is one finding.

use arrow_array::{Array, RecordBatch, UInt32Array};
use graspmap_kinematics::Model;
use graspmap_robot::Robot;
use graspmap_table::read::decode_grasps;
use graspmap_table::{GraspRow, Manifest, Sampling};

use super::Line;
use crate::bits::bit;
use crate::findings::{Issue, IssueKind};
use crate::report::Tolerance;

/// Slack on the joint limits (rad or m): a solver clamps into the limits exactly, so only
/// rounding is forgiven.
pub const LIMIT_SLACK: f64 = 1e-12;

/// What every row check needs.
pub(crate) struct RowContext<'a> {
    /// The table's sampling settings (the targets).
    pub sampling: &'a Sampling,
    /// Joints per `q`.
    pub n_joints: usize,
    /// The joint limits of the `q` check (lower, upper), when known.
    pub limits: Option<&'a [(f64, f64)]>,
    /// The arm, when the robot checks run.
    pub model: Option<&'a Model>,
    /// The tolerances of the FK check.
    pub tol: &'a Tolerance,
}

/// The checks of one row that need no robot, in order; the first broken rule is reported.
pub(crate) fn check_row(ctx: &RowContext<'_>, row: &GraspRow) -> Option<Issue> {
    let issue = |kind, message: String| Some(Issue::row(kind, row.node_id, row.orient_id, message));
    // 1. NaN and infinities, in any float column.
    let r = &row.rotation;
    let scalars = [
        ("x", Some(row.position[0])),
        ("y", Some(row.position[1])),
        ("z", Some(row.position[2])),
        ("r", Some(row.r)),
        ("pan", Some(row.pan)),
        ("tilt", Some(row.tilt)),
        ("alpha", row.alpha),
        ("beta", row.beta),
        ("qx", Some(r.x)),
        ("qy", Some(r.y)),
        ("qz", Some(r.z)),
        ("qw", Some(r.w)),
        ("manipulability", row.manipulability),
        ("pos_err", row.pos_err),
        ("rot_err", row.rot_err),
    ];
    for (column, value) in scalars {
        if let Some(v) = value
            && !v.is_finite()
        {
            return issue(IssueKind::NonFinite, format!("column {column} is {v}"));
        }
    }
    if let Some(q) = &row.q
        && let Some((j, v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite())
    {
        return issue(IssueKind::NonFinite, format!("q[{j}] is {v}"));
    }
    // 2. reachable exactly when q is present (and status is reached: the decoder checked that
    //    `reachable` agrees with `status`).
    match (row.reachable(), &row.q) {
        (true, None) => {
            return issue(
                IssueKind::ReachableWithoutQ,
                "status reached (reachable) but q is null".into(),
            );
        }
        (false, Some(_)) => {
            return issue(
                IssueKind::QWithoutReachable,
                format!("status {} (not reachable) but q is set", row.status),
            );
        }
        _ => {}
    }
    // 3. The other row rules of spec §7.1.
    if let Err(e) = row.check(ctx.n_joints) {
        return issue(
            IssueKind::RowRule,
            format!("column {} {}", e.column, e.rule),
        );
    }
    // 4. The target is the one the settings give.
    if let Err(e) = row.check_target(ctx.sampling) {
        return issue(IssueKind::Target, format!("column {} {}", e.column, e.rule));
    }
    // 5. q within the joint limits.
    if let (Some(q), Some(limits)) = (&row.q, ctx.limits)
        && let Some(message) = check_limits(q, limits)
    {
        return issue(IssueKind::JointLimit, message);
    }
    None
}

/// Whether `q` lies within `limits` (slack [`LIMIT_SLACK`]): `None`, or what is outside.
pub(crate) fn check_limits(q: &[f64], limits: &[(f64, f64)]) -> Option<String> {
    q.iter()
        .zip(limits)
        .enumerate()
        .find(|(_, (v, (lo, hi)))| **v < lo - LIMIT_SLACK || **v > hi + LIMIT_SLACK)
        .map(|(j, (v, (lo, hi)))| format!("q[{j}] = {v} is outside its limits [{lo}, {hi}]"))
}

/// The joint limits of the `q` check: the manifest's (spec §8), else the robot's.
pub(crate) fn joint_limits(
    manifest: Option<&Manifest>,
    robot: Option<&Robot>,
) -> Option<Vec<(f64, f64)>> {
    if let Some(m) = manifest {
        return Some(
            m.joints
                .iter()
                .map(|j| {
                    (
                        j.lower.unwrap_or(f64::NEG_INFINITY),
                        j.upper.unwrap_or(f64::INFINITY),
                    )
                })
                .collect(),
        );
    }
    robot.map(|r| r.arm.joints().iter().map(|j| (j.lower, j.upper)).collect())
}

/// The node id and orientation id of row `i` of a `grasps` batch, read from the columns
/// directly (for rows that do not decode).
fn ids_at(batch: &RecordBatch, i: usize) -> Option<(u32, u32)> {
    let get = |name: &str| {
        let a = batch
            .column_by_name(name)?
            .as_any()
            .downcast_ref::<UInt32Array>()?;
        (!a.is_null(i)).then(|| a.value(i))
    };
    Some((get("node_id")?, get("orient_id")?))
}

/// A `grasps` row as the pass sees it: decoded, or only its ids.
// Nearly every element is a `Row`; boxing it would cost an allocation per row and save nothing.
#[allow(clippy::large_enum_variant)]
pub(crate) enum Decoded {
    /// A decoded row.
    Row(GraspRow),
    /// A row that does not decode, with its ids.
    Failed {
        /// Node id.
        node_id: u32,
        /// Orientation id.
        orient_id: u32,
    },
}

/// Decodes a batch row by row where the fast path fails, so that one bad row is one finding.
pub(crate) fn decode_lenient(
    batch: &RecordBatch,
    n_joints: usize,
    file: &str,
) -> (Vec<Decoded>, Vec<Issue>) {
    let mut findings = Vec::new();
    let n = batch.num_rows();
    let mut out = Vec::with_capacity(n);
    let mut offset = 0;
    while offset < n {
        match decode_grasps(&batch.slice(offset, n - offset), n_joints) {
            Ok(rows) => {
                out.extend(rows.into_iter().map(Decoded::Row));
                break;
            }
            Err(e) => {
                let bad = offset + e.row.min(n - offset - 1);
                if bad > offset
                    && let Ok(rows) = decode_grasps(&batch.slice(offset, bad - offset), n_joints)
                {
                    out.extend(rows.into_iter().map(Decoded::Row));
                }
                let kind = match e.column.as_str() {
                    "reachable" => IssueKind::ReachableStatus,
                    _ => IssueKind::Decode,
                };
                let (node_id, orient_id) = ids_at(batch, bad).unwrap_or((u32::MAX, u32::MAX));
                let message = format!("column {}: {}", e.column, e.reason);
                findings.push(Issue::row(kind, node_id, orient_id, message).in_file(file));
                if node_id != u32::MAX {
                    out.push(Decoded::Failed { node_id, orient_id });
                }
                offset = bad + 1;
            }
        }
    }
    (out, findings)
}

/// Every one of `node_count` nodes has exactly one row per orientation (`n_orient` of them), by
/// `seen`, the scan's bits of rows read. Run only when every file was read to its end.
pub(crate) fn check_orientation_counts(seen: &[u64], node_count: u32, n_orient: u32) -> Vec<Issue> {
    let mut issues = Vec::new();
    let n = n_orient as usize;
    for node in 0..node_count as usize {
        let present = (0..n).filter(|&o| bit(seen, node * n + o)).count();
        if present != n {
            let first_missing = (0..n).find(|&o| !bit(seen, node * n + o));
            issues.push(Issue {
                node_id: Some(node as u32),
                ..Issue::new(
                    IssueKind::OrientationCount,
                    format!(
                        "has {present} of the scheme's {n} orientations{}",
                        first_missing
                            .map_or(String::new(), |o| format!(" (orientation {o} is missing)"))
                    ),
                )
            });
        }
    }
    issues
}

/// The report's lines of this family; `rows` rows were read.
pub(crate) fn lines(rows: u64) -> Vec<Line> {
    use IssueKind as K;
    vec![
        Line::ran(
            "rows",
            &[K::Unreadable, K::RowOrder, K::OrientationCount, K::Decode],
            format!("{rows} rows read; order, one row per (node, orientation), decoding"),
        ),
        Line::ran("finite", &[K::NonFinite], "no NaN or infinite value"),
        Line::ran(
            "reachable",
            &[
                K::ReachableStatus,
                K::ReachableWithoutQ,
                K::QWithoutReachable,
                K::RowRule,
            ],
            "reachable iff status reached iff q present; the other row rules of spec §7.1",
        ),
        Line::ran(
            "targets",
            &[K::Target],
            "target columns as the sampling settings give them",
        ),
        Line::ran(
            "joint_limits",
            &[K::JointLimit],
            "every stored q within the joint limits",
        ),
    ]
}
