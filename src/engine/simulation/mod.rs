//! The event loop: disks advanced lazily, one pending event per particle, sliding cell rows.

use super::calendar::{Calendar, CalendarQueue};
use super::cells::{CellLists, CellSet, Grid, NONE};
use super::observer::{CollisionRecord, Observer};
use super::pages;
use super::prefetch::prefetch;
use super::stall::{StallWatch, Verdict};
use crate::error::{Error, Result};
use crate::model::boundary::{Boundary, fold, fold_centered};
use crate::model::geometry::{Vec2, collide, contact_time, contact_time_or_never};
use crate::model::law::CollisionLaw;
use crate::model::wall::{Wall, WallRecord, reflect};

mod audit;
mod checkpoint;
mod clock;
mod kinematics;
mod rough;
mod walls;
mod watchdogs;

pub use crate::model::particle::{Particle, Species};

/// Engine settings that change cost, never physics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EngineOptions {
    /// Cell side in units of the largest diameter of the disks kept in cells (≥ 1; a few
    /// much larger disks stay out of the cells, see `docs/engine.md`); `None`: chosen for about
    /// 0.57 particles per cell (3 diameters in System I), never below that diameter. Boxes
    /// too small for three such cells a side get three smaller ones.
    pub cell_size: Option<f64>,
    /// Rebase the clock (and re-sort particles by cell) every this many events per particle,
    /// or sooner when a disk could have travelled 16 box lengths or, under gravity, when
    /// `½ |g| t²` reaches a diameter (flights extrapolate from the clock's zero: see
    /// `docs/engine.md`).
    pub rebase_every: f64,
    /// Sort particles in memory by cell at construction and re-sort them at each rebase, for
    /// cache locality.
    pub reorder: bool,
    /// Start loading data before it is used — the plan and disk of the event the calendar
    /// expects next, the list heads and disks of a neighbourhood before its pair tests, the
    /// calendar's next bucket lists ([`Calendar::set_prefetch`]) — so that cache misses
    /// overlap. `None`: only above 16000 disks (in a small system
    /// everything is in cache already and the extra instructions cost a few per cent).
    pub prefetch: Option<bool>,
    /// Threads for the set-up's overlap check and first predictions (large systems only;
    /// the result does not depend on it). `None`: every available core.
    pub setup_threads: Option<usize>,
}

impl Default for EngineOptions {
    fn default() -> Self {
        Self {
            cell_size: None,
            rebase_every: 20.0,
            reorder: true,
            prefetch: None,
            setup_threads: None,
        }
    }
}

/// Event counts by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct EventCounts {
    /// Binary collisions executed.
    pub collision: u64,
    /// Cell crossings.
    pub cell_crossing: u64,
    /// Row-interface slides (sheared boxes only).
    pub row_slide: u64,
    /// Stale predictions re-made (partner changed before the predicted collision).
    pub stale: u64,
    /// Clock rebases.
    pub rebase: u64,
    /// Disk–wall contacts (flat surface or bump).
    #[serde(default)]
    pub wall: u64,
    /// Re-predictions of a disk's wall contact after it moved along the bumps.
    #[serde(default)]
    pub wall_recheck: u64,
    /// Changes of a wall's speed (steps and the harmonic program's updates).
    #[serde(default)]
    pub wall_update: u64,
}

impl EventCounts {
    /// All events.
    pub fn total(&self) -> u64 {
        self.collision
            + self.cell_crossing
            + self.row_slide
            + self.stale
            + self.rebase
            + self.wall
            + self.wall_recheck
            + self.wall_update
    }
}

/// What one call of [`Simulation::step`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// A collision between two particles.
    Collision,
    /// A particle crossed into another cell.
    CellCrossing,
    /// A row interface slid by one column.
    RowSlide,
    /// A stale prediction was redone.
    Stale,
    /// The clock was rebased.
    Rebase,
    /// A disk touched a wall or a bump.
    Wall,
    /// A disk's wall contact was re-predicted.
    WallRecheck,
    /// A wall changed speed.
    WallUpdate,
}

/// A particle's pending event other than a collision.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
enum Transit {
    /// Into the neighbouring cell on the given side.
    Cross(Side),
    /// Contact with wall 0 (bottom) or 1 (top).
    Wall(u8),
    /// Re-prediction of the wall contact after travelling along the bumps.
    WallRecheck,
}

/// The side of a cell a particle leaves by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
enum Side {
    XPlus,
    XMinus,
    YPlus,
    YMinus,
}

/// A disk's flight, half a cache line: all a pair test reads (with the radius, in mixtures).
///
/// Stored as the straight path's position at clock zero, `r₀ = r(t) − v t` (under gravity the
/// parabola's `r₀` and `v₀`, `r(t) = r₀ + v₀ t + ½ g t²`), so that no time stamp is needed and a
/// disk is moved only when its velocity changes; the clock's rebases keep `t` small.
#[repr(C, align(32))]
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Flight {
    /// Position at clock zero (x folded into the box when the flight is set).
    r0: Vec2,
    /// Velocity (at clock zero under gravity).
    v0: Vec2,
}

/// A disk's bookkeeping, read by its own events and when a plan naming it comes due.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Tag {
    /// Bumped whenever the velocity changes (the stall watchdog counts them).
    counter: u32,
    /// The [`Simulation::stamp`] of the last velocity change: a plan made at a later or
    /// equal stamp saw this flight, an earlier one is stale.
    changed: u32,
    species: u32,
    row: u32,
    col: u32,
    /// Consecutive rapid collisions (kept only by laws that can collapse).
    streak: u16,
    /// Time of the last collision, `-∞` before the first (kept only by laws that track
    /// history). Here rather than in an array of its own: a collision reads both disks'
    /// entries anyway.
    last_collision: f64,
}

/// A disk's pending events and bookkeeping, one cache line: what each of its own events
/// reads and writes besides its flight.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Entry {
    plan: Plan,
    tag: Tag,
}

const _: () = assert!(
    std::mem::size_of::<Entry>() == 64,
    "an entry is one cache line"
);

