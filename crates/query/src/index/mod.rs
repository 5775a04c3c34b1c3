//! The in-memory index of a grasp table: one feasibility bit per (node, orientation), the
//! reachable `q` of every feasible row (as `f32`, a seed for refinement), and the rings of nodes
//! (same radius and tilt) sorted by height. β runs are read off the bits.
//!
//! # Rotational symmetry
//!
//! When the arm's first joint turns the whole arm about the arm base z axis over a full turn or
//! more, and the grid is centred on that axis, a hand pose turned about z by any angle is
//! reachable exactly when the original is (turn the first joint by the same angle). The node frame
//! turns with the pan (`docs/table-format.md` §2.2), so the (α, β) of a hand pose in its node frame
//! do not depend on the pan. The index then answers for a *ring* (radius, tilt) rather than a node:
//! a pose is feasible at a ring when any of the ring's nodes found it feasible, and the pan error
//! of nearest-node look-up disappears. [`MobileRobot::symmetry`](crate::MobileRobot::symmetry) decides this from the arm model.

use std::path::{Path, PathBuf};

use graspmap_table::{NodeGrid, OrientationScheme, Quat, TableMeta};
use nalgebra::{Isometry3, Matrix3, Rotation3, Vector3};

use crate::geometry::rotation_distance;

mod load;

pub use load::find_table;

/// Whether the table may be turned about the arm base z axis (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Symmetry {
    /// Use every node as it is; look-ups go to the nearest node, pan included.
    None,
    /// The first joint turns the arm about the arm base z axis, `+z` (`axis_sign = 1`) or `−z`
    /// (`−1`), over at least a full turn.
    FirstJointAboutZ {
        /// +1 or −1.
        axis_sign: f64,
    },
}

impl Symmetry {
    /// Detects the symmetry from the arm model: the first joint is revolute or continuous, its
    /// axis is the arm base z axis (within 1e-9) and its range spans at least 2π.
    #[cfg(feature = "kinematics")]
    pub(crate) fn detect(model: &graspmap_kinematics::Model) -> Symmetry {
        let Some(j) = model.joints().first() else {
            return Symmetry::None;
        };
        if !j.kind.is_rotational() {
            return Symmetry::None;
        }
        let axis = j.origin.rot * j.axis;
        let on_axis = j.origin.pos.x.abs() < 1e-9 && j.origin.pos.y.abs() < 1e-9;
        let full = j.upper - j.lower >= std::f64::consts::TAU - 1e-9;
        if on_axis && full && (axis.z.abs() - 1.0).abs() < 1e-9 {
            Symmetry::FirstJointAboutZ {
                axis_sign: axis.z.signum(),
            }
        } else {
            Symmetry::None
        }
    }
}

/// What a planner may want to know of a loaded table ([`TableIndex::info`]).
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct TableInfo {
    /// The table id (`docs/table-format.md` §9): the name of its directory.
    pub table_id: String,
    /// The robot the table was generated for (`robot.toml` `name`).
    pub robot: String,
    /// The arm's joint names, in the order of every `q` of the table.
    pub joint_names: Vec<String>,
    /// The format version of its files (`major.minor`).
    pub format_version: String,
    /// The version of the generator that wrote it.
    pub generator_version: String,
    /// The number of shard parts it was written in (1 for an unsharded table).
    pub shard_count: u32,
}

/// Tolerances of a look-up: how far a hand pose may be from the table sample that answers it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookupTolerance {
    /// Largest distance (m) from the hand position to the node position.
    pub position: f64,
    /// Largest rotation angle (rad) between the hand orientation and the orientation sample.
    pub rotation: f64,
}

/// A ring of the grid: the nodes of one radius and one tilt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ring {
    /// Radius index.
    pub i_r: u32,
    /// Tilt index.
    pub i_tilt: u32,
    /// Height of the ring's nodes (m, arm base frame).
    pub z: f64,
    /// Horizontal distance of the ring's nodes from the grid centre's vertical (m).
    pub rho: f64,
    /// Whether any node of the ring has a feasible orientation.
    pub any_feasible: bool,
}

