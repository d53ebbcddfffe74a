//! Observers: code that sees every collision without touching the event loop.

use crate::model::geometry::{Impulse, Vec2};
use crate::model::wall::WallRecord;

/// One executed binary collision.
#[derive(Clone, Copy, Debug)]
pub struct CollisionRecord {
    /// Absolute simulation time.
    pub time: f64,
    /// Particle ids (stable across internal reordering).
    pub i: u32,
    /// Second particle id.
    pub j: u32,
    /// Position of `i` at contact, folded into the box.
    pub position_i: Vec2,
    /// Contact vector `r_j − r_i` (through the boundary image; length = contact distance).
    pub contact: Vec2,
    /// Velocities of `i` and `j` before the collision (box frame).
    pub velocities_before: [Vec2; 2],
    /// The impulse exchanged.
    pub impulse: Impulse,
    /// Sidewalls: the momentum the plates gave `i` and `j` right after the collision
    /// (zero without them; see [`crate::model::plates`]).
    pub plates: [Vec2; 2],
    /// Sidewalls: the kinetic energy the plates took from the pair.
    pub plate_loss: f64,
}

/// One plate contact of a disk (sidewalls at random times, see
/// [`crate::model::plates::PlateKicks`]).
#[derive(Clone, Copy, Debug)]
pub struct PlateRecord {
    /// Absolute simulation time.
    pub time: f64,
    /// Particle id.
    pub particle: u32,
    /// Position, folded into the box.
    pub position: Vec2,
    /// Velocity before the kick.
    pub velocity_before: Vec2,
    /// The momentum the plates gave the disk.
    pub impulse: Vec2,
    /// The kinetic energy they took.
    pub energy_lost: f64,
}

/// Sees events as the engine executes them. Every method has an empty default, and the
/// engine is generic over the observer, so `()` costs nothing.
pub trait Observer {
    /// Called after every collision.
    fn collision(&mut self, _record: &CollisionRecord) {}
    /// Called after every disk–wall contact.
    fn wall(&mut self, _record: &WallRecord) {}
    /// Called after every plate contact (sidewalls at random times only).
    fn plate(&mut self, _record: &PlateRecord) {}
}

impl Observer for () {}

/// Two observers side by side.
impl<A: Observer, B: Observer> Observer for (A, B) {
    #[inline]
    fn collision(&mut self, record: &CollisionRecord) {
        self.0.collision(record);
        self.1.collision(record);
    }
    #[inline]
    fn wall(&mut self, record: &WallRecord) {
        self.0.wall(record);
        self.1.wall(record);
    }
    #[inline]
    fn plate(&mut self, record: &PlateRecord) {
        self.0.plate(record);
        self.1.plate(record);
    }
}

impl<O: Observer> Observer for &mut O {
    #[inline]
    fn collision(&mut self, record: &CollisionRecord) {
        (**self).collision(record);
    }
    #[inline]
    fn wall(&mut self, record: &WallRecord) {
        (**self).wall(record);
    }
    #[inline]
    fn plate(&mut self, record: &PlateRecord) {
        (**self).plate(record);
    }
}

/// Records every collision (for tests and small runs).
#[derive(Clone, Debug, Default)]
pub struct CollisionLog(pub Vec<CollisionRecord>);

impl Observer for CollisionLog {
    fn collision(&mut self, record: &CollisionRecord) {
        self.0.push(*record);
    }
}

/// Accumulates the collision virial `Σ r·J` (for the collisional pressure).
#[derive(Clone, Copy, Debug, Default)]
pub struct Virial {
    /// `Σ (r_j − r_i)·J k` over collisions, i.e. `Σ σ_ij J`.
    pub sum: f64,
    /// Collisions seen.
    pub collisions: u64,
}

impl Observer for Virial {
    #[inline]
    fn collision(&mut self, r: &CollisionRecord) {
        let k = r.impulse.normal;
        self.sum += r.impulse.magnitude * (r.contact[0] * k[0] + r.contact[1] * k[1]);
        self.collisions += 1;
    }
}
