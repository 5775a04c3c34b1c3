//! Coverage figures: how much of the workspace a table reaches, and where it does not.
//!
//! [`compute`] works on one [`NodeTally`] per node, counted from the `grasps` rows themselves
//! (not from `nodes.parquet`, which the integrity checks compare against them), and on the
//! run-length histogram of `beta_ranges.parquet`. It gives:
//!
//! * the share of reachable poses and of nodes with at least one reachable orientation;
//! * the distribution of the per-node *reachability index* (reachable orientations / all
//!   orientations of the scheme);
//! * coverage by **radius shell** (one per grid radius) and by **height slice** (bins of the node
//!   z coordinate, `slice_height` thick, centred on the grid centre's height plus multiples of
//!   the thickness), with, per slice, the smallest and largest horizontal distance `ρ = √(x² + y²)`
//!   from the arm base z axis of the nodes with a reachable orientation — the annulus that base
//!   placement relies on — and how much of that annulus is reachable;
//! * **holes** and the **worst nodes**, using the grid neighbourhood of [`neighbours`];
//! * the distribution of β-range widths.
//!
//! **Neighbours.** Two nodes are neighbours when their grid indices differ by one along exactly
//! one axis (radius, tilt or pan) — up to six neighbours. Along pan the grid wraps when its pan
//! range is a full turn (`n_pan · Δθ = 360°`), so the last pan neighbours the first. A node is
//! *interior* when it has both neighbours along every axis with more than one sample. A **hole**
//! is an interior node with no reachable orientation all of whose neighbours have one. The
//! **worst nodes** are those whose index falls furthest below the mean index of their
//! neighbours. Degenerate nodes (tilt ±90°, `r = 0`, which share one position) are treated like
//! the others.

use std::collections::BTreeMap;

use graspmap_table::{BetaRangeRow, NodeGrid, OrientationScheme, Sampling};
use serde::Serialize;

/// What the `grasps` rows of one node say, counted by the validator.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeTally {
    /// Rows of the node.
    pub rows: u32,
    /// Rows whose status is not `out_of_reach`.
    pub tried: u32,
    /// Reachable rows.
    pub reachable: u32,
    /// Largest stored manipulability over the reachable rows.
    pub max_manipulability: Option<f64>,
}

/// One bin of the reachability-index histogram: nodes with index in `(lo, hi]` (the first bin is
/// exactly 0).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IndexBin {
    /// Lower end (exclusive, except the bin `[0, 0]`).
    pub lo: f64,
    /// Upper end (inclusive).
    pub hi: f64,
    /// Nodes in the bin.
    pub nodes: u64,
}

/// Coverage of one radius shell.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Shell {
    /// Radius index.
    pub i_r: u32,
    /// Radius (m) from the grid centre.
    pub r: f64,
    /// Nodes of the shell.
    pub nodes: u64,
    /// Nodes with at least one reachable orientation.
    pub nodes_reachable: u64,
    /// Rows of the shell.
    pub rows: u64,
    /// Reachable rows.
    pub reachable: u64,
    /// `reachable / rows`.
    pub share: f64,
}

/// Coverage of one height slice.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Slice {
    /// Centre height (m, arm base frame).
    pub z: f64,
    /// Lower bound (inclusive).
    pub z_min: f64,
    /// Upper bound (exclusive).
    pub z_max: f64,
    /// Nodes in the slice.
    pub nodes: u64,
    /// Nodes with at least one reachable orientation.
    pub nodes_reachable: u64,
    /// Rows of the slice's nodes.
    pub rows: u64,
    /// Reachable rows.
    pub reachable: u64,
    /// `reachable / rows`.
    pub share: f64,
    /// Smallest horizontal distance from the arm base z axis of a node with a reachable
    /// orientation (m); `None` when none is reachable.
    pub r_min_reached: Option<f64>,
    /// Largest such distance (m).
    pub r_max_reached: Option<f64>,
    /// Nodes of the slice whose horizontal distance is within `[r_min_reached, r_max_reached]`.
    pub annulus_nodes: u64,
    /// Those of them with a reachable orientation.
    pub annulus_nodes_reachable: u64,
}

/// A node singled out by the report (a hole or one of the worst).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NodeRef {
    /// Node id.
    pub node_id: u32,
    /// Position (m, arm base frame).
    pub position: [f64; 3],
    /// Radius from the grid centre (m).
    pub r: f64,
    /// Pan (deg).
    pub pan_deg: f64,
    /// Tilt (deg).
    pub tilt_deg: f64,
    /// The node's reachability index.
    pub reachability_index: f64,
    /// Number of grid neighbours.
    pub neighbours: u32,
    /// Mean reachability index of the neighbours.
    pub neighbour_mean_index: f64,
}

