//! Running a scene: initial condition, elastic phase, transient, sampling, summary.

use crate::engine::calendar::Calendar;
use crate::engine::observer::Virial;
use crate::engine::{EngineOptions, Simulation};
use crate::error::{RemedyKeys, Result};
use crate::io::{npy, plot};
use crate::measure::stats::{Estimate, block_average};
use crate::measure::{CollisionStats, Fields};
use crate::model::boundary::{Boundary, Periodic};
use crate::model::law::{AnyLaw, CollisionLaw};
use crate::model::spin::Roughness;
use crate::runner::dispatch::Engine;
use crate::scenes::periodic::{BoundaryKind, PeriodicScene};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

use crate::runner::stop::within_budget;
use crate::scenes::Progress;

/// Wall time spent in each phase, seconds.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct PhaseSeconds {
    /// Building the initial condition and the engine.
    pub setup: f64,
    /// Elastic phase.
    pub elastic: f64,
    /// Transient at the scene's restitution.
    pub transient: f64,
    /// Sampling phase.
    pub sampling: f64,
}

/// Everything a run reports; written as `summary.json` (and read back by resumed sweeps).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PeriodicSummary {
    /// The run itself: scene, completeness, size, time, events, cost, warnings.
    #[serde(flatten)]
    pub run: crate::runner::summary::SummaryCore,
    /// Area fraction.
    pub area_fraction: f64,
    /// Disk diameters per species.
    pub diameters: Vec<f64>,
    /// Box size.
    #[serde(rename = "box")]
    pub box_size: [f64; 2],
    /// Restitution of the inelastic phases.
    pub restitution: f64,
    /// Shear rate `γ = U/Ly` (0 if unsheared).
    pub shear_rate: f64,
    /// Collisions executed in all phases.
    pub collisions: u64,
    /// `2 × collisions / N`.
    pub collisions_per_particle: f64,
    /// Wall time by phase.
    pub phase_seconds: PhaseSeconds,
    /// Samples taken.
    pub samples: usize,
    /// Particle temperature `T = Σ m|v − u(y)|²/(2N)` over the sampling phase.
    pub temperature: Estimate,
    /// Rough disks: the rotational temperature `T_rot = Σ I (ω − ⟨ω⟩)²/N` over the sampling
    /// phase (one rotational degree of freedom per disk, so equipartition is `T_rot = T`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotational_temperature: Option<Estimate>,
    /// Rough disks: the mean angular velocity `⟨ω⟩` over the sampling phase (`−γ/2`, half
    /// the vorticity, if the spins follow the shear).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_spin: Option<Estimate>,
    /// Flatness `⟨|c|⁴⟩/⟨|c|²⟩²` (2 for a 2D Maxwellian).
    pub flatness: Estimate,
    /// Pressure `p = (N T + Σ σ J / (2Δt)) / A` (kinetic plus collisional, half trace).
    pub pressure: Estimate,
    /// Compressibility factor `Z = p A / (N T)`.
    pub compressibility: Estimate,
    /// Collisions per particle per unit time in the sampling phase.
    pub collision_frequency: Estimate,
    /// Total peculiar momentum `Σ m (v − u(y))` at the end.
    pub total_momentum: [f64; 2],
    /// Total peculiar kinetic energy `Σ ½ m |v − u(y)|²` at the end.
    pub kinetic_energy: f64,
    /// Rough disks: the rotational kinetic energy `Σ ½ I ω²` at the end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotational_energy: Option<f64>,
    /// Engine memory, bytes per particle.
    pub bytes_per_particle: f64,
    /// Stresses, `T_cell` and the energy balance, when the scene has a `[measure]` table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured: Option<Measured>,
}

/// Runs a scene to the end, reporting progress. With `out`, `summary.json` and the
/// measurements of the scene's `[measure]` table (snapshots, fields, profiles, plots) are
/// written there, and checkpoints into `out/checkpoints` as `run.checkpoint_every` and
/// `run.checkpoint_minutes` ask and when a stop is requested ([`crate::runner::stop::request_stop`]); a run that
/// completes removes its checkpoints.
pub fn run(
    scene: &PeriodicScene,
    out: Option<&Path>,
    progress: &mut dyn FnMut(Progress),
) -> Result<PeriodicSummary> {
    start(scene, out, None, &mut (), progress)
}

/// [`run`] with `probe` seeing the state after every stretch — every sample interval, in the
/// elastic and transient phases too ([`crate::runner::drive::Sample::progress`] says where) — and the
/// end of the run.
pub fn run_probed(
    scene: &PeriodicScene,
    out: Option<&Path>,
    probe: &mut dyn crate::runner::drive::Probe,
    progress: &mut dyn FnMut(Progress),
) -> Result<PeriodicSummary> {
    start(scene, out, None, probe, progress)
}

