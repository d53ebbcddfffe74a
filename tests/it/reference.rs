//! The engine against an independent all-pairs event-driven reference (no cells, no lazy
//! update, every image tried): the same early collisions, pair by pair and time by time.

use crate::common;
use granular_edmd::model::geometry::contact_time;
use granular_edmd::prelude::*;

/// Brute-force event-driven hard disks: all particles advanced together, positions folded
/// into the box after every collision, all 3×3 images of every pair tried.
struct Reference {
    r: Vec<[f64; 2]>,
    v: Vec<[f64; 2]>,
    size: [f64; 2],
    u: f64,
    e: f64,
    t: f64,
}

impl Reference {
    fn shift(&self) -> f64 {
        (self.u * self.t).rem_euclid(self.size[0])
    }

    fn image(&self, i: usize, j: usize, sx: f64, sy: f64) -> ([f64; 2], [f64; 2]) {
        let r = [
            self.r[j][0] + sx * self.size[0] + sy * self.shift() - self.r[i][0],
            self.r[j][1] + sy * self.size[1] - self.r[i][1],
        ];
        let v = [
            self.v[j][0] + sy * self.u - self.v[i][0],
            self.v[j][1] - self.v[i][1],
        ];
        (r, v)
    }

    /// Executes the next collision; returns (time, i, j) with i < j.
    fn next(&mut self) -> (f64, usize, usize) {
        let n = self.r.len();
        let mut best = (f64::INFINITY, 0, 0, [0.0; 2]);
        for i in 0..n {
            for j in i + 1..n {
                for sy in [-1.0, 0.0, 1.0] {
                    for sx in [-1.0, 0.0, 1.0] {
                        let (r, v) = self.image(i, j, sx, sy);
                        if let Some(dt) = contact_time(r, v, 1.0)
                            && dt < best.0
                        {
                            best = (dt, i, j, [sx, sy]);
                        }
                    }
                }
            }
        }
        let (dt, i, j, [sx, sy]) = best;
        self.t += dt;
        for k in 0..n {
            self.r[k][0] += self.v[k][0] * dt;
            self.r[k][1] += self.v[k][1] * dt;
        }
        let (r, v) = self.image(i, j, sx, sy);
        let d = (r[0] * r[0] + r[1] * r[1]).sqrt();
        let k = [r[0] / d, r[1] / d];
        let gn = -(v[0] * k[0] + v[1] * k[1]);
        let dv = 0.5 * (1.0 + self.e) * gn;
        self.v[i] = [self.v[i][0] - dv * k[0], self.v[i][1] - dv * k[1]];
        self.v[j] = [self.v[j][0] + dv * k[0], self.v[j][1] + dv * k[1]];
        for k in 0..n {
            let [lx, ly] = self.size;
            if self.r[k][1] >= ly {
                self.r[k][1] -= ly;
                self.r[k][0] -= self.shift();
                self.v[k][0] -= self.u;
            } else if self.r[k][1] < 0.0 {
                self.r[k][1] += ly;
                self.r[k][0] += self.shift();
                self.v[k][0] += self.u;
            }
            self.r[k][0] = self.r[k][0].rem_euclid(lx);
        }
        (self.t, i, j)
    }
}

/// Runs `collisions` collisions of `n` disks at area fraction `nu` in both engines.
fn compare<B: Boundary>(
    make: impl Fn([f64; 2]) -> B,
    n: usize,
    nu: f64,
    e: f64,
    cell_size: f64,
    collisions: usize,
) {
    let (b, species, particles) = common::gas(n, nu, 1.0, 5, make);
    let mut reference = Reference {
        r: particles.iter().map(|p| p.position).collect(),
        v: particles.iter().map(|p| p.velocity).collect(),
        size: b.size(),
        u: b.shear_velocity(),
        e,
        t: 0.0,
    };
    let mut sim: Simulation<B, ConstantRestitution> = Simulation::new(
        b,
        ConstantRestitution { e },
        &species,
        &particles,
        common::cells(cell_size),
    )
    .unwrap();
    let mut log = CollisionLog::default();
    sim.run_collisions(collisions as u64, &mut log).unwrap();
    for (k, c) in log.0.iter().enumerate() {
        let (t, i, j) = reference.next();
        let pair = (c.i.min(c.j) as usize, c.i.max(c.j) as usize);
        assert_eq!(
            pair,
            (i, j),
            "collision {k}: engine {pair:?} at {}, reference ({i}, {j}) at {t}",
            c.time
        );
        assert!(
            (c.time - t).abs() <= 1e-9 * t.max(1.0),
            "collision {k}: engine at {}, reference at {t}",
            c.time
        );
    }
}

// Five collisions per particle: long enough to exercise every event kind, short enough
// that chaos has not amplified the engines' different round-off (1e-16) past the 1e-9
// tolerance on times (growth is about e^2 per collision per particle here).

#[test]
fn periodic_engine_matches_the_all_pairs_reference() {
    let periodic = |size| Periodic { size };
    // Small box: the engine tries every image too.
    compare(periodic, 40, 0.3, 0.8, 1.0, 100);
    // Larger box with cells of exactly one diameter and minimum images.
    compare(periodic, 400, 0.2, 0.8, 1.0, 1000);
}

#[test]
fn lees_edwards_engine_matches_the_all_pairs_reference() {
    compare(
        |size| LeesEdwards {
            size,
            shear_velocity: 3.0,
        },
        40,
        0.3,
        0.9,
        1.0,
        100,
    );
    for cell_size in [1.0, 3.0] {
        compare(
            |size| LeesEdwards {
                size,
                shear_velocity: 10.0,
            },
            400,
            0.2,
            0.9,
            cell_size,
            1000,
        );
    }
}
