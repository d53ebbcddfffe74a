//! Event-driven molecular dynamics of inelastic hard disks, with the analysis of granular
//! shear flows (Goldhirsch & Tan) built in.
#![warn(missing_docs)]

pub mod boundary;
pub mod engine;
pub mod error;
pub mod geometry;
pub mod init;
pub mod io;
pub mod law;
pub mod run;
pub mod scene;
pub mod stats;

/// The types most programs need.
pub mod prelude {
    pub use crate::boundary::{Boundary, LeesEdwards, Periodic};
    pub use crate::engine::calendar::{Calendar, IndexedHeap, TournamentTree};
    pub use crate::engine::observer::{CollisionLog, CollisionRecord, Observer, Virial};
    pub use crate::engine::{EngineOptions, EventCounts, EventKind, Particle, Simulation, Species};
    pub use crate::error::{Error, Result};
    pub use crate::law::{CollisionLaw, ConstantRestitution, Elastic, SpeedThreshold, TcModel};
}