/// One bar of the β-range width histogram.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WidthBin {
    /// Samples in the run.
    pub run_length: u32,
    /// The run's width in degrees, `run_length · Δβ` (the run's samples stand for that much of β).
    pub width_deg: f64,
    /// Runs of this length.
    pub count: u64,
}

/// The distribution of β-range widths (`beta_ranges.parquet`, spec §7.3).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BetaWidths {
    /// Δβ (deg); `None` for the uniform scheme, which has no β ranges.
    pub beta_step_deg: Option<f64>,
    /// Runs in the file.
    pub runs: u64,
    /// (node, α) pairs with at least one run.
    pub alphas_with_runs: u64,
    /// (node, α) pairs of the table.
    pub alphas_total: u64,
    /// Runs by length, 1 … n_β.
    pub histogram: Vec<WidthBin>,
    /// Mean width (deg); `None` without runs.
    pub mean_width_deg: Option<f64>,
    /// Median width (deg).
    pub median_width_deg: Option<f64>,
    /// Largest width (deg).
    pub max_width_deg: Option<f64>,
}

/// What the β-range file holds, as counted by the validator.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BetaRuns {
    /// Runs by run length (index = run length; index 0 unused).
    pub by_length: Vec<u64>,
    /// (node, α) pairs with at least one run.
    pub alphas_with_runs: u64,
}

impl BetaRuns {
    /// The counts of the rows of `beta_ranges.parquet`, in file order.
    pub fn of(rows: &[BetaRangeRow]) -> BetaRuns {
        let mut runs = BetaRuns::default();
        let mut last: Option<(u32, u64)> = None;
        for r in rows {
            let len = r.run_length as usize;
            if runs.by_length.len() <= len {
                runs.by_length.resize(len + 1, 0);
            }
            runs.by_length[len] += 1;
            let key = (r.node_id, r.alpha.to_bits());
            if last != Some(key) {
                runs.alphas_with_runs += 1;
                last = Some(key);
            }
        }
        runs
    }
}

/// Per-node values kept for the figures (not part of the JSON, which would be as long as the
/// table's node count; `nodes.parquet` has them).
#[derive(Clone, Debug, PartialEq)]
pub struct NodeValue {
    /// Node id.
    pub node_id: u32,
    /// Radius index.
    pub i_r: u32,
    /// Tilt index.
    pub i_tilt: u32,
    /// Position (m, arm base frame).
    pub position: [f64; 3],
    /// Reachability index.
    pub index: f64,
}

/// The coverage section of a report. See the [module documentation](self).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Coverage {
    /// Rows counted.
    pub rows: u64,
    /// Reachable rows.
    pub reachable: u64,
    /// `reachable / rows`: the share of reachable poses (the figure `min_coverage` bounds).
    pub pose_share: f64,
    /// Nodes of the grid.
    pub nodes: u64,
    /// Nodes with at least one reachable orientation.
    pub nodes_reachable: u64,
    /// `nodes_reachable / nodes`.
    pub node_share: f64,
    /// Rows by status (spec §7.4 names).
    pub by_status: BTreeMap<String, u64>,
    /// Mean reachability index over the nodes.
    pub mean_index: f64,
    /// Histogram of the reachability index: `[0]`, `(0, 0.1]`, …, `(0.9, 1]`.
    pub index_histogram: Vec<IndexBin>,
    /// Coverage per radius shell.
    pub shells: Vec<Shell>,
    /// Thickness of the height slices (m).
    pub slice_height: f64,
    /// Coverage per height slice, bottom up.
    pub slices: Vec<Slice>,
    /// Holes: unreachable interior nodes whose neighbours are all reachable.
    pub holes: Vec<NodeRef>,
    /// Nodes whose index falls furthest below their neighbours' mean.
    pub worst_nodes: Vec<NodeRef>,
    /// β-range widths.
    pub beta_widths: BetaWidths,
    /// Per-node values for the figures.
    #[serde(skip)]
    pub node_values: Vec<NodeValue>,
    /// The node grid, for the figures.
    #[serde(skip)]
    pub grid: NodeGrid,
}

