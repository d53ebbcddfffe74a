//! The event-driven engine: calendar, cells, observers and the simulation loop.

pub mod calendar;
mod cells;
#[cfg(test)]
mod digest;
pub mod flight;
pub mod observer;
mod pages;
mod parallel;
mod prefetch;
mod simulation;
pub mod stall;

pub use simulation::{
    EngineOptions, EventCounts, EventKind, Particle, STATE_FORMAT, Simulation, Species,
};
