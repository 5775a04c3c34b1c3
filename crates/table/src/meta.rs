//! The key-value metadata of every Parquet file (spec §6).
//!
//! [`TableMeta`] holds the values of the `graspmap.*` keys; [`TableMeta::new`] derives the digests
//! and the table id from the raw inputs of a run, [`TableMeta::to_key_values`] and
//! [`TableMeta::from_key_values`] convert to and from the footer's pairs. Version 1.x files carry
//! the keys of [`keys::V1`]; version 2.x files add `graspmap.robot_files`, the digests of the
//! robot's other files ([`RobotFile`]).

use std::collections::HashMap;

use crate::layout::{Shard, ShardError};
use crate::sampling::{Sampling, SamplingError};
pub use crate::table_id::{RobotFile, RobotFileRole, canonical_robot_files, robot_files_json};
use crate::table_id::{TableIdInputs, sha256_hex, table_id};
use crate::version::{FormatVersion, VersionError};

/// The metadata keys of spec §6.
pub mod keys {
    /// Format version, `"2.1"`.
    pub const FORMAT_VERSION: &str = "graspmap.format_version";
    /// Robot name.
    pub const ROBOT: &str = "graspmap.robot";
    /// Hex SHA-256 of the URDF bytes.
    pub const URDF_SHA256: &str = "graspmap.urdf_sha256";
    /// Hex SHA-256 of the `robot.toml` bytes.
    pub const ROBOT_TOML_SHA256: &str = "graspmap.robot_toml_sha256";
    /// Generator name and version.
    pub const GENERATOR_VERSION: &str = "graspmap.generator_version";
    /// Table id.
    pub const TABLE_ID: &str = "graspmap.table_id";
    /// Canonical JSON of the sampling settings.
    pub const SAMPLING: &str = "graspmap.sampling";
    /// Canonical JSON of the solver settings.
    pub const SOLVER: &str = "graspmap.solver";
    /// JSON array of joint names, in `q` order.
    pub const JOINT_NAMES: &str = "graspmap.joint_names";
    /// The run's shard, `"K/N"`.
    pub const SHARD: &str = "graspmap.shard";
    /// Canonical JSON array of the robot's other files (since 2.0).
    pub const ROBOT_FILES: &str = "graspmap.robot_files";
    /// The keys of version 1.x files, in the order of spec §6.
    pub const V1: [&str; 10] = [
        FORMAT_VERSION,
        ROBOT,
        URDF_SHA256,
        ROBOT_TOML_SHA256,
        GENERATOR_VERSION,
        TABLE_ID,
        SAMPLING,
        SOLVER,
        JOINT_NAMES,
        SHARD,
    ];
    /// All keys of the current version (2.x), in the order of spec §6.
    pub const ALL: [&str; 11] = [
        FORMAT_VERSION,
        ROBOT,
        URDF_SHA256,
        ROBOT_TOML_SHA256,
        GENERATOR_VERSION,
        TABLE_ID,
        SAMPLING,
        SOLVER,
        JOINT_NAMES,
        SHARD,
        ROBOT_FILES,
    ];

    /// The keys files of `version` carry.
    pub fn of(version: crate::FormatVersion) -> &'static [&'static str] {
        if version.major >= 2 { &ALL } else { &V1 }
    }
}

/// The `graspmap.*` metadata of a run (spec §6); the same in each of the run's files.
#[derive(Clone, Debug, PartialEq)]
pub struct TableMeta {
    /// Format version of the files.
    pub format_version: FormatVersion,
    /// Robot name.
    pub robot: String,
    /// Lowercase hex SHA-256 of the URDF bytes.
    pub urdf_sha256: String,
    /// Lowercase hex SHA-256 of the `robot.toml` bytes.
    pub robot_toml_sha256: String,
    /// Generator name and version, e.g. `table-gen 0.1.0`.
    pub generator_version: String,
    /// Table id (spec §9).
    pub table_id: String,
    /// Sampling settings.
    pub sampling: Sampling,
    /// Solver settings, opaque JSON.
    pub solver: serde_json::Value,
    /// Joint names in `q` order; their count is `n_joints`.
    pub joint_names: Vec<String>,
    /// The run's shard.
    pub shard: Shard,
    /// The robot's other files, in canonical order (spec §6; empty in version 1.x files).
    pub robot_files: Vec<RobotFile>,
}

