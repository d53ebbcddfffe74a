//! The clock: rebasing time stamps to zero, re-sorting particles by cell.

use super::*;

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    /// Advances every particle to now and restarts the clock at zero, so that time-stamps
    /// stay small and exact however long the run; optionally re-sorts particles by cell.
    pub(super) fn rebase(&mut self) {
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

    /// Permutes particles so that each cell's particles sit together in memory, and
    /// reschedules them.
    pub(super) fn sort_by_cell(&mut self) {
        self.permute_by_cell();
        self.schedule_particles();
    }

    /// [`Self::sort_by_cell`]'s permutation alone (the calendar is left as it was).
    pub(super) fn permute_by_cell(&mut self) {
        let n = self.disks.len();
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
        pages::permute(&mut self.disks, &order);
        pages::permute(&mut self.plans, &order);
        for p in &mut self.plans {
            p.partner = remap(p.partner);
        }
        self.lists.renumber(&order, remap);
        for l in &mut self.loose {
            *l = remap(*l);
        }
        if self.law.tracks_history() {
            pages::permute(&mut self.last_collision, &order);
        }
        if self.law.can_collapse() {
            pages::permute(&mut self.streak, &order);
        }
        pages::permute(&mut self.ids, &order);
        if let Some(s) = self.spins.as_mut() {
            pages::permute(&mut s.omega, &order);
        }
    }
}
