//! Plain data shared by every layer: disks and their species (no engine needed to use them).

use crate::model::geometry::Vec2;

/// A disk species.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Species {
    /// Diameter `σ`.
    pub diameter: f64,
    /// Mass `m`.
    pub mass: f64,
}

impl Species {
    /// The moment of inertia `I = q m σ²/4` of a disk of this species with reduced moment
    /// of inertia `q` (½ for a uniform disk).
    pub fn moment_of_inertia(&self, q: f64) -> f64 {
        q * self.mass * 0.25 * self.diameter * self.diameter
    }
}

/// A particle as given to or read from the engine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    /// Position (inside the box).
    pub position: Vec2,
    /// Velocity (lab frame).
    pub velocity: Vec2,
    /// Index into the species table.
    pub species: u32,
}
