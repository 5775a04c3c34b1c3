//! The `beta_ranges` file (spec §7.3): its rows as record batches and back.

use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, UInt32Array};

use crate::codec::{DecodeError, check_required, column};
use crate::rows::BetaRangeRow;
use crate::schema::{FileKind, col};

/// Encodes `beta_ranges` rows as a record batch of the spec §7.3 schema.
pub fn beta_ranges_batch(rows: &[BetaRangeRow]) -> RecordBatch {
    let f64s = |f: fn(&BetaRangeRow) -> f64| -> ArrayRef {
        Arc::new(rows.iter().map(f).collect::<arrow_array::Float64Array>())
    };
    let columns: Vec<ArrayRef> = vec![
        Arc::new(
            rows.iter()
                .map(|r| r.node_id)
                .collect::<arrow_array::UInt32Array>(),
        ),
        f64s(|r| r.position[0]),
        f64s(|r| r.position[1]),
        f64s(|r| r.position[2]),
        f64s(|r| r.alpha),
        f64s(|r| r.beta_min),
        f64s(|r| r.beta_max),
        Arc::new(
            rows.iter()
                .map(|r| r.run_length)
                .collect::<arrow_array::UInt32Array>(),
        ),
    ];
    RecordBatch::try_new(FileKind::BetaRanges.schema(0), columns)
        .expect("beta_ranges columns match the beta_ranges schema")
}

/// Decodes a record batch of the `beta_ranges` schema (spec §7.3).
///
/// # Errors
///
/// The first undecodable value, naming column and row.
pub fn decode_beta_ranges(batch: &RecordBatch) -> Result<Vec<BetaRangeRow>, DecodeError> {
    let u = |name| column::<UInt32Array>(batch, name);
    let f = |name| column::<Float64Array>(batch, name);
    let (node_id, len) = (u(col::NODE_ID)?, u(col::RUN_LENGTH)?);
    let (x, y, z, alpha, lo, hi) = (
        f(col::X)?,
        f(col::Y)?,
        f(col::Z)?,
        f(col::ALPHA)?,
        f(col::BETA_MIN)?,
        f(col::BETA_MAX)?,
    );
    check_required(batch, crate::schema::BETA_RANGES_COLUMNS)?;
    let mut rows = Vec::with_capacity(batch.num_rows());
    for i in 0..batch.num_rows() {
        rows.push(BetaRangeRow {
            node_id: node_id.value(i),
            position: [x.value(i), y.value(i), z.value(i)],
            alpha: alpha.value(i),
            beta_min: lo.value(i),
            beta_max: hi.value(i),
            run_length: len.value(i),
        });
    }
    Ok(rows)
}