/// Continues the run whose checkpoint is `checkpoint` (see [`crate::io::checkpoint::latest`])
/// in `out`, to the summary and outputs the uninterrupted run would have written (wall
/// times and `bytes_per_particle` aside). `scene` must be the checkpoint's scene (the keys
/// [`crate::scenes::spec::check_same`] lets change aside); the error names every key that
/// differs.
pub fn resume(
    scene: &PeriodicScene,
    checkpoint: &crate::io::checkpoint::Checkpoint,
    out: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<PeriodicSummary> {
    start(scene, Some(out), Some(checkpoint), &mut (), progress)
}

fn start(
    scene: &PeriodicScene,
    out: Option<&Path>,
    resume: Option<&crate::io::checkpoint::Checkpoint>,
    probe: &mut dyn crate::runner::drive::Probe,
    progress: &mut dyn FnMut(Progress),
) -> Result<PeriodicSummary> {
    scene.validate()?;
    scene.check_memory()?;
    let lock = crate::runner::drive::begin(&scene.text()?, out, resume)?;
    let [lx, ly] = scene.system.box_size;
    let ctx = Context {
        scene,
        out,
        resume,
        probe,
        progress,
    };
    let mut summary = match scene.boundary.kind {
        BoundaryKind::Periodic => run_typed(ctx, Periodic { size: [lx, ly] }),
        BoundaryKind::LeesEdwards => run_typed(ctx, scene.lees_edwards()),
    }
    .map_err(|e| e.naming_keys(&REMEDY_KEYS))?;
    summary.run.close(resume, out, lock.as_ref());
    if let Some(dir) = out {
        // Plain structs with string keys (NaN becomes null): cannot fail.
        let json = serde_json::to_string_pretty(&summary).expect("summary serializes");
        crate::io::write_atomic(&dir.join("summary.json"), json.as_bytes())?;
        // A complete run needs its checkpoints no more; an incomplete one keeps them for
        // `--resume`.
        if summary.run.complete {
            crate::io::checkpoint::clear_folder(dir)?;
        }
    }
    Ok(summary)
}

/// The keys of a periodic or Lees–Edwards scene that collapse and stall advice names.
const REMEDY_KEYS: RemedyKeys = RemedyKeys {
    tc: "collision.tc",
    speed_threshold: Some("collision.g_min"),
    restitution: "collision.restitution",
    wall_restitution: None,
};

struct Context<'a> {
    scene: &'a PeriodicScene,
    out: Option<&'a Path>,
    resume: Option<&'a crate::io::checkpoint::Checkpoint>,
    probe: &'a mut dyn crate::runner::drive::Probe,
    progress: &'a mut dyn FnMut(Progress),
}

/// Instantaneous temperature and flatness of the peculiar velocities.
pub fn temperature_and_flatness<B: Boundary, L: CollisionLaw, C: Calendar>(
    sim: &Simulation<B, L, C>,
) -> (f64, f64) {
    let (mut ke, mut c2, mut c4) = (0.0, 0.0, 0.0);
    let pec = sim.peculiar_velocities();
    for (v, m) in &pec {
        let s = v[0] * v[0] + v[1] * v[1];
        ke += 0.5 * m * s;
        c2 += s;
        c4 += s * s;
    }
    let n = pec.len() as f64;
    (ke / n, (c4 / n) / (c2 / n).powi(2))
}

/// The phases of a periodic run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Phase {
    Elastic,
    Transient,
    Sampling,
}

/// Everything a periodic run carries from one stretch to the next besides the engine: what a
/// checkpoint saves (with the engine's own checkpoint).
#[derive(Serialize, Deserialize)]
struct Driver {
    phase: Phase,
    /// Sample intervals run in the sampling phase.
    sample: usize,
    /// Samples taken (equals `sample` unless the event budget cut one short).
    taken: usize,
    /// `[collisions per particle, T, flatness]` per stretch.
    timeseries: Vec<f64>,
    series: Samples,
    stats: Option<CollisionStats>,
    recorder: Option<Recorder>,
    phases: PhaseSeconds,
    /// Simulated time when sampling began.
    t_start: f64,
    book: crate::runner::drive::Bookkeeping,
}

impl PhaseSeconds {
    fn add(&mut self, phase: Phase, seconds: f64) {
        *match phase {
            Phase::Elastic => &mut self.elastic,
            Phase::Transient => &mut self.transient,
            Phase::Sampling => &mut self.sampling,
        } += seconds;
    }
}

