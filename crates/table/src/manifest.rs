//! The manifest, `manifest.json` / `manifest-K-of-N.json` (spec §8).
//!
//! A run writes its manifest last, as its commit marker ([`TableWriter::finish`] does this).
//! [`merge_manifests`] combines the part manifests of a sharded table into one, and
//! [`finalize_sharded`] writes that merged `manifest.json` once all parts exist. Unknown fields
//! are ignored on reading, so later minor versions may add some.
//!
//! [`TableWriter::finish`]: crate::TableWriter::finish

use std::path::{Path, PathBuf};

use crate::atomic::{WriteError, write_atomic};
use crate::layout::{LayoutError, MANIFEST_FILE, PartFile, Shard, scan_dir};
use crate::meta::{Identity, RobotFile, TableMeta};
use crate::sampling::Sampling;
use crate::version::FormatVersion;

/// Kind of a joint, as in the URDF.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Revolute joint with limits; values in rad.
    Revolute,
    /// Revolute joint without limits; values in rad.
    Continuous,
    /// Prismatic joint; values in m.
    Prismatic,
}

/// One joint of the table's `q` vector (spec §8).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointInfo {
    /// Joint name, as in `graspmap.joint_names`.
    pub name: String,
    /// Joint kind.
    pub kind: JointKind,
    /// Lower limit (rad or m), `None` when unlimited.
    pub lower: Option<f64>,
    /// Upper limit (rad or m), `None` when unlimited.
    pub upper: Option<f64>,
}

/// Row counts (spec §8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Counts {
    /// Rows of `grasps`.
    pub rows: u64,
    /// Rows of `nodes`.
    pub nodes: u64,
    /// Reachable rows of `grasps`.
    pub reachable: u64,
}

/// One part of the shard layout (spec §8).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PartInfo {
    /// The part's `K/N`, as a string in JSON.
    #[serde(with = "shard_string")]
    pub shard: Shard,
    /// First node id of the part.
    pub node_start: u32,
    /// One past the last node id of the part.
    pub node_end: u32,
    /// Rows of the part's `grasps` file.
    pub rows: u64,
    /// Rows of the part's `nodes` file.
    pub nodes: u64,
    /// Reachable rows of the part's `grasps` file.
    pub reachable: u64,
    /// Wall-clock seconds of the part's run.
    pub wall_time_s: f64,
    /// Worker threads of the part's run.
    pub threads: u32,
}

/// The shard layout: N and the parts listed (spec §8).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardLayout {
    /// N.
    pub count: u32,
    /// Parts present, sorted by K.
    pub parts: Vec<PartInfo>,
}

/// Where a table's robot came from (spec §8): what a validator loads when it is not given a
/// robot. Paths are as the run was given them; a relative path is relative to the directory the
/// run was started in.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RobotSource {
    /// A robot directory (`robot.toml` and the files it names).
    Dir {
        /// The directory.
        dir: PathBuf,
    },
    /// A bare URDF with the settings of the command line.
    Urdf {
        /// The URDF file.
        urdf: PathBuf,
        /// The arm's base link.
        base_link: String,
        /// The arm's tip link.
        tip_link: String,
        /// The SRDF, if one was given.
        #[serde(default)]
        srdf: Option<PathBuf>,
        /// Directories searched first for `package://` paths.
        #[serde(default)]
        package_paths: Vec<PathBuf>,
        /// Height of the floor plane in the arm base frame (m).
        floor_z: f64,
        /// The home configuration (rad or m, chain order); `None`: each joint's zero clamped into
        /// its limits.
        #[serde(default)]
        home: Option<Vec<f64>>,
    },
}

