//! The table id and SHA-256 helpers (spec §9).
//!
//! `table_id = "v" + MAJOR + "-" + 16 hex digits of SHA-256(preimage)`, where the preimage frames
//! each input with its length. Only the digests of the URDF and `robot.toml` enter, so a validator
//! can recompute the id from a manifest alone ([`table_id`]); [`table_id_from_files`] hashes the raw
//! bytes first. From version 2.0 the digests of the robot's other files (collision meshes, SRDF)
//! are an eighth field; a 1.x id is computed with the seven fields of 1.0, so old ids stay true.

use sha2::{Digest, Sha256};

use crate::sampling::Sampling;
use crate::version::FormatVersion;

/// Domain separator, the first field of the preimage (spec §9).
const DOMAIN: &str = "graspmap-table-id";

/// Lowercase hex SHA-256 of `bytes` (64 characters).
///
/// ```
/// assert_eq!(
///     graspmap_table::sha256_hex(b"abc"),
///     "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
/// );
/// ```
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut out = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        out.push(DIGITS[usize::from(b >> 4)] as char);
        out.push(DIGITS[usize::from(b & 15)] as char);
    }
    out
}

/// The inputs that name a table (spec §9).
#[derive(Clone, Copy, Debug)]
pub struct TableIdInputs<'a> {
    /// Format version of the table.
    pub format_version: FormatVersion,
    /// Lowercase hex SHA-256 of the URDF bytes.
    pub urdf_sha256: &'a str,
    /// Lowercase hex SHA-256 of the `robot.toml` bytes.
    pub robot_toml_sha256: &'a str,
    /// Sampling settings.
    pub sampling: &'a Sampling,
    /// Solver settings (opaque JSON).
    pub solver: &'a serde_json::Value,
    /// Generator name and version, e.g. `table-gen 0.1.0`.
    pub generator_version: &'a str,
    /// The robot's other files (spec §6), in canonical order; an input from version 2.0 on.
    pub robot_files: &'a [RobotFile],
}

/// The table id of `inputs` (spec §9), e.g. `v1-0123456789abcdef`. Deterministic; any change of an
/// input changes it.
pub fn table_id(inputs: &TableIdInputs<'_>) -> String {
    let version = inputs.format_version.to_string();
    let sampling = inputs.sampling.canonical_json();
    let solver = crate::json::canonical_json(inputs.solver);
    let robot_files = robot_files_json(inputs.robot_files);
    let mut fields = vec![
        DOMAIN,
        &version,
        inputs.urdf_sha256,
        inputs.robot_toml_sha256,
        &sampling,
        &solver,
        inputs.generator_version,
    ];
    // Version 2.0 added the robot's other files (spec §9, field 8); a 1.x id keeps its 7 fields.
    if inputs.format_version.major >= 2 {
        fields.push(&robot_files);
    }
    let mut hasher = Sha256::new();
    for field in fields {
        hasher.update((field.len() as u64).to_le_bytes());
        hasher.update(field.as_bytes());
    }
    let digest = hex(&hasher.finalize());
    format!("v{}-{}", inputs.format_version.major, &digest[..16])
}

/// [`table_id`] from the raw URDF and `robot.toml` bytes and the robot's other files (any order).
pub fn table_id_from_files(
    format_version: FormatVersion,
    urdf: &[u8],
    robot_toml: &[u8],
    sampling: &Sampling,
    solver: &serde_json::Value,
    generator_version: &str,
    robot_files: &[RobotFile],
) -> String {
    table_id(&TableIdInputs {
        format_version,
        urdf_sha256: &sha256_hex(urdf),
        robot_toml_sha256: &sha256_hex(robot_toml),
        sampling,
        solver,
        generator_version,
        robot_files: &canonical_robot_files(robot_files),
    })
}

/// What a file beside the URDF and `robot.toml` is to the robot (spec §6).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum RobotFileRole {
    /// A collision mesh named by a URDF `<collision>` element.
    Mesh,
    /// The MoveIt SRDF whose pairs are never checked.
    Srdf,
}

/// A file of the robot other than the URDF and `robot.toml` whose bytes shape the table (spec §6):
/// its role, the path as the URDF or the settings write it, and the digest of its bytes.
#[derive(
    Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Mesh or SRDF. Sorts first, so the canonical order is by role, then path.
    pub role: RobotFileRole,
    /// The path as written: a URDF's `filename` (`package://ur_description/meshes/base.stl`), or
    /// the SRDF path of `robot.toml` or of the command line.
    pub path: String,
    /// Lowercase hex SHA-256 of the file's bytes.
    pub sha256: String,
}

impl RobotFile {
    /// The file `path` (as written) with the digest of `bytes`.
    pub fn new(role: RobotFileRole, path: impl Into<String>, bytes: &[u8]) -> RobotFile {
        RobotFile {
            role,
            path: path.into(),
            sha256: sha256_hex(bytes),
        }
    }
}

/// `files` in canonical order (role, then path) without repeats: the value of
/// `graspmap.robot_files` and an input of the table id.
pub fn canonical_robot_files(files: &[RobotFile]) -> Vec<RobotFile> {
    let mut out = files.to_vec();
    out.sort();
    out.dedup();
    out
}

