//! [`SamplingError`]: why sampling settings are invalid, below the grid and the orientation
//! schemes that check them.

/// Why sampling settings are invalid (spec §2.4). Every variant names the field, as a dotted path
/// from the [`Sampling`](crate::Sampling) root (`grid.r_step`), and carries the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SamplingError {
    /// A number is NaN or infinite.
    #[error("{field} = {value} is not a finite number")]
    NotFinite {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A step is zero or negative.
    #[error("{field} = {value} must be positive")]
    NonPositiveStep {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A range is empty: its minimum exceeds its maximum (for the half-open pan range, equals it).
    #[error("{min_field} = {min} is above {max_field} = {max}: the range is empty")]
    EmptyRange {
        /// The field of the lower end.
        min_field: &'static str,
        /// The lower end.
        min: f64,
        /// The field of the upper end.
        max_field: &'static str,
        /// The upper end.
        max: f64,
    },
    /// A value is outside the range the spec allows.
    #[error("{field} = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A count is zero.
    #[error("{field} must be at least 1")]
    ZeroCount {
        /// The field.
        field: &'static str,
    },
    /// The settings make more nodes or orientations than `u32` ids can number.
    #[error(
        "the settings make {count} {what}, more than the {max} that u32 ids allow; use larger steps"
    )]
    TooMany {
        /// `"nodes"` or `"orientations"`.
        what: &'static str,
        /// The count the settings make.
        count: u64,
        /// The largest count allowed.
        max: u64,
    },
}

impl SamplingError {
    /// The field at fault (for [`SamplingError::EmptyRange`], the lower end; for
    /// [`SamplingError::TooMany`], `grid` or `orientations`).
    pub fn field(&self) -> &'static str {
        match self {
            SamplingError::NotFinite { field, .. }
            | SamplingError::NonPositiveStep { field, .. }
            | SamplingError::OutOfRange { field, .. }
            | SamplingError::ZeroCount { field } => field,
            SamplingError::EmptyRange { min_field, .. } => min_field,
            SamplingError::TooMany { what, .. } => {
                if *what == "nodes" {
                    "grid"
                } else {
                    "orientations"
                }
            }
        }
    }
}
