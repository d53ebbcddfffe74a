//! Wall-driven Couette flows (Babic; the intruder study): scenes in channel units, runs, strip profiles.
//!
//! Units: flow-disk diameter `σ = 1` and mass `m = 1`; the wall-speed scale `u_s` (the steady
//! or final speed, or `u_rms` of a cyclic flow) sets Babic's scales `w_s = σ u_s/(L√η)`,
//! `t_r = L/(√η u_s)`, `t_d = L³√η/(σ² u_s)` with `η = 1 − e`. The top wall moves at
//! `+u_w(t)`, the bottom one at `−u_w(t)`; the channel coordinate `y` runs from `−L` to `L`
//! between the walls' contact lines (bump centres at `±[L + (σ + d)/2]`).

use crate::engine::{EngineOptions, Particle, Simulation, Species};
use crate::error::{Error, Result};
use crate::law::{CollisionLaw, ConstantRestitution, TcModel};
use crate::measure::{KineticStrips, StripFlux, Strips};
use crate::stats::{Estimate, block_average};
use crate::wall::{Bumps, Wall, WallSpeed, Walls};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Babic's case I (steady at half speed, then the jump), bundled.
pub const CASE_I: &str = include_str!("../data/scenes/babic_case_i.toml");

/// A Couette scene. Every key is documented in `data/scenes/babic_case_i.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouetteScene {
    /// Short name, used for the output folder.
    pub name: String,
    /// The channel and its walls.
    pub channel: Channel,
    /// Speed program of the top wall (the bottom wall moves opposite).
    pub wall_speed: SpeedSpec,
    /// A single large disk, if any.
    #[serde(default)]
    pub intruder: Option<IntruderSpec>,
    /// Duration and sampling.
    pub run: CouetteRun,
    /// Engine tuning (cost only).
    #[serde(default)]
    pub engine: crate::scene::EngineSpec,
}

/// The channel: half-width, length, packing, restitutions, walls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    /// Half-width `L` (in σ).
    pub half_width: f64,
    /// Period in x, `Lx` (in σ).
    pub length: f64,
    /// Area fraction of the flow disks (and intruder) in the `2L × Lx` channel.
    pub area_fraction: f64,
    /// Disk–disk restitution `e` (< 1: it sets the scales).
    pub restitution: f64,
    /// Disk–wall restitution `e_w` (default `e`).
    #[serde(default)]
    pub wall_restitution: Option<f64>,
    /// Bump diameter `d` (0: flat walls).
    #[serde(default)]
    pub bump_diameter: f64,
    /// Gap between bumps.
    #[serde(default)]
    pub bump_gap: f64,
    /// Tangential restitution of flat walls (−1 smooth … +1 bounce-back).
    #[serde(default = "smooth")]
    pub tangential: f64,
    /// TC model duration `t_c` (absolute time) against inelastic collapse; absent: none.
    #[serde(default)]
    pub tc: Option<f64>,
}

fn smooth() -> f64 {
    -1.0
}

/// Top-wall speed program in the scene's units (times in `t_r`, frequency as `Ω t_d`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SpeedSpec {
    /// Constant speed `u_s`.
    Constant {
        /// The speed.
        speed: f64,
    },
    /// `before` until `at` (in `t_r`), then `after` (= `u_s`).
    Step {
        /// Speed before.
        before: f64,
        /// Speed after.
        after: f64,
        /// Step time in `t_r`.
        at: f64,
    },
    /// `√2 u_rms cos(Ω t)` with `Ω = omega_td / t_d`, updated `updates_per_period` times a period.
    Harmonic {
        /// rms speed `u_s`.
        u_rms: f64,
        /// `Ω t_d` (Babic's groups: 0.5, 2, 8).
        omega_td: f64,
        /// Piecewise-constant updates per period.
        #[serde(default = "default_updates")]
        updates_per_period: f64,
    },
}

fn default_updates() -> f64 {
    400.0
}