/// The raw inputs of a run, from which [`TableMeta::new`] derives digests and the table id.
#[derive(Clone, Debug)]
pub struct RunInputs<'a> {
    /// Robot name.
    pub robot: &'a str,
    /// URDF file bytes.
    pub urdf: &'a [u8],
    /// `robot.toml` file bytes.
    pub robot_toml: &'a [u8],
    /// Generator name and version, e.g. `concat!("table-gen ", env!("CARGO_PKG_VERSION"))`.
    pub generator_version: &'a str,
    /// Sampling settings.
    pub sampling: Sampling,
    /// Solver settings, opaque JSON.
    pub solver: serde_json::Value,
    /// Joint names in `q` order.
    pub joint_names: Vec<String>,
    /// The run's shard (`Shard::UNSHARDED` for a whole table).
    pub shard: Shard,
    /// The robot's other files with their digests (collision meshes, SRDF), any order.
    pub robot_files: Vec<RobotFile>,
}

/// The fields that say which table a file or a manifest belongs to (spec §8, §9): every file's
/// metadata and every part's manifest of one table agree on them. [`TableMeta::identity`] and
/// [`Manifest::identity`](crate::Manifest::identity) give them, and [`Identity::differences`]
/// is the one comparison the shard merge and the validator run.
///
/// ```
/// # let meta = graspmap_table::TableMeta::new(graspmap_table::RunInputs {
/// #     robot: "arm", urdf: b"<robot/>", robot_toml: b"", generator_version: "table-gen 0",
/// #     sampling: serde_json::from_str(r#"{"grid": {"r_min": 0.2, "r_max": 0.4, "r_step": 0.1,
/// #         "pan_step_deg": 90, "tilt_min_deg": 0, "tilt_max_deg": 0, "tilt_step_deg": 10}}"#).unwrap(),
/// #     solver: serde_json::json!({}), joint_names: vec!["j1".into()],
/// #     shard: graspmap_table::Shard::UNSHARDED, robot_files: Vec::new(),
/// # }).unwrap();
/// let mut other = meta.clone();
/// assert!(meta.identity().differences(&other.identity()).is_empty());
/// other.robot_toml_sha256 = "0".repeat(64);
/// assert_eq!(meta.identity().differences(&other.identity()), ["robot_toml_sha256"]);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Identity<'a> {
    /// Format version.
    pub format_version: FormatVersion,
    /// Table id.
    pub table_id: &'a str,
    /// Robot name.
    pub robot: &'a str,
    /// SHA-256 of the URDF.
    pub urdf_sha256: &'a str,
    /// SHA-256 of `robot.toml`.
    pub robot_toml_sha256: &'a str,
    /// Generator name and version.
    pub generator_version: &'a str,
    /// Sampling settings.
    pub sampling: &'a Sampling,
    /// Solver settings.
    pub solver: &'a serde_json::Value,
    /// Joint names in `q` order.
    pub joint_names: Vec<&'a str>,
    /// The robot's other files.
    pub robot_files: &'a [RobotFile],
}

impl Identity<'_> {
    /// The names of the fields (as the manifest spells them) in which `self` and `other`
    /// differ, in the manifest's order; empty when they name the same table.
    pub fn differences(&self, other: &Identity<'_>) -> Vec<&'static str> {
        [
            (
                "format_version",
                self.format_version != other.format_version,
            ),
            ("table_id", self.table_id != other.table_id),
            ("robot", self.robot != other.robot),
            ("urdf_sha256", self.urdf_sha256 != other.urdf_sha256),
            (
                "robot_toml_sha256",
                self.robot_toml_sha256 != other.robot_toml_sha256,
            ),
            (
                "generator_version",
                self.generator_version != other.generator_version,
            ),
            ("sampling", self.sampling != other.sampling),
            ("solver", self.solver != other.solver),
            ("joints", self.joint_names != other.joint_names),
            ("robot_files", self.robot_files != other.robot_files),
        ]
        .into_iter()
        .filter_map(|(field, differs)| differs.then_some(field))
        .collect()
    }
}

