//! The table codec, by file kind: how the rows of `grasps`, `nodes` and `beta_ranges`
//! (spec §7) become Arrow record batches and back, each beside the other in one module. The
//! column names and types are [`schema`](crate::schema)'s; the readers and writers of
//! [`read`](crate::read) and [`write`](crate::write) stream the batches these build.

use arrow_array::{Array, Float64Array, RecordBatch};

use crate::schema::ColumnSpec;

pub mod beta;
pub mod grasps;
pub mod nodes;

pub use beta::{beta_ranges_batch, decode_beta_ranges};
pub use grasps::{GraspColumns, JointColumn, decode_grasps, grasps_batch};
pub use nodes::{decode_nodes, nodes_batch};

/// A value that cannot be decoded into a row struct.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("column {column:?}, row {row} of the batch: {reason}")]
pub struct DecodeError {
    /// The column.
    pub column: String,
    /// Row index within the record batch.
    pub row: usize,
    /// What is wrong.
    pub reason: String,
}

pub(crate) fn column<'a, T: Array + 'static>(
    batch: &'a RecordBatch,
    name: &str,
) -> Result<&'a T, DecodeError> {
    let err = |reason: String| DecodeError {
        column: name.to_owned(),
        row: 0,
        reason,
    };
    let array = batch
        .column_by_name(name)
        .ok_or_else(|| err("column missing from the batch".into()))?;
    array.as_any().downcast_ref::<T>().ok_or_else(|| {
        err(format!(
            "unexpected type {} (check the schema first)",
            array.data_type()
        ))
    })
}

/// The first null of a column that `specs` make required (spec §7's *required*, a column
/// that is not `nullable`), in column order: the check every decoder runs before reading its
/// rows, driven by the schema so that a column made required there is checked here. Columns
/// missing from the batch are the decoders' to report.
pub(crate) fn check_required(batch: &RecordBatch, specs: &[ColumnSpec]) -> Result<(), DecodeError> {
    for spec in specs.iter().filter(|s| !s.nullable) {
        let Some(array) = batch.column_by_name(spec.name) else {
            continue;
        };
        if array.null_count() > 0 {
            let row = (0..array.len())
                .find(|&i| array.is_null(i))
                .expect("a column with nulls has a null row");
            return Err(DecodeError {
                column: spec.name.to_owned(),
                row,
                reason: "null in a required column".into(),
            });
        }
    }
    Ok(())
}

pub(crate) fn opt_f64(a: &Float64Array, i: usize) -> Option<f64> {
    (!a.is_null(i)).then(|| a.value(i))
}
