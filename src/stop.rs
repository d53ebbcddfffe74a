//! Stopping runs early, for every run driver: the stop request (Ctrl-C) and the event budget.

use crate::error::Result;

static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Asks running scenes to stop at the next sample interval, writing a checkpoint first when they have an output folder (e.g. from a Ctrl-C handler). A
/// stopped run still returns, and writes, what it has: its summary says `complete: false`.
pub fn request_stop() {
    STOP.store(true, std::sync::atomic::Ordering::SeqCst);
}

pub(crate) fn stop_requested() -> bool {
    STOP.load(std::sync::atomic::Ordering::Relaxed)
}

/// `Ok(false)` when the engine's event limit (`engine.max_events`) ended the stretch.
pub(crate) fn within_budget(r: Result<()>) -> Result<bool> {
    match r {
        Ok(()) => Ok(true),
        Err(crate::error::Error::EventLimit { .. }) => Ok(false),
        Err(e) => Err(e),
    }
}
