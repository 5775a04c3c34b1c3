//! The Arrow schemas of the three Parquet files, built in one place (spec §7; "spec" is
//! `docs/table-format.md` throughout this crate).
//!
//! Each file's columns are a static list of [`ColumnSpec`] (name, type, nullability, the format
//! version that added it); every entry points at its row in the spec. [`FileKind::schema`] turns a
//! list into an Arrow [`Schema`]; [`check_schema`] checks a file's schema against it by column name
//! (spec §10): list columns are compared by value type and length only, because arrow-rs names a
//! list's element `item` where Polars and pyarrow write `element`.

use std::collections::HashSet;
use std::fmt;
use std::sync::Arc;

use arrow_schema::{DataType, Field, Schema, SchemaRef};

use crate::version::FormatVersion;

/// Column names, shared by the files that have them (spec §7).
pub mod col {
    /// Node id (§7.1, §7.2, §7.3).
    pub const NODE_ID: &str = "node_id";
    /// Orientation id (§7.1).
    pub const ORIENT_ID: &str = "orient_id";
    /// Position x, m, arm base frame (§7.1, §7.2, §7.3).
    pub const X: &str = "x";
    /// Position y, m, arm base frame.
    pub const Y: &str = "y";
    /// Position z, m, arm base frame.
    pub const Z: &str = "z";
    /// Node radius, m (§7.1, §7.2).
    pub const R: &str = "r";
    /// Node pan, rad (§7.1, §7.2).
    pub const PAN: &str = "pan";
    /// Node tilt, rad (§7.1, §7.2).
    pub const TILT: &str = "tilt";
    /// α, rad (§7.1, §7.3).
    pub const ALPHA: &str = "alpha";
    /// β, rad (§7.1).
    pub const BETA: &str = "beta";
    /// Quaternion x (§7.1).
    pub const QX: &str = "qx";
    /// Quaternion y (§7.1).
    pub const QY: &str = "qy";
    /// Quaternion z (§7.1).
    pub const QZ: &str = "qz";
    /// Quaternion w (§7.1).
    pub const QW: &str = "qw";
    /// Reachable flag (§7.1).
    pub const REACHABLE: &str = "reachable";
    /// Outcome status (§7.1, §7.4).
    pub const STATUS: &str = "status";
    /// Successful solver strategy (§7.1, §7.5).
    pub const STRATEGY: &str = "strategy";
    /// Joint values (§7.1).
    pub const Q: &str = "q";
    /// Manipulability (§7.1).
    pub const MANIPULABILITY: &str = "manipulability";
    /// Position error, m (§7.1).
    pub const POS_ERR: &str = "pos_err";
    /// Rotation error, rad (§7.1).
    pub const ROT_ERR: &str = "rot_err";
    /// Solver iterations (§7.1).
    pub const STEPS: &str = "steps";
    /// Singularity recovery used (§7.1).
    pub const RECOVERED: &str = "recovered";
    /// Orientations the solver ran on (§7.2).
    pub const ORIENTATIONS_TRIED: &str = "orientations_tried";
    /// Reachable orientations (§7.2).
    pub const REACHABLE_COUNT: &str = "reachable_count";
    /// Share of reachable orientations (§7.2).
    pub const REACHABILITY_INDEX: &str = "reachability_index";
    /// Largest manipulability of the node (§7.2).
    pub const MAX_MANIPULABILITY: &str = "max_manipulability";
    /// Node skipped by the reach bound (§7.2).
    pub const SKIPPED_UNREACHABLE: &str = "skipped_unreachable";
    /// First β of a run, rad (§7.3).
    pub const BETA_MIN: &str = "beta_min";
    /// Last β of a run, rad (§7.3).
    pub const BETA_MAX: &str = "beta_max";
    /// β samples in a run (§7.3).
    pub const RUN_LENGTH: &str = "run_length";
}

