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
//! of nearest-node look-up disappears. [`Symmetry::detect`] decides this from the arm model.

use std::path::{Path, PathBuf};

use graspmap_table::read::GraspColumns;
use graspmap_table::schema::col;
use graspmap_table::{
    FileKind, NodeGrid, OrientationScheme, Quat, TableMeta, TableReader, orient::super_fibonacci,
};
use nalgebra::{Isometry3, Matrix3, Rotation3, Vector3};

use crate::error::{Error, IndexError};
use crate::geometry::rotation_distance;

/// The table directory that `path` names: `path` itself when it holds table files (any name of
/// `docs/table-format.md` §4: `grasps.parquet`, `manifest-2-of-4.json`, ...), else the one
/// subdirectory of `path` that does. So a planner, like `base-pose --table`, may be pointed at a
/// robot's folder of tables (`tables/mobile-ur5`) while it holds a single table. Only names are
/// looked at: whether the table is complete and readable is [`TableIndex::load`]'s check.
///
/// ```
/// # let repo = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
/// let dir = graspmap_query::find_table(repo.join("tables/reference/mobile-ur5"))?;
/// assert!(dir.join("manifest.json").is_file());
/// // A table directory names itself.
/// assert_eq!(graspmap_query::find_table(&dir)?, dir);
/// # Ok::<(), graspmap_query::Error>(())
/// ```
///
/// # Errors
///
/// An [`Error`] of kind [`ErrorKind::Table`](crate::ErrorKind::Table) naming `path`: it cannot
/// be listed (it does not exist, or is not a directory), or it holds no table files and no
/// subdirectory with any, or several subdirectories hold tables (the message lists them).
pub fn find_table(path: impl AsRef<Path>) -> Result<PathBuf, Error> {
    let path = path.as_ref();
    let holds_table = |dir: &Path| -> Result<bool, std::io::Error> {
        for entry in std::fs::read_dir(dir)? {
            let name = entry?.file_name();
            let name = name.to_string_lossy();
            // A malformed part name (`grasps-5-of-4.parquet`) is still a table's file: the
            // reader reports it.
            if !matches!(graspmap_table::layout::parse_name(&name), Ok(None)) {
                return Ok(true);
            }
        }
        Ok(false)
    };
    let list = |source| IndexError::List {
        path: path.to_path_buf(),
        source,
    };
    if holds_table(path).map_err(list)? {
        return Ok(path.to_path_buf());
    }
    let mut tables = Vec::new();
    for entry in std::fs::read_dir(path).map_err(list)? {
        let sub = entry.map_err(list)?.path();
        // Subdirectories that cannot be listed hold no table we could read.
        if sub.is_dir() && holds_table(&sub).unwrap_or(false) {
            tables.push(sub);
        }
    }
    tables.sort();
    let problem = match tables.len() {
        1 => return Ok(tables.pop().expect("one table")),
        0 => "not a table directory: it holds no table files (grasps*.parquet, nodes*.parquet, \
              beta_ranges*.parquet, manifest*.json) and no subdirectory that does"
            .to_string(),
        n => format!(
            "holds {n} tables ({}); name one of them",
            tables
                .iter()
                .map(|t| t.file_name().unwrap_or_default().to_string_lossy())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    Err(IndexError::NotFound {
        path: path.to_path_buf(),
        problem,
    }
    .into())
}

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
    pub fn detect(model: &graspmap_kinematics::Model) -> Symmetry {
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
    /// With symmetry in the paper scheme, per (ring, β index): the widest feasible β run (in β
    /// steps) over the ring's α samples at that β; 0 when no α has it.
    ring_beta_max: Vec<u8>,
    rings: Vec<Ring>,
    uniform: Vec<Quat>,
    joint_limits: Vec<(f64, f64)>,
    reachable_rows: u64,
}

fn decode_err(path: &Path, message: impl Into<String>) -> IndexError {
    IndexError::Decode {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

impl TableIndex {
    /// Loads the table in `dir` (a complete table directory, sharded or not) into an index.
    /// Reads only the `node_id`, `orient_id`, `reachable` and `q` columns of `grasps`.
    ///
    /// `symmetry` is dropped to [`Symmetry::None`] when the grid centre is off the arm base z
    /// axis.
    ///
    /// # Errors
    ///
    /// An [`Error`] of kind [`ErrorKind::Table`](crate::ErrorKind::Table) when the directory
    /// fails the table reader's checks (layout, version, schema, shards), a file cannot be
    /// decoded or a row's ids are out of range.
    pub fn load(dir: impl AsRef<Path>, symmetry: Symmetry) -> Result<TableIndex, Error> {
        Self::read(dir.as_ref(), symmetry).map_err(Error::from)
    }

    fn read(dir: &Path, symmetry: Symmetry) -> Result<TableIndex, IndexError> {
        let reader = TableReader::open(dir).map_err(|reader| IndexError::Read {
            path: dir.to_path_buf(),
            reader,
        })?;
        let meta = reader.meta().clone();
        let grid = meta.sampling.grid.clone();
        let scheme = meta.sampling.orientations.clone();
        let manifest = reader.manifest().map_err(|e| IndexError::Unsupported {
            path: dir.to_path_buf(),
            problem: format!("manifest: {e}"),
        })?;
        let joint_limits = manifest
            .joints
            .iter()
            .map(|j| {
                (
                    j.lower.unwrap_or(f64::NEG_INFINITY),
                    j.upper.unwrap_or(f64::INFINITY),
                )
            })
            .collect();
        let symmetry = if grid.centre[0].abs() > 1e-12 || grid.centre[1].abs() > 1e-12 {
            Symmetry::None
        } else {
            symmetry
        };
        let (n_r, n_tilt, n_pan) = (
            grid.r_count() as u32,
            grid.tilt_count() as u32,
            grid.pan_count() as u32,
        );
        let n_nodes = grid.node_count() as usize;
        let n_orient = scheme.count() as u32;
        let dof = meta.n_joints();
        let words = (n_orient as usize).div_ceil(64);
        let mut node_bits = vec![0u64; n_nodes * words];
        let mut q = vec![f32::NAN; n_nodes * n_orient as usize * dof];
        let mut reachable_rows = 0u64;
        let columns = [col::NODE_ID, col::ORIENT_ID, col::REACHABLE, col::Q];
        let batches = reader
            .projected(FileKind::Grasps, &columns)
            .map_err(|reader| IndexError::Read {
                path: dir.to_path_buf(),
                reader,
            })?;
        // Rows before the current batch, for messages: row numbers count from the table's start.
        let mut first_row = 0usize;
        for batch in batches {
            let batch = batch.map_err(|reader| IndexError::Read {
                path: dir.to_path_buf(),
                reader,
            })?;
            let c = GraspColumns::new(&batch, dof);
            let undecodable = |e: graspmap_table::read::DecodeError| IndexError::Decode {
                path: dir.to_path_buf(),
                message: e.to_string(),
            };
            let (node_id, orient_id) = (
                c.node_id().map_err(undecodable)?,
                c.orient_id().map_err(undecodable)?,
            );
            let (reachable, q_rows) = (
                c.reachable().map_err(undecodable)?,
                c.q().map_err(undecodable)?,
            );
            for i in 0..c.len() {
                if !reachable.value(i) {
                    continue;
                }
                let (n, o) = (node_id[i] as usize, orient_id[i]);
                if n >= n_nodes || o >= n_orient {
                    return Err(decode_err(
                        dir,
                        format!(
                            "grasps row {}: node_id {n} or orient_id {o} out of the grid",
                            first_row + i
                        ),
                    ));
                }
                let Some(joints) = q_rows.get(i) else {
                    return Err(decode_err(
                        dir,
                        format!("grasps row {}: reachable without q", first_row + i),
                    ));
                };
                node_bits[n * words + (o as usize >> 6)] |= 1u64 << (o & 63);
                let dst = (n * n_orient as usize + o as usize) * dof;
                for (slot, &v) in q[dst..dst + dof].iter_mut().zip(joints) {
                    *slot = v as f32;
                }
                reachable_rows += 1;
            }
            first_row += c.len();
        }
        let n_rings = (n_r * n_tilt) as usize;
        let mut ring_bits = vec![0u64; n_rings * words];
        for ring in 0..n_rings {
            for p in 0..n_pan as usize {
                let node = ring * n_pan as usize + p;
                for w in 0..words {
                    ring_bits[ring * words + w] |= node_bits[node * words + w];
                }
            }
        }
        let mut rings = Vec::with_capacity(n_rings);
        for i_r in 0..n_r {
            for i_tilt in 0..n_tilt {
                let r = grid.r_min + f64::from(i_r) * grid.r_step;
                let tilt =
                    (grid.tilt_min_deg + f64::from(i_tilt) * grid.tilt_step_deg).to_radians();
                let ring = (i_r * n_tilt + i_tilt) as usize;
                rings.push(Ring {
                    i_r,
                    i_tilt,
                    z: grid.centre[2] + r * tilt.sin(),
                    rho: r * tilt.cos(),
                    any_feasible: ring_bits[ring * words..(ring + 1) * words]
                        .iter()
                        .any(|&w| w != 0),
                });
            }
        }
        rings.sort_by(|a, b| a.z.total_cmp(&b.z));
        let (n_alpha, n_beta) = (scheme.alpha_count(), scheme.beta_count());
        if n_beta > 256 {
            return Err(IndexError::Unsupported {
                path: dir.to_path_buf(),
                problem: format!("{n_beta} β samples per α; the index holds at most 256"),
            });
        }
        let uniform = match scheme {
            OrientationScheme::Uniform { count } => {
                (0..count).map(|i| super_fibonacci(i, count)).collect()
            }
            OrientationScheme::Paper { .. } => Vec::new(),
        };
        let symmetric = matches!(symmetry, Symmetry::FirstJointAboutZ { .. });
        let answer_bits = if symmetric { &ring_bits } else { &node_bits };
        let mut runs = Vec::new();
        if let OrientationScheme::Paper { .. } = scheme {
            let rows = answer_bits.len() / words.max(1);
            runs = vec![(0u8, 0u8); rows * n_orient as usize];
            let bit = |row: usize, o: u32| Self::bit(answer_bits, words, row, o);
            for row in 0..rows {
                for i_a in 0..n_alpha {
                    let mut j = 0;
                    while j < n_beta {
                        if !bit(row, i_a * n_beta + j) {
                            j += 1;
                            continue;
                        }
                        let lo = j;
                        while j + 1 < n_beta && bit(row, i_a * n_beta + j + 1) {
                            j += 1;
                        }
                        for b in lo..=j {
                            runs[row * n_orient as usize + (i_a * n_beta + b) as usize] =
                                (lo as u8, j as u8);
                        }
                        j += 1;
                    }
                }
            }
        }
        let mut ring_beta_max = Vec::new();
        if symmetric && !runs.is_empty() {
            ring_beta_max = vec![0u8; n_rings * n_beta as usize];
            for ring in 0..n_rings {
                for i_a in 0..n_alpha {
                    for j in 0..n_beta {
                        let o = i_a * n_beta + j;
                        if Self::bit(&ring_bits, words, ring, o) {
                            let (lo, hi) = runs[ring * n_orient as usize + o as usize];
                            let m = &mut ring_beta_max[ring * n_beta as usize + j as usize];
                            *m = (*m).max(hi - lo + 1);
                        }
                    }
                }
            }
        }
        let full_turn = (f64::from(n_pan) * grid.pan_step_deg - 360.0).abs() < 1e-6
            && grid.pan_max_deg - grid.pan_min_deg >= 360.0 - 1e-9;
        Ok(TableIndex {
            dir: dir.to_path_buf(),
            meta,
            grid,
            scheme,
            symmetry,
            n_r,
            n_tilt,
            n_pan,
            n_orient,
            n_alpha,
            n_beta,
            full_turn,
            dof,
            words,
            node_bits,
            ring_bits,
            q,
            runs,
            ring_beta_max,
            rings,
            uniform,
            joint_limits,
            reachable_rows,
        })
    }

    /// The table directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The table's metadata.
    pub fn meta(&self) -> &TableMeta {
        &self.meta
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
    /// that a base pose can put the hand on exactly. Only with symmetry in the paper scheme
    /// (`None` otherwise). See [`RingSampler`].
    pub(crate) fn ring_sampler(&self, r_world: &Matrix3<f64>) -> Option<RingSampler> {
        if !(self.is_symmetric() && self.alpha_step().is_some()) {
            return None;
        }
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

    /// The answer-row bit and the β run width (rad) of `(ring, i_alpha, i_beta)`, when feasible.
    pub(crate) fn ring_sample(&self, ring: &Ring, i_alpha: u32, i_beta: u32) -> Option<f64> {
        let row = (ring.i_r * self.n_tilt + ring.i_tilt) as usize;
        let o = i_alpha * self.n_beta + i_beta;
        Self::bit(&self.ring_bits, self.words, row, o).then(|| {
            let (lo, hi) = self.runs[row * self.n_orient as usize + o as usize];
            f64::from(hi - lo + 1) * self.beta_step()
        })
    }

    /// The widest feasible β run (rad) over the α samples of `ring` at β index `i_beta`; 0 when
    /// no α of the ring has that β feasible (fast path only).
    pub(crate) fn ring_beta_max(&self, ring: &Ring, i_beta: u32) -> f64 {
        let row = (ring.i_r * self.n_tilt + ring.i_tilt) as usize;
        f64::from(self.ring_beta_max[row * self.n_beta as usize + i_beta as usize])
            * self.beta_step()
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
