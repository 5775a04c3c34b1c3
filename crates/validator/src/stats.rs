//! Binomial proportions with Wilson score intervals, and their conversion to a recall estimate.
//!
//! The false-negative estimate draws `n` rows at random from the `N` rows a table marks
//! unreachable (of the eligible statuses) and finds `k` of them reachable. `k / n` estimates the
//! share `p` of those rows that are false negatives; [`Proportion::wilson`] gives its 95 % Wilson
//! score interval, which unlike the normal ("Wald") interval keeps its coverage for `k = 0` or
//! small `n` and never leaves `[0, 1]` (E. B. Wilson, JASA 22, 1927; Brown, Cai and DasGupta,
//! Statistical Science 16, 2001). [`recall`] turns `p` into the table's recall
//! `R / (R + p·N)` for `R` rows found reachable by the sweep; the map is monotone in `p`, so the
//! interval's ends map to the recall interval's ends.

use serde::Serialize;

/// The normal quantile for a two-sided 95 % interval, Φ⁻¹(0.975).
pub const Z_95: f64 = 1.959_963_984_540_054;

/// `successes` out of `trials` with the point estimate and a Wilson score interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Proportion {
    /// Successes `k`.
    pub successes: u64,
    /// Trials `n`.
    pub trials: u64,
    /// `k / n` (0 when `n = 0`).
    pub share: f64,
    /// Lower end of the 95 % Wilson score interval (0 when `n = 0`).
    pub ci_low: f64,
    /// Upper end of the 95 % Wilson score interval (1 when `n = 0`: nothing is known).
    pub ci_high: f64,
}

impl Proportion {
    /// `k` of `n` with the 95 % Wilson score interval.
    ///
    /// ```
    /// use graspmap_validator::stats::Proportion;
    /// let p = Proportion::wilson(0, 200);
    /// assert_eq!(p.share, 0.0);
    /// assert_eq!(p.ci_low, 0.0);
    /// assert!((p.ci_high - 0.018_845).abs() < 1e-5);
    /// ```
    pub fn wilson(successes: u64, trials: u64) -> Proportion {
        let (low, high) = wilson_interval(successes, trials, Z_95);
        Proportion {
            successes,
            trials,
            share: if trials == 0 {
                0.0
            } else {
                successes as f64 / trials as f64
            },
            ci_low: low,
            ci_high: high,
        }
    }
}

/// The Wilson score interval of `k` successes in `n` trials at normal quantile `z`:
/// `(p̂ + z²/2n ± z·sqrt(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n)`, clamped to `[0, 1]`.
/// `(0, 1)` for `n = 0`.
pub fn wilson_interval(k: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = n as f64;
    let p = k.min(n) as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z / denom * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    // At k = 0 (k = n) the lower (upper) end is exactly 0 (1); rounding would leave ±1e-17.
    let low = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let high = if k >= n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (low, high)
}

/// The recall of a table that found `found` reachable rows when a share `p` of its `population`
/// rows marked unreachable are in fact reachable: `found / (found + p · population)`. 1 when
/// nothing is found and nothing is missed.
///
/// ```
/// use graspmap_validator::stats::recall;
/// assert_eq!(recall(900, 1000, 0.0), 1.0);
/// assert!((recall(900, 1000, 0.1) - 0.9).abs() < 1e-12);
/// ```
pub fn recall(found: u64, population: u64, p: f64) -> f64 {
    let missed = p * population as f64;
    let total = found as f64 + missed;
    if total == 0.0 {
        1.0
    } else {
        found as f64 / total
    }
}

/// A recall estimate with the interval carried over from a [`Proportion`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Recall {
    /// Rows the table marks reachable.
    pub found: u64,
    /// Estimated reachable rows the table misses, `p̂ · population`.
    pub estimated_missed: f64,
    /// `found / (found + estimated_missed)`.
    pub recall: f64,
    /// Recall at the upper end of the false-negative interval.
    pub ci_low: f64,
    /// Recall at the lower end of the false-negative interval.
    pub ci_high: f64,
}

impl Recall {
    /// The recall of a table with `found` reachable rows and `population` eligible unreachable
    /// rows, of which the share `fnr` was found reachable in a sample.
    pub fn from_false_negatives(found: u64, population: u64, fnr: &Proportion) -> Recall {
        Recall {
            found,
            estimated_missed: fnr.share * population as f64,
            recall: recall(found, population, fnr.share),
            ci_low: recall(found, population, fnr.ci_high),
            ci_high: recall(found, population, fnr.ci_low),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The interval's ends are the roots of the score test `(p̂ − p)² = z²·p(1 − p)/n`; these
    /// reference values were found by bisection on that equation (not by the closed form).
    #[test]
    fn wilson_matches_reference_values() {
        let cases = [
            // k, n, low, high
            (0u64, 10u64, 0.0, 0.277_533),
            (5, 10, 0.236_593, 0.763_407),
            (10, 10, 0.722_467, 1.0),
            (7, 200, 0.017_056, 0.070_471),
            (1, 1, 0.206_549, 1.0),
        ];
        for (k, n, lo, hi) in cases {
            let p = Proportion::wilson(k, n);
            assert!((p.ci_low - lo).abs() < 5e-6, "{k}/{n}: {p:?}");
            assert!((p.ci_high - hi).abs() < 5e-6, "{k}/{n}: {p:?}");
            assert!(p.ci_low <= p.share && p.share <= p.ci_high);
        }
    }

    #[test]
    fn wilson_without_trials_knows_nothing() {
        let p = Proportion::wilson(0, 0);
        assert_eq!((p.share, p.ci_low, p.ci_high), (0.0, 0.0, 1.0));
    }

    #[test]
    fn interval_narrows_with_more_trials() {
        let a = Proportion::wilson(5, 100);
        let b = Proportion::wilson(50, 1000);
        assert!(b.ci_high - b.ci_low < a.ci_high - a.ci_low);
    }

    #[test]
    fn recall_interval_is_ordered_and_contains_the_estimate() {
        let fnr = Proportion::wilson(7, 200);
        let r = Recall::from_false_negatives(5000, 3000, &fnr);
        assert!(r.ci_low <= r.recall && r.recall <= r.ci_high);
        assert!((r.estimated_missed - 105.0).abs() < 1e-9);
        assert!((r.recall - 5000.0 / 5105.0).abs() < 1e-12);
    }
}