/// The type of a column (spec §7), in Arrow terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnType {
    /// Arrow `UInt32`.
    UInt32,
    /// Arrow `Float64`.
    Float64,
    /// Arrow `Boolean`.
    Boolean,
    /// Arrow `Utf8`.
    Utf8,
    /// Arrow `FixedSizeList<Float64, n_joints>`, `n_joints` from `graspmap.joint_names`.
    JointVector,
}

impl ColumnType {
    /// The Arrow type, for a table with `n_joints` joints. The list element is named `item` and
    /// declared nullable, as arrow-rs does by default.
    pub fn data_type(self, n_joints: i32) -> DataType {
        match self {
            ColumnType::UInt32 => DataType::UInt32,
            ColumnType::Float64 => DataType::Float64,
            ColumnType::Boolean => DataType::Boolean,
            ColumnType::Utf8 => DataType::Utf8,
            ColumnType::JointVector => DataType::FixedSizeList(
                Arc::new(Field::new_list_field(DataType::Float64, true)),
                n_joints,
            ),
        }
    }

    /// Whether `found` is an acceptable Arrow type for this column (spec §10): equal types, and for
    /// the joint vector any fixed-size list of Float64 of length `n_joints`, whatever its element's
    /// name and nullability.
    pub fn accepts(self, found: &DataType, n_joints: i32) -> bool {
        match (self, found) {
            (ColumnType::JointVector, DataType::FixedSizeList(element, len)) => {
                *len == n_joints && element.data_type() == &DataType::Float64
            }
            (ColumnType::JointVector, _) => false,
            _ => found == &self.data_type(n_joints),
        }
    }

    fn describe(self, n_joints: i32) -> String {
        match self {
            ColumnType::JointVector => format!("FixedSizeList<Float64, {n_joints}>"),
            other => format!("{}", other.data_type(n_joints)),
        }
    }
}

/// One column of a file (spec §7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColumnSpec {
    /// Column name.
    pub name: &'static str,
    /// Column type.
    pub ty: ColumnType,
    /// Whether the column may hold nulls; `false` is the spec's *required*.
    pub nullable: bool,
    /// The format version that added the column.
    pub since: FormatVersion,
}

const V1_0: FormatVersion = FormatVersion::V1_0;

const fn c(name: &'static str, ty: ColumnType, nullable: bool) -> ColumnSpec {
    ColumnSpec {
        name,
        ty,
        nullable,
        since: V1_0,
    }
}

use ColumnType::{Boolean, Float64, JointVector, UInt32, Utf8};

/// Columns of `grasps.parquet`, in file order (spec §7.1).
pub const GRASPS_COLUMNS: &[ColumnSpec] = &[
    c(col::NODE_ID, UInt32, false),        // §7.1 node_id
    c(col::ORIENT_ID, UInt32, false),      // §7.1 orient_id
    c(col::X, Float64, false),             // §7.1 x: target TCP position, m, base
    c(col::Y, Float64, false),             // §7.1 y
    c(col::Z, Float64, false),             // §7.1 z
    c(col::R, Float64, false),             // §7.1 r: node radius, m
    c(col::PAN, Float64, false),           // §7.1 pan: rad
    c(col::TILT, Float64, false),          // §7.1 tilt: rad
    c(col::ALPHA, Float64, true),          // §7.1 alpha: rad, null iff uniform scheme
    c(col::BETA, Float64, true),           // §7.1 beta: rad, null iff uniform scheme
    c(col::QX, Float64, false),            // §7.1 qx: target orientation, base, §1 convention
    c(col::QY, Float64, false),            // §7.1 qy
    c(col::QZ, Float64, false),            // §7.1 qz
    c(col::QW, Float64, false),            // §7.1 qw ≥ 0
    c(col::REACHABLE, Boolean, false),     // §7.1 reachable iff status = reached
    c(col::STATUS, Utf8, false),           // §7.1, values §7.4
    c(col::STRATEGY, Utf8, true),          // §7.1, values §7.5; null iff not reachable
    c(col::Q, JointVector, true),          // §7.1 q: rad or m; null iff not reachable
    c(col::MANIPULABILITY, Float64, true), // §7.1 null iff not reachable
    c(col::POS_ERR, Float64, true),        // §7.1 m; null iff out_of_reach
    c(col::ROT_ERR, Float64, true),        // §7.1 rad; null iff out_of_reach
    c(col::STEPS, UInt32, false),          // §7.1 iterations; 0 when out_of_reach
    c(col::RECOVERED, Boolean, false),     // §7.1 singularity recovery used
];