/// A single large disk.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntruderSpec {
    /// Diameter ratio `φ = D/σ`.
    pub diameter_ratio: f64,
    /// Mass ratio `M/m` (default `φ²`: the same material).
    #[serde(default)]
    pub mass_ratio: Option<f64>,
    /// Starting height `y/L` of its centre (0: mid-plane; near ±1: next to a wall).
    #[serde(default)]
    pub height: f64,
}

/// Duration and sampling, in `t_r`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouetteRun {
    /// Total simulated time.
    pub duration: f64,
    /// Interval between samples (width-averaged series, tracers, intruder).
    pub sample_interval: f64,
    /// Window `[start, end]` over which the strip profiles and the summary are averaged.
    pub profile_window: [f64; 2],
    /// Strip thickness `Δy` (σ).
    #[serde(default = "default_strip")]
    pub strip: f64,
    /// Number of tracer disks whose trajectories are written.
    #[serde(default)]
    pub tracers: usize,
    /// Phase bins for cyclic flows' limit cycles (0: none).
    #[serde(default)]
    pub phase_bins: usize,
    /// Initial temperature in units of `w_s²`.
    #[serde(default = "one")]
    pub temperature: f64,
    /// Random seed.
    #[serde(default)]
    pub seed: u64,
}

fn default_strip() -> f64 {
    0.25
}

fn one() -> f64 {
    1.0
}

/// Babic's scales of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Scales {
    /// Wall-speed scale `u_s`.
    pub u_s: f64,
    /// `w_s = σ u_s/(L√η)`.
    pub w_s: f64,
    /// `t_r = L/(√η u_s)`.
    pub t_r: f64,
    /// `t_d = L³√η/(σ² u_s)`.
    pub t_d: f64,
    /// `ε = (1 − e)(L/σ)²`.
    pub epsilon: f64,
    /// Shear-stress scale `ρ_s w_s u_s σ/L` (`ρ_s = 4m/(πσ²)`).
    pub stress: f64,
    /// Normal-stress scale `ρ_s w_s²`.
    pub normal_stress: f64,
}

impl CouetteScene {
    /// Parses and validates a scene with `key=value` overrides.
    pub fn parse(text: &str, source_name: &str, overrides: &[String]) -> Result<Self> {
        let scene: Self = crate::scene::parse_toml(text, source_name, overrides)?;
        scene.validate()?;
        Ok(scene)
    }

