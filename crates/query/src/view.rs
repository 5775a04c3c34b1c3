//! A plan in 3D: the scene, the robot at each returned pose, the grasp frames, the start, the
//! drive, and the candidates the query weighed, as a [`graspmap_view::View`] to write as `.glb`.
//!
//! The view's nodes (world frame, z up, m; the file's root turns it to glTF's y up):
//!
//! | node | what |
//! |---|---|
//! | `scene/floor`, `scene/map` | the floor; a map's occupied cells dark, unknown cells grey |
//! | `scene/<obstacle>` | each obstacle: a box, a cylinder, a mesh's convex pieces (what is checked) |
//! | `object/pick`, `object/place` | the object at the pick, and faint at the place |
//! | `start` | the start: its footprint outline and axes |
//! | `robot/<phase>/<link>` | the robot at the returned pose (the whole-body pose when refined) |
//! | `robot/<phase>-table/<link>` | faint: the table's pose, where the whole body moved off it |
//! | `hand/<phase>` | the hand (TCP) frame by forward kinematics of the solid robot |
//! | `grasp/<phase>` | the grasp frame the object asks for (`hand_in_world` of the JSON) |
//! | `footprint/<phase>` | the footprint outline at the base pose |
//! | `drive/<phase>` | the drive to the pose on a map: from the start, or from the pick |
//! | `alternatives/<k>/<phase>/<link>`, `alternatives/<k>/<phase>-footprint` | faint: the `k`-th alternative (`--top`), `k` from 1 in rank order |
//! | `candidates/<phase>/<verdict>` | the surveyed candidates ([`Planner::survey`]) at the object's height: feasible ones coloured by score (viridis, best yellow), the others by the check that refused them |
//!
//! `<phase>` is `pick` or `place`. The robot is drawn with its visual meshes where they load,
//! else its collision geometry ([`graspmap_robot::looks`]). A plan made without refinement has
//! no joint values of its own: its robot stands in the table's stored solution of the row looked
//! up, whose hand lies within the look-up tolerance of the grasp.

use graspmap_geometry::{ConvexHull, Pose};
use graspmap_kinematics::forward_kinematics;
use graspmap_robot::looks::RobotLooks;
use graspmap_view::{Geometry, NodeId, Rgba, Triangles, View, ViewError, viridis};
use nalgebra::{Isometry3, Vector3};

use crate::map::Cell;
use crate::plan::{Phase, Placement, Plan};
use crate::planner::Planner;
use crate::scene::{ObstacleShape, Scene};
use crate::survey::Verdict;
use crate::{BasePose, MobileRobot};

/// Obstacles.
pub const OBSTACLE: Rgba = Rgba::rgb(158, 120, 84);
/// The object.
pub const OBJECT: Rgba = Rgba::rgb(240, 140, 30);
/// The floor.
pub const FLOOR: Rgba = Rgba::rgb(232, 232, 226);
/// A map's occupied cells.
pub const OCCUPIED: Rgba = Rgba::rgb(55, 55, 60);
/// A map's unknown cells.
pub const UNKNOWN: Rgba = Rgba::rgb(150, 150, 158);
/// The start, the drive.
pub const DRIVE: Rgba = Rgba::rgb(30, 110, 230);
/// A footprint outline at a returned pose.
pub const FOOTPRINT: Rgba = Rgba::rgb(20, 150, 70);
/// The opacity of a faint robot or object.
pub const FAINT: u8 = 70;

/// The colour of a refused candidate by its verdict (a feasible one is coloured by score).
pub fn verdict_colour(v: Verdict) -> Rgba {
    match v {
        Verdict::Feasible => viridis(1.0),
        Verdict::Reach => Rgba::rgb(190, 190, 190),
        Verdict::Footprint => Rgba::rgb(220, 40, 40),
        Verdict::Refinement => Rgba::rgb(150, 60, 200),
        Verdict::Arm => Rgba::rgb(245, 130, 0),
        Verdict::Tolerance => Rgba::rgb(230, 80, 160),
    }
}

