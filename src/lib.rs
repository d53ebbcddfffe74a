#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod analysis;
pub mod boundary;
pub mod couette;
pub mod engine;
pub mod error;
pub mod geometry;
pub mod init;
pub mod io;
pub mod law;
pub mod measure;
pub mod npy;
pub mod plot;
pub mod resources;
pub mod run;
pub mod scene;
pub mod stats;
pub mod sweep;
pub mod theory;
pub mod wall;

/// The types most programs need.
pub mod prelude {
    pub use crate::boundary::{Boundary, LeesEdwards, Periodic};
    pub use crate::engine::calendar::{Calendar, CalendarQueue, IndexedHeap, TournamentTree};
    pub use crate::engine::observer::{CollisionLog, CollisionRecord, Observer, Virial};
    pub use crate::engine::{EngineOptions, EventCounts, EventKind, Particle, Simulation, Species};
    pub use crate::error::{Error, Result};
    pub use crate::law::{CollisionLaw, ConstantRestitution, Elastic, SpeedThreshold, TcModel};
    pub use crate::wall::{Bumps, Wall, WallRecord, WallSpeed, Walls};
}
