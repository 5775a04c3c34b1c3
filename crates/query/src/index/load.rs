//! Loading a table into the index: finding its directory, reading the projected `grasps`
//! columns of every part into the feasibility bits and seeds, and the rings by height.

use std::path::{Path, PathBuf};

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
}