/// The grid neighbours of node `id` (see the [module documentation](self)) and whether the node
/// is interior.
///
/// ```
/// use graspmap_validator::coverage::neighbours;
/// let grid: graspmap_table::NodeGrid = serde_json::from_str(r#"{"r_min": 0.2, "r_max": 0.6,
///     "r_step": 0.2, "pan_step_deg": 90, "tilt_min_deg": 0, "tilt_max_deg": 60,
///     "tilt_step_deg": 30}"#).unwrap();
/// // 3 radii × 3 tilts × 4 pans; node 16 = (i_r 1, i_tilt 1, i_pan 0): pan wraps to i_pan 3.
/// let (mut ids, interior) = neighbours(&grid, 16);
/// ids.sort();
/// assert_eq!(ids, vec![4, 12, 17, 19, 20, 28]);
/// assert!(interior);
/// assert!(!neighbours(&grid, 0).1);
/// ```
pub fn neighbours(grid: &NodeGrid, id: u32) -> (Vec<u32>, bool) {
    let (n_r, n_tilt, n_pan) = (grid.r_count(), grid.tilt_count(), grid.pan_count());
    let id = u64::from(id);
    let i_pan = id % n_pan;
    let i_tilt = (id / n_pan) % n_tilt;
    let i_r = id / (n_pan * n_tilt);
    let full_turn = ((n_pan as f64) * grid.pan_step_deg - 360.0).abs() <= 1e-9 * grid.pan_step_deg;
    let node_id = |r: u64, t: u64, p: u64| ((r * n_tilt + t) * n_pan + p) as u32;
    let mut out = Vec::with_capacity(6);
    let mut interior = true;
    // Radius and tilt: no wrap.
    for (i, n, make) in [
        (
            i_r,
            n_r,
            &(|v: u64| node_id(v, i_tilt, i_pan)) as &dyn Fn(u64) -> u32,
        ),
        (i_tilt, n_tilt, &|v: u64| node_id(i_r, v, i_pan)),
    ] {
        if n > 1 {
            let below = i > 0;
            let above = i + 1 < n;
            if below {
                out.push(make(i - 1));
            }
            if above {
                out.push(make(i + 1));
            }
            interior &= below && above;
        }
    }
    if n_pan > 1 {
        let below = if i_pan > 0 {
            Some(i_pan - 1)
        } else if full_turn {
            Some(n_pan - 1)
        } else {
            None
        };
        let above = if i_pan + 1 < n_pan {
            Some(i_pan + 1)
        } else if full_turn {
            Some(0)
        } else {
            None
        };
        interior &= below.is_some() && above.is_some();
        for p in [below, above].into_iter().flatten() {
            let id = node_id(i_r, i_tilt, p);
            if !out.contains(&id) {
                out.push(id);
            }
        }
    }
    (out, interior)
}

