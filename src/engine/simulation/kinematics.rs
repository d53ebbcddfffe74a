//! Pair kinematics: relative positions and velocities through the boundary, contact and crossing predictions.

use super::*;
use crate::engine::flight::{self, exit_time, fly, reach_time};

/// A search for disk `i`'s earliest collision, with `i`'s part of every pair test computed
/// once; [`Simulation::test`] offers it candidates.
pub(super) struct Scan {
    i: u32,
    /// `i`'s position now (x unfolded), velocity and radius.
    ra: Vec2,
    va: Vec2,
    radius: f64,
    /// The earliest collision found, and with whom (`NONE`: none yet).
    pub(super) best: (f64, u32),
}

/// Position on a straight flight at clock `t` (x not folded).
#[inline(always)]
fn at(d: &Flight, t: f64) -> Vec2 {
    [d.r0[0] + d.v0[0] * t, d.r0[1] + d.v0[1] * t]
}

impl<B: Boundary, L: CollisionLaw, C: Calendar> Simulation<B, L, C> {
    #[inline(always)]
    pub(super) fn contact_distance(&self, i: usize, j: usize) -> f64 {
        self.radius_of(i) + self.radius_of(j)
    }

    /// Position and velocity of `d` at clock `t` (x not folded).
    #[inline(always)]
    pub(super) fn flight(&self, d: &Flight, t: f64) -> (Vec2, Vec2) {
        if B::GRAVITY {
            fly(d.r0, d.v0, self.boundary.gravity(), t)
        } else {
            (at(d, t), d.v0)
        }
    }

    /// `r_b − r_a` and `v_b − v_a` at time `t`, through the nearest image in y, then in x.
    #[inline(always)]
    pub(super) fn relative(&self, a: &Flight, b: &Flight, t: f64) -> (Vec2, Vec2) {
        if B::GRAVITY {
            // Both accelerate alike: the relative motion is straight.
            let ((ra, va), (rb, vb)) = (self.flight(a, t), self.flight(b, t));
            self.through_images(
                [rb[0] - ra[0], rb[1] - ra[1]],
                [vb[0] - va[0], vb[1] - va[1]],
                t,
            )
        } else {
            self.straight_from(at(a, t), a.v0, b, t)
        }
    }

    /// [`Self::relative`] without gravity, from `a`'s position `ra` at `t` (unfolded) and its
    /// velocity `va`: a scan over many `b` computes them once.
    #[inline(always)]
    pub(super) fn straight_from(&self, ra: Vec2, va: Vec2, b: &Flight, t: f64) -> (Vec2, Vec2) {
        let rb = at(b, t);
        self.through_images(
            [rb[0] - ra[0], rb[1] - ra[1]],
            [b.v0[0] - va[0], b.v0[1] - va[1]],
            t,
        )
    }

