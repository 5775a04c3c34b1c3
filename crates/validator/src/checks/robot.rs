//! The robot the table is checked against: which one (the options' directory, else the robot
//! source the manifest records), whether the table is stale for it (the digest of its URDF,
//! `robot.toml`, a collision mesh or the SRDF differs from the table's), and whether its arm fits
//! the table (robot name, joints, limits).

use graspmap_kinematics::{Model, PackageResolver};
use graspmap_robot::Robot;
use graspmap_table::{RobotFile, RobotSource, sha256_hex};

use super::Line;
use super::manifest::Opened;
use crate::error::Error;
use crate::findings::{Issue, IssueKind};
use crate::options::Options;
use crate::report::{Digest, FileDigest, RobotInfo};

/// The robot of a run and what the robot checks found out about it.
pub(crate) struct RobotCheck {
    /// The loaded robot directory, if one was given or named by the manifest.
    pub robot: Option<Robot>,
    /// Its digests against the table's, for the report.
    pub info: Option<RobotInfo>,
    /// Whether the arm can be used for the checks that need one: the table is not stale and
    /// the arm has the table's joint count.
    pub fits: bool,
}

impl RobotCheck {
    /// The arm model of the robot checks (FK, collisions, false negatives), when it fits.
    pub fn model(&self) -> Option<&Model> {
        self.robot.as_ref().filter(|_| self.fits).map(|r| &r.arm)
    }

    /// Whether the table was built from other robot files.
    pub fn stale(&self) -> bool {
        self.info.as_ref().is_some_and(|r| r.stale)
    }

    /// The robot, unless the table is stale for it.
    pub fn fresh(&self) -> Option<&Robot> {
        self.robot.as_ref().filter(|_| !self.stale())
    }

    /// Why the checks that need the arm cannot run, if they cannot.
    pub fn skip_reason(&self) -> Option<String> {
        match &self.info {
            None => Some("no robot directory (--robot)".into()),
            Some(r) if r.stale => Some("the table is stale".into()),
            Some(_) if !self.fits => Some("the robot's arm does not fit the table's joints".into()),
            _ => None,
        }
    }
}

/// Loads the robot directory of the options, else the robot source of the table's manifest
/// (format 2.0: a robot directory, or a bare URDF with its settings), and checks it against the
/// table: digests (staleness), then, for a fresh table, the robot name, joint names and limits.
///
/// # Errors
///
/// [`Error::Robot`] when the robot does not load; [`Error::Options`] when a threshold that needs
/// the false-negative estimate is set without a robot.
pub(crate) fn check(table: &Opened, options: &Options) -> Result<(RobotCheck, Vec<Issue>), Error> {
    let source = match &options.robot {
        Some(d) => Some((RobotSource::Dir { dir: d.clone() }, "argument")),
        None => table
            .manifest
            .as_ref()
            .and_then(|m| m.robot_source.clone())
            .map(|s| (s, "manifest")),
    };
    let resolver =
        PackageResolver::from_env().with_package_paths(options.package_paths.iter().cloned());
    let robot = match &source {
        // Of a robot with several arms, the arm the table was made for.
        Some((s, _)) => Some(
            Robot::from_source_matching(s, &resolver, &table.meta.robot_toml_sha256).map_err(
                |source| Error::Robot {
                    dir: source_path(s),
                    source,
                },
            )?,
        ),
        None => None,
    };
    for (setting, value) in [
        ("max_false_negative", options.max_false_negative),
        ("min_recall", options.min_recall),
    ] {
        if value.is_some() && robot.is_none() {
            return Err(Error::Options {
                setting,
                reason: "the false-negative estimate needs a robot directory (--robot)".into(),
            });
        }
    }
    let meta = &table.meta;
    let info = robot.as_ref().zip(source.as_ref()).map(|(r, (s, src))| {
        let urdf = sha256_hex(r.urdf_text.as_bytes());
        let toml = sha256_hex(r.toml_text.as_bytes());
        let urdf_sha256 = Digest {
            matches: urdf == meta.urdf_sha256,
            table: meta.urdf_sha256.clone(),
            robot: urdf,
        };
        let robot_toml_sha256 = Digest {
            matches: toml == meta.robot_toml_sha256,
            table: meta.robot_toml_sha256.clone(),
            robot: toml,
        };
        let files = file_digests(&meta.robot_files, &r.files);
        RobotInfo {
            dir: source_path(s).display().to_string(),
            source: src,
            name: r.config.name.clone(),
            stale: !(urdf_sha256.matches
                && robot_toml_sha256.matches
                && files.iter().all(|f| f.matches)),
            urdf_sha256,
            robot_toml_sha256,
            files,
        }
    });
    let mut issues = Vec::new();
    if let Some(info) = &info {
        for (what, d) in [
            ("URDF", &info.urdf_sha256),
            ("robot.toml", &info.robot_toml_sha256),
        ] {
            if !d.matches {
                issues.push(Issue::new(
                    IssueKind::Stale,
                    format!(
                        "the table was built from a {what} with sha256 {}, the robot directory's has {}: rebuild the table",
                        d.table, d.robot
                    ),
                ));
            }
        }
        for f in info.files.iter().filter(|f| !f.matches) {
            let what = match (&f.table, &f.robot) {
                (Some(t), Some(r)) => format!("has sha256 {r}, the table was built from {t}"),
                (Some(_), None) => "is not among the robot's files any more".to_owned(),
                (None, Some(_)) => "is new: the table was built without it".to_owned(),
                (None, None) => unreachable!("a file is the table's or the robot's"),
            };
            issues.push(Issue::new(
                IssueKind::Stale,
                format!("{} `{}` {what}: rebuild the table", f.role, f.path),
            ));
        }
    }
    let stale = info.as_ref().is_some_and(|r| r.stale);
    let fits = match &robot {
        Some(r) if !stale => fits(table, r, &mut issues),
        _ => false,
    };
    Ok((RobotCheck { robot, info, fits }, issues))
}