/// The manifest of a run or of a whole table (spec §8).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    /// Format version.
    pub format_version: FormatVersion,
    /// Table id (spec §9).
    pub table_id: String,
    /// Robot name.
    pub robot: String,
    /// Lowercase hex SHA-256 of the URDF bytes.
    pub urdf_sha256: String,
    /// Lowercase hex SHA-256 of the `robot.toml` bytes.
    pub robot_toml_sha256: String,
    /// Generator name and version.
    pub generator_version: String,
    /// Sampling settings (angles in degrees).
    pub sampling: Sampling,
    /// Solver settings, opaque JSON.
    pub solver: serde_json::Value,
    /// Joints in `q` order, with limits.
    pub joints: Vec<JointInfo>,
    /// Counts summed over the listed parts.
    pub counts: Counts,
    /// Wall-clock seconds; the sum over parts when merged.
    pub wall_time_s: f64,
    /// Worker threads; the largest over parts when merged.
    pub threads: u32,
    /// Shard layout.
    pub shards: ShardLayout,
    /// The robot's other files with their digests (spec §6 `graspmap.robot_files`); empty in
    /// version 1.x manifests.
    #[serde(default)]
    pub robot_files: Vec<RobotFile>,
    /// Where the robot came from; absent in manifests written before version 2.0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_source: Option<RobotSource>,
    /// Link pairs the run stopped checking because they touch at every configuration of a seeded
    /// sample (robots without an SRDF), by link name; `floor` names the floor.
    #[serde(default)]
    pub auto_disabled_pairs: Vec<[String; 2]>,
}

/// What a run reports about itself for its manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// Joints in `q` order, with limits; names must equal the metadata's joint names.
    pub joints: Vec<JointInfo>,
    /// Wall-clock seconds of the run.
    pub wall_time_s: f64,
    /// Worker threads of the run.
    pub threads: u32,
    /// Where the robot came from.
    pub robot_source: Option<RobotSource>,
    /// Link pairs disabled for touching at every sampled configuration.
    pub auto_disabled_pairs: Vec<[String; 2]>,
}