/// The whole-body model of `robot` (base x, y, yaw, the torso lift, the arm), whose links a view
/// draws.
fn whole_body_model(robot: &MobileRobot) -> &graspmap_kinematics::Model {
    &robot
        .kinematics()
        .mobile
        .as_ref()
        .expect("a MobileRobot is loaded from a [mobile] section")
        .model
}

/// The looks of `robot`'s whole-body model ([`RobotLooks::load`]): what [`plan_view`] takes.
pub fn looks(robot: &MobileRobot) -> RobotLooks {
    RobotLooks::load(robot.kinematics(), whole_body_model(robot))
}

/// Of `planners` (one per arm, as [`plan_with_arms`](crate::plan_with_arms) takes them), the one
/// whose arm serves `plan` ([`Plan::arm`]); the first when none does.
///
/// # Panics
///
/// With no planner.
pub fn planner_for<'p, 'a>(planners: &'p [Planner<'a>], plan: &Plan) -> &'p Planner<'a> {
    planners
        .iter()
        .find(|p| p.robot().arm == plan.arm)
        .unwrap_or(&planners[0])
}

/// What [`plan_view`] draws beside the scene and the robot.
#[derive(Clone, Copy, Debug)]
pub struct ViewOptions {
    /// Survey and draw the candidates of each phase's grasp (default on). Without a plan the
    /// first grasp's pick candidates are drawn, to show why none was chosen.
    pub candidates: bool,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions { candidates: true }
    }
}

fn pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from_isometry(iso)
}

/// The base pose as a pose at floor level.
fn base_pose(b: &BasePose) -> Pose {
    Pose::from_xyz_rpy([b.x, b.y, 0.0], [0.0, 0.0, b.yaw])
}

/// `plan` of `scene` in 3D (see the [module doc](self)); `planner` made it (for a plan of
/// several arms, [`planner_for`]), `looks` are its robot's ([`looks`]).
///
/// # Errors
///
/// The view's: a node name used twice (an obstacle named like another), geometry that is not
/// finite.
pub fn plan_view(
    planner: &Planner<'_>,
    scene: &Scene,
    plan: &Plan,
    looks: &RobotLooks,
    options: ViewOptions,
) -> Result<View, ViewError> {
    let mut view = View::new();
    add_scene(&mut view, scene)?;
    let robot = planner.robot();
    let outline = |b: &BasePose| {
        let mut pts: Vec<Vector3<f64>> = robot
            .footprint_at(b, 0.0)
            .iter()
            .map(|p| Vector3::new(p.x, p.y, 0.01))
            .collect();
        pts.push(pts[0]);
        pts
    };
    let start = view.add(None, "start", base_pose(&scene.start), Geometry::axes(0.3))?;
    let start_outline = outline(&scene.start)
        .iter()
        .map(|p| base_pose(&scene.start).inverse().transform_point(p))
        .collect::<Vec<_>>();
    view.add(
        Some(start),
        "start/footprint",
        Pose::IDENTITY,
        vec![Geometry::polyline(&start_outline, DRIVE)],
    )?;
    let groups = Groups::new(&mut view)?;
    for placement in [&plan.pick, &plan.place].into_iter().flatten() {
        add_placement(&mut view, &groups, planner, looks, placement, &outline)?;
    }
    add_alternatives(&mut view, planner, looks, plan, &outline)?;
    if options.candidates {
        let asked: Vec<(Phase, (usize, f64))> = match (&plan.pick, &plan.place) {
            (Some(p), place) => std::iter::once((Phase::Pick, p.grasp))
                .chain(place.iter().map(|q| (Phase::Place, q.grasp)))
                .collect(),
            (None, _) => vec![(Phase::Pick, (0, 0.0))],
        };
        let group = view.group(None, "candidates")?;
        for (phase, grasp) in asked {
            let hand = match phase {
                Phase::Pick => scene.object.pick,
                Phase::Place => scene.object.place.unwrap_or(scene.object.pick),
            };
            add_candidates(
                &mut view,
                group,
                phase,
                &planner.survey(scene, phase, grasp),
                hand.translation.z,
            )?;
        }
    }
    Ok(view)
}

