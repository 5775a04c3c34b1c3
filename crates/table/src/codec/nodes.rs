//! The `nodes` file (spec §7.2): its rows as record batches and back.

use std::sync::Arc;

use arrow_array::{ArrayRef, BooleanArray, Float64Array, RecordBatch, UInt32Array};

use crate::codec::{DecodeError, check_required, column, opt_f64};
use crate::rows::NodeRow;
use crate::schema::{FileKind, col};

/// Encodes `nodes` rows as a record batch of the spec §7.2 schema.
pub fn nodes_batch(rows: &[NodeRow]) -> RecordBatch {
    let u32s = |f: fn(&NodeRow) -> u32| -> ArrayRef {
        Arc::new(rows.iter().map(f).collect::<arrow_array::UInt32Array>())
    };
    let f64s = |f: fn(&NodeRow) -> f64| -> ArrayRef {
        Arc::new(rows.iter().map(f).collect::<arrow_array::Float64Array>())
    };
    let columns: Vec<ArrayRef> = vec![
        u32s(|r| r.node_id),
        f64s(|r| r.position[0]),
        f64s(|r| r.position[1]),
        f64s(|r| r.position[2]),
        f64s(|r| r.r),
        f64s(|r| r.pan),
        f64s(|r| r.tilt),
        u32s(|r| r.orientations_tried),
        u32s(|r| r.reachable_count),
        f64s(|r| r.reachability_index),
        Arc::new(
            rows.iter()
                .map(|r| r.max_manipulability)
                .collect::<arrow_array::Float64Array>(),
        ),
        Arc::new(
            rows.iter()
                .map(|r| Some(r.skipped_unreachable))
                .collect::<arrow_array::BooleanArray>(),
        ),
    ];
    RecordBatch::try_new(FileKind::Nodes.schema(0), columns)
        .expect("nodes columns match the nodes schema")
}

/// Decodes a record batch of the `nodes` schema (spec §7.2).
///
/// # Errors
///
/// The first undecodable value, naming column and row.
pub fn decode_nodes(batch: &RecordBatch) -> Result<Vec<NodeRow>, DecodeError> {
    let u = |name| column::<UInt32Array>(batch, name);
    let f = |name| column::<Float64Array>(batch, name);
    let (node_id, tried, count) = (
        u(col::NODE_ID)?,
        u(col::ORIENTATIONS_TRIED)?,
        u(col::REACHABLE_COUNT)?,
    );
    let (x, y, z, r, pan, tilt) = (
        f(col::X)?,
        f(col::Y)?,
        f(col::Z)?,
        f(col::R)?,
        f(col::PAN)?,
        f(col::TILT)?,
    );
    let (index, max_m) = (f(col::REACHABILITY_INDEX)?, f(col::MAX_MANIPULABILITY)?);
    let skipped = column::<BooleanArray>(batch, col::SKIPPED_UNREACHABLE)?;
    check_required(batch, crate::schema::NODES_COLUMNS)?;
    let mut rows = Vec::with_capacity(batch.num_rows());
    for i in 0..batch.num_rows() {
        rows.push(NodeRow {
            node_id: node_id.value(i),
            position: [x.value(i), y.value(i), z.value(i)],
            r: r.value(i),
            pan: pan.value(i),
            tilt: tilt.value(i),
            orientations_tried: tried.value(i),
            reachable_count: count.value(i),
            reachability_index: index.value(i),
            max_manipulability: opt_f64(max_m, i),
            skipped_unreachable: skipped.value(i),
        });
    }
    Ok(rows)
}