impl TableMeta {
    /// The fields that say which table the file belongs to.
    pub fn identity(&self) -> Identity<'_> {
        Identity {
            format_version: self.format_version,
            table_id: &self.table_id,
            robot: &self.robot,
            urdf_sha256: &self.urdf_sha256,
            robot_toml_sha256: &self.robot_toml_sha256,
            generator_version: &self.generator_version,
            sampling: &self.sampling,
            solver: &self.solver,
            joint_names: self.joint_names.iter().map(String::as_str).collect(),
            robot_files: &self.robot_files,
        }
    }

    /// The metadata of a run of the current format version: hashes the URDF and `robot.toml`
    /// bytes and derives the table id (spec §9).
    ///
    /// # Errors
    ///
    /// [`MetaError::Sampling`] when the sampling settings are invalid, [`MetaError::Malformed`] for
    /// an empty robot name or joint list.
    pub fn new(inputs: RunInputs<'_>) -> Result<TableMeta, MetaError> {
        inputs.sampling.validate().map_err(MetaError::Sampling)?;
        if inputs.robot.is_empty() {
            return Err(MetaError::Malformed {
                key: keys::ROBOT,
                value: String::new(),
                reason: "the robot name is empty".into(),
            });
        }
        if inputs.joint_names.is_empty() {
            return Err(MetaError::Malformed {
                key: keys::JOINT_NAMES,
                value: "[]".into(),
                reason: "a table needs at least one joint".into(),
            });
        }
        let urdf_sha256 = sha256_hex(inputs.urdf);
        let robot_toml_sha256 = sha256_hex(inputs.robot_toml);
        let format_version = FormatVersion::CURRENT;
        let robot_files = canonical_robot_files(&inputs.robot_files);
        let id = table_id(&TableIdInputs {
            format_version,
            urdf_sha256: &urdf_sha256,
            robot_toml_sha256: &robot_toml_sha256,
            sampling: &inputs.sampling,
            solver: &inputs.solver,
            generator_version: inputs.generator_version,
            robot_files: &robot_files,
        });
        Ok(TableMeta {
            format_version,
            robot: inputs.robot.to_owned(),
            urdf_sha256,
            robot_toml_sha256,
            generator_version: inputs.generator_version.to_owned(),
            table_id: id,
            sampling: inputs.sampling,
            solver: inputs.solver,
            joint_names: inputs.joint_names,
            shard: inputs.shard,
            robot_files,
        })
    }

    /// Number of joints, the length of `q`.
    pub fn n_joints(&self) -> usize {
        self.joint_names.len()
    }

    /// The table id recomputed from the other fields (spec §9); equal to `table_id` for
    /// consistent metadata.
    pub fn expected_table_id(&self) -> String {
        table_id(&TableIdInputs {
            format_version: self.format_version,
            urdf_sha256: &self.urdf_sha256,
            robot_toml_sha256: &self.robot_toml_sha256,
            sampling: &self.sampling,
            solver: &self.solver,
            generator_version: &self.generator_version,
            robot_files: &self.robot_files,
        })
    }

    /// The key-value pairs of spec §6 for this metadata's format version, in the spec's order.
    pub fn to_key_values(&self) -> Vec<(String, String)> {
        let names = serde_json::Value::from(self.joint_names.clone());
        let values = [
            self.format_version.to_string(),
            self.robot.clone(),
            self.urdf_sha256.clone(),
            self.robot_toml_sha256.clone(),
            self.generator_version.clone(),
            self.table_id.clone(),
            self.sampling.canonical_json(),
            crate::json::canonical_json(&self.solver),
            crate::json::canonical_json(&names),
            self.shard.to_string(),
            robot_files_json(&self.robot_files),
        ];
        keys::of(self.format_version)
            .iter()
            .zip(values)
            .map(|(k, v)| ((*k).to_owned(), v))
            .collect()
    }

    /// Parses the `graspmap.*` pairs (other keys are ignored, spec §6). The format version is
    /// parsed and checked first, so a file of an unknown major version reports that rather than
    /// a missing key.
    ///
    /// # Errors
    ///
    /// [`MetaError::Version`] for an unknown major version, [`MetaError::Missing`] or
    /// [`MetaError::Malformed`] naming the key.
    pub fn from_key_values(kv: &HashMap<String, String>) -> Result<TableMeta, MetaError> {
        let get = |key: &'static str| kv.get(key).ok_or(MetaError::Missing { key });
        let format_version: FormatVersion = get(keys::FORMAT_VERSION)?
            .parse()
            .map_err(MetaError::Version)?;
        format_version
            .check_readable()
            .map_err(MetaError::Version)?;
        let json = |key: &'static str| -> Result<serde_json::Value, MetaError> {
            let raw = get(key)?;
            serde_json::from_str(raw).map_err(|e| MetaError::Malformed {
                key,
                value: raw.clone(),
                reason: e.to_string(),
            })
        };
        let sampling_raw = get(keys::SAMPLING)?;
        let sampling: Sampling =
            serde_json::from_str(sampling_raw).map_err(|e| MetaError::Malformed {
                key: keys::SAMPLING,
                value: sampling_raw.clone(),
                reason: e.to_string(),
            })?;
        let names_raw = get(keys::JOINT_NAMES)?;
        let joint_names: Vec<String> =
            serde_json::from_str(names_raw).map_err(|e| MetaError::Malformed {
                key: keys::JOINT_NAMES,
                value: names_raw.clone(),
                reason: e.to_string(),
            })?;
        let shard_raw = get(keys::SHARD)?;
        let shard: Shard = shard_raw
            .parse()
            .map_err(|e: ShardError| MetaError::Malformed {
                key: keys::SHARD,
                value: shard_raw.clone(),
                reason: e.to_string(),
            })?;
        let robot_files = if format_version.major >= 2 {
            let raw = get(keys::ROBOT_FILES)?;
            let files: Vec<RobotFile> =
                serde_json::from_str(raw).map_err(|e| MetaError::Malformed {
                    key: keys::ROBOT_FILES,
                    value: raw.clone(),
                    reason: e.to_string(),
                })?;
            if files != canonical_robot_files(&files) {
                return Err(MetaError::Malformed {
                    key: keys::ROBOT_FILES,
                    value: raw.clone(),
                    reason: "not in canonical order (by role, then path, no repeats)".into(),
                });
            }
            files
        } else {
            Vec::new()
        };
        Ok(TableMeta {
            format_version,
            robot: get(keys::ROBOT)?.clone(),
            urdf_sha256: get(keys::URDF_SHA256)?.clone(),
            robot_toml_sha256: get(keys::ROBOT_TOML_SHA256)?.clone(),
            generator_version: get(keys::GENERATOR_VERSION)?.clone(),
            table_id: get(keys::TABLE_ID)?.clone(),
            sampling,
            solver: json(keys::SOLVER)?,
            joint_names,
            shard,
            robot_files,
        })
    }

    /// Whether two files belong to the same table: every field equal except `shard`.
    pub fn same_table(&self, other: &TableMeta) -> bool {
        TableMeta {
            shard: other.shard,
            ..self.clone()
        } == *other
    }
}

