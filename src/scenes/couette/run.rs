//! Couette runs: sampling at uniform times, strip profiles, width-averaged series, outputs.

use super::output::write;
use super::profiles::{empty_summary, phase_average, profile};
use super::scene::{CouetteScene, Scales, SpeedSpec, initial_particles};
use super::summary::{
    CouetteRunOutput, CouetteSummary, Profile, TheoryNumbers, TheoryProfile, WidthAverage,
};
use crate::engine::{EngineOptions, Simulation};
use crate::error::{RemedyKeys, Result};
use crate::io::checkpoint::Checkpoint;
use crate::measure::stats::{Estimate, block_average};
use crate::measure::{KineticStrips, StripFlux, Strips};
use crate::model::law::AnyLaw;
use crate::model::wall::Walls;
use crate::runner::dispatch::Engine;
use crate::scenes::Progress;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Runs a Couette scene, reporting progress in `t_r`. With a folder `out`, the run writes
/// checkpoints into `out/checkpoints` as `run.checkpoint_every` and `run.checkpoint_minutes`
/// ask and when a stop is requested, and at its end its outputs ([`write()`]: summary, series,
/// profiles, plots), which removes the checkpoints of a complete run.
pub fn run(
    scene: &CouetteScene,
    out: Option<&Path>,
    progress: &mut dyn FnMut(Progress),
) -> Result<CouetteRunOutput> {
    start(scene, out, None, &mut (), progress)
}

/// [`run`] with `probe` seeing the state after every sample interval and the end of the run
/// (see [`crate::runner::drive::Probe`]).
pub fn run_probed(
    scene: &CouetteScene,
    out: Option<&Path>,
    probe: &mut dyn crate::runner::drive::Probe,
    progress: &mut dyn FnMut(Progress),
) -> Result<CouetteRunOutput> {
    start(scene, out, None, probe, progress)
}

/// Continues a Couette run from its checkpoint (see [`crate::io::checkpoint::latest`]) in `out`,
/// as [`run`] would have gone on; the result equals the uninterrupted run's (wall times
/// aside). `scene` must be the checkpoint's (see [`crate::scenes::spec::check_same`]).
pub fn resume(
    scene: &CouetteScene,
    checkpoint: &Checkpoint,
    out: &Path,
    progress: &mut dyn FnMut(Progress),
) -> Result<CouetteRunOutput> {
    start(scene, Some(out), Some(checkpoint), &mut (), progress)
}

fn start(
    scene: &CouetteScene,
    out: Option<&Path>,
    resume: Option<&Checkpoint>,
    probe: &mut dyn crate::runner::drive::Probe,
    progress: &mut dyn FnMut(Progress),
) -> Result<CouetteRunOutput> {
    scene.validate()?;
    scene.check_memory()?;
    let lock = crate::runner::drive::begin(&scene.text()?, out, resume)?;
    let mut in_time = crate::scenes::spec::in_time(progress);
    let mut result = run_with(scene, out, resume, probe, &mut in_time)
        .map_err(|e| e.naming_keys(&REMEDY_KEYS))?;
    result.summary.run.close(resume, out, lock.as_ref());
    if let Some(dir) = out {
        let notes = write(&result, dir, true)?;
        result.summary.run.warnings.extend(notes);
        result.summary.run.portable(dir);
    }
    Ok(result)
}

/// The keys of a Couette scene that collapse and stall advice names.
const REMEDY_KEYS: RemedyKeys = RemedyKeys {
    tc: "channel.tc",
    speed_threshold: Some("channel.g_min"),
    restitution: "channel.restitution",
    wall_restitution: Some("channel.wall_restitution"),
};