/// Computes the coverage figures of a table with `sampling` from one tally per node (index =
/// node id), the row counts per status and the β runs. `slice_height` in m; `worst` nodes are
/// listed. See the [module documentation](self).
pub fn compute(
    sampling: &Sampling,
    tallies: &[NodeTally],
    by_status: BTreeMap<String, u64>,
    beta: &BetaRuns,
    slice_height: f64,
    worst: usize,
) -> Coverage {
    let grid = &sampling.grid;
    let n_orient = sampling.orientation_count().max(1) as f64;
    let nodes: Vec<_> = grid.nodes().take(tallies.len()).collect();
    let index: Vec<f64> = tallies
        .iter()
        .map(|t| f64::from(t.reachable) / n_orient)
        .collect();
    let rows: u64 = tallies.iter().map(|t| u64::from(t.rows)).sum();
    let reachable: u64 = tallies.iter().map(|t| u64::from(t.reachable)).sum();
    let nodes_reachable = tallies.iter().filter(|t| t.reachable > 0).count() as u64;
    let share = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };

    let mut index_histogram: Vec<IndexBin> = std::iter::once(IndexBin {
        lo: 0.0,
        hi: 0.0,
        nodes: 0,
    })
    .chain((0..10).map(|b| IndexBin {
        lo: f64::from(b) / 10.0,
        hi: f64::from(b + 1) / 10.0,
        nodes: 0,
    }))
    .collect();
    for &v in &index {
        let bin = if v <= 0.0 {
            0
        } else {
            ((v * 10.0).ceil() as usize).clamp(1, 10)
        };
        index_histogram[bin].nodes += 1;
    }

    let mut shells: Vec<Shell> = (0..grid.r_count() as u32)
        .map(|i_r| Shell {
            i_r,
            r: grid.r_min + f64::from(i_r) * grid.r_step,
            nodes: 0,
            nodes_reachable: 0,
            rows: 0,
            reachable: 0,
            share: 0.0,
        })
        .collect();
    for (node, t) in nodes.iter().zip(tallies) {
        if let Some(s) = shells.get_mut(node.i_r as usize) {
            s.nodes += 1;
            s.nodes_reachable += u64::from(t.reachable > 0);
            s.rows += u64::from(t.rows);
            s.reachable += u64::from(t.reachable);
        }
    }
    for s in &mut shells {
        s.share = share(s.reachable, s.rows);
    }

    // Height slices, centred on the grid centre's height.
    let z0 = grid.centre[2];
    let slice_of = |z: f64| ((z - z0) / slice_height).round() as i64;
    let mut by_slice: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (i, node) in nodes.iter().enumerate() {
        by_slice
            .entry(slice_of(node.position[2]))
            .or_default()
            .push(i);
    }
    let rho = |p: &[f64; 3]| p[0].hypot(p[1]);
    let slices = by_slice
        .into_iter()
        .map(|(k, members)| {
            let z = z0 + k as f64 * slice_height;
            let reached: Vec<f64> = members
                .iter()
                .filter(|&&i| tallies[i].reachable > 0)
                .map(|&i| rho(&nodes[i].position))
                .collect();
            let r_min = reached.iter().copied().reduce(f64::min);
            let r_max = reached.iter().copied().reduce(f64::max);
            let (mut annulus, mut annulus_reached) = (0, 0);
            if let (Some(lo), Some(hi)) = (r_min, r_max) {
                for &i in &members {
                    let d = rho(&nodes[i].position);
                    if d >= lo - 1e-9 && d <= hi + 1e-9 {
                        annulus += 1;
                        annulus_reached += u64::from(tallies[i].reachable > 0);
                    }
                }
            }
            let rows: u64 = members.iter().map(|&i| u64::from(tallies[i].rows)).sum();
            let reachable: u64 = members
                .iter()
                .map(|&i| u64::from(tallies[i].reachable))
                .sum();
            Slice {
                z,
                z_min: z - slice_height / 2.0,
                z_max: z + slice_height / 2.0,
                nodes: members.len() as u64,
                nodes_reachable: reached.len() as u64,
                rows,
                reachable,
                share: share(reachable, rows),
                r_min_reached: r_min,
                r_max_reached: r_max,
                annulus_nodes: annulus,
                annulus_nodes_reachable: annulus_reached,
            }
        })
        .collect();

    // Holes and the worst nodes.
    let mut holes = Vec::new();
    let mut dips: Vec<(f64, NodeRef)> = Vec::new();
    for (i, node) in nodes.iter().enumerate() {
        let (nb, interior) = neighbours(grid, node.id);
        let nb: Vec<usize> = nb
            .into_iter()
            .map(|id| id as usize)
            .filter(|&j| j < tallies.len())
            .collect();
        if nb.is_empty() {
            continue;
        }
        let mean = nb.iter().map(|&j| index[j]).sum::<f64>() / nb.len() as f64;
        let node_ref = NodeRef {
            node_id: node.id,
            position: node.position,
            r: node.r,
            pan_deg: grid.pan_min_deg + f64::from(node.i_pan) * grid.pan_step_deg,
            tilt_deg: grid.tilt_min_deg + f64::from(node.i_tilt) * grid.tilt_step_deg,
            reachability_index: index[i],
            neighbours: nb.len() as u32,
            neighbour_mean_index: mean,
        };
        if interior && tallies[i].reachable == 0 && nb.iter().all(|&j| tallies[j].reachable > 0) {
            holes.push(node_ref.clone());
        }
        let deficit = mean - index[i];
        if deficit > 0.0 {
            dips.push((deficit, node_ref));
        }
    }
    dips.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.node_id.cmp(&b.1.node_id)));
    let worst_nodes = dips.into_iter().take(worst).map(|(_, n)| n).collect();

    let beta_step_deg = match sampling.orientations {
        OrientationScheme::Paper { beta_step_deg, .. } => Some(beta_step_deg),
        OrientationScheme::Uniform { .. } => None,
    };
    let alphas_total = u64::from(sampling.orientations.alpha_count()) * nodes.len() as u64;
    let beta_widths = beta_widths(beta, beta_step_deg, alphas_total, sampling);

    Coverage {
        rows,
        reachable,
        pose_share: share(reachable, rows),
        nodes: nodes.len() as u64,
        nodes_reachable,
        node_share: share(nodes_reachable, nodes.len() as u64),
        by_status,
        mean_index: if index.is_empty() {
            0.0
        } else {
            index.iter().sum::<f64>() / index.len() as f64
        },
        index_histogram,
        shells,
        slice_height,
        slices,
        holes,
        worst_nodes,
        beta_widths,
        node_values: nodes
            .iter()
            .zip(&index)
            .map(|(n, &v)| NodeValue {
                node_id: n.id,
                i_r: n.i_r,
                i_tilt: n.i_tilt,
                position: n.position,
                index: v,
            })
            .collect(),
        grid: grid.clone(),
    }
}

