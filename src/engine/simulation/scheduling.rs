//! Scheduling: the cell lists, each disk's next collision and crossing, slides of the sheared rows, the calendar.

use super::*;

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    pub(super) fn insert(&mut self, i: usize, row: usize, col: usize) {
        self.lists.insert(self.grid.cell(row, col), i as u32);
        let d = &mut self.entries[i].tag;
        (d.row, d.col) = (row as u32, col as u32);
    }

    pub(super) fn remove(&mut self, i: usize) {
        let d = &self.entries[i].tag;
        self.lists
            .remove(self.grid.cell(d.row as usize, d.col as usize), i as u32);
    }

    // ---- scheduling -------------------------------------------------------------------

    #[inline]
    pub(super) fn schedule(&mut self, i: usize) {
        let p = &self.entries[i].plan;
        self.calendar.set(i, p.collision.min(p.crossing));
    }

    /// Schedules every particle's plan, in index order (the calendar's writes then run along
    /// its arrays; its order of events, ties to the lowest slot, does not depend on the order
    /// of insertion).
    pub(super) fn schedule_particles(&mut self) {
        for i in 0..self.flights.len() {
            self.schedule(i);
        }
    }

    /// Earliest collision of `i` with the particles of `cells` (excluding itself). With
    /// prefetching, the cells' list heads are requested first, then the candidates gathered
    /// with their disks' lines requested at once, then tested in the same order: their cache
    /// misses overlap instead of following one another.
    #[inline]
    pub(super) fn best_in(&self, i: usize, cells: impl CellSet) -> (f64, u32) {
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
    pub(super) fn is_current(&self, plan: &Plan) -> bool {
        plan.partner != NONE && self.entries[plan.partner as usize].tag.changed <= plan.predicted
    }

    /// Records that disk `i`'s velocity changes now: plans made before with `i` as partner
    /// become stale.
    #[inline]
    pub(super) fn mark_changed(&mut self, i: usize) {
        let tag = &mut self.entries[i].tag;
        tag.counter = tag.counter.wrapping_add(1);
        tag.changed = self.stamp;
    }

    pub(super) fn set_candidate(&mut self, i: usize, candidate: (f64, u32)) {
        self.entries[i].plan = self.with_candidate(self.entries[i].plan, candidate);
    }

    /// `plan` with its collision candidate replaced.
    #[inline]
    pub(super) fn with_candidate(&self, mut plan: Plan, (time, partner): (f64, u32)) -> Plan {
        plan.collision = time;
        plan.partner = partner;
        plan.predicted = self.stamp;
        plan
    }

    /// Full re-prediction of `i` against its whole neighbourhood, plus its next crossing.
    pub(super) fn rescan(&mut self, i: usize) {
        self.entries[i].plan = self.fresh_plan(i);
        self.schedule(i);
    }

    /// What [`Self::rescan`] plans for `i`, without changing anything.
    #[inline]
    pub(super) fn fresh_plan(&self, i: usize) -> Plan {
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
    pub(super) fn best_of(&self, i: usize, others: impl Iterator<Item = u32>) -> (f64, u32) {
        let mut scan = self.scan(i);
        others.for_each(|j| self.test(&mut scan, j));
        scan.best
    }

    /// Re-predicts `i`'s next crossing, or its next wall contact if that comes first. A wall
    /// contact later than the planned collision need not be found: the collision (or, if it
    /// went stale, a full re-prediction) comes first, and a planned collision only moves
    /// earlier until then.
    pub(super) fn update_crossing(&mut self, i: usize) {
        let next = self.next_transit(i, self.entries[i].plan.collision);
        let p = &mut self.entries[i].plan;
        (p.crossing, p.transit, p.wall_target) = next;
        self.schedule(i);
    }

    /// `i`'s next crossing or wall contact, given its planned collision time.
    #[inline]
    pub(super) fn next_transit(&self, i: usize, collision: f64) -> (f64, Transit, u32) {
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
    pub(super) fn predict_all(&mut self, threads: usize) {
        let order = self.scan_order();
        let plans = crate::engine::parallel::chunks(&order, threads, |part| {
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

    pub(super) fn schedule_slides(&mut self) {
        let shift = self.shift_at(self.now);
        for ifc in 0..self.grid.nrows {
            let t = self.next_slide(ifc, shift);
            self.calendar.set(self.flights.len() + ifc, t);
        }
    }

    /// Every particle, cell by cell, then the loose ones: scans of every neighbourhood in
    /// this order find the neighbours' disks in cache (in index order they are spread over
    /// memory until the first re-sort).
    pub(super) fn scan_order(&self) -> Vec<u32> {
        let mut order = self.lists.in_cell_order();
        order.extend_from_slice(&self.loose);
        order
    }

    /// Calendar slots after the particles': one per row interface, one for the walls.
    pub(super) fn global_slots(&self) -> usize {
        self.grid.nrows + usize::from(B::WALLS) + usize::from(self.plate_stream.is_some())
    }

    pub(super) fn next_slide(&self, ifc: usize, shift: f64) -> f64 {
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
}