/// The top-level groups of the robot poses.
struct Groups {
    robot: NodeId,
    hand: NodeId,
    grasp: NodeId,
    footprint: NodeId,
    drive: NodeId,
}

impl Groups {
    fn new(view: &mut View) -> Result<Groups, ViewError> {
        Ok(Groups {
            robot: view.group(None, "robot")?,
            hand: view.group(None, "hand")?,
            grasp: view.group(None, "grasp")?,
            footprint: view.group(None, "footprint")?,
            drive: view.group(None, "drive")?,
        })
    }
}

/// The arm joints of `p`: its refined `q`, else (without refinement) the table's own solution of
/// the row looked up, whose hand lies within the look-up tolerance of the grasp.
fn arm_q(planner: &Planner<'_>, p: &Placement, q: Option<&Vec<f64>>) -> Vec<f64> {
    q.cloned()
        .or_else(|| planner.index().seed(&p.lookup))
        .unwrap_or_else(|| planner.robot().kinematics().home().to_vec())
}

/// The pose drawn solid for `p`: the whole-body refinement's when there is one, else the
/// table's; base, lift (m), arm joints and the drive to it.
fn solid<'p>(
    planner: &Planner<'_>,
    p: &'p Placement,
) -> (BasePose, f64, Vec<f64>, Option<&'p [BasePose]>) {
    match &p.whole_body {
        Some(wb) => (wb.base, wb.lift, wb.q.clone(), wb.drive.as_deref()),
        None => (
            p.base,
            p.lift,
            arm_q(planner, p, p.q.as_ref()),
            p.drive.as_deref(),
        ),
    }
}

/// The robot at a base pose, its arm base lifted `lift` (m), the arm at `q`: the whole-body
/// model's forward kinematics in `data` (base x, y, yaw, the torso lift's joint if the model has
/// it, the arm), and its TCP in the world. `node` names the pose in an error.
fn place_robot(
    planner: &Planner<'_>,
    data: &mut graspmap_kinematics::Data,
    base: &BasePose,
    lift: f64,
    q: &[f64],
    node: &str,
) -> Result<Pose, ViewError> {
    let robot = planner.robot();
    let model = whole_body_model(robot);
    let mut z = vec![base.x, base.y, base.yaw];
    if let Some(t) = &robot.torso {
        z.push(t.value(lift));
    }
    z.extend_from_slice(q);
    if z.len() != model.dof() {
        return Err(ViewError::BadGeometry {
            node: node.to_owned(),
            what: format!(
                "the whole-body model has {} joints, the pose gives {}",
                model.dof(),
                z.len()
            ),
        });
    }
    Ok(*forward_kinematics(model, data, &z))
}

fn add_placement(
    view: &mut View,
    groups: &Groups,
    planner: &Planner<'_>,
    looks: &RobotLooks,
    p: &Placement,
    outline: &dyn Fn(&BasePose) -> Vec<Vector3<f64>>,
) -> Result<(), ViewError> {
    let name = p.phase.as_str();
    let model = whole_body_model(planner.robot());
    let mut data = model.new_data();
    if p.whole_body.is_some() {
        let prefix = format!("robot/{name}-table");
        let q = arm_q(planner, p, p.q.as_ref());
        place_robot(planner, &mut data, &p.base, p.lift, &q, &prefix)?;
        looks.add_to(view, Some(groups.robot), &prefix, model, &data, FAINT)?;
    }
    let (base, lift, q, drive) = solid(planner, p);
    let prefix = format!("robot/{name}");
    let tcp = place_robot(planner, &mut data, &base, lift, &q, &prefix)?;
    looks.add_to(view, Some(groups.robot), &prefix, model, &data, 255)?;
    view.add(
        Some(groups.hand),
        format!("hand/{name}"),
        tcp,
        Geometry::axes(0.1),
    )?;
    view.add(
        Some(groups.grasp),
        format!("grasp/{name}"),
        pose(&p.hand_in_world),
        Geometry::axes(0.15),
    )?;
    view.add(
        Some(groups.footprint),
        format!("footprint/{name}"),
        Pose::IDENTITY,
        vec![Geometry::polyline(&outline(&base), FOOTPRINT)],
    )?;
    if let Some(d) = drive.filter(|d| d.len() > 1) {
        let pts: Vec<Vector3<f64>> = d.iter().map(|b| Vector3::new(b.x, b.y, 0.02)).collect();
        view.add(
            Some(groups.drive),
            format!("drive/{name}"),
            Pose::IDENTITY,
            vec![Geometry::polyline(&pts, DRIVE)],
        )?;
    }
    Ok(())
}