impl Manifest {
    /// The fields that say which table the manifest belongs to.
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
            joint_names: self.joints.iter().map(|j| j.name.as_str()).collect(),
            robot_files: &self.robot_files,
        }
    }

    /// The manifest of one run (one part) with metadata `meta`.
    pub fn for_part(meta: &TableMeta, run: RunInfo, part: PartInfo) -> Manifest {
        Manifest {
            format_version: meta.format_version,
            table_id: meta.table_id.clone(),
            robot: meta.robot.clone(),
            urdf_sha256: meta.urdf_sha256.clone(),
            robot_toml_sha256: meta.robot_toml_sha256.clone(),
            generator_version: meta.generator_version.clone(),
            sampling: meta.sampling.clone(),
            solver: meta.solver.clone(),
            joints: run.joints,
            counts: Counts {
                rows: part.rows,
                nodes: part.nodes,
                reachable: part.reachable,
            },
            wall_time_s: part.wall_time_s,
            threads: part.threads,
            shards: ShardLayout {
                count: part.shard.count,
                parts: vec![part],
            },
            robot_files: meta.robot_files.clone(),
            robot_source: run.robot_source,
            auto_disabled_pairs: run.auto_disabled_pairs,
        }
    }

    /// Reads and parses a manifest file.
    ///
    /// # Errors
    ///
    /// [`ManifestError::Io`] or [`ManifestError::Json`] with the path;
    /// [`ManifestError::Version`] for an unknown major version.
    pub fn read(path: &Path) -> Result<Manifest, ManifestError> {
        let text = std::fs::read_to_string(path).map_err(|source| ManifestError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|source| ManifestError::Json {
                path: path.to_path_buf(),
                source,
            })?;
        // Check the version before the fields, so that a manifest of another major version
        // reports that instead of some missing field.
        if let Some(v) = value.get("format_version").and_then(|v| v.as_str())
            && let Ok(version) = v.parse::<FormatVersion>()
        {
            version
                .check_readable()
                .map_err(|source| ManifestError::Version {
                    path: path.to_path_buf(),
                    source,
                })?;
        }
        serde_json::from_value(value).map_err(|source| ManifestError::Json {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Writes the manifest as pretty JSON, atomically (temporary file, then rename).
    ///
    /// # Errors
    ///
    /// [`WriteError::Io`] with the path.
    pub fn write(&self, path: &Path) -> Result<(), WriteError> {
        let mut text = serde_json::to_string_pretty(self).expect("manifests serialize to JSON");
        text.push('\n');
        write_atomic(path, text.as_bytes())
    }
}

/// Merges the part manifests of one sharded table (spec §8): counts summed, wall times summed,
/// threads the largest, parts sorted by K.
///
/// # Errors
///
/// [`ManifestError::Empty`] for no parts, [`ManifestError::Mismatch`] naming the first field in
/// which two parts differ (they must agree on everything but counts, times, threads and shards),
/// [`ManifestError::DuplicatePart`] when a part is listed twice.
pub fn merge_manifests(parts: &[Manifest]) -> Result<Manifest, ManifestError> {
    let Some(first) = parts.first() else {
        return Err(ManifestError::Empty);
    };
    let mut merged = first.clone();
    merged.shards.parts.clear();
    merged.counts = Counts::default();
    merged.wall_time_s = 0.0;
    merged.threads = 0;
    for m in parts {
        let identity = first.identity().differences(&m.identity());
        let rest = [
            // The limits and kinds too, beyond the names the identity compares.
            ("joints", m.joints != first.joints),
            (
                "auto_disabled_pairs",
                m.auto_disabled_pairs != first.auto_disabled_pairs,
            ),
            ("shards.count", m.shards.count != first.shards.count),
        ];
        let field = identity.first().copied().or_else(|| {
            rest.iter()
                .find(|(_, differs)| *differs)
                .map(|(field, _)| *field)
        });
        if let Some(field) = field {
            return Err(ManifestError::Mismatch {
                field,
                first: first.table_id.clone(),
                other: m.table_id.clone(),
            });
        }
        merged.counts.rows += m.counts.rows;
        merged.counts.nodes += m.counts.nodes;
        merged.counts.reachable += m.counts.reachable;
        merged.wall_time_s += m.wall_time_s;
        merged.threads = merged.threads.max(m.threads);
        merged.shards.parts.extend(m.shards.parts.iter().cloned());
    }
    merged.shards.parts.sort_by_key(|p| p.shard.index);
    if let Some(w) = merged
        .shards
        .parts
        .windows(2)
        .find(|w| w[0].shard == w[1].shard)
    {
        return Err(ManifestError::DuplicatePart { shard: w[0].shard });
    }
    Ok(merged)
}

/// Writes the merged `manifest.json` of a complete sharded table directory and returns it. For
/// an unsharded directory, returns its `manifest.json` unchanged.
///
/// # Errors
///
/// [`ManifestError::Layout`] when the directory is not complete, any error of [`Manifest::read`]
/// or [`merge_manifests`], or [`ManifestError::Write`].
pub fn finalize_sharded(dir: &Path) -> Result<Manifest, ManifestError> {
    let listing = scan_dir(dir)
        .and_then(|l| l.complete())
        .map_err(ManifestError::Layout)?;
    let paths: Vec<PathBuf> = listing
        .parts
        .values()
        .filter_map(|p| p.get(PartFile::Manifest).map(Path::to_path_buf))
        .collect();
    let parts = paths
        .iter()
        .map(|p| Manifest::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    if listing.shard_count == 1 {
        return Ok(parts
            .into_iter()
            .next()
            .expect("a complete listing has part 1"));
    }
    let merged = merge_manifests(&parts)?;
    merged
        .write(&dir.join(MANIFEST_FILE))
        .map_err(ManifestError::Write)?;
    Ok(merged)
}

/// Why a manifest cannot be read, merged or written (spec §8).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ManifestError {
    /// The file could not be read.
    #[error("cannot read manifest {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a valid manifest.
    #[error("invalid manifest {}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The JSON error (with line and column).
        source: serde_json::Error,
    },
    /// The manifest is of an unknown major version.
    #[error("manifest {}: {source}", path.display())]
    Version {
        /// The file.
        path: PathBuf,
        /// The version error, naming both versions.
        source: crate::version::VersionError,
    },
    /// No manifests to merge.
    #[error("no part manifests to merge")]
    Empty,
    /// Two part manifests describe different tables or runs.
    #[error(
        "part manifests disagree on {field} (tables {first} and {other}); they are not parts of one table"
    )]
    Mismatch {
        /// The first field that differs.
        field: &'static str,
        /// Table id of the first part.
        first: String,
        /// Table id of the differing part.
        other: String,
    },
    /// A part is listed by two manifests.
    #[error("part {shard} is listed twice")]
    DuplicatePart {
        /// The part.
        shard: Shard,
    },
    /// The directory is not a complete table.
    #[error(transparent)]
    Layout(LayoutError),
    /// The merged manifest could not be written.
    #[error(transparent)]
    Write(WriteError),
}

mod shard_string {
    use crate::layout::Shard;

    pub(super) fn serialize<S: serde::Serializer>(shard: &Shard, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(shard)
    }

