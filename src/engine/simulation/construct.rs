//! Construction: a simulation built from explicit particles (checked), its cells, rows, calendar and first predictions.

use super::*;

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
            plates: None,
            plate_stream: None,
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
    pub(super) fn set_radii(&mut self) {
        let radius_of = |t: &Tag| self.species[t.species as usize].radius;
        let first = self.tags().next().map_or(0.0, radius_of);
        if self.tags().all(|t| radius_of(t) == first) {
            (self.radius, self.radii) = (first, Vec::new());
        } else {
            (self.radius, self.radii) = (f64::NAN, pages::collected(self.tags().map(radius_of)));
        }
    }
}
