//! Chute runs: the flow from its start to the end of the profile window, its series, profiles against height and verdict.

use super::budget::Budget;
use super::output::write;
use super::profiles::Moments;
use super::profiles::{kinetic, profiles, spin_profiles};
use super::scene::{BLOCKS, ChuteScene};
use super::summary::{ChuteRunOutput, ChuteSample};
use super::verdict::{Blocks, block_of, summarize};
use crate::engine::{EngineOptions, Simulation};
use crate::error::Result;
use crate::io::checkpoint::Checkpoint;
use crate::measure::stats::block_average;
use crate::model::wall::Chute;
use crate::runner::dispatch::Engine;
use crate::scenes::Progress;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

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
    /// Per block: work of gravity, dissipation, base impulse along x, plates' impulse along x.
    block_energy: [[f64; 4]; BLOCKS],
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

/// Mixed into the run's seed for the sidewalls' random contacts.
const PLATE_STREAM: u64 = 0x706c_6174_6573;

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
        // The plates' own stream, apart from the one that placed the disks.
        sim.set_plate_kicks(scene.plate_kicks(), scene.run.seed ^ PLATE_STREAM)?;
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
            moments: vec![vec![[0.0; 10]; bins]; BLOCKS],
            slip: [[0.0; 2]; BLOCKS],
            block_samples: [0; BLOCKS],
            block_time: [0.0; BLOCKS],
            block_energy: [[0.0; 4]; BLOCKS],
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
    // A scene setting, not engine state: set on a restored engine too.
    sim.set_plate_friction(scene.plate_friction())?;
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
        &st.budget.sources,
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
    if scene.chute.sidewalls.is_some() {
        summary.plate_dissipation_share = Some(st.budget.dissipated_plates / st.budget.dissipated);
    }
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
    let (block, theory) = super::moments::beside(
        &profile,
        scene.chute.angle,
        scene.chute.restitution,
        [
            scene.plate_friction(),
            scene.plate_kicks().map_or(0.0, |k| k.retardation),
        ],
        summary.height_at_0_1,
    );
    let clock = Instant::now();
    let closure = super::moments::closure_model(&profile, scene.chute.restitution);
    let mut block = block;
    block.closure = super::moments::closure_points(&profile, &closure);
    block.wall_seconds += clock.elapsed().as_secs_f64();
    summary.moments = Some(block);
    Ok(ChuteRunOutput {
        summary,
        series: st.series,
        profile,
        theory,
        closure,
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
            budget.plate_impulse[0],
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
            st.block_energy[b][3] += budget.plate_impulse[0] - before.3;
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
                    m[8] += vy * vx * vx;
                    m[9] += vy * vy * vy;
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
