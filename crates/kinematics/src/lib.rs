#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod algorithm;
pub mod analytic;
pub mod collision;
mod data;
mod dls;
pub mod exact;
pub mod global;
pub mod ik;
mod model;
pub mod newton;
pub mod pairs;
mod reach;
pub mod resolve;
pub mod rmrc;
pub mod sample;
mod self_motion;
pub mod srdf;
mod trig;
mod urdf;
mod wrist;
mod wrist_map;

// The geometry below the chain, from `graspmap-geometry`, under the paths
// this crate has always given it.
pub use graspmap_geometry::{decompose, hull, mesh, spatial};

pub use algorithm::{
    Frame, JacobianView, forward_kinematics, jacobian, jacobian_in, link_placement, manipulability,
    manipulability_gradient, tip_placement,
};
pub use analytic::{AnalyticIk, Family, NotAnalytic};
pub use collision::{
    BoxObstacle, Contact, ConvexObstacle, Geometry, Shape, check_collisions,
    check_convex_obstacles, check_floor, check_floor_at_tcp, check_obstacles, check_self,
    check_self_at_tcp, shape_distance,
};
pub use data::{Data, JointVec};
pub use decompose::DecomposeOptions;
pub use exact::{check_floor_exact, check_self_exact};
pub use hull::ConvexHull;
pub use ik::{LmOptions, levenberg_marquardt};
pub use mesh::{MeshError, MeshFormat, TriMesh};
pub use model::{CollisionMesh, Joint, JointKind, Link, MAX_DOF, Model};
pub use pairs::always_in_contact;
pub use reach::{ReachBounds, WristCircle};
pub use resolve::{PackageResolver, ResolveError};
pub use rmrc::{Outcome, RmrcOptions, RmrcStart, Stop, maximize_manipulability, rmrc, rmrc_from};
pub use self_motion::{SelfMotion, SelfMotionOptions, SelfMotionWalk};
pub use spatial::Pose;
pub use srdf::{DisabledPair, GroupState, Srdf, SrdfError, VirtualJoint, write_srdf};
pub use urdf::{
    ChainSpec, Decompose, MeshOptions, PLANAR_TRAVEL, PlanarBase, TreeJoint, UrdfError, UrdfTree,
    Warning,
};
pub use wrist::{SphericalWrist, WristOptions, WristReach};
pub use wrist_map::{MapResolution, WristMap};