/// The answer of [`TableIndex::lookup`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lookup {
    /// The node whose row answers (with symmetry: a node of the ring that has the orientation
    /// feasible, the nearest in pan; otherwise the nearest node).
    pub node_id: u32,
    /// The orientation sample.
    pub orient_id: u32,
    /// The table marks the sample reachable.
    pub in_table: bool,
    /// `in_table`, and both errors within the tolerances.
    pub feasible: bool,
    /// Distance (m) from the hand position to the node position (turned onto the hand's pan with
    /// symmetry).
    pub position_error: f64,
    /// Rotation angle (rad) from the orientation sample to the hand orientation.
    pub rotation_error: f64,
    /// Paper scheme: `[β_min, β_max]` (rad) of the run of feasible β at this node and α that
    /// holds the sample's β; `None` when infeasible or in the uniform scheme.
    pub beta_run: Option<(f64, f64)>,
    /// The hand's pan minus the answering node's pan (rad); the first joint turns by it (times the
    /// axis sign) to carry the node's `q` onto the hand pose. 0 without symmetry.
    pub pan_shift: f64,
}

impl Lookup {
    fn outside() -> Lookup {
        Lookup {
            node_id: u32::MAX,
            orient_id: u32::MAX,
            in_table: false,
            feasible: false,
            position_error: f64::INFINITY,
            rotation_error: f64::INFINITY,
            beta_run: None,
            pan_shift: 0.0,
        }
    }

    /// Width of the β run (rad): `β_max − β_min + Δβ`; 0 when there is none.
    pub fn beta_width(&self, beta_step: f64) -> f64 {
        self.beta_run.map_or(0.0, |(lo, hi)| hi - lo + beta_step)
    }
}

/// See [`TableIndex::ring_sampler`]: a hand orientation `R = Rz(γ) · M₀` whose node-frame
/// orientation on a ring at approach direction `φ` is `Rz(γ − φ) · M₀`; at `φ = γ − α_i` it is the
/// sample `(α_i, β_{i_beta})` up to `rotation_error`, whatever the ring.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RingSampler {
    /// Angle (rad) of the hand's x axis about the world z axis.
    pub gamma: f64,
    /// The β sample index.
    pub i_beta: u32,
    /// Rotation angle (rad) from the sample to the hand orientation.
    pub rotation_error: f64,
}

/// The loaded index of a grasp table. Immutable; share it between threads.
#[derive(Clone, Debug)]
pub struct TableIndex {
    dir: PathBuf,
    meta: TableMeta,
    grid: NodeGrid,
    scheme: OrientationScheme,
    symmetry: Symmetry,
    n_r: u32,
    n_tilt: u32,
    n_pan: u32,
    n_orient: u32,
    n_alpha: u32,
    n_beta: u32,
    full_turn: bool,
    dof: usize,
    words: usize,
    node_bits: Vec<u64>,
    ring_bits: Vec<u64>,
    q: Vec<f32>,
    /// Per (answer row, orientation) with the bit set: the β indices `(lo, hi)` of the run of
    /// feasible β that holds it (paper scheme). Answer rows are rings with symmetry, else nodes.
    runs: Vec<(u8, u8)>,
    /// In the paper scheme, per (answer row, β index): the widest feasible β run (in β steps)
    /// over the row's α samples at that β; 0 when no α has it.
    row_beta_max: Vec<u8>,
    rings: Vec<Ring>,
    uniform: Vec<Quat>,
    joint_limits: Vec<(f64, f64)>,
    reachable_rows: u64,
}

impl TableIndex {
    /// The table directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The table's metadata, as the table crate reads it.
    pub(crate) fn meta(&self) -> &TableMeta {
        &self.meta
    }

    /// What a planner may want to know of the table: its id, robot, joints and versions.
    pub fn info(&self) -> TableInfo {
        let m = &self.meta;
        TableInfo {
            table_id: m.table_id.clone(),
            robot: m.robot.clone(),
            joint_names: m.joint_names.clone(),
            format_version: m.format_version.to_string(),
            generator_version: m.generator_version.clone(),
            shard_count: m.shard.count,
        }
    }

    /// The symmetry in use.
    pub fn symmetry(&self) -> Symmetry {
        self.symmetry
    }

    /// Number of joints of the table's `q`.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Rows marked reachable.
    pub fn reachable_rows(&self) -> u64 {
        self.reachable_rows
    }

    /// The rings sorted by height.
    pub fn rings(&self) -> &[Ring] {
        &self.rings
    }

    /// The β step (rad) of the paper scheme; 0 in the uniform scheme.
    pub fn beta_step(&self) -> f64 {
        self.scheme.beta_step().unwrap_or(0.0)
    }

