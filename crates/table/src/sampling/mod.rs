//! Sampling settings: the node grid plus the orientation scheme (spec §2.4), and the target poses
//! they define.
//!
//! [`Sampling`] deserializes from a settings section such as `[presets.coarse]` of `robot.toml`
//! (unknown fields are errors). [`Sampling::validate`] checks the rules of spec §2.4 and reports the
//! first broken one as a [`SamplingError`] naming the field. [`Sampling::pose`] gives the target of
//! `(node_id, orient_id)` exactly as it must appear in `grasps.parquet`.

use crate::grid::{Node, NodeGrid};
use crate::orient::{OrientationScheme, target_rotation};
use crate::rotation::Quat;

pub(crate) mod error;

pub use error::SamplingError;

/// Sampling settings of a table (spec §2.4): where the hand is placed and how it is turned.
///
/// In TOML this is a section with the subtables `grid` and `orientations` (see the spec's example);
/// the JSON form is the same:
///
/// ```
/// let json = r#"{"grid": {"r_min": 0.2, "r_max": 0.8, "r_step": 0.05, "pan_step_deg": 10,
///     "tilt_min_deg": -30, "tilt_max_deg": 60, "tilt_step_deg": 10},
///     "orientations": {"scheme": "paper"}}"#;
/// let s: graspmap_table::Sampling = serde_json::from_str(json).unwrap();
/// s.validate().unwrap();
/// assert_eq!(s.node_count(), 13 * 10 * 36);
/// assert_eq!(s.orientation_count(), 648);
/// assert_eq!(s.pose_count(), 13 * 10 * 36 * 648);
/// ```
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sampling {
    /// The node grid (spec §2.1).
    pub grid: NodeGrid,
    /// The orientations tried at each node (spec §2.3). Default: the paper scheme, 10° steps.
    #[serde(default)]
    pub orientations: OrientationScheme,
}

/// A target pose of the sweep: the TCP pose for `(node_id, orient_id)` with the grid coordinates
/// that `grasps.parquet` stores beside it (spec §7.1). Lengths in m, angles in rad, arm base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// The node.
    pub node: Node,
    /// Orientation id within the scheme.
    pub orient_id: u32,
    /// α (rad) in the paper scheme, `None` in the uniform scheme.
    pub alpha: Option<f64>,
    /// β (rad) in the paper scheme, `None` in the uniform scheme.
    pub beta: Option<f64>,
    /// Target TCP orientation in the arm base frame, canonical sign `w ≥ 0`.
    pub rotation: Quat,
}

impl Pose {
    /// Target TCP position (m, arm base frame): the node position.
    pub fn position(&self) -> [f64; 3] {
        self.node.position
    }
}

impl Sampling {
    /// Checks every rule of spec §2.4.
    ///
    /// # Errors
    ///
    /// The first broken rule, naming the field (`grid.r_step`, `orientations.count`, ...).
    pub fn validate(&self) -> Result<(), SamplingError> {
        self.grid.validate()?;
        self.orientations.validate()
    }

    /// Number of nodes (0 for invalid grid settings).
    pub fn node_count(&self) -> u64 {
        self.grid.node_count()
    }

    /// Number of orientations per node (0 for invalid scheme settings).
    pub fn orientation_count(&self) -> u64 {
        self.orientations.count()
    }

    /// Number of target poses, `node_count · orientation_count` (saturating): the row count of a
    /// complete `grasps` table.
    pub fn pose_count(&self) -> u64 {
        self.node_count().saturating_mul(self.orientation_count())
    }

    /// The target of `(node_id, orient_id)`, or `None` when either id is out of range.
    pub fn pose(&self, node_id: u32, orient_id: u32) -> Option<Pose> {
        let node = self.grid.node(node_id)?;
        self.pose_at(&node, orient_id)
    }

    /// The target of `orient_id` at an already computed `node` (saves recomputing the node in a
    /// loop over orientations), or `None` when `orient_id` is out of range.
    pub fn pose_at(&self, node: &Node, orient_id: u32) -> Option<Pose> {
        let rotation = target_rotation(&self.orientations, node, orient_id)?;
        let ab = self.orientations.alpha_beta(orient_id);
        Some(Pose {
            node: *node,
            orient_id,
            alpha: ab.map(|(a, _)| a),
            beta: ab.map(|(_, b)| b),
            rotation,
        })
    }

