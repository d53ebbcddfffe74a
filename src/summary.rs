//! What every run's summary says about the run itself — scene, completeness, size, length, events, cost, warnings — in one struct that the summaries of all scene kinds share.

use crate::engine::EventCounts;
use serde::{Deserialize, Serialize};

/// The part of `summary.json` that every scene kind writes the same way (flattened into
/// [`crate::scenes::periodic::PeriodicSummary`], [`crate::scenes::couette::CouetteSummary`] and
/// [`crate::scenes::chute::ChuteSummary`], so the keys stand at the top level).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryCore {
    /// Scene name.
    pub scene: String,
    /// Whether the run went to its end (`false`: interrupted or stopped by
    /// `engine.max_events`; the estimates cover the samples taken).
    pub complete: bool,
    /// Number of disks (fixed bumps not counted).
    pub n_particles: usize,
    /// Simulated time at the end, in the scene's unit of time.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub time: f64,
    /// Events by kind.
    pub events: EventCounts,
    /// Non-collision events per collision.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub events_per_collision: f64,
    /// Collisions per wall second in the event loop (setup excluded).
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub collisions_per_second: f64,
    /// Total wall time, seconds.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub wall_seconds: f64,
    /// Smallest ratio of simulated time to the time the state's time scales predict over the
    /// stall watchdog's windows (`null` if none was judged); the run stops when it falls
    /// below 1e-4 twice in a row (see `engine::stall`).
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub slowest_progress: f64,
    /// What the scene asks that may not work as expected, then what the run or its outputs
    /// could not do as asked (non-finite points left out of a plot, a theory that does not
    /// apply, skipped checkpoints, …); empty when all went as asked.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}