    /// The α step (rad) of the paper scheme; `None` in the uniform scheme.
    pub fn alpha_step(&self) -> Option<f64> {
        match self.scheme {
            OrientationScheme::Paper { alpha_step_deg, .. } => Some(alpha_step_deg.to_radians()),
            OrientationScheme::Uniform { .. } => None,
        }
    }

    /// The default look-up tolerances, from the grid steps: half the diagonal of a grid cell in
    /// (radius, tilt at the largest radius, and pan at the largest radius without symmetry) for
    /// position; half the diagonal of an (α, β) cell for the paper scheme, or 0.6 times the mean
    /// spacing `(8π² / count)^(1/3)` of the uniform set.
    pub fn default_tolerance(&self) -> LookupTolerance {
        let g = &self.grid;
        let arc = g.r_max * g.tilt_step_deg.to_radians();
        let pan = match self.symmetry {
            Symmetry::None => g.r_max * g.pan_step_deg.to_radians(),
            Symmetry::FirstJointAboutZ { .. } => 0.0,
        };
        let position = 0.5 * (g.r_step * g.r_step + arc * arc + pan * pan).sqrt();
        let rotation = match self.scheme {
            OrientationScheme::Paper {
                alpha_step_deg,
                beta_step_deg,
            } => {
                0.5 * alpha_step_deg
                    .to_radians()
                    .hypot(beta_step_deg.to_radians())
            }
            OrientationScheme::Uniform { count } => {
                let s = (8.0 * std::f64::consts::PI.powi(2) / f64::from(count.max(1))).cbrt();
                0.6 * s
            }
        };
        LookupTolerance { position, rotation }
    }

    fn bit(bits: &[u64], words: usize, row: usize, orient: u32) -> bool {
        bits[row * words + (orient as usize >> 6)] >> (orient & 63) & 1 == 1
    }

    fn node_id(&self, i_r: u32, i_tilt: u32, i_pan: u32) -> u32 {
        (i_r * self.n_tilt + i_tilt) * self.n_pan + i_pan
    }

    /// The `q` of a feasible `(node, orientation)` row, turned onto the hand's pan with symmetry
    /// (the first joint moved by `pan_shift`, by a multiple of 2π more when that keeps it within
    /// its limits). `None` when the look-up is not in the table.
    pub fn seed(&self, lookup: &Lookup) -> Option<Vec<f64>> {
        if !lookup.in_table {
            return None;
        }
        Some(self.turned_q(lookup.node_id, lookup.orient_id, lookup.pan_shift))
    }

    /// Every seed for a look-up: with symmetry, the `q` of each node of the ring that has the
    /// orientation feasible (each turned onto the hand's pan; the nodes' solutions often lie on
    /// different inverse-kinematics branches), nearest pan first; otherwise the one node's `q`.
    pub fn seeds(&self, lookup: &Lookup) -> Vec<Vec<f64>> {
        if !lookup.in_table {
            return Vec::new();
        }
        if !(self.is_symmetric() && self.alpha_step().is_some()) {
            return self.seed(lookup).into_iter().collect();
        }
        let node = lookup.node_id;
        let i_pan = node % self.n_pan;
        let first = node - i_pan;
        let hand_pan = self.grid.node(node).map_or(0.0, |n| n.pan) + lookup.pan_shift;
        let n = self.n_pan;
        let mut out = Vec::new();
        for d in 0..n {
            for j in [(i_pan + d) % n, (i_pan + n - d % n) % n] {
                let id = first + j;
                if out.iter().any(|(k, _)| *k == id) {
                    continue;
                }
                if Self::bit(&self.node_bits, self.words, id as usize, lookup.orient_id) {
                    let pan = self.grid.node(id).map_or(0.0, |n| n.pan);
                    let shift = crate::geometry::wrap_angle(hand_pan - pan);
                    out.push((id, self.turned_q(id, lookup.orient_id, shift)));
                }
            }
        }
        out.into_iter().map(|(_, q)| q).collect()
    }

    fn turned_q(&self, node_id: u32, orient_id: u32, pan_shift: f64) -> Vec<f64> {
        let at = (node_id as usize * self.n_orient as usize + orient_id as usize) * self.dof;
        let mut q: Vec<f64> = self.q[at..at + self.dof]
            .iter()
            .map(|&v| f64::from(v))
            .collect();
        if let Symmetry::FirstJointAboutZ { axis_sign } = self.symmetry {
            let (lo, hi) = self
                .joint_limits
                .first()
                .copied()
                .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
            let turned = q[0] + axis_sign * pan_shift;
            let tau = std::f64::consts::TAU;
            q[0] = (-2..=2)
                .map(|k| turned + f64::from(k) * tau)
                .filter(|v| *v >= lo && *v <= hi)
                .min_by(|a, b| (a - q[0]).abs().total_cmp(&(b - q[0]).abs()))
                .unwrap_or(turned.clamp(lo, hi));
        }
        q
    }

