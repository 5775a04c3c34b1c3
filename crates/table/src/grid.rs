//! The spherical node grid and the node frame (spec §2.1, §2.2).
//!
//! [`NodeGrid`] holds the settings as written in a settings file: lengths in metres, angles in
//! **degrees** (fields ending in `_deg`). [`Node`] holds one sampled node with its angles in
//! **radians**, as they are stored in the Parquet files. Node ids are dense and nested radius
//! (outermost), tilt, pan (innermost); [`NodeGrid::node`] and [`NodeGrid::nodes`] compute them
//! without allocating.

use crate::rotation::Mat3;
use crate::sampling::error::SamplingError;

/// Tolerance, relative to the step, absorbed when counting the samples of an axis (spec §2.1).
pub const AXIS_EPS: f64 = 1e-9;

/// Settings of the spherical node grid (spec §2.1, §2.4).
///
/// Lengths are metres in the arm base frame, angles are degrees. Radius and tilt ranges include
/// both ends; the pan range is half-open `[pan_min_deg, pan_max_deg)` so that a full turn does not
/// sample 0° and 360° twice.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeGrid {
    /// Grid centre `c` (m, arm base frame). Default: the origin.
    #[serde(default)]
    pub centre: [f64; 3],
    /// Smallest radius (m), included. At least 0.
    pub r_min: f64,
    /// Largest radius (m), included when `r_max − r_min` is a multiple of `r_step`.
    pub r_max: f64,
    /// Radius step (m), positive.
    pub r_step: f64,
    /// First pan angle (deg, about the arm base z axis from x towards y), included. Default 0.
    #[serde(default = "default_pan_min")]
    pub pan_min_deg: f64,
    /// End of the pan range (deg), excluded. Default 360.
    #[serde(default = "default_pan_max")]
    pub pan_max_deg: f64,
    /// Pan step (deg), positive.
    pub pan_step_deg: f64,
    /// Lowest tilt (deg, elevation above the horizontal plane, positive up), included, ≥ −90.
    pub tilt_min_deg: f64,
    /// Highest tilt (deg), included when the span is a multiple of the step, ≤ 90.
    pub tilt_max_deg: f64,
    /// Tilt step (deg), positive.
    pub tilt_step_deg: f64,
}

fn default_pan_min() -> f64 {
    0.0
}

fn default_pan_max() -> f64 {
    360.0
}

/// One node of the grid (spec §2.1). Angles in radians, lengths in metres, arm base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Node id, `(i_r · n_tilt + i_tilt) · n_pan + i_pan`.
    pub id: u32,
    /// Radius index.
    pub i_r: u32,
    /// Tilt index.
    pub i_tilt: u32,
    /// Pan index.
    pub i_pan: u32,
    /// Distance from the grid centre (m).
    pub r: f64,
    /// Pan θ (rad), `pan_min + i_pan · Δθ`, not wrapped.
    pub pan: f64,
    /// Tilt ϕ (rad), elevation above the horizontal plane.
    pub tilt: f64,
    /// Position `c + r (cos ϕ cos θ, cos ϕ sin θ, sin ϕ)` (m, arm base frame).
    pub position: [f64; 3],
}

impl Node {
    /// The node frame (spec §2.2) as a rotation matrix whose columns are `x_n`, `y_n`, `z_n` in the
    /// arm base frame: `x_n = (cos θ, sin θ, 0)`, `z_n = (0, 0, 1)`, `y_n = z_n × x_n`. This equals
    /// `Rz(θ)`; it depends on the pan only.
    pub fn frame(&self) -> Mat3 {
        node_frame(self.pan)
    }
}

