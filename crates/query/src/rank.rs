//! Stage 3 of a query: candidates in exact score order, computed lazily.
//!
//! The [`Ranker`] holds entries whose keys are lower bounds of their exact scores: unscored
//! candidates (key ≤ score) and groups of them (bound ≤ every member's key). An unscored
//! candidate is scored exactly only when its key comes up, a group is expanded only when its
//! bound does, and a scored candidate is returned once no pending key can beat it. So the order
//! returned is the order of a full sort by exact score, while a query that stops after a few
//! candidates pays for a few. Building is linear (a heap over the keys); each step is
//! logarithmic.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// What the ranker asks of the stage that made its entries: unscored items `U`, groups `G` of
/// them and scored candidates `C`.
pub(crate) trait Expand<U, G, C> {
    /// The members of `group`, each keyed no lower than the group's bound.
    fn expand(&mut self, group: &G) -> Vec<U>;
    /// The exact candidate of `item`, scored no lower than its key; `None` when it turns out
    /// infeasible.
    fn score(&mut self, item: &U) -> Option<C>;
}

/// A group the ranker can hold: a bound of its members' keys.
pub(crate) trait Bounded {
    /// A lower bound of every member's key.
    fn bound(&self) -> f64;
}

/// An unscored item: a lower bound of its exact score.
pub(crate) trait Keyed {
    /// The item's key.
    fn key(&self) -> f64;
}

/// A scored candidate: its exact score.
pub(crate) trait Scored {
    /// The candidate's exact score.
    fn score(&self) -> f64;
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum EntryKind {
    Unscored,
    Group,
}

/// A heap entry: the key, what it keys, and its index there. Ordered for a min-heap on the key,
/// ties broken by kind (unscored first) and index so that the order is deterministic.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry {
    key: f64,
    kind: EntryKind,
    index: usize,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .key
            .total_cmp(&self.key)
            .then(other.kind.cmp(&self.kind))
            .then(other.index.cmp(&self.index))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Best-first order over lower-bounded entries (see the module doc).
pub(crate) struct Ranker<U, G, C> {
    groups: Vec<G>,
    unscored: Vec<U>,
    /// Keys of unscored candidates and bounds of groups not yet taken.
    pending: BinaryHeap<Entry>,
    /// Exact scores of scored candidates not yet returned, indexing `scored`.
    ready: BinaryHeap<Entry>,
    scored: Vec<(usize, C)>,
}

impl<U: Keyed, G: Bounded + Copy, C: Scored + Copy> Ranker<U, G, C> {
    /// A ranker over `unscored` candidates and `groups`.
    pub fn new(unscored: Vec<U>, groups: Vec<G>) -> Ranker<U, G, C> {
        let keys: Vec<Entry> = (unscored.iter().enumerate().map(|(i, it)| Entry {
            key: it.key(),
            kind: EntryKind::Unscored,
            index: i,
        }))
        .chain(groups.iter().enumerate().map(|(j, g)| Entry {
            key: g.bound(),
            kind: EntryKind::Group,
            index: j,
        }))
        .collect();
        Ranker {
            groups,
            unscored,
            pending: BinaryHeap::from(keys),
            ready: BinaryHeap::new(),
            scored: Vec::new(),
        }
    }

