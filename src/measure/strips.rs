//! Babic's strip averages across a channel: area-weighted kinetic fields, collisional and wall stresses.

use crate::engine::observer::{CollisionRecord, Observer};
use crate::model::particle::{Particle, Species};
use crate::model::wall::WallRecord;

/// Area of a disk of radius `a` centred at height 0 that lies below height `y`.
fn area_below(a: f64, y: f64) -> f64 {
    let z = (y / a).clamp(-1.0, 1.0);
    a * a * (z * (1.0 - z * z).sqrt() + z.asin() + std::f64::consts::FRAC_PI_2)
}

/// Strips `[y0 + k Δy, y0 + (k+1) Δy)` across a box of width `lx`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strips {
    /// Lower edge of strip 0.
    pub y0: f64,
    /// Strip thickness `Δy`.
    pub dy: f64,
    /// Number of strips.
    pub count: usize,
    /// Box width (the strips' length).
    pub lx: f64,
}

impl Strips {
    /// Centre height of strip `k`.
    pub fn centre(&self, k: usize) -> f64 {
        self.y0 + (k as f64 + 0.5) * self.dy
    }

    /// For a disk of radius `a` at height `y`: each strip it overlaps and the fraction of its
    /// area inside that strip.
    pub fn area_fractions(&self, y: f64, a: f64) -> impl Iterator<Item = (usize, f64)> + '_ {
        let lo = ((y - a - self.y0) / self.dy).floor().max(0.0) as usize;
        let hi = (((y + a - self.y0) / self.dy).floor().max(0.0) as usize).min(self.count - 1);
        let total = std::f64::consts::PI * a * a;
        (lo..=hi).map(move |k| {
            let (s0, s1) = (
                self.y0 + k as f64 * self.dy,
                self.y0 + (k + 1) as f64 * self.dy,
            );
            (k, (area_below(a, s1 - y) - area_below(a, s0 - y)) / total)
        })
    }

    /// For a segment between heights `ya` and `yb`: each strip it crosses and the fraction of
    /// its length inside (a horizontal segment lies wholly in the strip of its height).
    pub fn length_fractions(&self, ya: f64, yb: f64) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (lo_y, hi_y) = (ya.min(yb), ya.max(yb));
        let len = hi_y - lo_y;
        let strip =
            |y: f64| (((y - self.y0) / self.dy).floor().max(0.0) as usize).min(self.count - 1);
        let (lo, hi) = (strip(lo_y), strip(hi_y));
        (lo..=hi).map(move |k| {
            if len == 0.0 {
                return (k, 1.0);
            }
            let (s0, s1) = (
                self.y0 + k as f64 * self.dy,
                self.y0 + (k + 1) as f64 * self.dy,
            );
            let inside = (hi_y.min(s1) - lo_y.max(s0)).max(0.0);
            (k, inside / len)
        })
    }
}

/// One snapshot's kinetic strip fields: per strip the area-weighted mass, momentum and
/// second moments `Σ f m v v` (`[xx, xy, yy]`), with `f` the part of a disk's area in it.
#[derive(Clone, Debug, PartialEq)]
pub struct KineticStrips {
    /// `Σ f × disk area`.
    pub solid: Vec<f64>,
    /// `Σ f m`.
    pub mass: Vec<f64>,
    /// `Σ f m v`.
    pub momentum: Vec<[f64; 2]>,
    /// `Σ f m v ⊗ v`.
    pub second: Vec<[f64; 3]>,
    /// Rough disks ([`KineticStrips::add_spins`]): `[Σ f, Σ f I, Σ f I ω, Σ f I ω²]` per
    /// strip; empty for smooth disks.
    pub spin: Vec<[f64; 4]>,
}

