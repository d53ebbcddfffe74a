//! Audits: overlaps, every touching pair scheduled, smallest gap.

use super::*;

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    /// The first overlap in scan order, if any (checked on `threads` threads for large
    /// systems).
    pub(super) fn check_no_overlap(&self, threads: usize) -> Result<()> {
        let found = crate::engine::parallel::chunks(&self.scan_order(), threads, |part| {
            part.iter().find_map(|&i| self.overlap_at(i as usize))
        });
        found.into_iter().flatten().next().map_or(Ok(()), Err)
    }

    /// An overlap of particle `i` with a wall or a later neighbour.
    fn overlap_at(&self, i: usize) -> Option<Error> {
        for w in 0..self.walls.len() {
            let gap = self.wall_gap(i, w);
            if gap < -1e-12 * self.radius_of(i) {
                return Some(Error::InvalidState(format!(
                    "particle {} overlaps the {} wall by {:.6e}",
                    self.ids[i],
                    if w == 0 { "bottom" } else { "top" },
                    -gap
                )));
            }
        }
        let a = &self.flights[i];
        for j in self.neighbours(i) {
            let b = &self.flights[j as usize];
            if (j as usize) > i {
                let (r, _) = self.nearest(a, b, self.now);
                let sigma = self.contact_distance(i, j as usize);
                if r[0] * r[0] + r[1] * r[1] < sigma * sigma * (1.0 - 1e-12) {
                    return Some(Error::InvalidState(format!(
                        "particles {} and {} overlap (distance {:.6e} < contact {sigma:.6e})",
                        self.ids[i],
                        self.ids[j as usize],
                        (r[0] * r[0] + r[1] * r[1]).sqrt()
                    )));
                }
            }
        }
        None
    }

    /// Every particle that can touch `i` without either crossing a cell: its window's and
    /// the loose ones (all particles for a loose `i`). For diagnostics.
    pub(super) fn neighbours(&self, i: usize) -> impl Iterator<Item = u32> + '_ {
        let a = &self.entries[i].tag;
        let (all, loose, window) = if a.row == NONE {
            (0..self.flights.len() as u32, &[][..], None)
        } else {
            let window = self.grid.window(a.row as usize, a.col as usize);
            (0..0, &self.loose[..], Some(window))
        };
        let cells = window.into_iter().flat_map(|w| w.cells());
        all.chain(loose.iter().copied())
            .chain(cells.flat_map(|cell| self.lists.iter(cell)))
    }

    /// Smallest relative gap `(|r| − σ)/σ` over neighbouring pairs now (negative: overlap),
    /// in O(N) through the cells; `+∞` with fewer than two particles.
    pub fn min_gap(&self) -> f64 {
        let mut best = f64::INFINITY;
        for (i, a) in self.flights.iter().enumerate() {
            for j in self.neighbours(i) {
                let b = &self.flights[j as usize];
                if j as usize > i {
                    let sigma = self.contact_distance(i, j as usize);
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
        let n = self.flights.len();
        let pending = |i: usize| {
            let p = &self.entries[i].plan;
            p.collision.min(p.crossing)
        };
        let cell_side = self.grid.w.min(self.grid.h);
        let mut min_gap = f64::INFINITY;
        for i in 0..n {
            for w in 0..self.walls.len() {
                let id = self.ids[i];
                let reach = self.walls[w].wall.reach(self.radius_of(i));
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
            let (a, tag) = (&self.flights[i], &self.entries[i].tag);
            let window =
                (tag.row != NONE).then(|| self.grid.window(tag.row as usize, tag.col as usize));
            for j in (i + 1)..n {
                let (b, tag_b) = (&self.flights[j], &self.entries[j].tag);
                let (id_a, id_b) = (self.ids[i], self.ids[j]);
                let sigma = self.contact_distance(i, j);
                let (r, _) = self.nearest(a, b, self.now);
                let dist = (r[0] * r[0] + r[1] * r[1]).sqrt();
                let gap = (dist - sigma) / sigma;
                min_gap = min_gap.min(gap);
                if gap < -overlap_tolerance {
                    return Err(format!("ids {id_a} and {id_b} overlap by {:.3e} σ", -gap));
                }
                let neighbours = match &window {
                    Some(w) if tag_b.row != NONE => {
                        w.contains(self.grid.cell(tag_b.row as usize, tag_b.col as usize))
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
                let t = self.predict_pair(i, j);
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
