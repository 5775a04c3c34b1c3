//! The `grasps` file (spec §7.1): its rows as record batches and back, and typed access to
//! the columns of a batch, full or projected.

use std::sync::Arc;

use arrow_array::builder::{
    BooleanBuilder, FixedSizeListBuilder, Float64Builder, StringBuilder, UInt32Builder,
};
use arrow_array::{
    Array, ArrayRef, BooleanArray, FixedSizeListArray, Float64Array, RecordBatch, StringArray,
    UInt32Array,
};
use arrow_schema::ArrowError;

use crate::codec::{DecodeError, check_required, column, opt_f64};
use crate::rotation::Quat;
use crate::rows::{GraspRow, Status};
use crate::schema::{FileKind, col};

/// Encodes `grasps` rows as a record batch of the spec §7.1 schema. Rows are not checked here.
///
/// # Errors
///
/// [`ArrowError`] when a `q` has another length than `n_joints`.
pub fn grasps_batch(rows: &[GraspRow], n_joints: usize) -> Result<RecordBatch, ArrowError> {
    let n = rows.len();
    let u32s = |f: fn(&GraspRow) -> u32| -> ArrayRef {
        let mut b = UInt32Builder::with_capacity(n);
        rows.iter().for_each(|r| b.append_value(f(r)));
        Arc::new(b.finish())
    };
    let f64s = |f: fn(&GraspRow) -> f64| -> ArrayRef {
        let mut b = Float64Builder::with_capacity(n);
        rows.iter().for_each(|r| b.append_value(f(r)));
        Arc::new(b.finish())
    };
    let opt_f64s = |f: fn(&GraspRow) -> Option<f64>| -> ArrayRef {
        let mut b = Float64Builder::with_capacity(n);
        rows.iter().for_each(|r| b.append_option(f(r)));
        Arc::new(b.finish())
    };
    let bools = |f: fn(&GraspRow) -> bool| -> ArrayRef {
        let mut b = BooleanBuilder::with_capacity(n);
        rows.iter().for_each(|r| b.append_value(f(r)));
        Arc::new(b.finish())
    };
    let mut status = StringBuilder::with_capacity(n, n * 8);
    let mut strategy = StringBuilder::with_capacity(n, n * 8);
    for r in rows {
        status.append_value(r.status.as_str());
        strategy.append_option(r.strategy.as_deref());
    }
    let schema = FileKind::Grasps.schema(n_joints);
    let element = match schema
        .field_with_name(col::Q)
        .map(|f| f.data_type().clone())
    {
        Ok(arrow_schema::DataType::FixedSizeList(element, _)) => element,
        _ => unreachable!("the grasps schema has a fixed-size list q"),
    };
    let len = i32::try_from(n_joints)
        .map_err(|_| ArrowError::InvalidArgumentError(format!("{n_joints} joints")))?;
    let mut q =
        FixedSizeListBuilder::with_capacity(Float64Builder::with_capacity(n * n_joints), len, n)
            .with_field(element);
    for r in rows {
        match &r.q {
            Some(values) if values.len() == n_joints => {
                q.values().append_slice(values);
                q.append(true);
            }
            Some(values) => {
                return Err(ArrowError::InvalidArgumentError(format!(
                    "row ({}, {}): q has {} values, expected {n_joints}",
                    r.node_id,
                    r.orient_id,
                    values.len()
                )));
            }
            None => {
                for _ in 0..n_joints {
                    q.values().append_null();
                }
                q.append(false);
            }
        }
    }
    let columns: Vec<ArrayRef> = vec![
        u32s(|r| r.node_id),
        u32s(|r| r.orient_id),
        f64s(|r| r.position[0]),
        f64s(|r| r.position[1]),
        f64s(|r| r.position[2]),
        f64s(|r| r.r),
        f64s(|r| r.pan),
        f64s(|r| r.tilt),
        opt_f64s(|r| r.alpha),
        opt_f64s(|r| r.beta),
        f64s(|r| r.rotation.x),
        f64s(|r| r.rotation.y),
        f64s(|r| r.rotation.z),
        f64s(|r| r.rotation.w),
        bools(GraspRow::reachable),
        Arc::new(status.finish()),
        Arc::new(strategy.finish()),
        Arc::new(q.finish()),
        opt_f64s(|r| r.manipulability),
        opt_f64s(|r| r.pos_err),
        opt_f64s(|r| r.rot_err),
        u32s(|r| r.steps),
        bools(|r| r.recovered),
    ];
    RecordBatch::try_new(schema, columns)
}