impl KineticStrips {
    /// Bins particles (lab-frame velocities) into the strips.
    pub fn compute(strips: &Strips, particles: &[Particle], species: &[Species]) -> Self {
        let n = strips.count;
        let mut k = Self {
            solid: vec![0.0; n],
            mass: vec![0.0; n],
            momentum: vec![[0.0; 2]; n],
            second: vec![[0.0; 3]; n],
            spin: Vec::new(),
        };
        for p in particles {
            let s = species[p.species as usize];
            let a = 0.5 * s.diameter;
            let v = p.velocity;
            for (j, f) in strips.area_fractions(p.position[1], a) {
                let fm = f * s.mass;
                k.solid[j] += f * std::f64::consts::PI * a * a;
                k.mass[j] += fm;
                k.momentum[j][0] += fm * v[0];
                k.momentum[j][1] += fm * v[1];
                k.second[j][0] += fm * v[0] * v[0];
                k.second[j][1] += fm * v[0] * v[1];
                k.second[j][2] += fm * v[1] * v[1];
            }
        }
        k
    }

    /// Adds the spins of rough disks (`spins` in the order of `particles`, `moments` the
    /// moment of inertia per species).
    pub fn add_spins(
        &mut self,
        strips: &Strips,
        particles: &[Particle],
        species: &[Species],
        spins: &[f64],
        moments: &[f64],
    ) {
        self.spin = vec![[0.0; 4]; strips.count];
        for (p, &w) in particles.iter().zip(spins) {
            let i = moments[p.species as usize];
            for (j, f) in
                strips.area_fractions(p.position[1], 0.5 * species[p.species as usize].diameter)
            {
                let acc = &mut self.spin[j];
                acc[0] += f;
                acc[1] += f * i;
                acc[2] += f * i * w;
                acc[3] += f * i * w * w;
            }
        }
    }

    /// Rough disks: strip `j`'s mean spin `Ω = Σ f I ω / Σ f I` and rotational temperature
    /// `Σ f I (ω − Ω)² / Σ f` (`NaN` if empty or smooth).
    pub fn spin_and_rotational_temperature(&self, j: usize) -> [f64; 2] {
        let Some(&[f, i, iw, iw2]) = self.spin.get(j) else {
            return [f64::NAN; 2];
        };
        let omega = iw / i;
        [omega, (iw2 - iw * omega) / f]
    }

    /// Concentration of strip `j`: solid area over strip area.
    pub fn concentration(&self, strips: &Strips, j: usize) -> f64 {
        self.solid[j] / (strips.lx * strips.dy)
    }

    /// Mean velocity of strip `j` (`NaN` if empty).
    pub fn velocity(&self, j: usize) -> [f64; 2] {
        let m = self.mass[j];
        [self.momentum[j][0] / m, self.momentum[j][1] / m]
    }

    /// Kinetic stress `Σ f m c ⊗ c` of strip `j` about its mean velocity, `[xx, xy, yy]`
    /// (divide by the strip area for a stress).
    pub fn peculiar_second(&self, j: usize) -> [f64; 3] {
        let (m, p, s) = (self.mass[j], self.momentum[j], self.second[j]);
        if m == 0.0 {
            return [0.0; 3];
        }
        [
            s[0] - p[0] * p[0] / m,
            s[1] - p[0] * p[1] / m,
            s[2] - p[1] * p[1] / m,
        ]
    }

    /// Granular temperature `T = ½⟨|c|²⟩` of strip `j` (`NaN` if empty).
    pub fn temperature(&self, j: usize) -> f64 {
        let s = self.peculiar_second(j);
        0.5 * (s[0] + s[2]) / self.mass[j]
    }
}

/// Observer of the collisional momentum flux through the strips and of the wall forces.
///
/// Each binary collision adds `r_ij ⊗ J` (centre-to-centre vector, impulse on `j`) to the
/// strips in proportion to the part of the segment `i → j` inside them; each wall contact
/// adds `−(contact − centre) ⊗ J_wall` along the segment from the disk centre to the contact
/// point (Babic's Eq. 18, the wall as the second particle).
#[derive(Clone, Debug)]
pub struct StripFlux {
    /// The strips.
    pub strips: Strips,
    /// `Σ s r ⊗ J`, as `[r_x J_x, r_y J_x, r_y J_y]` per strip: the middle one is the flux
    /// of x momentum along y, `P_yx`, which the walls' shear force balances (the same as
    /// `r_x J_y` for smooth disks, whose impulses lie along `r`).
    pub collisional: Vec<[f64; 3]>,
    /// Momentum given by each wall (bottom, top) to the disks.
    pub wall_impulse: [[f64; 2]; 2],
    /// Energy lost in wall contacts.
    pub wall_dissipation: f64,
    /// Energy lost in binary collisions.
    pub dissipation: f64,
    /// Impulse on particle id `watch` (the intruder), if any.
    pub watch: Option<(u32, [f64; 2])>,
}