fn beta_widths(
    beta: &BetaRuns,
    beta_step_deg: Option<f64>,
    alphas_total: u64,
    sampling: &Sampling,
) -> BetaWidths {
    let step = beta_step_deg.unwrap_or(0.0);
    let n_beta = sampling.orientations.beta_count() as usize;
    let longest = beta.by_length.len().saturating_sub(1).max(n_beta);
    let histogram: Vec<WidthBin> = (1..=longest)
        .map(|len| WidthBin {
            run_length: len as u32,
            width_deg: len as f64 * step,
            count: beta.by_length.get(len).copied().unwrap_or(0),
        })
        .collect();
    let runs: u64 = histogram.iter().map(|b| b.count).sum();
    let width_at = |rank: u64| {
        // The width of the run at 0-based position `rank` in width order.
        let mut seen = 0;
        histogram.iter().find_map(|b| {
            seen += b.count;
            (seen > rank).then_some(b.width_deg)
        })
    };
    let (mean, median, max) = if runs == 0 || beta_step_deg.is_none() {
        (None, None, None)
    } else {
        let total: f64 = histogram.iter().map(|b| b.width_deg * b.count as f64).sum();
        let median = if runs % 2 == 1 {
            width_at(runs / 2)
        } else {
            width_at(runs / 2 - 1)
                .zip(width_at(runs / 2))
                .map(|(a, b)| (a + b) / 2.0)
        };
        let max = histogram
            .iter()
            .rev()
            .find(|b| b.count > 0)
            .map(|b| b.width_deg);
        (Some(total / runs as f64), median, max)
    };
    BetaWidths {
        beta_step_deg,
        runs,
        alphas_with_runs: beta.alphas_with_runs,
        alphas_total,
        histogram,
        mean_width_deg: mean,
        median_width_deg: median,
        max_width_deg: max,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sampling(json: &str) -> Sampling {
        let s: Sampling = serde_json::from_str(json).unwrap();
        s.validate().unwrap();
        s
    }

    /// 3 radii × 3 tilts × 4 pans (full turn), 36 orientations per node.
    fn small() -> Sampling {
        sampling(
            r#"{"grid": {"r_min": 0.2, "r_max": 0.6, "r_step": 0.2, "pan_step_deg": 90,
                "tilt_min_deg": -30, "tilt_max_deg": 30, "tilt_step_deg": 30},
                "orientations": {"scheme": "paper", "alpha_step_deg": 60, "beta_step_deg": 30}}"#,
        )
    }

    fn tallies(s: &Sampling, reachable: impl Fn(u32) -> u32) -> Vec<NodeTally> {
        let n = s.orientation_count() as u32;
        (0..s.node_count() as u32)
            .map(|id| NodeTally {
                rows: n,
                tried: n,
                reachable: reachable(id),
                max_manipulability: None,
            })
            .collect()
    }

    #[test]
    fn neighbours_do_not_wrap_a_partial_pan_range() {
        let s = sampling(
            r#"{"grid": {"r_min": 0.5, "r_max": 0.5, "r_step": 0.1, "pan_min_deg": 0,
                "pan_max_deg": 270, "pan_step_deg": 90, "tilt_min_deg": 0, "tilt_max_deg": 0,
                "tilt_step_deg": 10}}"#,
        );
        // One radius, one tilt, pans 0°, 90°, 180°: a line of three nodes.
        assert_eq!(neighbours(&s.grid, 0), (vec![1], false));
        assert_eq!(neighbours(&s.grid, 1), (vec![0, 2], true));
        assert_eq!(neighbours(&s.grid, 2), (vec![1], false));
    }

    #[test]
    fn a_single_unreachable_interior_node_is_a_hole() {
        let s = small();
        // Interior nodes: i_r = 1 and i_tilt = 1, i.e. ids 16..20. Make node 17 unreachable.
        let t = tallies(&s, |id| if id == 17 { 0 } else { 10 });
        let c = compute(&s, &t, BTreeMap::new(), &BetaRuns::default(), 0.2, 3);
        assert_eq!(c.holes.len(), 1);
        assert_eq!(c.holes[0].node_id, 17);
        assert_eq!(c.holes[0].neighbours, 6);
        assert_eq!(c.worst_nodes[0].node_id, 17);
        assert!((c.worst_nodes[0].neighbour_mean_index - 10.0 / 36.0).abs() < 1e-12);
        assert_eq!(c.nodes, 36);
        assert_eq!(c.nodes_reachable, 35);
        assert_eq!(c.index_histogram[0].nodes, 1);
        // 10/36 = 0.28 lies in (0.2, 0.3].
        assert_eq!(c.index_histogram[3].nodes, 35);
    }

    #[test]
    fn unreachable_boundary_nodes_and_pairs_are_not_holes() {
        let s = small();
        // A boundary node (i_r = 0) and two adjacent interior nodes.
        let t = tallies(&s, |id| if [0, 17, 18].contains(&id) { 0 } else { 5 });
        let c = compute(&s, &t, BTreeMap::new(), &BetaRuns::default(), 0.2, 10);
        assert!(c.holes.is_empty(), "{:?}", c.holes);
        let worst: Vec<u32> = c.worst_nodes.iter().map(|n| n.node_id).collect();
        assert!(worst.contains(&0) && worst.contains(&17) && worst.contains(&18));
    }

    #[test]
    fn shells_and_slices_count_rows_and_the_reached_annulus() {
        let s = small();
        // Reach only the middle radius (0.4 m).
        let t = tallies(&s, |id| if id / 12 == 1 { 36 } else { 0 });
        let c = compute(&s, &t, BTreeMap::new(), &BetaRuns::default(), 0.05, 0);
        assert_eq!(c.shells.len(), 3);
        assert_eq!(c.shells[1].share, 1.0);
        assert_eq!(c.shells[0].reachable + c.shells[2].reachable, 0);
        assert!((c.pose_share - 1.0 / 3.0).abs() < 1e-12);
        // The slice at z = 0 holds the tilt-0 nodes of all radii; only ρ = 0.4 is reached.
        let mid = c.slices.iter().find(|sl| sl.z.abs() < 1e-12).unwrap();
        assert_eq!(mid.nodes, 12);
        assert!((mid.r_min_reached.unwrap() - 0.4).abs() < 1e-12);
        assert!((mid.r_max_reached.unwrap() - 0.4).abs() < 1e-12);
        assert_eq!((mid.annulus_nodes, mid.annulus_nodes_reachable), (4, 4));
        // z = 0.4 sin 30° = 0.2 holds the tilted ring of radius 0.4 m (ρ = 0.4 cos 30°).
        let up = c
            .slices
            .iter()
            .find(|sl| (sl.z - 0.2).abs() < 1e-9)
            .unwrap();
        assert!((up.r_max_reached.unwrap() - 0.4 * 30f64.to_radians().cos()).abs() < 1e-12);
        // A slice with nothing reached has no annulus.
        let low = c
            .slices
            .iter()
            .find(|sl| (sl.z + 0.1).abs() < 1e-9)
            .unwrap();
        assert_eq!(low.r_min_reached, None);
        assert_eq!(low.annulus_nodes, 0);
    }

    #[test]
    fn beta_widths_histogram_mean_and_median() {
        let s = small(); // Δβ = 30°, 6 β samples
        let beta = BetaRuns {
            by_length: vec![0, 4, 0, 1, 0, 0, 1],
            alphas_with_runs: 6,
        };
        let c = compute(&s, &tallies(&s, |_| 1), BTreeMap::new(), &beta, 0.2, 0);
        let w = &c.beta_widths;
        assert_eq!(w.runs, 6);
        assert_eq!(w.histogram.len(), 6);
        assert_eq!(w.histogram[2].width_deg, 90.0);
        assert_eq!(w.max_width_deg, Some(180.0));
        assert_eq!(w.median_width_deg, Some(30.0));
        assert!((w.mean_width_deg.unwrap() - (4.0 * 30.0 + 90.0 + 180.0) / 6.0).abs() < 1e-12);
        assert_eq!(w.alphas_total, 36 * 6);
    }
}
