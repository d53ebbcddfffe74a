//! Chute runs: the flow from its start to the end of the profile window, its series, profiles against height and verdict.

use super::budget::Budget;
use super::scene::{BLOCKS, ChuteScene};
use crate::engine::{EngineOptions, EventCounts, Simulation};
use crate::error::{Error, Result};
use crate::io::checkpoint::Checkpoint;
use crate::measure::stats::{Estimate, block_average, linear_fit};
use crate::model::wall::Chute;
use crate::runner::dispatch::Engine;
use crate::scenes::Progress;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// One sample of the whole flow.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChuteSample {
    /// Time (`√(D/g)`).
    pub time: f64,
    /// Mean velocity along the chute, `P_x / N`.
    pub flow_velocity: f64,
    /// Kinetic energy per disk.
    pub kinetic_energy: f64,
    /// Work of gravity per disk since the start.
    pub gravity_work: f64,
    /// Energy dissipated per disk since the start.
    pub dissipated: f64,
    /// Height of the centre of mass.
    pub centre_height: f64,
}

/// Profiles against height over the window: pooled means, errors from the spread of
/// [`BLOCKS`] sub-windows.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HeightProfile {
    /// Bin centres (in `D`, above the bumps' centre line).
    pub y: Vec<f64>,
    /// Solid fraction: the share of the bin's area covered by disks.
    pub solid_fraction: Vec<Estimate>,
    /// Mean velocity along the chute.
    pub velocity_x: Vec<Estimate>,
    /// Mean velocity normal to the base (0 in steady flow).
    pub velocity_y: Vec<Estimate>,
    /// Second moments of the velocity fluctuations `⟨δv_x²⟩`, `⟨δv_y²⟩`, `⟨δv_x δv_y⟩`.
    pub m_xx: Vec<Estimate>,
    /// `⟨δv_y²⟩`.
    pub m_yy: Vec<Estimate>,
    /// `⟨δv_x δv_y⟩`.
    pub m_xy: Vec<Estimate>,
    /// `M_yy / M_xx`.
    pub anisotropy: Vec<Estimate>,
    /// Granular temperature `T = (M_xx + M_yy)/2`.
    pub temperature: Vec<Estimate>,
    /// Rough disks: the mean spin `⟨ω⟩` (in `√(g/D)`); empty for smooth disks.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub spin: Vec<Estimate>,
    /// Rough disks: the rotational temperature `I (⟨ω²⟩ − ⟨ω⟩²)`; empty for smooth disks.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rotational_temperature: Vec<Estimate>,
    /// Kinetic stress `ρ M` (`[xx, xy, yy]`; `ρ` = disks per unit area, unit mass).
    pub kinetic_stress: Vec<[Estimate; 3]>,
    /// Collisional stress: each collision's `r_a J_b` spread over the bins its line of
    /// centres crosses (Irving–Kirkwood), per unit area and time (`[xx, xy, yy]`); a base
    /// contact counts as a collision with a partner at the contact point (the line from there
    /// to the disk's centre), so above the bumps' tops the stress is the whole of it.
    pub collisional_stress: Vec<[Estimate; 3]>,
    /// Disks per unit length whose centre is above height y, averaged over the bin: in
    /// steady flow the total stress (averaged over the bin likewise) carries their weight,
    /// `−P_xy = g sin θ · load` and `P_yy = g cos θ · load`.
    pub load: Vec<f64>,
}

/// A chute run's results in one place (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChuteSummary {
    /// The run itself: scene, completeness, size, time, events, cost, warnings.
    #[serde(flatten)]
    pub run: crate::runner::summary::SummaryCore,
    /// Inclination (rad).
    pub angle: f64,
    /// Disks per unit length.
    pub holdup: f64,
    /// Disk–disk restitution.
    pub restitution: f64,
    /// Profile window.
    pub window: [f64; 2],
    /// `"steady"` (`|dU/dt|` within three errors of 0 over the window), `"accelerating"`,
    /// `"decelerating"`, or `"undetermined"` (too few samples).
    pub verdict: String,
    /// Mean flow velocity over the window.
    pub flow_velocity: Estimate,
    /// Rough disks: the rotational temperature `T_rot = Σ I (ω − ⟨ω⟩)²/N` of all disks over
    /// the window (in `gD`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotational_temperature: Option<Estimate>,
    /// `dU/dt` over the window (linear fit to the blocks' means), with its error.
    pub acceleration: Estimate,
    /// Mean power of gravity per disk over the window.
    pub gravity_power: Estimate,
    /// Mean dissipation rate per disk over the window.
    pub dissipation_rate: Estimate,
    /// `(power − dissipation)/power` over the window (0 in steady flow), error from the blocks.
    pub energy_imbalance: Estimate,
    /// Largest `|K(t) − K(0) − W_g + D|` over the run, relative to `K(0) + W_g` (round-off).
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub energy_residual: f64,
    /// Share of the dissipation at the base.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub base_dissipation_share: f64,
    /// Tangential force of the base over the weight's component along the chute, averaged over the
    /// window (1 in steady flow: the base carries the whole tangential weight).
    pub base_friction_ratio: Estimate,
    /// Mean velocity of the disks touching or next to the base (centres within half a
    /// diameter of contact).
    pub slip_velocity: Estimate,
    /// Height where the solid fraction falls through 0.1 (upper layer), `NaN` if it does not.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub height_at_0_1: f64,
    /// Temperature, velocity and `M_yy/M_xx` at that height (interpolated).
    pub at_0_1: [Estimate; 3],
    /// Decay length of the solid fraction above its maximum (fit of ln ν over 0.01–0.2).
    pub decay_length: Estimate,
    /// Smallest `M_yy/M_xx` over bins with 0.02 < ν < 0.3 above the maximum (`NaN`: none).
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub anisotropy_min: f64,
    /// Largest `M_yy/M_xx` over those bins.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub anisotropy_max: f64,
    /// Results in SI units where the scene names the experiment: `[T (m²/s²), u_x (m/s)]` at
    /// the height above, and the velocity scale `√(gD)` (m/s); absent where ν never falls
    /// through 0.1.
    pub si: Option<[f64; 3]>,
}

