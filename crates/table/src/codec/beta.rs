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

#[cfg(test)]
mod unit {
    use arrow_schema::{Field, Schema};

    use super::*;

    /// A `beta_ranges` batch whose schema declares every column nullable (as a file from
    /// another writer might, before the reader's schema check), with a null in `beta_max` at
    /// row 1 and in `x` at row 2.
    fn batch_with_nulls() -> RecordBatch {
        let rows = [0u32, 1, 2];
        let good = beta_ranges_batch(
            &rows
                .iter()
                .map(|&n| BetaRangeRow {
                    node_id: n,
                    position: [0.1, 0.2, 0.3],
                    alpha: 0.0,
                    beta_min: 0.0,
                    beta_max: 0.5,
                    run_length: 2,
                })
                .collect::<Vec<_>>(),
        );
        let fields: Vec<Field> = good
            .schema()
            .fields()
            .iter()
            .map(|f| f.as_ref().clone().with_nullable(true))
            .collect();
        let mut columns: Vec<ArrayRef> = good.columns().to_vec();
        let with_null = |at: usize, v: f64| -> ArrayRef {
            Arc::new(Float64Array::from(
                (0..3).map(|i| (i != at).then_some(v)).collect::<Vec<_>>(),
            ))
        };
        let index = |name: &str| good.schema().index_of(name).unwrap();
        columns[index(col::BETA_MAX)] = with_null(1, 0.5);
        columns[index(col::X)] = with_null(2, 0.1);
        RecordBatch::try_new(Arc::new(Schema::new(fields)), columns).unwrap()
    }

    #[test]
    fn a_null_in_a_required_column_names_the_column_and_row() {
        let e = decode_beta_ranges(&batch_with_nulls()).unwrap_err();
        // Columns in schema order: `x` comes before `beta_max`.
        assert_eq!((e.column.as_str(), e.row), (col::X, 2), "{e}");
        assert!(e.reason.contains("required"), "{e}");
    }
}
