//! The events: flights set after an event, cell crossings, row slides, collisions.

use super::*;

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    /// Sets particle `i`'s flight so that it is at `r` (x folded into the box here) with
    /// velocity `v` at clock `t`.
    #[inline]
    pub(super) fn set_flight(&mut self, i: usize, r: Vec2, v: Vec2, t: f64) {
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

    pub(super) fn cross(&mut self, i: usize, side: Side) {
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

    pub(super) fn slide(&mut self, ifc: usize) {
        let shift = self.shift_at(self.now);
        let above = self.grid.above(ifc);
        let wrap = if above == 0 { self.shear_velocity } else { 0.0 };
        let rel = self.grid.speed[above] + wrap - self.grid.speed[ifc];
        let dir = if rel > 0.0 { 1 } else { -1 };
        if self.all_images {
            // The interface advances; the cells it reports entering are not needed here.
            let _ = self.grid.slide(ifc, dir);
            // Small box: the rows' relative images move too; re-predict every pair of disks
            // across the interface. Each row's disks are gathered once, cell by cell, so that
            // an empty cell costs one list head instead of a row of cell pairs; every disk is
            // offered its partners in the order of the cell pairs (lower cell, upper cell).
            let (lower, upper) = (self.row_disks(ifc), self.row_disks(above));
            for &a in &lower {
                for &b in &upper {
                    self.offer_pair(a, b);
                }
            }
        } else {
            let pairs: Vec<(u32, u32)> = self.grid.slide(ifc, dir).collect();
            for (lower, upper) in pairs {
                let mut a = self.lists.first(lower);
                while a != NONE {
                    let mut b = self.lists.first(upper);
                    while b != NONE {
                        self.offer_pair(a, b);
                        b = self.lists.after(b);
                    }
                    a = self.lists.after(a);
                }
            }
        }
        let t = self.next_slide(ifc, shift);
        self.calendar.set(self.flights.len() + ifc, t);
    }

    /// Predicts disks `a` and `b` as a pair and makes it either disk's candidate if it comes
    /// sooner than the one it has.
    #[inline]
    fn offer_pair(&mut self, a: u32, b: u32) {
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
    }

    /// The disks of row `row`, cell by cell (column order), each cell's in its list's order.
    fn row_disks(&self, row: usize) -> Vec<u32> {
        let mut out = Vec::new();
        for col in 0..self.grid.ncols {
            let mut a = self.lists.first(self.grid.cell(row, col));
            while a != NONE {
                out.push(a);
                a = self.lists.after(a);
            }
        }
        out
    }

    pub(super) fn collide<O: Observer>(
        &mut self,
        i: usize,
        j: usize,
        observer: &mut O,
    ) -> Result<()> {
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
            let mut vj_box = [vj[0] - image[0], vj[1] - image[1]];
            let (pi, li) = self.plate_kick(&mut vi, impulse.magnitude, inv_mi);
            let (pj, lj) = self.plate_kick(&mut vj_box, impulse.magnitude, inv_mj);
            self.set_flight(i, ra, vi, t);
            self.set_flight(j, rb, vj_box, t);
            observer.collision(&CollisionRecord {
                time: self.epoch + t,
                i: self.ids[i],
                j: self.ids[j],
                position_i: [fold(ra[0], self.size[0]), ra[1]],
                contact: r,
                velocities_before: [va, vb],
                impulse,
                plates: [pi, pj],
                plate_loss: li + lj,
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
