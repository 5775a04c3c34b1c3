//! Progress reporting for long checks, without a terminal dependency in the library.
//!
//! [`validate`](crate::validate) calls a [`Progress`] at the start of each stage with the amount
//! of work it will do, then after each piece of it. The `table-validate` binary implements it
//! with an `indicatif` bar; [`NoProgress`] ignores everything.

/// Receives progress. Called from worker threads, hence `Sync`.
pub trait Progress: Sync {
    /// A stage begins: `name` (e.g. "rows"), `total` units of work (0 when unknown).
    fn start(&self, name: &str, total: u64);
    /// `n` more units are done.
    fn advance(&self, n: u64);
    /// The current stage is over.
    fn finish(&self);
}

/// A [`Progress`] that shows nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _name: &str, _total: u64) {}
    fn advance(&self, _n: u64) {}
    fn finish(&self) {}
}
