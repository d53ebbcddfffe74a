//! The clock: rebasing time stamps to zero, re-sorting particles by cell.

use super::*;

/// Box lengths a disk may travel between two rebases (see [`Simulation::rebase_horizon`]).
const HORIZON_BOXES: f64 = 16.0;

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    /// Advances every particle to now and restarts the clock at zero, so that time-stamps
    /// stay small and exact however long the run; optionally re-sorts particles by cell.
    pub(super) fn rebase(&mut self) {
        let t = self.now;
        for i in 0..self.flights.len() {
            let (r, v) = self.flight(&self.flights[i], t);
            self.set_flight(i, r, v, 0.0);
        }
        // Stamps start again: a current plan keeps stamp 1, a stale one 0, every disk changed
        // at 1.
        for i in 0..self.entries.len() {
            let current = self.is_current(&self.entries[i].plan);
            let p = &mut self.entries[i].plan;
            p.collision -= t;
            p.crossing -= t;
            p.predicted = u32::from(current);
        }
        for e in &mut self.entries {
            e.tag.changed = 1;
            e.tag.last_collision -= t;
        }
        self.stamp = 1;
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
            let n = self.flights.len() as f64;
            self.mean_collision_interval = self.epoch * n / (2.0 * self.counts.collision as f64);
        }
        if self.reorder {
            self.sort_by_cell();
        }
        self.rebase_at = self.rebase_horizon();
        self.events_since_rebase = 0;
        self.counts.rebase += 1;
    }

    /// The clock time by which the next rebase is due: when the fastest disk (lab frame, plus
    /// a Lees–Edwards wrap's jump) could have travelled [`HORIZON_BOXES`] times the box's
    /// shorter side, and, under gravity, when `½ |g| t²` reaches the smallest diameter. A
    /// flight's anchor `r₀` then lies within 16 box lengths of its position, so that
    /// `r₀ + v t` keeps all but the last few bits, and a disk's height above a floor is as
    /// exact as its last bounce's (a run's last bits decide whether tiny bounces on an
    /// inelastic base end in a stall). Dense systems reach their event interval first; sparse
    /// ones (a few disks bouncing under gravity) would otherwise extrapolate over thousands of
    /// flights.
    pub(super) fn rebase_horizon(&self) -> f64 {
        let speed = self
            .flights
            .iter()
            .map(|d| d.v0[0].abs().max(d.v0[1].abs()))
            .fold(0.0, f64::max)
            + self.shear_velocity.abs();
        let reach = HORIZON_BOXES * self.size[0].min(self.size[1]);
        let mut horizon = reach / speed;
        if B::GRAVITY {
            let g = self.boundary.gravity();
            let g = g[0].abs().max(g[1].abs());
            let diameter = 2.0
                * self
                    .species
                    .iter()
                    .map(|s| s.radius)
                    .fold(f64::INFINITY, f64::min);
            horizon = horizon.min((2.0 * diameter / g).sqrt());
        }
        self.now + horizon
    }

    /// Permutes particles so that each cell's particles sit together in memory, and
    /// reschedules them.
    pub(super) fn sort_by_cell(&mut self) {
        self.permute_by_cell();
        self.schedule_particles();
    }

    /// [`Self::sort_by_cell`]'s permutation alone (the calendar is left as it was).
    pub(super) fn permute_by_cell(&mut self) {
        let n = self.flights.len();
        let order = self.scan_order();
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
        // In place: the arrays keep the memory (and the huge pages) they were given.
        pages::permute(&mut self.flights, &order);
        if !self.radii.is_empty() {
            pages::permute(&mut self.radii, &order);
        }
        pages::permute(&mut self.entries, &order);
        for e in &mut self.entries {
            e.plan.partner = remap(e.plan.partner);
        }
        self.lists.renumber(&order, remap);
        for l in &mut self.loose {
            *l = remap(*l);
        }
        pages::permute(&mut self.ids, &order);
        if let Some(s) = self.spins.as_mut() {
            pages::permute(&mut s.omega, &order);
        }
    }
}