/// Typed access to the columns of a `grasps` record batch (spec §7.1), full or projected
/// ([`TableReader::projected`](crate::TableReader::projected)): each accessor finds its column by name and type, and fails with a
/// [`DecodeError`] naming the column when the batch lacks it.
#[derive(Clone, Copy, Debug)]
pub struct GraspColumns<'a> {
    batch: &'a RecordBatch,
    n_joints: usize,
}

impl<'a> GraspColumns<'a> {
    /// Typed access to `batch`, a batch of a table with `n_joints` joints.
    pub fn new(batch: &'a RecordBatch, n_joints: usize) -> GraspColumns<'a> {
        GraspColumns { batch, n_joints }
    }

    /// Rows in the batch.
    pub fn len(&self) -> usize {
        self.batch.num_rows()
    }

    /// Whether the batch has no rows.
    pub fn is_empty(&self) -> bool {
        self.batch.num_rows() == 0
    }

    /// `node_id` (required, so no nulls).
    pub fn node_id(&self) -> Result<&'a [u32], DecodeError> {
        Ok(column::<UInt32Array>(self.batch, col::NODE_ID)?.values())
    }

    /// `orient_id` (required, so no nulls).
    pub fn orient_id(&self) -> Result<&'a [u32], DecodeError> {
        Ok(column::<UInt32Array>(self.batch, col::ORIENT_ID)?.values())
    }

    /// A required `Float64` column by name (`x`, `y`, `z`, `r`, `pan`, `tilt`, `qx` … `qw`: no
    /// nulls), as its values.
    pub fn float(&self, name: &str) -> Result<&'a [f64], DecodeError> {
        Ok(column::<Float64Array>(self.batch, name)?.values())
    }

    /// `reachable` (required, so no nulls).
    pub fn reachable(&self) -> Result<&'a BooleanArray, DecodeError> {
        column::<BooleanArray>(self.batch, col::REACHABLE)
    }

    /// `q`: the joint values of each row (rad or m, chain order), null for unreachable rows.
    pub fn q(&self) -> Result<JointColumn<'a>, DecodeError> {
        let list = column::<FixedSizeListArray>(self.batch, col::Q)?;
        let err = |reason: String| DecodeError {
            column: col::Q.into(),
            row: 0,
            reason,
        };
        if list.value_length() as usize != self.n_joints {
            return Err(err(format!(
                "lists have {} values, the table has {} joints",
                list.value_length(),
                self.n_joints
            )));
        }
        let values = list
            .values()
            .as_any()
            .downcast_ref::<Float64Array>()
            .ok_or_else(|| err("list values are not Float64".into()))?;
        if values.null_count() > 0 {
            // Nulls inside the lists of null rows are allowed; inside a present list they are not.
            for i in (0..list.len()).filter(|&i| !list.is_null(i)) {
                let start = list.value_offset_at(i);
                if let Some(k) = (0..self.n_joints).find(|&k| values.is_null(start + k)) {
                    return Err(DecodeError {
                        column: col::Q.into(),
                        row: i,
                        reason: format!("element {k} is null"),
                    });
                }
            }
        }
        Ok(JointColumn {
            list,
            values: values.values(),
            n_joints: self.n_joints,
        })
    }
}

/// The `q` column of a `grasps` batch ([`GraspColumns::q`]).
#[derive(Clone, Copy, Debug)]
pub struct JointColumn<'a> {
    list: &'a FixedSizeListArray,
    values: &'a [f64],
    n_joints: usize,
}

impl<'a> JointColumn<'a> {
    /// Row `i`'s joint values, `None` when the row's `q` is null. Panics when `i` is out of the
    /// batch.
    #[inline]
    pub fn get(&self, i: usize) -> Option<&'a [f64]> {
        if self.list.is_null(i) {
            return None;
        }
        let start = self.list.value_offset_at(i);
        Some(&self.values[start..start + self.n_joints])
    }
}

