//! Initial conditions (Goldhirsch–Tan §II A): non-overlapping positions, Gaussian velocities.

use crate::error::{Error, Result};
use crate::model::boundary::Boundary;
use crate::model::geometry::Vec2;
use crate::model::particle::{Particle, Species};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

/// Random sequential addition is used up to this area fraction (its jamming limit is 0.547);
/// denser monodisperse packings start from a hexagonal lattice that the elastic phase melts.
pub const RANDOM_PLACEMENT_LIMIT: f64 = 0.4;
/// The densest packing of equal disks (hexagonal), `π/(2√3)`.
pub const HEXAGONAL_LIMIT: f64 = 0.906_899_682_117_108_9;

/// The random number generator used everywhere a seed is given.
pub fn rng(seed: u64) -> Pcg64 {
    Pcg64::seed_from_u64(seed)
}

/// Positions for disks of the given diameters (one per particle) in the box, without overlap.
///
/// Random sequential addition when the area fraction allows, otherwise a hexagonal lattice
/// (spaced for the largest disk) with vacancies at random sites; infeasible requests are errors.
pub fn positions(diameters: &[f64], size: Vec2, rng: &mut Pcg64) -> Result<Vec<Vec2>> {
    let area = size[0] * size[1];
    let nu: f64 = diameters
        .iter()
        .map(|d| std::f64::consts::PI * d * d / 4.0)
        .sum::<f64>()
        / area;
    let equal = diameters.windows(2).all(|w| w[0] == w[1]);
    if nu <= RANDOM_PLACEMENT_LIMIT
        && let Some(p) = random_sequential(diameters, size, rng)
    {
        return Ok(p);
    }
    if !equal {
        // Unequal disks above the random-placement limit: a hexagonal lattice spaced for the
        // largest one, sites shuffled, so the species are mixed at random.
        let d_max = diameters.iter().cloned().fold(0.0, f64::max);
        return hexagonal(diameters.len(), d_max, size, rng).map_err(|_| {
            Error::InfeasiblePacking(format!(
                "area fraction {nu:.4} with unequal disks: random placement works up to \
                 {RANDOM_PLACEMENT_LIMIT}, and a lattice spaced for the largest diameter \
                 ({d_max:.4}) does not hold {} disks in this box",
                diameters.len()
            ))
        });
    }
    hexagonal(
        diameters.len(),
        diameters.first().copied().unwrap_or(0.0),
        size,
        rng,
    )
}

fn random_sequential(diameters: &[f64], size: Vec2, rng: &mut Pcg64) -> Option<Vec<Vec2>> {
    const NONE: u32 = u32::MAX;
    let max_d = diameters.iter().cloned().fold(0.0, f64::max);
    // Cells at least a diameter wide (contacts stay within neighbouring cells) and about four
    // per disk, so that a dilute gas does not allocate a cell per diameter² of its box.
    let side = max_d.max((size[0] * size[1] / (4.0 * diameters.len().max(1) as f64)).sqrt());
    let nx = ((size[0] / side).floor() as usize).max(1);
    let ny = ((size[1] / side).floor() as usize).max(1);
    let (cw, ch) = (size[0] / nx as f64, size[1] / ny as f64);
    let mut head = vec![NONE; nx * ny];
    let mut next = vec![NONE; diameters.len()];
    let mut pos = vec![[0.0; 2]; diameters.len()];
    // Largest first: they are the hardest to fit.
    let mut order: Vec<usize> = (0..diameters.len()).collect();
    order.sort_by(|&a, &b| diameters[b].total_cmp(&diameters[a]));
    for &i in &order {
        let mut placed = false;
        for _ in 0..10_000 {
            let p = [
                rng.random_range(0.0..size[0]),
                rng.random_range(0.0..size[1]),
            ];
            let (cx, cy) = (
                ((p[0] / cw) as usize).min(nx - 1),
                ((p[1] / ch) as usize).min(ny - 1),
            );
            let mut free = true;
            'search: for dy in [ny - 1, 0, 1] {
                for dx in [nx - 1, 0, 1] {
                    let cell = ((cy + dy) % ny) * nx + (cx + dx) % nx;
                    let mut j = head[cell];
                    while j != NONE {
                        let q = pos[j as usize];
                        let sx = crate::model::boundary::fold_centered(q[0] - p[0], size[0]);
                        let sy = crate::model::boundary::fold_centered(q[1] - p[1], size[1]);
                        let s = 0.5 * (diameters[i] + diameters[j as usize]);
                        if sx * sx + sy * sy < s * s * (1.0 + 1e-9) {
                            free = false;
                            break 'search;
                        }
                        j = next[j as usize];
                    }
                }
            }
            if free {
                pos[i] = p;
                let cell = cy * nx + cx;
                next[i] = head[cell];
                head[cell] = i as u32;
                placed = true;
                break;
            }
        }
        if !placed {
            return None;
        }
    }
    Some(pos)
}

