//! Values between Rust and Python: JSON values both ways (a plan's `to_dict()`, a scene from a
//! dict), numpy arrays of joint values and poses, Arrow record batches as pyarrow Tables.

use std::sync::Mutex;

use arrow_array::ffi_stream::FFI_ArrowArrayStream;
use arrow_array::{RecordBatch, RecordBatchIterator};
use arrow_schema::SchemaRef;
use nalgebra::Isometry3;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyCapsule, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

use crate::errors;

/// A JSON value as Python objects: `dict`, `list`, `str`, `int`, `float`, `bool`, `None` (what
/// `json.loads` gives for the same text).
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                // A JSON number that is neither integer is an f64.
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => {
            let items = items
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(map) => {
            let d = PyDict::new(py);
            for (k, x) in map {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A Python value as JSON, for a scene given as a dict: `dict` with `str` keys, `list` or
/// `tuple`, `str`, `int`, finite `float`, `bool`, `None`, and numpy arrays and scalars (through
/// their `tolist()`). `at` is the field path so far (`obstacles[0].center`), for the error of a
/// value JSON cannot hold: a [`errors::SceneError`] naming it. Nesting deeper than
/// [`MAX_DEPTH`] is refused the same way (no scene field is deeper than 4).
pub fn py_to_json(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<Value> {
    to_json(obj, at, 0)
}

/// The deepest nesting of dicts and lists [`py_to_json`] follows: serde_json's own recursion
/// limit for text.
pub const MAX_DEPTH: usize = 128;

fn to_json(obj: &Bound<'_, PyAny>, at: &str, depth: usize) -> PyResult<Value> {
    let py = obj.py();
    if depth > MAX_DEPTH {
        return Err(errors::scene(
            py,
            at,
            &format!("nested deeper than {MAX_DEPTH} levels"),
        ));
    }
    if obj.is_none() {
        return Ok(Value::Null);
    }
    // `bool` before `int`: Python's bool is an int.
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = obj.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Err(errors::scene(py, at, "an integer beyond 64 bits"));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        let v = f.value();
        return Number::from_f64(v).map(Value::Number).ok_or_else(|| {
            errors::scene(
                py,
                at,
                &format!("must be finite numbers (got {v}; JSON holds no NaN or infinity)"),
            )
        });
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = Map::new();
        for (k, v) in d.iter() {
            let Ok(key) = k.cast::<PyString>() else {
                return Err(errors::scene(
                    py,
                    at,
                    &format!("a dict key must be a str, not {}", type_name(&k)),
                ));
            };
            let key = key.extract::<String>()?;
            let field = if at.is_empty() {
                key.clone()
            } else {
                format!("{at}.{key}")
            };
            map.insert(key, to_json(&v, &field, depth + 1)?);
        }
        return Ok(Value::Object(map));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            items.push(to_json(&item?, &format!("{at}[{i}]"), depth + 1)?);
        }
        return Ok(Value::Array(items));
    }
    // numpy arrays and scalars (np.float32, np.int64, ...) become lists and Python numbers.
    if obj.hasattr("tolist")? && obj.hasattr("dtype")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.hasattr("dtype")? {
            return to_json(&plain, at, depth + 1);
        }
    }
    Err(errors::scene(
        py,
        at,
        &format!(
            "a {} is not a scene value (use dict, list, tuple, str, int, float, bool or None)",
            type_name(obj)
        ),
    ))
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "value".to_owned())
}

/// A vector as a 1-D float64 numpy array.
pub fn vector<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A rigid transform as its 4 × 4 homogeneous matrix (float64 numpy array, rows of the
/// rotation and the translation, last row `[0, 0, 0, 1]`).
pub fn matrix<'py>(py: Python<'py>, t: &Isometry3<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let h = t.to_homogeneous();
    let rows: Vec<f64> = (0..4)
        .flat_map(|i| (0..4).map(move |j| (i, j)))
        .map(|(i, j)| h[(i, j)])
        .collect();
    PyArray1::from_vec(py, rows).reshape([4, 4])
}

/// A stream of Arrow record batches handed to pyarrow through the Arrow PyCapsule interface
/// (`__arrow_c_stream__`): pyarrow, Polars and DuckDB read it without copying. It can be read
/// once.
#[pyclass(frozen, module = "graspmap")]
pub struct ArrowStream {
    stream: Mutex<Option<FFI_ArrowArrayStream>>,
}

impl ArrowStream {
    /// The stream of `batches`, all of `schema`.
    pub fn new(schema: SchemaRef, batches: Vec<RecordBatch>) -> ArrowStream {
        let reader = RecordBatchIterator::new(batches.into_iter().map(Ok), schema);
        ArrowStream {
            stream: Mutex::new(Some(FFI_ArrowArrayStream::new(Box::new(reader)))),
        }
    }
}

#[pymethods]
impl ArrowStream {
    /// The Arrow C stream as a PyCapsule named "arrow_array_stream" (the Arrow PyCapsule
    /// interface). The schema is the table's; a requested schema is not supported.
    #[pyo3(signature = (requested_schema = None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        if requested_schema.is_some_and(|s| !s.is_none()) {
            return Err(pyo3::exceptions::PyNotImplementedError::new_err(
                "graspmap's Arrow streams come in the table's schema only",
            ));
        }
        let stream = self
            .stream
            .lock()
            .map_err(|_| {
                pyo3::exceptions::PyRuntimeError::new_err("the stream's lock is poisoned")
            })?
            .take()
            .ok_or_else(|| {
                pyo3::exceptions::PyRuntimeError::new_err("the Arrow stream was already read")
            })?;
        PyCapsule::new_with_value(py, stream, c"arrow_array_stream")
    }
}