impl StripFlux {
    /// Empty accumulators; `watch`: a particle id whose collision impulses are summed.
    pub fn new(strips: Strips, watch: Option<u32>) -> Self {
        Self {
            strips,
            collisional: vec![[0.0; 3]; strips.count],
            wall_impulse: [[0.0; 2]; 2],
            wall_dissipation: 0.0,
            dissipation: 0.0,
            watch: watch.map(|id| (id, [0.0; 2])),
        }
    }

    /// Zeroes the accumulators.
    pub fn reset(&mut self) {
        *self = Self::new(self.strips, self.watch.map(|w| w.0));
    }

    fn add(&mut self, ya: f64, r: [f64; 2], j: [f64; 2]) {
        let t = [r[0] * j[0], r[1] * j[0], r[1] * j[1]];
        let strips = self.strips;
        for (k, f) in strips.length_fractions(ya, ya + r[1]) {
            for (a, b) in self.collisional[k].iter_mut().zip(t) {
                *a += f * b;
            }
        }
    }
}

impl Observer for StripFlux {
    fn collision(&mut self, c: &CollisionRecord) {
        let (k, m, p) = (c.impulse.normal, c.impulse.magnitude, c.impulse.tangential);
        // On j: J k, and for rough disks −P t with t = ẑ × k = (−k_y, k_x).
        let j = [m * k[0] + p * k[1], m * k[1] - p * k[0]];
        self.add(c.position_i[1], c.contact, j);
        let e = c.impulse.restitution;
        // ½ μ (1 − e²) g_n² with J = (1 + e) μ g_n, and the tangential loss.
        self.dissipation +=
            0.5 * (1.0 - e) * m * c.impulse.normal_speed + c.impulse.tangential_loss;
        if let Some((id, f)) = self.watch.as_mut() {
            if c.i == *id {
                f[0] -= j[0];
                f[1] -= j[1];
            } else if c.j == *id {
                f[0] += j[0];
                f[1] += j[1];
            }
        }
    }

    fn wall(&mut self, w: &WallRecord) {
        // The wall is the first "particle", at the contact point; the disk the second.
        let r = [-w.to_contact[0], -w.to_contact[1]];
        let ya = w.position[1] + w.to_contact[1];
        self.add(ya, r, w.impulse);
        self.wall_impulse[w.wall as usize][0] += w.impulse[0];
        self.wall_impulse[w.wall as usize][1] += w.impulse[1];
        self.wall_dissipation += w.energy_lost;
        if let Some((id, f)) = self.watch.as_mut()
            && w.particle == *id
        {
            f[0] += w.impulse[0];
            f[1] += w.impulse[1];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn area_and_length_fractions_sum_to_one() {
        let s = Strips {
            y0: 0.0,
            dy: 0.25,
            count: 40,
            lx: 10.0,
        };
        for &(y, a) in &[(3.1, 0.5), (0.6, 0.5), (5.0, 1.5), (7.3, 0.1)] {
            let total: f64 = s.area_fractions(y, a).map(|x| x.1).sum();
            assert!((total - 1.0).abs() < 1e-12, "{y} {a}: {total}");
            // Symmetric disk centred on a strip edge: half on each side.
            let lower: f64 = s
                .area_fractions(2.0, a)
                .filter(|&(k, _)| s.centre(k) < 2.0)
                .map(|x| x.1)
                .sum();
            assert!((lower - 0.5).abs() < 1e-12);
        }
        let total: f64 = s.length_fractions(1.1, 2.37).map(|x| x.1).sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert_eq!(
            s.length_fractions(1.1, 1.1).collect::<Vec<_>>(),
            vec![(4, 1.0)]
        );
    }
}