    /// Reads a scene file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, &path.display().to_string(), overrides)
    }

    /// Whether a TOML text is a Couette scene (has a `[channel]` table).
    pub fn is_couette(text: &str) -> bool {
        text.parse::<toml::Table>()
            .is_ok_and(|t| t.contains_key("channel"))
    }

    /// Checks every value; errors name the key.
    pub fn validate(&self) -> Result<()> {
        let c = &self.channel;
        let pos = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 && v < 1e100 {
                Ok(())
            } else {
                Err(Error::scene(k, v, "a finite number > 0"))
            }
        };
        pos("channel.half_width", c.half_width)?;
        pos("channel.length", c.length)?;
        if c.half_width < 1.0 || c.length < 3.0 {
            return Err(Error::scene(
                "channel",
                format!("L {} Lx {}", c.half_width, c.length),
                "L ≥ 1 and Lx ≥ 3 diameters",
            ));
        }
        if !(c.area_fraction > 0.0 && c.area_fraction < 0.8) {
            return Err(Error::scene(
                "channel.area_fraction",
                c.area_fraction,
                "a number in (0, 0.8)",
            ));
        }
        if !(c.restitution >= 0.0 && c.restitution < 1.0) {
            return Err(Error::scene(
                "channel.restitution",
                c.restitution,
                "a number in [0, 1) (Babic's scales need e < 1)",
            ));
        }
        if !(c.bump_diameter.is_finite() && c.bump_diameter >= 0.0) {
            return Err(Error::scene(
                "channel.bump_diameter",
                c.bump_diameter,
                "a number ≥ 0",
            ));
        }
        let r = &self.run;
        pos("run.duration", r.duration)?;
        pos("run.sample_interval", r.sample_interval)?;
        pos("run.strip", r.strip)?;
        pos("run.temperature", r.temperature)?;
        if let Some(tc) = c.tc {
            pos("channel.tc", tc)?;
        }
        let [a, b] = r.profile_window;
        if !(a >= 0.0 && b > a && b <= r.duration) {
            return Err(Error::scene(
                "run.profile_window",
                format!("[{a}, {b}]"),
                "[start, end] with 0 ≤ start < end ≤ duration",
            ));
        }
        if r.duration / r.sample_interval > 1e7 {
            return Err(Error::scene(
                "run.sample_interval",
                r.sample_interval,
                "at most 1e7 samples per run",
            ));
        }
        if let Some(i) = &self.intruder {
            pos("intruder.diameter_ratio", i.diameter_ratio)?;
            if i.diameter_ratio >= c.half_width {
                return Err(Error::scene(
                    "intruder.diameter_ratio",
                    i.diameter_ratio,
                    "below the half-width L",
                ));
            }
            if let Some(m) = i.mass_ratio {
                pos("intruder.mass_ratio", m)?;
            }
            if i.height.is_nan() || i.height.abs() > 1.0 {
                return Err(Error::scene("intruder.height", i.height, "in [-1, 1]"));
            }
        }
        if let SpeedSpec::Harmonic {
            updates_per_period, ..
        } = self.wall_speed
            && (updates_per_period.is_nan() || updates_per_period < 2.0 * std::f64::consts::PI)
        {
            return Err(Error::scene(
                "wall_speed.updates_per_period",
                updates_per_period,
                "at least 2π",
            ));
        }
        self.boundary().validate()
    }

    /// The scales `u_s`, `w_s`, `t_r`, `t_d`.
    pub fn scales(&self) -> Scales {
        let c = &self.channel;
        let u_s = match self.wall_speed {
            SpeedSpec::Constant { speed } => speed,
            SpeedSpec::Step { after, .. } => after,
            SpeedSpec::Harmonic { u_rms, .. } => u_rms,
        }
        .abs();
        let (l, eta) = (c.half_width, 1.0 - c.restitution);
        let w_s = u_s / (l * eta.sqrt());
        Scales {
            u_s,
            w_s,
            t_r: l / (eta.sqrt() * u_s),
            t_d: l.powi(3) * eta.sqrt() / u_s,
            epsilon: eta * l * l,
            stress: 4.0 / std::f64::consts::PI * w_s * u_s / l,
            normal_stress: 4.0 / std::f64::consts::PI * w_s * w_s,
        }
    }

    /// Height of the box between the walls' lines: `2L + σ + d`.
    pub fn box_height(&self) -> f64 {
        2.0 * self.channel.half_width + 1.0 + self.channel.bump_diameter
    }

    /// The walls as an engine boundary.
    pub fn boundary(&self) -> Walls {
        let c = &self.channel;
        let sc = self.scales();
        let program = |sign: f64| match self.wall_speed {
            SpeedSpec::Constant { speed } => WallSpeed::Constant {
                speed: sign * speed,
            },
            SpeedSpec::Step { before, after, at } => WallSpeed::Step {
                before: sign * before,
                after: sign * after,
                at: at * sc.t_r,
            },
            SpeedSpec::Harmonic {
                u_rms,
                omega_td,
                updates_per_period,
            } => {
                let omega = omega_td / sc.t_d;
                WallSpeed::Harmonic {
                    amplitude: sign * std::f64::consts::SQRT_2 * u_rms,
                    omega,
                    interval: 2.0 * std::f64::consts::PI / (omega * updates_per_period),
                }
            }
        };
        let wall = |sign: f64| Wall {
            restitution: c.wall_restitution.unwrap_or(c.restitution),
            tangential: c.tangential,
            bumps: (c.bump_diameter > 0.0).then_some(Bumps {
                diameter: c.bump_diameter,
                gap: c.bump_gap,
                offset: 0.0,
            }),
            speed: program(sign),
        };
        Walls {
            size: [c.length, self.box_height()],
            walls: [wall(-1.0), wall(1.0)],
        }
    }

    /// Species (flow disks, then the intruder) and their counts.
    pub fn species(&self) -> (Vec<Species>, Vec<usize>) {
        let c = &self.channel;
        let solid = c.area_fraction * 2.0 * c.half_width * c.length;
        let disk = std::f64::consts::FRAC_PI_4;
        let mut species = vec![Species {
            diameter: 1.0,
            mass: 1.0,
        }];
        match &self.intruder {
            None => (species, vec![(solid / disk).round() as usize]),
            Some(i) => {
                let d = i.diameter_ratio;
                species.push(Species {
                    diameter: d,
                    mass: i.mass_ratio.unwrap_or(d * d),
                });
                let small = ((solid - disk * d * d) / disk).round().max(0.0) as usize;
                (species, vec![small, 1])
            }
        }
    }
}