    /// The settings as canonical JSON (spec §9): keys sorted, no whitespace, every field listed.
    /// This is the value of the metadata key `graspmap.sampling` and an input of the table id.
    pub fn canonical_json(&self) -> String {
        let value = serde_json::to_value(self).expect("sampling settings serialize to JSON");
        crate::json::canonical_json(&value)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::grid::tests::example_grid;

    pub(crate) fn example_sampling() -> Sampling {
        Sampling {
            grid: example_grid(),
            orientations: OrientationScheme::default(),
        }
    }

    const PRESET: &str = r#"
        [presets.coarse.grid]
        centre = [0.0, 0.0, 0.3]
        r_min = 0.2
        r_max = 0.8
        r_step = 0.05
        pan_step_deg = 10
        tilt_min_deg = -30
        tilt_max_deg = 60
        tilt_step_deg = 10

        [presets.coarse.orientations]
        scheme = "paper"
        alpha_step_deg = 10

        [presets.fine.grid]
        r_min = 0.3
        r_max = 0.3
        r_step = 0.1
        pan_min_deg = -90
        pan_max_deg = 90
        pan_step_deg = 30
        tilt_min_deg = 0
        tilt_max_deg = 0
        tilt_step_deg = 5

        [presets.fine.orientations]
        scheme = "uniform"
        count = 4096
    "#;

    #[derive(serde::Deserialize)]
    struct RobotToml {
        presets: std::collections::BTreeMap<String, Sampling>,
    }

    #[test]
    fn robot_toml_presets_deserialize_with_defaults() {
        let doc: RobotToml = toml::from_str(PRESET).unwrap();
        let coarse = &doc.presets["coarse"];
        coarse.validate().unwrap();
        assert_eq!(coarse.grid.centre, [0.0, 0.0, 0.3]);
        assert_eq!(
            (coarse.grid.pan_min_deg, coarse.grid.pan_max_deg),
            (0.0, 360.0)
        );
        assert_eq!(coarse.orientations, OrientationScheme::default());
        assert_eq!(coarse.pose_count(), 13 * 10 * 36 * 648);
        let fine = &doc.presets["fine"];
        fine.validate().unwrap();
        assert_eq!(fine.grid.centre, [0.0; 3]);
        assert_eq!(fine.node_count(), 6);
        assert_eq!(
            fine.orientations,
            OrientationScheme::Uniform { count: 4096 }
        );
    }

    #[test]
    fn unknown_fields_are_refused_everywhere() {
        for (bad, needle) in [
            (PRESET.replace("r_step = 0.05", "r_stp = 0.05"), "r_stp"),
            (
                PRESET.replace("alpha_step_deg = 10", "alpha_step = 10"),
                "alpha_step",
            ),
            (
                PRESET.replace("count = 4096", "count = 4096\nalpha_step_deg = 5"),
                "alpha_step_deg",
            ),
            (
                PRESET.replace("scheme = \"uniform\"", "scheme = \"random\""),
                "random",
            ),
            (
                PRESET.replace(
                    "[presets.fine.orientations]",
                    "[presets.fine.extra]\nx = 1\n[presets.fine.orientations]",
                ),
                "extra",
            ),
        ] {
            let err = toml::from_str::<RobotToml>(&bad).err().expect("refused");
            assert!(err.to_string().contains(needle), "{needle}: {err}");
        }
    }

    #[test]
    fn canonical_json_is_sorted_complete_and_round_trips() {
        let s = example_sampling();
        let json = s.canonical_json();
        assert!(
            json.starts_with(r#"{"grid":{"centre":[0.0,0.0,0.0],"pan_max_deg":360.0,"#),
            "{json}"
        );
        assert!(
            json.ends_with(
                r#""orientations":{"alpha_step_deg":10.0,"beta_step_deg":10.0,"scheme":"paper"}}"#
            ),
            "{json}"
        );
        let back: Sampling = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.canonical_json(), json);
    }

    #[test]
    fn poses_carry_grid_coordinates_and_alpha_beta() {
        let s = example_sampling();
        let p = s.pose(40, 18 * 2 + 3).unwrap();
        assert_eq!(p.node, s.grid.node(40).unwrap());
        assert!((p.alpha.unwrap().to_degrees() - 20.0).abs() < 1e-9);
        assert!((p.beta.unwrap().to_degrees() - 210.0).abs() < 1e-9);
        assert_eq!(p.position(), p.node.position);
        assert!(s.pose(40, 648).is_none());
        assert!(s.pose(s.node_count() as u32, 0).is_none());
        let u = Sampling {
            orientations: OrientationScheme::Uniform { count: 10 },
            ..s
        };
        let p = u.pose(3, 9).unwrap();
        assert_eq!((p.alpha, p.beta), (None, None));
    }

    #[test]
    fn zero_uniform_count_is_a_typed_error() {
        let s = Sampling {
            orientations: OrientationScheme::Uniform { count: 0 },
            ..example_sampling()
        };
        assert_eq!(
            s.validate(),
            Err(SamplingError::ZeroCount {
                field: "orientations.count"
            })
        );
    }
}