    /// The next candidate in exact score order, with the index of its unscored entry (stable for
    /// the ranker's life: the first entries are those given to [`Ranker::new`], in order, then
    /// group members in the order they were expanded); `None` when none is left.
    pub fn next(&mut self, source: &mut impl Expand<U, G, C>) -> Option<(usize, C)> {
        loop {
            let bound = self.pending.peek().map_or(f64::INFINITY, |e| e.key);
            if let Some(&best) = self.ready.peek()
                && best.key <= bound
            {
                self.ready.pop();
                return Some(self.scored[best.index]);
            }
            let entry = self.pending.pop()?;
            match entry.kind {
                EntryKind::Unscored => {
                    if let Some(c) = source.score(&self.unscored[entry.index]) {
                        self.ready.push(Entry {
                            key: c.score(),
                            kind: EntryKind::Unscored,
                            index: self.scored.len(),
                        });
                        self.scored.push((entry.index, c));
                    }
                }
                EntryKind::Group => {
                    let group = self.groups[entry.index];
                    for it in source.expand(&group) {
                        self.pending.push(Entry {
                            key: it.key(),
                            kind: EntryKind::Unscored,
                            index: self.unscored.len(),
                        });
                        self.unscored.push(it);
                    }
                }
            }
        }
    }
}

/// Items whose exact scores are known only after the [`Ranker`] returned them in the order of a
/// lower bound of those scores (a straight-line distance below a drive length): each is held
/// until no item still to come can beat it, so that they leave in exact score order. Ties leave
/// in the order they came.
pub(crate) struct Settle<T> {
    heap: BinaryHeap<Entry>,
    items: Vec<Option<T>>,
}

impl<T> Default for Settle<T> {
    fn default() -> Self {
        Settle {
            heap: BinaryHeap::new(),
            items: Vec::new(),
        }
    }
}

impl<T> Settle<T> {
    /// Holds `item` of exact score `score`.
    pub fn push(&mut self, score: f64, item: T) {
        self.heap.push(Entry {
            key: score,
            kind: EntryKind::Unscored,
            index: self.items.len(),
        });
        self.items.push(Some(item));
    }

    /// The held item of least score when that score is at most `bound`, the least score any
    /// item still to come can have (infinite when none is to come).
    pub fn pop_settled(&mut self, bound: f64) -> Option<T> {
        let best = *self.heap.peek()?;
        if best.key > bound {
            return None;
        }
        self.heap.pop();
        self.items[best.index].take()
    }
}

#[cfg(test)]
mod unit {
    use super::*;
    use crate::candidates::{Candidate, Unscored};
    use crate::geometry::BasePose;

    /// A seeded generator (64-bit LCG, Knuth's constants).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[derive(Clone, Copy)]
    struct Group {
        bound: f64,
        id: usize,
    }

    impl Bounded for Group {
        fn bound(&self) -> f64 {
            self.bound
        }
    }

    /// Random instance: each member's key at or above its group's bound, each exact score at or
    /// above its key (or infeasible); base.x identifies the candidate.
    struct Synthetic {
        members: Vec<Vec<Unscored>>,
        exact: Vec<Option<f64>>,
    }

    impl Expand<Unscored, Group, Candidate> for Synthetic {
        fn expand(&mut self, group: &Group) -> Vec<Unscored> {
            std::mem::take(&mut self.members[group.id])
        }
        fn score(&mut self, item: &Unscored) -> Option<Candidate> {
            let id = item.base.x as usize;
            self.exact[id].map(|score| Candidate {
                grasp: id,
                base: item.base,
                lookups: [None, None],
                lifts: [0.0; 2],
                beta_width: 0.0,
                score,
            })
        }
    }

    fn item(rng: &mut Lcg, exact: &mut Vec<Option<f64>>, floor: f64) -> Unscored {
        let key = floor + rng.next() * rng.next();
        let id = exact.len();
        // One in five turns out infeasible in the full look-up; some exact scores equal their
        // key (the fast path's single-phase case), the others exceed it.
        let score = match (rng.next() * 5.0) as u32 {
            0 => None,
            1 => Some(key),
            _ => Some(key + rng.next() * 0.5),
        };
        exact.push(score);
        Unscored {
            key,
            base: BasePose::new(id as f64, 0.0, 0.0),
            grasp: id,
            phase: crate::plan::Phase::Pick,
            lift: 0.0,
        }
    }

