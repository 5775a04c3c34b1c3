//! Integration tests of graspmap-robot: robot directories read through the public API.

mod home;
mod loading;
mod mobile;