    /// A separation `r` and relative velocity `v` at time `t` moved to the nearest image in
    /// y, then in x.
    #[inline(always)]
    fn through_images(&self, mut r: Vec2, mut v: Vec2, t: f64) -> (Vec2, Vec2) {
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

    /// A search for `i`'s earliest collision, none found yet.
    #[inline(always)]
    pub(super) fn scan(&self, i: usize) -> Scan {
        let a = &self.flights[i];
        Scan {
            i: i as u32,
            ra: at(a, self.now),
            va: a.v0,
            radius: self.radius_of(i),
            best: (f64::INFINITY, NONE),
        }
    }

    /// Offers particle `j` to `scan` (`i` itself is skipped): what [`Self::predict_pair`]
    /// gives, the earlier candidate kept on ties.
    #[inline(always)]
    pub(super) fn test(&self, scan: &mut Scan, j: u32) {
        if j == scan.i {
            return;
        }
        let t = if B::GRAVITY || self.all_images {
            self.predict_pair(scan.i as usize, j as usize)
        } else {
            let b = &self.flights[j as usize];
            let (r, v) = self.straight_from(scan.ra, scan.va, b, self.now);
            self.now + contact_time_or_never(r, v, scan.radius + self.radius_of(j as usize))
        };
        if t < scan.best.0 {
            scan.best = (t, j);
        }
    }

    /// Like [`Self::relative`], but through the image that is nearest in distance (they differ
    /// only in small boxes, where every image is a candidate).
    pub(super) fn nearest(&self, a: &Flight, b: &Flight, t: f64) -> (Vec2, Vec2) {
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

    /// Absolute time at which disks `i` and `j` touch (`+∞` if never), predicted from now.
    #[inline(always)]
    pub(super) fn predict_pair(&self, i: usize, j: usize) -> f64 {
        let sigma = self.contact_distance(i, j);
        let (r, v) = self.relative(&self.flights[i], &self.flights[j], self.now);
        if !self.all_images {
            return self.now + contact_time_or_never(r, v, sigma);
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
                best = best.min(self.now + contact_time_or_never(ri, vi, sigma));
            }
        }
        best
    }

    /// The cell `(row, column)` containing particle `i` (from its current position).
    pub(super) fn locate(&self, i: usize) -> (usize, usize) {
        let (r, _) = self.flight(&self.flights[i], self.now);
        let row = self.grid.row_of(r[1]);
        (row, self.grid.col_of(row, r[0], self.now))
    }

    /// Next cell crossing of particle `i`: (absolute time, kind, no bump).
    pub(super) fn predict_crossing(&self, i: usize) -> (f64, Transit, u32) {
        let tag = &self.entries[i].tag;
        if tag.row == NONE {
            return (f64::INFINITY, Transit::Cross(Side::XPlus), NONE);
        }
        let (row, col) = (tag.row as usize, tag.col as usize);
        let (w, h) = (self.grid.w, self.grid.h);
        let t = self.now;
        let (r, v) = self.flight(&self.flights[i], t);
        let xi = fold_centered(
            r[0] - self.grid.row_x(row, t) - col as f64 * w,
            self.size[0],
        );
        let vxi = v[0] - self.grid.speed[row];
        let yi = r[1] - row as f64 * h;
        if B::GRAVITY {
            // Parabolas: the first exit from the cell, [0, w] × [0, h]; walls close the grid
            // below, and the top row holds everything above it.
            let g = self.boundary.gravity();
            let (tx, up_x) = exit_time(xi, vxi, g[0], w, [false, false]);
            let open = [row == 0, row + 1 == self.grid.nrows];
            let (ty, up_y) = exit_time(yi, v[1], g[1], h, open);
            let (dt, side) = if tx <= ty {
                (tx, if up_x { Side::XPlus } else { Side::XMinus })
            } else {
                (ty, if up_y { Side::YPlus } else { Side::YMinus })
            };
            return (t + dt, Transit::Cross(side), NONE);
        }
        let (tx, kx) = if vxi > 0.0 {
            ((w - xi) / vxi, Side::XPlus)
        } else if vxi < 0.0 {
            (xi / -vxi, Side::XMinus)
        } else {
            (f64::INFINITY, Side::XPlus)
        };
        let (mut ty, ky) = if v[1] > 0.0 {
            ((h - yi) / v[1], Side::YPlus)
        } else if v[1] < 0.0 {
            (yi / -v[1], Side::YMinus)
        } else {
            (f64::INFINITY, Side::YPlus)
        };
        if B::WALLS {
            // Walls stop a disk before it could leave the grid.
            let out = if ky == Side::YPlus {
                row + 1 == self.grid.nrows
            } else {
                row == 0
            };
            if out {
                ty = f64::INFINITY;
            }
        }
        let (dt, side) = if tx <= ty { (tx, kx) } else { (ty, ky) };
        (t + dt.max(0.0), Transit::Cross(side), NONE)
    }

    /// Next contact of particle `i` with wall `w` (or the time to re-predict it):
    /// (absolute time, kind, bump). Under gravity, bump contacts after `before` (an event the
    /// disk has anyway) are not looked for: each costs a quartic.
    pub(super) fn predict_wall(&self, i: usize, w: usize, before: f64) -> (f64, Transit, u32) {
        let s = &self.walls[w];
        let radius = self.radius_of(i);
        let kind = Transit::Wall(w as u8);
        let mut best = (f64::INFINITY, kind, NONE);
        let t = self.now;
        let (p, v) = self.flight(&self.flights[i], t);
        let vn = s.normal * v[1];
        if B::GRAVITY {
            let gap = s.normal * (p[1] - s.y) - radius;
            let an = s.normal * self.boundary.gravity()[1];
            best.0 = t + reach_time(gap, -vn, -an);
        } else if vn < 0.0 {
            let gap = s.normal * (p[1] - s.y) - radius;
            best.0 = t + (gap / -vn).max(0.0);
        }
        if s.bumps == 0 {
            return best;
        }
        if B::GRAVITY {
            return self.predict_bumps_under_gravity(i, w, best, before);
        }
        let [x, y] = p;
        let lx = self.size[0];
        let xr = fold(x - s.displacement(t), lx);
        let reach = radius + s.bump_radius;
        let k0 = (xr / s.pitch).floor() as i64;
        let span = ((reach + self.bump_margin) / s.pitch).ceil() as i64;
        let v = [s.speed - v[0], -v[1]];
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
            best = (recheck, Transit::WallRecheck, NONE);
        }
        best
    }

    /// [`Self::predict_wall`]'s bump part under gravity: the disk's path relative to the
    /// bumps is a parabola, contacts are the first roots of quartics (see [`flight`]).
    fn predict_bumps_under_gravity(
        &self,
        i: usize,
        w: usize,
        mut best: (f64, Transit, u32),
        before: f64,
    ) -> (f64, Transit, u32) {
        let s = &self.walls[w];
        let radius = self.radius_of(i);
        let t = self.now;
        let ((p, v), g) = (self.flight(&self.flights[i], t), self.boundary.gravity());
        let xr = fold(p[0] - s.displacement(t), self.size[0]);
        let reach = radius + s.bump_radius;
        let k0 = (xr / s.pitch).floor() as i64;
        let span = ((reach + self.bump_margin) / s.pitch).ceil() as i64;
        // Bump minus disk: velocity and acceleration.
        let (u, a) = ([s.speed - v[0], -v[1]], [-g[0], -g[1]]);
        // Past the examined bumps after a relative travel of the margin: look again then.
        let recheck = t + reach_time(self.bump_margin, u[0], a[0]).min(reach_time(
            self.bump_margin,
            -u[0],
            -a[0],
        ));
        let horizon = recheck.min(best.0) - t;
        // Bumps out of reach before `before` are skipped; the others are solved over the
        // whole horizon (the refined root depends on the bracket to the last bits: a shorter
        // one would change the event sequence).
        let needed = before - t;
        for k in (k0 - span)..=(k0 + 1 + span) {
            let r = [k as f64 * s.pitch - xr, s.y - p[1]];
            if needed < horizon && flight::out_of_reach(r, u, a, reach, needed) {
                continue;
            }
            if let Some(dt) = flight::first_contact(r, u, a, reach, horizon)
                && t + dt < best.0
            {
                best = (
                    t + dt,
                    Transit::Wall(w as u8),
                    k.rem_euclid(s.bumps as i64) as u32,
                );
            }
        }
        if recheck < best.0 {
            best = (recheck, Transit::WallRecheck, NONE);
        }
        best
    }
}
