//! Integration tests of graspmap-kinematics against independent truths.

#[allow(unsafe_code)] // a counting global allocator
mod alloc;
mod analytic;
mod common;
mod fk;
mod global;
mod jacobian;
mod loading;
mod meshes;
mod reach;
mod self_motion;
mod solver;
mod tree;
mod wrist;
mod wrist_map;

#[global_allocator]
static COUNTING: alloc::Counting = alloc::Counting;