/// Columns of `nodes.parquet`, in file order (spec §7.2).
pub const NODES_COLUMNS: &[ColumnSpec] = &[
    c(col::NODE_ID, UInt32, false),              // §7.2 node_id
    c(col::X, Float64, false),                   // §7.2 x: node position, m, base
    c(col::Y, Float64, false),                   // §7.2 y
    c(col::Z, Float64, false),                   // §7.2 z
    c(col::R, Float64, false),                   // §7.2 r: m
    c(col::PAN, Float64, false),                 // §7.2 pan: rad
    c(col::TILT, Float64, false),                // §7.2 tilt: rad
    c(col::ORIENTATIONS_TRIED, UInt32, false),   // §7.2 rows with status ≠ out_of_reach
    c(col::REACHABLE_COUNT, UInt32, false),      // §7.2 reachable rows
    c(col::REACHABILITY_INDEX, Float64, false),  // §7.2 reachable_count / n_orient
    c(col::MAX_MANIPULABILITY, Float64, true),   // §7.2 null iff reachable_count = 0
    c(col::SKIPPED_UNREACHABLE, Boolean, false), // §7.2 iff orientations_tried = 0
];

/// Columns of `beta_ranges.parquet`, in file order (spec §7.3).
pub const BETA_RANGES_COLUMNS: &[ColumnSpec] = &[
    c(col::NODE_ID, UInt32, false),    // §7.3 node_id
    c(col::X, Float64, false),         // §7.3 x: node position, m, base
    c(col::Y, Float64, false),         // §7.3 y
    c(col::Z, Float64, false),         // §7.3 z
    c(col::ALPHA, Float64, false),     // §7.3 alpha: rad
    c(col::BETA_MIN, Float64, false),  // §7.3 first reachable β of the run, rad
    c(col::BETA_MAX, Float64, false),  // §7.3 last reachable β of the run (inclusive), rad
    c(col::RUN_LENGTH, UInt32, false), // §7.3 β samples in the run
];

/// Which of the three Parquet files of a table (spec §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FileKind {
    /// `grasps.parquet`: one row per (node, orientation), spec §7.1.
    Grasps,
    /// `nodes.parquet`: one row per node, spec §7.2.
    Nodes,
    /// `beta_ranges.parquet`: runs of feasible β, spec §7.3.
    BetaRanges,
}

impl FileKind {
    /// The three kinds, in the order a writer renames them into place.
    pub const ALL: [FileKind; 3] = [FileKind::Grasps, FileKind::Nodes, FileKind::BetaRanges];

    /// The file stem: `grasps`, `nodes` or `beta_ranges`.
    pub fn stem(self) -> &'static str {
        match self {
            FileKind::Grasps => "grasps",
            FileKind::Nodes => "nodes",
            FileKind::BetaRanges => "beta_ranges",
        }
    }

    /// The columns of this file, in file order.
    pub fn columns(self) -> &'static [ColumnSpec] {
        match self {
            FileKind::Grasps => GRASPS_COLUMNS,
            FileKind::Nodes => NODES_COLUMNS,
            FileKind::BetaRanges => BETA_RANGES_COLUMNS,
        }
    }

    /// The Arrow schema this crate writes for this file, for a robot with `n_joints` joints (only
    /// `grasps` depends on it). Carries no metadata; the writer adds the key-value pairs of spec §6
    /// to the Parquet footer.
    pub fn schema(self, n_joints: usize) -> SchemaRef {
        let n = i32::try_from(n_joints).unwrap_or(i32::MAX);
        let fields: Vec<Field> = self
            .columns()
            .iter()
            .map(|c| Field::new(c.name, c.ty.data_type(n), c.nullable))
            .collect();
        Arc::new(Schema::new(fields))
    }
}