fn run_typed<B: Boundary>(ctx: Context, boundary: B) -> Result<PeriodicSummary> {
    let Context {
        scene,
        out,
        resume,
        probe,
        progress,
    } = ctx;
    let start = Instant::now();
    let c = &scene.collision;
    let law = AnyLaw::choose(c.restitution, c.tc, c.g_min);
    let (species, counts) = scene.species();
    let n: usize = counts.iter().sum();
    let collisions = |cpp: f64| (cpp * n as f64 / 2.0).round() as u64;
    let r = &scene.run;
    let interval = collisions(r.sample_interval).max(1);
    let (elastic, transient) = (
        collisions(r.elastic_collisions_per_particle),
        collisions(r.transient_collisions_per_particle),
    );
    let samples =
        ((r.sampling_collisions_per_particle / r.sample_interval).round() as usize).max(1);
    let total = elastic + transient + interval * samples as u64;
    let size = scene.system.box_size;
    let masses: Vec<f64> = species.iter().map(|s| s.mass).collect();
    let (rule, inertia) = (scene.roughness(), scene.inertia());
    let moments: Vec<f64> = species
        .iter()
        .zip(&inertia)
        .map(|(s, q)| s.moment_of_inertia(*q))
        .collect();
    let rough = (!rule.is_smooth()).then_some(moments);
    let build = || {
        let particles = crate::model::init::particles(
            &boundary,
            &species,
            &counts,
            scene.initial.temperature,
            scene.initial.seed,
        )?;
        let options = EngineOptions {
            cell_size: scene.engine.cell_size,
            reorder: scene.engine.reorder,
            ..EngineOptions::default()
        };
        let mut sim = Simulation::with_calendar(
            boundary,
            law.elastic_variant(),
            &species,
            &particles,
            options,
        )?;
        if !rule.is_smooth() {
            // Spins at equipartition with the initial temperature; the elastic phase leaves
            // them alone (smooth and elastic), the transient switches the rule on.
            scene.make_rough(&mut sim, &particles)?;
            sim.set_tangential_rule(Roughness::SMOOTH)?;
        }
        let recorder = out
            .zip(scene.measure.as_ref())
            .map(|(dir, m)| Recorder::new(dir, m, samples))
            .transpose()?;
        let st = Driver {
            phase: Phase::Elastic,
            sample: 0,
            taken: 0,
            timeseries: Vec::new(),
            series: Samples::default(),
            stats: scene
                .measure
                .as_ref()
                .map(|m| CollisionStats::new(n, size, m.grid, recorder.is_some())),
            recorder,
            phases: PhaseSeconds {
                setup: start.elapsed().as_secs_f64(),
                ..Default::default()
            },
            t_start: 0.0,
            book: Default::default(),
        };
        Ok((sim, st))
    };
    let (mut sim, mut st, restored): (Engine<B>, Driver, bool) =
        crate::runner::drive::restore_or_build(resume, &scene.engine, build)?;
    if restored {
        if let (Some(rec), Some(dir)) = (st.recorder.as_mut(), out) {
            rec.dir = dir.to_path_buf();
        }
        st.phases.setup += start.elapsed().as_secs_f64();
    }
    let diameters: Vec<f64> = species.iter().map(|s| s.diameter).collect();
    let mut stages = Stages {
        st,
        law,
        rule,
        plan: Plan {
            n,
            interval,
            elastic,
            transient,
            samples,
            total,
            size,
            masses,
            rough,
        },
        progress,
        clock: Instant::now(),
    };
    let outputs = crate::runner::drive::Outputs {
        dir: out,
        scene: scene.text()?,
        schedule: scene.checkpoint_schedule(),
        output: &scene.output,
        diameters: &diameters,
    };
    let ending = crate::runner::drive::drive(&mut sim, &mut stages, outputs, probe, start)?;
    let Stages { mut st, clock, .. } = stages;
    st.phases.add(st.phase, clock.elapsed().as_secs_f64());
    // A run stopped before sampling began has sampled nothing.
    let sampled_time = if st.phase == Phase::Sampling {
        sim.time() - st.t_start
    } else {
        0.0
    };

    let (mut momentum, mut ke) = ([0.0; 2], 0.0);
    for (v, m) in sim.peculiar_velocities() {
        momentum[0] += m * v[0];
        momentum[1] += m * v[1];
        ke += 0.5 * m * (v[0] * v[0] + v[1] * v[1]);
    }
    let counts_now = sim.counts();
    let phases = st.phases;
    let rough = is_rough(&sim);
    let loop_seconds = phases.elastic + phases.transient + phases.sampling;
    let series = &st.series;
    let mut summary = PeriodicSummary {
        run: crate::runner::summary::SummaryCore {
            scene: scene.name.clone(),
            complete: st.taken == samples,
            stopped: ending.stopped(),
            n_particles: n,
            events: counts_now,
            events_per_collision: (counts_now.total() - counts_now.collision) as f64
                / counts_now.collision.max(1) as f64,
            wall_seconds: st.book.wall_before + start.elapsed().as_secs_f64(),
            collisions_per_second: counts_now.collision as f64 / loop_seconds,
            time: sim.time(),
            slowest_progress: sim.slowest_progress(),
            warnings: scene.warnings(),
        },
        area_fraction: scene.system.area_fraction,
        diameters,
        box_size: size,
        restitution: scene.collision.restitution,
        shear_rate: sim.boundary().shear_rate(),
        collisions: counts_now.collision,
        collisions_per_particle: collisions_per_particle(&sim, n),
        phase_seconds: phases,
        samples: st.taken,
        temperature: block_average(&series.temperature),
        rotational_temperature: rough.then(|| block_average(&series.rotational_temperature)),
        mean_spin: rough.then(|| block_average(&series.spin)),
        flatness: block_average(&series.flatness),
        pressure: block_average(&series.pressure),
        compressibility: block_average(&series.compressibility),
        collision_frequency: block_average(&series.frequency),
        total_momentum: momentum,
        kinetic_energy: ke,
        rotational_energy: rough.then(|| sim.rotational_energy()),
        bytes_per_particle: sim.memory_bytes() as f64 / n as f64,
        measured: None,
    };
    if st.stats.is_some() {
        summary.measured = Some(series.measured());
    }
    if let Some(rec) = st.recorder {
        let notes = rec.finish(&summary, &species, &st.timeseries, sampled_time, n, rough)?;
        summary.run.warnings.extend(notes);
    }
    Ok(summary)
}

