//! The former home of the planner's types, kept so that code written against it still builds.
//! Use the crate root (or [`crate::planner`]) instead; this module goes in the next release.

#![allow(deprecated)]

/// Moved to [`crate::Planner`].
#[deprecated(note = "use graspmap_query::Planner")]
pub type Planner<'a> = crate::planner::Planner<'a>;

/// Moved to [`crate::QueryOptions`].
#[deprecated(note = "use graspmap_query::QueryOptions")]
pub type QueryOptions = crate::planner::QueryOptions;

/// Moved to [`crate::Weights`].
#[deprecated(note = "use graspmap_query::Weights")]
pub type Weights = crate::planner::Weights;

/// Replaced by the crate's one error, [`crate::Error`] (what was a variant is now its
/// [`kind`](crate::Error::kind)).
#[deprecated(note = "use graspmap_query::Error")]
pub type PlanError = crate::error::Error;