    /// Looks up a hand (TCP) pose given in the arm base frame: the nearest node (ring with
    /// symmetry) and the nearest orientation sample, whether the table marks it reachable, and how
    /// far the pose is from that sample. Cost: a few trigonometric calls and bit tests in the
    /// paper scheme; a scan of the orientation set in the uniform scheme. No allocation.
    pub fn lookup(&self, hand: &Isometry3<f64>, tol: &LookupTolerance) -> Lookup {
        let g = &self.grid;
        let p = hand.translation.vector - Vector3::from(g.centre);
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let pan_h = if rho > 1e-12 { p.y.atan2(p.x) } else { 0.0 };
        let Some((i_r, i_t)) = self.nearest_ring(rho, p.z) else {
            return Lookup::outside();
        };
        let pan_step = g.pan_step_deg.to_radians();
        let pan_min = g.pan_min_deg.to_radians();
        let nearest_pan = {
            let k = ((pan_h - pan_min) / pan_step).round();
            if self.full_turn {
                Some((k.rem_euclid(f64::from(self.n_pan))) as u32)
            } else {
                // The pan range may not start at −π: try the hand's pan a turn either way.
                [0.0, std::f64::consts::TAU, -std::f64::consts::TAU]
                    .iter()
                    .map(|s| ((pan_h + s - pan_min) / pan_step).round())
                    .find(|k| *k >= 0.0 && *k < f64::from(self.n_pan))
                    .map(|k| k as u32)
            }
        };
        let symmetric = self.is_symmetric();
        let (node_pan, i_pan) = if symmetric {
            (pan_h, nearest_pan.unwrap_or(0))
        } else {
            let Some(i) = nearest_pan else {
                return Lookup::outside();
            };
            (pan_min + f64::from(i) * pan_step, i)
        };
        let r_node = g.r_min + f64::from(i_r) * g.r_step;
        let t_node = (g.tilt_min_deg + f64::from(i_t) * g.tilt_step_deg).to_radians();
        let node_pos = Vector3::new(
            r_node * t_node.cos() * node_pan.cos(),
            r_node * t_node.cos() * node_pan.sin(),
            r_node * t_node.sin(),
        );
        let position_error = (p - node_pos).norm();
        let r_hand: Matrix3<f64> = hand.rotation.to_rotation_matrix().into_inner();
        let (orient_id, rotation_error) = match self.scheme {
            OrientationScheme::Paper { .. } => {
                let m =
                    Rotation3::from_axis_angle(&Vector3::z_axis(), -node_pan).into_inner() * r_hand;
                let (i_a, i_b, err) = self.decompose(&m);
                (i_a * self.n_beta + i_b, err)
            }
            OrientationScheme::Uniform { .. } => {
                // With symmetry the hand is carried onto the nearest pan node, so its orientation
                // turns with it; the uniform set is fixed in the arm base frame.
                let turned = if symmetric {
                    let pan_j = pan_min + f64::from(i_pan) * pan_step;
                    Rotation3::from_axis_angle(&Vector3::z_axis(), pan_j - pan_h).into_inner()
                        * r_hand
                } else {
                    r_hand
                };
                let qh = nalgebra::UnitQuaternion::from_matrix(&turned);
                let (mut best, mut best_dot) = (0u32, -1.0f64);
                for (i, u) in self.uniform.iter().enumerate() {
                    let d = (u.x * qh.i + u.y * qh.j + u.z * qh.k + u.w * qh.w).abs();
                    if d > best_dot {
                        best_dot = d;
                        best = i as u32;
                    }
                }
                (best, 2.0 * best_dot.min(1.0).acos())
            }
        };
        self.answer(
            (i_r, i_t, i_pan),
            pan_h,
            orient_id,
            position_error,
            rotation_error,
            tol,
        )
    }

    fn is_symmetric(&self) -> bool {
        matches!(self.symmetry, Symmetry::FirstJointAboutZ { .. })
    }