/// A chute run's outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct ChuteRunOutput {
    /// The summary.
    pub summary: ChuteSummary,
    /// One row per sample.
    pub series: Vec<ChuteSample>,
    /// Profiles against height over the window.
    pub profile: HeightProfile,
}

/// Runs a chute scene, reporting progress in `√(D/g)`. With a folder `out`, the run writes
/// checkpoints into `out/checkpoints` as `run.checkpoint_every` and `run.checkpoint_minutes`
/// ask and when a stop is requested, its trajectory (if any), and at its end its outputs
/// ([`write()`]: summary, series, profiles, plots), which removes the checkpoints of a
/// complete run.
pub fn run(
    scene: &ChuteScene,
    out: Option<&Path>,
    progress: &mut dyn FnMut(Progress),
) -> Result<ChuteRunOutput> {
    start(scene, out, None, &mut (), progress)
}

/// [`run()`] with `probe` seeing the state after every sample interval and the end of the
/// run (see [`crate::runner::drive::Probe`]).
pub fn run_probed(
    scene: &ChuteScene,
    out: Option<&Path>,
    probe: &mut dyn crate::runner::drive::Probe,
    progress: &mut dyn FnMut(Progress),
) -> Result<ChuteRunOutput> {
    start(scene, out, None, probe, progress)
}

