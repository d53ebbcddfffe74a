//! The event loop: disks advanced lazily, one pending event per particle, sliding cell rows.

use super::calendar::{Calendar, TournamentTree};
use super::cells::{Grid, NONE};
use super::observer::{CollisionRecord, Observer};
use super::stall::{StallWatch, Verdict};
use crate::boundary::{Boundary, fold, fold_centered};
use crate::error::{Error, Result};
use crate::geometry::{Vec2, collide, contact_time};
use crate::law::CollisionLaw;
use crate::wall::{Wall, WallRecord, reflect};

/// A disk species.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Species {
    /// Diameter `σ`.
    pub diameter: f64,
    /// Mass `m`.
    pub mass: f64,
}

/// A particle as given to or read from the engine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    /// Position (inside the box).
    pub position: Vec2,
    /// Velocity (lab frame).
    pub velocity: Vec2,
    /// Index into the species table.
    pub species: u32,
}

/// Engine settings that change cost, never physics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EngineOptions {
    /// Cell side in units of the largest diameter of the disks kept in cells (≥ 1; a few
    /// much larger disks stay out of the cells, see the README); `None`: chosen for about
    /// 0.57 particles per cell (3 diameters in System I), never below that diameter. Boxes
    /// too small for three such cells a side get three smaller ones.
    pub cell_size: Option<f64>,
    /// Rebase the clock (and re-sort particles by cell) every this many events per particle.
    pub rebase_every: f64,
    /// Re-sort particles in memory by cell at each rebase, for cache locality.
    pub reorder: bool,
}

