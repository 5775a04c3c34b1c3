#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod atomic;
pub mod beta;
pub mod codec;
pub mod grid;
mod json;
pub mod layout;
pub mod manifest;
pub mod meta;
pub mod orient;
pub mod read;
pub mod rotation;
pub mod rows;
pub mod sampling;
pub mod schema;
pub mod table_id;
pub mod version;
pub mod write;

pub use grid::{Node, NodeGrid};
pub use layout::{LayoutError, Listing, PartFile, Shard, ShardError, scan_dir};
pub use manifest::{
    JointInfo, JointKind, Manifest, ManifestError, RobotSource, RunInfo, finalize_sharded,
    merge_manifests,
};
pub use meta::{Identity, MetaError, RobotFile, RobotFileRole, RunInputs, TableMeta};
pub use orient::{OrientationScheme, target_rotation};
pub use read::{GraspColumns, JointColumn, ReadError, TableReader};
pub use rotation::Quat;
pub use rows::{BetaRangeRow, GraspRow, NodeRow, Status, strategy};
pub use sampling::{Pose, Sampling, SamplingError};
pub use schema::{FileKind, SchemaError};
pub use table_id::{sha256_hex, table_id};
pub use version::{FormatVersion, VersionError};
pub use write::{TableWriter, WriteError, WriterOptions};
