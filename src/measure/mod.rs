//! Measurements: collisional stress, coarse-grained fields and profiles (Goldhirsch & Tan
//! §II B), strip averages across a channel (Babic's Eqs. 16–19), block averages and linear fits.

pub mod collisions;
pub mod fields;
pub mod stats;
pub mod strips;

pub use collisions::CollisionStats;
pub use fields::{Fields, Snapshot};
pub use strips::{KineticStrips, StripFlux, Strips};
