//! What a robot looks like in a 3D view: each link's visual meshes where the URDF has loadable
//! ones, else its collision geometry, placed by forward kinematics of a model built from the
//! same URDF.
//!
//! A link's `<visual>` elements are used when every one of them loads: a mesh file (STL, OBJ or
//! Collada) found through the robot's package paths, or a primitive. When one does not (a
//! missing file, a texture-only format), the link is shown by its collision geometry — the
//! meshes the model checks, or its primitives — and [`RobotLooks::notes`] says so. Colours are
//! the URDF's material colours (named materials resolved), else grey.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use graspmap_kinematics::spatial::Pose;
use graspmap_kinematics::{Data, Model, TriMesh};
use graspmap_view::{Geometry, NodeId, Rgba, Triangles, View, ViewError};
use nalgebra::Vector3;

use crate::Robot;

/// The colour of a link whose URDF gives none.
pub const DEFAULT_LINK_COLOUR: Rgba = Rgba::rgb(175, 178, 185);

/// Where a link's look came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LookSource {
    /// Its `<visual>` elements.
    Visual,
    /// Its collision geometry (no visual, or one that did not load).
    Collision,
}

/// One link's look: triangles in the link frame with their colours.
#[derive(Clone, Debug)]
pub struct LinkLook {
    /// Where it came from.
    pub source: LookSource,
    /// Triangles (m, link frame) and colours.
    pub parts: Vec<(Arc<Triangles>, Rgba)>,
}

/// The looks of one model's links (see the [module doc](self)).
#[derive(Clone, Debug)]
pub struct RobotLooks {
    /// By index into the model's [`links`](Model::links); `None` for a link with nothing to show.
    pub links: Vec<Option<LinkLook>>,
    /// Visual elements that did not load (the link then shows its collision geometry), one line
    /// each.
    pub notes: Vec<String>,
}

/// A URDF colour as sRGB bytes.
fn colour(c: &urdf_rs::Color) -> Rgba {
    let b = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    let [r, g, bl, a] = c.rgba.0;
    Rgba {
        r: b(r),
        g: b(g),
        b: b(bl),
        a: b(a),
    }
}

fn pose_of(p: &urdf_rs::Pose) -> Pose {
    Pose::from_xyz_rpy(p.xyz.0, p.rpy.0)
}

impl RobotLooks {
    /// One line for [`RobotLooks::notes`], `None` without any: how many links show their
    /// collision geometry because a visual did not load, and the first reason.
    pub fn summary(&self) -> Option<String> {
        match self.notes.as_slice() {
            [] => None,
            [one] => Some(one.clone()),
            [first, rest @ ..] => Some(format!("{first}; and {} more like it", rest.len())),
        }
    }

