#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod bvh;
pub mod collide;
pub mod decompose;
pub mod distance;
mod gjk;
pub mod hull;
pub mod mesh;
pub mod rng;
pub mod shape;
pub mod spatial;
pub mod xml;

pub use bvh::{MeshBvh, collider_mesh_within, meshes_within};
pub use collide::{
    box_within, hull_pair_within, hulls_surely_within, primitives_within, shape_distance,
    shapes_within, support_distance,
};
pub use decompose::{DecomposeOptions, decompose};
pub use hull::{ConvexHull, outline_2d};
pub use mesh::{MeshError, MeshFormat, TriMesh};
pub use shape::{Collider, Geometry, HULL_SLACK};
pub use spatial::Pose;
