//! Seeded randomness: a SplitMix64 generator and reservoir sampling.
//!
//! The validator draws its samples (rows for the forward-kinematics subset, rows for the
//! false-negative estimate, the global search's seeds) from [`SplitMix64`], a 64-bit generator
//! whose output is a fixed function of the seed, so a report is reproducible from its seed on any
//! platform and with any thread count. A library generator (`rand`'s `SmallRng`) is explicitly
//! not reproducible across versions, which a validation report has to be.

pub use graspmap_kinematics::sample::{SplitMix64, mix};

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