    /// The looks of `model`'s links, a model built from `robot`'s URDF (its arm, or its
    /// whole-body model). Mesh files are read once each.
    pub fn load(robot: &Robot, model: &Model) -> RobotLooks {
        let mut notes = Vec::new();
        let urdf = match urdf_rs::read_from_string(&robot.urdf_text) {
            Ok(u) => Some(u),
            Err(e) => {
                notes.push(format!("the URDF's visuals could not be read ({e})"));
                None
            }
        };
        let materials: HashMap<&str, Rgba> = urdf
            .iter()
            .flat_map(|u| &u.materials)
            .filter_map(|m| Some((m.name.as_str(), colour(m.color.as_ref()?))))
            .collect();
        let links_by_name: HashMap<&str, &urdf_rs::Link> = urdf
            .iter()
            .flat_map(|u| &u.links)
            .map(|l| (l.name.as_str(), l))
            .collect();
        let base_dir = robot.urdf_path.parent().map(PathBuf::from);
        let mut files: HashMap<(PathBuf, [u64; 3]), Option<Arc<TriMesh>>> = HashMap::new();
        let mut load_mesh = |uri: &str, scale: [f64; 3]| -> Result<Arc<TriMesh>, String> {
            let path = robot
                .resolver
                .resolve(uri, base_dir.as_deref())
                .map_err(|e| e.to_string())?;
            let key = (path.clone(), scale.map(f64::to_bits));
            if let Some(m) = files.get(&key) {
                return m
                    .clone()
                    .ok_or_else(|| format!("{} did not load", path.display()));
            }
            let m = TriMesh::from_file(&path).map(|m| Arc::new(m.scaled(scale)));
            files.insert(key, m.as_ref().ok().cloned());
            m.map_err(|e| e.to_string())
        };
        let mut links = Vec::with_capacity(model.links().len());
        for (li, link) in model.links().iter().enumerate() {
            let visual = links_by_name
                .get(link.name.as_str())
                .map(|l| l.visual.as_slice())
                .unwrap_or_default();
            let mut parts = Vec::new();
            let mut failed = None;
            for v in visual {
                let local = pose_of(&v.origin);
                let shape = match &v.geometry {
                    urdf_rs::Geometry::Box { size } => Ok(Triangles::cuboid(
                        Vector3::new(size.0[0], size.0[1], size.0[2]) * 0.5,
                    )),
                    urdf_rs::Geometry::Cylinder { radius, length } => {
                        Ok(Triangles::cylinder(*radius, *length))
                    }
                    urdf_rs::Geometry::Capsule { radius, length } => {
                        Ok(Triangles::capsule(*radius, *length))
                    }
                    urdf_rs::Geometry::Sphere { radius } => Ok(Triangles::sphere(*radius)),
                    urdf_rs::Geometry::Mesh { filename, scale } => {
                        let scale = scale.map_or([1.0; 3], |s| s.0);
                        load_mesh(filename, scale)
                            .map(|m| Triangles::from_mesh(&m))
                            .map_err(|e| format!("{filename}: {e}"))
                    }
                };
                match shape {
                    Ok(t) => {
                        let c = v
                            .material
                            .as_ref()
                            .and_then(|m| {
                                m.color
                                    .as_ref()
                                    .map(colour)
                                    .or_else(|| materials.get(m.name.as_str()).copied())
                            })
                            .unwrap_or(DEFAULT_LINK_COLOUR);
                        parts.push((Arc::new(t.transformed(&local)), c));
                    }
                    Err(e) => {
                        failed = Some(e);
                        break;
                    }
                }
            }
            if let Some(e) = &failed {
                notes.push(format!(
                    "link `{}`: a visual did not load ({e}); its collision geometry is shown",
                    link.name
                ));
            }
            let look = if failed.is_none() && !parts.is_empty() {
                Some(LinkLook {
                    source: LookSource::Visual,
                    parts,
                })
            } else {
                collision_look(model, li)
            };
            links.push(look);
        }
        RobotLooks { links, notes }
    }

    /// Adds the robot at `data` (forward kinematics of the model these looks were loaded for,
    /// base frame = `parent`'s frame) as node `prefix` below `parent`, with one node per link
    /// shown, `prefix/<link>`, at the link frame. `alpha` below 255 makes every part that faint.
    ///
    /// # Errors
    ///
    /// The view's: a name already used.
    pub fn add_to(
        &self,
        view: &mut View,
        parent: Option<NodeId>,
        prefix: &str,
        model: &Model,
        data: &Data,
        alpha: u8,
    ) -> Result<NodeId, ViewError> {
        let group = view.group(parent, prefix)?;
        for (link, look) in model.links().iter().zip(&self.links) {
            let Some(look) = look else { continue };
            let pose = data.body(link.body).mul(&link.offset);
            let geometry = look
                .parts
                .iter()
                .map(|(t, c)| {
                    let a = (u16::from(c.a) * u16::from(alpha) / 255) as u8;
                    Geometry::mesh(t.clone(), c.with_alpha(a))
                })
                .collect();
            view.add(
                Some(group),
                format!("{prefix}/{}", link.name),
                pose,
                geometry,
            )?;
        }
        Ok(group)
    }
}

