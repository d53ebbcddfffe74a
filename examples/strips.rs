//! How much of a sheared run could go on P cores: strips across y, measured on a serial trace.
//!
//! `cargo run --release --features examples --example strips -- [--n N] [--cpp C]
//! [--warmup F] [--sync S] [--threads-work NS]` runs System I's density and shear with N disks (default 2×10⁵)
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
//!
//! `--threads-work NS` then runs the same trace on real threads, one strip each on every
//! core, against one thread, alternately: each collision is NS nanoseconds of arithmetic,
//! and the strips publish their clocks and wait on each other's as the rule says. That
//! measures what the rule's synchronization costs on this machine, without the engine's
//! memory traffic.

use granular_edmd::engine::calendar::CalendarQueue;
use granular_edmd::engine::observer::{CollisionRecord, Observer};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

#[path = "common/args.rs"]
mod args;
#[path = "common/steady.rs"]
mod steady;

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

/// Each event's strip (that of its first disk) and the other strips it must wait for, one
/// bit each, for the trace's `rows` (time order, the cell rows of both disks) on `p` ≤ 64
/// strips of `nrows` rows.
fn assign(rows: &[(usize, usize)], nrows: usize, p: usize) -> Vec<(usize, u64)> {
    let strip_of = |r: usize| r * p / nrows;
    rows.iter()
        .map(|&(ri, rj)| {
            let own = strip_of(ri);
            let mut waits = 0u64;
            // Cells touched: the neighbourhoods of both disks, rows r−1 … r+1; another
            // strip's events touch its rows widened by one, so a touched row within one of
            // them is shared.
            for r in [ri, rj] {
                for d in 0..5 {
                    let s = strip_of((r + nrows + d - 2) % nrows);
                    if s != own {
                        waits |= 1 << s;
                    }
                }
            }
            (own, waits)
        })
        .collect()
}

/// The critical path of `events` ([`assign`]) on `p` strips, each event one unit plus
/// `sync` units when it waits on another strip.
fn replay(events: &[(usize, u64)], p: usize, sync: &[f64]) -> Schedule {
    let mut load = vec![0usize; p];
    for &(own, _) in events {
        load[own] += 1;
    }
    let busiest = load.iter().copied().max().unwrap_or(1).max(1);
    let speedup = sync
        .iter()
        .map(|&cost| {
            let mut done = vec![0.0f64; p];
            for &(own, waits) in events {
                let mut start = done[own];
                let mut w = waits;
                while w != 0 {
                    start = start.max(done[w.trailing_zeros() as usize]);
                    w &= w - 1;
                }
                done[own] = start + 1.0 + if waits != 0 { cost } else { 0.0 };
            }
            events.len() as f64 / done.iter().copied().fold(0.0, f64::max)
        })
        .collect();
    Schedule {
        boundary_share: events.iter().filter(|e| e.1 != 0).count() as f64 / events.len() as f64,
        balance: events.len() as f64 / busiest as f64,
        speedup,
    }
}

/// A strip's clock, alone in its cache line: the index of its next event in the trace
/// (`usize::MAX` when it has none left).
#[repr(align(64))]
struct Clock(AtomicUsize);

/// `spins` steps of a dependent integer recurrence: an event's work, without memory traffic.
fn work(spins: u64) {
    let mut x = 1u64;
    for _ in 0..spins {
        x = x
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
    }
    black_box(x);
}

