//! Periodic boxes, optionally sheared by Lees–Edwards boundaries (Goldhirsch & Tan's System I): scenes in units of the box, runs in collisions per particle, summaries.

mod run;
mod samples;
mod scene;
mod summary;

pub use run::{resume, run, run_probed, temperature_and_flatness};
pub use samples::kinetic_stress;
pub use scene::{
    BoundaryKind, BoundarySpec, CollisionSpec, InitialSpec, MeasureSpec, PeriodicScene, RunSpec,
    SYSTEM_I, SpeciesSpec, System,
};
pub use summary::{Measured, PeriodicSummary, PhaseSeconds};
