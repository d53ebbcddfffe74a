//! What a simulation shows of itself and what may change between runs: time, counts, particles and their velocities, the law and the calendar, memory.

use super::*;

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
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
    pub(super) fn clear_histories(&mut self, histories: bool, streaks: bool) {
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
            plate_stream: self.plate_stream,
            plates: self.plates,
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
    pub(super) fn shift_at(&self, t: f64) -> f64 {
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
}
