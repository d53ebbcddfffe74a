//! Running a scene: initial condition, elastic phase, transient, sampling, summary.

use crate::boundary::{Boundary, LeesEdwards, Periodic};
use crate::engine::calendar::{Calendar, IndexedHeap, TournamentTree};
use crate::engine::observer::Virial;
use crate::engine::{EngineOptions, EventCounts, Simulation};
use crate::error::Result;
use crate::law::{CollisionLaw, ConstantRestitution, Elastic, SpeedThreshold, TcModel};
use crate::scene::{BoundaryKind, CalendarKind, Scene};
use crate::stats::{Estimate, block_average};
use serde::Serialize;
use std::time::Instant;

/// Where a run is, for progress reporting.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Collisions executed so far (all phases).
    pub collisions: u64,
    /// Collisions the whole run will execute.
    pub total: u64,
    /// Current phase: `elastic`, `transient` or `sampling`.
    pub phase: &'static str,
}

/// Wall time spent in each phase, seconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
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

/// Everything a run reports; written as `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Scene name.
    pub scene: String,
    /// Whether the run finished all its phases.
    pub complete: bool,
    /// Number of disks.
    pub n_particles: usize,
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
    /// Events by kind.
    pub events: EventCounts,
    /// Non-collision events per collision.
    pub events_per_collision: f64,
    /// Total wall time, seconds.
    pub wall_seconds: f64,
    /// Wall time by phase.
    pub phase_seconds: PhaseSeconds,
    /// Collisions per wall second in the event loop (setup excluded).
    pub collisions_per_second: f64,
    /// Simulated time at the end.
    pub time: f64,
    /// Samples taken.
    pub samples: usize,
    /// Particle temperature `T = Σ m|v − u(y)|²/(2N)` over the sampling phase.
    pub temperature: Estimate,
    /// Flatness `⟨|c|⁴⟩/⟨|c|²⟩²` (2 for a 2D Maxwellian).
    pub flatness: Estimate,
    /// Pressure `p = (N T + Σ σ J / (2Δt)) / A` (kinetic plus collisional, half trace).
    pub pressure: Estimate,
    /// Compressibility factor `Z = p A / (N T)`.
    pub compressibility: Estimate,
    /// Collisions per particle per unit time in the sampling phase.
    pub collision_frequency: f64,
    /// Total peculiar momentum `Σ m (v − u(y))` at the end.
    pub total_momentum: [f64; 2],
    /// Total peculiar kinetic energy `Σ ½ m |v − u(y)|²` at the end.
    pub kinetic_energy: f64,
    /// Engine memory, bytes per particle.
    pub bytes_per_particle: f64,
}

/// Runs a scene to the end, reporting progress.
pub fn run(scene: &Scene, progress: &mut dyn FnMut(Progress)) -> Result<RunSummary> {
    scene.validate()?;
    let [lx, ly] = scene.system.box_size;
    match scene.boundary.kind {
        BoundaryKind::Periodic => with_law(scene, Periodic { size: [lx, ly] }, progress),
        BoundaryKind::LeesEdwards => with_law(
            scene,
            LeesEdwards {
                size: [lx, ly],
                shear_velocity: scene.boundary.shear_velocity,
            },
            progress,
        ),
    }
}

