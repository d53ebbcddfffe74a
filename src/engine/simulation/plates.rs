//! Sidewalls in the engine: the plate friction a chute's collisions trigger (no events of its own), and plate contacts at random times (events of their own).

use super::Simulation;
use crate::engine::calendar::Calendar;
use crate::engine::observer::{Observer, PlateRecord};
use crate::error::{Error, Result};
use crate::model::boundary::{Boundary, fold};
use crate::model::geometry::Vec2;
use crate::model::law::CollisionLaw;
use crate::model::plates::{PlateKicks, PlateStream};

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    /// Sidewalls: after every collision (disk–disk and disk–wall) each partner loses
    /// momentum to the plates, `Δp = −min(μ_w′ J_n, m|v′|) v̂′` (see
    /// [`crate::model::plates`]); `friction` = 0 removes them. The plates' momentum and
    /// energy are in the collision and wall records (`plates`, `plate_loss`). Not part of a
    /// checkpoint: set it again after [`Simulation::restore`].
    pub fn set_plate_friction(&mut self, friction: f64) -> Result<()> {
        if !(friction.is_finite() && friction >= 0.0) {
            return Err(Error::InvalidState(format!(
                "plate friction {friction}: a finite number ≥ 0"
            )));
        }
        self.plates = (friction > 0.0).then_some(crate::model::plates::PlateFriction { friction });
        Ok(())
    }

    /// Sidewalls at random times: from now on every disk touches a plate at the times of a
    /// Poisson process of rate `kicks.rate`, each contact a Coulomb kick (see
    /// [`PlateKicks`]), drawn from a generator seeded with `seed`. `None` removes them. The
    /// contacts are events ([`super::EventKind::PlateContact`], counted in
    /// [`super::EventCounts::plate`]) reported to [`Observer::plate`]. Unlike
    /// [`Self::set_plate_friction`] this is state: a checkpoint keeps it and where its
    /// stream stands.
    pub fn set_plate_kicks(&mut self, kicks: Option<PlateKicks>, seed: u64) -> Result<()> {
        let n = self.flights.len();
        if let Some(k) = kicks {
            k.check().map_err(|(field, value)| {
                Error::InvalidState(format!(
                    "plate contacts' {field} {value}: the rate λ finite and > 0, the retardation a_w finite and ≥ 0"
                ))
            })?;
            if n == 0 {
                return Err(Error::InvalidState(
                    "plate contacts need at least one disk".into(),
                ));
            }
        }
        let old = n + self.global_slots();
        self.plate_stream = kicks.map(|kicks| PlateStream::new(kicks, seed));
        let slots = n + self.global_slots();
        let mut calendar = C::with_slots(slots);
        calendar.set_prefetch(self.prefetch);
        for s in 0..old.min(slots) {
            calendar.set(s, self.calendar.get(s));
        }
        self.calendar = calendar;
        if let Some(s) = self.plate_stream.as_mut() {
            let (_, wait) = s.draw(n);
            let t = self.now + wait;
            self.calendar.set(slots - 1, t);
        }
        Ok(())
    }

    /// The calendar slot of the next plate contact (`usize::MAX` without them).
    #[inline]
    pub(super) fn plate_slot(&self) -> usize {
        if self.plate_stream.is_some() {
            self.flights.len() + self.global_slots() - 1
        } else {
            usize::MAX
        }
    }

    /// A plate contact is due: kicks its disk and schedules the next contact.
    pub(super) fn plate_contact<O: Observer>(&mut self, observer: &mut O) {
        let n = self.flights.len();
        let Some(stream) = self.plate_stream.as_mut() else {
            return;
        };
        let kicks = stream.kicks();
        let (i, wait) = stream.draw(n);
        let t = self.now;
        self.calendar.set(self.plate_slot(), t + wait);
        let (r, v) = self.flight(&self.flights[i], t);
        let dv = kicks.kick(v);
        if dv == [0.0; 2] {
            return;
        }
        let mut after = v;
        let inv_mass = self.species[self.entries[i].tag.species as usize].inv_mass;
        let (impulse, energy_lost) = apply_kick(&mut after, dv, inv_mass);
        self.set_flight(i, r, after, t);
        observer.plate(&PlateRecord {
            time: self.epoch + t,
            particle: self.ids[i],
            position: [fold(r[0], self.size[0]), r[1]],
            velocity_before: v,
            impulse,
            energy_lost,
        });
        self.stamp += 1;
        self.mark_changed(i);
        self.rescan(i);
    }

    /// The plates' kick on a disk of velocity `v` (changed in place) and inverse mass
    /// `inv_mass` after a contact of normal impulse `j_n`: the momentum the plates gave it and
    /// the kinetic energy they took (zero without sidewalls).
    #[inline]
    pub(super) fn plate_kick(&self, v: &mut Vec2, j_n: f64, inv_mass: f64) -> (Vec2, f64) {
        let Some(p) = self.plates else {
            return ([0.0; 2], 0.0);
        };
        apply_kick(v, p.kick(*v, j_n, inv_mass), inv_mass)
    }
}

/// Adds the kick `dv` to a disk's velocity `v` (of inverse mass `inv_mass`): the momentum the
/// plates gave it and the kinetic energy they took.
#[inline]
fn apply_kick(v: &mut Vec2, dv: Vec2, inv_mass: f64) -> (Vec2, f64) {
    let before = v[0] * v[0] + v[1] * v[1];
    *v = [v[0] + dv[0], v[1] + dv[1]];
    let after = v[0] * v[0] + v[1] * v[1];
    let m = 1.0 / inv_mass;
    ([m * dv[0], m * dv[1]], 0.5 * m * (before - after))
}