/// What a Couette run carries from one sample to the next besides the engine: what a
/// checkpoint saves (with the engine's own checkpoint).
#[derive(Serialize, Deserialize)]
struct Driver {
    /// Samples taken.
    sample: usize,
    series: Vec<WidthAverage>,
    tracers: Vec<Vec<[f64; 2]>>,
    intruder: Vec<[f64; 7]>,
    /// Per strip, per-sample values inside the profile window, for block errors.
    /// Per strip over the window: c, u, v, w, S_xx, S_yx, S_yy, and for rough disks the
    /// spin and √T_rot.
    strip_samples: Vec<[Vec<f64>; 9]>,
    /// Rough disks: the channel's `T_rot/w_s²` per window sample.
    rotational: Vec<f64>,
    window: Vec<WidthAverage>,
    dissipated: f64,
    work: f64,
    window_time: f64,
    /// Positions at the previous sample and the unwrapping shifts in x.
    last: Vec<[f64; 2]>,
    unwrap_shift: Vec<f64>,
    intruder_samples: [Vec<f64>; 3],
    loop_seconds: f64,
    book: crate::runner::drive::Bookkeeping,
}

fn run_with(
    scene: &CouetteScene,
    checkpoints: Option<&Path>,
    resume: Option<&Checkpoint>,
    probe: &mut dyn crate::runner::drive::Probe,
    progress: &mut dyn FnMut(f64, f64),
) -> Result<CouetteRunOutput> {
    let start = Instant::now();
    let walls = scene.boundary();
    let sc = scene.scales();
    let (species, counts) = scene.species();
    let n: usize = counts.iter().sum();
    let (l, lx, ly) = (scene.channel.half_width, walls.size[0], walls.size[1]);
    let mid = 0.5 * ly;
    let count = ((2.0 * l + 2.0) / scene.run.strip).ceil() as usize;
    let strips = Strips {
        y0: mid - 0.5 * count as f64 * scene.run.strip,
        dy: scene.run.strip,
        count,
        lx,
    };
    let in_channel: Vec<usize> = (0..count)
        .filter(|&k| (strips.centre(k) - mid).abs() < l)
        .collect();
    let intruder_id = scene.intruder.map(|_| counts[0] as u32);
    let flux = StripFlux::new(strips, intruder_id);
    let dt = scene.run.sample_interval * sc.t_r;
    let samples = (scene.run.duration / scene.run.sample_interval).round() as usize;
    let [w0, w1] = scene.run.profile_window;
    let tracer_ids: Vec<usize> = (0..scene.run.tracers.min(counts[0])).collect();
    let build = || {
        let particles = initial_particles(scene, &walls)?;
        let options = EngineOptions {
            cell_size: scene.engine.cell_size,
            reorder: scene.engine.reorder,
            ..EngineOptions::default()
        };
        let c = &scene.channel;
        let law = AnyLaw::choose(c.restitution, c.tc, c.g_min);
        let mut sim = Simulation::with_calendar(walls, law, &species, &particles, options)?;
        let rule = scene.roughness();
        if !rule.is_smooth() {
            let inertia = scene.inertia();
            let t0 = scene.run.temperature * sc.w_s.powi(2);
            let w = crate::model::init::spins(&particles, &species, &inertia, t0, scene.run.seed);
            sim.set_roughness(rule, &inertia, Some(&w))?;
        }
        let st = Driver {
            sample: 0,
            series: Vec::with_capacity(samples),
            tracers: vec![Vec::with_capacity(samples); tracer_ids.len()],
            intruder: Vec::new(),
            strip_samples: vec![Default::default(); count],
            rotational: Vec::new(),
            window: Vec::new(),
            dissipated: 0.0,
            work: 0.0,
            window_time: 0.0,
            last: Vec::new(),
            unwrap_shift: vec![0.0; n],
            intruder_samples: Default::default(),
            loop_seconds: 0.0,
            book: Default::default(),
        };
        Ok((sim, st))
    };
    let (mut sim, st, _): (Engine<Walls>, Driver, bool) =
        crate::runner::drive::restore_or_build(resume, &scene.engine, build)?;
    let diameters: Vec<f64> = species.iter().map(|s| s.diameter).collect();
    let moments = (!scene.roughness().is_smooth()).then(|| {
        species
            .iter()
            .zip(scene.inertia())
            .map(|(s, q)| s.moment_of_inertia(q))
            .collect()
    });
    let mut stages = Stages {
        st,
        flux,
        plan: Plan {
            strips,
            in_channel,
            intruder_id,
            tracer_ids,
            species,
            scales: sc,
            dt,
            samples,
            interval: scene.run.sample_interval,
            duration: scene.run.duration,
            window: [w0, w1],
            size: [lx, ly],
            half_width: l,
            moments,
        },
        progress,
        loop_start: Instant::now(),
    };
    let outputs = crate::runner::drive::Outputs {
        dir: checkpoints,
        scene: scene.text()?,
        schedule: scene.checkpoint_schedule(),
        output: &scene.output,
        diameters: &diameters,
    };
    let ending = crate::runner::drive::drive(&mut sim, &mut stages, outputs, probe, start)?;
    let Stages {
        st,
        plan,
        loop_start,
        ..
    } = stages;
    let Plan {
        strips,
        in_channel,
        intruder_id,
        ..
    } = plan;
    let loop_seconds = st.loop_seconds + loop_start.elapsed().as_secs_f64();
    let Driver {
        series,
        tracers,
        intruder,
        strip_samples,
        window,
        dissipated,
        work,
        window_time,
        intruder_samples,
        book,
        rotational,
        ..
    } = st;
    let mut out = CouetteRunOutput {
        summary: empty_summary(scene, n, sc),
        series,
        profile: Profile::default(),
        tracers,
        intruder,
        cycle: Vec::new(),
    };
    out.profile = profile(&strips, mid, l, &strip_samples);
    if scene.run.phase_bins > 0
        && let SpeedSpec::Harmonic { omega_td, .. } = scene.wall_speed
    {
        out.cycle = phase_average(&window, omega_td / sc.t_d * sc.t_r, scene.run.phase_bins);
    }
    let col =
        |f: fn(&WidthAverage) -> f64| block_average(&window.iter().map(f).collect::<Vec<_>>());
    let near = |centre: bool| {
        let mut v = Vec::new();
        #[allow(clippy::needless_range_loop)] // s indexes the inner series of each strip
        for s in 0..strip_samples[0][0].len() {
            let (mut sum, mut k) = (0.0, 0.0);
            for &j in &in_channel {
                let y = strips.centre(j) - mid;
                let pick = if centre {
                    y.abs() < 1.0
                } else {
                    y.abs() > l - 1.0
                };
                if pick {
                    sum += strip_samples[j][0][s];
                    k += 1.0;
                }
            }
            v.push(sum / k);
        }
        block_average(&v)
    };
    let c = sim.counts();
    out.summary = CouetteSummary {
        run: crate::runner::summary::SummaryCore {
            complete: ending.complete(),
            stopped: ending.stopped(),
            time: sim.time() / sc.t_r,
            events: c,
            events_per_collision: (c.total() - c.collision) as f64 / c.collision.max(1) as f64,
            collisions_per_second: c.collision as f64 / loop_seconds,
            wall_seconds: book.wall_before + start.elapsed().as_secs_f64(),
            slowest_progress: sim.slowest_progress(),
            ..out.summary.run
        },
        collisions: c.collision,
        w: col(|r| r.w),
        shear_stress: col(|r| r.shear_stress),
        normal_stress: col(|r| r.normal_stress),
        wall_shear_stress: col(|r| r.wall_shear_stress),
        rotational_temperature: (!rotational.is_empty()).then(|| block_average(&rotational)),
        concentration_centre: near(true),
        concentration_wall: near(false),
        dissipation_rate: dissipated / window_time,
        wall_power: work / window_time,
        intruder: intruder_id.map(|_| {
            let [h, v2, f2] = &intruder_samples;
            let rms = |x: &Vec<f64>| {
                let e = block_average(x);
                Estimate {
                    mean: e.mean.sqrt(),
                    stderr: 0.5 * e.stderr / e.mean.sqrt(),
                    ..e
                }
            };
            [block_average(h), rms(v2), rms(f2)]
        }),
        ..out.summary
    };
    match scene.theory() {
        Ok(t) => {
            out.summary.theory = Some(TheoryNumbers::from(&t));
            out.profile.theory = Some(TheoryProfile::from(&t));
        }
        Err(e) => out
            .summary
            .run
            .warnings
            .push(format!("no theory beside this run: {e}")),
    }
    Ok(out)
}