fn with_law<B: Boundary>(
    scene: &Scene,
    b: B,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunSummary> {
    let c = &scene.collision;
    let e = c.restitution;
    match (c.tc, c.g_min) {
        (Some(tc), _) => with_calendar(scene, b, TcModel { e, tc }, progress),
        (None, Some(g_min)) => with_calendar(scene, b, SpeedThreshold { e, g_min }, progress),
        (None, None) if e == 1.0 => with_calendar(scene, b, Elastic, progress),
        (None, None) => with_calendar(scene, b, ConstantRestitution { e }, progress),
    }
}

fn with_calendar<B: Boundary, L: CollisionLaw>(
    scene: &Scene,
    b: B,
    law: L,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunSummary> {
    match scene.engine.calendar {
        CalendarKind::Tournament => run_typed::<B, L, TournamentTree>(scene, b, law, progress),
        CalendarKind::Heap => run_typed::<B, L, IndexedHeap>(scene, b, law, progress),
    }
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

fn run_typed<B: Boundary, L: CollisionLaw, C: Calendar>(
    scene: &Scene,
    boundary: B,
    law: L,
    progress: &mut dyn FnMut(Progress),
) -> Result<RunSummary> {
    let start = Instant::now();
    let (species, counts) = scene.species();
    let particles = crate::init::particles(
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
    let mut sim: Simulation<B, L, C> = Simulation::new(
        boundary,
        law.elastic_variant(),
        &species,
        &particles,
        options,
    )?;
    let n = particles.len();
    let area = scene.system.box_size[0] * scene.system.box_size[1];
    let collisions = |cpp: f64| (cpp * n as f64 / 2.0).round() as u64;
    let r = &scene.run;
    let (elastic, transient) = (
        collisions(r.elastic_collisions_per_particle),
        collisions(r.transient_collisions_per_particle),
    );
    let interval = collisions(r.sample_interval).max(1);
    let samples =
        ((r.sampling_collisions_per_particle / r.sample_interval).round() as usize).max(1);
    let total = elastic + transient + interval * samples as u64;
    let mut phases = PhaseSeconds {
        setup: start.elapsed().as_secs_f64(),
        ..Default::default()
    };
    let chunk = (total / 200).max(1);

    let mut advance = |sim: &mut Simulation<B, L, C>,
                       count: u64,
                       phase: &'static str,
                       virial: &mut Virial|
     -> Result<()> {
        let target = sim.counts().collision + count;
        while sim.counts().collision < target {
            let step = chunk.min(target - sim.counts().collision);
            sim.run_collisions(step, virial)?;
            progress(Progress {
                collisions: sim.counts().collision,
                total,
                phase,
            });
        }
        Ok(())
    };
    let t = Instant::now();
    advance(&mut sim, elastic, "elastic", &mut Virial::default())?;
    phases.elastic = t.elapsed().as_secs_f64();
    sim.set_law(law);
    let t = Instant::now();
    advance(&mut sim, transient, "transient", &mut Virial::default())?;
    phases.transient = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let (mut temps, mut flats, mut press, mut zs) = (vec![], vec![], vec![], vec![]);
    let (t_start, c_start) = (sim.time(), sim.counts().collision);
    for _ in 0..samples {
        let mut virial = Virial::default();
        let t0 = sim.time();
        advance(&mut sim, interval, "sampling", &mut virial)?;
        let (temp, flat) = temperature_and_flatness(&sim);
        let p = (n as f64 * temp + virial.sum / (2.0 * (sim.time() - t0))) / area;
        temps.push(temp);
        flats.push(flat);
        press.push(p);
        zs.push(p * area / (n as f64 * temp));
    }
    phases.sampling = t.elapsed().as_secs_f64();
    let frequency =
        2.0 * (sim.counts().collision - c_start) as f64 / (n as f64 * (sim.time() - t_start));

    let (mut momentum, mut ke) = ([0.0; 2], 0.0);
    for (v, m) in sim.peculiar_velocities() {
        momentum[0] += m * v[0];
        momentum[1] += m * v[1];
        ke += 0.5 * m * (v[0] * v[0] + v[1] * v[1]);
    }
    let counts_now = sim.counts();
    let loop_seconds = phases.elastic + phases.transient + phases.sampling;
    Ok(RunSummary {
        scene: scene.name.clone(),
        complete: true,
        n_particles: n,
        area_fraction: scene.system.area_fraction,
        diameters: species.iter().map(|s| s.diameter).collect(),
        box_size: scene.system.box_size,
        restitution: scene.collision.restitution,
        shear_rate: sim.boundary().shear_rate(),
        collisions: counts_now.collision,
        collisions_per_particle: 2.0 * counts_now.collision as f64 / n as f64,
        events: counts_now,
        events_per_collision: (counts_now.total() - counts_now.collision) as f64
            / counts_now.collision.max(1) as f64,
        wall_seconds: start.elapsed().as_secs_f64(),
        phase_seconds: phases,
        collisions_per_second: counts_now.collision as f64 / loop_seconds,
        time: sim.time(),
        samples,
        temperature: block_average(&temps),
        flatness: block_average(&flats),
        pressure: block_average(&press),
        compressibility: block_average(&zs),
        collision_frequency: frequency,
        total_momentum: momentum,
        kinetic_energy: ke,
        bytes_per_particle: sim.memory_bytes() as f64 / n as f64,
    })
}
