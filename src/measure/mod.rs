//! Measurements of Goldhirsch & Tan §II B: collisional stress, coarse-grained fields, profiles.

pub mod collisions;
pub mod fields;

pub use collisions::CollisionStats;
pub use fields::{Fields, Snapshot};
