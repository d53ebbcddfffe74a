//! How much of a sheared run could go on P cores: strips across y, measured on a serial trace.
//!
//! `cargo run --release --features examples --example strips -- [--n N] [--cpp C]
//! [--warmup F] [--sync S]` runs System I's density and shear with N disks (default 2×10⁵)
//! through a warm-up (F × (5 elastic + 10 inelastic) collisions per particle, F = 1 by
//! default), records C more collisions per particle (default 2) and replays them as P strips of
//! cell rows would have to run them, for P = 1, 2, 4, …, 64.
//!
//! The replay is the conservative schedule that an exact parallel loop cannot beat without
//! rolling back: each strip runs its own events in time order; an event whose cells (the
//! 3 × 3 neighbourhoods of its disks) reach within one row of another strip's rows waits until
//! that strip has run every event before it. Each event costs one unit, plus S units (default
//! 0, 0.1 and 0.5 are printed) for the events that must read another strip's clock. The
//! speed-up is the trace's length over the latest strip's finishing time: the critical path.
//! "balance" is the bound set by the busiest strip's share of the events alone.
//! Collisions stand for all events (cell crossings sit with the disks that collide).

use granular_edmd::engine::observer::{CollisionRecord, Observer};
use granular_edmd::prelude::*;
use granular_edmd::scenes::periodic::PeriodicScene;

/// A collision's time and both disks' heights (j through its image, folded into the box).
struct Trace {
    height: f64,
    events: Vec<(f64, f64, f64)>,
}

impl Observer for Trace {
    fn collision(&mut self, r: &CollisionRecord) {
        let yj = (r.position_i[1] + r.contact[1]).rem_euclid(self.height);
        self.events.push((r.time, r.position_i[1], yj));
    }
}

/// The replay's outcome for one strip count.
struct Schedule {
    /// Events that read another strip's clock, over all events.
    boundary_share: f64,
    /// Trace length over the busiest strip's events: the bound of the load's balance alone.
    balance: f64,
    /// Trace length over the critical path, for each sync cost.
    speedup: Vec<f64>,
}

/// Replays the trace's `rows` (time order, the cell rows of both disks) on `p` strips of `nrows` rows.
fn replay(rows: &[(usize, usize)], nrows: usize, p: usize, sync: &[f64]) -> Schedule {
    let strip_of = |r: usize| r * p / nrows;
    let mut speedup = Vec::new();
    let mut boundary = 0usize;
    let mut load = vec![0usize; p];
    for &(ri, _) in rows {
        load[strip_of(ri)] += 1;
    }
    let busiest = load.iter().copied().max().unwrap_or(1).max(1);
    for (k, &cost) in sync.iter().enumerate() {
        let mut done = vec![0.0f64; p];
        for &(ri, rj) in rows {
            let own = strip_of(ri);
            let mut start = done[own];
            let mut reads_other = false;
            // Cells touched: the neighbourhoods of both disks, rows r−1 … r+1; another strip's
            // events touch its rows widened by one, so a touched row within one of them is
            // shared.
            for r in [ri, rj] {
                for d in 0..5 {
                    let row = (r + nrows + d - 2) % nrows;
                    let s = strip_of(row);
                    if s != own && p > 1 {
                        reads_other = true;
                        start = start.max(done[s]);
                    }
                }
            }
            if k == 0 && reads_other {
                boundary += 1;
            }
            done[own] = start + 1.0 + if reads_other { cost } else { 0.0 };
        }
        let span = done.iter().copied().fold(0.0, f64::max);
        speedup.push(rows.len() as f64 / span);
    }
    Schedule {
        boundary_share: boundary as f64 / rows.len() as f64,
        balance: rows.len() as f64 / busiest as f64,
        speedup,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let n: usize = value("--n").map_or(200_000, |v| v.parse().expect("--n takes an integer"));
    let cpp: f64 = value("--cpp").map_or(2.0, |v| v.parse().expect("--cpp takes a number"));
    let warmup: f64 =
        value("--warmup").map_or(1.0, |v| v.parse().expect("--warmup takes a number"));
    let sync: Vec<f64> = value("--sync").map_or(vec![0.0, 0.1, 0.5], |v| {
        vec![v.parse().expect("--sync takes a number")]
    });

    let scene = PeriodicScene::system_i(&[format!("system.n_particles={n}")]).unwrap();
    let (species, counts) = scene.species();
    let b = scene.lees_edwards();
    let height = b.size[1];
    let particles =
        granular_edmd::model::init::particles(&b, &species, &counts, scene.initial.temperature, 1)
            .unwrap();
    let law = ConstantRestitution {
        e: scene.collision.restitution,
    };
    let options = EngineOptions {
        cell_size: scene.engine.cell_size,
        ..EngineOptions::default()
    };
    let mut sim: Simulation<_, _> =
        Simulation::new(b, law.elastic_variant(), &species, &particles, options).unwrap();
    let per = |c: f64| (c * n as f64 / 2.0) as u64;
    sim.run_collisions(per(5.0 * warmup), &mut ()).unwrap();
    sim.set_law(law);
    sim.run_collisions(per(10.0 * warmup), &mut ()).unwrap();
    let before = sim.counts();
    let mut trace = Trace {
        height,
        events: Vec::with_capacity(per(cpp) as usize),
    };
    sim.run_collisions(per(cpp), &mut trace).unwrap();
    let after = sim.counts();
    let (_, nrows) = sim.grid_shape();
    let row = |y: f64| ((y / height * nrows as f64) as usize).min(nrows - 1);
    let rows: Vec<(usize, usize)> = trace
        .events
        .iter()
        .map(|&(_, yi, yj)| (row(yi), row(yj)))
        .collect();
    let events_per_collision =
        (after.total() - before.total()) as f64 / (after.collision - before.collision) as f64;
    println!(
        "N = {n}, {nrows} cell rows, {} collisions traced ({events_per_collision:.2} events each)",
        rows.len()
    );
    let head: Vec<String> = sync.iter().map(|s| format!("S = {s}")).collect();
    println!(
        "{:>3} {:>9} {:>15} {:>8}  speed-up (critical path) at {}",
        "P",
        "rows/strip",
        "shared events",
        "balance",
        head.join(", ")
    );
    let mut p = 1;
    while p <= 64 && p <= nrows {
        let s = replay(&rows, nrows, p, &sync);
        let ups: Vec<String> = s.speedup.iter().map(|u| format!("{u:.2}")).collect();
        println!(
            "{p:>3} {:>9.1} {:>14.1}% {:>8.2}  {}",
            nrows as f64 / p as f64,
            100.0 * s.boundary_share,
            s.balance,
            ups.join("  ")
        );
        p *= 2;
    }
}
