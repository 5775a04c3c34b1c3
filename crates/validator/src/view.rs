//! A table in 3D: the robot at home and the table's nodes as a point cloud coloured by the share
//! of reachable orientations, optionally one point per reachable pose, as a
//! [`graspmap_view::View`] to write as `.glb`.
//!
//! Nodes of the view (the arm base frame of the table, z up, m):
//!
//! | node | what |
//! |---|---|
//! | `robot/home/<link>` | the arm at its home configuration (visual meshes where they load) |
//! | `floor` | the floor below the arm base (`floor_below_base`) |
//! | `table/nodes` | one point per node, coloured as the figures colour the reachability index: viridis, light grey for 0 |
//! | `table/poses` | with [`TableViewOptions::poses`]: one point per reachable pose, off its node along the pose's approach direction (its TCP z axis) by a quarter of the radius step, in its node's colour |

use std::path::Path;

use graspmap_kinematics::forward_kinematics;
use graspmap_kinematics::spatial::Pose;
use graspmap_robot::looks::RobotLooks;
use graspmap_table::codec::DecodeError;
use graspmap_table::schema::col;
use graspmap_table::{FileKind, GraspColumns};
use graspmap_view::{Geometry, Rgba, Triangles, View, viridis};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::checks::{manifest, robot};
use crate::{Error, Options};

/// The colour of index 0 in the figures (no reachable orientation).
pub const ZERO: Rgba = Rgba::rgb(215, 215, 215);

/// The figures' colour of reachability index `v`: [`ZERO`] for 0, else viridis.
pub fn index_colour(v: f64) -> Rgba {
    if v <= 0.0 { ZERO } else { viridis(v) }
}

/// What [`table_view`] adds beside the nodes.
#[derive(Clone, Copy, Debug, Default)]
pub struct TableViewOptions {
    /// One point per reachable pose (`table/poses`).
    pub poses: bool,
}

/// The table in `dir` in 3D (see the [module doc](self)), the robot as [`validate`](crate::validate)
/// finds it from `options` (`robot`, `package_paths`; without one, no robot is drawn). `out` is
/// the file the view is for, named in errors.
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
    let fail = |reason: String| Error::View {
        path: out.to_path_buf(),
        reason,
    };
    let mut view = View::new();
    if let Some(robot) = &robot {
        let model = &robot.arm;
        let looks = RobotLooks::load(robot, model);
        let mut data = model.new_data();
        forward_kinematics(model, &mut data, robot.home());
        let group = view.group(None, "robot").map_err(|e| fail(e.to_string()))?;
        looks
            .add_to(&mut view, Some(group), "robot/home", model, &data, 255)
            .map_err(|e| fail(e.to_string()))?;
    }
    let mut positions = Vec::new();
    let mut colours = Vec::new();
    // Node colours by id, for the poses.
    let mut by_id: Vec<Option<Rgba>> = Vec::new();
    for row in table.reader.nodes() {
        let row = row.map_err(|e| fail(e.to_string()))?;
        let c = index_colour(row.reachability_index);
        positions.push(row.position.map(|v| v as f32));
        colours.push(c);
        let id = row.node_id as usize;
        if by_id.len() <= id {
            by_id.resize(id + 1, None);
        }
        by_id[id] = Some(c);
    }
    let radius = table.meta.sampling.grid.r_step;
    let reach = positions
        .iter()
        .map(|p| Vector3::new(p[0], p[1], p[2]).cast::<f64>().norm())
        .fold(0.0, f64::max);
    let floor_z = robot.as_ref().map(|r| -r.floor_below_base());
    if let Some(z) = floor_z {
        let half = reach + 0.3;
        view.add(
            None,
            "floor",
            Pose::from_xyz_rpy([0.0, 0.0, z - 0.0005], [0.0; 3]),
            vec![Geometry::mesh(
                Triangles::cuboid(Vector3::new(half, half, 0.0005)),
                Rgba::rgb(232, 232, 226),
            )],
        )
        .map_err(|e| fail(e.to_string()))?;
    }
    let group = view.group(None, "table").map_err(|e| fail(e.to_string()))?;
    view.add(
        Some(group),
        "table/nodes",
        Pose::IDENTITY,
        vec![Geometry::Points { positions, colours }],
    )
    .map_err(|e| fail(e.to_string()))?;
    if view_options.poses {
        let offset = 0.25 * radius;
        let (mut positions, mut colours) = (Vec::new(), Vec::new());
        let n_joints = table.meta.n_joints();
        let columns = [
            col::NODE_ID,
            col::X,
            col::Y,
            col::Z,
            col::QX,
            col::QY,
            col::QZ,
            col::QW,
            col::REACHABLE,
        ];
        let batches = table
            .reader
            .projected(FileKind::Grasps, &columns)
            .map_err(|e| fail(e.to_string()))?;
        for batch in batches {
            let batch = batch.map_err(|e| fail(e.to_string()))?;
            let c = GraspColumns::new(&batch, n_joints);
            let decode = |e: DecodeError| fail(e.to_string());
            let ids = c.node_id().map_err(decode)?;
            let [x, y, z, qx, qy, qz, qw] = [col::X, col::Y, col::Z, col::QX, col::QY, col::QZ, col::QW]
                .map(|n| c.float(n));
            let (x, y, z) = (x.map_err(decode)?, y.map_err(decode)?, z.map_err(decode)?);
            let (qx, qy, qz, qw) = (
                qx.map_err(decode)?,
                qy.map_err(decode)?,
                qz.map_err(decode)?,
                qw.map_err(decode)?,
            );
            let reachable = c.reachable().map_err(decode)?;
            for i in 0..c.len() {
                if !reachable.value(i) {
                    continue;
                }
                let q = UnitQuaternion::from_quaternion(Quaternion::new(qw[i], qx[i], qy[i], qz[i]));
                let approach = q * Vector3::z();
                let p = Vector3::new(x[i], y[i], z[i]) + approach * offset;
                positions.push(p.map(|v| v as f32).into());
                colours.push(by_id.get(ids[i] as usize).copied().flatten().unwrap_or(ZERO));
            }
        }
        view.add(
            Some(group),
            "table/poses",
            Pose::IDENTITY,
            vec![Geometry::Points { positions, colours }],
        )
        .map_err(|e| fail(e.to_string()))?;
    }
    Ok(view)
}
