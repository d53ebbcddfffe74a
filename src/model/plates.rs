//! Sidewalls: the momentum a disk loses to the glass plates of a thin chute, when a collision presses it against them or at random plate contacts.
//!
//! Two models. *Collision-triggered plate friction* ([`PlateFriction`]): in a channel one disk wide between two plates, a collision that pushes a disk with
//! normal impulse `J_n` also presses it against a plate, and the plate's sliding friction
//! takes momentum along the disk's velocity. The rule applies right after each collision
//! (disk–disk, to both partners, and disk–base): `Δp = −min(μ_w′ J_n, m|v′|) v̂′`, with `v′`
//! the velocity after the collision and `μ_w′` an effective plate friction. It adds no
//! events: trajectories between collisions stay exact.
//!
//! *Plate contacts at random times* ([`PlateKicks`]): each disk touches a plate at the times
//! of a Poisson process of rate `λ`, and each contact is a Coulomb kick
//! `Δv = −min(a_w/λ, |v|) v̂`. The engine draws the contacts as events of their own; between
//! them flights are exact. As `λ → ∞` the kicks become a constant Coulomb retardation `a_w`
//! along `−v̂`.

use crate::model::geometry::Vec2;
use rand::{RngExt, SeedableRng};

/// `−min(dv, |v|) v̂`: a loss of speed `dv` along the velocity, stopping the disk at most.
#[inline]
fn retard(v: Vec2, dv: f64) -> Vec2 {
    let speed = v[0].hypot(v[1]);
    if speed == 0.0 {
        return [0.0; 2];
    }
    let dv = dv.min(speed);
    [-dv * v[0] / speed, -dv * v[1] / speed]
}

/// Collision-triggered plate friction with effective coefficient `friction` (`μ_w′ > 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlateFriction {
    /// `μ_w′`.
    pub friction: f64,
}

impl PlateFriction {
    /// The velocity change of a disk of velocity `v` (after the collision), inverse mass
    /// `inv_mass`, pressed by a normal impulse `j_n`: `−min(μ_w′ J_n / m, |v|) v̂` (it stops the
    /// disk at most, never turns it back).
    #[inline]
    pub fn kick(&self, v: Vec2, j_n: f64, inv_mass: f64) -> Vec2 {
        retard(v, self.friction * j_n.abs() * inv_mass)
    }
}

/// Plate contacts at random times: per disk a Poisson stream of contacts of rate `rate`
/// (`λ > 0`), each a Coulomb kick that averages to the retardation `retardation` (`a_w ≥ 0`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlateKicks {
    /// `λ`, contacts per disk per unit time.
    pub rate: f64,
    /// `a_w`, the mean deceleration (speed lost per unit time while moving).
    pub retardation: f64,
}

impl PlateKicks {
    /// The velocity change of a disk of velocity `v` at a plate contact:
    /// `−min(a_w/λ, |v|) v̂` (independent of the mass: a Coulomb force scales with the
    /// weight pressing the disk on the plates).
    #[inline]
    pub fn kick(&self, v: Vec2) -> Vec2 {
        retard(v, self.retardation / self.rate)
    }

    /// Checks `λ` (finite, > 0) and `a_w` (finite, ≥ 0); the first that is not is returned
    /// with its field's name (`"rate"` or `"retardation"`), for the caller to word the error.
    pub fn check(&self) -> Result<(), (&'static str, f64)> {
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return Err(("rate", self.rate));
        }
        if !(self.retardation.is_finite() && self.retardation >= 0.0) {
            return Err(("retardation", self.retardation));
        }
        Ok(())
    }
}

/// Where a disk–plate contact stream stands: its rule, its seed and how many contacts it
/// has drawn. The superposition of `n` independent streams of rate `λ` is one stream of
/// rate `nλ` whose contacts fall on uniformly chosen disks, which is how it is drawn.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlateStream {
    kicks: PlateKicks,
    seed: u64,
    /// Contacts drawn so far (the next one's random numbers come from `seed` and this).
    drawn: u64,
}

impl PlateStream {
    /// A stream with rule `kicks` and generator seed `seed`, nothing drawn yet.
    pub fn new(kicks: PlateKicks, seed: u64) -> Self {
        Self {
            kicks,
            seed,
            drawn: 0,
        }
    }

    /// The rule.
    pub fn kicks(&self) -> PlateKicks {
        self.kicks
    }

    /// The disk (of `n` ≥ 1) that the next contact kicks, and the wait until the contact
    /// after it. The random numbers are a function of the seed and the contact's number
    /// alone, so that a checkpoint needs no generator state.
    pub fn draw(&mut self, n: usize) -> (usize, f64) {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(
            self.seed ^ self.drawn.wrapping_mul(0x9e37_79b9_7f4a_7c15),
        );
        self.drawn += 1;
        let i = rng.random_range(0..n);
        let wait = -(1.0 - rng.random::<f64>()).ln() / (n as f64 * self.kicks.rate);
        (i, wait)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kick_opposes_the_velocity_and_never_reverses_it() {
        let p = PlateFriction { friction: 0.5 };
        let dv = p.kick([3.0, 4.0], 2.0, 1.0);
        // |Δv| = μ J / m = 1 along −v̂.
        assert!((dv[0] + 0.6).abs() < 1e-15 && (dv[1] + 0.8).abs() < 1e-15);
        // A large impulse stops the disk and no more.
        let dv = p.kick([3.0, 4.0], 100.0, 1.0);
        assert_eq!(dv, [-3.0, -4.0]);
        assert_eq!(p.kick([0.0, 0.0], 5.0, 1.0), [0.0, 0.0]);
        // Heavier disks lose less velocity for the same impulse.
        let dv = p.kick([3.0, 4.0], 2.0, 0.5);
        assert!((dv[0].hypot(dv[1]) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn a_random_contact_takes_a_w_over_lambda_and_never_reverses_the_disk() {
        let k = PlateKicks {
            rate: 4.0,
            retardation: 2.0,
        };
        let dv = k.kick([0.0, -3.0]);
        assert_eq!(dv, [0.0, 0.5]);
        assert_eq!(k.kick([0.3, 0.4]), [-0.3, -0.4]);
        assert!(k.check().is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let (field, value) = PlateKicks { rate: bad, ..k }.check().unwrap_err();
            assert_eq!((field, value.to_bits()), ("rate", bad.to_bits()));
        }
        for bad in [-1e-9, f64::NAN, f64::INFINITY] {
            let (field, value) = PlateKicks {
                retardation: bad,
                ..k
            }
            .check()
            .unwrap_err();
            assert_eq!((field, value.to_bits()), ("retardation", bad.to_bits()));
        }
    }
}
