//! Runs of consecutive feasible β: the paper's Table 1 (spec §7.3).
//!
//! [`beta_runs`] is the pure core: one α's reachable bits in β order in, maximal runs out.
//! [`node_beta_ranges`] applies it to every α of one node in the paper scheme and yields the rows
//! of `beta_ranges.parquet`. Runs never wrap around: β covers only `[180°, 360°)`, so its last and
//! first samples are not neighbours.

use crate::grid::Node;
use crate::orient::OrientationScheme;
use crate::rows::BetaRangeRow;

/// A maximal run of consecutive `true` bits: indices `start ..= end`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Run {
    /// Index of the first bit of the run.
    pub start: usize,
    /// Index of the last bit of the run (inclusive).
    pub end: usize,
}

impl Run {
    /// Number of bits in the run, ≥ 1.
    pub fn len(&self) -> usize {
        self.end - self.start + 1
    }

    /// Always false: a run has at least one bit. (Present for clippy's `len_without_is_empty`.)
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// The maximal runs of `true` in `bits`, in order. No wrap-around: a run ending at the last index
/// and one starting at index 0 stay two runs.
///
/// ```
/// use graspmap_table::beta::{Run, beta_runs};
/// let bits = [true, true, false, true, false, false, true];
/// assert_eq!(
///     beta_runs(&bits),
///     vec![Run { start: 0, end: 1 }, Run { start: 3, end: 3 }, Run { start: 6, end: 6 }]
/// );
/// ```
pub fn beta_runs(bits: &[bool]) -> Vec<Run> {
    let mut runs = Vec::new();
    let mut start = None;
    for (i, &bit) in bits.iter().enumerate() {
        match (bit, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                runs.push(Run {
                    start: s,
                    end: i - 1,
                });
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        runs.push(Run {
            start: s,
            end: bits.len() - 1,
        });
    }
    runs
}

/// The `beta_ranges` rows of one node (spec §7.3): for each α in order, the runs of reachable β.
///
/// `reachable` holds the node's reachable flags indexed by `orient_id` (length `scheme.count()`).
/// Returns no rows for the uniform scheme or when the length does not match.
pub fn node_beta_ranges(
    scheme: &OrientationScheme,
    node: &Node,
    reachable: &[bool],
) -> Vec<BetaRangeRow> {
    let (n_alpha, n_beta) = (scheme.alpha_count() as usize, scheme.beta_count() as usize);
    let Some(beta_step) = scheme.beta_step() else {
        return Vec::new();
    };
    if n_beta == 0 || reachable.len() != n_alpha * n_beta {
        return Vec::new();
    }
    let mut rows = Vec::new();
    for (i_alpha, bits) in reachable.chunks_exact(n_beta).enumerate() {
        let alpha = scheme.alpha(i_alpha as u32).unwrap_or(f64::NAN);
        for run in beta_runs(bits) {
            let beta_min = scheme.beta(run.start as u32).unwrap_or(f64::NAN);
            rows.push(BetaRangeRow {
                node_id: node.id,
                position: node.position,
                alpha,
                beta_min,
                beta_max: beta_min + (run.len() - 1) as f64 * beta_step,
                run_length: run.len() as u32,
            });
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::tests::example_grid;

    fn bits(pattern: &str) -> Vec<bool> {
        pattern.chars().map(|c| c == '1').collect()
    }

    fn spans(pattern: &str) -> Vec<(usize, usize)> {
        beta_runs(&bits(pattern))
            .into_iter()
            .map(|r| (r.start, r.end))
            .collect()
    }

    #[test]
    fn runs_from_bit_patterns() {
        assert_eq!(spans(""), vec![]);
        assert_eq!(spans("0000"), vec![]);
        assert_eq!(spans("1111"), vec![(0, 3)]);
        assert_eq!(spans("1"), vec![(0, 0)]);
        assert_eq!(spans("0110"), vec![(1, 2)]);
        assert_eq!(spans("1010"), vec![(0, 0), (2, 2)]);
        assert_eq!(spans("100001"), vec![(0, 0), (5, 5)], "no wrap-around");
        assert_eq!(spans("110111"), vec![(0, 1), (3, 5)]);
    }

    #[test]
    fn runs_cover_exactly_the_set_bits() {
        // Exhaustive over all 10-bit patterns.
        for mask in 0u32..1024 {
            let b: Vec<bool> = (0..10).map(|i| mask >> i & 1 == 1).collect();
            let runs = beta_runs(&b);
            let mut covered = vec![false; 10];
            for w in runs.windows(2) {
                assert!(w[1].start > w[0].end + 1, "runs are maximal and ordered");
            }
            for r in &runs {
                for c in &mut covered[r.start..=r.end] {
                    *c = true;
                }
            }
            assert_eq!(covered, b, "mask {mask:b}");
        }
    }

    #[test]
    fn node_rows_reproduce_a_table_1_line() {
        // Paper Table 1, α = 350°: β 180…280 and 300…350 feasible (10° steps, 18 samples).
        let scheme = OrientationScheme::default();
        let node = example_grid().node(3).unwrap();
        let mut reachable = vec![false; 648];
        let i_alpha = 35;
        for i_beta in (0..=10).chain(12..=17) {
            reachable[i_alpha * 18 + i_beta] = true;
        }
        let rows = node_beta_ranges(&scheme, &node, &reachable);
        assert_eq!(rows.len(), 2);
        let deg = |v: f64| v.to_degrees().round() as i64;
        assert_eq!(
            rows.iter()
                .map(|r| (deg(r.alpha), deg(r.beta_min), deg(r.beta_max), r.run_length))
                .collect::<Vec<_>>(),
            vec![(350, 180, 280, 11), (350, 300, 350, 6)]
        );
        assert!(
            rows.iter()
                .all(|r| r.node_id == 3 && r.position == node.position)
        );
    }

    #[test]
    fn uniform_scheme_and_wrong_lengths_give_no_rows() {
        let node = example_grid().node(0).unwrap();
        let uniform = OrientationScheme::Uniform { count: 8 };
        assert!(node_beta_ranges(&uniform, &node, &[true; 8]).is_empty());
        assert!(node_beta_ranges(&OrientationScheme::default(), &node, &[true; 10]).is_empty());
    }
}
