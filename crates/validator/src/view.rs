//! `table-validate --glb`: the table in 3D ([`graspmap_robot::table_view`]) with the robot the
//! validator checked it against.

use std::path::Path;

use graspmap_robot::Robot;
use graspmap_robot::table_view::{TableViewOptions, table_view as view_of};
use graspmap_table::TableReader;
use graspmap_view::View;

use crate::Error;

/// The table in `dir` in 3D ([`graspmap_robot::table_view`]) with `robot` at home (the one
/// [`validate_with_robot`](crate::validate_with_robot) returns; none drawn without one). `out`
/// is the file the view is for, named in errors.
///
/// # Errors
///
/// [`Error::Open`] for a table that does not open, [`Error::View`] for rows that do not decode.
pub fn table_view(
    dir: &Path,
    robot: Option<&Robot>,
    view_options: TableViewOptions,
    out: &Path,
) -> Result<View, Error> {
    let reader = TableReader::open(dir).map_err(|source| Error::Open {
        dir: dir.to_path_buf(),
        source,
    })?;
    view_of(&reader, robot, view_options).map_err(|e| Error::View {
        path: out.to_path_buf(),
        reason: e.to_string(),
    })
}
