//! The crate's one public error, [`Error`]: opaque, with a [`kind`](Error::kind) to branch on and
//! accessors for the file and the field at fault.
//!
//! Planners import this crate, so its error is part of their build: the detail behind an
//! [`Error`] (the table reader's and the kinematics crate's errors, which carry Parquet's and
//! URDF parsing's) stays private and is reachable only as a [`std::error::Error::source`], never
//! as a type in a public signature. An upgrade of those crates then changes no planner's code.

use std::path::{Path, PathBuf};

/// What kind of input an [`Error`] is about. New kinds may be added in a minor release.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// A scene that cannot be read or used: a missing file, TOML syntax, an unknown or missing
    /// field, a value out of range.
    Scene,
    /// A robot description the query cannot use: `robot.toml` or the URDF it names.
    Robot,
    /// A table directory that fails the table reader's checks (layout, version, schema, shards),
    /// a table file that cannot be decoded, or a table the index cannot hold.
    Table,
    /// A table that does not belong to the robot: made for another robot, with other joints, or
    /// from other robot files (a stale table).
    TableMismatch,
    /// A [`QueryOptions`](crate::QueryOptions) value out of its range.
    InvalidOption,
}

/// An error of the query crate: bad input (a scene, a robot, a table) or an invalid option.
///
/// Its `Display` names the file and the field and says what is wrong; [`Error::kind`],
/// [`Error::path`] and [`Error::field`] give the same for a program, and the cause (an I/O error,
/// the table reader's or the URDF parser's) is its [`source`](std::error::Error::source).
///
/// ```
/// use graspmap_query::{ErrorKind, Scene};
/// let err = Scene::from_toml_str("[start]\nx = 0.0\n").unwrap_err();
/// assert_eq!(err.kind(), ErrorKind::Scene);
/// assert!(err.to_string().contains("y"), "{err}");
/// ```
#[derive(Debug)]
pub struct Error {
    repr: Repr,
}

#[derive(Debug)]
enum Repr {
    Scene(SceneError),
    Robot(RobotError),
    Index(IndexError),
    Plan(PlanError),
}

impl Error {
    /// What kind of input is at fault.
    pub fn kind(&self) -> ErrorKind {
        match &self.repr {
            Repr::Scene(_) => ErrorKind::Scene,
            Repr::Robot(_) => ErrorKind::Robot,
            Repr::Index(_) => ErrorKind::Table,
            Repr::Plan(
                PlanError::WrongRobot { .. }
                | PlanError::WrongDof { .. }
                | PlanError::Stale { .. }
                | PlanError::StaleFiles { .. },
            ) => ErrorKind::TableMismatch,
            Repr::Plan(PlanError::Option { .. }) => ErrorKind::InvalidOption,
        }
    }

    /// The file or directory at fault, when the error is about one (a scene read from a string
    /// has none).
    pub fn path(&self) -> Option<&Path> {
        match &self.repr {
            Repr::Scene(SceneError::Io { path, .. }) => Some(path),
            Repr::Scene(SceneError::Parse { path, .. } | SceneError::Invalid { path, .. }) => {
                path.as_deref()
            }
            Repr::Robot(RobotError::Invalid { path, .. }) => Some(path),
            Repr::Robot(RobotError::Description(e)) => e.path(),
            Repr::Index(IndexError::Read { path, .. })
            | Repr::Index(IndexError::List { path, .. })
            | Repr::Index(IndexError::NotFound { path, .. })
            | Repr::Index(IndexError::Decode { path, .. })
            | Repr::Index(IndexError::Unsupported { path, .. }) => Some(path),
            Repr::Plan(
                PlanError::WrongRobot { table, .. }
                | PlanError::WrongDof { table, .. }
                | PlanError::Stale { table, .. }
                | PlanError::StaleFiles { table, .. },
            ) => Some(table),
            Repr::Plan(PlanError::Option { .. }) => None,
        }
    }

