#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod algorithm;
pub mod analytic;
pub mod collision;
mod data;
pub mod global;
pub mod ik;
mod model;
pub mod newton;
mod reach;
pub mod rmrc;
pub mod robot;
pub mod sample;
pub mod spatial;
mod trig;

pub use algorithm::{
    Frame, JacobianView, forward_kinematics, jacobian, jacobian_in, link_placement, manipulability,
    manipulability_gradient, tip_placement,
};
pub use analytic::{AnalyticIk, Family, NotAnalytic};
pub use collision::{
    BoxObstacle, Contact, Geometry, Shape, check_collisions, check_floor, check_floor_at_tcp,
    check_obstacles, check_self, check_self_at_tcp,
};
pub use data::{Data, JointVec};
pub use ik::{LmOptions, levenberg_marquardt};
pub use model::{ChainSpec, Joint, JointKind, Link, MAX_DOF, Model, UrdfError, Warning};
pub use reach::{ReachBounds, WristCircle};
pub use rmrc::{Outcome, RmrcOptions, RmrcStart, Stop, maximize_manipulability, rmrc, rmrc_from};
pub use robot::{MobileBase, Robot, RobotConfig, RobotError};
pub use spatial::Pose;