/// Whether `sim`'s disks are rough (hold spins).
fn is_rough<B: Boundary, L: CollisionLaw, C: Calendar>(sim: &Simulation<B, L, C>) -> bool {
    sim.rotational_temperature().is_some()
}

/// `2 × collisions / n` of `sim`'s `n` disks: the periodic runs' clock.
fn collisions_per_particle<B: Boundary, L: CollisionLaw, C: Calendar>(
    sim: &Simulation<B, L, C>,
    n: usize,
) -> f64 {
    2.0 * sim.counts().collision as f64 / n as f64
}

/// A periodic run's lengths, in collisions, and what its measurements need.
struct Plan {
    n: usize,
    /// Collisions per sample interval.
    interval: u64,
    /// Collisions of the elastic phase, and of the transient.
    elastic: u64,
    transient: u64,
    samples: usize,
    /// Collisions of the whole run.
    total: u64,
    size: [f64; 2],
    masses: Vec<f64>,
    /// Rough disks: the moment of inertia per species.
    rough: Option<Vec<f64>>,
}

/// A periodic run in the run loop: elastic phase, transient, then sampling stretches.
struct Stages<'a> {
    st: Driver,
    law: AnyLaw,
    /// The scene's tangential rule (the elastic phase runs smooth).
    rule: Roughness,
    plan: Plan,
    progress: &'a mut dyn FnMut(Progress),
    /// Start of the wall-time span not yet added to the phase's seconds.
    clock: Instant,
}