/// The robot's name, joints and limits against the table's (when the digests match). Returns
/// whether the arm model fits the table (same joint count), i.e. the robot checks can run.
fn fits(table: &Opened, robot: &Robot, issues: &mut Vec<Issue>) -> bool {
    let meta = &table.meta;
    let model = &robot.arm;
    if robot.config.name != meta.robot {
        issues.push(Issue::new(
            IssueKind::RobotMismatch,
            format!(
                "the table is for robot {:?}, the robot directory is {:?}",
                meta.robot, robot.config.name
            ),
        ));
    }
    let names: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
    if names != meta.joint_names {
        issues.push(Issue::new(
            IssueKind::RobotMismatch,
            format!(
                "the table's joints are {:?}, the arm's are {names:?}",
                meta.joint_names
            ),
        ));
    }
    if let Some(m) = &table.manifest {
        for (info, joint) in m.joints.iter().zip(model.joints()) {
            let same = |a: Option<f64>, b: f64| match a {
                Some(a) => (a - b).abs() <= 1e-9 || a == b,
                None => !b.is_finite(),
            };
            if !(same(info.lower, joint.lower) && same(info.upper, joint.upper)) {
                issues.push(Issue::new(
                    IssueKind::RobotMismatch,
                    format!(
                        "joint {}: the manifest's limits are [{:?}, {:?}], the URDF's [{}, {}]",
                        joint.name, info.lower, info.upper, joint.lower, joint.upper
                    ),
                ));
            }
        }
    }
    model.dof() == meta.n_joints()
}

/// The directory or URDF of a robot source, for messages.
fn source_path(source: &RobotSource) -> std::path::PathBuf {
    match source {
        RobotSource::Dir { dir } => dir.clone(),
        RobotSource::Urdf { urdf, .. } => urdf.clone(),
    }
}

/// The table's robot files against the robot's, by role and path, in canonical order.
fn file_digests(table: &[RobotFile], robot: &[RobotFile]) -> Vec<FileDigest> {
    let mut keys: Vec<(graspmap_table::RobotFileRole, &str)> = table
        .iter()
        .chain(robot)
        .map(|f| (f.role, f.path.as_str()))
        .collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .map(|(role, path)| {
            let find = |files: &[RobotFile]| {
                files
                    .iter()
                    .find(|f| f.role == role && f.path == path)
                    .map(|f| f.sha256.clone())
            };
            let (t, r) = (find(table), find(robot));
            FileDigest {
                role: match role {
                    graspmap_table::RobotFileRole::Mesh => "mesh",
                    graspmap_table::RobotFileRole::Srdf => "srdf",
                },
                path: path.to_owned(),
                matches: t.is_some() && t == r,
                table: t,
                robot: r,
            }
        })
        .collect()
}

/// The report's line of this family.
pub(crate) fn lines(robot: &RobotCheck) -> Vec<Line> {
    vec![
        Line::ran(
            "robot",
            &[IssueKind::Stale, IssueKind::RobotMismatch],
            "URDF and robot.toml digests, robot name, joints and limits",
        )
        .skipped_for(
            robot
                .info
                .is_none()
                .then(|| "no robot directory (--robot)".to_owned()),
        ),
    ]
}
