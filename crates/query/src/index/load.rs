//! Loading a table into the index: finding its directory, reading the projected `grasps`
//! columns of every part into the feasibility bits and seeds, and the rings by height.

use std::path::{Path, PathBuf};

use graspmap_table::beta::beta_runs;
use graspmap_table::read::GraspColumns;
use graspmap_table::schema::col;
use graspmap_table::{FileKind, OrientationScheme, TableReader, orient::super_fibonacci};

use super::{Ring, Symmetry, TableIndex};
use crate::error::{Error, IndexError};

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

    /// The SHA-256 (lowercase hex) of the robot settings the table in `dir` was made from (its
    /// `robot_toml_sha256`, `docs/table-format.md` §6), read from its metadata alone: matched
    /// against [`MobileRobot::settings_sha256`](crate::MobileRobot) it names the arm of a robot
    /// with several that the table is for, before the table is loaded with that arm's symmetry.
    ///
    /// # Errors
    ///
    /// As [`TableIndex::load`], for the directory's layout and metadata.
    pub fn settings_sha256(dir: impl AsRef<Path>) -> Result<String, Error> {
        let dir = dir.as_ref();
        let reader = TableReader::open(dir).map_err(|reader| IndexError::Read {
            path: dir.to_path_buf(),
            reader,
        })?;
        Ok(reader.meta().robot_toml_sha256.clone())
    }

    fn read(dir: &Path, symmetry: Symmetry) -> Result<TableIndex, IndexError> {
        let read_err = |reader| IndexError::Read {
            path: dir.to_path_buf(),
            reader,
        };
        let reader = TableReader::open(dir).map_err(read_err)?;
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
        let n_orient = scheme.count() as u32;
        let (n_alpha, n_beta) = (scheme.alpha_count(), scheme.beta_count());
        if n_beta > 256 {
            return Err(IndexError::Unsupported {
                path: dir.to_path_buf(),
                problem: format!("{n_beta} β samples per α; the index holds at most 256"),
            });
        }
        let shape = Shape {
            n_nodes: grid.node_count() as usize,
            n_orient,
            dof: meta.n_joints(),
            words: (n_orient as usize).div_ceil(64),
        };
        let Reached {
            node_bits,
            q,
            reachable_rows,
        } = read_reached(dir, &reader, &shape)?;
        let n_rings = (n_r * n_tilt) as usize;
        let ring_bits = ring_bits(&node_bits, n_rings, n_pan as usize, shape.words);
        let rings = rings(&grid, n_r, n_tilt, &ring_bits, shape.words);
        let uniform = match scheme {
            OrientationScheme::Uniform { count } => {
                (0..count).map(|i| super_fibonacci(i, count)).collect()
            }
            OrientationScheme::Paper { .. } => Vec::new(),
        };
        let symmetric = matches!(symmetry, Symmetry::FirstJointAboutZ { .. });
        let answer_bits = if symmetric { &ring_bits } else { &node_bits };
        let runs = match scheme {
            OrientationScheme::Paper { .. } => {
                run_of_each_beta(answer_bits, shape.words, n_alpha, n_beta)
            }
            OrientationScheme::Uniform { .. } => Vec::new(),
        };
        let row_beta_max = if runs.is_empty() {
            Vec::new()
        } else {
            widest_run_per_beta(answer_bits, &runs, shape.words, n_alpha, n_beta)
        };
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
            dof: shape.dof,
            words: shape.words,
            node_bits,
            ring_bits,
            q,
            runs,
            row_beta_max,
            rings,
            uniform,
            joint_limits,
            reachable_rows,
        })
    }
}

/// The sizes of the index's arrays.
struct Shape {
    n_nodes: usize,
    n_orient: u32,
    dof: usize,
    /// `u64` words of feasibility bits per node or ring.
    words: usize,
}

/// What the `grasps` rows give the index: per node, a bit per reachable orientation and the
/// stored `q` of each (NaN where unreachable), and the count of reachable rows.
struct Reached {
    node_bits: Vec<u64>,
    q: Vec<f32>,
    reachable_rows: u64,
}