/// Continues a chute run from its checkpoint (see [`crate::io::checkpoint::latest`]) in `out`,
/// as [`run()`] would have gone on; the result equals the uninterrupted run's (wall times
/// aside). `scene` must be the checkpoint's (see [`crate::scenes::spec::check_same`]).
pub fn resume(
    scene: &ChuteScene,
    checkpoint: &Checkpoint,
    out: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<ChuteRunOutput> {
    start(scene, Some(out), Some(checkpoint), &mut (), progress)
}

fn start(
    scene: &ChuteScene,
    out: Option<&Path>,
    resume: Option<&Checkpoint>,
    probe: &mut dyn crate::runner::drive::Probe,
    progress: &mut dyn FnMut(Progress),
) -> Result<ChuteRunOutput> {
    scene.validate()?;
    scene.check_memory()?;
    let lock = crate::runner::drive::begin(&scene.text()?, out, resume)?;
    let mut in_time = crate::scenes::spec::in_time(progress);
    let mut result = run_with(scene, out, resume, probe, &mut in_time)
        .map_err(|e| e.naming_keys(&scene.remedy_keys()))?;
    result.summary.run.close(resume, out, lock.as_ref());
    if let Some(dir) = out {
        let notes = write(&result, dir, true)?;
        result.summary.run.warnings.extend(notes);
        result.summary.run.portable(dir);
    }
    Ok(result)
}

/// Per block, per bin: samples' `[n, Σv_x, Σv_y, Σv_x², Σv_y², Σv_x v_y, area covered,
/// Σ (y − y_bottom)/Δy]` (`n` and the sums over disks whose centre is in the bin; the area
/// over every disk's part in the bin).
type Moments = Vec<Vec<[f64; 8]>>;

/// Area of a disk of diameter 1 centred at 0 below height `z`.
fn area_below(z: f64) -> f64 {
    let z = z.clamp(-0.5, 0.5);
    0.25 * ((2.0 * z).asin() + std::f64::consts::FRAC_PI_2) + z * (0.25 - z * z).sqrt()
}

/// What a chute run carries from one sample to the next besides the engine: what a
/// checkpoint saves (with the engine's own checkpoint). The run draws random numbers only
/// for its initial condition.
#[derive(Serialize, Deserialize)]
struct Driver {
    /// Samples taken.
    sample: usize,
    /// Kinetic energy at the start.
    k0: f64,
    budget: Budget,
    moments: Moments,
    /// Per block: disks next to the base and the sum of their `v_x`.
    slip: [[f64; 2]; BLOCKS],
    block_samples: [usize; BLOCKS],
    block_time: [f64; BLOCKS],
    /// Per block: work of gravity, dissipation, base impulse along x.
    block_energy: [[f64; 3]; BLOCKS],
    series: Vec<ChuteSample>,
    /// Rough disks: per block and bin, disks and the sums of `ω` and `ω²`; empty for smooth
    /// disks.
    spin: Vec<Vec<[f64; 3]>>,
    /// Rough disks: `T_rot` of every sample in the window.
    rotational: Vec<f64>,
    /// Largest relative energy-budget residual so far.
    residual: f64,
    book: crate::runner::drive::Bookkeeping,
}

fn run_with(
    scene: &ChuteScene,
    out: Option<&Path>,
    resume: Option<&Checkpoint>,
    probe: &mut dyn crate::runner::drive::Probe,
    progress: &mut dyn FnMut(f64, f64),
) -> Result<ChuteRunOutput> {
    let start = Instant::now();
    let boundary = scene.boundary();
    let n = scene.n_particles();
    let (bin, lx) = (scene.run.bin, scene.chute.length);
    let bins = (scene.profile_height() / bin).ceil() as usize;
    let dt = scene.run.sample_interval;
    let samples = (scene.run.duration / dt).round() as usize;
    let [w0, w1] = scene.run.profile_window;
    let build = || {
        let species = scene.species();
        let mut particles = crate::model::init::particles(
            &boundary,
            &species,
            &[n],
            scene.run.temperature,
            scene.run.seed,
        )?;
        for p in &mut particles {
            p.velocity[0] += scene.run.initial_flow;
        }
        let options = EngineOptions {
            cell_size: Some(scene.cell_size()),
            reorder: scene.engine.reorder,
            ..EngineOptions::default()
        };
        let momentum = particles.iter().fold([0.0; 2], |p, q| {
            [p[0] + q.velocity[0], p[1] + q.velocity[1]]
        });
        let mut sim =
            Simulation::with_calendar(boundary, scene.law(), &species, &particles, options)?;
        let rule = scene.roughness();
        if !rule.is_smooth() {
            let q = [scene.inertia()];
            let w = crate::model::init::spins(
                &particles,
                &species,
                &q,
                scene.run.temperature,
                scene.run.seed,
            );
            sim.set_roughness(rule, &q, Some(&w))?;
        }
        let st = Driver {
            sample: 0,
            // Translational and rotational.
            k0: kinetic(&particles) + sim.rotational_energy(),
            budget: Budget::new(boundary.gravity, momentum, n, bin, bins, BLOCKS),
            moments: vec![vec![[0.0; 8]; bins]; BLOCKS],
            slip: [[0.0; 2]; BLOCKS],
            block_samples: [0; BLOCKS],
            block_time: [0.0; BLOCKS],
            block_energy: [[0.0; 3]; BLOCKS],
            series: Vec::with_capacity(samples),
            spin: if rule.is_smooth() {
                Vec::new()
            } else {
                vec![vec![[0.0; 3]; bins]; BLOCKS]
            },
            rotational: Vec::new(),
            residual: 0.0,
            book: Default::default(),
        };
        Ok((sim, st))
    };
    let (mut sim, st, _): (Engine<Chute>, Driver, bool) =
        crate::runner::drive::restore_or_build(resume, &scene.engine, build)?;
    let mut stages = Stages {
        st,
        plan: Plan {
            n,
            bin,
            bins,
            dt,
            samples,
            duration: scene.run.duration,
            window: [w0, w1],
            first_layer: scene.base_reach() + 0.5,
            size: boundary.size,
        },
        progress,
    };
    let outputs = crate::runner::drive::Outputs {
        dir: out,
        scene: scene.text()?,
        schedule: scene.checkpoint_schedule(),
        output: &scene.output,
        diameters: &[1.0],
    };
    let ending = crate::runner::drive::drive(&mut sim, &mut stages, outputs, probe, start)?;
    let st = stages.st;
    let wall_seconds = st.book.wall_before + start.elapsed().as_secs_f64();
    let mut profile = profiles(
        &st.moments,
        &st.budget.collisional,
        &st.block_samples,
        &st.block_time,
        bin,
        lx,
    );
    if !st.spin.is_empty() {
        spin_profiles(
            &mut profile,
            &st.spin,
            scene.species()[0].moment_of_inertia(scene.inertia()),
        );
    }
    let events = sim.counts();
    let mut summary = summarize(
        scene,
        &st.series,
        &profile,
        Blocks {
            samples: &st.block_samples,
            time: &st.block_time,
            energy: &st.block_energy,
            slip: &st.slip,
        },
    );
    summary.run.time = st.series.last().map_or(0.0, |s| s.time);
    if !st.spin.is_empty() {
        summary.rotational_temperature = Some(block_average(&st.rotational));
    }
    summary.energy_residual = st.residual;
    summary.base_dissipation_share = st.budget.dissipated_base / st.budget.dissipated;
    summary.run.events = events;
    summary.run.wall_seconds = wall_seconds;
    summary.run.slowest_progress = sim.slowest_progress();
    summary.run.collisions_per_second = events.collision as f64 / wall_seconds;
    summary.run.events_per_collision =
        (events.total() - events.collision) as f64 / events.collision.max(1) as f64;
    summary.run.complete = ending.complete();
    summary.run.stopped = ending.stopped();
    if !ending.complete() {
        summary
            .run
            .warnings
            .push("stopped early: the summary covers the samples taken".into());
    }
    Ok(ChuteRunOutput {
        summary,
        series: st.series,
        profile,
    })
}

/// A chute run's sampling and profile bins.
struct Plan {
    n: usize,
    /// Profile bin height and count.
    bin: f64,
    bins: usize,
    /// Sample interval, number of samples, run length and profile window (√(D/g)).
    dt: f64,
    samples: usize,
    duration: f64,
    window: [f64; 2],
    /// Height below which a disk counts as next to the base (slip velocity).
    first_layer: f64,
    size: [f64; 2],
}

/// A chute run in the run loop: stretches of one sample interval in time.
struct Stages<'a> {
    st: Driver,
    plan: Plan,
    progress: &'a mut dyn FnMut(f64, f64),
}