impl Default for EngineOptions {
    fn default() -> Self {
        Self {
            cell_size: None,
            rebase_every: 20.0,
            reorder: true,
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

const CROSS_X_PLUS: u8 = 0;
const CROSS_X_MINUS: u8 = 1;
const CROSS_Y_PLUS: u8 = 2;
const CROSS_Y_MINUS: u8 = 3;
/// Pending contact with wall 0 (bottom) or 1 (top): `WALL_HIT + wall`.
const WALL_HIT: u8 = 4;
const WALL_RECHECK: u8 = 6;

/// Hot per-particle state, one cache line: all a pair test reads.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Disk {
    r: Vec2,
    v: Vec2,
    /// Time at which `r` is valid.
    t: f64,
    /// Bumped whenever the velocity changes; stale predictions compare it.
    counter: u32,
    species: u32,
    row: u32,
    col: u32,
    next: u32,
    prev: u32,
}

/// A particle's pending events: its best collision candidate and its next cell crossing.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Plan {
    collision: f64,
    crossing: f64,
    partner: u32,
    partner_counter: u32,
    /// Bump hit by a pending wall contact (`NONE`: the flat surface).
    wall_target: u32,
    crossing_kind: u8,
}

const NO_PLAN: Plan = Plan {
    collision: f64::INFINITY,
    crossing: f64::INFINITY,
    partner: NONE,
    partner_counter: 0,
    wall_target: NONE,
    crossing_kind: 0,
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

/// Last collision times, allocated only for laws that track them.
fn history<L: CollisionLaw>(n: usize) -> Vec<f64> {
    if L::TRACKS_HISTORY {
        vec![f64::NEG_INFINITY; n]
    } else {
        Vec::new()
    }
}

/// Rapid-collision streaks, allocated only for laws that can collapse.
fn collapse_streaks<L: CollisionLaw>(n: usize) -> Vec<u16> {
    if L::CAN_COLLAPSE {
        vec![0; n]
    } else {
        Vec::new()
    }
}

/// Row speeds of the linear profile between the walls' current speeds.
fn wall_profile(walls: &[WallState], nrows: usize) -> Vec<f64> {
    let (ub, ut) = (walls[0].speed, walls[1].speed);
    (0..nrows)
        .map(|r| ub + (ut - ub) * (r as f64 + 0.5) / nrows as f64)
        .collect()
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
pub struct Simulation<B: Boundary, L: CollisionLaw, C: Calendar = TournamentTree> {
    boundary: B,
    law: L,
    /// Not saved in checkpoints: it is a function of the pending times, rebuilt on restore.
    #[serde(skip)]
    calendar: C,
    species: Vec<SpeciesData>,
    disks: Vec<Disk>,
    plans: Vec<Plan>,
    /// Caller's index of each particle (internal order changes when particles are re-sorted).
    ids: Vec<u32>,
    /// Last collision time per particle (only for laws that track history).
    last_collision: Vec<f64>,
    /// Consecutive rapid collisions per particle (only for laws that can collapse).
    streak: Vec<u16>,
    grid: Grid,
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
    reorder: bool,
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
}

fn no_limit() -> u64 {
    u64::MAX
}

const STATE_FORMAT: u32 = 3;

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    /// The complete state as bytes: a simulation restored from them with [`Self::restore`]
    /// continues bit-identically (the calendar is rebuilt; its order is a function of the
    /// pending times alone).
    pub fn checkpoint(&self) -> Vec<u8> {
        let n = self.disks.len();
        let slide_times: Vec<f64> = (0..self.global_slots())
            .map(|r| self.calendar.get(n + r))
            .collect();
        postcard::to_allocvec(&(STATE_FORMAT, self, slide_times))
            .expect("in-memory serialization cannot fail")
    }

    /// A simulation from [`Self::checkpoint`] bytes; corrupt or foreign bytes are an error.
    pub fn restore(bytes: &[u8]) -> Result<Self>
    where
        C: Default,
    {
        let bad = |m: String| {
            Error::InvalidState(format!("not a checkpoint of this kind of simulation ({m})"))
        };
        let (format, mut sim, slide_times): (u32, Self, Vec<f64>) =
            postcard::from_bytes(bytes).map_err(|e| bad(e.to_string()))?;
        if format != STATE_FORMAT {
            return Err(bad(format!(
                "format {format}, this build reads {STATE_FORMAT}"
            )));
        }
        let n = sim.disks.len();
        let consistent = sim.plans.len() == n
            && sim.ids.len() == n
            && slide_times.len() == sim.global_slots()
            && sim.grid.head.len() == sim.grid.ncols * sim.grid.nrows + 1;
        if !consistent {
            return Err(bad("arrays do not agree in length".into()));
        }
        sim.calendar = C::with_slots(n + sim.global_slots());
        for i in 0..n {
            sim.schedule(i);
        }
        for (r, &t) in slide_times.iter().enumerate() {
            sim.calendar.set(n + r, t);
        }
        Ok(sim)
    }

    /// Builds a simulation from explicit particles at time 0. Fails on non-finite values,
    /// particles outside the box or overlapping, unknown species, or a box narrower than
    /// three cells.
    pub fn new(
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
            return Err(Error::scene("engine.cell_size", c, "a finite number ≥ 1"));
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
        if ncols as u64 * nrows as u64 >= NONE as u64 || particles.len() >= NONE as usize {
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
        let rows_follow_walls = B::WALLS && walls.iter().all(|w| !w.wall.speed.oscillates());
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
        let mut disks = Vec::with_capacity(particles.len());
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
            disks.push(Disk {
                r: p.position,
                v: p.velocity,
                t: 0.0,
                counter: 0,
                species: p.species,
                row: 0,
                col: 0,
                next: NONE,
                prev: NONE,
            });
        }
        let n = disks.len();
        let species_data = species
            .iter()
            .map(|s| SpeciesData {
                radius: 0.5 * s.diameter,
                inv_mass: 1.0 / s.mass,
            })
            .collect();
        let all_images = ncols < 8 || nrows < 8;
        let rebase_interval = ((options.rebase_every * n as f64) as u64).max(1000);
        let mut sim = Self {
            shear_velocity: boundary.shear_velocity(),
            boundary,
            law,
            calendar: C::with_slots(n + nrows + usize::from(B::WALLS)),
            species: species_data,
            disks,
            plans: vec![NO_PLAN; n],
            ids: (0..n as u32).collect(),
            last_collision: history::<L>(n),
            streak: collapse_streaks::<L>(n),
            grid,
            size,
            all_images,
            now: 0.0,
            epoch: 0.0,
            shift0: 0.0,
            counts: EventCounts::default(),
            events_since_rebase: 0,
            rebase_interval,
            reorder: options.reorder,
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
        };
        sim.grid.init_offsets(0.0, 0.0);
        for i in 0..n {
            if sim.loose.contains(&(i as u32)) {
                sim.disks[i].row = NONE;
                continue;
            }
            let (row, col) = sim.locate(i);
            sim.insert(i, row, col);
        }
        sim.check_no_overlap()?;
        let scales = sim.time_scales();
        sim.mean_collision_interval = scales.collision_interval();
        sim.stall = StallWatch::start(0, scales.event_rate_bound);
        sim.predict_all();
        Ok(sim)
    }

    /// Absolute simulation time.
    pub fn time(&self) -> f64 {
        self.epoch + self.now
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.disks.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.disks.is_empty()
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

    /// Replaces the collision law (e.g. after the elastic phase). Takes effect at once.
    pub fn set_law(&mut self, law: L) {
        self.law = law;
    }

    /// The same simulation under another kind of collision law (e.g. an elastic start that
    /// continues inelastic). Histories start empty: no collision counts as recent.
    pub fn with_law<L2: CollisionLaw>(self, law: L2) -> Simulation<B, L2, C> {
        let n = self.disks.len();
        Simulation {
            boundary: self.boundary,
            law,
            calendar: self.calendar,
            species: self.species,
            disks: self.disks,
            plans: self.plans,
            ids: self.ids,
            last_collision: history::<L2>(n),
            streak: collapse_streaks::<L2>(n),
            grid: self.grid,
            size: self.size,
            shear_velocity: self.shear_velocity,
            all_images: self.all_images,
            now: self.now,
            epoch: self.epoch,
            shift0: self.shift0,
            counts: self.counts,
            events_since_rebase: self.events_since_rebase,
            rebase_interval: self.rebase_interval,
            reorder: self.reorder,
            mean_collision_interval: self.mean_collision_interval,
            walls: self.walls,
            wall_rows: self.wall_rows,
            rows_follow_walls: self.rows_follow_walls,
            bump_margin: self.bump_margin,
            loose: self.loose,
            stall: self.stall,
            event_limit: self.event_limit,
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
            self.disks.len()
        ];
        for (d, &id) in self.disks.iter().zip(&self.ids) {
            let dt = now - d.t;
            let mut r = [d.r[0] + d.v[0] * dt, d.r[1] + d.v[1] * dt];
            let mut v = d.v;
            // A particle exactly at its wrap time is still on the old side; report it inside.
            if B::SHEARED && r[1] >= self.size[1] {
                r[1] -= self.size[1];
                r[0] -= self.shift_at(now);
                v[0] -= self.shear_velocity;
            } else if B::SHEARED && r[1] < 0.0 {
                r[1] += self.size[1];
                r[0] += self.shift_at(now);
                v[0] += self.shear_velocity;
            } else {
                r[1] = fold(r[1], self.size[1]);
            }
            r[0] = fold(r[0], self.size[0]);
            out[id as usize] = Particle {
                position: r,
                velocity: v,
                species: d.species,
            };
        }
        out
    }

    /// Peculiar velocities `v − u(y)` and masses, in id order.
    pub fn peculiar_velocities(&self) -> Vec<(Vec2, f64)> {
        let mut out = vec![([0.0; 2], 0.0); self.disks.len()];
        for (d, &id) in self.disks.iter().zip(&self.ids) {
            // `v_x − γ y` is invariant under the Lees–Edwards wrap, so the unfolded y serves.
            let y = d.r[1] + d.v[1] * (self.now - d.t);
            let u = self.boundary.streaming_velocity(y);
            out[id as usize] = (
                [d.v[0] - u, d.v[1]],
                1.0 / self.species[d.species as usize].inv_mass,
            );
        }
        out
    }

    /// Bytes held by the engine's arrays.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.disks.capacity() * size_of::<Disk>()
            + self.plans.capacity() * size_of::<Plan>()
            + self.ids.capacity() * 4
            + self.last_collision.capacity() * 8
            + self.streak.capacity() * 2
            + self.grid.memory_bytes()
            + self.calendar.memory_bytes()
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
        if self.events_since_rebase >= self.rebase_interval {
            if self.counts.total() >= self.event_limit {
                return Err(Error::EventLimit {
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
        let n = self.disks.len();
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
        let plan = self.plans[slot];
        if plan.crossing <= plan.collision {
            if !B::WALLS || plan.crossing_kind < WALL_HIT {
                self.cross(slot);
                self.counts.cell_crossing += 1;
                Ok(EventKind::CellCrossing)
            } else if plan.crossing_kind == WALL_RECHECK {
                self.update_crossing(slot);
                self.counts.wall_recheck += 1;
                Ok(EventKind::WallRecheck)
            } else {
                let wall = (plan.crossing_kind - WALL_HIT) as usize;
                self.hit_wall(slot, wall, plan.wall_target, observer);
                self.counts.wall += 1;
                Ok(EventKind::Wall)
            }
        } else if self.disks[plan.partner as usize].counter != plan.partner_counter {
            self.rescan(slot);
            self.counts.stale += 1;
            Ok(EventKind::Stale)
        } else {
            self.collide(slot, plan.partner as usize, observer)?;
            self.counts.collision += 1;
            Ok(EventKind::Collision)
        }
    }

    // ---- geometry -------------------------------------------------------------------

    #[inline(always)]
    fn contact_distance(&self, a: &Disk, b: &Disk) -> f64 {
        self.species[a.species as usize].radius + self.species[b.species as usize].radius
    }

    /// `r_b − r_a` and `v_b − v_a` at time `t`, through the nearest image in y, then in x.
    #[inline(always)]
    fn relative(&self, a: &Disk, b: &Disk, t: f64) -> (Vec2, Vec2) {
        let (da, db) = (t - a.t, t - b.t);
        let mut r = [
            (b.r[0] + b.v[0] * db) - (a.r[0] + a.v[0] * da),
            (b.r[1] + b.v[1] * db) - (a.r[1] + a.v[1] * da),
        ];
        let mut v = [b.v[0] - a.v[0], b.v[1] - a.v[1]];
        let ly = self.size[1];
        if B::WALLS {
            // No image in y.
        } else if r[1] > 0.5 * ly {
            r[1] -= ly;
            if B::SHEARED {
                r[0] -= self.shift_at(t);
                v[0] -= self.shear_velocity;
            }
        } else if r[1] < -0.5 * ly {
            r[1] += ly;
            if B::SHEARED {
                r[0] += self.shift_at(t);
                v[0] += self.shear_velocity;
            }
        }
        r[0] = fold_centered(r[0], self.size[0]);
        (r, v)
    }

    /// Like [`Self::relative`], but through the image that is nearest in distance (they differ
    /// only in small boxes, where every image is a candidate).
    fn nearest(&self, a: &Disk, b: &Disk, t: f64) -> (Vec2, Vec2) {
        let (r, v) = self.relative(a, b, t);
        if !self.all_images || B::WALLS {
            return (r, v);
        }
        let [lx, ly] = self.size;
        let shift = self.shift_at(t);
        let mut best = (r, v);
        for sy in [-1.0, 1.0] {
            let ri = [fold_centered(r[0] + sy * shift, lx), r[1] + sy * ly];
            if ri[0] * ri[0] + ri[1] * ri[1] < best.0[0] * best.0[0] + best.0[1] * best.0[1] {
                best = (ri, [v[0] + sy * self.shear_velocity, v[1]]);
            }
        }
        best
    }

    /// Absolute time at which disks `a` and `b` touch (`+∞` if never), predicted from now.
    #[inline(always)]
    fn predict_pair(&self, a: &Disk, b: &Disk) -> f64 {
        let sigma = self.contact_distance(a, b);
        let (r, v) = self.relative(a, b, self.now);
        if !self.all_images {
            return contact_time(r, v, sigma).map_or(f64::INFINITY, |dt| self.now + dt);
        }
        let [lx, ly] = self.size;
        let shift = self.shift_at(self.now);
        let mut best = f64::INFINITY;
        let images_y = if B::WALLS { 0 } else { 1 };
        for sy in -images_y..=images_y {
            let sy = sy as f64;
            let x = fold_centered(r[0] + sy * shift, lx);
            for sx in -1..=1 {
                let ri = [x + sx as f64 * lx, r[1] + sy * ly];
                let vi = [v[0] + sy * self.shear_velocity, v[1]];
                if let Some(dt) = contact_time(ri, vi, sigma) {
                    best = best.min(self.now + dt);
                }
            }
        }
        best
    }

    /// The cell `(row, column)` containing particle `i` (from its current position).
    fn locate(&self, i: usize) -> (usize, usize) {
        let d = &self.disks[i];
        let row = self.grid.row_of(d.r[1]);
        (row, self.grid.col_of(row, d.r[0], d.t))
    }

    /// Next cell crossing of particle `i`: (absolute time, kind, no bump).
    fn predict_crossing(&self, i: usize) -> (f64, u8, u32) {
        let d = &self.disks[i];
        if d.row == NONE {
            return (f64::INFINITY, CROSS_X_PLUS, NONE);
        }
        let (row, col) = (d.row as usize, d.col as usize);
        let (w, h) = (self.grid.w, self.grid.h);
        let xi = fold_centered(
            d.r[0] - self.grid.row_x(row, d.t) - col as f64 * w,
            self.size[0],
        );
        let vxi = d.v[0] - self.grid.speed[row];
        let yi = d.r[1] - row as f64 * h;
        let (tx, kx) = if vxi > 0.0 {
            ((w - xi) / vxi, CROSS_X_PLUS)
        } else if vxi < 0.0 {
            (xi / -vxi, CROSS_X_MINUS)
        } else {
            (f64::INFINITY, CROSS_X_PLUS)
        };
        let (mut ty, ky) = if d.v[1] > 0.0 {
            ((h - yi) / d.v[1], CROSS_Y_PLUS)
        } else if d.v[1] < 0.0 {
            (yi / -d.v[1], CROSS_Y_MINUS)
        } else {
            (f64::INFINITY, CROSS_Y_PLUS)
        };
        if B::WALLS {
            // Walls stop a disk before it could leave the grid.
            let out = if ky == CROSS_Y_PLUS {
                row + 1 == self.grid.nrows
            } else {
                row == 0
            };
            if out {
                ty = f64::INFINITY;
            }
        }
        let (dt, kind) = if tx <= ty { (tx, kx) } else { (ty, ky) };
        (d.t + dt.max(0.0), kind, NONE)
    }

    /// Next contact of particle `i` with wall `w` (or the time to re-predict it):
    /// (absolute time, kind, bump).
    fn predict_wall(&self, i: usize, w: usize) -> (f64, u8, u32) {
        let d = &self.disks[i];
        let s = &self.walls[w];
        let radius = self.species[d.species as usize].radius;
        let kind = WALL_HIT + w as u8;
        let mut best = (f64::INFINITY, kind, NONE);
        let vn = s.normal * d.v[1];
        if vn < 0.0 {
            let gap = s.normal * (d.r[1] - s.y) - radius;
            best.0 = d.t + (gap / -vn).max(0.0);
        }
        if s.bumps == 0 {
            return best;
        }
        let t = self.now;
        let dt = t - d.t;
        let (x, y) = (d.r[0] + d.v[0] * dt, d.r[1] + d.v[1] * dt);
        let lx = self.size[0];
        let xr = fold(x - s.displacement(t), lx);
        let reach = radius + s.bump_radius;
        let k0 = (xr / s.pitch).floor() as i64;
        let span = ((reach + self.bump_margin) / s.pitch).ceil() as i64;
        let v = [s.speed - d.v[0], -d.v[1]];
        for k in (k0 - span)..=(k0 + 1 + span) {
            let r = [k as f64 * s.pitch - xr, s.y - y];
            if let Some(dt) = contact_time(r, v, reach)
                && t + dt < best.0
            {
                best = (t + dt, kind, k.rem_euclid(s.bumps as i64) as u32);
            }
        }
        // Past the examined bumps after a relative travel of the margin: look again then.
        let recheck = t + self.bump_margin / v[0].abs();
        if recheck < best.0 {
            best = (recheck, WALL_RECHECK, NONE);
        }
        best
    }

    // ---- cell lists -------------------------------------------------------------------

    fn insert(&mut self, i: usize, row: usize, col: usize) {
        let cell = self.grid.cell(row, col);
        let head = self.grid.head[cell as usize];
        if head != NONE {
            self.disks[head as usize].prev = i as u32;
        }
        let d = &mut self.disks[i];
        (d.row, d.col) = (row as u32, col as u32);
        d.next = head;
        d.prev = NONE;
        self.grid.head[cell as usize] = i as u32;
    }

    fn remove(&mut self, i: usize) {
        let Disk {
            prev,
            next,
            row,
            col,
            ..
        } = self.disks[i];
        let cell = self.grid.cell(row as usize, col as usize);
        if prev == NONE {
            self.grid.head[cell as usize] = next;
        } else {
            self.disks[prev as usize].next = next;
        }
        if next != NONE {
            self.disks[next as usize].prev = prev;
        }
    }

    // ---- scheduling -------------------------------------------------------------------

    #[inline]
    fn schedule(&mut self, i: usize) {
        let p = &self.plans[i];
        self.calendar.set(i, p.collision.min(p.crossing));
    }

    /// Earliest collision of `i` with the particles of `cells` (excluding itself).
    #[inline]
    fn best_in(&self, i: usize, cells: impl Iterator<Item = u32>) -> (f64, u32) {
        let a = &self.disks[i];
        let mut best = self.best_of(i, self.loose.iter().copied());
        for cell in cells {
            let mut j = self.grid.head[cell as usize];
            while j != NONE {
                let b = &self.disks[j as usize];
                if j as usize != i {
                    let t = self.predict_pair(a, b);
                    if t < best.0 {
                        best = (t, j);
                    }
                }
                j = b.next;
            }
        }
        best
    }

    fn set_candidate(&mut self, i: usize, (time, partner): (f64, u32)) {
        let p = &mut self.plans[i];
        p.collision = time;
        p.partner = partner;
        if partner != NONE {
            p.partner_counter = self.disks[partner as usize].counter;
        }
    }

    /// Full re-prediction of `i` against its whole neighbourhood, plus its next crossing.
    fn rescan(&mut self, i: usize) {
        let d = &self.disks[i];
        let best = if d.row == NONE {
            self.best_of(i, 0..self.disks.len() as u32)
        } else {
            let window = self.grid.window(d.row as usize, d.col as usize);
            self.best_in(i, window.as_slice().iter().copied())
        };
        self.set_candidate(i, best);
        self.update_crossing(i);
    }

    /// Earliest collision of `i` with the particles `others` (excluding itself).
    fn best_of(&self, i: usize, others: impl Iterator<Item = u32>) -> (f64, u32) {
        let a = &self.disks[i];
        let mut best = (f64::INFINITY, NONE);
        for j in others {
            if j as usize != i {
                let t = self.predict_pair(a, &self.disks[j as usize]);
                if t < best.0 {
                    best = (t, j);
                }
            }
        }
        best
    }

    /// Re-predicts `i`'s next crossing, or its next wall contact if that comes first.
    fn update_crossing(&mut self, i: usize) {
        let mut next = self.predict_crossing(i);
        if B::WALLS {
            let row = self.disks[i].row;
            let bits = if row == NONE {
                0b11
            } else {
                self.wall_rows[row as usize]
            };
            for w in 0..2 {
                if bits & (1 << w) != 0 {
                    let c = self.predict_wall(i, w);
                    if c.0 < next.0 {
                        next = c;
                    }
                }
            }
        }
        let p = &mut self.plans[i];
        (p.crossing, p.crossing_kind, p.wall_target) = next;
        self.schedule(i);
    }

    fn predict_all(&mut self) {
        for i in 0..self.disks.len() {
            self.rescan(i);
        }
        self.schedule_slides();
        if B::WALLS {
            self.schedule_wall_update();
        }
    }

    fn schedule_slides(&mut self) {
        let shift = self.shift_at(self.now);
        for ifc in 0..self.grid.nrows {
            let t = self.next_slide(ifc, shift);
            self.calendar.set(self.disks.len() + ifc, t);
        }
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
        let above = (ifc + 1) % self.grid.nrows;
        let wrap = if above == 0 { self.shear_velocity } else { 0.0 };
        let rel = self.grid.speed[above] + wrap - self.grid.speed[ifc];
        let o = self.grid.interface_offset(ifc, self.now, shift);
        self.now + self.grid.time_to_slide(ifc, o, rel)
    }

    // ---- events -----------------------------------------------------------------------

    /// Moves particle `i` to time `t` along its straight path (x folded into the box).
    #[inline]
    fn advance(&mut self, i: usize, t: f64) {
        let lx = self.size[0];
        let d = &mut self.disks[i];
        let dt = t - d.t;
        d.r[0] = fold(d.r[0] + d.v[0] * dt, lx);
        d.r[1] += d.v[1] * dt;
        d.t = t;
    }

    fn cross(&mut self, i: usize) {
        let t = self.now;
        self.advance(i, t);
        let (row, col) = (self.disks[i].row as usize, self.disks[i].col as usize);
        let (ncols, nrows) = (self.grid.ncols, self.grid.nrows);
        let (new_row, new_col) = match self.plans[i].crossing_kind {
            CROSS_X_PLUS => (row, if col + 1 == ncols { 0 } else { col + 1 }),
            CROSS_X_MINUS => (row, if col == 0 { ncols - 1 } else { col - 1 }),
            kind => {
                let up = kind == CROSS_Y_PLUS;
                let new_row = if up {
                    (row + 1) % nrows
                } else {
                    (row + nrows - 1) % nrows
                };
                let wrapped = if up { new_row == 0 } else { row == 0 };
                if wrapped {
                    let sign = if up { -1.0 } else { 1.0 };
                    let shift = self.shift_at(t);
                    let (lx, ly, u) = (self.size[0], self.size[1], self.shear_velocity);
                    let d = &mut self.disks[i];
                    d.r[1] += sign * ly;
                    if B::SHEARED {
                        d.r[0] = fold(d.r[0] + sign * shift, lx);
                        d.v[0] += sign * u;
                    }
                }
                let x = self.disks[i].r[0];
                (new_row, self.grid.col_of(new_row, x, t))
            }
        };
        self.remove(i);
        self.insert(i, new_row, new_col);
        let p = self.plans[i];
        // In a small box every image is a candidate, and which images are near changes as
        // the particle moves: re-predict against everything at each crossing.
        let candidate_valid = !self.all_images
            && (p.partner == NONE || self.disks[p.partner as usize].counter == p.partner_counter);
        let best = if !candidate_valid {
            let window = self.grid.window(new_row, new_col);
            self.best_in(i, window.as_slice().iter().copied())
        } else if new_row == row {
            let dir = if p.crossing_kind == CROSS_X_PLUS {
                1
            } else {
                -1
            };
            self.best_in(
                i,
                self.grid.entering_after_x_move(row, col, dir).into_iter(),
            )
        } else {
            let (old, new) = (
                self.grid.window(row, col),
                self.grid.window(new_row, new_col),
            );
            self.best_in(
                i,
                new.as_slice().iter().copied().filter(|&c| !old.contains(c)),
            )
        };
        if !candidate_valid || best.0 < p.collision {
            self.set_candidate(i, best);
        }
        self.update_crossing(i);
    }

    fn slide(&mut self, ifc: usize) {
        let shift = self.shift_at(self.now);
        let above = (ifc + 1) % self.grid.nrows;
        let wrap = if above == 0 { self.shear_velocity } else { 0.0 };
        let rel = self.grid.speed[above] + wrap - self.grid.speed[ifc];
        let dir = if rel > 0.0 { 1 } else { -1 };
        let mut pairs: Vec<(u32, u32)> = self.grid.slide(ifc, dir).collect();
        if self.all_images {
            // Small box: the rows' relative images move too; re-predict all pairs across.
            let (ncols, above) = (self.grid.ncols, (ifc + 1) % self.grid.nrows);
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
            let mut a = self.grid.head[lower as usize];
            while a != NONE {
                let mut b = self.grid.head[upper as usize];
                while b != NONE {
                    let (ia, ib) = (a as usize, b as usize);
                    let t = self.predict_pair(&self.disks[ia], &self.disks[ib]);
                    if t < self.plans[ia].collision {
                        self.set_candidate(ia, (t, b));
                        self.schedule(ia);
                    }
                    if t < self.plans[ib].collision {
                        self.set_candidate(ib, (t, a));
                        self.schedule(ib);
                    }
                    b = self.disks[ib].next;
                }
                a = self.disks[a as usize].next;
            }
        }
        let t = self.next_slide(ifc, shift);
        self.calendar.set(self.disks.len() + ifc, t);
    }

    fn collide<O: Observer>(&mut self, i: usize, j: usize, observer: &mut O) -> Result<()> {
        let t = self.now;
        self.advance(i, t);
        self.advance(j, t);
        let (a, b) = (self.disks[i], self.disks[j]);
        let (r, v) = self.nearest(&a, &b, t);
        // Collide with j's image: its velocity differs from j's by the image velocity.
        let image = [v[0] - (b.v[0] - a.v[0]), v[1] - (b.v[1] - a.v[1])];
        let (mut vi, mut vj) = (a.v, [b.v[0] + image[0], b.v[1] + image[1]]);
        let (inv_mi, inv_mj) = (
            self.species[a.species as usize].inv_mass,
            self.species[b.species as usize].inv_mass,
        );
        let (since_i, since_j) = if L::TRACKS_HISTORY {
            (t - self.last_collision[i], t - self.last_collision[j])
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        let law = &self.law;
        if let Some(impulse) = collide(r, &mut vi, &mut vj, inv_mi, inv_mj, |gn| {
            law.restitution(gn, since_i, since_j)
        }) {
            self.disks[i].v = vi;
            self.disks[j].v = [vj[0] - image[0], vj[1] - image[1]];
            observer.collision(&CollisionRecord {
                time: self.epoch + t,
                i: self.ids[i],
                j: self.ids[j],
                position_i: a.r,
                contact: r,
                velocities_before: [a.v, b.v],
                impulse,
            });
        }
        if L::CAN_COLLAPSE && self.law.nominal() < 1.0 {
            self.watch_collapse(i, j, since_i, since_j)?;
        }
        if L::TRACKS_HISTORY {
            self.last_collision[i] = t;
            self.last_collision[j] = t;
        }
        self.disks[i].counter = self.disks[i].counter.wrapping_add(1);
        self.disks[j].counter = self.disks[j].counter.wrapping_add(1);
        self.rescan(i);
        self.rescan(j);
        Ok(())
    }

    /// Vector from bump `k` of wall `w` to particle `i` at clock `t` (nearest image in x).
    fn bump_to_disk(&self, i: usize, w: usize, k: u32, t: f64) -> Vec2 {
        let (d, s) = (&self.disks[i], &self.walls[w]);
        let dt = t - d.t;
        let bx = s.displacement(t) + k as f64 * s.pitch;
        [
            fold_centered(d.r[0] + d.v[0] * dt - bx, self.size[0]),
            d.r[1] + d.v[1] * dt - s.y,
        ]
    }

    fn hit_wall<O: Observer>(&mut self, i: usize, w: usize, bump: u32, observer: &mut O) {
        let t = self.now;
        self.advance(i, t);
        let d = self.disks[i];
        let s = self.walls[w];
        let radius = self.species[d.species as usize].radius;
        let (n, beta) = if bump == NONE {
            ([0.0, s.normal], s.wall.tangential)
        } else {
            let r = self.bump_to_disk(i, w, bump, t);
            let len = (r[0] * r[0] + r[1] * r[1]).sqrt();
            ([r[0] / len, r[1] / len], -1.0)
        };
        // The rule uses the exact prescribed speed (the piecewise-constant one moves the
        // bumps) unless that would leave the disk approaching the moving bump, which only a
        // coarse update interval allows: then the bump's own speed.
        let exact = s.wall.speed.exact(self.epoch + t);
        // A law's protection against collapse (TC model, speed threshold) covers wall
        // contacts too: where it would make a binary collision elastic, the contact is.
        let mut e = s.wall.restitution;
        if L::TRACKS_HISTORY || self.law.nominal() < 1.0 {
            let since = if L::TRACKS_HISTORY {
                t - self.last_collision[i]
            } else {
                f64::INFINITY
            };
            let g_n = -((d.v[0] - exact) * n[0] + d.v[1] * n[1]);
            if self.law.nominal() < 1.0 && self.law.restitution(g_n, since, f64::INFINITY) == 1.0 {
                e = 1.0;
            }
            if L::TRACKS_HISTORY {
                self.last_collision[i] = t;
            }
        }
        let receding = |v: Vec2| (v[0] - s.speed) * n[0] + v[1] * n[1] >= 0.0;
        let (u, v) = match reflect(d.v, n, exact, e, beta) {
            Some(v) if receding(v) => (exact, Some(v)),
            _ => (s.speed, reflect(d.v, n, s.speed, e, beta)),
        };
        // Leave with at least a round-off-proof normal speed relative to the moving surface
        // (10⁻⁹ of the approach speed; matters only for e_w ≈ 0): otherwise the next
        // prediction, made from slightly different arithmetic, could find the disk still
        // touching and approaching and hit it again and again at the same instant.
        let v = v.map(|mut v| {
            let g_n = (v[0] - s.speed) * n[0] + v[1] * n[1];
            let g_in = ((d.v[0] - s.speed) * n[0] + d.v[1] * n[1]).abs();
            let floor = 1e-9 * g_in;
            if g_n < floor {
                v[0] += (floor - g_n) * n[0];
                v[1] += (floor - g_n) * n[1];
            }
            v
        });
        if let Some(v) = v {
            let m = 1.0 / self.species[d.species as usize].inv_mass;
            let (g0, g1) = ([d.v[0] - u, d.v[1]], [v[0] - u, v[1]]);
            let energy_lost =
                0.5 * m * (g0[0] * g0[0] + g0[1] * g0[1] - g1[0] * g1[0] - g1[1] * g1[1]);
            self.disks[i].v = v;
            observer.wall(&WallRecord {
                time: self.epoch + t,
                particle: self.ids[i],
                wall: w as u8,
                bump: (bump != NONE).then_some(bump),
                position: d.r,
                to_contact: [-radius * n[0], -radius * n[1]],
                velocity_before: d.v,
                impulse: [m * (v[0] - d.v[0]), m * (v[1] - d.v[1])],
                energy_lost,
            });
        }
        self.disks[i].counter = self.disks[i].counter.wrapping_add(1);
        self.rescan(i);
    }

    /// A wall's speed changes: moves the walls' programs on, then re-predicts what depends
    /// on the speeds (all crossings and slides if the rows follow the walls, else only the
    /// wall contacts of disks near the walls).
    fn update_walls(&mut self) {
        let t = self.now;
        // The event is the earliest segment end (compared as is: the clock's round-off
        // must not postpone it).
        let due = self
            .walls
            .iter()
            .map(|s| s.end)
            .fold(f64::INFINITY, f64::min);
        for s in &mut self.walls {
            if s.end <= due {
                s.x = s.displacement(t);
                s.since = t;
                s.segment += 1;
                (s.speed, s.end) = s.wall.speed.segment(s.segment);
            }
        }
        if self.rows_follow_walls {
            let speeds = wall_profile(&self.walls, self.grid.nrows);
            self.grid.set_speeds(t, &speeds);
            for i in 0..self.disks.len() {
                self.update_crossing(i);
            }
            self.schedule_slides();
        } else {
            for k in 0..self.loose.len() {
                self.update_crossing(self.loose[k] as usize);
            }
            for r in 0..self.grid.nrows {
                if self.wall_rows[r] == 0 {
                    continue;
                }
                for c in 0..self.grid.ncols {
                    let mut j = self.grid.head[self.grid.cell(r, c) as usize];
                    while j != NONE {
                        self.update_crossing(j as usize);
                        j = self.disks[j as usize].next;
                    }
                }
            }
        }
        self.schedule_wall_update();
    }

    fn schedule_wall_update(&mut self) {
        let end = self
            .walls
            .iter()
            .map(|s| s.end)
            .fold(f64::INFINITY, f64::min);
        let slot = self.disks.len() + self.grid.nrows;
        self.calendar.set(slot, end - self.epoch);
    }

    /// Current speeds of the bottom and top wall (`[0, 0]` without walls).
    pub fn wall_speeds(&self) -> [f64; 2] {
        let mut u = [0.0; 2];
        for (w, s) in self.walls.iter().enumerate() {
            u[w] = s.speed;
        }
        u
    }

    /// Tangential displacements of the bottom and top wall since time 0.
    pub fn wall_displacements(&self) -> [f64; 2] {
        let mut x = [0.0; 2];
        for (w, s) in self.walls.iter().enumerate() {
            x[w] = s.displacement(self.now) - s.wall.bumps.map_or(0.0, |b| b.offset);
        }
        x
    }

    /// Smallest gap `distance − reach` between any disk and wall `w` now, by brute force
    /// over every bump (negative: the disk is inside the wall).
    fn wall_gap(&self, i: usize, w: usize) -> f64 {
        let (d, s) = (&self.disks[i], &self.walls[w]);
        let radius = self.species[d.species as usize].radius;
        let y = d.r[1] + d.v[1] * (self.now - d.t);
        let mut gap = s.normal * (y - s.y) - radius;
        if gap > 2.0 * s.bump_radius {
            // Too far above the bumps' tops to touch one.
            return gap - s.bump_radius;
        }
        for k in 0..s.bumps {
            let r = self.bump_to_disk(i, w, k, self.now);
            gap = gap.min((r[0] * r[0] + r[1] * r[1]).sqrt() - radius - s.bump_radius);
        }
        gap
    }

    /// Earliest contact of `i` with wall `w` on its current path, by brute force over every
    /// bump and the wall's present speed (for the audit).
    fn wall_contact_brute_force(&self, i: usize, w: usize) -> f64 {
        let (d, s) = (&self.disks[i], &self.walls[w]);
        let radius = self.species[d.species as usize].radius;
        let mut best = f64::INFINITY;
        let vn = s.normal * d.v[1];
        if vn < 0.0 {
            let gap = s.normal * (d.r[1] - s.y) - radius;
            best = d.t + (gap / -vn).max(0.0);
        }
        let v = [s.speed - d.v[0], -d.v[1]];
        for k in 0..s.bumps {
            let r = self.bump_to_disk(i, w, k, self.now);
            let r = [-r[0], -r[1]];
            // Every image of the bump along x that the disk can reach.
            for m in -2..=2 {
                let ri = [r[0] + m as f64 * self.size[0], r[1]];
                if let Some(dt) = contact_time(ri, v, radius + s.bump_radius) {
                    best = best.min(self.now + dt);
                }
            }
        }
        best
    }

    fn watch_collapse(&mut self, i: usize, j: usize, since_i: f64, since_j: f64) -> Result<()> {
        let rapid = COLLAPSE_FRACTION * self.mean_collision_interval;
        for (p, since) in [(i, since_i), (j, since_j)] {
            self.streak[p] = if since < rapid {
                self.streak[p].saturating_add(1)
            } else {
                0
            };
        }
        let worst = self.streak[i].max(self.streak[j]);
        if worst < COLLAPSE_STREAK {
            return Ok(());
        }
        let d = &self.disks[if self.disks[i].row == NONE { j } else { i }];
        let mut particles = vec![self.ids[i], self.ids[j]];
        let window = if d.row == NONE {
            None
        } else {
            Some(self.grid.window(d.row as usize, d.col as usize))
        };
        for &cell in window.as_ref().map_or(&[][..], |w| w.as_slice()) {
            let mut k = self.grid.head[cell as usize];
            while k != NONE {
                let d = &self.disks[k as usize];
                let id = self.ids[k as usize];
                if self.streak[k as usize] > 0 && !particles.contains(&id) {
                    particles.push(id);
                }
                k = d.next;
            }
        }
        particles.sort_unstable();
        Err(Error::Collapse {
            time: self.time(),
            particles,
            collisions: worst as u32,
            interval: rapid,
            restitution: self.law.nominal(),
            suggested_tc: 1e-4 * self.mean_collision_interval,
        })
    }

    /// The state's time scales: Enskog's collision frequency and the bound on the rate of
    /// particle events used by the stall watchdog (see [`super::stall`]).
    fn time_scales(&self) -> TimeScales {
        let n = self.disks.len() as f64;
        let area = self.size[0] * self.size[1];
        let (mut ke, mut speed) = (0.0, [0.0; 2]);
        for (v, m) in self.peculiar_velocities() {
            ke += 0.5 * m * (v[0] * v[0] + v[1] * v[1]);
            speed[0] += v[0].abs();
            speed[1] += v[1].abs();
        }
        let (mut sigma, mut solid) = (0.0, 0.0);
        for d in &self.disks {
            let s = 2.0 * self.species[d.species as usize].radius;
            sigma += s;
            solid += std::f64::consts::PI * s * s / 4.0;
        }
        let (t, sigma, nu) = (ke / n, sigma / n, solid / area);
        let collision_rate = |t: f64| {
            2.0 * std::f64::consts::PI.sqrt()
                * (n / area)
                * sigma
                * crate::theory::chi(nu)
                * t.sqrt()
        };
        // Fastest imposed frame speed and the shear rate it implies.
        let wall_speed = self.walls.iter().map(|w| w.speed.abs()).fold(0.0, f64::max);
        let frame = self.shear_velocity.abs().max(wall_speed);
        let shear = frame / self.size[1];
        let speed = speed.map(|s| s / n);
        TimeScales {
            collision_frequency: collision_rate(t),
            event_rate_bound: n
                * (3.0 * collision_rate(t + (shear * sigma).powi(2))
                    + 2.0 * (speed[0] + frame) / self.grid.w
                    + speed[1] / self.grid.h),
        }
    }

    /// Particle events so far (the clock's own slides, wall updates and rebases excluded).
    fn particle_events(&self) -> u64 {
        let c = &self.counts;
        c.collision + c.cell_crossing + c.stale + c.wall + c.wall_recheck
    }

    /// The stall watchdog's check at the end of a rebase window (see [`super::stall`]).
    fn watch_stall(&mut self) -> Result<()> {
        let rate = self.time_scales().event_rate_bound;
        match self.stall.judge(self.particle_events(), self.now, rate) {
            Verdict::Fine => Ok(()),
            Verdict::Suspect => {
                let counters = self.disks.iter().map(|d| d.counter).collect();
                self.stall.suspect(counters);
                Ok(())
            }
            Verdict::Stalled {
                counters,
                events,
                ratio,
            } => Err(self.stall_error(&counters, events, ratio)),
        }
    }

    /// Where a stall is: the particles whose velocity changed most often since `counters`
    /// were recorded, and the wall they sit at, if any.
    fn stall_error(&self, counters: &[u32], events: u64, ratio: f64) -> Error {
        let mut active: Vec<(u32, usize)> = self
            .disks
            .iter()
            .zip(counters)
            .enumerate()
            .map(|(i, (d, &c))| (d.counter.wrapping_sub(c), i))
            .filter(|&(k, _)| k > 0)
            .collect();
        active.sort_unstable_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        active.truncate(12);
        let (mut place, mut at_wall) = (String::new(), false);
        if let Some(&(_, i)) = active.first() {
            let d = &self.disks[i];
            let y = d.r[1] + d.v[1] * (self.now - d.t);
            let x = fold(d.r[0] + d.v[0] * (self.now - d.t), self.size[0]);
            place = format!(" around (x, y) = ({x:.4}, {y:.4})");
            let gap = |w: usize| (self.wall_gap(i, w), w);
            if let Some((g, w)) = (0..self.walls.len())
                .map(gap)
                .min_by(|a, b| a.0.total_cmp(&b.0))
                && g < self.species[d.species as usize].radius
            {
                at_wall = true;
                place.push_str(if w == 0 {
                    ", at the bottom wall"
                } else {
                    ", at the top wall"
                });
            }
        }
        let mut particles: Vec<u32> = active.iter().map(|&(_, i)| self.ids[i]).collect();
        particles.sort_unstable();
        let e = self.law.nominal();
        let mut advice = if L::CAN_COLLAPSE {
            format!(
                "Hard disks with constant restitution {e} stall here: protect the run with the TC \
                 model (`collision.tc`, in a Couette scene `channel.tc`, e.g. {:.3e}) or a speed \
                 threshold (`collision.g_min`)",
                1e-4 * self.mean_collision_interval
            )
        } else if L::TRACKS_HISTORY {
            format!(
                "The TC model in force does not break it at restitution {e}: lengthen its \
                 duration (`collision.tc`, `channel.tc`) or raise the restitution"
            )
        } else {
            format!("Raise the restitution ({e}) or the speed threshold (`collision.g_min`)")
        };
        if at_wall {
            advice.push_str(
                "; at a wall, a wall restitution above 0 (`channel.wall_restitution`) lets disks leave it",
            );
        }
        Error::Stall {
            time: self.time(),
            events,
            ratio,
            particles,
            place,
            advice,
        }
    }

    /// Stops the run with [`Error::EventLimit`] once `limit` events (all kinds) have been
    /// executed; checked at clock rebases, so up to `20 N` (at least 1000) events late.
    /// `u64::MAX` (the default) never stops.
    pub fn set_event_limit(&mut self, limit: u64) {
        self.event_limit = limit;
    }

    /// Smallest ratio of simulated time to the time the state's time scales predict, over
    /// the stall watchdog's windows so far (`∞` before the first; the run stops below
    /// [`super::stall::STALL_RATIO`] twice in a row).
    pub fn slowest_progress(&self) -> f64 {
        self.stall.slowest()
    }

    /// Advances every particle to now and restarts the clock at zero, so that time-stamps
    /// stay small and exact however long the run; optionally re-sorts particles by cell.
    fn rebase(&mut self) {
        let t = self.now;
        for i in 0..self.disks.len() {
            self.advance(i, t);
            self.disks[i].t = 0.0;
        }
        for p in &mut self.plans {
            p.collision -= t;
            p.crossing -= t;
        }
        for l in &mut self.last_collision {
            *l -= t;
        }
        for s in &mut self.walls {
            s.x = fold(s.displacement(t), self.size[0]);
            s.since = 0.0;
        }
        self.grid.rebase(t);
        self.shift0 = self.shift_at(t);
        self.calendar.shift(t);
        self.epoch += t;
        self.now = 0.0;
        if self.counts.collision > 0 {
            let n = self.disks.len() as f64;
            self.mean_collision_interval = self.epoch * n / (2.0 * self.counts.collision as f64);
        }
        if self.reorder {
            self.sort_by_cell();
        }
        self.events_since_rebase = 0;
        self.counts.rebase += 1;
    }

    /// Permutes particles so that each cell's particles sit together in memory.
    fn sort_by_cell(&mut self) {
        let n = self.disks.len();
        let mut order: Vec<u32> = Vec::with_capacity(n);
        for cell in 0..self.grid.head.len() {
            let mut j = self.grid.head[cell];
            while j != NONE {
                order.push(j);
                j = self.disks[j as usize].next;
            }
        }
        order.extend_from_slice(&self.loose);
        let mut new_index = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            new_index[old as usize] = new as u32;
        }
        let remap = |x: u32| {
            if x == NONE {
                NONE
            } else {
                new_index[x as usize]
            }
        };
        let disks: Vec<Disk> = order
            .iter()
            .map(|&o| {
                let mut d = self.disks[o as usize];
                d.next = remap(d.next);
                d.prev = remap(d.prev);
                d
            })
            .collect();
        let plans: Vec<Plan> = order
            .iter()
            .map(|&o| {
                let mut p = self.plans[o as usize];
                p.partner = remap(p.partner);
                p
            })
            .collect();
        for h in &mut self.grid.head {
            *h = remap(*h);
        }
        for l in &mut self.loose {
            *l = remap(*l);
        }
        if L::TRACKS_HISTORY {
            self.last_collision = order
                .iter()
                .map(|&o| self.last_collision[o as usize])
                .collect();
        }
        if L::CAN_COLLAPSE {
            self.streak = order.iter().map(|&o| self.streak[o as usize]).collect();
        }
        self.ids = order.iter().map(|&o| self.ids[o as usize]).collect();
        self.disks = disks;
        self.plans = plans;
        for i in 0..n {
            self.schedule(i);
        }
    }

    fn check_no_overlap(&self) -> Result<()> {
        for i in 0..self.disks.len() {
            for w in 0..self.walls.len() {
                let gap = self.wall_gap(i, w);
                if gap < -1e-12 * self.species[self.disks[i].species as usize].radius {
                    return Err(Error::InvalidState(format!(
                        "particle {} overlaps the {} wall by {:.6e}",
                        self.ids[i],
                        if w == 0 { "bottom" } else { "top" },
                        -gap
                    )));
                }
            }
            let a = &self.disks[i];
            for j in self.neighbours(i) {
                let b = &self.disks[j as usize];
                if (j as usize) > i {
                    let (r, _) = self.nearest(a, b, self.now);
                    let sigma = self.contact_distance(a, b);
                    if r[0] * r[0] + r[1] * r[1] < sigma * sigma * (1.0 - 1e-12) {
                        return Err(Error::InvalidState(format!(
                            "particles {} and {} overlap (distance {:.6e} < contact {sigma:.6e})",
                            self.ids[i],
                            self.ids[j as usize],
                            (r[0] * r[0] + r[1] * r[1]).sqrt()
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    /// Every particle that can touch `i` without either crossing a cell: its window's and
    /// the loose ones (all particles for a loose `i`). For diagnostics.
    fn neighbours(&self, i: usize) -> Vec<u32> {
        let a = &self.disks[i];
        if a.row == NONE {
            return (0..self.disks.len() as u32).collect();
        }
        let mut out = self.loose.clone();
        let window = self.grid.window(a.row as usize, a.col as usize);
        for &cell in window.as_slice() {
            let mut j = self.grid.head[cell as usize];
            while j != NONE {
                out.push(j);
                j = self.disks[j as usize].next;
            }
        }
        out
    }

    /// Smallest relative gap `(|r| − σ)/σ` over neighbouring pairs now (negative: overlap),
    /// in O(N) through the cells; `+∞` with fewer than two particles.
    pub fn min_gap(&self) -> f64 {
        let mut best = f64::INFINITY;
        for (i, a) in self.disks.iter().enumerate() {
            for j in self.neighbours(i) {
                let b = &self.disks[j as usize];
                if j as usize > i {
                    let sigma = self.contact_distance(a, b);
                    let (r, _) = self.nearest(a, b, self.now);
                    best = best.min(((r[0] * r[0] + r[1] * r[1]).sqrt() - sigma) / sigma);
                }
            }
        }
        best
    }

    /// Brute-force audit of the scheduling invariant, for tests. O(N²). Checks that
    /// - every pair closer than one cell is in each other's neighbour window;
    /// - every neighbour pair that will touch (on current paths) does so no earlier than the
    ///   pending event of one of the two;
    /// - no pair overlaps by more than `overlap_tolerance` of its contact distance.
    ///
    /// Returns the smallest relative gap `(|r| − σ)/σ`.
    #[doc(hidden)]
    pub fn audit(&self, overlap_tolerance: f64) -> std::result::Result<f64, String> {
        let n = self.disks.len();
        let pending = |i: usize| {
            let p = &self.plans[i];
            p.collision.min(p.crossing)
        };
        let cell_side = self.grid.w.min(self.grid.h);
        let mut min_gap = f64::INFINITY;
        for i in 0..n {
            for w in 0..self.walls.len() {
                let id = self.ids[i];
                let reach = self.walls[w]
                    .wall
                    .reach(self.species[self.disks[i].species as usize].radius);
                let gap = self.wall_gap(i, w) / reach;
                min_gap = min_gap.min(gap);
                if gap < -overlap_tolerance {
                    return Err(format!("id {id} is inside wall {w} by {:.3e}", -gap));
                }
                let t = self.wall_contact_brute_force(i, w);
                let slack = 1e-9 * (1.0 + self.now.abs());
                if t < pending(i) - slack {
                    return Err(format!(
                        "id {id} touches wall {w} at {t} but its pending event is at {} (now {})",
                        pending(i),
                        self.now
                    ));
                }
            }
            let a = &self.disks[i];
            let window = (a.row != NONE).then(|| self.grid.window(a.row as usize, a.col as usize));
            for j in (i + 1)..n {
                let b = &self.disks[j];
                let (id_a, id_b) = (self.ids[i], self.ids[j]);
                let sigma = self.contact_distance(a, b);
                let (r, _) = self.nearest(a, b, self.now);
                let dist = (r[0] * r[0] + r[1] * r[1]).sqrt();
                let gap = (dist - sigma) / sigma;
                min_gap = min_gap.min(gap);
                if gap < -overlap_tolerance {
                    return Err(format!("ids {id_a} and {id_b} overlap by {:.3e} σ", -gap));
                }
                let neighbours = match &window {
                    Some(w) if b.row != NONE => {
                        w.contains(self.grid.cell(b.row as usize, b.col as usize))
                    }
                    _ => true, // a loose particle is every particle's neighbour
                };
                if !neighbours {
                    if dist < cell_side * (1.0 - 1e-9) {
                        return Err(format!(
                            "ids {id_a} and {id_b} are {dist} apart but not neighbours"
                        ));
                    }
                    continue;
                }
                let t = self.predict_pair(a, b);
                let slack = 1e-9 * (1.0 + self.now.abs());
                if t < pending(i).min(pending(j)) - slack {
                    return Err(format!(
                        "ids {id_a} and {id_b} touch at {t} but their pending events are at {} and {} (now {})",
                        pending(i),
                        pending(j),
                        self.now
                    ));
                }
            }
        }
        Ok(min_gap)
    }
}