/// A particle's pending events: its best collision candidate and its next cell crossing.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Plan {
    collision: f64,
    crossing: f64,
    partner: u32,
    /// [`Simulation::stamp`] when the collision candidate was found: it is current while
    /// the partner's `changed` is not later (no read of the partner when predicting).
    predicted: u32,
    /// Bump hit by a pending wall contact (`NONE`: the flat surface).
    wall_target: u32,
    transit: Transit,
}

const NO_PLAN: Plan = Plan {
    collision: f64::INFINITY,
    crossing: f64::INFINITY,
    partner: NONE,
    predicted: 0,
    wall_target: NONE,
    transit: Transit::Cross(Side::XPlus),
};

/// A wall's motion: its configuration and where its piecewise-constant program stands.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct WallState {
    wall: Wall,
    /// The wall line's height and its unit normal's y component (into the flow).
    y: f64,
    normal: f64,
    /// Tangential displacement `x` at clock `since`, and the current speed.
    x: f64,
    since: f64,
    speed: f64,
    /// Current segment of the speed program and its absolute end time.
    segment: u64,
    end: f64,
    /// Bump count, pitch and radius (count 0: flat).
    bumps: u32,
    pitch: f64,
    bump_radius: f64,
}

impl WallState {
    fn new(wall: Wall, y: f64, normal: f64, lx: f64) -> Self {
        let (speed, end) = wall.speed.segment(0);
        let (bumps, pitch) = wall.bump_count(lx).unwrap_or((0, lx));
        Self {
            wall,
            y,
            normal,
            x: wall.bumps.map_or(0.0, |b| b.offset),
            since: 0.0,
            speed,
            segment: 0,
            end,
            bumps,
            pitch,
            bump_radius: wall.bumps.map_or(0.0, |b| 0.5 * b.diameter),
        }
    }

    /// x of bump 0 at clock `t`.
    #[inline(always)]
    fn displacement(&self, t: f64) -> f64 {
        self.x + self.speed * (t - self.since)
    }
}

#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct SpeciesData {
    radius: f64,
    inv_mass: f64,
}

/// Row speeds of the linear profile between the walls' current speeds.
fn wall_profile(walls: &[WallState], nrows: usize) -> Vec<f64> {
    let (ub, ut) = (
        walls[0].speed,
        walls.get(1).map_or(walls[0].speed, |w| w.speed),
    );
    (0..nrows)
        .map(|r| ub + (ut - ub) * (r as f64 + 0.5) / nrows as f64)
        .collect()
}

/// Disk count above which [`EngineOptions::prefetch`] is on by default (and in restored
/// simulations). System I with prefetching against without, in one process: 0.96× at
/// N = 2×10³, 0.975× at 6×10³, 1.00× at 1.2×10⁴, 1.18× at 2×10⁴ and 1.25× at 2×10⁵
/// (`examples/throughput -- --ab no-prefetch,prefetch`); the break-even point depends on the
/// machine's caches (here 1 MiB of L2 per core).
pub(crate) const PREFETCH_ABOVE_DISKS: usize = 16_000;

/// [`EngineOptions::prefetch`]'s automatic choice for `n` disks.
fn prefetch_by_default(n: usize) -> bool {
    n > PREFETCH_ABOVE_DISKS
}

/// Species with at most this many disks, larger than every more numerous species, are kept
/// out of the cells ("loose"): each of their events tests every particle, and every other
/// particle's full re-prediction tests them, so that one big intruder does not force big cells.
const LOOSE_LIMIT: usize = 8;

/// Particles per cell aimed at by the automatic cell size.
const AUTO_PARTICLES_PER_CELL: f64 = 0.57;

/// Consecutive rapid collisions of one particle that count as an inelastic collapse.
const COLLAPSE_STREAK: u16 = 64;
/// A collision is "rapid" when it follows the particle's previous one within this fraction
/// of the mean time between collisions.
const COLLAPSE_FRACTION: f64 = 1e-9;

/// Time scales of the current state.
struct TimeScales {
    /// Enskog collisions per particle per unit time.
    collision_frequency: f64,
    /// Upper bound on the rate of particle events of a healthy run (see [`super::stall`]).
    event_rate_bound: f64,
}

impl TimeScales {
    /// Mean time between a particle's collisions (`∞` at rest).
    fn collision_interval(&self) -> f64 {
        if self.collision_frequency > 0.0 {
            1.0 / self.collision_frequency
        } else {
            f64::INFINITY
        }
    }
}

