//! Binomial proportions with Wilson score intervals, stratified samples, and their conversion to
//! a recall estimate.
//!
//! The false-negative estimate draws rows at random from the `N` rows a table marks unreachable
//! (those not rejected by a bound), stratum by stratum (one stratum per status), and finds some
//! of them reachable. Within one stratum `k` of `n` estimates the stratum's share `p_h`;
//! [`Proportion::wilson`] gives its 95 % Wilson score interval, which unlike the normal ("Wald")
//! interval keeps its coverage for `k = 0` or small `n` and never leaves `[0, 1]` (E. B. Wilson,
//! JASA 22, 1927; Brown, Cai and DasGupta, Statistical Science 16, 2001).
//!
//! Over all strata, [`StratifiedShare::estimate`] weighs each stratum by its row count,
//! `p̂ = Σ W_h p̂_h` with `W_h = N_h / N`, and gives the **stratified Wilson interval**: the
//! Wilson interval at `p̂` with the effective sample size of the design,
//! `n_eff = p̃(1 − p̃) / Σ W_h² (1 − f_h) p̃_h(1 − p̃_h) / n_h`, where `f_h = n_h / N_h` is the
//! sampling fraction (the finite-population correction) and `p̃_h = (k_h + z²/2) / (n_h + z²)`
//! the centre of stratum h's Wilson interval (`p̃ = Σ W_h p̃_h`). With one stratum and no
//! correction `n_eff = n`, the plain Wilson interval. Why not the normal approximation on `p̂`
//! with its variance: it collapses to zero width when every stratum finds 0 (a good table), and
//! the strata's plain `p̂_h(1 − p̂_h)` does the same stratum by stratum; taking the variances at
//! the Wilson centres keeps each stratum's uncertainty at `k_h = 0`, and the Wilson form keeps the
//! interval inside `[0, 1]` and asymmetric near 0. A seeded simulation in this module's tests
//! checks its coverage on stratified populations like the tables' (95 % ± a few points; it is
//! below 95 % where `N · p` of a stratum is far below 1, as Wilson's lower end is).
//!
//! [`allocate`] splits a sample over the strata; [`recall`] turns `p` into the table's recall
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

impl Recall {
    /// The recall of a table with `found` reachable rows and `population` rows in the
    /// false-negative population, of which the share `estimate` is estimated reachable.
    pub fn from_estimate(found: u64, population: u64, estimate: &StratifiedShare) -> Recall {
        Recall {
            found,
            estimated_missed: estimate.share * population as f64,
            recall: recall(found, population, estimate.share),
            ci_low: recall(found, population, estimate.ci_high),
            ci_high: recall(found, population, estimate.ci_low),
        }
    }
}

/// One stratum of a stratified sample: its rows, the rows sampled, the sampled rows found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stratum {
    /// Rows of the stratum in the population, `N_h`.
    pub population: u64,
    /// Rows sampled, `n_h ≤ N_h`, drawn uniformly without replacement.
    pub sampled: u64,
    /// Sampled rows found reachable, `k_h ≤ n_h`.
    pub found: u64,
}

/// The share of a population estimated from a stratified sample, with its 95 % stratified
/// Wilson interval (module documentation). Serializes with the fields of [`Proportion`] and
/// two more.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StratifiedShare {
    /// Sampled rows found, `Σ k_h`.
    pub successes: u64,
    /// Rows sampled, `Σ n_h`.
    pub trials: u64,
    /// The estimate `Σ W_h k_h / n_h`, strata weighted by their row counts (0 without trials).
    pub share: f64,
    /// Lower end of the 95 % stratified Wilson interval.
    pub ci_low: f64,
    /// Upper end of the 95 % stratified Wilson interval.
    pub ci_high: f64,
    /// The effective sample size `n_eff` of the interval (the rows of the sampled strata when
    /// every one of them is a census).
    pub effective_trials: f64,
    /// The interval's method: `stratified_wilson`.
    pub method: &'static str,
}