/// `n` equal disks of diameter `d` on a hexagonal lattice fitted to the box (rows in pairs,
/// so that the lattice is periodic), the spare sites left empty at random.
fn hexagonal(n: usize, d: f64, size: Vec2, rng: &mut Pcg64) -> Result<Vec<Vec2>> {
    let nu = n as f64 * std::f64::consts::PI * d * d / 4.0 / (size[0] * size[1]);
    if nu >= HEXAGONAL_LIMIT {
        return Err(Error::InfeasiblePacking(format!(
            "area fraction {nu:.4} is above the densest packing of disks, {HEXAGONAL_LIMIT:.4}"
        )));
    }
    let mut best: Option<(f64, usize, usize)> = None;
    let max_rows = ((size[1] / (0.5 * d)).ceil() as usize).max(2);
    for rows in (2..=max_rows).step_by(2) {
        let cols = n.div_ceil(rows);
        let (ax, ay) = (size[0] / cols as f64, size[1] / rows as f64);
        let nearest = ax.min((0.25 * ax * ax + ay * ay).sqrt()).min(2.0 * ay);
        if best.is_none_or(|b| nearest > b.0) {
            best = Some((nearest, rows, cols));
        }
    }
    let Some((nearest, rows, cols)) = best else {
        return Err(Error::InfeasiblePacking(
            "box too small for a lattice".into(),
        ));
    };
    if nearest < d * (1.0 + 1e-9) {
        return Err(Error::InfeasiblePacking(format!(
            "{n} disks of diameter {d:.4e} do not fit a hexagonal lattice in a {}×{} box \
             (closest lattice spacing {nearest:.4e}); lower the area fraction {nu:.4} or change the box shape",
            size[0], size[1]
        )));
    }
    let (ax, ay) = (size[0] / cols as f64, size[1] / rows as f64);
    let mut sites: Vec<Vec2> = (0..rows * cols)
        .map(|s| {
            let (r, c) = (s / cols, s % cols);
            let x = (c as f64 + 0.25 + 0.5 * (r % 2) as f64) * ax;
            [x.min(size[0] * (1.0 - f64::EPSILON)), (r as f64 + 0.5) * ay]
        })
        .collect();
    // Partial Fisher–Yates: the first n sites after shuffling are occupied.
    for k in 0..n {
        let pick = rng.random_range(k..sites.len());
        sites.swap(k, pick);
    }
    sites.truncate(n);
    Ok(sites)
}

/// Gaussian velocities at temperature `t0` (variance `t0/m` per component, so the mean
/// kinetic energy per particle is `t0`), plus the boundary's streaming profile. The total
/// peculiar momentum is removed and the peculiar kinetic energy rescaled to exactly `N t0`.
pub fn velocities<B: Boundary>(
    boundary: &B,
    positions: &[Vec2],
    masses: &[f64],
    t0: f64,
    rng: &mut Pcg64,
) -> Vec<Vec2> {
    let mut c: Vec<Vec2> = masses
        .iter()
        .map(|m| {
            let s = (t0 / m).sqrt();
            let (a, b): (f64, f64) = (StandardNormal.sample(rng), StandardNormal.sample(rng));
            [s * a, s * b]
        })
        .collect();
    let total_mass: f64 = masses.iter().sum();
    for _ in 0..2 {
        // Twice: the second pass removes the round-off left by the first.
        let mut p = [0.0; 2];
        for (v, m) in c.iter().zip(masses) {
            p[0] += m * v[0];
            p[1] += m * v[1];
        }
        for v in &mut c {
            v[0] -= p[0] / total_mass;
            v[1] -= p[1] / total_mass;
        }
    }
    let ke: f64 = c
        .iter()
        .zip(masses)
        .map(|(v, m)| 0.5 * m * (v[0] * v[0] + v[1] * v[1]))
        .sum();
    let scale = if ke > 0.0 {
        (t0 * masses.len() as f64 / ke).sqrt()
    } else {
        0.0
    };
    c.iter()
        .zip(positions)
        .map(|(v, r)| {
            [
                scale * v[0] + boundary.streaming_velocity(r[1]),
                scale * v[1],
            ]
        })
        .collect()
}