/// An event-driven simulation of hard disks in a box with boundary `B`, collision law `L`,
/// and event calendar `C`.
///
/// ```
/// use granular_edmd::prelude::*;
/// let boundary = LeesEdwards { size: [20.0, 20.0], shear_velocity: 2.0 };
/// let species = [Species { diameter: 1.0, mass: 1.0 }];
/// let particles: Vec<Particle> = (0..50)
///     .map(|i| Particle {
///         position: [2.0 * (i % 10) as f64 + 1.0, 4.0 * (i / 10) as f64 + 1.0],
///         velocity: [0.3 * ((i * 7 % 5) as f64 - 2.0), 0.2 * ((i * 3 % 5) as f64 - 2.0)],
///         species: 0,
///     })
///     .collect();
/// let mut sim: Simulation<_, _> = Simulation::new(
///     boundary, ConstantRestitution { e: 0.9 }, &species, &particles, EngineOptions::default(),
/// ).unwrap();
/// sim.run_collisions(500, &mut ()).unwrap();
/// assert_eq!(sim.counts().collision, 500);
/// ```
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(bound(serialize = "", deserialize = "C: Default"))]
pub struct Simulation<B: Boundary, L: CollisionLaw, C: Calendar = CalendarQueue> {
    boundary: B,
    law: L,
    /// Not saved in checkpoints: it is a function of the pending times, rebuilt on restore.
    #[serde(skip)]
    calendar: C,
    species: Vec<SpeciesData>,
    /// Flights per particle, in the internal order.
    flights: Vec<Flight>,
    /// Radius per particle in mixtures; empty when all disks share [`Self::radius`] (set from
    /// the species, not saved in checkpoints).
    #[serde(skip)]
    radii: Vec<f64>,
    /// The one radius of a one-species scene (NaN in mixtures).
    #[serde(skip)]
    radius: f64,
    /// Plans and bookkeeping per particle, in the internal order.
    entries: Vec<Entry>,
    /// Caller's index of each particle (internal order changes when particles are re-sorted).
    ids: Vec<u32>,
    grid: Grid,
    /// The particles of each cell.
    lists: CellLists,
    size: Vec2,
    shear_velocity: f64,
    /// Small boxes: try every image instead of the minimum image.
    all_images: bool,
    /// Clock: `now` counts from `epoch`; the Lees–Edwards shift at `now = 0` is `shift0`.
    now: f64,
    epoch: f64,
    shift0: f64,
    counts: EventCounts,
    events_since_rebase: u64,
    rebase_interval: u64,
    /// Velocity changes so far in this rebase window, plus one: stamps a plan's prediction and
    /// a disk's change (renumbered at each rebase, so that it never wraps: a window holds at
    /// most `rebase_interval` < 2³¹ events).
    stamp: u32,
    /// Clock time by which the next rebase is due whatever the events (see
    /// [`Self::rebase_horizon`]).
    rebase_at: f64,
    reorder: bool,
    /// See [`EngineOptions::prefetch`] (a speed setting: not saved in checkpoints, a restored
    /// simulation makes the automatic choice).
    #[serde(skip)]
    prefetch: bool,
    mean_collision_interval: f64,
    /// Wall motions (empty without walls).
    walls: Vec<WallState>,
    /// Per row: bit `w` set if a disk in the row can reach wall `w`.
    wall_rows: Vec<u8>,
    /// Rows move with the linear profile between the walls (re-set when a wall steps).
    rows_follow_walls: bool,
    /// Relative x travel along a bumpy wall after which a wall contact is re-predicted.
    bump_margin: f64,
    /// Particles kept out of the cells (see [`LOOSE_LIMIT`]); their `row` is `NONE`.
    loose: Vec<u32>,
    /// The stall watchdog (see [`super::stall`]).
    stall: StallWatch,
    /// Events after which [`Self::step`] stops with [`Error::EventLimit`] (a run setting, not
    /// state: not saved in checkpoints).
    #[serde(skip, default = "no_limit")]
    event_limit: u64,
    /// When [`Self::step`] stops with [`Error::WallLimit`] (a run setting, not saved).
    #[serde(skip)]
    deadline: Option<std::time::Instant>,
    /// Spins and their rule, for rough disks only (see [`Self::set_roughness`]).
    spins: Option<crate::model::spin::Spins>,
}

fn no_limit() -> u64 {
    u64::MAX
}

/// Version of [`Simulation::checkpoint`]'s byte layout (bumped whenever it changes).
pub const STATE_FORMAT: u32 = 7;

