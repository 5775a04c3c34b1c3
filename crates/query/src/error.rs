//! Typed errors. Each names the file and the field or element at fault.

use std::path::PathBuf;

fn shown(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => p.display().to_string(),
        None => "<scene>".to_string(),
    }
}

/// A scene that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{}: cannot read the scene: {source}", path.display())]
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
pub enum RobotError {
    /// The robot directory cannot be read, or `robot.toml` or the URDF fails its checks.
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
pub enum IndexError {
    /// The table directory failed the reader's checks.
    #[error(transparent)]
    Read(#[from] graspmap_table::ReadError),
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
