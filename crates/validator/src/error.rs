//! Why a validation could not be carried out.
//!
//! A table that is *wrong* is not an error: [`validate`](crate::validate) returns a
//! [`Report`](crate::Report) that says so (verdict `invalid`, `stale` or `unreadable`). An
//! [`Error`] means the run itself could not happen: the table directory cannot be opened as a
//! table at all, the robot directory is unreadable, the settings are out of range, or a figure
//! cannot be written.

use std::path::PathBuf;

use graspmap_robot::RobotError;
use graspmap_table::ReadError;

/// Why a validation run could not be carried out.
///
/// A table that is *wrong* is not an error: [`validate`](crate::validate) returns a
/// [`Report`](crate::Report) whose verdict says so (`invalid`, `stale`, `unreadable`). An `Error`
/// means the run itself could not happen; only [`Error::Open`] says something about the table
/// (it cannot be opened at all, so it is unreadable).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The table cannot be opened: an incomplete layout (a missing shard part), a part present
    /// twice, an unknown format major version, a file that is not Parquet (truncated), a schema
    /// that differs from the spec, files of different tables. The table counts as unreadable
    /// (exit code 2).
    #[error("cannot open the table in {}", dir.display())]
    Open {
        /// The table directory.
        dir: PathBuf,
        /// What the reader refused.
        #[source]
        source: ReadError,
    },
    /// The robot directory cannot be loaded.
    #[error("cannot load the robot directory {}", dir.display())]
    Robot {
        /// The robot directory.
        dir: PathBuf,
        /// Why loading failed.
        #[source]
        source: RobotError,
    },
    /// A setting is out of range or needs another one.
    #[error("invalid setting {setting}: {reason}")]
    Options {
        /// The setting, as the field name of [`Options`](crate::Options).
        setting: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A 3D view cannot be made or written (a row that does not decode while it is read, an
    /// I/O error).
    #[error("cannot write the 3D view {}: {reason}", path.display())]
    View {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// A figure cannot be drawn or written.
    #[error("cannot write the figure {}: {reason}", path.display())]
    Plot {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

impl Error {
    /// Whether this error means the table itself is unreadable (as opposed to a problem with the
    /// robot, the settings or the output).
    pub fn is_unreadable_table(&self) -> bool {
        matches!(self, Error::Open { .. })
    }

    /// Whether this error is about the run's input — the table (unreadable), the robot
    /// directory (does not load) or a setting — rather than a failure while running (a figure
    /// that cannot be written). `table-validate` exits 2 for bad input and 3 otherwise.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Error::Open { .. } | Error::Robot { .. } | Error::Options { .. }
        )
    }
}