impl crate::runner::drive::Stages<Chute> for Stages<'_> {
    fn clock(&self, _: &Engine<Chute>) -> f64 {
        self.st.sample as f64 * self.plan.dt
    }

    fn finished(&self) -> bool {
        self.st.sample >= self.plan.samples
    }

    type State = Driver;

    fn state(&self) -> &Driver {
        &self.st
    }

    fn bookkeeping(&mut self) -> &mut crate::runner::drive::Bookkeeping {
        &mut self.st.book
    }

    fn frame(&self, sim: &Engine<Chute>) -> crate::runner::drive::Sample {
        let t = self.st.sample as f64 * self.plan.dt;
        crate::runner::drive::Sample::periodic_in_x(
            sim.particles_at(t),
            sim.spins(),
            self.plan.size,
            t,
            ("t", t),
        )
    }

    fn step(&mut self, sim: &mut Engine<Chute>) -> Result<crate::runner::drive::Step> {
        let (st, plan) = (&mut self.st, &self.plan);
        let (n, bin, bins, dt, first_layer) =
            (plan.n, plan.bin, plan.bins, plan.dt, plan.first_layer);
        let [w0, w1] = plan.window;
        let k = st.sample + 1;
        let t = k as f64 * dt;
        // The window's blocks: the interval (t − dt, t] belongs to the block of its middle.
        st.budget.block = block_of(t - 0.5 * dt, w0, w1);
        let budget = &mut st.budget;
        let before = (
            budget.gravity_work(),
            budget.dissipated,
            budget.base_impulse[0],
        );
        if !crate::runner::stop::within_budget(sim.run_until(t, &mut *budget))? {
            return Ok(crate::runner::drive::Step::Budget);
        }
        st.sample = k;
        budget.advance_to(t);
        let parts = sim.particles_at(t);
        let kin = kinetic(&parts);
        let (w, d) = (budget.gravity_work(), budget.dissipated);
        // Rough disks: the budget's kinetic energy includes the spins'.
        let total = kin + sim.rotational_energy();
        st.residual = st
            .residual
            .max((total - st.k0 - w + d).abs() / (st.k0 + w.abs()));
        let (sum_vx, sum_y) = parts.iter().fold((0.0, 0.0), |(a, b), p| {
            (a + p.velocity[0], b + p.position[1])
        });
        st.series.push(ChuteSample {
            time: t,
            flow_velocity: sum_vx / n as f64,
            kinetic_energy: kin / n as f64,
            gravity_work: w / n as f64,
            dissipated: d / n as f64,
            centre_height: sum_y / n as f64,
        });
        let spins = sim.spins();
        if let (Some(b), Some(omega)) = (budget.block, &spins) {
            st.rotational
                .push(sim.rotational_temperature().unwrap_or(f64::NAN));
            for (p, &w) in parts.iter().zip(omega) {
                let j = (p.position[1] / bin).floor();
                if j >= 0.0 && (j as usize) < bins {
                    let acc = &mut st.spin[b][j as usize];
                    acc[0] += 1.0;
                    acc[1] += w;
                    acc[2] += w * w;
                }
            }
        }
        if let Some(b) = budget.block {
            st.block_samples[b] += 1;
            st.block_time[b] += dt;
            st.block_energy[b][0] += w - before.0;
            st.block_energy[b][1] += d - before.1;
            st.block_energy[b][2] += budget.base_impulse[0] - before.2;
            for p in &parts {
                let [vx, vy] = p.velocity;
                if p.position[1] < first_layer {
                    st.slip[b][0] += 1.0;
                    st.slip[b][1] += vx;
                }
                let y = p.position[1];
                let j = (y / bin).floor();
                if j >= 0.0 && (j as usize) < bins {
                    let m = &mut st.moments[b][j as usize];
                    m[0] += 1.0;
                    m[1] += vx;
                    m[2] += vy;
                    m[3] += vx * vx;
                    m[4] += vy * vy;
                    m[5] += vx * vy;
                    m[7] += y / bin - j;
                }
                // The disk's area, bin by bin.
                let lo = ((y - 0.5) / bin).floor().max(0.0) as usize;
                let hi = (((y + 0.5) / bin).floor().max(0.0) as usize).min(bins.saturating_sub(1));
                for k in lo..=hi.min(bins.saturating_sub(1)) {
                    let (a, z) = (k as f64 * bin - y, (k + 1) as f64 * bin - y);
                    st.moments[b][k][6] += area_below(z) - area_below(a);
                }
            }
        }
        (self.progress)(t, plan.duration);
        Ok(crate::runner::drive::Step::Stretch)
    }
}

