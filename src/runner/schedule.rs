//! When a run writes checkpoints and when its wall-clock budget ends it: the scene keys' plain data and their check.

use crate::error::{Error, Result};

/// When a run writes checkpoints: every `every` units of progress (collisions per particle
/// in periodic scenes, `t_r` in Couette scenes) and every `minutes` of wall-clock time,
/// whichever comes first; checked between samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    /// Progress between checkpoints; `None`: not by progress.
    pub every: Option<f64>,
    /// Wall-clock minutes between checkpoints; 0: not by the clock.
    pub minutes: f64,
    /// The wall-clock budget of one process's part of the run, minutes
    /// (`run.max_wall_minutes`): the run writes a checkpoint and stops when the next sample
    /// interval and checkpoint would not fit in what is left. `None`: no budget.
    pub max_wall_minutes: Option<f64>,
}

/// Validates a scene's checkpoint keys (`<table>.checkpoint_every`, `<table>.checkpoint_minutes`).
pub(crate) fn validate_schedule(table: &str, s: Schedule) -> Result<()> {
    if let Some(e) = s.every
        && !(e.is_finite() && e > 0.0)
    {
        return Err(Error::scene(
            &format!("{table}.checkpoint_every"),
            e,
            "a positive number, or leave it out",
        ));
    }
    if !(s.minutes.is_finite() && s.minutes >= 0.0) {
        return Err(Error::scene(
            &format!("{table}.checkpoint_minutes"),
            s.minutes,
            "minutes ≥ 0 (0: no checkpoints by the clock)",
        ));
    }
    if let Some(m) = s.max_wall_minutes
        && !(m.is_finite() && m > 0.0)
    {
        return Err(Error::scene(
            &format!("{table}.max_wall_minutes"),
            m,
            "minutes > 0, or leave it out for no budget",
        ));
    }
    Ok(())
}

/// Whether `progress` is `every` past `last` (to within rounding: progress is counted in
/// whole sample intervals).
pub(crate) fn reached(progress: f64, last: f64, every: f64) -> bool {
    progress - last >= every * (1.0 - 1e-9)
}