/// Wall seconds for `events` ([`assign`]) on `p` threads, one a strip, under the
/// conservative rule with real clocks: a strip publishes the index of its next event after
/// each one, and an event that waits on another strip spins until that strip's clock is past
/// it. Each event is `spins` of [`work`].
fn threaded(events: &[(usize, u64)], p: usize, spins: u64) -> f64 {
    let mut mine: Vec<Vec<usize>> = vec![Vec::new(); p];
    for (k, &(own, _)) in events.iter().enumerate() {
        mine[own].push(k);
    }
    let clocks: Vec<Clock> = mine
        .iter()
        .map(|m| Clock(AtomicUsize::new(m.first().copied().unwrap_or(usize::MAX))))
        .collect();
    let start = Instant::now();
    std::thread::scope(|scope| {
        for (strip, list) in mine.iter().enumerate() {
            let clocks = &clocks;
            scope.spawn(move || {
                for (at, &k) in list.iter().enumerate() {
                    let mut w = events[k].1;
                    while w != 0 {
                        let other = &clocks[w.trailing_zeros() as usize].0;
                        while other.load(Ordering::Acquire) <= k {
                            std::hint::spin_loop();
                        }
                        w &= w - 1;
                    }
                    work(spins);
                    let next = list.get(at + 1).copied().unwrap_or(usize::MAX);
                    clocks[strip].0.store(next, Ordering::Release);
                }
            });
        }
    });
    start.elapsed().as_secs_f64()
}

/// [`work`]'s steps per nanosecond on this core.
fn spins_per_ns() -> f64 {
    let spins = 50_000_000;
    work(spins / 10);
    let start = Instant::now();
    work(spins);
    spins as f64 / (start.elapsed().as_secs_f64() * 1e9)
}

fn main() {
    let n: usize = args::arg("--n", "200000")
        .parse()
        .expect("--n takes an integer");
    let cpp: f64 = args::arg("--cpp", "2")
        .parse()
        .expect("--cpp takes a number");
    let warmup: f64 = args::arg("--warmup", "1")
        .parse()
        .expect("--warmup takes a number");
    let work_ns: Option<f64> = Some(args::arg("--threads-work", ""))
        .filter(|v| !v.is_empty())
        .map(|v| v.parse().expect("--threads-work takes nanoseconds"));
    let sync: Vec<f64> = match args::arg("--sync", "").as_str() {
        "" => vec![0.0, 0.1, 0.5],
        v => vec![v.parse().expect("--sync takes a number")],
    };

    let mut sim = steady::system_i::<CalendarQueue>(n, warmup, |_| {});
    let height = sim.boundary().size[1];
    let per = |c: f64| (c * n as f64 / 2.0) as u64;
    // A window in which no disk can cross a cell row, as a windowed scheme would need.
    let vy = sim
        .particles()
        .iter()
        .map(|q| q.velocity[1].abs())
        .fold(0.0, f64::max);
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
    let span = trace.events.last().map_or(0.0, |e| e.0) - trace.events.first().map_or(0.0, |e| e.0);
    let window = height / nrows as f64 / vy;
    println!(
        "a window in which no disk can cross a row (row height over the fastest |v_y| = {vy:.3}): {window:.3e} time units, {:.0} collisions in the whole box",
        rows.len() as f64 * window / span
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
        let s = replay(&assign(&rows, nrows, p), p, &sync);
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
    // The same trace on real threads, a strip each, with synthetic work per event; one
    // thread and all of them alternately.
    let cores = std::thread::available_parallelism()
        .map_or(1, |c| c.get())
        .min(64);
    if let Some(ns) = work_ns
        && cores > 1
    {
        let spins = (ns * spins_per_ns()) as u64;
        let (one, all) = (assign(&rows, nrows, 1), assign(&rows, nrows, cores));
        let bound = replay(&all, cores, &[0.0]).speedup[0];
        println!(
            "threads: {cores} strips on {cores} threads against one, {ns} ns of work per collision (critical path {bound:.2})"
        );
        for round in 1..=3 {
            let t1 = threaded(&one, 1, spins);
            let tp = threaded(&all, cores, spins);
            println!(
                "round {round}: one thread {t1:.3} s, {cores} threads {tp:.3} s, speed-up {:.3} ({:.0}% of the critical path)",
                t1 / tp,
                100.0 * t1 / tp / bound
            );
        }
    }
}