    /// The field at fault, when one is known: a dotted path into the scene or `robot.toml`
    /// (`obstacles[2].size`, `mobile.footprint`), or the option's name.
    pub fn field(&self) -> Option<&str> {
        match &self.repr {
            Repr::Scene(SceneError::Invalid { field, .. })
            | Repr::Robot(RobotError::Invalid { field, .. }) => Some(field),
            Repr::Robot(RobotError::Description(e)) => e.field(),
            Repr::Plan(PlanError::Option { option, .. }) => Some(option),
            _ => None,
        }
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.repr {
            Repr::Scene(e) => e.fmt(f),
            Repr::Robot(e) => e.fmt(f),
            Repr::Index(e) => e.fmt(f),
            Repr::Plan(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.repr {
            Repr::Scene(e) => e.source(),
            Repr::Robot(e) => e.source(),
            Repr::Index(e) => e.source(),
            Repr::Plan(e) => e.source(),
        }
    }
}

macro_rules! from_detail {
    ($($detail:ident => $repr:ident),*) => {$(
        impl From<$detail> for Error {
            fn from(e: $detail) -> Error {
                Error { repr: Repr::$repr(e) }
            }
        }
    )*};
}

from_detail!(SceneError => Scene, RobotError => Robot, IndexError => Index, PlanError => Plan);

fn shown(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => p.display().to_string(),
        None => "<scene>".to_string(),
    }
}

/// A scene that cannot be used.
#[derive(Debug, thiserror::Error)]
pub(crate) enum SceneError {
    /// The file could not be read.
    #[error("{}: cannot read the scene", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax, a missing or unknown field, or a value of the wrong type.
    #[error("{}: {message}", shown(path))]
    Parse {
        /// The file, if read from one.
        path: Option<PathBuf>,
        /// The parser's message (names the field and the line).
        message: String,
    },
    /// A value out of its range.
    #[error("{}: {field}: {problem}", shown(path))]
    Invalid {
        /// The file, if read from one.
        path: Option<PathBuf>,
        /// The field, e.g. `obstacles[2].size`.
        field: String,
        /// What is wrong with it.
        problem: String,
    },
}

/// A robot description the query cannot use.
#[derive(Debug, thiserror::Error)]
pub(crate) enum RobotError {
    /// The robot directory cannot be read, or `robot.toml` or the URDF fails its checks
    /// (`graspmap-robot` names the file and the field).
    #[error(transparent)]
    Description(#[from] graspmap_robot::RobotError),
    /// A section the query needs is missing.
    #[error("{}: {field}: {problem}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field, e.g. `mobile`.
        field: String,
        /// What is wrong with it.
        problem: String,
    },
}

/// A table the query cannot index.
#[derive(Debug, thiserror::Error)]
pub(crate) enum IndexError {
    /// A directory given for a table cannot be listed.
    #[error("{}: cannot list the directory", path.display())]
    List {
        /// The directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A directory given for a table neither is one nor holds exactly one.
    #[error("{}: {problem}", path.display())]
    NotFound {
        /// The directory.
        path: PathBuf,
        /// What it holds instead.
        problem: String,
    },
    /// The table directory failed the reader's checks. The reader's message names the file, and
    /// holds its cause, so it is shown rather than chained.
    #[error("{reader}")]
    Read {
        /// The table directory.
        path: PathBuf,
        /// The reader's error.
        reader: graspmap_table::ReadError,
    },
    /// A Parquet file could not be decoded.
    #[error("{}: {message}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The table does not fit the robot or the query's needs.
    #[error("{}: {problem}", path.display())]
    Unsupported {
        /// The table directory.
        path: PathBuf,
        /// What does not fit.
        problem: String,
    },
}

/// The table and the robot do not belong together, or an option is invalid.
#[derive(Debug, thiserror::Error)]
pub(crate) enum PlanError {
    /// The table was made for another robot.
    #[error("table {} was generated for robot {table_robot:?}, not {robot:?}", table.display())]
    WrongRobot {
        /// The table directory.
        table: PathBuf,
        /// `graspmap.robot` of the table.
        table_robot: String,
        /// The robot's name.
        robot: String,
    },
    /// The table's joints do not match the arm model.
    #[cfg_attr(not(feature = "kinematics"), allow(dead_code))]
    #[error("table {} has {table_dof} joints, the arm model {model_dof}", table.display())]
    WrongDof {
        /// The table directory.
        table: PathBuf,
        /// Joints in the table.
        table_dof: usize,
        /// Joints of the model.
        model_dof: usize,
    },
    /// The table was built from other robot files than the robot directory's.
    #[cfg_attr(not(feature = "kinematics"), allow(dead_code))]
    #[error(
        "table {} is stale: it was built from a {file} with sha256 {table_sha256}, the robot directory's has {robot_sha256}: rebuild the table",
        table.display()
    )]
    Stale {
        /// The table directory.
        table: PathBuf,
        /// `URDF` or `robot.toml`.
        file: &'static str,
        /// The digest the table's metadata holds.
        table_sha256: String,
        /// The digest of the robot directory's file.
        robot_sha256: String,
    },
    /// The table was built from other collision meshes or another SRDF than the robot's
    /// (`graspmap.robot_files`, format 2.0).
    #[cfg_attr(not(feature = "kinematics"), allow(dead_code))]
    #[error(
        "table {} is stale: its robot files (collision meshes, SRDF) differ from the robot directory's, first at {path}: rebuild the table",
        table.display()
    )]
    StaleFiles {
        /// The table directory.
        table: PathBuf,
        /// The first file that differs, as written (the URDF's path or the SRDF's).
        path: String,
    },
    /// An option out of range.
    #[error("option {option}: {problem}")]
    Option {
        /// The option.
        option: &'static str,
        /// What is wrong.
        problem: String,
    },
}
