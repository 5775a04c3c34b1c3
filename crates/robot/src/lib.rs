#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod config;
mod error;
mod polygon;
#[cfg(feature = "kinematics")]
mod robot;

pub use config::{
    CollisionConfig, DecomposeSetting, GripperBox, GripperConfig, MobileConfig, RobotConfig,
    RobotDescription, XyzRpy,
};
pub use error::RobotError;
pub use polygon::convex_ccw;
#[cfg(feature = "kinematics")]
pub use robot::{AUTO_DISABLE_SAMPLES, AUTO_DISABLE_SEED, MobileBase, Robot};
