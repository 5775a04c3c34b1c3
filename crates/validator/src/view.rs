//! `table-validate --glb`: the table in 3D ([`graspmap_robot::table_view`]) with the robot the
//! validator checks it against.

use std::path::Path;

use graspmap_robot::table_view::{TableViewOptions, table_view as view_of};
use graspmap_view::View;

use crate::checks::{manifest, robot};
use crate::{Error, Options};

/// The table in `dir` in 3D ([`graspmap_robot::table_view`]), the robot found as
/// [`validate`](crate::validate) finds it from `options` (`robot`, `package_paths`; without
/// one, no robot is drawn). `out` is the file the view is for, named in errors.
///
/// # Errors
///
/// [`Error::Open`] for a table that does not open, [`Error::Robot`] for a robot that does not
/// load, [`Error::View`] for rows that do not decode.
pub fn table_view(
    dir: &Path,
    options: &Options,
    view_options: TableViewOptions,
    out: &Path,
) -> Result<View, Error> {
    let (table, _) = manifest::open(dir)?;
    let (robot, _) = robot::load(&table, options)?;
    view_of(&table.reader, robot.as_ref(), view_options).map_err(|e| Error::View {
        path: out.to_path_buf(),
        reason: e.to_string(),
    })
}
