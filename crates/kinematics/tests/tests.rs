//! Integration tests of graspmap-kinematics against independent truths.

mod common;
mod fk;
mod jacobian;
mod loading;
mod solver;
