//! Chute scenes: the incline, its base, the hold-up, the run; in units of the disk diameter and gravity.

use crate::error::{Error, Result};
use crate::model::particle::Species;
use crate::model::wall::{Bumps, Chute, Wall, WallSpeed};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Azanza, Chevoir & Moucheront's chute (Strumendo & Canu's Table II), bundled.
pub const AZANZA: &str = include_str!("../../../data/scenes/chute_azanza.toml");
/// Drake's chute (Strumendo & Canu's Table II), bundled.
pub const DRAKE: &str = include_str!("../../../data/scenes/chute_drake.toml");
/// A steady flow of 2000 disks on Azanza's base at 0.19 rad, bundled.
pub const STEADY: &str = include_str!("../../../data/scenes/chute_steady.toml");

/// Blocks of a chute run's profile window: profile errors are the spread of the blocks'
/// profiles (the run's memory holds a profile per block).
pub const BLOCKS: usize = 10;

/// A chute scene. Lengths are in disk diameters `D`, times in `√(D/g)`, velocities in
/// `√(gD)`, temperatures in `gD`, the disks' mass is 1. Every key is documented in
/// `data/scenes/chute_azanza.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChuteScene {
    /// Short name, used for the output folder.
    pub name: String,
    /// The incline, its base and the disks on it.
    pub chute: ChuteSpec,
    /// Duration and sampling.
    pub run: ChuteRun,
    /// The experiment's scales, to report results in SI units too.
    #[serde(default)]
    pub experiment: Option<Experiment>,
    /// Engine tuning (cost only).
    #[serde(default)]
    pub engine: crate::scenes::spec::EngineSpec,
    /// Trajectories (see [`crate::io::trajectory`]; `every` in `√(D/g)`).
    #[serde(default)]
    pub output: Option<crate::io::trajectory::OutputSpec>,
}

/// The incline and the disks on it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChuteSpec {
    /// Inclination `θ` of the base to the horizontal, radians.
    pub angle: f64,
    /// Period along the chute, `Lx` (in `D`).
    pub length: f64,
    /// Hold-up: disks per unit length of chute (`N = holdup · Lx`).
    pub holdup: f64,
    /// Disk–disk restitution `e`.
    pub restitution: f64,
    /// Disk–base restitution (default `e`).
    #[serde(default)]
    pub base_restitution: Option<f64>,
    /// Tangential restitution `β` of disk–disk collisions (see [`crate::model::spin`]): −1 smooth
    /// (the default: no spin) … +1 perfectly rough; with `friction`, Walton's cap `β0`.
    #[serde(
        default = "crate::model::spin::smooth_beta",
        skip_serializing_if = "crate::model::spin::is_smooth_beta"
    )]
    #[schemars(extend("default" = -1.0))]
    pub tangential_restitution: f64,
    /// Walton's friction coefficient `μ` of disk–disk collisions; absent: constant `β`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// Rough disks against the base (its bumps, or a flat base): their tangential
    /// restitution (default `tangential_restitution`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_tangential_restitution: Option<f64>,
    /// Rough disks against the base: Walton's friction coefficient (default `friction`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_friction: Option<f64>,
    /// Reduced moment of inertia `q = 4I/(mσ²)` of the disks, in `(0, 1]`; absent: ½ (a
    /// uniform disk).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<f64>,
    /// Diameter of the base's fixed bumps (0: a flat, smooth base).
    #[serde(default)]
    pub bump_diameter: f64,
    /// Gap between neighbouring bumps (0: touching).
    #[serde(default)]
    pub bump_gap: f64,
    /// TC model duration `t_c` (in `√(D/g)`) against inelastic collapse; it covers base
    /// contacts too. Absent: none.
    #[serde(default)]
    pub tc: Option<f64>,
    /// Normal speed below which collisions (and base contacts) are elastic, the other
    /// protection against collapse (not with `tc`). Absent: none.
    #[serde(default)]
    pub g_min: Option<f64>,
    /// Height of the cell grid (in `D`; disks above it share the top row of cells, so this
    /// is a cost setting only). Absent: three times the height of the hold-up at solid
    /// fraction 0.5, at least 10.
    #[serde(default)]
    pub grid_height: Option<f64>,
    /// Sidewalls: the glass plates of a channel one disk wide, which thin-channel
    /// experiments have and a 2D chute does not (see [`crate::model::plates`]). Absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sidewalls: Option<Sidewalls>,
}