    pub(super) fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Shard, D::Error> {
        let text = <String as serde::Deserialize>::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::meta::tests::example_meta;
    use crate::sampling::tests::example_sampling;

    fn joints() -> Vec<JointInfo> {
        (1..=6)
            .map(|j| JointInfo {
                name: format!("j{j}"),
                kind: if j == 6 {
                    JointKind::Continuous
                } else {
                    JointKind::Revolute
                },
                lower: (j != 6).then_some(-2.0),
                upper: (j != 6).then_some(2.0),
            })
            .collect()
    }

    fn part_manifest(k: u32, n: u32) -> Manifest {
        let shard = Shard::new(k, n).unwrap();
        let meta = example_meta(example_sampling(), shard);
        let range = shard.node_range(meta.sampling.node_count() as u32);
        let nodes = u64::from(range.end - range.start);
        Manifest::for_part(
            &meta,
            RunInfo {
                joints: joints(),
                wall_time_s: f64::from(k),
                threads: k,
                robot_source: None,
                auto_disabled_pairs: Vec::new(),
            },
            PartInfo {
                shard,
                node_start: range.start,
                node_end: range.end,
                rows: nodes * 648,
                nodes,
                reachable: nodes * 10,
                wall_time_s: f64::from(k),
                threads: k,
            },
        )
    }

    #[test]
    fn json_round_trip_and_field_names() {
        let m = part_manifest(1, 1);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("manifest.json");
        m.write(&path).unwrap();
        assert_eq!(Manifest::read(&path).unwrap(), m);
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        keys.sort();
        assert_eq!(
            keys,
            [
                "auto_disabled_pairs",
                "counts",
                "format_version",
                "generator_version",
                "joints",
                "robot",
                "robot_files",
                "robot_toml_sha256",
                "sampling",
                "shards",
                "solver",
                "table_id",
                "threads",
                "urdf_sha256",
                "wall_time_s"
            ]
        );
        assert_eq!(v["shards"]["parts"][0]["shard"], "1/1");
        assert_eq!(v["format_version"], "2.1");
        assert_eq!(v["robot_files"][0]["role"], "mesh");
        assert_eq!(v["joints"][5]["kind"], "continuous");
        assert_eq!(v["joints"][5]["lower"], serde_json::Value::Null);
    }

    #[test]
    fn unknown_fields_are_ignored_unknown_major_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("manifest.json");
        let mut v = serde_json::to_value(part_manifest(1, 1)).unwrap();
        v["added_in_1_1"] = serde_json::json!(true);
        std::fs::write(&path, v.to_string()).unwrap();
        assert_eq!(Manifest::read(&path).unwrap(), part_manifest(1, 1));
        v["format_version"] = "3.0".into();
        v.as_object_mut().unwrap().remove("counts");
        std::fs::write(&path, v.to_string()).unwrap();
        let err = Manifest::read(&path).unwrap_err();
        assert!(matches!(err, ManifestError::Version { .. }), "{err}");
        assert!(err.to_string().contains("3.0") && err.to_string().contains("2.1"));
        std::fs::write(&path, "{").unwrap();
        assert!(matches!(
            Manifest::read(&path),
            Err(ManifestError::Json { .. })
        ));
    }

    #[test]
    fn merge_sums_counts_and_sorts_parts() {
        let parts = [
            part_manifest(3, 3),
            part_manifest(1, 3),
            part_manifest(2, 3),
        ];
        let merged = merge_manifests(&parts).unwrap();
        let ks: Vec<u32> = merged.shards.parts.iter().map(|p| p.shard.index).collect();
        assert_eq!(ks, [1, 2, 3]);
        assert_eq!(merged.counts.nodes, example_sampling().node_count());
        assert_eq!(merged.counts.rows, example_sampling().pose_count());
        assert_eq!(merged.wall_time_s, 6.0);
        assert_eq!(merged.threads, 3);
        assert_eq!(merged.shards.count, 3);
    }

    #[test]
    fn merge_refuses_foreign_and_duplicate_parts() {
        let mut other = part_manifest(2, 3);
        other.solver = serde_json::json!({"max_steps": 1});
        let err = merge_manifests(&[part_manifest(1, 3), other]).unwrap_err();
        assert!(
            matches!(
                err,
                ManifestError::Mismatch {
                    field: "solver",
                    ..
                }
            ),
            "{err}"
        );
        let err = merge_manifests(&[part_manifest(1, 3), part_manifest(1, 3)]).unwrap_err();
        assert!(matches!(err, ManifestError::DuplicatePart { .. }), "{err}");
        assert!(matches!(merge_manifests(&[]), Err(ManifestError::Empty)));
    }
}
