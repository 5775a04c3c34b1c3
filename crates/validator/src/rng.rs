//! Seeded randomness: a SplitMix64 generator and reservoir sampling.
//!
//! The validator draws its samples (rows for the forward-kinematics subset, rows for the
//! false-negative estimate, Levenberg–Marquardt seeds) from [`SplitMix64`], a 64-bit generator
//! whose output is a fixed function of the seed, so a report is reproducible from its seed on any
//! platform and with any thread count. A library generator (`rand`'s `SmallRng`) is explicitly
//! not reproducible across versions, which a validation report has to be.

/// Sebastiano Vigna's SplitMix64: one `u64` of state, full period 2⁶⁴, passes BigCrush. Not
/// cryptographic.
///
/// ```
/// use graspmap_validator::rng::SplitMix64;
/// let mut a = SplitMix64::new(7);
/// let mut b = SplitMix64::new(7);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let x = a.next_f64();
/// assert!((0.0..1.0).contains(&x));
/// assert!(a.below(10) < 10);
/// ```
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator started at `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// A generator for stream `stream` of `seed`: independent-looking streams for the different
    /// samples of one run (rows, seeds of one row, ...), each a pure function of its inputs.
    pub fn stream(seed: u64, stream: u64) -> Self {
        Self::new(mix(seed ^ mix(stream.wrapping_add(0x5851_F42D_4C95_7F2D))))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix(self.state)
    }

    /// A uniform value in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform integer in `0 .. n` (`n > 0`), without modulo bias (Lemire's method with
    /// rejection).
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0, "below(0) has no value");
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u128::from(self.next_u64()) * u128::from(n);
            if (m as u64) >= threshold {
                return (m >> 64) as u64;
            }
        }
    }

    /// A uniform value in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// The SplitMix64 output function: a bijective 64-bit mixer.
pub fn mix(z: u64) -> u64 {
    let z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform random sample of at most `capacity` items from a stream of unknown length
/// (Vitter's Algorithm R): after `n` offers every item is in the sample with probability
/// `min(1, capacity / n)`. Memory: `capacity` items.
///
/// ```
/// use graspmap_validator::rng::Reservoir;
/// let mut r = Reservoir::new(3, 42);
/// for i in 0..100 {
///     r.offer(i);
/// }
/// assert_eq!(r.seen(), 100);
/// let sample = r.into_items();
/// assert_eq!(sample.len(), 3);
/// assert!(sample.iter().all(|&i| i < 100));
/// ```
#[derive(Clone, Debug)]
pub struct Reservoir<T> {
    capacity: usize,
    seen: u64,
    items: Vec<T>,
    rng: SplitMix64,
}

impl<T> Reservoir<T> {
    /// An empty reservoir keeping at most `capacity` items, drawing with `seed`.
    pub fn new(capacity: usize, seed: u64) -> Self {
        Self {
            capacity,
            seen: 0,
            items: Vec::with_capacity(capacity.min(1 << 16)),
            rng: SplitMix64::new(seed),
        }
    }

    /// Offers one item of the stream.
    pub fn offer(&mut self, item: T) {
        self.seen += 1;
        if self.items.len() < self.capacity {
            self.items.push(item);
        } else if self.capacity > 0 {
            let j = self.rng.below(self.seen);
            if (j as usize) < self.capacity {
                self.items[j as usize] = item;
            }
        }
    }

    /// Offers one item built only if it is kept (saves building items that are dropped).
    pub fn offer_with(&mut self, make: impl FnOnce() -> T) {
        self.seen += 1;
        if self.items.len() < self.capacity {
            self.items.push(make());
        } else if self.capacity > 0 {
            let j = self.rng.below(self.seen);
            if (j as usize) < self.capacity {
                self.items[j as usize] = make();
            }
        }
    }

    /// Items offered so far (the population size).
    pub fn seen(&self) -> u64 {
        self.seen
    }

    /// The sample, in no particular order.
    pub fn into_items(self) -> Vec<T> {
        self.items
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_the_reference_sequence() {
        // First outputs of Vigna's splitmix64.c seeded with 1234567.
        let mut g = SplitMix64::new(1_234_567);
        let expected = [
            6_457_827_717_110_365_317u64,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        for e in expected {
            assert_eq!(g.next_u64(), e);
        }
    }

    #[test]
    fn below_is_in_range_and_roughly_uniform() {
        let mut g = SplitMix64::new(3);
        let mut counts = [0u32; 7];
        for _ in 0..70_000 {
            counts[g.below(7) as usize] += 1;
        }
        for c in counts {
            assert!((9_000..11_000).contains(&c), "{counts:?}");
        }
    }

    #[test]
    fn reservoir_keeps_everything_below_capacity_and_is_uniform_above() {
        let mut small = Reservoir::new(10, 1);
        for i in 0..4 {
            small.offer(i);
        }
        assert_eq!(small.into_items(), vec![0, 1, 2, 3]);

        // Each of 20 items should land in a 5-sample with probability 1/4.
        let mut hits = [0u32; 20];
        for seed in 0..4000 {
            let mut r = Reservoir::new(5, seed);
            for i in 0..20 {
                r.offer_with(|| i);
            }
            for i in r.into_items() {
                hits[i] += 1;
            }
        }
        for h in hits {
            assert!((850..1150).contains(&h), "{hits:?}");
        }
    }

    #[test]
    fn streams_differ() {
        let a = SplitMix64::stream(9, 0).next_u64();
        let b = SplitMix64::stream(9, 1).next_u64();
        let c = SplitMix64::stream(10, 0).next_u64();
        assert!(a != b && a != c && b != c);
    }
}