/// A model of the sidewalls' friction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Sidewalls {
    /// Collision-triggered plate friction: right after every collision (disk–disk, both
    /// partners, and disk–base) a disk loses `Δp = −min(μ_w′ J_n, m|v′|) v̂′` to the plates
    /// (`J_n` the contact's normal impulse, `v′` the velocity after it). No events of its own.
    CollisionFriction {
        /// The effective plate friction `μ_w′` (0: no loss).
        friction: f64,
    },
    /// Plate contacts at random times: every disk touches a plate at the times of a Poisson
    /// process of rate `λ`, each contact a Coulomb kick `Δv = −min(a_w/λ, |v|) v̂`; as
    /// `λ → ∞`, a constant Coulomb retardation `a_w` against each disk's velocity. The
    /// contacts are events of their own (exact flights between them).
    RandomContacts {
        /// `λ`, plate contacts per disk per `√(D/g)`.
        rate: f64,
        /// `a_w`, the mean deceleration of a moving disk, in `g` (0: no loss).
        retardation: f64,
    },
}

/// Duration and sampling, in `√(D/g)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChuteRun {
    /// Total simulated time.
    pub duration: f64,
    /// Interval between samples (flow velocity, energies; profiles inside the window).
    pub sample_interval: f64,
    /// Window `[start, end]` over which the profiles and the summary are averaged.
    pub profile_window: [f64; 2],
    /// Height bin of the profiles (in `D`).
    #[serde(default = "default_bin")]
    pub bin: f64,
    /// Height up to which profiles are written (in `D`); absent: the grid height.
    #[serde(default)]
    pub profile_height: Option<f64>,
    /// Initial granular temperature (in `gD`).
    #[serde(default = "one")]
    pub temperature: f64,
    /// Initial mean velocity along the chute (in `√(gD)`): a flowing start, so that a chute
    /// near its lowest flowing angle is not jammed by the first settling.
    #[serde(default)]
    pub initial_flow: f64,
    /// Random seed.
    #[serde(default)]
    pub seed: u64,
    /// Write a checkpoint (see [`crate::io::checkpoint`]) every this much simulated time (at
    /// the next sample); absent: only by the clock.
    #[serde(default)]
    pub checkpoint_every: Option<f64>,
    /// Write a checkpoint every this many wall-clock minutes (0: never by the clock).
    #[serde(default = "crate::scenes::spec::default_checkpoint_minutes")]
    pub checkpoint_minutes: f64,
    /// Wall-clock budget of each process's part of the run, minutes: the run writes a
    /// checkpoint and stops (`complete: false`, exit status 75) when the next sample
    /// interval would not fit in what is left; `run --resume` continues it with a fresh
    /// budget. Absent: no budget.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_wall_minutes: Option<f64>,
}

/// An experiment's scales.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Particle diameter `D`, metres.
    pub diameter_m: f64,
    /// Gravity, m/s² (default 9.81).
    #[serde(default = "standard_gravity")]
    pub gravity: f64,
}

fn default_bin() -> f64 {
    0.5
}

fn one() -> f64 {
    1.0
}

fn standard_gravity() -> f64 {
    9.81
}

impl ChuteScene {
    /// The scene as checkpoints and its run folder record it.
    pub(crate) fn text(&self) -> Result<crate::io::checkpoint::SceneText> {
        crate::scenes::spec::text_of(crate::scenes::Kind::Chute, &self.name, self)
    }