/// A gas to place in a box: how many disks of each species, at what temperature, from which
/// seed. [`Gas::place`] draws their positions (random sequential addition, no overlaps) and
/// Maxwellian velocities about the boundary's streaming profile.
///
/// ```
/// use granular_edmd::prelude::*;
///
/// let boundary = Periodic { size: [40.0, 40.0] };
/// let species = [Species { diameter: 1.0, mass: 1.0 }];
/// let gas = Gas { species: &species, counts: &[100], temperature: 1.0, seed: 7 };
/// let particles = gas.place(&boundary)?;
/// assert_eq!(particles.len(), 100);
/// # Ok::<(), granular_edmd::error::Error>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Gas<'a> {
    /// The species (diameters, masses).
    pub species: &'a [Species],
    /// Disks of each species.
    pub counts: &'a [usize],
    /// Temperature `T = ½⟨|c|²⟩` of the velocities.
    pub temperature: f64,
    /// Seed of the positions and velocities.
    pub seed: u64,
}

impl Gas<'_> {
    /// The gas's particles in `boundary` (see [`particles`]).
    pub fn place<B: Boundary>(&self, boundary: &B) -> Result<Vec<Particle>> {
        particles(
            boundary,
            self.species,
            self.counts,
            self.temperature,
            self.seed,
        )
    }
}

/// Particles for `counts[s]` disks of each species at temperature `t0` (the positional form
/// of [`Gas::place`]).
pub fn particles<B: Boundary>(
    boundary: &B,
    species: &[Species],
    counts: &[usize],
    t0: f64,
    seed: u64,
) -> Result<Vec<Particle>> {
    let mut rng = rng(seed);
    let kinds: Vec<u32> = counts
        .iter()
        .enumerate()
        .flat_map(|(s, &c)| std::iter::repeat_n(s as u32, c))
        .collect();
    let diameters: Vec<f64> = kinds
        .iter()
        .map(|&s| species[s as usize].diameter)
        .collect();
    let masses: Vec<f64> = kinds.iter().map(|&s| species[s as usize].mass).collect();
    // With walls, place centres in the band that keeps every disk clear of them (the band is
    // treated as periodic, which is stricter than needed).
    let max_radius = 0.5 * diameters.iter().cloned().fold(0.0, f64::max);
    let [lo, hi] = boundary.placement_band(max_radius);
    let size = boundary.size();
    if hi - lo < 2.0 * max_radius || hi.is_nan() || lo.is_nan() {
        return Err(Error::InfeasiblePacking(format!(
            "the walls leave a band [{lo}, {hi}] too narrow for disks of diameter {}",
            2.0 * max_radius
        )));
    }
    let mut pos = positions(&diameters, [size[0], hi - lo], &mut rng)?;
    for p in &mut pos {
        p[1] += lo;
    }
    let vel = velocities(boundary, &pos, &masses, t0, &mut rng);
    Ok(pos
        .into_iter()
        .zip(vel)
        .zip(kinds)
        .map(|((position, velocity), species)| Particle {
            position,
            velocity,
            species,
        })
        .collect())
}

/// Spins for `particles` (id order) of `species` with reduced moments of inertia
/// `inertia` (per species), drawn from the Maxwellian at rotational temperature `t_rot`
/// (`I ω²` has mean `t_rot`), then shifted to zero total spin angular momentum and scaled to
/// exactly `t_rot`. Drawn from their own stream of `seed`, so that the disks' positions and
/// velocities are those of the smooth scene.
pub fn spins(
    particles: &[Particle],
    species: &[Species],
    inertia: &[f64],
    t_rot: f64,
    seed: u64,
) -> Vec<f64> {
    let mut rng = rng(seed ^ 0x5350_494e_5350_494e);
    let moment: Vec<f64> = particles
        .iter()
        .map(|p| {
            let s = &species[p.species as usize];
            s.moment_of_inertia(inertia[p.species as usize])
        })
        .collect();
    let mut w: Vec<f64> = moment
        .iter()
        .map(|i| {
            let z: f64 = StandardNormal.sample(&mut rng);
            (t_rot / i).sqrt() * z
        })
        .collect();
    let total: f64 = moment.iter().sum();
    let mean = w.iter().zip(&moment).map(|(w, i)| w * i).sum::<f64>() / total;
    w.iter_mut().for_each(|w| *w -= mean);
    let now = w.iter().zip(&moment).map(|(w, i)| i * w * w).sum::<f64>() / w.len() as f64;
    if now > 0.0 {
        let scale = (t_rot / now).sqrt();
        w.iter_mut().for_each(|w| *w *= scale);
    }
    w
}

