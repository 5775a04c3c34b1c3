//! The Python exceptions: `graspmap.Error` and one subclass per [`ErrorKind`], with the message
//! `base-pose` prints (the error and its causes joined by `": "`), and the file and field at
//! fault as attributes.

use graspmap_query::ErrorKind;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

pyo3::create_exception!(
    graspmap,
    Error,
    PyException,
    "Any error of graspmap: bad input (a scene, a robot, a table) or an invalid option.\n\n\
     str(e) is the message base-pose prints; e.path is the file or directory at fault (or None) \
     and e.field the field or option (a dotted path such as 'obstacles[2].size', or None)."
);
pyo3::create_exception!(
    graspmap,
    SceneError,
    Error,
    "A scene that cannot be read or used: a missing file, TOML or JSON syntax, an unknown or \
     missing field, a value out of range."
);
pyo3::create_exception!(
    graspmap,
    RobotError,
    Error,
    "A robot directory that cannot be used: robot.toml or the URDF it names."
);
pyo3::create_exception!(
    graspmap,
    TableError,
    Error,
    "A table that cannot be read: no table in the directory, a layout, version or schema the \
     reader refuses, a file that cannot be decoded."
);
pyo3::create_exception!(
    graspmap,
    TableMismatchError,
    Error,
    "A table that does not belong to the robot: made for another robot, with other joints, or \
     from other robot files (a stale table)."
);
pyo3::create_exception!(
    graspmap,
    InvalidOptionError,
    Error,
    "A planner option out of its range."
);

/// `e` and its sources, joined by `": "`: what `base-pose` prints after `base-pose: error: `
/// (anyhow's `{:#}`).
pub fn message(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

/// The exception of `kind` with `message`, `path` and `field`.
pub fn raise(
    py: Python<'_>,
    kind: Option<ErrorKind>,
    message: String,
    path: Option<String>,
    field: Option<String>,
) -> PyErr {
    let err = match kind {
        Some(ErrorKind::Scene) => SceneError::new_err(message),
        Some(ErrorKind::Robot) => RobotError::new_err(message),
        Some(ErrorKind::Table) => TableError::new_err(message),
        Some(ErrorKind::TableMismatch) => TableMismatchError::new_err(message),
        Some(ErrorKind::InvalidOption) => InvalidOptionError::new_err(message),
        // A kind added to the crate after this binding: the base class still catches it.
        _ => Error::new_err(message),
    };
    let value = err.value(py);
    if let Err(e) = value
        .setattr("path", path)
        .and_then(|()| value.setattr("field", field))
    {
        return e;
    }
    err
}

/// The Python exception of a query error.
pub fn query(py: Python<'_>, e: &graspmap_query::Error) -> PyErr {
    raise(
        py,
        Some(e.kind()),
        message(e),
        e.path().map(|p| p.display().to_string()),
        e.field().map(str::to_owned),
    )
}

/// The Python exception of a table reader's error (a table file that fails the reader's checks
/// while its rows are read): a [`TableError`]. The reader's message names the file and holds its
/// cause, so it is shown as it is (as the query crate shows it).
pub fn table(py: Python<'_>, dir: &std::path::Path, e: &graspmap_table::ReadError) -> PyErr {
    raise(
        py,
        Some(ErrorKind::Table),
        e.to_string(),
        Some(dir.display().to_string()),
        None,
    )
}

/// A [`SceneError`] for a scene given as a Python value that JSON cannot hold.
pub fn scene(py: Python<'_>, field: &str, problem: &str) -> PyErr {
    let shown = if field.is_empty() { "." } else { field };
    raise(
        py,
        Some(ErrorKind::Scene),
        format!("<scene>: {shown}: {problem}"),
        None,
        Some(shown.to_owned()),
    )
}

/// Adds the exceptions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("RobotError", py.get_type::<RobotError>())?;
    m.add("TableError", py.get_type::<TableError>())?;
    m.add("TableMismatchError", py.get_type::<TableMismatchError>())?;
    m.add("InvalidOptionError", py.get_type::<InvalidOptionError>())?;
    Ok(())
}
