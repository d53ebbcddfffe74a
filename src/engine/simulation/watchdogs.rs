//! The collapse and stall watchdogs and the event budget.

use super::*;

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    pub(super) fn watch_collapse(
        &mut self,
        i: usize,
        j: usize,
        since_i: f64,
        since_j: f64,
    ) -> Result<()> {
        let rapid = COLLAPSE_FRACTION * self.mean_collision_interval;
        for (p, since) in [(i, since_i), (j, since_j)] {
            let streak = &mut self.entries[p].tag.streak;
            *streak = if since < rapid {
                streak.saturating_add(1)
            } else {
                0
            };
        }
        let worst = self.entries[i].tag.streak.max(self.entries[j].tag.streak);
        if worst < COLLAPSE_STREAK {
            return Ok(());
        }
        let d = &self.entries[if self.entries[i].tag.row == NONE {
            j
        } else {
            i
        }]
        .tag;
        let mut particles = vec![self.ids[i], self.ids[j]];
        let window = (d.row != NONE).then(|| self.grid.window(d.row as usize, d.col as usize));
        for cell in window.iter().flat_map(|w| w.cells()) {
            for k in self.lists.iter(cell) {
                let id = self.ids[k as usize];
                if self.entries[k as usize].tag.streak > 0 && !particles.contains(&id) {
                    particles.push(id);
                }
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
            keys: String::new(),
        })
    }

    /// The state's time scales: Enskog's collision frequency and the bound on the rate of
    /// particle events used by the stall watchdog (see [`super::stall`]).
    pub(super) fn time_scales(&self) -> TimeScales {
        let n = self.flights.len() as f64;
        let area = self.size[0] * self.size[1];
        let (mut ke, mut speed) = (0.0, [0.0; 2]);
        for (v, m) in self.peculiar_velocities() {
            ke += 0.5 * m * (v[0] * v[0] + v[1] * v[1]);
            speed[0] += v[0].abs();
            speed[1] += v[1].abs();
        }
        let (mut sigma, mut solid) = (0.0, 0.0);
        for i in 0..self.flights.len() {
            let s = 2.0 * self.radius_of(i);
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
    pub(super) fn particle_events(&self) -> u64 {
        let c = &self.counts;
        c.collision + c.cell_crossing + c.stale + c.wall + c.wall_recheck
    }

    /// The stall watchdog's check at the end of a rebase window (see [`super::stall`]).
    pub(super) fn watch_stall(&mut self) -> Result<()> {
        let rate = self.time_scales().event_rate_bound;
        match self.stall.judge(self.particle_events(), self.now, rate) {
            Verdict::Fine => Ok(()),
            Verdict::Suspect => {
                let counters = self.tags().map(|d| d.counter).collect();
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
    pub(super) fn stall_error(&self, counters: &[u32], events: u64, ratio: f64) -> Error {
        let mut active: Vec<(u32, usize)> = self
            .tags()
            .zip(counters)
            .enumerate()
            .map(|(i, (d, &c))| (d.counter.wrapping_sub(c), i))
            .filter(|&(k, _)| k > 0)
            .collect();
        active.sort_unstable_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
        active.truncate(12);
        let (mut place, mut at_wall) = (String::new(), false);
        if let Some(&(_, i)) = active.first() {
            let (r, _) = self.flight(&self.flights[i], self.now);
            let (x, y) = (fold(r[0], self.size[0]), r[1]);
            place = format!(" around (x, y) = ({x:.4}, {y:.4})");
            let gap = |w: usize| (self.wall_gap(i, w), w);
            if let Some((g, w)) = (0..self.walls.len())
                .map(gap)
                .min_by(|a, b| a.0.total_cmp(&b.0))
                && g < self.radius_of(i)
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
        let mut advice = if self.law.can_collapse() {
            format!(
                "Hard disks with constant restitution {e} stall here: protect the run with the TC \
                 model (a duration of e.g. {:.3e}) or a speed threshold",
                1e-4 * self.mean_collision_interval
            )
        } else if self.law.tracks_history() {
            format!(
                "The TC model in force does not break it at restitution {e}: lengthen its \
                 duration or raise the restitution"
            )
        } else {
            format!("Raise the restitution ({e}) or the speed threshold")
        };
        if at_wall {
            advice.push_str("; at a wall, a wall restitution above 0 lets disks leave it");
        }
        if B::GRAVITY {
            advice.push_str(
                ". Under gravity, disks coming to rest (a static pile: infinitely many ever \
                 smaller bounces) stall any event-driven run; a chute may be below the angle at \
                 which it keeps flowing",
            );
        }
        Error::Stall {
            time: self.time(),
            events,
            ratio,
            particles,
            place,
            advice,
            keys: String::new(),
        }
    }

    /// Stops the run with [`Error::EventLimit`] once `limit` events (all kinds) have been
    /// executed; checked at clock rebases, so up to `20 N` (at least 1000) events late.
    /// `u64::MAX` (the default) never stops.
    pub fn set_event_limit(&mut self, limit: u64) {
        self.event_limit = limit;
    }

    /// Stops the run with [`Error::WallLimit`] once the clock passes `deadline`; checked
    /// where the event limit is. `None` (the default) never stops.
    pub fn set_deadline(&mut self, deadline: Option<std::time::Instant>) {
        self.deadline = deadline;
    }

    /// Smallest ratio of simulated time to the time the state's time scales predict, over
    /// the stall watchdog's windows so far (`∞` before the first; the run stops below
    /// [`crate::engine::stall::STALL_RATIO`] twice in a row).
    pub fn slowest_progress(&self) -> f64 {
        self.stall.slowest()
    }
}