impl<B: Boundary, L: CollisionLaw> Simulation<B, L> {
    /// Builds a simulation from explicit particles at time 0, with the default event
    /// calendar ([`CalendarQueue`]; [`Simulation::with_calendar`] takes another). Fails on
    /// non-finite values, particles outside the box or overlapping, unknown species, or a box
    /// narrower than three cells.
    pub fn new(
        boundary: B,
        law: L,
        species: &[Species],
        particles: &[Particle],
        options: EngineOptions,
    ) -> Result<Self> {
        Self::with_calendar(boundary, law, species, particles, options)
    }
}

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    /// [`Simulation::new`] with the event calendar of type `C`.
    pub fn with_calendar(
        boundary: B,
        law: L,
        species: &[Species],
        particles: &[Particle],
        options: EngineOptions,
    ) -> Result<Self> {
        let size = boundary.size();
        if species.is_empty() {
            return Err(Error::InvalidState("no species".into()));
        }
        for (s, sp) in species.iter().enumerate() {
            if !(sp.diameter.is_finite()
                && sp.diameter > 0.0
                && sp.mass.is_finite()
                && sp.mass > 0.0)
            {
                return Err(Error::InvalidState(format!(
                    "species {s}: diameter {} and mass {} must be finite and positive",
                    sp.diameter, sp.mass
                )));
            }
        }
        if let Some(c) = options.cell_size
            && !(c >= 1.0 && c.is_finite())
        {
            return Err(Error::InvalidState(format!(
                "cell size {c} (in largest diameters) must be finite and ≥ 1"
            )));
        }
        if B::GRAVITY {
            let g = boundary.gravity();
            if !(g.iter().all(|x| x.is_finite()) && (!B::WALLS || g[1] < 0.0)) {
                return Err(Error::InvalidState(format!(
                    "gravity {g:?} must be finite and point into the base (g_y < 0)"
                )));
            }
        }
        let max_diameter = species.iter().map(|s| s.diameter).fold(0.0, f64::max);
        if size[0] < 3.0 * max_diameter || size[1] < 3.0 * max_diameter {
            return Err(Error::InvalidState(format!(
                "box {size:?} is too small: each side must be at least 3 × the largest diameter ({max_diameter})"
            )));
        }
        // A few disks much larger than the rest (an intruder) stay out of the cells, which are
        // then sized for the others.
        let mut per_species = vec![0usize; species.len()];
        for p in particles {
            if let Some(c) = per_species.get_mut(p.species as usize) {
                *c += 1;
            }
        }
        let populous = |s: usize| per_species[s] > LOOSE_LIMIT;
        let cell_diameter = (0..species.len())
            .filter(|&s| populous(s))
            .map(|s| species[s].diameter)
            .fold(0.0, f64::max);
        let cell_diameter = if cell_diameter > 0.0 {
            cell_diameter
        } else {
            max_diameter
        };
        let is_loose: Vec<bool> = (0..species.len())
            .map(|s| !populous(s) && species[s].diameter > cell_diameter)
            .collect();
        let cell = match options.cell_size {
            Some(c) => c * cell_diameter,
            // About 0.57 particles per cell: few pair tests per event, few crossings.
            None => (AUTO_PARTICLES_PER_CELL * size[0] * size[1] / particles.len().max(1) as f64)
                .sqrt()
                .max(cell_diameter),
        };
        // The cell size is a hint: never fewer than 3 cells a side (cells stay ≥ σ_max).
        let ncols = ((size[0] / cell).floor() as usize).max(3);
        let nrows = ((size[1] / cell).floor() as usize).max(3);
        // Calendar slots: one per particle, one per row interface, one for the walls.
        let slots = particles.len() + nrows + 1;
        if ncols as u64 * nrows as u64 >= NONE as u64 || slots > CalendarQueue::MAX_SLOTS {
            return Err(Error::InvalidState(
                "too many cells or particles for 32-bit indices".into(),
            ));
        }
        let walls: Vec<WallState> = boundary
            .walls()
            .iter()
            .enumerate()
            .map(|(w, &wall)| {
                wall.validate(
                    if w == 0 {
                        "boundary.bottom"
                    } else {
                        "boundary.top"
                    },
                    size[0],
                )?;
                let (y, normal) = if w == 0 { (0.0, 1.0) } else { (size[1], -1.0) };
                Ok(WallState::new(wall, y, normal, size[0]))
            })
            .collect::<Result<_>>()?;
        let rows_follow_walls =
            B::WALLS && !B::GRAVITY && walls.iter().all(|w| !w.wall.speed.oscillates());
        let grid = if B::WALLS {
            let speeds = rows_follow_walls.then(|| wall_profile(&walls, nrows));
            Grid::with_rows(size, ncols, nrows, speeds, false)
        } else {
            Grid::new(size, ncols, nrows, boundary.shear_rate())
        };
        let max_radius = 0.5 * max_diameter;
        let wall_rows: Vec<u8> = (0..nrows)
            .map(|r| {
                let (lo, hi) = (r as f64 * grid.h, (r + 1) as f64 * grid.h);
                let mut bits = 0;
                for (w, s) in walls.iter().enumerate() {
                    let reach = s.wall.reach(max_radius);
                    let near = if w == 0 {
                        lo < reach
                    } else {
                        hi > size[1] - reach
                    };
                    if near {
                        bits |= 1 << w;
                    }
                }
                bits
            })
            .collect();
        let bump_margin = walls.iter().map(|w| w.pitch).fold(grid.w, f64::max);
        let mut flights = pages::with_capacity(particles.len());
        let mut entries = pages::with_capacity(particles.len());
        for (i, p) in particles.iter().enumerate() {
            let [x, y] = p.position;
            if !(p.position.iter().chain(&p.velocity).all(|v| v.is_finite())) {
                return Err(Error::InvalidState(format!(
                    "particle {i}: non-finite position or velocity"
                )));
            }
            if !(0.0..size[0]).contains(&x) || !(0.0..size[1]).contains(&y) {
                return Err(Error::InvalidState(format!(
                    "particle {i} at {:?} is outside the box {:?}",
                    p.position, size
                )));
            }
            if p.species as usize >= species.len() {
                return Err(Error::InvalidState(format!(
                    "particle {i}: unknown species {}",
                    p.species
                )));
            }
            flights.push(Flight {
                r0: p.position,
                v0: p.velocity,
            });
            entries.push(Entry {
                plan: NO_PLAN,
                tag: Tag {
                    counter: 0,
                    changed: 0,
                    species: p.species,
                    row: 0,
                    col: 0,
                    streak: 0,
                    last_collision: f64::NEG_INFINITY,
                },
            });
        }
        let n = flights.len();
        let species_data = species
            .iter()
            .map(|s| SpeciesData {
                radius: 0.5 * s.diameter,
                inv_mass: 1.0 / s.mass,
            })
            .collect();
        let all_images = ncols < 8 || nrows < 8;
        let rebase_interval = ((options.rebase_every * n as f64) as u64).clamp(1000, 1 << 31);
        let mut sim = Self {
            shear_velocity: boundary.shear_velocity(),
            boundary,
            law,
            calendar: C::with_slots(n + nrows + usize::from(B::WALLS)),
            species: species_data,
            flights,
            radii: Vec::new(),
            radius: 0.0,
            entries,
            ids: pages::collected(0..n as u32),
            lists: CellLists::new(grid.cell_count(), n),
            grid,
            size,
            all_images,
            now: 0.0,
            epoch: 0.0,
            shift0: 0.0,
            counts: EventCounts::default(),
            events_since_rebase: 0,
            rebase_interval,
            rebase_at: f64::INFINITY,
            stamp: 1,
            reorder: options.reorder,
            prefetch: options.prefetch.unwrap_or_else(|| prefetch_by_default(n)),
            mean_collision_interval: f64::INFINITY,
            walls,
            wall_rows,
            rows_follow_walls,
            bump_margin,
            loose: (0..n as u32)
                .filter(|&i| is_loose[particles[i as usize].species as usize])
                .collect(),
            stall: StallWatch::default(),
            event_limit: u64::MAX,
            deadline: None,
            spins: None,
        };
        sim.set_radii();
        sim.grid.init_offsets(0.0, 0.0);
        for i in 0..n {
            if sim.loose.contains(&(i as u32)) {
                sim.entries[i].tag.row = NONE;
                continue;
            }
            let (row, col) = sim.locate(i);
            sim.insert(i, row, col);
        }
        if sim.reorder {
            // Neighbours then share cache lines from the first scan on.
            sim.permute_by_cell();
        }
        let threads = options.setup_threads.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        });
        sim.calendar.set_prefetch(sim.prefetch);
        sim.check_no_overlap(threads)?;
        let scales = sim.time_scales();
        sim.mean_collision_interval = scales.collision_interval();
        sim.stall = StallWatch::start(0, scales.event_rate_bound);
        sim.predict_all(threads);
        sim.rebase_at = sim.rebase_horizon();
        Ok(sim)
    }

    /// Sets the radii from the species: one shared radius, or one per particle in mixtures
    /// (a pair test then reads one more array).
    fn set_radii(&mut self) {
        let radius_of = |t: &Tag| self.species[t.species as usize].radius;
        let first = self.tags().next().map_or(0.0, radius_of);
        if self.tags().all(|t| radius_of(t) == first) {
            (self.radius, self.radii) = (first, Vec::new());
        } else {
            (self.radius, self.radii) = (f64::NAN, pages::collected(self.tags().map(radius_of)));
        }
    }

    /// Every particle's bookkeeping, in the internal order.
    fn tags(&self) -> impl ExactSizeIterator<Item = &Tag> {
        self.entries.iter().map(|e| &e.tag)
    }

    /// Radius of particle `i`.
    #[inline(always)]
    fn radius_of(&self, i: usize) -> f64 {
        if self.radii.is_empty() {
            self.radius
        } else {
            self.radii[i]
        }
    }

    /// Absolute simulation time.
    pub fn time(&self) -> f64 {
        self.epoch + self.now
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.flights.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.flights.is_empty()
    }

    /// Event counts so far.
    pub fn counts(&self) -> EventCounts {
        self.counts
    }

    /// The boundary condition.
    pub fn boundary(&self) -> &B {
        &self.boundary
    }

    /// The collision law in force.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// Replaces the collision law (e.g. after the elastic phase). Takes effect at once. A law
    /// that tracks what the one before did not (collision histories, collapse streaks) starts
    /// them empty: no collision counts as recent.
    pub fn set_law(&mut self, law: L) {
        let histories = law.tracks_history() && !self.law.tracks_history();
        let streaks = law.can_collapse() && !self.law.can_collapse();
        self.clear_histories(histories, streaks);
        self.law = law;
    }

    /// Forgets every disk's last collision time and/or rapid-collision streak.
    fn clear_histories(&mut self, histories: bool, streaks: bool) {
        for tag in self.entries.iter_mut().map(|e| &mut e.tag) {
            if histories {
                tag.last_collision = f64::NEG_INFINITY;
            }
            if streaks {
                tag.streak = 0;
            }
        }
    }

    /// The event calendar.
    pub fn calendar(&self) -> &C {
        &self.calendar
    }

    /// Moves every pending time into a calendar made by `make(slots)` and schedules with it
    /// from now on: how a driver gives an [`AnyCalendar`](crate::engine::calendar::AnyCalendar)
    /// the kind a scene chose. The event sequence does not change (every calendar yields the
    /// same order, ties to the lowest slot).
    pub fn use_calendar(&mut self, make: impl FnOnce(usize) -> C) {
        let slots = self.flights.len() + self.global_slots();
        let mut calendar = make(slots);
        calendar.set_prefetch(self.prefetch);
        for s in 0..slots {
            calendar.set(s, self.calendar.get(s));
        }
        self.calendar = calendar;
    }

    /// The same simulation under another kind of collision law (e.g. an elastic start that
    /// continues inelastic). Histories start empty: no collision counts as recent.
    pub fn with_law<L2: CollisionLaw>(mut self, law: L2) -> Simulation<B, L2, C> {
        self.clear_histories(true, true);
        Simulation {
            boundary: self.boundary,
            law,
            calendar: self.calendar,
            species: self.species,
            flights: self.flights,
            radii: self.radii,
            radius: self.radius,
            entries: self.entries,
            ids: self.ids,
            grid: self.grid,
            lists: self.lists,
            size: self.size,
            shear_velocity: self.shear_velocity,
            all_images: self.all_images,
            now: self.now,
            epoch: self.epoch,
            shift0: self.shift0,
            counts: self.counts,
            events_since_rebase: self.events_since_rebase,
            rebase_interval: self.rebase_interval,
            rebase_at: self.rebase_at,
            stamp: self.stamp,
            reorder: self.reorder,
            prefetch: self.prefetch,
            mean_collision_interval: self.mean_collision_interval,
            walls: self.walls,
            wall_rows: self.wall_rows,
            rows_follow_walls: self.rows_follow_walls,
            bump_margin: self.bump_margin,
            loose: self.loose,
            stall: self.stall,
            event_limit: self.event_limit,
            deadline: self.deadline,
            spins: self.spins,
        }
    }

    /// Cell grid dimensions `(columns, rows)`.
    pub fn grid_shape(&self) -> (usize, usize) {
        (self.grid.ncols, self.grid.nrows)
    }

    /// Lees–Edwards shift `Δ(t)` now, folded into `[0, Lx)`.
    pub fn shift(&self) -> f64 {
        self.shift_at(self.now)
    }

    #[inline(always)]
    fn shift_at(&self, t: f64) -> f64 {
        if B::SHEARED {
            fold(self.shift0 + self.shear_velocity * t, self.size[0])
        } else {
            0.0
        }
    }

    /// Particles at the current time, in id order: positions folded into the box.
    pub fn particles(&self) -> Vec<Particle> {
        self.particles_at(self.time())
    }

    /// Executes every event up to absolute time `t` (none after it), so that
    /// [`Self::particles_at`] can then report the state at exactly `t`.
    pub fn run_until<O: Observer>(&mut self, t: f64, observer: &mut O) -> Result<()> {
        while self.epoch + self.calendar.first().1 <= t {
            self.step(observer)?;
        }
        Ok(())
    }

    /// Particles at absolute time `t` between now and the next event (straight paths), in id
    /// order, positions folded into the box: sampling at uniform times after [`Self::run_until`].
    pub fn particles_at(&self, t: f64) -> Vec<Particle> {
        let now = t - self.epoch;
        let mut out = vec![
            Particle {
                position: [0.0; 2],
                velocity: [0.0; 2],
                species: 0
            };
            self.flights.len()
        ];
        for ((d, tag), &id) in self.flights.iter().zip(self.tags()).zip(&self.ids) {
            let (mut r, mut v) = self.flight(d, now);
            // A particle exactly at its wrap time is still on the old side; report it inside.
            if B::SHEARED && r[1] >= self.size[1] {
                r[1] -= self.size[1];
                r[0] -= self.shift_at(now);
                v[0] -= self.shear_velocity;
            } else if B::SHEARED && r[1] < 0.0 {
                r[1] += self.size[1];
                r[0] += self.shift_at(now);
                v[0] += self.shear_velocity;
            } else if !B::WALLS {
                r[1] = fold(r[1], self.size[1]);
            }
            r[0] = fold(r[0], self.size[0]);
            out[id as usize] = Particle {
                position: r,
                velocity: v,
                species: tag.species,
            };
        }
        out
    }

    /// Peculiar velocities `v − u(y)` and masses, in id order.
    pub fn peculiar_velocities(&self) -> Vec<(Vec2, f64)> {
        let mut out = vec![([0.0; 2], 0.0); self.flights.len()];
        for ((d, tag), &id) in self.flights.iter().zip(self.tags()).zip(&self.ids) {
            // `v_x − γ y` is invariant under the Lees–Edwards wrap, so the unfolded y serves.
            let (r, v) = self.flight(d, self.now);
            let u = self.boundary.streaming_velocity(r[1]);
            out[id as usize] = (
                [v[0] - u, v[1]],
                1.0 / self.species[tag.species as usize].inv_mass,
            );
        }
        out
    }

    /// Bytes held by the engine's arrays.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.flights.capacity() * size_of::<Flight>()
            + self.radii.capacity() * 8
            + self.entries.capacity() * size_of::<Entry>()
            + self.ids.capacity() * 4
            + self.grid.memory_bytes()
            + self.lists.memory_bytes()
            + self.calendar.memory_bytes()
            + self
                .spins
                .as_ref()
                .map_or(0, crate::model::spin::Spins::memory_bytes)
    }

    /// Runs until `n` more collisions have been executed.
    pub fn run_collisions<O: Observer>(&mut self, n: u64, observer: &mut O) -> Result<()> {
        let target = self.counts.collision + n;
        while self.counts.collision < target {
            self.step(observer)?;
        }
        Ok(())
    }

    /// Executes the next event.
    pub fn step<O: Observer>(&mut self, observer: &mut O) -> Result<EventKind> {
        if self.events_since_rebase >= self.rebase_interval || self.now >= self.rebase_at {
            if self.counts.total() >= self.event_limit {
                return Err(Error::EventLimit {
                    events: self.counts.total(),
                });
            }
            if self
                .deadline
                .is_some_and(|d| std::time::Instant::now() >= d)
            {
                return Err(Error::WallLimit {
                    events: self.counts.total(),
                });
            }
            self.watch_stall()?;
            self.rebase();
            return Ok(EventKind::Rebase);
        }
        self.events_since_rebase += 1;
        let (slot, t) = self.calendar.first();
        if t == f64::INFINITY {
            return Err(Error::NoEvents);
        }
        self.now = t;
        let n = self.flights.len();
        if self.prefetch
            && let Some(next) = self.calendar.upcoming()
            && next < n
        {
            prefetch(&self.entries[next]);
            prefetch(&self.flights[next]);
        }
        if slot >= n + self.grid.nrows {
            self.update_walls();
            self.counts.wall_update += 1;
            return Ok(EventKind::WallUpdate);
        }
        if slot >= n {
            self.slide(slot - n);
            self.counts.row_slide += 1;
            return Ok(EventKind::RowSlide);
        }
        let plan = self.entries[slot].plan;
        if plan.crossing <= plan.collision {
            match plan.transit {
                Transit::Cross(side) => {
                    self.cross(slot, side);
                    self.counts.cell_crossing += 1;
                    Ok(EventKind::CellCrossing)
                }
                Transit::WallRecheck => {
                    self.update_crossing(slot);
                    self.counts.wall_recheck += 1;
                    Ok(EventKind::WallRecheck)
                }
                Transit::Wall(wall) => {
                    self.hit_wall(slot, wall as usize, plan.wall_target, observer);
                    self.counts.wall += 1;
                    Ok(EventKind::Wall)
                }
            }
        } else if !self.is_current(&plan) {
            self.rescan(slot);
            self.counts.stale += 1;
            Ok(EventKind::Stale)
        } else {
            self.collide(slot, plan.partner as usize, observer)?;
            self.counts.collision += 1;
            Ok(EventKind::Collision)
        }
    }

    // ---- cell lists -------------------------------------------------------------------

    fn insert(&mut self, i: usize, row: usize, col: usize) {
        self.lists.insert(self.grid.cell(row, col), i as u32);
        let d = &mut self.entries[i].tag;
        (d.row, d.col) = (row as u32, col as u32);
    }

    fn remove(&mut self, i: usize) {
        let d = &self.entries[i].tag;
        self.lists
            .remove(self.grid.cell(d.row as usize, d.col as usize), i as u32);
    }

    // ---- scheduling -------------------------------------------------------------------

    #[inline]
    fn schedule(&mut self, i: usize) {
        let p = &self.entries[i].plan;
        self.calendar.set(i, p.collision.min(p.crossing));
    }

    /// Schedules every particle's plan, in index order (the calendar's writes then run along
    /// its arrays; its order of events, ties to the lowest slot, does not depend on the order
    /// of insertion).
    fn schedule_particles(&mut self) {
        for i in 0..self.flights.len() {
            self.schedule(i);
        }
    }

    /// Earliest collision of `i` with the particles of `cells` (excluding itself). With
    /// prefetching, the cells' list heads are requested first, then the candidates gathered
    /// with their disks' lines requested at once, then tested in the same order: their cache
    /// misses overlap instead of following one another.
    #[inline]
    fn best_in(&self, i: usize, cells: impl CellSet) -> (f64, u32) {
        const BATCH: usize = 16;
        let mut scan = self.scan(i);
        for &j in &self.loose {
            self.test(&mut scan, j);
        }
        if !self.prefetch {
            cells.each(|cell| {
                let mut j = self.lists.first(cell);
                while j != NONE {
                    self.test(&mut scan, j);
                    j = self.lists.after(j);
                }
            });
            return scan.best;
        }
        cells.each(|cell| self.lists.prefetch(cell));
        let mut batch = [0u32; BATCH];
        let mut len = 0;
        cells.each(|cell| {
            let mut j = self.lists.first(cell);
            while j != NONE {
                if len == BATCH {
                    batch.iter().for_each(|&k| self.test(&mut scan, k));
                    len = 0;
                }
                prefetch(&self.flights[j as usize]);
                batch[len] = j;
                len += 1;
                j = self.lists.after(j);
            }
        });
        batch[..len].iter().for_each(|&k| self.test(&mut scan, k));
        scan.best
    }

    /// Whether `plan`'s collision candidate was predicted with its partner's present flight.
    #[inline(always)]
    fn is_current(&self, plan: &Plan) -> bool {
        plan.partner != NONE && self.entries[plan.partner as usize].tag.changed <= plan.predicted
    }

    /// Records that disk `i`'s velocity changes now: plans made before with `i` as partner
    /// become stale.
    #[inline]
    fn mark_changed(&mut self, i: usize) {
        let tag = &mut self.entries[i].tag;
        tag.counter = tag.counter.wrapping_add(1);
        tag.changed = self.stamp;
    }

    fn set_candidate(&mut self, i: usize, candidate: (f64, u32)) {
        self.entries[i].plan = self.with_candidate(self.entries[i].plan, candidate);
    }

    /// `plan` with its collision candidate replaced.
    #[inline]
    fn with_candidate(&self, mut plan: Plan, (time, partner): (f64, u32)) -> Plan {
        plan.collision = time;
        plan.partner = partner;
        plan.predicted = self.stamp;
        plan
    }

    /// Full re-prediction of `i` against its whole neighbourhood, plus its next crossing.
    fn rescan(&mut self, i: usize) {
        self.entries[i].plan = self.fresh_plan(i);
        self.schedule(i);
    }

    /// What [`Self::rescan`] plans for `i`, without changing anything.
    #[inline]
    fn fresh_plan(&self, i: usize) -> Plan {
        let d = &self.entries[i].tag;
        let best = if d.row == NONE {
            self.best_of(i, 0..self.flights.len() as u32)
        } else {
            let window = self.grid.window(d.row as usize, d.col as usize);
            self.best_in(i, window)
        };
        let mut plan = self.with_candidate(self.entries[i].plan, best);
        (plan.crossing, plan.transit, plan.wall_target) = self.next_transit(i, plan.collision);
        plan
    }

    /// Earliest collision of `i` with the particles `others` (excluding itself).
    fn best_of(&self, i: usize, others: impl Iterator<Item = u32>) -> (f64, u32) {
        let mut scan = self.scan(i);
        others.for_each(|j| self.test(&mut scan, j));
        scan.best
    }

    /// Re-predicts `i`'s next crossing, or its next wall contact if that comes first. A wall
    /// contact later than the planned collision need not be found: the collision (or, if it
    /// went stale, a full re-prediction) comes first, and a planned collision only moves
    /// earlier until then.
    fn update_crossing(&mut self, i: usize) {
        let next = self.next_transit(i, self.entries[i].plan.collision);
        let p = &mut self.entries[i].plan;
        (p.crossing, p.transit, p.wall_target) = next;
        self.schedule(i);
    }

    /// `i`'s next crossing or wall contact, given its planned collision time.
    #[inline]
    fn next_transit(&self, i: usize, collision: f64) -> (f64, Transit, u32) {
        let mut next = self.predict_crossing(i);
        if B::WALLS {
            let row = self.entries[i].tag.row;
            let bits = if row == NONE {
                0b11
            } else {
                self.wall_rows[row as usize]
            };
            for w in 0..self.walls.len() {
                if bits & (1 << w) != 0 {
                    let c = self.predict_wall(i, w, next.0.min(collision));
                    if c.0 < next.0 {
                        next = c;
                    }
                }
            }
        }
        next
    }

    /// Plans every particle (on `threads` threads for large systems: each plan depends on the
    /// state alone, so the result is the serial one), then schedules them.
    fn predict_all(&mut self, threads: usize) {
        let order = self.scan_order();
        let plans = super::parallel::chunks(&order, threads, |part| {
            part.iter()
                .map(|&i| self.fresh_plan(i as usize))
                .collect::<Vec<_>>()
        });
        for (&i, plan) in order.iter().zip(plans.into_iter().flatten()) {
            self.entries[i as usize].plan = plan;
        }
        self.schedule_particles();
        self.schedule_slides();
        if B::WALLS {
            self.schedule_wall_update();
        }
    }

    fn schedule_slides(&mut self) {
        let shift = self.shift_at(self.now);
        for ifc in 0..self.grid.nrows {
            let t = self.next_slide(ifc, shift);
            self.calendar.set(self.flights.len() + ifc, t);
        }
    }

    /// Every particle, cell by cell, then the loose ones: scans of every neighbourhood in
    /// this order find the neighbours' disks in cache (in index order they are spread over
    /// memory until the first re-sort).
    fn scan_order(&self) -> Vec<u32> {
        let mut order = self.lists.in_cell_order();
        order.extend_from_slice(&self.loose);
        order
    }

    /// Calendar slots after the particles': one per row interface, one for the walls.
    fn global_slots(&self) -> usize {
        self.grid.nrows + usize::from(B::WALLS)
    }

    fn next_slide(&self, ifc: usize, shift: f64) -> f64 {
        let rows_move = B::SHEARED || (B::WALLS && self.rows_follow_walls);
        if !rows_move || !self.grid.has_interface(ifc) {
            return f64::INFINITY;
        }
        let above = self.grid.above(ifc);
        let wrap = if above == 0 { self.shear_velocity } else { 0.0 };
        let rel = self.grid.speed[above] + wrap - self.grid.speed[ifc];
        let o = self.grid.interface_offset(ifc, self.now, shift);
        self.now + self.grid.time_to_slide(ifc, o, rel)
    }

    // ---- events -----------------------------------------------------------------------

    /// Sets particle `i`'s flight so that it is at `r` (x folded into the box here) with
    /// velocity `v` at clock `t`.
    #[inline]
    fn set_flight(&mut self, i: usize, r: Vec2, v: Vec2, t: f64) {
        let x = fold(r[0], self.size[0]);
        self.flights[i] = if B::GRAVITY {
            // r(τ) = r₀ + v₀ τ + ½ g τ²: v₀ = v − g t and r₀ = r − (v − ½ g t) t.
            let g = self.boundary.gravity();
            Flight {
                r0: [
                    x - (v[0] - 0.5 * g[0] * t) * t,
                    r[1] - (v[1] - 0.5 * g[1] * t) * t,
                ],
                v0: [v[0] - g[0] * t, v[1] - g[1] * t],
            }
        } else {
            Flight {
                r0: [x - v[0] * t, r[1] - v[1] * t],
                v0: v,
            }
        };
    }

    fn cross(&mut self, i: usize, side: Side) {
        let t = self.now;
        let (row, col) = (
            self.entries[i].tag.row as usize,
            self.entries[i].tag.col as usize,
        );
        let ncols = self.grid.ncols;
        let (new_row, new_col) = match side {
            Side::XPlus => (row, if col + 1 == ncols { 0 } else { col + 1 }),
            Side::XMinus => (row, if col == 0 { ncols - 1 } else { col - 1 }),
            Side::YPlus | Side::YMinus => {
                let up = side == Side::YPlus;
                let new_row = if up {
                    self.grid.above(row)
                } else {
                    self.grid.below(row)
                };
                let wrapped = if up { new_row == 0 } else { row == 0 };
                let (mut r, mut v) = self.flight(&self.flights[i], t);
                if wrapped {
                    let sign = if up { -1.0 } else { 1.0 };
                    r[1] += sign * self.size[1];
                    if B::SHEARED {
                        r[0] += sign * self.shift_at(t);
                        v[0] += sign * self.shear_velocity;
                    }
                    self.set_flight(i, r, v, t);
                }
                (new_row, self.grid.col_of(new_row, r[0], t))
            }
        };
        self.remove(i);
        self.insert(i, new_row, new_col);
        let p = self.entries[i].plan;
        // In a small box every image is a candidate, and which images are near changes as
        // the particle moves: re-predict against everything at each crossing.
        let candidate_valid = !self.all_images && (p.partner == NONE || self.is_current(&p));
        let best = if !candidate_valid {
            let window = self.grid.window(new_row, new_col);
            self.best_in(i, window)
        } else if new_row == row {
            let dir = if side == Side::XPlus { 1 } else { -1 };
            self.best_in(i, &self.grid.entering_after_x_move(row, col, dir)[..])
        } else {
            let (old, new) = (
                self.grid.window(row, col),
                self.grid.window(new_row, new_col),
            );
            self.best_in(i, new.entering(old))
        };
        if !candidate_valid || best.0 < p.collision {
            self.set_candidate(i, best);
        }
        self.update_crossing(i);
    }

    fn slide(&mut self, ifc: usize) {
        let shift = self.shift_at(self.now);
        let above = self.grid.above(ifc);
        let wrap = if above == 0 { self.shear_velocity } else { 0.0 };
        let rel = self.grid.speed[above] + wrap - self.grid.speed[ifc];
        let dir = if rel > 0.0 { 1 } else { -1 };
        let mut pairs: Vec<(u32, u32)> = self.grid.slide(ifc, dir).collect();
        if self.all_images {
            // Small box: the rows' relative images move too; re-predict all pairs across.
            let (ncols, above) = (self.grid.ncols, self.grid.above(ifc));
            pairs = (0..ncols * ncols)
                .map(|k| {
                    (
                        self.grid.cell(ifc, k / ncols),
                        self.grid.cell(above, k % ncols),
                    )
                })
                .collect();
        }
        for (lower, upper) in pairs {
            let mut a = self.lists.first(lower);
            while a != NONE {
                let mut b = self.lists.first(upper);
                while b != NONE {
                    let (ia, ib) = (a as usize, b as usize);
                    let t = self.predict_pair(ia, ib);
                    if t < self.entries[ia].plan.collision {
                        self.set_candidate(ia, (t, b));
                        self.schedule(ia);
                    }
                    if t < self.entries[ib].plan.collision {
                        self.set_candidate(ib, (t, a));
                        self.schedule(ib);
                    }
                    b = self.lists.after(b);
                }
                a = self.lists.after(a);
            }
        }
        let t = self.next_slide(ifc, shift);
        self.calendar.set(self.flights.len() + ifc, t);
    }

    fn collide<O: Observer>(&mut self, i: usize, j: usize, observer: &mut O) -> Result<()> {
        let t = self.now;
        let (a, b) = (self.flights[i], self.flights[j]);
        let ((ra, va), (rb, vb)) = (self.flight(&a, t), self.flight(&b, t));
        let (r, v) = self.nearest(&a, &b, t);
        // Collide with j's image: its velocity differs from j's by the image velocity.
        let image = [v[0] - (vb[0] - va[0]), v[1] - (vb[1] - va[1])];
        let (mut vi, mut vj) = (va, [vb[0] + image[0], vb[1] + image[1]]);
        let (inv_mi, inv_mj) = (
            self.species[self.entries[i].tag.species as usize].inv_mass,
            self.species[self.entries[j].tag.species as usize].inv_mass,
        );
        let (since_i, since_j) = if self.law.tracks_history() {
            (
                t - self.entries[i].tag.last_collision,
                t - self.entries[j].tag.last_collision,
            )
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        let law = &self.law;
        if let Some(mut impulse) = collide(r, &mut vi, &mut vj, inv_mi, inv_mj, |gn| {
            law.restitution(gn, since_i, since_j)
        }) {
            self.spin_kick(i, j, [&mut vi, &mut vj], &mut impulse);
            self.set_flight(i, ra, vi, t);
            self.set_flight(j, rb, [vj[0] - image[0], vj[1] - image[1]], t);
            observer.collision(&CollisionRecord {
                time: self.epoch + t,
                i: self.ids[i],
                j: self.ids[j],
                position_i: [fold(ra[0], self.size[0]), ra[1]],
                contact: r,
                velocities_before: [va, vb],
                impulse,
            });
        }
        if self.law.can_collapse() && self.law.nominal() < 1.0 {
            self.watch_collapse(i, j, since_i, since_j)?;
        }
        if self.law.tracks_history() {
            self.entries[i].tag.last_collision = t;
            self.entries[j].tag.last_collision = t;
        }
        self.stamp += 1;
        self.mark_changed(i);
        self.mark_changed(j);
        self.rescan(i);
        self.rescan(j);
        Ok(())
    }
}