/// The node frame for pan `theta` (rad), see [`Node::frame`].
pub fn node_frame(theta: f64) -> Mat3 {
    let (s, c) = theta.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// Number of samples `min + i·step ≤ max` of an inclusive axis; 0 for an invalid axis
/// (non-finite values, `step ≤ 0` or `max < min`).
pub(crate) fn count_inclusive(min: f64, max: f64, step: f64) -> u64 {
    if !(min.is_finite() && max.is_finite() && step.is_finite() && step > 0.0 && max >= min) {
        return 0;
    }
    ((max - min) / step + AXIS_EPS).floor() as u64 + 1
}

/// Number of samples `min + i·step < max` of a half-open axis; 0 for an invalid axis.
pub(crate) fn count_half_open(min: f64, max: f64, step: f64) -> u64 {
    if !(min.is_finite() && max.is_finite() && step.is_finite() && step > 0.0 && max > min) {
        return 0;
    }
    ((max - min) / step - AXIS_EPS).ceil().max(0.0) as u64
}

impl NodeGrid {
    /// Number of radii `n_r` (0 when the radius settings are invalid).
    pub fn r_count(&self) -> u64 {
        count_inclusive(self.r_min, self.r_max, self.r_step)
    }

    /// Number of tilts `n_tilt` (0 when the tilt settings are invalid).
    pub fn tilt_count(&self) -> u64 {
        count_inclusive(self.tilt_min_deg, self.tilt_max_deg, self.tilt_step_deg)
    }

    /// Number of pans `n_pan` (0 when the pan settings are invalid).
    pub fn pan_count(&self) -> u64 {
        count_half_open(self.pan_min_deg, self.pan_max_deg, self.pan_step_deg)
    }

    /// Number of nodes `n_r · n_tilt · n_pan`, saturating (0 when any axis is invalid). Call
    /// [`NodeGrid::validate`] to know it fits the `u32` node ids.
    pub fn node_count(&self) -> u64 {
        self.r_count()
            .saturating_mul(self.tilt_count())
            .saturating_mul(self.pan_count())
    }

    /// Checks the rules of spec §2.4 for the grid.
    ///
    /// # Errors
    ///
    /// The first broken rule, naming the field as `grid.<field>`.
    pub fn validate(&self) -> Result<(), SamplingError> {
        let g = self;
        for (i, c) in g.centre.iter().enumerate() {
            finite(
                ["grid.centre[0]", "grid.centre[1]", "grid.centre[2]"][i],
                *c,
            )?;
        }
        finite("grid.r_min", g.r_min)?;
        finite("grid.r_max", g.r_max)?;
        finite("grid.r_step", g.r_step)?;
        finite("grid.pan_min_deg", g.pan_min_deg)?;
        finite("grid.pan_max_deg", g.pan_max_deg)?;
        finite("grid.pan_step_deg", g.pan_step_deg)?;
        finite("grid.tilt_min_deg", g.tilt_min_deg)?;
        finite("grid.tilt_max_deg", g.tilt_max_deg)?;
        finite("grid.tilt_step_deg", g.tilt_step_deg)?;
        if g.r_min < 0.0 {
            return Err(SamplingError::OutOfRange {
                field: "grid.r_min",
                value: g.r_min,
                allowed: "≥ 0 m",
            });
        }
        positive("grid.r_step", g.r_step)?;
        if g.r_min > g.r_max {
            return Err(SamplingError::EmptyRange {
                min_field: "grid.r_min",
                min: g.r_min,
                max_field: "grid.r_max",
                max: g.r_max,
            });
        }
        positive("grid.pan_step_deg", g.pan_step_deg)?;
        if g.pan_min_deg >= g.pan_max_deg {
            return Err(SamplingError::EmptyRange {
                min_field: "grid.pan_min_deg",
                min: g.pan_min_deg,
                max_field: "grid.pan_max_deg",
                max: g.pan_max_deg,
            });
        }
        if g.pan_max_deg - g.pan_min_deg > 360.0 {
            return Err(SamplingError::OutOfRange {
                field: "grid.pan_max_deg",
                value: g.pan_max_deg,
                allowed: "at most 360° beyond grid.pan_min_deg (a wider range samples pans twice)",
            });
        }
        for (field, v) in [
            ("grid.tilt_min_deg", g.tilt_min_deg),
            ("grid.tilt_max_deg", g.tilt_max_deg),
        ] {
            if !(-90.0..=90.0).contains(&v) {
                return Err(SamplingError::OutOfRange {
                    field,
                    value: v,
                    allowed: "[-90°, 90°]",
                });
            }
        }
        positive("grid.tilt_step_deg", g.tilt_step_deg)?;
        if g.tilt_min_deg > g.tilt_max_deg {
            return Err(SamplingError::EmptyRange {
                min_field: "grid.tilt_min_deg",
                min: g.tilt_min_deg,
                max_field: "grid.tilt_max_deg",
                max: g.tilt_max_deg,
            });
        }
        let count = self.node_count();
        if count > u64::from(u32::MAX) {
            return Err(SamplingError::TooMany {
                what: "nodes",
                count,
                max: u64::from(u32::MAX),
            });
        }
        Ok(())
    }

    /// The node with id `id`, or `None` when `id ≥ node_count()`. Constant time.
    pub fn node(&self, id: u32) -> Option<Node> {
        let (n_tilt, n_pan) = (self.tilt_count(), self.pan_count());
        if u64::from(id) >= self.node_count() {
            return None;
        }
        let id64 = u64::from(id);
        let i_pan = id64 % n_pan;
        let i_tilt = (id64 / n_pan) % n_tilt;
        let i_r = id64 / (n_pan * n_tilt);
        let r = self.r_min + i_r as f64 * self.r_step;
        let pan = (self.pan_min_deg + i_pan as f64 * self.pan_step_deg).to_radians();
        let tilt = (self.tilt_min_deg + i_tilt as f64 * self.tilt_step_deg).to_radians();
        let (st, ct) = tilt.sin_cos();
        let (sp, cp) = pan.sin_cos();
        let c = self.centre;
        Some(Node {
            id,
            i_r: i_r as u32,
            i_tilt: i_tilt as u32,
            i_pan: i_pan as u32,
            r,
            pan,
            tilt,
            position: [c[0] + r * ct * cp, c[1] + r * ct * sp, c[2] + r * st],
        })
    }

    /// All nodes in id order. Yields nothing for an invalid grid; stops at `u32::MAX` ids.
    pub fn nodes(&self) -> impl Iterator<Item = Node> + '_ {
        let n = self.node_count().min(u64::from(u32::MAX)) as u32;
        (0..n).filter_map(move |id| self.node(id))
    }
}

