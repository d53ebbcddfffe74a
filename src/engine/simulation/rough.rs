//! Rough disks in the engine: spins, stored only once the disks are made rough, the tangential part of their collisions, their rotational temperature.

use super::*;
use crate::model::spin::{Pair, Roughness, Spins};

/// A disk's contact with a wall or bump, as its tangential part sees it.
#[derive(Clone, Copy, Debug)]
pub(super) struct WallContact {
    /// The wall's speed along x.
    pub(super) u: f64,
    /// Unit normal from the wall (or bump centre) to the disk.
    pub(super) n: Vec2,
    /// Normal restitution applied.
    pub(super) e: f64,
    /// Normal approach speed.
    pub(super) g_n: f64,
}

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    /// Makes the disks rough: the tangential part of every collision follows `rule` (see
    /// [`crate::model::spin`]), species `s` having the reduced moment of inertia `inertia[s]` =
    /// `4I/(mσ²)` in `(0, 1]` (½ for a uniform disk); spins start at `spins` (by particle id)
    /// or at 0. A smooth `rule` leaves the disks smooth, with no spin stored. Trajectories
    /// between collisions do not depend on spin, so the event sequence of a smooth run is
    /// the same with or without this call.
    pub fn set_roughness(
        &mut self,
        rule: Roughness,
        inertia: &[f64],
        spins: Option<&[f64]>,
    ) -> Result<()> {
        rule.validate(["tangential_restitution", "friction"])?;
        if inertia.len() != self.species.len() {
            return Err(Error::InvalidState(format!(
                "{} moments of inertia for {} species",
                inertia.len(),
                self.species.len()
            )));
        }
        if let Some(q) = inertia.iter().find(|q| !(**q > 0.0 && **q <= 1.0)) {
            return Err(Error::InvalidState(format!(
                "reduced moment of inertia {q}: 4I/(mσ²) lies in (0, 1] (½ for a uniform disk)"
            )));
        }
        let n = self.flights.len();
        let mut omega = vec![0.0; n];
        if let Some(w) = spins {
            if w.len() != n || w.iter().any(|x| !x.is_finite()) {
                return Err(Error::InvalidState(format!(
                    "{} spins for {n} disks, or a spin not finite",
                    w.len()
                )));
            }
            for (k, &id) in self.ids.iter().enumerate() {
                omega[k] = w[id as usize];
            }
        }
        self.spins = (!rule.is_smooth()).then(|| Spins {
            rule,
            inertia: inertia.to_vec(),
            omega,
        });
        Ok(())
    }

    /// Changes the tangential rule of rough disks, keeping their spins: e.g.
    /// [`Roughness::SMOOTH`] for an elastic phase that leaves the spins alone, then the
    /// scene's rule. Disks made smooth by [`Simulation::set_roughness`] hold no spins and
    /// take only a smooth rule.
    pub fn set_tangential_rule(&mut self, rule: Roughness) -> Result<()> {
        rule.validate(["tangential_restitution", "friction"])?;
        match self.spins.as_mut() {
            Some(s) => s.rule = rule,
            None if rule.is_smooth() => {}
            None => {
                return Err(Error::InvalidState(
                    "smooth disks hold no spins: make them rough with set_roughness first".into(),
                ));
            }
        }
        Ok(())
    }

    /// The angular velocities by particle id, if the disks are rough.
    pub fn spins(&self) -> Option<Vec<f64>> {
        let s = self.spins.as_ref()?;
        let mut w = vec![0.0; s.omega.len()];
        for (k, &id) in self.ids.iter().enumerate() {
            w[id as usize] = s.omega[k];
        }
        Some(w)
    }

    /// The rotational temperature `T_rot = ⟨I (ω − ⟨ω⟩)²⟩` (one rotational degree of freedom,
    /// so that equipartition gives `T_rot = T`), if the disks are rough.
    pub fn rotational_temperature(&self) -> Option<f64> {
        let s = self.spins.as_ref()?;
        let n = s.omega.len() as f64;
        let mean = s.omega.iter().sum::<f64>() / n;
        let sum: f64 = self
            .tags()
            .zip(&s.omega)
            .map(|(d, w)| self.moment(s, d) * (w - mean).powi(2))
            .sum();
        Some(sum / n)
    }

    /// The mean angular velocity `⟨ω⟩` (0 for smooth disks).
    pub fn mean_spin(&self) -> f64 {
        self.spins
            .as_ref()
            .map_or(0.0, |s| s.omega.iter().sum::<f64>() / s.omega.len() as f64)
    }

    /// The rotational kinetic energy `Σ ½ I ω²` (0 for smooth disks).
    pub fn rotational_energy(&self) -> f64 {
        let Some(s) = self.spins.as_ref() else {
            return 0.0;
        };
        self.tags()
            .zip(&s.omega)
            .map(|(d, w)| 0.5 * self.moment(s, d) * w * w)
            .sum()
    }

    /// A disk's moment of inertia `q m R²`.
    fn moment(&self, s: &Spins, d: &Tag) -> f64 {
        let sp = &self.species[d.species as usize];
        s.inertia[d.species as usize] * sp.radius * sp.radius / sp.inv_mass
    }

    /// The tangential part of disk `i`'s contact with a wall or bump moving at `u` along x
    /// (unit normal `n` from the wall to the disk, restitution `e`, approach speed `g_n`),
    /// after its normal part left the disk at `v`: changes `v` and the disk's spin, and
    /// returns the rotational energy the contact took, `½ I (ω² − ω'²)` (0 for smooth disks
    /// or a smooth rule).
    pub(super) fn wall_spin_kick(
        &mut self,
        i: usize,
        v: &mut Vec2,
        contact: WallContact,
        rule: &Roughness,
    ) -> f64 {
        let WallContact { u, n, e, g_n } = contact;
        let Some(s) = self.spins.as_mut().filter(|_| !rule.is_smooth()) else {
            return 0.0;
        };
        let sp = self.entries[i].tag.species as usize;
        let radius = self.species[sp].radius;
        let inv_mass = self.species[sp].inv_mass;
        let q = s.inertia[sp];
        let pair = Pair {
            radius: [radius, 1.0],
            inv_mass: [inv_mass, 0.0],
            inertia: [q, 1.0],
        };
        let (mut wall_v, mut wall_w) = ([u, 0.0], 0.0);
        let w0 = s.omega[i];
        let mut w = w0;
        crate::model::spin::kick(
            [-n[0], -n[1]],
            [v, &mut wall_v],
            [&mut w, &mut wall_w],
            &pair,
            e,
            g_n,
            rule,
        );
        s.omega[i] = w;
        0.5 * q * radius * radius / inv_mass * (w0 * w0 - w * w)
    }

    /// The tangential part of the collision of disks `i` and `j` (velocities `v`, image
    /// velocity already added to `j`'s), after its normal part `impulse`.
    #[inline]
    pub(super) fn spin_kick(
        &mut self,
        i: usize,
        j: usize,
        v: [&mut Vec2; 2],
        impulse: &mut crate::model::geometry::Impulse,
    ) {
        let Some(s) = self.spins.as_mut().filter(|s| !s.rule.is_smooth()) else {
            return;
        };
        let (si, sj) = (
            self.entries[i].tag.species as usize,
            self.entries[j].tag.species as usize,
        );
        let pair = Pair {
            radius: [self.species[si].radius, self.species[sj].radius],
            inv_mass: [self.species[si].inv_mass, self.species[sj].inv_mass],
            inertia: [s.inertia[si], s.inertia[sj]],
        };
        let (mut wi, mut wj) = (s.omega[i], s.omega[j]);
        (impulse.tangential, impulse.tangential_loss) = crate::model::spin::kick(
            impulse.normal,
            v,
            [&mut wi, &mut wj],
            &pair,
            impulse.restitution,
            impulse.normal_speed,
            &s.rule,
        );
        s.omega[i] = wi;
        s.omega[j] = wj;
    }
}