/// Initial particles: flow disks (lattice or random), the intruder at its height with the
/// overlapping flow disks removed; velocities Gaussian at `T0` with zero momentum.
fn initial_particles(scene: &CouetteScene, walls: &Walls) -> Result<Vec<Particle>> {
    let (species, counts) = scene.species();
    let Some(intruder) = &scene.intruder else {
        let t0 = scene.run.temperature * scene.scales().w_s.powi(2);
        return crate::init::particles(walls, &species, &counts, t0, scene.run.seed);
    };
    let mut rng = crate::init::rng(scene.run.seed);
    let d = intruder.diameter_ratio;
    let ly = walls.size[1];
    let band = crate::boundary::Boundary::placement_band(walls, 0.5);
    let centre = [
        0.5 * walls.size[0],
        (0.5 * ly + intruder.height * scene.channel.half_width).clamp(
            crate::boundary::Boundary::placement_band(walls, 0.5 * d)[0],
            crate::boundary::Boundary::placement_band(walls, 0.5 * d)[1],
        ),
    ];
    // Extra flow disks for the intruder's area (and its excluded shell), then dropped.
    let shell = std::f64::consts::PI * (0.5 * d + 0.5).powi(2);
    let density = counts[0] as f64 / (walls.size[0] * (band[1] - band[0]));
    let extra = (1.5 * shell * density).ceil() as usize + 4;
    let sizes = vec![1.0; counts[0] + extra];
    let mut pos = crate::init::positions(&sizes, [walls.size[0], band[1] - band[0]], &mut rng)?;
    for p in &mut pos {
        p[1] += band[0];
    }
    pos.retain(|p| {
        let dx = crate::boundary::fold_centered(p[0] - centre[0], walls.size[0]);
        (dx * dx + (p[1] - centre[1]).powi(2)).sqrt() >= 0.5 * (d + 1.0) * (1.0 + 1e-9)
    });
    if pos.len() < counts[0] {
        return Err(Error::InfeasiblePacking(format!(
            "could not place {} flow disks around the intruder",
            counts[0]
        )));
    }
    pos.truncate(counts[0]);
    pos.push(centre);
    let masses: Vec<f64> = (0..pos.len())
        .map(|i| species[usize::from(i == counts[0])].mass)
        .collect();
    let t0 = scene.run.temperature * scene.scales().w_s.powi(2);
    let vel = crate::init::velocities(walls, &pos, &masses, t0, &mut rng);
    Ok(pos
        .into_iter()
        .zip(vel)
        .enumerate()
        .map(|(i, (position, velocity))| Particle {
            position,
            velocity,
            species: u32::from(i == counts[0]),
        })
        .collect())
}