/// Decodes a record batch of the `grasps` schema (spec §7.1) into rows, for a table with
/// `n_joints` joints. Checks that required values are present, `status` is known, `reachable`
/// agrees with `status` and `q` elements are not null; the null rules are left to
/// [`GraspRow::check`].
///
/// # Errors
///
/// The first undecodable value, naming column and row.
pub fn decode_grasps(batch: &RecordBatch, n_joints: usize) -> Result<Vec<GraspRow>, DecodeError> {
    let node_id = column::<UInt32Array>(batch, col::NODE_ID)?;
    let orient_id = column::<UInt32Array>(batch, col::ORIENT_ID)?;
    let f = |name| column::<Float64Array>(batch, name);
    let (x, y, z, r, pan, tilt) = (
        f(col::X)?,
        f(col::Y)?,
        f(col::Z)?,
        f(col::R)?,
        f(col::PAN)?,
        f(col::TILT)?,
    );
    let (alpha, beta) = (f(col::ALPHA)?, f(col::BETA)?);
    let (qx, qy, qz, qw) = (f(col::QX)?, f(col::QY)?, f(col::QZ)?, f(col::QW)?);
    let reachable = column::<BooleanArray>(batch, col::REACHABLE)?;
    let status = column::<StringArray>(batch, col::STATUS)?;
    let strategy = column::<StringArray>(batch, col::STRATEGY)?;
    let q = column::<FixedSizeListArray>(batch, col::Q)?;
    let (manip, pos_err, rot_err) = (f(col::MANIPULABILITY)?, f(col::POS_ERR)?, f(col::ROT_ERR)?);
    let steps = column::<UInt32Array>(batch, col::STEPS)?;
    let recovered = column::<BooleanArray>(batch, col::RECOVERED)?;
    if q.value_length() as usize != n_joints {
        return Err(DecodeError {
            column: col::Q.into(),
            row: 0,
            reason: format!(
                "lists have {} values, the table has {n_joints} joints",
                q.value_length()
            ),
        });
    }
    let q_values = q
        .values()
        .as_any()
        .downcast_ref::<Float64Array>()
        .ok_or_else(|| DecodeError {
            column: col::Q.into(),
            row: 0,
            reason: "list values are not Float64".into(),
        })?;
    check_required(batch, crate::schema::GRASPS_COLUMNS)?;
    let mut rows = Vec::with_capacity(batch.num_rows());
    for i in 0..batch.num_rows() {
        let st: Status = status
            .value(i)
            .parse()
            .map_err(|e: crate::rows::UnknownStatus| DecodeError {
                column: col::STATUS.into(),
                row: i,
                reason: e.to_string(),
            })?;
        if reachable.value(i) != (st == Status::Reached) {
            return Err(DecodeError {
                column: col::REACHABLE.into(),
                row: i,
                reason: format!("is {} but status is {st}", reachable.value(i)),
            });
        }
        let joints = if q.is_null(i) {
            None
        } else {
            let start = q.value_offset_at(i);
            let mut values = Vec::with_capacity(n_joints);
            for j in start..start + n_joints {
                if q_values.is_null(j) {
                    return Err(DecodeError {
                        column: col::Q.into(),
                        row: i,
                        reason: format!("element {} is null", j - start),
                    });
                }
                values.push(q_values.value(j));
            }
            Some(values)
        };
        rows.push(GraspRow {
            node_id: node_id.value(i),
            orient_id: orient_id.value(i),
            position: [x.value(i), y.value(i), z.value(i)],
            r: r.value(i),
            pan: pan.value(i),
            tilt: tilt.value(i),
            alpha: opt_f64(alpha, i),
            beta: opt_f64(beta, i),
            rotation: Quat {
                x: qx.value(i),
                y: qy.value(i),
                z: qz.value(i),
                w: qw.value(i),
            },
            status: st,
            strategy: (!strategy.is_null(i)).then(|| strategy.value(i).to_owned()),
            q: joints,
            manipulability: opt_f64(manip, i),
            pos_err: opt_f64(pos_err, i),
            rot_err: opt_f64(rot_err, i),
            steps: steps.value(i),
            recovered: recovered.value(i),
        });
    }
    Ok(rows)
}
