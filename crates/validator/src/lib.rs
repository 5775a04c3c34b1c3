#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod bits;
mod checks;
pub mod coverage;
mod error;
pub mod findings;
pub mod fnr;
mod options;
pub mod plot;
mod progress;
pub mod report;
pub mod rng;
mod scan;
pub mod stats;
mod validate;
mod verdict;
pub mod view;

pub use checks::fk::{MANIPULABILITY_RTOL, TOLERANCE_SLACK};
pub use checks::rows::LIMIT_SLACK;
pub use error::Error;
pub use findings::{Issue, IssueKind, IssueSummary};
pub use graspmap_robot::table_view::TableViewOptions;
pub use options::{EstimatorChoice, Options};
pub use plot::write_figures;
pub use progress::{NoProgress, Progress};
pub use report::{CheckStatus, Report, Verdict};
pub use validate::{validate, validate_with_robot};
pub use view::table_view;