/// Width-averaged values over one sample interval.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct WidthAverage {
    /// Time in `t_r`.
    pub time: f64,
    /// `w̄/w_s`, `w̄ = √T̄` with `T̄` the mass-weighted mean strip temperature.
    pub w: f64,
    /// `S_yx* = −P_xy/(ρ_s w_s u_s σ/L)` averaged over the channel (kinetic + collisional).
    pub shear_stress: f64,
    /// `S_yy* = P_yy/(ρ_s w_s²)`.
    pub normal_stress: f64,
    /// Shear stress from the force on the top wall, same scale.
    pub wall_shear_stress: f64,
    /// Top wall speed / `u_s`.
    pub wall_speed: f64,
}

/// Strip profile across the channel over the profile window.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Profile {
    /// Strip centres `y/L` (channel coordinate).
    pub y: Vec<f64>,
    /// Concentration `c`.
    pub concentration: Vec<Estimate>,
    /// Mean velocity `u/u_s`.
    pub velocity: Vec<Estimate>,
    /// Transverse velocity `v/u_s`.
    pub transverse: Vec<Estimate>,
    /// `w/w_s`.
    pub w: Vec<Estimate>,
    /// `S_xx*`, `S_yx*`, `S_yy*` (kinetic + collisional, scales and signs as in [`WidthAverage`]).
    pub stress: [Vec<Estimate>; 3],
}

/// What a Couette run measured and cost.
#[derive(Clone, Debug, Serialize)]
pub struct CouetteSummary {
    /// Scene name.
    pub scene: String,
    /// Whether the run reached its duration (not interrupted).
    pub complete: bool,
    /// Particles (flow disks + intruder).
    pub n_particles: usize,
    /// Babic's scales.
    pub scales: Scales,
    /// Simulated time in `t_r`.
    pub time: f64,
    /// Binary collisions.
    pub collisions: u64,
    /// Events by kind.
    pub events: crate::engine::EventCounts,
    /// Non-collision events per collision.
    pub events_per_collision: f64,
    /// Collisions per second of wall-clock time in the event loop.
    pub collisions_per_second: f64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// Over the profile window: `w̄/w_s`.
    pub w: Estimate,
    /// `S_yx*` (channel average).
    pub shear_stress: Estimate,
    /// `S_yy*`.
    pub normal_stress: Estimate,
    /// `S_yx*` from the force on the top wall.
    pub wall_shear_stress: Estimate,
    /// Concentration at the centre line (strips within one σ) and next to the walls (strips
    /// within one σ of `±L`).
    pub concentration_centre: Estimate,
    /// See [`Self::concentration_centre`].
    pub concentration_wall: Estimate,
    /// Energy dissipated in collisions and at the walls over the window, per unit time,
    /// against the work done by the walls (they balance in a steady state).
    pub dissipation_rate: f64,
    /// Power put in by the walls.
    pub wall_power: f64,
    /// Intruder: mean height `y/L`, its rms transverse velocity `/w_s`, rms force `/(m w_s²/σ)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intruder: Option<[Estimate; 3]>,
}

/// Everything a Couette run produced.
#[derive(Clone, Debug)]
pub struct CouetteRunOutput {
    /// The summary.
    pub summary: CouetteSummary,
    /// Width-averaged series, one row per sample.
    pub series: Vec<WidthAverage>,
    /// Strip profile over the window.
    pub profile: Profile,
    /// Tracer trajectories: per tracer, per sample, `[x (unwrapped), y]` in σ (channel y).
    pub tracers: Vec<Vec<[f64; 2]>>,
    /// Intruder per sample: `[t/t_r, x (unwrapped), y, v_x, v_y, F_x, F_y]`.
    pub intruder: Vec<[f64; 7]>,
    /// Phase-averaged limit cycle (cyclic flows): `[phase, w/w_s, S_yx*, S_yy*]`.
    pub cycle: Vec<[f64; 4]>,
}

/// Runs a Couette scene; `progress(done, total)` in `t_r`.
pub fn run(scene: &CouetteScene, progress: &mut dyn FnMut(f64, f64)) -> Result<CouetteRunOutput> {
    scene.validate()?;
    let e = scene.channel.restitution;
    match scene.channel.tc {
        Some(tc) => run_with(scene, TcModel { e, tc }, progress),
        None => run_with(scene, ConstantRestitution { e }, progress),
    }
}