impl fmt::Display for FileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.stem())
    }
}

/// Checks a file's Arrow schema against the spec (spec §10, rule 3).
///
/// * `file_version` is the version in the file's metadata: columns added after it are not
///   expected; columns unknown to this crate are refused unless `file_version` is a later minor
///   version than this crate knows of its major ([`FormatVersion::is_newer_minor`]), whose
///   optional columns are ignored.
/// * `n_joints` is the length of `graspmap.joint_names`.
///
/// # Errors
///
/// The first mismatch, naming the column.
pub fn check_schema(
    kind: FileKind,
    found: &Schema,
    file_version: FormatVersion,
    n_joints: usize,
) -> Result<(), SchemaError> {
    let n = i32::try_from(n_joints).unwrap_or(i32::MAX);
    let mut seen = HashSet::new();
    for field in found.fields() {
        if !seen.insert(field.name().as_str()) {
            return Err(SchemaError::DuplicateColumn {
                column: field.name().clone(),
            });
        }
    }
    for spec in kind.columns().iter().filter(|c| c.since <= file_version) {
        let Ok(field) = found.field_with_name(spec.name) else {
            return Err(SchemaError::MissingColumn {
                column: spec.name.to_owned(),
            });
        };
        if !spec.ty.accepts(field.data_type(), n) {
            return Err(SchemaError::WrongType {
                column: spec.name.to_owned(),
                expected: spec.ty.describe(n),
                found: field.data_type().to_string(),
            });
        }
        if !spec.nullable && field.is_nullable() {
            return Err(SchemaError::NullableRequired {
                column: spec.name.to_owned(),
            });
        }
    }
    if !file_version.is_newer_minor() {
        for field in found.fields() {
            if !kind.columns().iter().any(|c| c.name == field.name()) {
                return Err(SchemaError::UnexpectedColumn {
                    column: field.name().clone(),
                    version: file_version,
                });
            }
        }
    }
    Ok(())
}

/// Why a file's schema does not match the spec (spec §7, §10).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SchemaError {
    /// A column of the file's version is absent.
    #[error("column {column:?} is missing")]
    MissingColumn {
        /// The column.
        column: String,
    },
    /// A column has the wrong Arrow type.
    #[error("column {column:?} has type {found}, expected {expected}")]
    WrongType {
        /// The column.
        column: String,
        /// The type the spec gives.
        expected: String,
        /// The type in the file.
        found: String,
    },
    /// A column the spec marks required is declared nullable.
    #[error("column {column:?} is declared nullable but the spec makes it required (non-null)")]
    NullableRequired {
        /// The column.
        column: String,
    },
    /// A column unknown to the spec, in a file whose version this crate fully knows.
    #[error("column {column:?} is not part of format version {version}")]
    UnexpectedColumn {
        /// The column.
        column: String,
        /// The file's format version.
        version: FormatVersion,
    },
    /// Two columns share a name.
    #[error("column {column:?} appears twice")]
    DuplicateColumn {
        /// The column.
        column: String,
    },
}

