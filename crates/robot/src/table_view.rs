//! A grasp table in 3D: the robot at home and the table's nodes as a point cloud coloured by the
//! share of reachable orientations, optionally one point per reachable pose, as a
//! [`graspmap_view::View`] to write as `.glb` (`table-validate --glb`, Python's
//! `Table.to_glb`).
//!
//! Nodes of the view (the arm base frame of the table, z up, m):
//!
//! | node | what |
//! |---|---|
//! | `robot/home/<link>` | the arm at its home configuration ([`looks`](crate::looks)) |
//! | `floor` | the floor below the arm base (`floor_below_base`) |
//! | `table/nodes` | one point per node, coloured as the validator's figures colour the reachability index: viridis, light grey for 0 ([`reachability_colour`]) |
//! | `table/poses` | with [`TableViewOptions::poses`]: one point per reachable pose, off its node along the pose's approach direction (its TCP z axis) by a quarter of the radius step, in its node's colour |

use graspmap_kinematics::forward_kinematics;
use graspmap_kinematics::spatial::Pose;
use graspmap_table::codec::DecodeError;
use graspmap_table::schema::col;
use graspmap_table::{FileKind, GraspColumns, ReadError, TableReader};
use graspmap_view::{Geometry, Rgba, Triangles, UNREACHABLE, View, ViewError, reachability_colour};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::Robot;
use crate::looks::RobotLooks;

/// What [`table_view`] adds beside the nodes.
#[derive(Clone, Copy, Debug, Default)]
pub struct TableViewOptions {
    /// One point per reachable pose (`table/poses`).
    pub poses: bool,
}

/// Why a table's view could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TableViewError {
    /// A file of the table could not be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A column of a batch did not decode.
    #[error(transparent)]
    Decode(#[from] DecodeError),
    /// The view refused a node.
    #[error(transparent)]
    View(#[from] ViewError),
}

/// The table `reader` reads in 3D (see the [module doc](self)), with `robot` at home when given
/// (the robot the table was made for; its arm model's links).
///
/// # Errors
///
/// A file that does not read or a column that does not decode.
pub fn table_view(
    reader: &TableReader,
    robot: Option<&Robot>,
    options: TableViewOptions,
) -> Result<View, TableViewError> {
    let mut view = View::new();
    if let Some(robot) = robot {
        let model = &robot.arm;
        let looks = RobotLooks::load(robot, model);
        let mut data = model.new_data();
        forward_kinematics(model, &mut data, robot.home());
        let group = view.group(None, "robot")?;
        looks.add_to(&mut view, Some(group), "robot/home", model, &data, 255)?;
    }
    let mut positions = Vec::new();
    let mut colours = Vec::new();
    // Node colours by id, for the poses.
    let mut by_id: Vec<Option<Rgba>> = Vec::new();
    for row in reader.nodes() {
        let row = row?;
        let c = reachability_colour(row.reachability_index);
        positions.push(row.position.map(|v| v as f32));
        colours.push(c);
        let id = row.node_id as usize;
        if by_id.len() <= id {
            by_id.resize(id + 1, None);
        }
        by_id[id] = Some(c);
    }
    let radius = reader.meta().sampling.grid.r_step;
    let reach = positions
        .iter()
        .map(|p| Vector3::new(p[0], p[1], p[2]).cast::<f64>().norm())
        .fold(0.0, f64::max);
    let floor_z = robot.map(|r| -r.floor_below_base());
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
        )?;
    }
    let group = view.group(None, "table")?;
    view.add(
        Some(group),
        "table/nodes",
        Pose::IDENTITY,
        vec![Geometry::Points { positions, colours }],
    )?;
    if options.poses {
        let offset = 0.25 * radius;
        let (mut positions, mut colours) = (Vec::new(), Vec::new());
        let n_joints = reader.meta().n_joints();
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
        let batches = reader.projected(FileKind::Grasps, &columns)?;
        for batch in batches {
            let batch = batch?;
            let c = GraspColumns::new(&batch, n_joints);
            let ids = c.node_id()?;
            let [x, y, z, qx, qy, qz, qw] =
                [col::X, col::Y, col::Z, col::QX, col::QY, col::QZ, col::QW].map(|n| c.float(n));
            let (x, y, z) = (x?, y?, z?);
            let (qx, qy, qz, qw) = (qx?, qy?, qz?, qw?);
            let reachable = c.reachable()?;
            for i in 0..c.len() {
                if !reachable.value(i) {
                    continue;
                }
                let q =
                    UnitQuaternion::from_quaternion(Quaternion::new(qw[i], qx[i], qy[i], qz[i]));
                let approach = q * Vector3::z();
                let p = Vector3::new(x[i], y[i], z[i]) + approach * offset;
                positions.push(p.map(|v| v as f32).into());
                colours.push(
                    by_id
                        .get(ids[i] as usize)
                        .copied()
                        .flatten()
                        .unwrap_or(UNREACHABLE),
                );
            }
        }
        view.add(
            Some(group),
            "table/poses",
            Pose::IDENTITY,
            vec![Geometry::Points { positions, colours }],
        )?;
    }
    Ok(view)
}
