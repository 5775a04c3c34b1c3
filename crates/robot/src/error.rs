//! Why a robot directory cannot be used.

use std::path::PathBuf;

/// A `robot.toml` or robot directory that cannot be used. Every variant names the file and the
/// field or element.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// A file could not be read.
    #[error("cannot read `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax, an unknown or missing field, or a value of the wrong type.
    #[error("{}: {message}", path.display())]
    Toml {
        /// The file.
        path: PathBuf,
        /// The parser's message (it names the field and the line).
        message: String,
    },
    /// A field has a value of the right type that is not allowed.
    #[error("{}: field `{field}`: {message}", path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// The field, dotted (e.g. `mobile.footprint`, `presets.fine.grid.r_step`).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The SRDF named by `srdf` cannot be read (the error names the file).
    #[cfg(feature = "kinematics")]
    #[error(transparent)]
    Srdf(#[from] graspmap_kinematics::SrdfError),
    /// The URDF named by the file cannot be turned into the chain.
    #[cfg(feature = "kinematics")]
    #[error("{}: {source}", path.display())]
    Urdf {
        /// The URDF file.
        path: PathBuf,
        /// What is wrong with it.
        source: graspmap_kinematics::UrdfError,
    },
}

impl RobotError {
    /// The file at fault: `robot.toml`, the URDF, the SRDF, or a file they name.
    pub fn path(&self) -> Option<&std::path::Path> {
        match self {
            RobotError::Io { path, .. }
            | RobotError::Toml { path, .. }
            | RobotError::Field { path, .. } => Some(path),
            #[cfg(feature = "kinematics")]
            RobotError::Urdf { path, .. } => Some(path),
            #[cfg(feature = "kinematics")]
            RobotError::Srdf(e) => e.path(),
        }
    }

    /// The dotted field at fault, for [`RobotError::Field`].
    pub fn field(&self) -> Option<&str> {
        match self {
            RobotError::Field { field, .. } => Some(field),
            _ => None,
        }
    }
}