fn run_with<L: CollisionLaw>(
    scene: &CouetteScene,
    law: L,
    progress: &mut dyn FnMut(f64, f64),
) -> Result<CouetteRunOutput> {
    let start = Instant::now();
    let walls = scene.boundary();
    let sc = scene.scales();
    let (species, counts) = scene.species();
    let particles = initial_particles(scene, &walls)?;
    let options = EngineOptions {
        cell_size: scene.engine.cell_size,
        reorder: scene.engine.reorder,
        ..EngineOptions::default()
    };
    let mut sim: Simulation<Walls, L> = Simulation::new(walls, law, &species, &particles, options)?;
    let n = particles.len();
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
    let mut flux = StripFlux::new(strips, intruder_id);
    let dt = scene.run.sample_interval * sc.t_r;
    let samples = (scene.run.duration / scene.run.sample_interval).round() as usize;
    let [w0, w1] = scene.run.profile_window;
    let tracer_ids: Vec<usize> = (0..scene.run.tracers.min(counts[0])).collect();
    let mut out = CouetteRunOutput {
        summary: empty_summary(scene, n, sc),
        series: Vec::with_capacity(samples),
        profile: Profile::default(),
        tracers: vec![Vec::with_capacity(samples); tracer_ids.len()],
        intruder: Vec::new(),
        cycle: Vec::new(),
    };
    // Per-sample strip values inside the profile window, for block errors.
    let mut strip_samples: Vec<[Vec<f64>; 7]> = vec![Default::default(); count];
    let mut window: Vec<WidthAverage> = Vec::new();
    let (mut dissipated, mut work, mut window_time) = (0.0, 0.0, 0.0);
    let mut last: Vec<[f64; 2]> = Vec::new();
    let mut unwrap_shift: Vec<f64> = vec![0.0; n];
    let mut intruder_samples: [Vec<f64>; 3] = Default::default();
    let loop_start = Instant::now();
    let mut complete = true;
    for k in 1..=samples {
        if crate::run::stop_requested() {
            complete = false;
            break;
        }
        flux.reset();
        let t = k as f64 * dt;
        let u_top = sim.wall_speeds()[1];
        let x_before = sim.wall_displacements();
        sim.run_until(t, &mut flux)?;
        let x_after = sim.wall_displacements();
        let parts = sim.particles_at(t);
        // Unwrapped x for tracers and the intruder.
        if last.is_empty() {
            last = parts.iter().map(|p| p.position).collect();
        }
        for (i, p) in parts.iter().enumerate() {
            let jump = p.position[0] - last[i][0];
            unwrap_shift[i] -= lx * (jump / lx).round();
            last[i] = p.position;
        }
        let kin = KineticStrips::compute(&strips, &parts, &species);
        let area = lx * strips.dy;
        let (mut pm, mut pxy, mut pyy, mut mass, mut trace) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &j in &in_channel {
            let s = kin.peculiar_second(j);
            let c = flux.collisional[j];
            pxy += s[1] + c[1] / dt;
            pyy += s[2] + c[2] / dt;
            mass += kin.mass[j];
            trace += s[0] + s[2];
            pm += 1.0;
        }
        let channel_area = area * pm;
        // x momentum the top wall puts into the flow per unit length and time.
        let top_force = flux.wall_impulse[1][0] / (lx * dt);
        let row = WidthAverage {
            time: t / sc.t_r,
            w: (0.5 * trace / mass).sqrt() / sc.w_s,
            shear_stress: -pxy / channel_area / sc.stress,
            normal_stress: pyy / channel_area / sc.normal_stress,
            wall_shear_stress: top_force / sc.stress,
            wall_speed: u_top / sc.u_s,
        };
        out.series.push(row);
        for (tr, &id) in out.tracers.iter_mut().zip(&tracer_ids) {
            let p = parts[id].position;
            tr.push([p[0] + unwrap_shift[id], p[1] - mid]);
        }
        if let (Some(id), Some((_, f))) = (intruder_id, flux.watch) {
            let p = parts[id as usize];
            out.intruder.push([
                t / sc.t_r,
                p.position[0] + unwrap_shift[id as usize],
                p.position[1] - mid,
                p.velocity[0],
                p.velocity[1],
                f[0] / dt,
                f[1] / dt,
            ]);
        }
        let now = t / sc.t_r;
        if now > w0 && now <= w1 + 1e-9 {
            window.push(row);
            dissipated += flux.dissipation + flux.wall_dissipation;
            // Power of the walls: force they exert times their speed (mean over the interval).
            for (w, xs) in flux.wall_impulse.iter().zip(x_after.iter().zip(&x_before)) {
                let mean_speed = crate::boundary::fold_centered(xs.0 - xs.1, lx) / dt;
                work += w[0] * mean_speed;
            }
            window_time += dt;
            for (j, samples) in strip_samples.iter_mut().enumerate() {
                let s = kin.peculiar_second(j);
                let c = flux.collisional[j];
                let v = kin.velocity(j);
                let vals = [
                    kin.concentration(&strips, j),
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
            }
            if let Some(id) = intruder_id {
                let p = parts[id as usize];
                let f = flux.watch.map_or([0.0; 2], |w| w.1);
                intruder_samples[0].push((p.position[1] - mid) / l);
                intruder_samples[1].push(p.velocity[1].powi(2) / sc.w_s.powi(2));
                intruder_samples[2]
                    .push((f[0].powi(2) + f[1].powi(2)) / dt.powi(2) / sc.w_s.powi(4));
            }
        }
        progress(now, scene.run.duration);
    }
    let loop_seconds = loop_start.elapsed().as_secs_f64();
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
        complete,
        time: sim.time() / sc.t_r,
        collisions: c.collision,
        events: c,
        events_per_collision: (c.total() - c.collision) as f64 / c.collision.max(1) as f64,
        collisions_per_second: c.collision as f64 / loop_seconds,
        wall_seconds: start.elapsed().as_secs_f64(),
        w: col(|r| r.w),
        shear_stress: col(|r| r.shear_stress),
        normal_stress: col(|r| r.normal_stress),
        wall_shear_stress: col(|r| r.wall_shear_stress),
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
    Ok(out)
}

fn empty_summary(scene: &CouetteScene, n: usize, scales: Scales) -> CouetteSummary {
    let nan = block_average(&[]);
    CouetteSummary {
        scene: scene.name.clone(),
        complete: false,
        n_particles: n,
        scales,
        time: 0.0,
        collisions: 0,
        events: Default::default(),
        events_per_collision: 0.0,
        collisions_per_second: 0.0,
        wall_seconds: 0.0,
        w: nan,
        shear_stress: nan,
        normal_stress: nan,
        wall_shear_stress: nan,
        concentration_centre: nan,
        concentration_wall: nan,
        dissipation_rate: 0.0,
        wall_power: 0.0,
        intruder: None,
    }
}

fn profile(strips: &Strips, mid: f64, l: f64, samples: &[[Vec<f64>; 7]]) -> Profile {
    let mut p = Profile::default();
    for (j, s) in samples.iter().enumerate() {
        if s[0].is_empty() {
            continue;
        }
        p.y.push((strips.centre(j) - mid) / l);
        let e: Vec<Estimate> = s.iter().map(|x| block_average(x)).collect();
        p.concentration.push(e[0]);
        p.velocity.push(e[1]);
        p.transverse.push(e[2]);
        p.w.push(e[3]);
        for a in 0..3 {
            p.stress[a].push(e[4 + a]);
        }
    }
    p
}

/// Bins window samples by the wall's phase `Ω t mod 2π` (`omega` per `t_r`).
fn phase_average(window: &[WidthAverage], omega: f64, bins: usize) -> Vec<[f64; 4]> {
    let mut acc = vec![[0.0; 4]; bins];
    let tau = 2.0 * std::f64::consts::PI;
    for r in window {
        let phase = (omega * r.time).rem_euclid(tau);
        let b = ((phase / tau * bins as f64) as usize).min(bins - 1);
        acc[b][0] += 1.0;
        acc[b][1] += r.w;
        acc[b][2] += r.shear_stress;
        acc[b][3] += r.normal_stress;
    }
    acc.iter()
        .enumerate()
        .filter(|(_, a)| a[0] > 0.0)
        .map(|(b, a)| {
            [
                (b as f64 + 0.5) / bins as f64 * tau,
                a[1] / a[0],
                a[2] / a[0],
                a[3] / a[0],
            ]
        })
        .collect()
}

/// Writes `summary.json`, `series.npy` (`[t/t_r, w/w_s, S_yx*, S_yy*, wall S_yx*, u_w/u_s]`),
/// `profile.json`, `tracers.npy`, `intruder.npy`, `cycle.npy` and PNG plots into `dir`.
pub fn write(out: &CouetteRunOutput, dir: &Path, plots: bool) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let json = |name: &str, v: String| crate::io::write_atomic(&dir.join(name), v.as_bytes());
    let pretty = |v: &dyn ErasedJson| v.pretty();
    json("summary.json", pretty(&out.summary))?;
    json("profile.json", pretty(&out.profile))?;
    let rows: Vec<f64> = out
        .series
        .iter()
        .flat_map(|r| {
            [
                r.time,
                r.w,
                r.shear_stress,
                r.normal_stress,
                r.wall_shear_stress,
                r.wall_speed,
            ]
        })
        .collect();
    crate::npy::write_f64(&dir.join("series.npy"), &[out.series.len(), 6], &rows)?;
    if !out.tracers.is_empty() {
        let flat: Vec<f64> = out.tracers.iter().flatten().flatten().copied().collect();
        let shape = [out.tracers.len(), out.tracers[0].len(), 2];
        crate::npy::write_f64(&dir.join("tracers.npy"), &shape, &flat)?;
    }
    if !out.intruder.is_empty() {
        let flat: Vec<f64> = out.intruder.iter().flatten().copied().collect();
        crate::npy::write_f64(&dir.join("intruder.npy"), &[out.intruder.len(), 7], &flat)?;
    }
    if !out.cycle.is_empty() {
        let flat: Vec<f64> = out.cycle.iter().flatten().copied().collect();
        crate::npy::write_f64(&dir.join("cycle.npy"), &[out.cycle.len(), 4], &flat)?;
    }
    if plots {
        use crate::plot::{Series, lines};
        let p = &out.profile;
        let pts = |v: &[Estimate]| p.y.iter().zip(v).map(|(y, e)| (*y, e.mean)).collect();
        lines(
            &dir.join("profile_w.png"),
            "steady strip profile",
            "y / L",
            "w / w_s",
            &[Series::line("w/w_s", pts(&p.w))],
        )?;
        lines(
            &dir.join("profile_c_u.png"),
            "steady strip profile",
            "y / L",
            "c, u/u_s",
            &[
                Series::line("c", pts(&p.concentration)),
                Series::line("u/u_s", pts(&p.velocity)),
            ],
        )?;
        let s = |f: fn(&WidthAverage) -> f64| out.series.iter().map(|r| (r.time, f(r))).collect();
        lines(
            &dir.join("series.png"),
            "width averages",
            "t / t_r",
            "scaled",
            &[
                Series::line("w/w_s", s(|r| r.w)),
                Series::line("S_yx*", s(|r| r.shear_stress)),
                Series::line("S_yy*", s(|r| r.normal_stress)),
            ],
        )?;
    }
    Ok(())
}

/// Pretty JSON of plain data (object-safe, so one closure serves every type).
trait ErasedJson {
    fn pretty(&self) -> String;
}

impl<T: Serialize> ErasedJson for T {
    fn pretty(&self) -> String {
        serde_json::to_string_pretty(self).expect("plain data serializes")
    }
}