/// Link `li`'s collision geometry in its link frame: its collision meshes whole, and the
/// primitives that are no mesh's pieces.
fn collision_look(model: &Model, li: usize) -> Option<LinkLook> {
    let link = &model.links()[li];
    let to_link = link.offset.inverse();
    let mut parts = Vec::new();
    let mut from_meshes = Vec::new();
    for m in model.collision_meshes() {
        if m.link == link.name {
            from_meshes.extend(m.shapes.iter().copied());
            let t = Triangles::from_mesh(&m.mesh).transformed(&to_link);
            parts.push((Arc::new(t), DEFAULT_LINK_COLOUR));
        }
    }
    for (si, s) in model.shapes().iter().enumerate() {
        if s.link != li || from_meshes.contains(&si) {
            continue;
        }
        if let Some(t) = Triangles::from_shape(&s.geometry) {
            let t = t.transformed(&to_link.mul(&s.local));
            parts.push((Arc::new(t), DEFAULT_LINK_COLOUR));
        }
    }
    (!parts.is_empty()).then_some(LinkLook {
        source: LookSource::Collision,
        parts,
    })
}

#[cfg(test)]
mod unit {
    use super::*;

    /// A binary STL of the triangles `tris` (m).
    fn stl(tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b.extend((tris.len() as u32).to_le_bytes());
        for t in tris {
            b.extend([0u8; 12]);
            for v in t {
                for c in v {
                    b.extend(c.to_le_bytes());
                }
            }
            b.extend([0u8; 2]);
        }
        b
    }

    #[test]
    fn visuals_that_load_are_drawn_in_their_colour_and_the_others_by_their_collision() {
        // Link `a` has an STL visual placed by its origin with a named material; link `b`'s
        // visual names a file that is not there, so `b` is drawn by its collision box.
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path();
        std::fs::write(
            p.join("part.stl"),
            stl(&[[[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]]]),
        )
        .unwrap();
        std::fs::write(
            p.join("two.urdf"),
            r#"<robot name="two">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="a">
    <visual><origin xyz="0 0 0.5" rpy="0 0 0"/><geometry><mesh filename="part.stl"/></geometry>
      <material name="red"/></visual>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>
  <link name="b">
    <visual><geometry><mesh filename="missing.stl"/></geometry></visual>
    <collision><origin xyz="0.2 0 0" rpy="0 0 0"/><geometry><box size="0.1 0.2 0.3"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#,
        )
        .unwrap();
        std::fs::write(
            p.join("robot.toml"),
            "name = \"two\"\nurdf = \"two.urdf\"\nbase_link = \"a\"\ntip_link = \"b\"\nhome = [0.0]\n\
             floor_below_base = 0.0\n[collision]\nallowed = [[\"a\", \"floor\"], [\"b\", \"floor\"]]\n",
        )
        .unwrap();
        let robot = Robot::from_dir(p).unwrap();
        let looks = RobotLooks::load(&robot, &robot.arm);
        let by_name = |n: &str| {
            let i = robot.arm.link_index(n).unwrap();
            looks.links[i].as_ref().unwrap()
        };
        let a = by_name("a");
        assert_eq!(a.source, LookSource::Visual);
        assert_eq!(a.parts.len(), 1);
        let (t, c) = &a.parts[0];
        assert_eq!(*c, Rgba::rgb(255, 0, 0));
        // The visual origin moves the triangle up by 0.5 m in the link frame.
        assert_eq!(t.positions[1], [0.1, 0.0, 0.5]);
        let b = by_name("b");
        assert_eq!(b.source, LookSource::Collision);
        // The box of 0.1 × 0.2 × 0.3 m at x = 0.2 in b's frame.
        let xs: Vec<f32> = b.parts[0].0.positions.iter().map(|v| v[0]).collect();
        let (lo, hi) = xs
            .iter()
            .fold((f32::MAX, f32::MIN), |(l, h), &x| (l.min(x), h.max(x)));
        assert!(
            (lo - 0.15).abs() < 1e-6 && (hi - 0.25).abs() < 1e-6,
            "{lo} {hi}"
        );
        assert_eq!(looks.notes.len(), 1);
        assert!(looks.notes[0].contains("link `b`") && looks.notes[0].contains("missing.stl"));
        assert_eq!(looks.summary().as_deref(), Some(looks.notes[0].as_str()));
    }
}