fn finite(field: &'static str, value: f64) -> Result<(), SamplingError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SamplingError::NotFinite { field, value })
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), SamplingError> {
    if value > 0.0 {
        Ok(())
    } else {
        Err(SamplingError::NonPositiveStep { field, value })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The grid of the doc examples: 13 radii, 10 tilts, 36 pans.
    pub(crate) fn example_grid() -> NodeGrid {
        NodeGrid {
            centre: [0.0, 0.0, 0.0],
            r_min: 0.2,
            r_max: 0.8,
            r_step: 0.05,
            pan_min_deg: 0.0,
            pan_max_deg: 360.0,
            pan_step_deg: 10.0,
            tilt_min_deg: -30.0,
            tilt_max_deg: 60.0,
            tilt_step_deg: 10.0,
        }
    }

    #[test]
    fn counts_follow_the_spec_ends() {
        let g = example_grid();
        g.validate().unwrap();
        assert_eq!(g.r_count(), 13, "0.2..=0.8 step 0.05 despite rounding");
        assert_eq!(g.tilt_count(), 10);
        assert_eq!(
            g.pan_count(),
            36,
            "full turn: 0° sampled once, 360° not sampled"
        );
        assert_eq!(g.node_count(), 13 * 10 * 36);
    }

    #[test]
    fn partial_pan_range_excludes_its_end_and_rounds_up_a_partial_step() {
        let mut g = example_grid();
        (g.pan_min_deg, g.pan_max_deg) = (-90.0, 90.0);
        assert_eq!(g.pan_count(), 18);
        g.pan_max_deg = 95.0;
        assert_eq!(
            g.pan_count(),
            19,
            "-90..=90 sampled when the end lies past 90"
        );
        g.pan_max_deg = 90.0 + 1e-12;
        assert_eq!(g.pan_count(), 18, "rounding noise does not add a sample");
    }

    #[test]
    fn full_turn_never_duplicates_zero_and_two_pi() {
        for step in [1.0, 7.5, 10.0, 30.0, 45.0, 120.0, 360.0] {
            let mut g = example_grid();
            g.pan_step_deg = step;
            let pans: Vec<f64> = g
                .nodes()
                .filter(|n| n.i_r == 0 && n.i_tilt == 0)
                .map(|n| n.pan)
                .collect();
            assert_eq!(pans.len() as f64, (360.0 / step).round());
            let last = *pans.last().unwrap();
            assert!(
                last < std::f64::consts::TAU - 1e-9,
                "step {step}: last pan {last}"
            );
        }
    }

    #[test]
    fn ids_are_nested_r_tilt_pan_and_dense() {
        let g = example_grid();
        let (n_tilt, n_pan) = (g.tilt_count() as u32, g.pan_count() as u32);
        let mut expected = 0u32;
        for (i, node) in g.nodes().enumerate() {
            assert_eq!(node.id, i as u32);
            assert_eq!(
                node.id,
                (node.i_r * n_tilt + node.i_tilt) * n_pan + node.i_pan
            );
            expected += 1;
        }
        assert_eq!(u64::from(expected), g.node_count());
        let n1 = g.node(1).unwrap();
        assert_eq!((n1.i_r, n1.i_tilt, n1.i_pan), (0, 0, 1), "pan is innermost");
        let nt = g.node(n_pan).unwrap();
        assert_eq!((nt.i_r, nt.i_tilt, nt.i_pan), (0, 1, 0), "tilt is next");
        let nr = g.node(n_pan * n_tilt).unwrap();
        assert_eq!(
            (nr.i_r, nr.i_tilt, nr.i_pan),
            (1, 0, 0),
            "radius is outermost"
        );
        assert!(g.node(expected).is_none());
    }

    #[test]
    fn positions_match_the_spherical_formula() {
        let mut g = example_grid();
        g.centre = [0.1, -0.2, 0.3];
        let n = g
            .nodes()
            .find(|n| n.i_r == 2 && n.i_tilt == 6 && n.i_pan == 9)
            .unwrap();
        // r = 0.3, tilt = 30°, pan = 90°: straight along +y, 30° up.
        assert!((n.r - 0.3).abs() < 1e-15);
        assert!((n.tilt - 30f64.to_radians()).abs() < 1e-15);
        assert!((n.pan - 90f64.to_radians()).abs() < 1e-15);
        let expected = [0.1, -0.2 + 0.3 * 30f64.to_radians().cos(), 0.3 + 0.3 * 0.5];
        for k in 0..3 {
            assert!(
                (n.position[k] - expected[k]).abs() < 1e-12,
                "{:?}",
                n.position
            );
        }
        let d: f64 = (0..3)
            .map(|k| (n.position[k] - g.centre[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!((d - n.r).abs() < 1e-12);
    }

    #[test]
    fn node_frame_is_orthonormal_right_handed_radial_and_upright() {
        for node in example_grid().nodes().step_by(7) {
            let m = node.frame();
            let col = |j: usize| [m[0][j], m[1][j], m[2][j]];
            let (x, y, z) = (col(0), col(1), col(2));
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let cross = |a: [f64; 3], b: [f64; 3]| {
                [
                    a[1] * b[2] - a[2] * b[1],
                    a[2] * b[0] - a[0] * b[2],
                    a[0] * b[1] - a[1] * b[0],
                ]
            };
            for (a, b, want) in [
                (x, x, 1.0),
                (y, y, 1.0),
                (z, z, 1.0),
                (x, y, 0.0),
                (x, z, 0.0),
                (y, z, 0.0),
            ] {
                assert!((dot(a, b) - want).abs() < 1e-14);
            }
            let xy = cross(x, y);
            assert!((0..3).all(|k| (xy[k] - z[k]).abs() < 1e-14), "right-handed");
            assert_eq!(z, [0.0, 0.0, 1.0], "z_n is arm base up");
            assert_eq!(x[2], 0.0, "x_n is horizontal");
            // x_n points along the horizontal projection of the node's ray.
            let horiz = [node.position[0], node.position[1]];
            let len = (horiz[0] * horiz[0] + horiz[1] * horiz[1]).sqrt();
            if len > 1e-9 {
                assert!((x[0] - horiz[0] / len).abs() < 1e-12);
                assert!((x[1] - horiz[1] / len).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn validation_names_the_field() {
        type Edit = fn(&mut NodeGrid);
        let cases: Vec<(Edit, &str)> = vec![
            (|g| g.r_step = -0.1, "grid.r_step"),
            (|g| g.r_step = 0.0, "grid.r_step"),
            (|g| g.r_min = 0.9, "grid.r_min"),
            (|g| g.r_min = -0.1, "grid.r_min"),
            (|g| g.r_max = f64::NAN, "grid.r_max"),
            (|g| g.centre[1] = f64::INFINITY, "grid.centre[1]"),
            (|g| g.pan_step_deg = 0.0, "grid.pan_step_deg"),
            (|g| g.pan_max_deg = 0.0, "grid.pan_min_deg"),
            (|g| g.pan_max_deg = 400.0, "grid.pan_max_deg"),
            (|g| g.tilt_max_deg = 91.0, "grid.tilt_max_deg"),
            (|g| g.tilt_min_deg = -95.0, "grid.tilt_min_deg"),
            (|g| g.tilt_min_deg = 70.0, "grid.tilt_min_deg"),
            (|g| g.tilt_step_deg = -1.0, "grid.tilt_step_deg"),
        ];
        for (edit, field) in cases {
            let mut g = example_grid();
            edit(&mut g);
            let err = g.validate().unwrap_err();
            assert_eq!(err.field(), field, "{err}");
            assert!(err.to_string().contains(field), "{err}");
        }
    }

    #[test]
    fn too_many_nodes_is_refused() {
        let mut g = example_grid();
        g.r_step = 1e-9;
        g.pan_step_deg = 1e-3;
        assert!(matches!(
            g.validate(),
            Err(SamplingError::TooMany { what: "nodes", .. })
        ));
    }

    #[test]
    fn invalid_axes_count_zero_and_yield_no_nodes() {
        let mut g = example_grid();
        g.r_step = -1.0;
        assert_eq!(g.node_count(), 0);
        assert_eq!(g.nodes().count(), 0);
        assert!(g.node(0).is_none());
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;
        use proptest::test_runner::RngSeed;

        /// Valid grids with bounded ranges and at most a few thousand nodes.
        fn grid() -> impl Strategy<Value = NodeGrid> {
            (
                (0.0..0.5f64, 0.0..0.6f64, 0.05..0.3f64),
                (-180.0..180.0f64, 1.0..=360.0f64, 5.0..120.0f64),
                (-90.0..90.0f64, 0.0..90.0f64, 5.0..60.0f64),
                prop::array::uniform3(-1.0..1.0f64),
            )
                .prop_map(|((r0, rs, dr), (p0, ps, dp), (t0, ts, dt), centre)| {
                    NodeGrid {
                        centre,
                        r_min: r0,
                        r_max: r0 + rs,
                        r_step: dr,
                        pan_min_deg: p0,
                        pan_max_deg: p0 + ps,
                        pan_step_deg: dp,
                        tilt_min_deg: t0,
                        tilt_max_deg: (t0 + ts).min(90.0),
                        tilt_step_deg: dt,
                    }
                })
        }

        proptest! {
            #![proptest_config(ProptestConfig {
                cases: 64,
                rng_seed: RngSeed::Fixed(0x6772_6173),
                failure_persistence: None,
                ..ProptestConfig::default()
            })]

            #[test]
            fn every_node_lies_on_its_sphere_within_its_ranges(g in grid()) {
                prop_assert!(g.validate().is_ok());
                let nodes: Vec<Node> = g.nodes().collect();
                prop_assert_eq!(nodes.len() as u64, g.node_count());
                prop_assert!(!nodes.is_empty());
                let tol = 1e-9;
                for n in &nodes {
                    let d = (0..3)
                        .map(|k| (n.position[k] - g.centre[k]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    prop_assert!((d - n.r).abs() < 1e-12);
                    prop_assert!(n.r >= g.r_min - tol && n.r <= g.r_max + tol * g.r_step);
                    prop_assert!(n.pan >= g.pan_min_deg.to_radians() - tol);
                    prop_assert!(n.pan < g.pan_max_deg.to_radians());
                    prop_assert!(n.tilt >= g.tilt_min_deg.to_radians() - tol);
                    prop_assert!(n.tilt <= g.tilt_max_deg.to_radians() + tol);
                    prop_assert_eq!(g.node(n.id), Some(*n));
                }
                // The last sample of each inclusive axis is within one step of its end.
                let last = nodes.last().unwrap();
                prop_assert!(g.r_max - last.r < g.r_step);
                prop_assert!(g.tilt_max_deg.to_radians() - last.tilt < g.tilt_step_deg.to_radians());
                prop_assert!(g.pan_max_deg.to_radians() - last.pan <= g.pan_step_deg.to_radians() + tol);
            }
        }
    }
}
