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

mod access;
mod audit;
mod checkpoint;
mod clock;
mod construct;
mod events;
mod kinematics;
mod plates;
mod rough;
mod scheduling;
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
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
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
    /// Plate contacts (sidewalls at random times only).
    #[serde(default)]
    pub plate: u64,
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
            + self.plate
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
    /// A disk touched a sidewall (plate contacts at random times).
    PlateContact,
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
    /// Sidewall friction at every collision, if any (see [`Self::set_plate_friction`]); a
    /// scene setting, not state: its driver sets it again after a restore.
    #[serde(skip)]
    plates: Option<crate::model::plates::PlateFriction>,
    /// Sidewall contacts at random times, if any (see [`Self::set_plate_kicks`]); its next
    /// contact is the calendar's last slot.
    plate_stream: Option<crate::model::plates::PlateStream>,
}

fn no_limit() -> u64 {
    u64::MAX
}

/// Version of [`Simulation::checkpoint`]'s byte layout (bumped whenever it changes).
pub const STATE_FORMAT: u32 = 8;

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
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
            if slot == self.plate_slot() {
                self.plate_contact(observer);
                self.counts.plate += 1;
                return Ok(EventKind::PlateContact);
            }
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
}
