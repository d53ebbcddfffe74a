//! The `Calendar` trait: one pending time per slot, earliest first, that every calendar implements.

/// A priority queue holding exactly one pending time per slot `0..len`.
///
/// `f64::INFINITY` means "nothing pending". Ties are broken deterministically. `Send + Sync`
/// so that a simulation can be read from several threads (its set-up predicts in parallel).
pub trait Calendar: Send + Sync {
    /// A calendar with `len` slots, all at `+∞`.
    fn with_slots(len: usize) -> Self;
    /// Sets the pending time of `slot`.
    fn set(&mut self, slot: usize, time: f64);
    /// The slot with the earliest pending time, and that time (ties: the lowest slot).
    fn first(&mut self) -> (usize, f64);
    /// The pending time of `slot`.
    fn get(&self, slot: usize) -> f64;
    /// A slot likely to come after [`Self::first`]'s, when the calendar can tell cheaply: the
    /// engine starts loading its data early. A hint only: `None` by default.
    fn upcoming(&self) -> Option<usize> {
        None
    }
    /// Whether to request the cache lines of events a few steps ahead (a speed setting that
    /// leaves the order alone; the engine turns it on where it prefetches its own data).
    fn set_prefetch(&mut self, on: bool) {
        let _ = on;
    }
    /// Subtracts `dt` from every pending time (clock rebasing; keeps the order).
    fn shift(&mut self, dt: f64);
    /// Bytes held, for memory accounting.
    fn memory_bytes(&self) -> usize;
}