/// A Couette run's geometry, sampling and what its measurements need.
struct Plan {
    strips: Strips,
    /// The strips inside the channel.
    in_channel: Vec<usize>,
    intruder_id: Option<u32>,
    tracer_ids: Vec<usize>,
    species: Vec<crate::model::particle::Species>,
    /// Rough disks: the moment of inertia per species.
    moments: Option<Vec<f64>>,
    scales: Scales,
    /// Sample interval in engine time, and in `t_r`.
    dt: f64,
    interval: f64,
    samples: usize,
    /// Run length and profile window, in `t_r`.
    duration: f64,
    window: [f64; 2],
    size: [f64; 2],
    half_width: f64,
}

/// A Couette run in the run loop: stretches of one sample interval in time.
struct Stages<'a> {
    st: Driver,
    flux: StripFlux,
    plan: Plan,
    progress: &'a mut dyn FnMut(f64, f64),
    /// Start of the wall-time span not yet added to `loop_seconds`.
    loop_start: Instant,
}

impl crate::runner::drive::Stages<Walls> for Stages<'_> {
    fn clock(&self, _: &Engine<Walls>) -> f64 {
        self.st.sample as f64 * self.plan.interval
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

    fn frame(&self, sim: &Engine<Walls>) -> crate::runner::drive::Sample {
        let t = self.st.sample as f64 * self.plan.dt;
        let now = self.st.sample as f64 * self.plan.interval;
        crate::runner::drive::Sample::periodic_in_x(
            sim.particles_at(t),
            sim.spins(),
            self.plan.size,
            t,
            ("t_r", now),
        )
    }

    fn pause(&mut self) {
        self.st.loop_seconds += self.loop_start.elapsed().as_secs_f64();
        self.loop_start = Instant::now();
    }

    fn step(&mut self, sim: &mut Engine<Walls>) -> Result<crate::runner::drive::Step> {
        let (st, plan) = (&mut self.st, &self.plan);
        let (sc, dt, [lx, _], l) = (&plan.scales, plan.dt, plan.size, plan.half_width);
        let mid = 0.5 * plan.size[1];
        let [w0, w1] = plan.window;
        let k = st.sample + 1;
        self.flux.reset();
        let t = k as f64 * dt;
        let u_top = sim.wall_speeds()[1];
        let x_before = sim.wall_displacements();
        if !crate::runner::stop::within_budget(sim.run_until(t, &mut self.flux))? {
            return Ok(crate::runner::drive::Step::Budget);
        }
        st.sample = k;
        let x_after = sim.wall_displacements();
        let parts = sim.particles_at(t);
        // Unwrapped x for tracers and the intruder.
        if st.last.is_empty() {
            st.last = parts.iter().map(|p| p.position).collect();
        }
        for (i, p) in parts.iter().enumerate() {
            let jump = p.position[0] - st.last[i][0];
            st.unwrap_shift[i] -= lx * (jump / lx).round();
            st.last[i] = p.position;
        }
        let mut kin = KineticStrips::compute(&plan.strips, &parts, &plan.species);
        if let (Some(moments), Some(w)) = (&plan.moments, sim.spins()) {
            kin.add_spins(&plan.strips, &parts, &plan.species, &w, moments);
        }
        let area = lx * plan.strips.dy;
        let (mut pm, mut pxy, mut pyy, mut mass, mut trace) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &j in &plan.in_channel {
            let s = kin.peculiar_second(j);
            let c = self.flux.collisional[j];
            pxy += s[1] + c[1] / dt;
            pyy += s[2] + c[2] / dt;
            mass += kin.mass[j];
            trace += s[0] + s[2];
            pm += 1.0;
        }
        let channel_area = area * pm;
        // x momentum the top wall puts into the flow per unit length and time.
        let top_force = self.flux.wall_impulse[1][0] / (lx * dt);
        let row = WidthAverage {
            time: t / sc.t_r,
            w: (0.5 * trace / mass).sqrt() / sc.w_s,
            shear_stress: -pxy / channel_area / sc.stress,
            normal_stress: pyy / channel_area / sc.normal_stress,
            wall_shear_stress: top_force / sc.stress,
            wall_speed: u_top / sc.u_s,
        };
        st.series.push(row);
        for (tr, &id) in st.tracers.iter_mut().zip(&plan.tracer_ids) {
            let p = parts[id].position;
            tr.push([p[0] + st.unwrap_shift[id], p[1] - mid]);
        }
        if let (Some(id), Some((_, f))) = (plan.intruder_id, self.flux.watch) {
            let p = parts[id as usize];
            st.intruder.push([
                t / sc.t_r,
                p.position[0] + st.unwrap_shift[id as usize],
                p.position[1] - mid,
                p.velocity[0],
                p.velocity[1],
                f[0] / dt,
                f[1] / dt,
            ]);
        }
        let now = t / sc.t_r;
        if now > w0 && now <= w1 + 1e-9 {
            st.window.push(row);
            st.dissipated += self.flux.dissipation + self.flux.wall_dissipation;
            // Power of the walls: force they exert times their speed (mean over the interval).
            for (w, xs) in self
                .flux
                .wall_impulse
                .iter()
                .zip(x_after.iter().zip(&x_before))
            {
                let mean_speed = crate::model::boundary::fold_centered(xs.0 - xs.1, lx) / dt;
                st.work += w[0] * mean_speed;
            }
            st.window_time += dt;
            if !kin.spin.is_empty() {
                let (mut sq, mut f) = (0.0, 0.0);
                for &j in &plan.in_channel {
                    let [n, _, _, _] = kin.spin[j];
                    let [_, t_rot] = kin.spin_and_rotational_temperature(j);
                    if n > 0.0 {
                        sq += t_rot * n;
                        f += n;
                    }
                }
                st.rotational.push(sq / f / sc.w_s.powi(2));
            }
            for (j, samples) in st.strip_samples.iter_mut().enumerate() {
                let s = kin.peculiar_second(j);
                let c = self.flux.collisional[j];
                let v = kin.velocity(j);
                let vals = [
                    kin.concentration(&plan.strips, j),
                    v[0] / sc.u_s,
                    v[1] / sc.u_s,
                    kin.temperature(j).sqrt() / sc.w_s,
                    (s[0] + c[0] / dt) / area / sc.normal_stress,
                    -(s[1] + c[1] / dt) / area / sc.stress,
                    (s[2] + c[2] / dt) / area / sc.normal_stress,
                ];
                for (acc, v) in samples.iter_mut().zip(vals) {
                    acc.push(v);
                }
                if !kin.spin.is_empty() {
                    let [omega, t_rot] = kin.spin_and_rotational_temperature(j);
                    samples[7].push(omega * l / sc.u_s);
                    samples[8].push(t_rot.sqrt() / sc.w_s);
                }
            }
            if let Some(id) = plan.intruder_id {
                let p = parts[id as usize];
                let f = self.flux.watch.map_or([0.0; 2], |w| w.1);
                st.intruder_samples[0].push((p.position[1] - mid) / l);
                st.intruder_samples[1].push(p.velocity[1].powi(2) / sc.w_s.powi(2));
                st.intruder_samples[2]
                    .push((f[0].powi(2) + f[1].powi(2)) / dt.powi(2) / sc.w_s.powi(4));
            }
        }
        (self.progress)(now, plan.duration);
        Ok(crate::runner::drive::Step::Stretch)
    }
}