/// The canonical JSON of canonically ordered `files` (spec §6, §9).
pub fn robot_files_json(files: &[RobotFile]) -> String {
    let value = serde_json::to_value(canonical_robot_files(files)).expect("robot files serialize");
    crate::json::canonical_json(&value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::meta::{RobotFile, RobotFileRole};
    use crate::orient::OrientationScheme;
    use crate::sampling::tests::example_sampling;
    use serde_json::json;

    fn id_with(
        edit: impl FnOnce(
            &mut (
                Vec<u8>,
                Vec<u8>,
                Sampling,
                serde_json::Value,
                String,
                FormatVersion,
                Vec<RobotFile>,
            ),
        ),
    ) -> String {
        let mut inputs = (
            b"<robot name='arm'/>".to_vec(),
            b"name = 'arm'".to_vec(),
            example_sampling(),
            json!({"max_steps": 500, "tol": 1e-6}),
            "table-gen 0.1.0".to_owned(),
            // The version the known answers below were computed for.
            FormatVersion::V2_0,
            vec![RobotFile::new(
                RobotFileRole::Mesh,
                "package://arm/link.stl",
                b"solid arm",
            )],
        );
        edit(&mut inputs);
        let (urdf, toml, sampling, solver, generator, version, files) = inputs;
        table_id_from_files(
            version, &urdf, &toml, &sampling, &solver, &generator, &files,
        )
    }

    #[test]
    fn id_is_stable_and_well_formed() {
        let a = id_with(|_| {});
        assert_eq!(a, id_with(|_| {}));
        assert_eq!(a.len(), "v2-".len() + 16);
        assert!(a.starts_with("v2-"));
        assert!(
            a[3..]
                .bytes()
                .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase())
        );
    }

    #[test]
    fn id_does_not_depend_on_json_key_order_or_whitespace() {
        let a = id_with(|_| {});
        let b = id_with(|i| {
            i.3 = serde_json::from_str(r#"{ "tol": 1e-6,   "max_steps": 500 }"#).unwrap()
        });
        assert_eq!(a, b);
    }

    #[test]
    fn id_changes_with_each_input() {
        let base = id_with(|_| {});
        let changed = [
            id_with(|i| i.0.push(b' ')),
            id_with(|i| i.1.push(b' ')),
            id_with(|i| i.2.grid.r_step = 0.1),
            id_with(|i| i.2.orientations = OrientationScheme::Uniform { count: 648 }),
            id_with(|i| i.3 = json!({"max_steps": 501, "tol": 1e-6})),
            id_with(|i| i.4 = "table-gen 0.1.1".into()),
            id_with(|i| i.5 = FormatVersion::V2_1),
            id_with(|i| i.6[0].sha256 = crate::sha256_hex(b"solid arm, remeshed")),
            id_with(|i| i.6[0].path = "package://arm/link2.stl".into()),
            id_with(|i| i.6.clear()),
            id_with(|i| {
                i.6.push(RobotFile::new(RobotFileRole::Srdf, "arm.srdf", b"<robot/>"))
            }),
        ];
        for (k, id) in changed.iter().enumerate() {
            assert_ne!(*id, base, "input {k} did not change the id");
        }
        let mut all = changed.to_vec();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), changed.len());
    }

    #[test]
    fn known_answer_from_an_independent_implementation() {
        // Expected id computed with Python's hashlib from the spec §9 recipe:
        // fields framed as u64-LE length + UTF-8 bytes, in the listed order.
        assert_eq!(
            example_sampling().canonical_json(),
            r#"{"grid":{"centre":[0.0,0.0,0.0],"pan_max_deg":360.0,"pan_min_deg":0.0,"pan_step_deg":10.0,"r_max":0.8,"r_min":0.2,"r_step":0.05,"tilt_max_deg":60.0,"tilt_min_deg":-30.0,"tilt_step_deg":10.0},"orientations":{"alpha_step_deg":10.0,"beta_step_deg":10.0,"scheme":"paper"}}"#
        );
        assert_eq!(
            crate::json::canonical_json(&json!({"max_steps": 500, "tol": 1e-6})),
            r#"{"max_steps":500,"tol":1e-6}"#
        );
        assert_eq!(id_with(|_| {}), "v2-0b83f171076a3359");
        assert_eq!(id_with(|i| i.6.clear()), "v2-6adb9b3706e4e328");
        // A 1.0 id has the seven fields of 1.0, whatever files are given.
        assert_eq!(
            id_with(|i| i.5 = FormatVersion::V1_0),
            "v1-f36d5d362f0ca775"
        );
    }

    #[test]
    fn file_order_does_not_change_the_id() {
        let two = |rev: bool| {
            id_with(|i| {
                i.6.push(RobotFile::new(RobotFileRole::Srdf, "arm.srdf", b"<robot/>"));
                if rev {
                    i.6.reverse();
                }
            })
        };
        assert_eq!(two(false), two(true));
    }
}