/// `count` disks of species 0 (unit diameter) around one disk of species 1 pinned at
/// `centre` (an intruder; it comes last, id `count`), at temperature `t0`. The flow disks
/// are placed by random sequential addition in the boundary's band with extra disks for the
/// intruder's area and its excluded shell; those overlapping the intruder are dropped.
pub fn particles_around<B: Boundary>(
    boundary: &B,
    species: &[Species],
    count: usize,
    centre: Vec2,
    t0: f64,
    seed: u64,
) -> Result<Vec<Particle>> {
    let mut rng = rng(seed);
    let d = species[1].diameter;
    let size = boundary.size();
    let band = boundary.placement_band(0.5);
    let shell = std::f64::consts::PI * (0.5 * d + 0.5).powi(2);
    let density = count as f64 / (size[0] * (band[1] - band[0]));
    let extra = (1.5 * shell * density).ceil() as usize + 4;
    let sizes = vec![1.0; count + extra];
    let mut pos = positions(&sizes, [size[0], band[1] - band[0]], &mut rng)?;
    for p in &mut pos {
        p[1] += band[0];
    }
    pos.retain(|p| {
        let dx = crate::model::boundary::fold_centered(p[0] - centre[0], size[0]);
        (dx * dx + (p[1] - centre[1]).powi(2)).sqrt() >= 0.5 * (d + 1.0) * (1.0 + 1e-9)
    });
    if pos.len() < count {
        return Err(Error::InfeasiblePacking(format!(
            "could not place {count} flow disks around the intruder"
        )));
    }
    pos.truncate(count);
    pos.push(centre);
    let masses: Vec<f64> = (0..pos.len())
        .map(|i| species[usize::from(i == count)].mass)
        .collect();
    let vel = velocities(boundary, &pos, &masses, t0, &mut rng);
    Ok(pos
        .into_iter()
        .zip(vel)
        .enumerate()
        .map(|(i, (position, velocity))| Particle {
            position,
            velocity,
            species: u32::from(i == count),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::boundary::{LeesEdwards, fold_centered};

    fn min_distance(p: &[Vec2], size: Vec2) -> f64 {
        let mut best = f64::INFINITY;
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let dx = fold_centered(p[j][0] - p[i][0], size[0]);
                let dy = fold_centered(p[j][1] - p[i][1], size[1]);
                best = best.min((dx * dx + dy * dy).sqrt());
            }
        }
        best
    }

    #[test]
    fn random_and_lattice_packings_do_not_overlap() {
        for nu in [0.05, 0.3, 0.6, 0.8] {
            let n = 500;
            let d = (4.0 * nu / (std::f64::consts::PI * n as f64)).sqrt();
            let p = positions(&vec![d; n], [1.0, 1.0], &mut rng(1)).unwrap();
            assert_eq!(p.len(), n);
            assert!(min_distance(&p, [1.0, 1.0]) >= d * (1.0 - 1e-12), "nu {nu}");
            assert!(
                p.iter()
                    .all(|q| (0.0..1.0).contains(&q[0]) && (0.0..1.0).contains(&q[1]))
            );
        }
    }

    #[test]
    fn infeasible_packings_are_errors() {
        let d = (4.0 * 0.95 / (std::f64::consts::PI * 100.0)).sqrt();
        let e = positions(&vec![d; 100], [1.0, 1.0], &mut rng(1)).unwrap_err();
        assert!(e.to_string().contains("densest packing"), "{e}");
        // Feasible in a square box, not in a long thin one.
        let d = (4.0 * 0.85 / (std::f64::consts::PI * 100.0)).sqrt();
        let e = positions(&vec![d; 100], [1.0, 1.0], &mut rng(1)).unwrap_err();
        assert!(e.to_string().contains("hexagonal lattice"), "{e}");
    }

    #[test]
    fn velocities_have_zero_momentum_and_the_exact_temperature() {
        let b = LeesEdwards {
            size: [1.0, 1.0],
            shear_velocity: 10.0,
        };
        let pos: Vec<Vec2> = (0..1000)
            .map(|i| [0.5, (i as f64 + 0.5) / 1000.0])
            .collect();
        let masses = vec![2.0; 1000];
        let v = velocities(&b, &pos, &masses, 0.3, &mut rng(2));
        let (mut p, mut ke) = ([0.0; 2], 0.0);
        for (v, r) in v.iter().zip(&pos) {
            let c = [v[0] - b.streaming_velocity(r[1]), v[1]];
            p[0] += 2.0 * c[0];
            p[1] += 2.0 * c[1];
            ke += c[0] * c[0] + c[1] * c[1];
        }
        assert!(p[0].abs() < 1e-12 && p[1].abs() < 1e-12, "{p:?}");
        assert!((ke / 1000.0 - 0.3).abs() < 1e-12);
    }
}