/// Reads the `node_id`, `orient_id`, `reachable` and `q` columns of every `grasps` part.
fn read_reached(dir: &Path, reader: &TableReader, shape: &Shape) -> Result<Reached, IndexError> {
    let &Shape {
        n_nodes,
        n_orient,
        dof,
        words,
    } = shape;
    let read_err = |reader| IndexError::Read {
        path: dir.to_path_buf(),
        reader,
    };
    let mut out = Reached {
        node_bits: vec![0u64; n_nodes * words],
        q: vec![f32::NAN; n_nodes * n_orient as usize * dof],
        reachable_rows: 0,
    };
    let columns = [col::NODE_ID, col::ORIENT_ID, col::REACHABLE, col::Q];
    let batches = reader
        .projected(FileKind::Grasps, &columns)
        .map_err(read_err)?;
    // Rows before the current batch, for messages: row numbers count from the table's start.
    let mut first_row = 0usize;
    for batch in batches {
        let batch = batch.map_err(read_err)?;
        let c = GraspColumns::new(&batch, dof);
        let undecodable = |e: graspmap_table::read::DecodeError| decode_err(dir, e.to_string());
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
            out.node_bits[n * words + (o as usize >> 6)] |= 1u64 << (o & 63);
            let dst = (n * n_orient as usize + o as usize) * dof;
            for (slot, &v) in out.q[dst..dst + dof].iter_mut().zip(joints) {
                *slot = v as f32;
            }
            out.reachable_rows += 1;
        }
        first_row += c.len();
    }
    Ok(out)
}

/// Per ring (one `(r, tilt)`, all pans), the union of its nodes' bits.
fn ring_bits(node_bits: &[u64], n_rings: usize, n_pan: usize, words: usize) -> Vec<u64> {
    let mut ring_bits = vec![0u64; n_rings * words];
    for ring in 0..n_rings {
        for p in 0..n_pan {
            let node = ring * n_pan + p;
            for w in 0..words {
                ring_bits[ring * words + w] |= node_bits[node * words + w];
            }
        }
    }
    ring_bits
}

/// The rings of the grid (height and horizontal radius in the arm base frame), sorted by height.
fn rings(
    grid: &graspmap_table::NodeGrid,
    n_r: u32,
    n_tilt: u32,
    ring_bits: &[u64],
    words: usize,
) -> Vec<Ring> {
    let mut rings = Vec::with_capacity((n_r * n_tilt) as usize);
    for i_r in 0..n_r {
        for i_tilt in 0..n_tilt {
            let r = grid.r_min + f64::from(i_r) * grid.r_step;
            let tilt = (grid.tilt_min_deg + f64::from(i_tilt) * grid.tilt_step_deg).to_radians();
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
    rings
}

/// For every row of `bits` (a node or a ring) and every feasible orientation of the paper
/// scheme, the β run (first and last β index) that holds it: the table's
/// [`beta_runs`](graspmap_table::beta::beta_runs) of each α's β flags.
fn run_of_each_beta(bits: &[u64], words: usize, n_alpha: u32, n_beta: u32) -> Vec<(u8, u8)> {
    let n_orient = (n_alpha * n_beta) as usize;
    let rows = bits.len() / words.max(1);
    let mut runs = vec![(0u8, 0u8); rows * n_orient];
    let mut flags = vec![false; n_beta as usize];
    for row in 0..rows {
        if bits[row * words..(row + 1) * words].iter().all(|&w| w == 0) {
            continue;
        }
        for i_a in 0..n_alpha {
            let first = i_a * n_beta;
            for (j, flag) in (0..n_beta).zip(flags.iter_mut()) {
                *flag = TableIndex::bit(bits, words, row, first + j);
            }
            for run in beta_runs(&flags) {
                let slots = row * n_orient + (first as usize + run.start)
                    ..=row * n_orient + (first as usize + run.end);
                runs[slots].fill((run.start as u8, run.end as u8));
            }
        }
    }
    runs
}

/// Per answer row (a ring with symmetry, else a node) and β index, the widest β run (in samples)
/// of any α there: the bound the ranking of a row's candidates uses.
fn widest_run_per_beta(
    ring_bits: &[u64],
    runs: &[(u8, u8)],
    words: usize,
    n_alpha: u32,
    n_beta: u32,
) -> Vec<u8> {
    let n_orient = (n_alpha * n_beta) as usize;
    let n_rings = ring_bits.len() / words.max(1);
    let mut widest = vec![0u8; n_rings * n_beta as usize];
    for ring in 0..n_rings {
        for i_a in 0..n_alpha {
            for j in 0..n_beta {
                let o = i_a * n_beta + j;
                if TableIndex::bit(ring_bits, words, ring, o) {
                    let (lo, hi) = runs[ring * n_orient + o as usize];
                    let m = &mut widest[ring * n_beta as usize + j as usize];
                    *m = (*m).max(hi - lo + 1);
                }
            }
        }
    }
    widest
}