    #[test]
    fn the_lazy_order_is_a_full_sort_of_all_candidates() {
        let mut rng = Lcg(2024);
        for case in 0..500 {
            let mut exact = Vec::new();
            let mut loose = Vec::new();
            for _ in 0..(rng.next() * 30.0) as usize {
                let floor = rng.next();
                loose.push(item(&mut rng, &mut exact, floor));
            }
            let mut members = Vec::new();
            let mut groups = Vec::new();
            for id in 0..(rng.next() * 8.0) as usize {
                let bound = rng.next() * 1.5 - 0.2;
                let n = (rng.next() * 12.0) as usize;
                members.push((0..n).map(|_| item(&mut rng, &mut exact, bound)).collect());
                groups.push(Group { bound, id });
            }
            let mut source = Synthetic {
                members,
                exact: exact.clone(),
            };
            let mut ranker = Ranker::new(loose, groups);
            let mut lazy = Vec::new();
            while let Some((_, c)) = ranker.next(&mut source) {
                lazy.push((c.score, c.grasp));
            }
            let mut full: Vec<(f64, usize)> = exact
                .iter()
                .enumerate()
                .filter_map(|(id, s)| s.map(|s| (s, id)))
                .collect();
            full.sort_by(|a, b| a.0.total_cmp(&b.0));
            assert_eq!(
                lazy.len(),
                full.len(),
                "case {case}: every feasible candidate once"
            );
            for (a, b) in lazy.iter().zip(&full) {
                // Scores are continuous: equal scores are the same candidate.
                assert_eq!(a, b, "case {case}: lazy {lazy:?}\nfull {full:?}");
            }
        }
    }

    #[test]
    fn nothing_is_scored_past_what_is_asked() {
        // The first answer of a ranker over one group and many loose candidates scores only
        // candidates whose key is below the best score.
        struct Counting(usize);
        impl Expand<Unscored, Group, Candidate> for Counting {
            fn expand(&mut self, _: &Group) -> Vec<Unscored> {
                panic!("the group's bound is above the best score")
            }
            fn score(&mut self, item: &Unscored) -> Option<Candidate> {
                self.0 += 1;
                Some(Candidate {
                    grasp: 0,
                    base: item.base,
                    lookups: [None, None],
                    lifts: [0.0; 2],
                    beta_width: 0.0,
                    score: item.key + 0.055,
                })
            }
        }
        let loose: Vec<Unscored> = (0..100)
            .map(|i| Unscored {
                key: f64::from(i) * 0.01,
                base: BasePose::new(f64::from(i), 0.0, 0.0),
                grasp: 0,
                phase: crate::plan::Phase::Pick,
                lift: 0.0,
            })
            .collect();
        let mut ranker = Ranker::new(loose, vec![Group { bound: 2.0, id: 0 }]);
        let mut source = Counting(0);
        let (i, c) = ranker.next(&mut source).unwrap();
        assert_eq!(i, 0);
        assert!((c.score - 0.055).abs() < 1e-12);
        // Keys 0.00 ..= 0.05 were scored to be sure that none beats 0.055.
        assert_eq!(source.0, 6);
    }
    #[test]
    fn settled_items_leave_in_the_order_of_their_exact_scores() {
        // Items come in the order of a lower bound (a straight line); each exact score (a drive)
        // is at or above its bound. Settling each against the next bound gives a full sort.
        let mut rng = Lcg(7);
        for case in 0..300 {
            let n = (rng.next() * 40.0) as usize;
            let mut bounds: Vec<f64> = (0..n).map(|_| rng.next() * 3.0).collect();
            bounds.sort_by(f64::total_cmp);
            let exact: Vec<f64> = bounds
                .iter()
                .map(|b| {
                    if rng.next() < 0.3 {
                        *b
                    } else {
                        b + rng.next() * 2.0
                    }
                })
                .collect();
            let mut settle = Settle::default();
            let mut out = Vec::new();
            for k in 0..=n {
                let bound = bounds.get(k).copied().unwrap_or(f64::INFINITY);
                while let Some(id) = settle.pop_settled(bound) {
                    out.push(id);
                }
                if k < n {
                    settle.push(exact[k], k);
                }
            }
            let mut full: Vec<usize> = (0..n).collect();
            full.sort_by(|&a, &b| exact[a].total_cmp(&exact[b]).then(a.cmp(&b)));
            assert_eq!(out, full, "case {case}");
        }
    }
}
