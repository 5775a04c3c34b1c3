#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod error;
pub mod geometry;
pub mod index;
pub mod path;
pub mod plan;
pub mod robot;
pub mod scene;
pub mod search;

pub use error::{IndexError, RobotError, SceneError};
pub use geometry::BasePose;
pub use index::{Lookup, LookupTolerance, Symmetry, TableIndex};
pub use plan::{Alternative, Mode, Phase, Placement, Plan, Reason, Score, Stats};
pub use robot::MobileRobot;
pub use scene::{Grasp, GraspSet, Object, Obstacle, ObstacleShape, Scene};
pub use search::{PlanError, Planner, QueryOptions, Weights};