impl StratifiedShare {
    /// The estimate over `strata` (empty strata are ignored; a stratum with rows but no sample
    /// counts as knowing nothing about its rows: the interval then spans its whole weight).
    ///
    /// ```
    /// use graspmap_validator::stats::{Proportion, StratifiedShare, Stratum};
    /// // One stratum sampled from a large population: the plain Wilson interval.
    /// let one = StratifiedShare::estimate(&[Stratum { population: 1 << 40, sampled: 200, found: 7 }]);
    /// let plain = Proportion::wilson(7, 200);
    /// assert!((one.ci_low - plain.ci_low).abs() < 1e-6 && (one.ci_high - plain.ci_high).abs() < 1e-6);
    /// // Two strata: the weighted share.
    /// let two = StratifiedShare::estimate(&[
    ///     Stratum { population: 3000, sampled: 100, found: 50 },
    ///     Stratum { population: 1000, sampled: 100, found: 10 },
    /// ]);
    /// assert!((two.share - (0.75 * 0.5 + 0.25 * 0.1)).abs() < 1e-12);
    /// assert!(two.ci_low < two.share && two.share < two.ci_high);
    /// ```
    pub fn estimate(strata: &[Stratum]) -> StratifiedShare {
        let z2 = Z_95 * Z_95;
        let total: u64 = strata.iter().map(|s| s.population).sum();
        let successes = strata.iter().map(|s| s.found).sum();
        let trials = strata.iter().map(|s| s.sampled).sum();
        let mut out = StratifiedShare {
            successes,
            trials,
            share: 0.0,
            ci_low: 0.0,
            ci_high: 1.0,
            effective_trials: 0.0,
            method: "stratified_wilson",
        };
        if total == 0 {
            return out;
        }
        // The weight of strata with rows but no sample: unknown, from 0 to all of it found.
        let mut unknown = 0.0;
        let (mut share, mut centre, mut variance) = (0.0, 0.0, 0.0);
        for s in strata.iter().filter(|s| s.population > 0) {
            let w = s.population as f64 / total as f64;
            if s.sampled == 0 {
                unknown += w;
                continue;
            }
            let n = s.sampled as f64;
            let k = s.found.min(s.sampled) as f64;
            let fpc = 1.0 - (n / s.population as f64).min(1.0);
            let tilde = (k + 0.5 * z2) / (n + z2);
            share += w * k / n;
            centre += w * tilde;
            variance += w * w * fpc * tilde * (1.0 - tilde) / n;
        }
        let known = 1.0 - unknown;
        out.share = share;
        if known <= 0.0 {
            return out;
        }
        // The interval of the sampled strata's share, as a share of their weight.
        let (p, c) = (share / known, centre / known);
        let v = variance / (known * known);
        let (low, high) = if v <= 0.0 {
            // Every sampled stratum is a census: the share is exact, the whole population seen.
            out.effective_trials = total as f64 * known;
            (p, p)
        } else {
            let n_eff = c * (1.0 - c) / v;
            out.effective_trials = n_eff;
            wilson_bounds(p, n_eff, Z_95)
        };
        out.ci_low = known * low;
        out.ci_high = known * high + unknown;
        out
    }
}

/// The Wilson score interval at share `p` with a (possibly fractional) sample size `n`.
fn wilson_bounds(p: f64, n: f64, z: f64) -> (f64, f64) {
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).max(0.0).sqrt();
    let low = if p <= 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let high = if p >= 1.0 {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (low, high)
}