fn kinetic(parts: &[crate::model::particle::Particle]) -> f64 {
    parts
        .iter()
        .map(|p| 0.5 * (p.velocity[0] * p.velocity[0] + p.velocity[1] * p.velocity[1]))
        .sum()
}

/// `mean ± spread/√B` of per-block values around a pooled mean (blocks without data left out).
fn spread(pooled: f64, blocks: &[f64]) -> Estimate {
    let v: Vec<f64> = blocks.iter().copied().filter(|x| x.is_finite()).collect();
    let m = v.len();
    let stderr = if m >= 2 {
        let mu = v.iter().sum::<f64>() / m as f64;
        (v.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / ((m - 1) * m) as f64).sqrt()
    } else {
        f64::NAN
    };
    Estimate {
        mean: pooled,
        stderr,
        block_size: 1,
        blocks: m,
        converged: m == BLOCKS,
    }
}

fn profiles(
    moments: &Moments,
    collisional: &[Vec<[f64; 3]>],
    samples: &[usize; BLOCKS],
    time: &[f64; BLOCKS],
    bin: f64,
    lx: f64,
) -> HeightProfile {
    let bins = moments.first().map_or(0, |m| m.len());
    let area = lx * bin;
    // Per-bin quantities from moment sums `m` over `s` samples and collision sums `c` over `tau`.
    let values = |m: &[f64; 8], c: &[f64; 3], s: f64, tau: f64| -> [f64; 13] {
        let nbar = m[0] / s;
        let (ux, uy) = (m[1] / m[0], m[2] / m[0]);
        let mxx = m[3] / m[0] - ux * ux;
        let myy = m[4] / m[0] - uy * uy;
        let mxy = m[5] / m[0] - ux * uy;
        let rho = nbar / area;
        [
            m[6] / (s * area),
            ux,
            uy,
            mxx,
            myy,
            mxy,
            myy / mxx,
            0.5 * (mxx + myy),
            rho * mxx,
            rho * mxy,
            rho * myy,
            c[0] / (area * tau),
            c[1] / (area * tau),
        ]
        .into_iter()
        .enumerate()
        // Velocities and moments need disk centres in the bin; the covered area and the
        // collisional stress do not.
        .map(|(k, x)| {
            if m[0] > 0.0 || matches!(k, 0 | 11 | 12) {
                x
            } else {
                f64::NAN
            }
        })
        .collect::<Vec<f64>>()
        .try_into()
        .expect("13 values")
    };
    let yy = |c: &[f64; 3], tau: f64| c[2] / (area * tau);
    let mut p = HeightProfile::default();
    let total_s: f64 = samples.iter().sum::<usize>() as f64;
    let total_t: f64 = time.iter().sum();
    for j in 0..bins {
        let mut pooled_m = [0.0; 8];
        let mut pooled_c = [0.0; 3];
        for b in 0..BLOCKS {
            for k in 0..8 {
                pooled_m[k] += moments[b][j][k];
            }
            for k in 0..3 {
                pooled_c[k] += collisional[b][j][k];
            }
        }
        let pooled = values(&pooled_m, &pooled_c, total_s, total_t);
        let per_block: Vec<[f64; 13]> = (0..BLOCKS)
            .filter(|&b| samples[b] > 0)
            .map(|b| {
                values(
                    &moments[b][j],
                    &collisional[b][j],
                    samples[b] as f64,
                    time[b],
                )
            })
            .collect();
        let est = |k: usize| {
            let v: Vec<f64> = per_block.iter().map(|x| x[k]).collect();
            spread(pooled[k], &v)
        };
        let yy_block: Vec<f64> = (0..BLOCKS)
            .filter(|&b| samples[b] > 0)
            .map(|b| yy(&collisional[b][j], time[b]))
            .collect();
        p.y.push((j as f64 + 0.5) * bin);
        p.solid_fraction.push(est(0));
        p.velocity_x.push(est(1));
        p.velocity_y.push(est(2));
        p.m_xx.push(est(3));
        p.m_yy.push(est(4));
        p.m_xy.push(est(5));
        p.anisotropy.push(est(6));
        p.temperature.push(est(7));
        p.kinetic_stress.push([est(8), est(9), est(10)]);
        p.collisional_stress
            .push([est(11), est(12), spread(yy(&pooled_c, total_t), &yy_block)]);
    }
    // Pooled centres per unit length, summed from the top; a centre inside the bin at
    // fraction f of its height is above the fraction f of the bin's planes.
    let total_s = total_s.max(1.0);
    let pooled =
        |j: usize, k: usize| (0..BLOCKS).map(|b| moments[b][j][k]).sum::<f64>() / (total_s * lx);
    let mut above = 0.0;
    p.load = vec![0.0; bins];
    for j in (0..bins).rev() {
        p.load[j] = above + pooled(j, 7);
        above += pooled(j, 0);
    }
    p
}