    /// Parses and validates a scene with `key=value` overrides.
    pub fn parse(text: &str, source_name: &str, overrides: &[String]) -> Result<Self> {
        let scene: Self = crate::scenes::spec::parse_toml(text, source_name, overrides)?;
        scene.validate()?;
        Ok(scene)
    }

    /// Reads a scene file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, &path.display().to_string(), overrides)
    }

    /// Number of disks, `holdup · Lx` rounded.
    pub fn n_particles(&self) -> usize {
        (self.chute.holdup * self.chute.length).round() as usize
    }

    /// The cell side in `D`: `engine.cell_size`, else one diameter, the smallest allowed (the
    /// engine's automatic choice assumes a uniform density and would put about three disks
    /// of the dense base layer, where most events happen, in each cell).
    pub fn cell_size(&self) -> f64 {
        self.engine.cell_size.unwrap_or(1.0)
    }

    /// The cell grid's height.
    pub fn grid_height(&self) -> f64 {
        self.chute.grid_height.unwrap_or_else(|| {
            let packed = self.chute.holdup * std::f64::consts::FRAC_PI_4 / 0.5;
            (3.0 * packed + self.base_reach()).max(10.0)
        })
    }

    /// Height above the bumps' centre line at which a disk touches the base.
    pub fn base_reach(&self) -> f64 {
        0.5 * (1.0 + self.chute.bump_diameter)
    }

    /// The base wall.
    pub fn base(&self) -> Wall {
        let c = &self.chute;
        Wall {
            restitution: c.base_restitution.unwrap_or(c.restitution),
            tangential: -1.0,
            rough: self.base_roughness(),
            bumps: (c.bump_diameter > 0.0).then_some(Bumps {
                diameter: c.bump_diameter,
                gap: c.bump_gap,
                offset: 0.0,
            }),
            speed: WallSpeed::Constant { speed: 0.0 },
        }
    }

    /// The disks' tangential rule.
    pub fn roughness(&self) -> crate::model::spin::Roughness {
        crate::model::spin::Roughness {
            tangential_restitution: self.chute.tangential_restitution,
            friction: self.chute.friction,
        }
    }

    /// The base's tangential rule for rough disks (defaults: the disks' rule).
    pub fn base_roughness(&self) -> crate::model::spin::Roughness {
        let c = &self.chute;
        crate::model::spin::Roughness {
            tangential_restitution: c
                .base_tangential_restitution
                .unwrap_or(c.tangential_restitution),
            friction: c.base_friction.or(c.friction),
        }
    }

    /// The disks' reduced moment of inertia (`chute.inertia`, else ½).
    pub fn inertia(&self) -> f64 {
        self.chute
            .inertia
            .unwrap_or(crate::model::spin::UNIFORM_DISK)
    }

    /// The engine's boundary: gravity 1 along `(sin θ, −cos θ)`.
    pub fn boundary(&self) -> Chute {
        Chute::inclined(
            [self.chute.length, self.grid_height()],
            self.base(),
            self.chute.angle,
            1.0,
        )
    }

    /// The one species: unit diameter and mass.
    pub fn species(&self) -> [Species; 1] {
        [Species {
            diameter: 1.0,
            mass: 1.0,
        }]
    }

    /// What the run will hold in memory, by the key that sizes it.
    pub fn memory(&self) -> Vec<crate::runner::resources::Item> {
        use crate::runner::resources::{Item, cells, engine};
        let n = self.n_particles();
        let (cells, rows) = cells(
            [self.chute.length, self.grid_height()],
            n,
            1.0,
            Some(self.cell_size()),
        );
        let r = &self.run;
        let holdup = ("chute.holdup", self.chute.holdup);
        vec![
            engine(holdup, n, cells, rows),
            Item::new(holdup, "particle copies per sample", n as f64, 96.0),
            Item::new(
                ("run.sample_interval", r.sample_interval),
                "per-sample series",
                r.duration / r.sample_interval,
                56.0,
            ),
            Item::new(
                ("run.bin", r.bin),
                "profile bins",
                self.profile_height() / r.bin * BLOCKS as f64,
                72.0,
            ),
        ]
    }

    /// Refuses the scene if its run would hold more memory than `engine.memory_limit_gib`.
    pub fn check_memory(&self) -> Result<()> {
        crate::runner::resources::check(
            &self.memory(),
            crate::runner::resources::limit(self.engine.memory_limit_gib),
        )
    }

    /// The effective plate friction `μ_w′` of collision-triggered sidewalls (0: none).
    pub fn plate_friction(&self) -> f64 {
        match self.chute.sidewalls {
            Some(Sidewalls::CollisionFriction { friction }) => friction,
            _ => 0.0,
        }
    }

    /// The plate contacts at random times, if any (none when `a_w` = 0).
    pub fn plate_kicks(&self) -> Option<crate::model::plates::PlateKicks> {
        match self.chute.sidewalls {
            Some(Sidewalls::RandomContacts { rate, retardation }) if retardation > 0.0 => {
                Some(crate::model::plates::PlateKicks { rate, retardation })
            }
            _ => None,
        }
    }

    /// Checks every value; errors name the key.
    pub fn validate(&self) -> Result<()> {
        crate::model::validate::file_name(
            "name",
            &self.name,
            crate::model::validate::MAX_NAME_BYTES,
        )?;
        let c = &self.chute;
        let pos = crate::model::validate::positive_finite;
        if !(c.angle.is_finite() && c.angle >= 0.0 && c.angle < 1.5) {
            return Err(Error::scene(
                "chute.angle",
                c.angle,
                "an inclination in radians, 0 ≤ θ < 1.5",
            ));
        }
        pos("chute.length", c.length)?;
        if c.length < 4.0 {
            return Err(Error::scene(
                "chute.length",
                c.length,
                "at least 4 diameters",
            ));
        }
        pos("chute.holdup", c.holdup)?;
        if self.n_particles() == 0 || self.n_particles() > 50_000_000 {
            return Err(Error::scene(
                "chute.holdup",
                c.holdup,
                "a hold-up giving 1 to 5×10⁷ disks (holdup × length)",
            ));
        }
        let restitution = |key: &str, e: f64| {
            if (0.0..=1.0).contains(&e) {
                Ok(())
            } else {
                Err(Error::scene(key, e, "a number in [0, 1]"))
            }
        };
        restitution("chute.restitution", c.restitution)?;
        if let Some(e) = c.base_restitution {
            restitution("chute.base_restitution", e)?;
        }
        crate::model::spin::validate_inertia("chute.inertia", self.inertia())?;
        self.roughness()
            .validate(["chute.tangential_restitution", "chute.friction"])?;
        self.base_roughness()
            .validate(["chute.base_tangential_restitution", "chute.base_friction"])?;
        if let Some(Sidewalls::CollisionFriction { friction }) = c.sidewalls
            && !(friction.is_finite() && friction >= 0.0)
        {
            return Err(Error::scene(
                "chute.sidewalls.friction",
                friction,
                "an effective plate friction μ_w′ ≥ 0 (0: no loss)",
            ));
        }
        if let Some(Sidewalls::RandomContacts { rate, retardation }) = c.sidewalls {
            // Every value, not only those that give contacts (`plate_kicks`: a_w > 0).
            crate::model::plates::PlateKicks { rate, retardation }
                .check()
                .map_err(|(field, value)| {
                    let allowed = match field {
                        "rate" => "a rate λ > 0 of plate contacts per disk per √(D/g)",
                        _ => "a retardation a_w ≥ 0 in g (0: no loss)",
                    };
                    Error::scene(&format!("chute.sidewalls.{field}"), value, allowed)
                })?;
        }
        if !(c.bump_diameter.is_finite() && c.bump_diameter >= 0.0) {
            return Err(Error::scene(
                "chute.bump_diameter",
                c.bump_diameter,
                "a number ≥ 0 (0: flat base)",
            ));
        }
        if !(c.bump_gap.is_finite() && c.bump_gap >= 0.0) {
            return Err(Error::scene("chute.bump_gap", c.bump_gap, "a number ≥ 0"));
        }
        if c.bump_diameter > 0.0 {
            // The wall's keys come out as `chute.bump_diameter`, `chute.bump_gap`.
            self.base().validate("chute", c.length)?;
        }
        if let Some(tc) = c.tc {
            pos("chute.tc", tc)?;
        }
        if let Some(g) = c.g_min {
            pos("chute.g_min", g)?;
            if c.tc.is_some() {
                return Err(Error::scene(
                    "chute.g_min",
                    g,
                    "the TC model (chute.tc) or a speed threshold, not both",
                ));
            }
        }
        if let Some(h) = c.grid_height {
            pos("chute.grid_height", h)?;
            if h < 3.0 + self.base_reach() {
                return Err(Error::scene(
                    "chute.grid_height",
                    h,
                    "at least 3 diameters above the base",
                ));
            }
        }
        let r = &self.run;
        pos("run.duration", r.duration)?;
        pos("run.sample_interval", r.sample_interval)?;
        pos("run.bin", r.bin)?;
        pos("run.temperature", r.temperature)?;
        if !(r.initial_flow.is_finite() && r.initial_flow.abs() < 1e6) {
            return Err(Error::scene(
                "run.initial_flow",
                r.initial_flow,
                "a finite speed (√(gD))",
            ));
        }
        if let Some(h) = r.profile_height {
            pos("run.profile_height", h)?;
        }
        if self.profile_height() / r.bin > 1e5 {
            return Err(Error::scene("run.bin", r.bin, "at most 10⁵ bins"));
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
        if (b - a) / r.sample_interval < 20.0 {
            return Err(Error::scene(
                "run.sample_interval",
                r.sample_interval,
                "at least 20 samples in the profile window (for error bars)",
            ));
        }
        if let Some(x) = &self.experiment {
            pos("experiment.diameter_m", x.diameter_m)?;
            pos("experiment.gravity", x.gravity)?;
        }
        self.engine.validate()?;
        crate::runner::schedule::validate_schedule("run", self.checkpoint_schedule())?;
        crate::io::trajectory::validate(&self.output, "√(D/g)")?;
        // The disks must fit below the grid's top at a packing a placement can reach.
        let band = self.grid_height() - self.base_reach() - 0.5;
        let fill = self.n_particles() as f64 * std::f64::consts::FRAC_PI_4 / (c.length * band);
        if fill > 0.5 {
            return Err(Error::scene(
                "chute.grid_height",
                self.grid_height(),
                format!(
                    "a grid tall enough to place the disks at solid fraction ≤ 0.5 (it would be {fill:.2})"
                ),
            ));
        }
        Ok(())
    }

    /// When the run writes checkpoints (`run.checkpoint_every` in `√(D/g)`, `run.checkpoint_minutes`).
    pub fn checkpoint_schedule(&self) -> crate::runner::schedule::Schedule {
        crate::runner::schedule::Schedule {
            every: self.run.checkpoint_every,
            minutes: self.run.checkpoint_minutes,
            max_wall_minutes: self.run.max_wall_minutes,
        }
    }

    /// Height up to which profiles are written.
    pub fn profile_height(&self) -> f64 {
        self.run
            .profile_height
            .unwrap_or_else(|| self.grid_height())
    }

    /// The collision law the scene asks for.
    pub fn law(&self) -> crate::model::law::AnyLaw {
        let c = &self.chute;
        crate::model::law::AnyLaw::choose(c.restitution, c.tc, c.g_min)
    }

    /// Scene keys for the engine's collapse and stall advice.
    pub fn remedy_keys(&self) -> crate::error::RemedyKeys {
        crate::error::RemedyKeys {
            tc: "chute.tc",
            speed_threshold: Some("chute.g_min"),
            restitution: "chute.restitution",
            wall_restitution: Some("chute.base_restitution"),
        }
    }
}
