#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod config;
mod error;
#[cfg(feature = "kinematics")]
mod home;
#[cfg(feature = "kinematics")]
pub mod looks;
#[cfg(feature = "kinematics")]
mod mobile;
mod polygon;
#[cfg(feature = "kinematics")]
mod robot;
#[cfg(feature = "kinematics")]
pub mod table_view;

pub use config::{
    ArmConfig, CollisionConfig, DEFAULT_ARM, DecomposeSetting, GripperBox, GripperConfig,
    MobileConfig, RADIUS_SIDES, RobotConfig, RobotDescription, UnknownSrdfLinks, XyzRpy,
    circumscribed_polygon,
};
pub use error::RobotError;
#[cfg(feature = "kinematics")]
pub use home::{
    CANDIDATES_PER_BOX, HOME_SCORE_TARGETS, HOME_SEARCH_SAMPLES, HOME_SEARCH_SEED, HomeChoice,
    HomeSource, choose_home, describe_contact, into_limits,
};
#[cfg(feature = "kinematics")]
pub use mobile::{
    DEFAULT_PARENT_FRAME, DEFAULT_VIRTUAL_JOINT, FOOTPRINT_DIRECTIONS, FootprintSource, MobileBase,
    Torso,
};
pub use polygon::convex_ccw;
#[cfg(feature = "kinematics")]
pub use robot::{AUTO_DISABLE_SAMPLES, AUTO_DISABLE_SEED, Robot};