/// Adds the spin profiles of rough disks (moment of inertia `moment`) from per-block,
/// per-bin sums `[disks, Σ ω, Σ ω²]`, with block errors as the other profiles have.
fn spin_profiles(p: &mut HeightProfile, spin: &[Vec<[f64; 3]>], moment: f64) {
    let bins = spin.first().map_or(0, Vec::len);
    let values = |a: &[f64; 3]| {
        let w = a[1] / a[0];
        [w, moment * (a[2] / a[0] - w * w)]
    };
    for j in 0..bins {
        let mut pooled = [0.0; 3];
        for block in spin {
            for k in 0..3 {
                pooled[k] += block[j][k];
            }
        }
        let per_block: Vec<[f64; 2]> = spin
            .iter()
            .filter(|b| b[j][0] > 0.0)
            .map(|b| values(&b[j]))
            .collect();
        let whole = values(&pooled);
        let est = |k: usize| {
            let v: Vec<f64> = per_block.iter().map(|x| x[k]).collect();
            spread(whole[k], &v)
        };
        p.spin.push(est(0));
        p.rotational_temperature.push(est(1));
    }
}

struct Blocks<'a> {
    samples: &'a [usize; BLOCKS],
    time: &'a [f64; BLOCKS],
    energy: &'a [[f64; 3]; BLOCKS],
    slip: &'a [[f64; 2]; BLOCKS],
}

