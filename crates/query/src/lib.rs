#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod error;
mod geometry;
pub mod index;
mod lattice;
pub mod map;
pub mod options;
mod path;
pub mod plan;
pub mod planner;
pub mod robot;
pub mod scene;
pub mod search;
pub mod survey;
#[cfg(feature = "kinematics")]
pub mod view;

#[cfg(feature = "kinematics")]
mod body;
mod candidates;
mod checks;
mod context;
mod drive;
mod modes;
mod rank;
mod report;
mod tally;
mod task;
#[cfg(all(test, feature = "kinematics"))]
mod testing;
#[cfg(feature = "kinematics")]
mod tolerance;
#[cfg(feature = "kinematics")]
mod whole_body;

pub use error::{Error, ErrorKind};
pub use geometry::{BasePose, Obb};
pub use index::{Lookup, LookupTolerance, Symmetry, TableIndex, TableInfo, find_table};
pub use plan::{
    Alternative, Clearance, Clearances, JointNames, Mode, Phase, Placement, Plan, Reason, Score,
    Stats, ToleranceReport, WholeBody, WholeBodyStop,
};
pub use planner::{BaseTolerance, Planner, QueryOptions, Weights, plan_with_arms};
pub use robot::{FootprintSource, MobileRobot, TorsoLift};
pub use scene::{
    Grasp, GraspSet, MeshObstacle, Object, Obstacle, ObstacleShape, RankBy, Scene, SceneSafety,
};
pub use survey::{Surveyed, Verdict};