/// Splits a sample of `n` rows over strata of `populations` rows: a quarter of `n` evenly over
/// the strata that have rows, the rest in proportion to their row counts (largest remainders,
/// ties to the first stratum), no stratum more than its rows, and what a full stratum cannot
/// take passed on to the others. Every row when they hold `n` or fewer. So small strata are
/// sampled enough for their own interval and large ones in proportion.
///
/// ```
/// use graspmap_validator::stats::allocate;
/// assert_eq!(allocate(100, &[10, 20]), vec![10, 20]);
/// let a = allocate(200, &[6000, 2000, 30, 0]);
/// assert_eq!(a.iter().sum::<u64>(), 200);
/// assert_eq!(a[3], 0);
/// assert!(a[2] >= 16 && a[0] > a[1]);
/// ```
pub fn allocate(n: u64, populations: &[u64]) -> Vec<u64> {
    let total: u64 = populations.iter().sum();
    if total <= n {
        return populations.to_vec();
    }
    let strata = populations.iter().filter(|&&p| p > 0).count() as u64;
    let even = n / (4 * strata.max(1));
    let mut out: Vec<u64> = populations.iter().map(|&p| p.min(even)).collect();
    let mut left = n - out.iter().sum::<u64>();
    while left > 0 {
        let open: Vec<usize> = (0..populations.len())
            .filter(|&h| out[h] < populations[h])
            .collect();
        if open.is_empty() {
            break;
        }
        let weight: u64 = open.iter().map(|&h| populations[h]).sum();
        let mut given = 0;
        let mut remainders = Vec::with_capacity(open.len());
        for &h in &open {
            let exact = left as f64 * populations[h] as f64 / weight as f64;
            let take = (exact.floor() as u64).min(populations[h] - out[h]);
            out[h] += take;
            given += take;
            remainders.push((exact - exact.floor(), h));
        }
        left -= given;
        if given == 0 {
            // Less than one row per stratum left: the largest remainders first.
            remainders.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            for (_, h) in remainders {
                if left == 0 {
                    break;
                }
                if out[h] < populations[h] {
                    out[h] += 1;
                    left -= 1;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Draws `n` of `population` rows of which `positives` are positive, without replacement:
    /// the positives among them.
    fn hypergeometric(rng: &mut SplitMix64, population: u64, positives: u64, n: u64) -> u64 {
        let (mut left, mut pos, mut k) = (population, positives, 0);
        for _ in 0..n {
            if rng.below(left) < pos {
                k += 1;
                pos -= 1;
            }
            left -= 1;
        }
        k
    }

    /// The share of `reps` simulated stratified samples (the allocation of [`allocate`]) whose
    /// interval contains the population's true share, and the mean width.
    fn coverage(populations: &[u64], shares: &[f64], n: u64, reps: u32, seed: u64) -> (f64, f64) {
        let positives: Vec<u64> = populations
            .iter()
            .zip(shares)
            .map(|(&p, &s)| (p as f64 * s).round() as u64)
            .collect();
        let truth = positives.iter().sum::<u64>() as f64 / populations.iter().sum::<u64>() as f64;
        let sizes = allocate(n, populations);
        let mut rng = SplitMix64::new(seed);
        let (mut covered, mut width) = (0, 0.0);
        for _ in 0..reps {
            let strata: Vec<Stratum> = (0..populations.len())
                .map(|h| Stratum {
                    population: populations[h],
                    sampled: sizes[h],
                    found: hypergeometric(&mut rng, populations[h], positives[h], sizes[h]),
                })
                .collect();
            let e = StratifiedShare::estimate(&strata);
            assert!(e.ci_low <= e.share && e.share <= e.ci_high, "{e:?}");
            covered += u32::from(e.ci_low - 1e-12 <= truth && truth <= e.ci_high + 1e-12);
            width += e.ci_high - e.ci_low;
        }
        (
            f64::from(covered) / f64::from(reps),
            width / f64::from(reps),
        )
    }

    /// Populations like the tables': a weak table (a solver that misses a third of the
    /// reachable poses, most of them among the collision-labelled rows), a good one (a few
    /// reachable rows in a few strata), a large one with tiny shares, a small stratum with a
    /// high share beside a large one with a low share, and censuses of small strata.
    #[test]
    fn the_stratified_wilson_interval_covers_the_true_share() {
        // Name, rows and true share per stratum, sample size, the coverage it must reach.
        type Case<'a> = (&'a str, &'a [u64], &'a [f64], u64, f64);
        let cases: [Case; 8] = [
            (
                "weak",
                &[2100, 560, 560, 20, 1],
                &[0.5, 0.35, 0.15, 0.05, 0.0],
                1000,
                0.94,
            ),
            (
                "weak, most rows sampled",
                &[214, 597, 565, 18],
                &[0.743, 0.953, 0.841, 0.944],
                1000,
                0.93,
            ),
            (
                "weak, small sample",
                &[2000, 600, 500, 100, 5],
                &[0.45, 0.3, 0.2, 0.1, 0.2],
                200,
                0.93,
            ),
            (
                "good",
                &[1777, 252, 31, 1],
                &[0.002, 0.01, 0.1, 0.0],
                200,
                0.94,
            ),
            (
                "large",
                &[200_000, 50_000, 100_000, 80_000, 3000],
                &[0.003, 0.01, 0.001, 0.002, 0.0],
                200,
                0.93,
            ),
            ("mixed", &[5000, 300, 40], &[0.003, 0.3, 0.5], 200, 0.94),
            (
                "high shares",
                &[3000, 800, 200],
                &[0.9, 0.95, 0.7],
                300,
                0.93,
            ),
            ("censuses", &[100_000, 10, 3], &[0.02, 1.0, 0.0], 200, 0.94),
        ];
        for (i, (name, populations, shares, n, floor)) in cases.into_iter().enumerate() {
            let (c, w) = coverage(populations, shares, n, 2000, 100 + i as u64);
            assert!(
                c >= floor,
                "{name}: coverage {c:.3} below {floor} (mean width {w:.4})"
            );
            assert!(
                c <= 0.995,
                "{name}: coverage {c:.3}: far wider than needed ({w:.4})"
            );
        }
    }

    /// The normal approximation on the same samples, for contrast: it undercovers badly on a
    /// good table, where most samples find nothing in most strata.
    #[test]
    fn the_normal_approximation_would_not_cover_a_good_table() {
        let (populations, shares) = ([1777u64, 252, 31, 1], [0.002, 0.01, 0.1, 0.0]);
        let positives: Vec<u64> = populations
            .iter()
            .zip(shares)
            .map(|(&p, s)| (p as f64 * s).round() as u64)
            .collect();
        let truth = positives.iter().sum::<u64>() as f64 / populations.iter().sum::<u64>() as f64;
        let sizes = allocate(200, &populations);
        let total = populations.iter().sum::<u64>() as f64;
        let mut rng = SplitMix64::new(7);
        let mut covered = 0;
        for _ in 0..2000 {
            let (mut p, mut v) = (0.0, 0.0);
            for h in 0..4 {
                let k = hypergeometric(&mut rng, populations[h], positives[h], sizes[h]) as f64;
                let (n, w) = (sizes[h] as f64, populations[h] as f64 / total);
                let ph = k / n;
                p += w * ph;
                if n > 1.0 {
                    v += w * w * (1.0 - n / populations[h] as f64) * ph * (1.0 - ph) / (n - 1.0);
                }
            }
            let half = Z_95 * v.sqrt();
            covered += u32::from(p - half <= truth && truth <= p + half);
        }
        assert!(f64::from(covered) / 2000.0 < 0.8, "{covered}");
    }

    #[test]
    fn allocation_sums_to_the_sample_and_respects_each_stratum() {
        for (n, populations) in [
            (200u64, vec![1777u64, 252, 31, 1]),
            (1000, vec![2100, 560, 560, 20, 1]),
            (7, vec![5, 5, 5]),
            (1000, vec![0, 0, 400_000]),
            (50, vec![49, 1]),
        ] {
            let a = allocate(n, &populations);
            assert_eq!(
                a.iter().sum::<u64>(),
                n.min(populations.iter().sum()),
                "{a:?}"
            );
            for (x, p) in a.iter().zip(&populations) {
                assert!(x <= p);
                assert!(*p == 0 || *x > 0 || n < 4, "{a:?} for {populations:?}");
            }
        }
        // Strata that are not full get at least a quarter of the sample spread evenly.
        let a = allocate(200, &[100_000, 1000, 1000, 1000]);
        assert!(a[1..].iter().all(|&x| x >= 12), "{a:?}");
    }

    #[test]
    fn a_stratum_without_a_sample_widens_the_interval_by_its_weight() {
        let e = StratifiedShare::estimate(&[
            Stratum {
                population: 900,
                sampled: 100,
                found: 0,
            },
            Stratum {
                population: 100,
                sampled: 0,
                found: 0,
            },
        ]);
        assert_eq!(e.share, 0.0);
        assert!(e.ci_high >= 0.1 && e.ci_high < 0.13, "{e:?}");
        let none = StratifiedShare::estimate(&[]);
        assert_eq!((none.share, none.ci_low, none.ci_high), (0.0, 0.0, 1.0));
        // A census knows the share exactly.
        let census = StratifiedShare::estimate(&[Stratum {
            population: 40,
            sampled: 40,
            found: 10,
        }]);
        assert_eq!(
            (census.share, census.ci_low, census.ci_high),
            (0.25, 0.25, 0.25)
        );
    }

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