fn summarize(
    scene: &ChuteScene,
    series: &[ChuteSample],
    profile: &HeightProfile,
    blocks: Blocks,
) -> ChuteSummary {
    let n = scene.n_particles() as f64;
    let [w0, w1] = scene.run.profile_window;
    let mut warnings = Vec::new();
    let window: Vec<&ChuteSample> = series
        .iter()
        .filter(|s| s.time > w0 && s.time <= w1)
        .collect();
    let u: Vec<f64> = window.iter().map(|s| s.flow_velocity).collect();
    let flow_velocity = if u.is_empty() {
        nan_estimate()
    } else {
        block_average(&u)
    };
    // Acceleration: a line through the blocks' mean velocities.
    let used: Vec<usize> = (0..BLOCKS).filter(|&b| blocks.samples[b] > 0).collect();
    let mut bt = Vec::new();
    let mut bu = Vec::new();
    for &b in &used {
        let rows: Vec<&&ChuteSample> = window
            .iter()
            .filter(|s| block_of(s.time - 0.5 * scene.run.sample_interval, w0, w1) == Some(b))
            .collect();
        if !rows.is_empty() {
            bt.push(rows.iter().map(|s| s.time).sum::<f64>() / rows.len() as f64);
            bu.push(rows.iter().map(|s| s.flow_velocity).sum::<f64>() / rows.len() as f64);
        }
    }
    let acceleration = if bt.len() >= 3 {
        let (slope, _, cov, _) = linear_fit(&bt, &bu, None);
        Estimate {
            mean: slope,
            stderr: cov[0][0].sqrt(),
            block_size: 1,
            blocks: bt.len(),
            converged: bt.len() == BLOCKS,
        }
    } else {
        nan_estimate()
    };
    let span = w1 - w0;
    let verdict = if acceleration.mean.is_nan() {
        "undetermined"
    } else if acceleration.mean.abs() <= 3.0 * acceleration.stderr {
        "steady"
    } else if acceleration.mean > 0.0 {
        "accelerating"
    } else {
        "decelerating"
    };
    if verdict == "undetermined" {
        warnings.push("too few samples in the window to tell whether the flow is steady".into());
    } else if verdict != "steady" {
        warnings.push(format!(
            "the flow is {verdict} over the window: dU/dt = {:.3e} ± {:.1e} (U changes by {:.1}% over it); the profiles are not of a steady state",
            acceleration.mean,
            acceleration.stderr,
            100.0 * acceleration.mean * span / flow_velocity.mean.abs().max(1e-300)
        ));
    }
    let per_block = |k: usize| -> Vec<f64> {
        used.iter()
            .map(|&b| blocks.energy[b][k] / (n * blocks.time[b]))
            .collect()
    };
    let total_t: f64 = used.iter().map(|&b| blocks.time[b]).sum();
    let pooled = |k: usize| used.iter().map(|&b| blocks.energy[b][k]).sum::<f64>() / (n * total_t);
    let gravity_power = spread(pooled(0), &per_block(0));
    let dissipation_rate = spread(pooled(1), &per_block(1));
    let imbalance_blocks: Vec<f64> = used
        .iter()
        .map(|&b| (blocks.energy[b][0] - blocks.energy[b][1]) / blocks.energy[b][0])
        .collect();
    let energy_imbalance = spread(1.0 - pooled(1) / pooled(0), &imbalance_blocks);
    let g_x = scene.chute.angle.sin();
    let friction_blocks: Vec<f64> = per_block(2).iter().map(|f| -f / g_x).collect();
    let base_friction_ratio = spread(-pooled(2) / g_x, &friction_blocks);
    let slip_blocks: Vec<f64> = used
        .iter()
        .map(|&b| blocks.slip[b][1] / blocks.slip[b][0])
        .collect();
    let slip_pooled = used.iter().map(|&b| blocks.slip[b][1]).sum::<f64>()
        / used.iter().map(|&b| blocks.slip[b][0]).sum::<f64>();
    let slip_velocity = spread(slip_pooled, &slip_blocks);
    // The upper layer: above the solid fraction's maximum.
    let nu: Vec<f64> = profile.solid_fraction.iter().map(|e| e.mean).collect();
    let top = nu
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(j, _)| j);
    let mut height_at_0_1 = f64::NAN;
    let mut at_0_1 = [nan_estimate(), nan_estimate(), nan_estimate()];
    for j in top..nu.len().saturating_sub(1) {
        if nu[j] >= 0.1 && nu[j + 1] < 0.1 {
            let f = (nu[j] - 0.1) / (nu[j] - nu[j + 1]);
            height_at_0_1 = profile.y[j] + f * (profile.y[j + 1] - profile.y[j]);
            let lerp = |v: &[Estimate]| Estimate {
                mean: v[j].mean + f * (v[j + 1].mean - v[j].mean),
                stderr: v[j].stderr.max(v[j + 1].stderr),
                ..v[j]
            };
            at_0_1 = [
                lerp(&profile.temperature),
                lerp(&profile.velocity_x),
                lerp(&profile.anisotropy),
            ];
            break;
        }
    }
    let (mut fy, mut fl, mut fs) = (Vec::new(), Vec::new(), Vec::new());
    let mut range = [f64::INFINITY, f64::NEG_INFINITY];
    for (j, &v) in nu.iter().enumerate().skip(top) {
        let e = &profile.solid_fraction[j];
        if v > 0.01 && v < 0.2 && e.stderr > 0.0 {
            fy.push(profile.y[j]);
            fl.push(v.ln());
            fs.push(e.stderr / v);
        }
        let a = profile.anisotropy[j].mean;
        if v > 0.02 && v < 0.3 && a.is_finite() {
            range = [range[0].min(a), range[1].max(a)];
        }
    }
    let decay_length = if fy.len() >= 3 {
        let (slope, _, cov, _) = linear_fit(&fy, &fl, Some(&fs));
        Estimate {
            mean: -1.0 / slope,
            stderr: cov[0][0].sqrt() / (slope * slope),
            block_size: 1,
            blocks: fy.len(),
            converged: true,
        }
    } else {
        nan_estimate()
    };
    let si = scene
        .experiment
        .map(|x| {
            let v = (x.gravity * x.diameter_m).sqrt();
            [at_0_1[0].mean * v * v, at_0_1[1].mean * v, v]
        })
        .filter(|v| v.iter().all(|x| x.is_finite()));
    ChuteSummary {
        run: crate::runner::summary::SummaryCore {
            scene: scene.name.clone(),
            n_particles: scene.n_particles(),
            time: 0.0,
            events: EventCounts::default(),
            collisions_per_second: 0.0,
            events_per_collision: 0.0,
            wall_seconds: 0.0,
            slowest_progress: f64::NAN,
            complete: true,
            stopped: None,
            warnings,
        },
        angle: scene.chute.angle,
        holdup: scene.chute.holdup,
        restitution: scene.chute.restitution,
        window: [w0, w1],
        verdict: verdict.into(),
        flow_velocity,
        rotational_temperature: None,
        acceleration,
        gravity_power,
        dissipation_rate,
        energy_imbalance,
        energy_residual: 0.0,
        base_dissipation_share: 0.0,
        base_friction_ratio,
        slip_velocity,
        height_at_0_1,
        at_0_1,
        decay_length,
        anisotropy_min: if range[0].is_finite() {
            range[0]
        } else {
            f64::NAN
        },
        anisotropy_max: if range[1].is_finite() {
            range[1]
        } else {
            f64::NAN
        },
        si,
    }
}

fn block_of(t: f64, w0: f64, w1: f64) -> Option<usize> {
    (t > w0 && t < w1).then(|| (((t - w0) / (w1 - w0) * BLOCKS as f64) as usize).min(BLOCKS - 1))
}