/// Why a file's key-value metadata is unusable (spec §6).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MetaError {
    /// A required key is absent.
    #[error("metadata key {key} is missing")]
    Missing {
        /// The key.
        key: &'static str,
    },
    /// A value does not parse.
    #[error("metadata key {key} has malformed value {value:?}: {reason}")]
    Malformed {
        /// The key.
        key: &'static str,
        /// The value as found.
        value: String,
        /// What is wrong.
        reason: String,
    },
    /// The format version is malformed or of an unknown major version.
    #[error(transparent)]
    Version(VersionError),
    /// The sampling settings are invalid.
    #[error("invalid sampling settings: {0}")]
    Sampling(SamplingError),
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sampling::tests::example_sampling;

    pub(crate) fn example_meta(sampling: Sampling, shard: Shard) -> TableMeta {
        TableMeta::new(RunInputs {
            robot: "fara_as2",
            urdf: b"<robot name='fara_as2'/>",
            robot_toml: b"name = 'fara_as2'",
            generator_version: "table-gen 0.1.0",
            sampling,
            solver: serde_json::json!({"max_steps": 400, "step": 0.01}),
            joint_names: (1..=6).map(|j| format!("j{j}")).collect(),
            shard,
            robot_files: vec![
                RobotFile::new(RobotFileRole::Srdf, "fara.srdf", b"<robot/>"),
                RobotFile::new(RobotFileRole::Mesh, "package://fara/base.stl", b"solid"),
            ],
        })
        .unwrap()
    }

    #[test]
    fn key_values_round_trip() {
        let meta = example_meta(example_sampling(), Shard::new(2, 3).unwrap());
        assert_eq!(meta.expected_table_id(), meta.table_id);
        let kv: HashMap<String, String> = meta.to_key_values().into_iter().collect();
        assert_eq!(kv.len(), 11);
        assert_eq!(kv[keys::SHARD], "2/3");
        // Canonical order: meshes before the SRDF, keys sorted.
        assert!(
            kv[keys::ROBOT_FILES]
                .starts_with(r#"[{"path":"package://fara/base.stl","role":"mesh","sha256":""#),
            "{}",
            kv[keys::ROBOT_FILES]
        );
        assert_eq!(kv[keys::JOINT_NAMES], r#"["j1","j2","j3","j4","j5","j6"]"#);
        assert_eq!(kv[keys::SOLVER], r#"{"max_steps":400,"step":0.01}"#);
        assert_eq!(kv[keys::FORMAT_VERSION], "2.1");
        assert_eq!(TableMeta::from_key_values(&kv).unwrap(), meta);
    }

    #[test]
    fn version_1_metadata_has_no_robot_files_and_keeps_its_keys() {
        let mut meta = example_meta(example_sampling(), Shard::UNSHARDED);
        meta.format_version = FormatVersion::V1_0;
        meta.robot_files.clear();
        meta.table_id = meta.expected_table_id();
        let kv: HashMap<String, String> = meta.to_key_values().into_iter().collect();
        assert_eq!(kv.len(), 10);
        assert!(!kv.contains_key(keys::ROBOT_FILES));
        assert_eq!(TableMeta::from_key_values(&kv).unwrap(), meta);
        // A 2.0 file must have the key.
        let mut v2 = kv.clone();
        v2.insert(keys::FORMAT_VERSION.into(), "2.0".into());
        assert_eq!(
            TableMeta::from_key_values(&v2),
            Err(MetaError::Missing {
                key: keys::ROBOT_FILES
            })
        );
    }

    #[test]
    fn robot_files_out_of_canonical_order_are_refused() {
        let meta = example_meta(example_sampling(), Shard::UNSHARDED);
        let mut kv: HashMap<String, String> = meta.to_key_values().into_iter().collect();
        let mut files = meta.robot_files.clone();
        files.reverse();
        kv.insert(
            keys::ROBOT_FILES.into(),
            serde_json::to_string(&files).unwrap(),
        );
        assert!(matches!(
            TableMeta::from_key_values(&kv),
            Err(MetaError::Malformed {
                key: keys::ROBOT_FILES,
                ..
            })
        ));
    }

    #[test]
    fn unknown_keys_are_ignored_missing_ones_named() {
        let meta = example_meta(example_sampling(), Shard::UNSHARDED);
        let mut kv: HashMap<String, String> = meta.to_key_values().into_iter().collect();
        kv.insert("ARROW:schema".into(), "xyz".into());
        kv.insert("graspmap.future_key".into(), "1".into());
        assert_eq!(TableMeta::from_key_values(&kv).unwrap(), meta);
        for key in keys::ALL.iter().skip(1) {
            let mut partial = kv.clone();
            partial.remove(*key);
            assert_eq!(
                TableMeta::from_key_values(&partial),
                Err(MetaError::Missing { key })
            );
        }
    }

    #[test]
    fn unknown_major_is_reported_before_anything_else() {
        let mut kv = HashMap::new();
        kv.insert(keys::FORMAT_VERSION.to_owned(), "3.0".to_owned());
        let err = TableMeta::from_key_values(&kv).unwrap_err();
        assert_eq!(
            err,
            MetaError::Version(VersionError::UnsupportedMajor {
                found: FormatVersion::new(3, 0),
                supported: FormatVersion::CURRENT
            })
        );
        assert_eq!(
            TableMeta::from_key_values(&HashMap::new()),
            Err(MetaError::Missing {
                key: keys::FORMAT_VERSION
            })
        );
    }

    #[test]
    fn malformed_values_name_the_key() {
        let meta = example_meta(example_sampling(), Shard::UNSHARDED);
        let kv: HashMap<String, String> = meta.to_key_values().into_iter().collect();
        for (key, value) in [
            (keys::SHARD, "3/2"),
            (keys::JOINT_NAMES, "j1,j2"),
            (keys::SAMPLING, r#"{"grid":{}}"#),
            (keys::SOLVER, "{"),
        ] {
            let mut bad = kv.clone();
            bad.insert(key.to_owned(), value.to_owned());
            match TableMeta::from_key_values(&bad) {
                Err(MetaError::Malformed { key: k, .. }) => assert_eq!(k, key),
                other => panic!("{key}: {other:?}"),
            }
        }
    }

    #[test]
    fn same_table_ignores_only_the_shard() {
        let a = example_meta(example_sampling(), Shard::new(1, 2).unwrap());
        let b = example_meta(example_sampling(), Shard::new(2, 2).unwrap());
        assert!(a.same_table(&b));
        let c = TableMeta {
            robot: "other".into(),
            ..b
        };
        assert!(!a.same_table(&c));
    }
}