    /// The nearest (radius, tilt) indices of a point at horizontal distance `rho` and height `z`
    /// from the grid centre, if inside the grid.
    fn nearest_ring(&self, rho: f64, z: f64) -> Option<(u32, u32)> {
        let g = &self.grid;
        let i_r = (((rho * rho + z * z).sqrt() - g.r_min) / g.r_step).round();
        let tilt = z.atan2(rho);
        let i_t = ((tilt - g.tilt_min_deg.to_radians()) / g.tilt_step_deg.to_radians()).round();
        (i_r >= 0.0 && i_r < f64::from(self.n_r) && i_t >= 0.0 && i_t < f64::from(self.n_tilt))
            .then_some((i_r as u32, i_t as u32))
    }

    /// The nearest (α, β) sample of a rotation `m` given in a node frame (paper scheme): the α
    /// nearest to the angle of `m`'s x axis about z, then the β nearest to what is left, and the
    /// rotation angle (rad) from that sample to `m`.
    fn decompose(&self, m: &Matrix3<f64>) -> (u32, u32, f64) {
        let (da, db) = match self.scheme {
            OrientationScheme::Paper {
                alpha_step_deg,
                beta_step_deg,
            } => (alpha_step_deg.to_radians(), beta_step_deg.to_radians()),
            OrientationScheme::Uniform { .. } => unreachable!("decompose is for the paper scheme"),
        };
        let gamma = m[(1, 0)].atan2(m[(0, 0)]);
        let i_a = ((gamma / da).round().rem_euclid(f64::from(self.n_alpha))) as u32;
        let alpha = f64::from(i_a) * da;
        let n = Rotation3::from_axis_angle(&Vector3::z_axis(), -alpha).into_inner() * m;
        let mut b = n[(2, 1)].atan2(n[(1, 1)]).rem_euclid(std::f64::consts::TAU);
        if b < std::f64::consts::FRAC_PI_2 {
            b += std::f64::consts::TAU;
        }
        let i_b = ((b - std::f64::consts::PI) / db)
            .round()
            .clamp(0.0, f64::from(self.n_beta - 1)) as u32;
        let beta = std::f64::consts::PI + f64::from(i_b) * db;
        let sample = Rotation3::from_axis_angle(&Vector3::z_axis(), alpha)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), beta);
        (i_a, i_b, rotation_distance(sample.matrix(), m))
    }

    /// The row of the bits that answer for node `(i_r, i_t, i_pan)`: its ring with symmetry in the
    /// paper scheme, else the node itself.
    fn answer_row(&self, i_r: u32, i_t: u32, i_pan: u32) -> usize {
        if self.is_symmetric() && self.alpha_step().is_some() {
            (i_r * self.n_tilt + i_t) as usize
        } else {
            self.node_id(i_r, i_t, i_pan) as usize
        }
    }

    fn answer_bits(&self) -> &[u64] {
        if self.is_symmetric() && self.alpha_step().is_some() {
            &self.ring_bits
        } else {
            &self.node_bits
        }
    }

    /// The look-up's answer once the node indices and the orientation sample are known.
    fn answer(
        &self,
        (i_r, i_t, i_pan): (u32, u32, u32),
        pan_h: f64,
        orient_id: u32,
        position_error: f64,
        rotation_error: f64,
        tol: &LookupTolerance,
    ) -> Lookup {
        let row = self.answer_row(i_r, i_t, i_pan);
        let in_table = Self::bit(self.answer_bits(), self.words, row, orient_id);
        let nearest = self.node_id(i_r, i_t, i_pan);
        let node_id = if in_table && row != nearest as usize {
            // The ring answers: the node of the ring nearest in pan that has the orientation.
            let n = self.n_pan;
            (0..n)
                .flat_map(|d| [(i_pan + d) % n, (i_pan + n - d % n) % n])
                .map(|j| self.node_id(i_r, i_t, j))
                .find(|&id| Self::bit(&self.node_bits, self.words, id as usize, orient_id))
                .unwrap_or(nearest)
        } else {
            nearest
        };
        let pan_shift = if self.is_symmetric() {
            let node = self.grid.node(node_id).map_or(0.0, |n| n.pan);
            crate::geometry::wrap_angle(pan_h - node)
        } else {
            0.0
        };
        let beta_run = (in_table && !self.runs.is_empty()).then(|| {
            let (lo, hi) = self.runs[row * self.n_orient as usize + orient_id as usize];
            (
                self.scheme.beta(u32::from(lo)).unwrap_or(f64::NAN),
                self.scheme.beta(u32::from(hi)).unwrap_or(f64::NAN),
            )
        });
        Lookup {
            node_id,
            orient_id,
            in_table,
            feasible: in_table && position_error <= tol.position && rotation_error <= tol.rotation,
            position_error,
            rotation_error,
            beta_run,
            pan_shift,
        }
    }

    /// The fast path of candidate generation: for a hand orientation `r_world` (world frame, whose
    /// z axis is the arm base's) and a hand height `z` (arm base frame), the rings and α samples
    /// that a base pose can put the hand on exactly: a base yaw that turns a node's frame onto the
    /// approach direction `φ = γ − α_i` puts the hand on the sample `(α_i, β_{i_beta})`, at any
    /// node. Only in the paper scheme (`None` otherwise). See [`RingSampler`].
    pub(crate) fn ring_sampler(&self, r_world: &Matrix3<f64>) -> Option<RingSampler> {
        self.alpha_step()?;
        let gamma = r_world[(1, 0)].atan2(r_world[(0, 0)]);
        let m0 = Rotation3::from_axis_angle(&Vector3::z_axis(), -gamma).into_inner() * r_world;
        let (_, i_beta, rotation_error) = self.decompose(&m0);
        Some(RingSampler {
            gamma,
            i_beta,
            rotation_error,
        })
    }

    /// Whether the hand at horizontal distance `ring.rho` and height `z` (arm base frame) looks
    /// up `ring` itself, and its position error (m) there.
    pub(crate) fn on_ring(&self, ring: &Ring, z: f64) -> Option<f64> {
        let zc = z - self.grid.centre[2];
        (self.nearest_ring(ring.rho, zc) == Some((ring.i_r, ring.i_tilt)))
            .then(|| (z - ring.z).abs())
    }

    /// Whether the table answers by rings (rotationally symmetric, so a ring's nodes turn onto
    /// any pan) rather than by nodes.
    pub(crate) fn by_rings(&self) -> bool {
        self.is_symmetric()
    }

    /// The answer row of `ring` at node pan index `i_pan`: the ring itself with symmetry (the
    /// pan is then ignored), else its node at that pan.
    pub(crate) fn row_of(&self, ring: &Ring, i_pan: u32) -> usize {
        self.answer_row(ring.i_r, ring.i_tilt, i_pan)
    }

    /// The answer-row bit and the β run width (rad) of `(row, i_alpha, i_beta)`, when feasible
    /// (paper scheme).
    pub(crate) fn row_sample(&self, row: usize, i_alpha: u32, i_beta: u32) -> Option<f64> {
        let o = i_alpha * self.n_beta + i_beta;
        Self::bit(self.answer_bits(), self.words, row, o).then(|| {
            let (lo, hi) = self.runs[row * self.n_orient as usize + o as usize];
            f64::from(hi - lo + 1) * self.beta_step()
        })
    }

    /// The widest feasible β run (rad) over the α samples of answer row `row` at β index
    /// `i_beta`; 0 when no α of the row has that β feasible (paper scheme).
    pub(crate) fn row_beta_max(&self, row: usize, i_beta: u32) -> f64 {
        f64::from(self.row_beta_max[row * self.n_beta as usize + i_beta as usize])
            * self.beta_step()
    }

    /// The grid centre in the arm base frame (m).
    pub(crate) fn centre(&self) -> [f64; 3] {
        self.grid.centre
    }

    /// The table's node grid.
    #[cfg(test)]
    pub(crate) fn grid(&self) -> &NodeGrid {
        &self.grid
    }

    /// Number of α samples (paper scheme).
    pub(crate) fn alpha_count(&self) -> u32 {
        self.n_alpha
    }

    /// Number of β samples per α (paper scheme).
    pub(crate) fn beta_count(&self) -> u32 {
        self.n_beta
    }

    /// Rings whose height is within `tol` (m) of `z` (arm base frame) and that have any feasible
    /// orientation.
    pub fn rings_near(&self, z: f64, tol: f64) -> impl Iterator<Item = &Ring> + '_ {
        let start = self.rings.partition_point(|r| r.z < z - tol);
        self.rings[start..]
            .iter()
            .take_while(move |r| r.z <= z + tol)
            .filter(|r| r.any_feasible)
    }

    /// The pans (rad) of the grid's nodes.
    pub(crate) fn pans(&self) -> impl Iterator<Item = f64> + '_ {
        let g = &self.grid;
        (0..self.n_pan).map(|i| (g.pan_min_deg + f64::from(i) * g.pan_step_deg).to_radians())
    }
}