fn nan_estimate() -> Estimate {
    Estimate {
        mean: f64::NAN,
        stderr: f64::NAN,
        block_size: 0,
        blocks: 0,
        converged: false,
    }
}

/// Writes `summary.json`, `series.csv`, `profile.csv` and (with `plots`) `profile.png` and
/// `series.png` into `dir`; returns the plot notes.
pub fn write(out: &ChuteRunOutput, dir: &Path, plots: bool) -> Result<Vec<String>> {
    use std::fmt::Write as _;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut s =
        String::from("time,flow_velocity,kinetic_energy,gravity_work,dissipated,centre_height\n");
    for r in &out.series {
        // Writing to a String cannot fail.
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            r.time,
            r.flow_velocity,
            r.kinetic_energy,
            r.gravity_work,
            r.dissipated,
            r.centre_height
        );
    }
    crate::io::write_atomic(&dir.join("series.csv"), s.as_bytes())?;
    let p = &out.profile;
    let mut s = String::from("y");
    let names = [
        "solid_fraction",
        "velocity_x",
        "velocity_y",
        "m_xx",
        "m_yy",
        "m_xy",
        "anisotropy",
        "temperature",
        "kinetic_xx",
        "kinetic_xy",
        "kinetic_yy",
        "collisional_xx",
        "collisional_xy",
        "collisional_yy",
    ];
    let names_end = ",load";
    for name in names {
        let _ = write!(s, ",{name},{name}_err");
    }
    s.push_str(names_end);
    let rough = !p.spin.is_empty();
    if rough {
        s.push_str(",spin,spin_err,rotational_temperature,rotational_temperature_err");
    }
    s.push('\n');
    for j in 0..p.y.len() {
        let cols = [
            &p.solid_fraction[j],
            &p.velocity_x[j],
            &p.velocity_y[j],
            &p.m_xx[j],
            &p.m_yy[j],
            &p.m_xy[j],
            &p.anisotropy[j],
            &p.temperature[j],
            &p.kinetic_stress[j][0],
            &p.kinetic_stress[j][1],
            &p.kinetic_stress[j][2],
            &p.collisional_stress[j][0],
            &p.collisional_stress[j][1],
            &p.collisional_stress[j][2],
        ];
        let _ = write!(s, "{}", p.y[j]);
        for c in cols {
            let _ = write!(s, ",{},{}", c.mean, c.stderr);
        }
        let _ = write!(s, ",{}", p.load[j]);
        if rough {
            for c in [&p.spin[j], &p.rotational_temperature[j]] {
                let _ = write!(s, ",{},{}", c.mean, c.stderr);
            }
        }
        s.push('\n');
    }
    crate::io::write_atomic(&dir.join("profile.csv"), s.as_bytes())?;
    let mut notes = Vec::new();
    if plots {
        use crate::io::plot::{Series, lines};
        // Up to a little above the highest bin the disks reach.
        let reach = p
            .solid_fraction
            .iter()
            .rposition(|e| e.mean > 1e-3)
            .map_or(p.y.len(), |j| (j + 5).min(p.y.len()));
        let flip = |v: &[Estimate]| -> Series {
            Series::points(
                "",
                v.iter()
                    .zip(&p.y)
                    .take(reach)
                    .map(|(e, y)| (*y, e.mean))
                    .collect(),
                Some(v.iter().take(reach).map(|e| e.stderr).collect()),
            )
        };
        let named = |name: &str, v: &[Estimate]| Series {
            name: name.into(),
            ..flip(v)
        };
        notes.extend(lines(
            &dir.join("profile.png"),
            &format!("{}: profiles against height", out.summary.run.scene),
            "y / D",
            "ν, u_x/√(gD), T/(gD), M_yy/M_xx",
            &[
                named("solid fraction ν", &p.solid_fraction),
                named("u_x", &p.velocity_x),
                named("T", &p.temperature),
                named("M_yy/M_xx", &p.anisotropy),
            ],
        )?);
        notes.extend(lines(
            &dir.join("series.png"),
            &format!("{}: the whole flow", out.summary.run.scene),
            "t / √(D/g)",
            "per disk",
            &[
                Series::line(
                    "flow velocity U",
                    out.series
                        .iter()
                        .map(|r| (r.time, r.flow_velocity))
                        .collect(),
                ),
                Series::line(
                    "kinetic energy",
                    out.series
                        .iter()
                        .map(|r| (r.time, r.kinetic_energy))
                        .collect(),
                ),
                Series::line(
                    "centre height",
                    out.series
                        .iter()
                        .map(|r| (r.time, r.centre_height))
                        .collect(),
                ),
            ],
        )?);
    }
    let mut summary = out.summary.clone();
    summary.run.warnings.extend(notes.iter().cloned());
    summary.run.portable(dir);
    let json = serde_json::to_string_pretty(&summary).expect("plain data serializes");
    crate::io::write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    // A complete run needs its checkpoints no more.
    if summary.run.complete {
        crate::io::checkpoint::clear_folder(dir)?;
    }
    Ok(notes)
}