impl<B: Boundary> crate::runner::drive::Stages<B> for Stages<'_> {
    fn clock(&self, sim: &Engine<B>) -> f64 {
        collisions_per_particle(sim, self.plan.n)
    }

    fn finished(&self) -> bool {
        self.st.phase == Phase::Sampling && self.st.sample == self.plan.samples
    }

    type State = Driver;

    fn state(&self) -> &Driver {
        &self.st
    }

    fn bookkeeping(&mut self) -> &mut crate::runner::drive::Bookkeeping {
        &mut self.st.book
    }

    fn frame(&self, sim: &Engine<B>) -> crate::runner::drive::Sample {
        crate::runner::drive::Sample {
            particles: sim.particles(),
            cell: crate::io::trajectory::Cell {
                size: self.plan.size,
                tilt: sim.shift(),
                periodic: [true, true],
            },
            time: sim.time(),
            progress: (
                "collisions_per_particle",
                collisions_per_particle(sim, self.plan.n),
            ),
            spins: sim.spins(),
        }
    }

    fn pause(&mut self) {
        self.st
            .phases
            .add(self.st.phase, self.clock.elapsed().as_secs_f64());
        self.clock = Instant::now();
    }

    fn step(&mut self, sim: &mut Engine<B>) -> Result<crate::runner::drive::Step> {
        let (st, plan) = (&mut self.st, &self.plan);
        let (n, interval) = (plan.n, plan.interval);
        if st.phase != Phase::Sampling {
            let target = if st.phase == Phase::Elastic {
                plan.elastic
            } else {
                plan.elastic + plan.transient
            };
            let done = sim.counts().collision;
            if done >= target {
                st.phases.add(st.phase, self.clock.elapsed().as_secs_f64());
                self.clock = Instant::now();
                st.phase = if st.phase == Phase::Elastic {
                    Phase::Transient
                } else {
                    st.t_start = sim.time();
                    Phase::Sampling
                };
                sim.set_law(self.law);
                sim.set_tangential_rule(self.rule)?;
                return Ok(crate::runner::drive::Step::Phase);
            }
            // Elastic and transient phases: T and flatness every sample interval (Fig. 2).
            if !within_budget(sim.run_collisions(interval.min(target - done), &mut ()))? {
                return Ok(crate::runner::drive::Step::Budget);
            }
            let (temp, flat) = temperature_and_flatness(sim);
            st.timeseries
                .extend([collisions_per_particle(sim, n), temp, flat]);
            st.timeseries.extend(sim.rotational_temperature());
            (self.progress)(Progress {
                done: sim.counts().collision as f64,
                total: plan.total as f64,
                phase: if st.phase == Phase::Elastic {
                    "elastic"
                } else {
                    "transient"
                },
            });
            return Ok(crate::runner::drive::Step::Stretch);
        }
        let k = st.sample;
        st.sample += 1;
        let mut virial = Virial::default();
        let t0 = sim.time();
        let stretch = match st.stats.as_mut() {
            Some(stats) => {
                stats.reset();
                sim.run_collisions(interval, &mut (&mut virial, stats))
            }
            None => sim.run_collisions(interval, &mut virial),
        };
        if !within_budget(stretch)? {
            return Ok(crate::runner::drive::Step::Budget);
        }
        st.taken += 1;
        let dt = sim.time() - t0;
        let area = plan.size[0] * plan.size[1];
        let (temp, flat) = temperature_and_flatness(sim);
        st.timeseries
            .extend([collisions_per_particle(sim, n), temp, flat]);
        if let Some(t_rot) = sim.rotational_temperature() {
            st.timeseries.push(t_rot);
            st.series.rotational_temperature.push(t_rot);
            st.series.spin.push(sim.mean_spin());
        }
        let p = (n as f64 * temp + virial.sum / (2.0 * dt)) / area;
        st.series.push(temp, flat, p, p * area / (n as f64 * temp));
        st.series
            .frequency
            .push(2.0 * interval as f64 / (n as f64 * dt));
        if let Some(stats) = &st.stats {
            let kin = kinetic_stress(sim);
            let tensor = [0, 1, 2].map(|a| (kin[a] + stats.stress[a] / dt) / area);
            let anti = stats.antisymmetric / (dt * area);
            st.series.push_stress(
                tensor,
                anti,
                stats.dissipated / (dt * area),
                sim.boundary().shear_rate(),
            );
            if let Some(rec) = st.recorder.as_mut() {
                rec.strips(stats);
                if k + rec.snapshots >= plan.samples {
                    let particles = sim.particles();
                    let mut fields = Fields::compute(
                        &particles,
                        &plan.masses,
                        plan.size,
                        rec.grid,
                        Some((&stats.cell_stress, dt)),
                    );
                    let spins = sim.spins();
                    if let (Some(w), Some(moments)) = (&spins, &plan.rough) {
                        fields.add_spins(&particles, w, moments, plan.size);
                    }
                    st.series
                        .cell_temperature
                        .push(fields.mean_cell_temperature());
                    rec.snapshot(
                        &particles,
                        spins.as_deref(),
                        fields,
                        collisions_per_particle(sim, n),
                    )?;
                }
            }
        }
        (self.progress)(Progress {
            done: sim.counts().collision as f64,
            total: plan.total as f64,
            phase: "sampling",
        });
        Ok(crate::runner::drive::Step::Stretch)
    }
}

/// Kinetic part of `P A`: `Σ m c ⊗ c` with `c = v − u(y)`, as `[xx, xy, yy]`.
pub fn kinetic_stress<B: Boundary, L: CollisionLaw, C: Calendar>(
    sim: &Simulation<B, L, C>,
) -> [f64; 3] {
    let mut k = [0.0; 3];
    for (c, m) in sim.peculiar_velocities() {
        k[0] += m * c[0] * c[0];
        k[1] += m * c[0] * c[1];
        k[2] += m * c[1] * c[1];
    }
    k
}