/// The alternatives of a plan (`--top K`), faint: `alternatives/<k>/<phase>/<link>` and the
/// footprint `alternatives/<k>/<phase>-footprint`, `k` from 1 in rank order.
fn add_alternatives(
    view: &mut View,
    planner: &Planner<'_>,
    looks: &RobotLooks,
    plan: &Plan,
    outline: &dyn Fn(&BasePose) -> Vec<Vector3<f64>>,
) -> Result<(), ViewError> {
    if plan.alternatives.is_empty() {
        return Ok(());
    }
    let model = whole_body_model(planner.robot());
    let mut data = model.new_data();
    let group = view.group(None, "alternatives")?;
    for (k, alt) in plan.alternatives.iter().enumerate() {
        let rank = view.group(Some(group), format!("alternatives/{}", k + 1))?;
        for p in std::iter::once(&alt.pick).chain(&alt.place) {
            let prefix = format!("alternatives/{}/{}", k + 1, p.phase.as_str());
            let (base, lift, q, _) = solid(planner, p);
            place_robot(planner, &mut data, &base, lift, &q, &prefix)?;
            looks.add_to(view, Some(rank), &prefix, model, &data, FAINT)?;
            view.add(
                Some(rank),
                format!("{prefix}-footprint"),
                Pose::IDENTITY,
                vec![Geometry::polyline(
                    &outline(&base),
                    FOOTPRINT.with_alpha(160),
                )],
            )?;
        }
    }
    Ok(())
}