impl SchemaError {
    /// The column at fault.
    pub fn column(&self) -> &str {
        match self {
            SchemaError::MissingColumn { column }
            | SchemaError::WrongType { column, .. }
            | SchemaError::NullableRequired { column }
            | SchemaError::UnexpectedColumn { column, .. }
            | SchemaError::DuplicateColumn { column } => column,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_list_the_spec_columns_in_order() {
        let names: Vec<String> = FileKind::Grasps
            .schema(6)
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        assert_eq!(
            names.join(","),
            "node_id,orient_id,x,y,z,r,pan,tilt,alpha,beta,qx,qy,qz,qw,reachable,status,\
             strategy,q,manipulability,pos_err,rot_err,steps,recovered"
        );
        assert_eq!(FileKind::Nodes.schema(6).fields().len(), 12);
        assert_eq!(FileKind::BetaRanges.schema(6).fields().len(), 8);
        for kind in FileKind::ALL {
            check_schema(kind, &kind.schema(7), FormatVersion::CURRENT, 7).unwrap();
        }
    }

    #[test]
    fn list_columns_compare_by_value_type_and_length_only() {
        let polars_q =
            DataType::FixedSizeList(Arc::new(Field::new("element", DataType::Float64, false)), 6);
        assert!(JointVector.accepts(&polars_q, 6));
        assert!(!JointVector.accepts(&polars_q, 7));
        let f32_q =
            DataType::FixedSizeList(Arc::new(Field::new("item", DataType::Float32, true)), 6);
        assert!(!JointVector.accepts(&f32_q, 6));
        let var_q = DataType::List(Arc::new(Field::new("item", DataType::Float64, true)));
        assert!(!JointVector.accepts(&var_q, 6));
    }

    fn replace_field(schema: &Schema, name: &str, new: Option<Field>) -> Schema {
        let fields: Vec<Field> = schema
            .fields()
            .iter()
            .filter_map(|f| {
                if f.name() == name {
                    new.clone()
                } else {
                    Some(f.as_ref().clone())
                }
            })
            .collect();
        Schema::new(fields)
    }

    #[test]
    fn mismatches_name_the_column() {
        let base = FileKind::Grasps.schema(6);
        let v = FormatVersion::CURRENT;
        let cases = [
            (replace_field(&base, "pos_err", None), "pos_err", "missing"),
            (
                replace_field(
                    &base,
                    "steps",
                    Some(Field::new("steps", DataType::Int64, false)),
                ),
                "steps",
                "type",
            ),
            (
                replace_field(&base, "qw", Some(Field::new("qw", DataType::Float64, true))),
                "qw",
                "nullable",
            ),
            (
                replace_field(
                    &base,
                    "q",
                    Some(Field::new("q", JointVector.data_type(5), true)),
                ),
                "q",
                "FixedSizeList<Float64, 6>",
            ),
        ];
        for (schema, column, words) in cases {
            let err = check_schema(FileKind::Grasps, &schema, v, 6).unwrap_err();
            assert_eq!(err.column(), column);
            assert!(err.to_string().contains(words), "{err}");
        }
    }

    #[test]
    fn extra_columns_refused_for_known_versions_ignored_for_newer_minors() {
        let mut fields: Vec<Field> = FileKind::Nodes
            .schema(6)
            .fields()
            .iter()
            .map(|f| f.as_ref().clone())
            .collect();
        fields.push(Field::new("future", DataType::Float64, true));
        let schema = Schema::new(fields);
        let err = check_schema(FileKind::Nodes, &schema, FormatVersion::CURRENT, 6).unwrap_err();
        assert_eq!(
            err,
            SchemaError::UnexpectedColumn {
                column: "future".into(),
                version: FormatVersion::CURRENT
            }
        );
        let newer = FormatVersion::new(
            FormatVersion::CURRENT.major,
            FormatVersion::CURRENT.minor + 1,
        );
        check_schema(FileKind::Nodes, &schema, newer, 6).unwrap();
    }

    #[test]
    fn nullable_spec_columns_may_be_declared_required() {
        let base = FileKind::Grasps.schema(6);
        let schema = replace_field(
            &base,
            "alpha",
            Some(Field::new("alpha", DataType::Float64, false)),
        );
        check_schema(FileKind::Grasps, &schema, FormatVersion::CURRENT, 6).unwrap();
    }

    #[test]
    fn duplicate_columns_are_refused() {
        let mut fields: Vec<Field> = FileKind::BetaRanges
            .schema(6)
            .fields()
            .iter()
            .map(|f| f.as_ref().clone())
            .collect();
        fields.push(Field::new("alpha", DataType::Float64, false));
        let err = check_schema(
            FileKind::BetaRanges,
            &Schema::new(fields),
            FormatVersion::CURRENT,
            6,
        )
        .unwrap_err();
        assert_eq!(err.column(), "alpha");
    }
}