/// Per-sample series of the sampling phase.
#[derive(Default, Serialize, Deserialize)]
struct Samples {
    temperature: Vec<f64>,
    flatness: Vec<f64>,
    pressure: Vec<f64>,
    compressibility: Vec<f64>,
    frequency: Vec<f64>,
    stress: [Vec<f64>; 3],
    normal_difference_ratio: Vec<f64>,
    shear_ratio: Vec<f64>,
    dissipation: Vec<f64>,
    shear_work: Vec<f64>,
    cell_temperature: Vec<f64>,
    rotational_temperature: Vec<f64>,
    spin: Vec<f64>,
    antisymmetric: Vec<f64>,
}

impl Samples {
    fn push(&mut self, t: f64, flat: f64, p: f64, z: f64) {
        self.temperature.push(t);
        self.flatness.push(flat);
        self.pressure.push(p);
        self.compressibility.push(z);
    }

    /// `s` the symmetric stress `[xx, xy, yy]`, `anti` its antisymmetric part
    /// `(P_xy − P_yx)/2` (0 for smooth disks).
    fn push_stress(&mut self, s: [f64; 3], anti: f64, dissipation: f64, shear_rate: f64) {
        for (series, v) in self.stress.iter_mut().zip(s) {
            series.push(v);
        }
        let p = 0.5 * (s[0] + s[2]);
        self.normal_difference_ratio.push((s[0] - s[2]) / p);
        self.shear_ratio.push(s[1] / p);
        self.dissipation.push(dissipation);
        // The shear works through the flux of x momentum along y, P_yx = P_xy(sym) − anti.
        self.shear_work.push(-(s[1] - anti) * shear_rate);
        self.antisymmetric.push(anti);
    }

    fn measured(&self) -> Measured {
        Measured {
            temperature_cell: (!self.cell_temperature.is_empty())
                .then(|| block_average(&self.cell_temperature)),
            stress_xx: block_average(&self.stress[0]),
            stress_xy: block_average(&self.stress[1]),
            stress_yy: block_average(&self.stress[2]),
            normal_stress_difference_ratio: block_average(&self.normal_difference_ratio),
            shear_stress_ratio: block_average(&self.shear_ratio),
            dissipation_rate: block_average(&self.dissipation),
            shear_work_rate: block_average(&self.shear_work),
            stress_antisymmetric: (!self.rotational_temperature.is_empty())
                .then(|| block_average(&self.antisymmetric)),
        }
    }
}

/// Measurements of the `[measure]` table, in `summary.json` under `measured`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Measured {
    /// `T_cell`: mean over coarse-graining cells of `½⟨|v − V_cell|²⟩`, over the snapshots
    /// (only when snapshots are written).
    pub temperature_cell: Option<Estimate>,
    /// Stress tensor `P_ab = (Σ m c_a c_b + Σ r_a J_b / Δt) / A`, kinetic plus collisional
    /// (`r = r_j − r_i`, `J` the impulse on `j`: `a` is the direction the `b` momentum
    /// flows in), symmetric part; see `stress_antisymmetric` for rough disks.
    pub stress_xx: Estimate,
    /// `P_xy` (symmetric part; negative for a positive shear rate: momentum flows down the
    /// gradient).
    pub stress_xy: Estimate,
    /// `P_yy`.
    pub stress_yy: Estimate,
    /// `(P_xx − P_yy)/p`, `p = (P_xx + P_yy)/2`.
    pub normal_stress_difference_ratio: Estimate,
    /// `P_xy / p`.
    pub shear_stress_ratio: Estimate,
    /// Energy dissipated by collisions per unit area and time.
    pub dissipation_rate: Estimate,
    /// Work of the shear per unit area and time, `−P_yx γ` (equals the dissipation in steady
    /// state).
    pub shear_work_rate: Estimate,
    /// Rough disks: the antisymmetric part of the stress, `(P_xy − P_yx)/2`, from the
    /// tangential impulses (the couple the collisions exert on the spins).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stress_antisymmetric: Option<Estimate>,
}

/// Writes snapshots, fields, profiles and plots as a run goes.
#[derive(Serialize, Deserialize)]
struct Recorder {
    /// The output folder (not saved: a resumed run writes where it is told).
    #[serde(skip)]
    dir: std::path::PathBuf,
    grid: usize,
    snapshots: usize,
    plots: bool,
    size: [f64; 2],
    fields: Vec<Fields>,
    snapshot_cpp: Vec<f64>,
    strip_collisions: Vec<u64>,
    strip_free_path: Vec<f64>,
    strip_free_paths: Vec<u64>,
}