fn add_scene(view: &mut View, scene: &Scene) -> Result<(), ViewError> {
    let group = view.group(None, "scene")?;
    // The floor: the map's extent, else a square around everything in the scene.
    if let Some(map) = &scene.map {
        let info = map.info();
        let (w, h) = map.size();
        let r = info.resolution;
        let mut floor =
            Triangles::cuboid(Vector3::new(0.5 * w as f64 * r, 0.5 * h as f64 * r, 0.0005));
        floor = floor.transformed(&Pose::from_xyz_rpy(
            [0.5 * w as f64 * r, 0.5 * h as f64 * r, -0.0005],
            [0.0; 3],
        ));
        let origin = Pose::from_xyz_rpy(
            [info.origin[0], info.origin[1], 0.0],
            [0.0, 0.0, info.origin[2]],
        );
        view.add(
            Some(group),
            "scene/floor",
            origin,
            vec![Geometry::mesh(floor, FLOOR)],
        )?;
        let (mut occupied, mut unknown) = (Triangles::default(), Triangles::default());
        // One box per run of like cells along a row: walls as blocks 5 cm high.
        for j in 0..h {
            let mut i = 0;
            while i < w {
                let kind = map.cell(i, j);
                let mut end = i + 1;
                while end < w && map.cell(end, j) == kind {
                    end += 1;
                }
                let target = match kind {
                    Cell::Occupied => Some(&mut occupied),
                    Cell::Unknown => Some(&mut unknown),
                    Cell::Free => None,
                };
                if let Some(t) = target {
                    let half = Vector3::new(0.5 * (end - i) as f64 * r, 0.5 * r, 0.025);
                    let c = [0.5 * (i + end) as f64 * r, (j as f64 + 0.5) * r, 0.025];
                    t.append(
                        &Triangles::cuboid(half).transformed(&Pose::from_xyz_rpy(c, [0.0; 3])),
                    );
                }
                i = end;
            }
        }
        view.add(
            Some(group),
            "scene/map",
            origin,
            vec![
                Geometry::mesh(occupied, OCCUPIED),
                Geometry::mesh(unknown, UNKNOWN),
            ],
        )?;
    } else {
        let mut pts = vec![
            Vector3::new(scene.start.x, scene.start.y, 0.0),
            scene.object.pick.translation.vector,
        ];
        pts.extend(scene.object.place.map(|p| p.translation.vector));
        for o in &scene.obstacles {
            let b = o.shape.bounding_box();
            pts.push(b.centre);
        }
        let lo = pts
            .iter()
            .fold(Vector3::repeat(f64::INFINITY), |a, p| a.inf(p));
        let hi = pts
            .iter()
            .fold(Vector3::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
        let c = 0.5 * (lo + hi);
        let half = 0.5 * (hi - lo).xy().max() + 1.5;
        view.add(
            Some(group),
            "scene/floor",
            Pose::from_xyz_rpy([c.x, c.y, -0.0005], [0.0; 3]),
            vec![Geometry::mesh(
                Triangles::cuboid(Vector3::new(half, half, 0.0005)),
                FLOOR,
            )],
        )?;
    }
    for o in &scene.obstacles {
        let name = format!("scene/{}", o.name);
        match &o.shape {
            ObstacleShape::Box { center, size, yaw } => view.add(
                Some(group),
                name,
                Pose::from_xyz_rpy(*center, [0.0, 0.0, *yaw]),
                vec![Geometry::mesh(
                    Triangles::cuboid(Vector3::from(*size) * 0.5),
                    OBSTACLE,
                )],
            )?,
            ObstacleShape::Cylinder {
                center,
                radius,
                height,
            } => view.add(
                Some(group),
                name,
                Pose::from_xyz_rpy(*center, [0.0; 3]),
                vec![Geometry::mesh(
                    Triangles::cylinder(*radius, *height),
                    OBSTACLE,
                )],
            )?,
            ObstacleShape::Mesh(m) => {
                let mut t = Triangles::default();
                for piece in m.piece_vertices() {
                    t.append(&Triangles::from_hull(&ConvexHull::new(piece)));
                }
                view.add(
                    Some(group),
                    name,
                    Pose::IDENTITY,
                    vec![Geometry::mesh(t, OBSTACLE)],
                )?
            }
        };
    }
    let object = view.group(None, "object")?;
    let cube = std::sync::Arc::new(Triangles::cuboid(Vector3::from(scene.object.size) * 0.5));
    view.add(
        Some(object),
        "object/pick",
        pose(&scene.object.pick),
        vec![Geometry::mesh(cube.clone(), OBJECT)],
    )?;
    if let Some(place) = &scene.object.place {
        view.add(
            Some(object),
            "object/place",
            pose(place),
            vec![Geometry::mesh(cube, OBJECT.with_alpha(FAINT + 40))],
        )?;
    }
    Ok(())
}

fn add_candidates(
    view: &mut View,
    group: NodeId,
    phase: Phase,
    surveyed: &[crate::survey::Surveyed],
    height: f64,
) -> Result<(), ViewError> {
    let phase_group = view.group(Some(group), format!("candidates/{}", phase.as_str()))?;
    let feasible: Vec<f64> = surveyed
        .iter()
        .filter(|s| s.verdict == Verdict::Feasible)
        .filter_map(|s| s.score)
        .collect();
    let lo = feasible.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = feasible.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for verdict in Verdict::ALL {
        let (mut positions, mut colours) = (Vec::new(), Vec::new());
        for s in surveyed.iter().filter(|s| s.verdict == verdict) {
            positions.push([s.base.x as f32, s.base.y as f32, height as f32]);
            colours.push(match (verdict, s.score) {
                (Verdict::Feasible, Some(score)) if hi > lo => viridis((hi - score) / (hi - lo)),
                _ => verdict_colour(verdict),
            });
        }
        if positions.is_empty() {
            continue;
        }
        view.add(
            Some(phase_group),
            format!("candidates/{}/{}", phase.as_str(), verdict.as_str()),
            Pose::IDENTITY,
            vec![Geometry::Points { positions, colours }],
        )?;
    }
    Ok(())
}