impl Recorder {
    /// Creates `dir` up front, so that a bad output folder fails before the run, not after.
    fn new(dir: &Path, m: &crate::scenes::periodic::MeasureSpec, samples: usize) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| crate::error::Error::io(dir, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            grid: m.grid,
            snapshots: m.snapshots.min(samples),
            plots: m.plots,
            size: [0.0; 2],
            fields: Vec::new(),
            snapshot_cpp: Vec::new(),
            strip_collisions: vec![0; m.grid],
            strip_free_path: vec![0.0; m.grid],
            strip_free_paths: vec![0; m.grid],
        })
    }

    fn strips(&mut self, st: &CollisionStats) {
        for r in 0..self.grid {
            self.strip_collisions[r] += st.strip_collisions[r];
            self.strip_free_path[r] += st.strip_free_path[r];
            self.strip_free_paths[r] += st.strip_free_paths[r];
        }
    }

    fn snapshot(
        &mut self,
        particles: &[crate::model::particle::Particle],
        spins: Option<&[f64]>,
        fields: Fields,
        cpp: f64,
    ) -> Result<()> {
        crate::io::snapshot::write(&self.dir, self.fields.len(), particles)?;
        if let Some(w) = spins {
            crate::io::snapshot::write_spins(&self.dir, self.fields.len(), w)?;
        }
        self.fields.push(fields);
        self.snapshot_cpp.push(cpp);
        Ok(())
    }

    fn finish(
        mut self,
        summary: &PeriodicSummary,
        species: &[crate::model::particle::Species],
        timeseries: &[f64],
        sampled_time: f64,
        n: usize,
        rough: bool,
    ) -> Result<Vec<String>> {
        self.size = summary.box_size;
        let d = &self.dir;
        let mut series_names = vec!["collisions_per_particle", "temperature", "flatness"];
        if rough {
            series_names.push("rotational_temperature");
        }
        let width = series_names.len();
        npy::write_f64(
            &d.join("timeseries.npy"),
            &[timeseries.len() / width, width],
            timeseries,
        )?;
        let (s, g) = (self.fields.len(), self.grid);
        if s == 0 {
            return Ok(Vec::new());
        }
        crate::io::snapshot::write_index(d, &self.snapshot_cpp, species)?;
        let fd = d.join("fields");
        std::fs::create_dir_all(&fd).map_err(|e| crate::error::Error::io(&fd, e))?;
        let stack = |f: &dyn Fn(&Fields) -> Vec<f64>| -> Vec<f64> {
            self.fields.iter().flat_map(f).collect()
        };
        npy::write_f64(
            &fd.join("density.npy"),
            &[s, g, g],
            &stack(&|f| f.density.clone()),
        )?;
        npy::write_f64(
            &fd.join("velocity.npy"),
            &[s, g, g, 2],
            &stack(&|f| f.velocity.iter().flatten().copied().collect()),
        )?;
        npy::write_f64(
            &fd.join("temperature.npy"),
            &[s, g, g],
            &stack(&|f| f.temperature.clone()),
        )?;
        npy::write_f64(
            &fd.join("kinetic_stress.npy"),
            &[s, g, g, 3],
            &stack(&|f| f.kinetic_stress.iter().flatten().copied().collect()),
        )?;
        npy::write_f64(
            &fd.join("collisional_stress.npy"),
            &[s, g, g, 3],
            &stack(&|f| f.collisional_stress.iter().flatten().copied().collect()),
        )?;
        npy::write_f64(
            &fd.join("x_deviation.npy"),
            &[s, g, g],
            &stack(&|f| f.x_deviation.clone()),
        )?;
        if rough {
            npy::write_f64(
                &fd.join("spin.npy"),
                &[s, g, g],
                &stack(&|f| f.spin.clone()),
            )?;
            npy::write_f64(
                &fd.join("rotational_temperature.npy"),
                &[s, g, g],
                &stack(&|f| f.rotational_temperature.clone()),
            )?;
        }
        npy::write_u32(
            &fd.join("count.npy"),
            &[s, g, g],
            &self
                .fields
                .iter()
                .flat_map(|f| f.count.clone())
                .collect::<Vec<u32>>(),
        )?;

        // Profiles: time averages over snapshots of the streamwise averages.
        let profiles: Vec<_> = self.fields.iter().map(Fields::profiles).collect();
        let avg = |f: &dyn Fn(&crate::measure::fields::Profiles) -> &Vec<f64>| -> Vec<f64> {
            (0..g)
                .map(|r| crate::measure::fields::mean(profiles.iter().map(|p| f(p)[r])))
                .collect()
        };
        let strip_area = self.size[0] * self.size[1] / g as f64;
        let density = avg(&|p| &p.density);
        let mut cols: Vec<(&str, Vec<f64>)> = vec![
            (
                "y",
                (0..g)
                    .map(|r| (r as f64 + 0.5) * self.size[1] / g as f64)
                    .collect(),
            ),
            ("velocity_x", avg(&|p| &p.velocity_x)),
            ("velocity_y", avg(&|p| &p.velocity_y)),
            ("density", density.clone()),
            ("temperature", avg(&|p| &p.temperature)),
            ("kinetic_pressure", avg(&|p| &p.kinetic_pressure)),
            ("collisional_pressure", avg(&|p| &p.collisional_pressure)),
            ("x_deviation", avg(&|p| &p.x_deviation)),
            (
                "x_deviation_column0",
                (0..g)
                    .map(|r| self.fields[s - 1].x_deviation[r * g])
                    .collect(),
            ),
            (
                "count_column0",
                (0..g)
                    .map(|r| self.fields[s - 1].count[r * g] as f64)
                    .collect(),
            ),
            (
                "collision_rate",
                (0..g)
                    .map(|r| {
                        2.0 * self.strip_collisions[r] as f64
                            / (density[r] * strip_area * sampled_time)
                    })
                    .collect(),
            ),
            (
                "mean_free_path",
                (0..g)
                    .map(|r| self.strip_free_path[r] / self.strip_free_paths[r].max(1) as f64)
                    .collect(),
            ),
        ];
        if rough {
            cols.push(("spin", avg(&|p| &p.spin)));
            cols.push((
                "rotational_temperature",
                avg(&|p| &p.rotational_temperature),
            ));
        }
        let table: Vec<f64> = (0..g)
            .flat_map(|r| cols.iter().map(move |c| c.1[r]))
            .collect();
        npy::write_f64(&d.join("profiles.npy"), &[g, cols.len()], &table)?;
        let names: Vec<&str> = cols.iter().map(|c| c.0).collect();
        let meta = serde_json::json!({ "profiles.npy columns": names, "timeseries.npy columns": series_names, "particles": n });
        crate::io::write_atomic(
            &d.join("columns.json"),
            // A literal of strings and numbers: serialization cannot fail.
            serde_json::to_string_pretty(&meta)
                .expect("columns.json is plain data")
                .as_bytes(),
        )?;
        if self.plots {
            return self.plot(&cols, timeseries, width);
        }
        Ok(Vec::new())
    }

    /// Field, profile and series plots from the last snapshot; returns the plots' notes.
    fn plot(&self, cols: &[(&str, Vec<f64>)], ts: &[f64], width: usize) -> Result<Vec<String>> {
        let d = &self.dir;
        let mut notes = Vec::new();
        // `finish` calls this only with at least one snapshot.
        let Some(last) = self.fields.last() else {
            return Ok(notes);
        };
        notes.extend(plot::field(
            &d.join("density.png"),
            "number density (Fig. 3)",
            self.grid,
            &last.density,
        )?);
        let pc: Vec<f64> = last
            .collisional_stress
            .iter()
            .map(|s| 0.5 * (s[0] + s[2]))
            .collect();
        notes.extend(plot::field(
            &d.join("collisional_pressure.png"),
            "collisional pressure (Fig. 5)",
            self.grid,
            &pc,
        )?);
        let pk: Vec<f64> = last
            .kinetic_stress
            .iter()
            .map(|s| 0.5 * (s[0] + s[2]))
            .collect();
        notes.extend(plot::field(
            &d.join("kinetic_pressure.png"),
            "kinetic pressure (Fig. 6)",
            self.grid,
            &pk,
        )?);
        let y = &cols[0].1;
        for (name, values) in &cols[1..] {
            let pts = values.iter().zip(y).map(|(&v, &y)| (y, v)).collect();
            notes.extend(plot::lines(
                &d.join(format!("profile_{name}.png")),
                &format!("{name} across the box (Fig. 4)"),
                "y",
                name,
                &[plot::Series::line(name, pts)],
            )?);
        }
        let rows: Vec<&[f64]> = ts.chunks_exact(width).collect();
        for (k, name) in [(1, "temperature"), (2, "flatness")] {
            let pts = rows.iter().map(|r| (r[0], r[k])).collect();
            notes.extend(plot::lines(
                &d.join(format!("{name}.png")),
                &format!("{name} against collisions per particle (Fig. 2)"),
                "collisions per particle",
                name,
                &[plot::Series::line(name, pts)],
            )?);
        }
        Ok(notes)
    }
}
