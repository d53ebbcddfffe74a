//! Whole-run throughput on Goldhirsch–Tan's System I and at other N (area fraction 0.05).
//!
//! `cargo run --release --features examples --example throughput` runs System I (N = 2×10⁵) with each calendar,
//! then N = 2×10³ … 2×10⁶ with the default one (the calendar queue), each in its own process
//! so that the peak memory is its own.
//! `-- --n N [--calendar heap|tournament|queue] [--cpp C] [--repeat K]` measures one case (K
//! consecutive windows of C collisions per particle: also their median rate); with
//! `--ab A,B` two calendars in one process, K alternating windows each (names as for
//! `--calendar`, plus `any-queue`, `any-tournament`: the run-time choice the drivers use,
//! `driver`: the queue with the law also chosen at run time, as scene runs have it,
//! `queue@R`: the queue rebasing and re-sorting every R events per particle, `cell@C`:
//! the queue with cells of C diameters (the default is ~0.57 disks per cell), and
//! `no-prefetch` / `prefetch`: the queue without / with prefetching whatever the size;
//! plain `--ab` is `tournament,queue`); `-- --overhead`
//! measures what the measurements (collision observer, 100×100 fields) cost on System I;
//! `-- --setup [--n N] [--repeat K]` times the set-up of N disks (default 2×10⁶), the
//! engine's part on one thread and on every core alternately.
//! Prints collisions per wall second in steady state (after 5 elastic and 10 inelastic
//! collisions per particle, scaled by the environment's `THROUGHPUT_WARMUP`), events per
//! collision by kind, and memory.

use granular_edmd::engine::calendar::{
    AnyCalendar, Calendar, CalendarKind, CalendarQueue, IndexedHeap, TournamentTree,
};
use granular_edmd::model::law::AnyLaw;
use granular_edmd::prelude::*;
use granular_edmd::scenes::periodic::PeriodicScene;
use std::process::Command;

#[path = "common/steady.rs"]
mod steady;
use std::time::Instant;

fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|kb| kb.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// System I with `n` disks in steady state: 5 elastic, then 10 inelastic collisions per
/// particle.
fn steady<C: Calendar>(n: usize) -> Simulation<LeesEdwards, ConstantRestitution, C> {
    steady_with::<C>(n, |_| {})
}

/// [`steady`] with the scene's engine options changed by `tune` (rebasing and re-sorting,
/// cell size, prefetching).
fn steady_with<C: Calendar>(
    n: usize,
    tune: impl FnOnce(&mut EngineOptions),
) -> Simulation<LeesEdwards, ConstantRestitution, C> {
    steady::system_i(n, warmup_scale(), tune)
}

/// The warm-up's length as a fraction of 5 + 10 collisions per particle, from
/// `THROUGHPUT_WARMUP` (default 1): shorter warm-ups make runs under a cache simulator
/// affordable at N = 2×10⁶ (compare two builds at the same value, and take differences of two
/// `--cpp` lengths to count the measured window alone).
fn warmup_scale() -> f64 {
    std::env::var("THROUGHPUT_WARMUP").map_or(1.0, |w| {
        w.parse()
            .expect("THROUGHPUT_WARMUP takes a number (the warm-up's fraction)")
    })
}

fn measure<C: Calendar>(n: usize, cpp: f64, repeat: usize, label: &str) {
    let mut sim = steady::<C>(n);
    let per = |c: f64| (c * n as f64 / 2.0) as u64;
    let before = sim.counts();
    // `repeat` consecutive windows of `cpp` collisions per particle: their median rate is
    // robust to the bursts of a shared machine.
    let mut rates = Vec::with_capacity(repeat);
    let mut secs = 0.0;
    for _ in 0..repeat {
        let start = Instant::now();
        sim.run_collisions(per(cpp), &mut ()).unwrap();
        let s = start.elapsed().as_secs_f64();
        secs += s;
        rates.push(per(cpp) as f64 / s);
    }
    rates.sort_by(f64::total_cmp);
    let c = sim.counts();
    let coll = (c.collision - before.collision) as f64;
    let per_coll = |a: u64, b: u64| (a - b) as f64 / coll;
    println!(
        "{label:<12} N={n:<8} {:>9.3e} coll/s  {:>7.1} ns/coll | per collision: crossing {:.2}  slide {:.4}  stale {:.3}  rebase {:.5}  (non-collision {:.2}) | {:.0} B/particle, peak RSS {:.0} MiB",
        coll / secs,
        1e9 * secs / coll,
        per_coll(c.cell_crossing, before.cell_crossing),
        per_coll(c.row_slide, before.row_slide),
        per_coll(c.stale, before.stale),
        per_coll(c.rebase, before.rebase),
        per_coll(c.total() - c.collision, before.total() - before.collision),
        sim.memory_bytes() as f64 / n as f64,
        peak_rss_mib(),
    );
    if repeat > 1 {
        println!(
            "{label:<12} N={n:<8} {repeat} windows of {cpp} collisions/particle: median {:.3e} coll/s (min {:.3e}, max {:.3e})",
            rates[repeat / 2],
            rates[0],
            rates[repeat - 1]
        );
    }
}

/// [`steady`] as a closure that runs `k` more collisions.
fn steady_run<C: Calendar + 'static>(n: usize) -> Box<dyn FnMut(u64)> {
    let mut sim = steady::<C>(n);
    Box::new(move |k| sim.run_collisions(k, &mut ()).unwrap())
}

/// [`steady_run`] with the calendar named `name`; `queue@R` rebases every `R` events per
/// particle instead of the default, `cell@C` is the queue with cells of `C` diameters,
/// `no-prefetch` / `prefetch` the queue without / with prefetching.
fn named_run(name: &str, n: usize) -> Box<dyn FnMut(u64)> {
    let tuned = |tune: &dyn Fn(&mut EngineOptions)| {
        let mut sim = steady_with::<CalendarQueue>(n, tune);
        Box::new(move |k| sim.run_collisions(k, &mut ()).unwrap()) as Box<dyn FnMut(u64)>
    };
    if let Some((what, x)) = name.split_once('@') {
        let x: f64 = x.parse().expect("NAME@X takes a number X");
        return match what {
            "queue" => tuned(&|o| o.rebase_every = x),
            "cell" => tuned(&|o| o.cell_size = Some(x)),
            other => panic!("{other}@X: only queue@R and cell@C"),
        };
    }
    if name == "no-prefetch" {
        return tuned(&|o| o.prefetch = Some(false));
    }
    if name == "prefetch" {
        return tuned(&|o| o.prefetch = Some(true));
    }
    let any = |kind: CalendarKind| {
        let mut sim = steady::<AnyCalendar>(n);
        sim.use_calendar(|slots| AnyCalendar::new(kind, slots));
        Box::new(move |k| sim.run_collisions(k, &mut ()).unwrap()) as Box<dyn FnMut(u64)>
    };
    match name {
        "tournament" => steady_run::<TournamentTree>(n),
        "queue" => steady_run::<CalendarQueue>(n),
        "heap" => steady_run::<IndexedHeap>(n),
        "any-queue" => any(CalendarKind::CalendarQueue),
        "any-tournament" => any(CalendarKind::Tournament),
        "driver" => {
            // The scene drivers' engine: law and calendar both chosen at run time.
            let sim = steady::<AnyCalendar>(n);
            let law = AnyLaw::Constant(*sim.law());
            let mut sim = sim.with_law(law);
            sim.use_calendar(|slots| AnyCalendar::new(CalendarKind::CalendarQueue, slots));
            Box::new(move |k| sim.run_collisions(k, &mut ()).unwrap())
        }
        other => panic!("unknown calendar {other}"),
    }
}

/// Calendars compared in one process: windows of `cpp` collisions per particle, alternating
/// between two runs of the same state that differ only in the calendar.
fn calendars_ab(names: [&str; 2], n: usize, cpp: f64, repeat: usize) {
    let mut runs = names.map(|name| named_run(name, n));
    let k = (cpp * n as f64 / 2.0) as u64;
    let mut secs = [0.0; 2];
    for _ in 0..repeat {
        for (r, run) in runs.iter_mut().enumerate() {
            let start = Instant::now();
            run(k);
            secs[r] += start.elapsed().as_secs_f64();
        }
    }
    let rate = |s: f64| (k * repeat as u64) as f64 / s;
    println!(
        "N={n}: {} {:.3e} coll/s, {} {:.3e} coll/s, rate ratio second/first {:.3} ({repeat} alternating windows of {cpp} collisions/particle each)",
        names[0],
        rate(secs[0]),
        names[1],
        rate(secs[1]),
        secs[0] / secs[1]
    );
}

/// Cost of measuring: alternate blocks of one collision per particle with and without the
/// collision observer and 100×100 fields (computed once per block), on the same System I run.
fn overhead(n: usize, blocks: usize) {
    use granular_edmd::measure::{CollisionStats, Fields};
    let scene = PeriodicScene::system_i(&[format!("system.n_particles={n}")]).unwrap();
    let (species, counts) = scene.species();
    let size = scene.system.box_size;
    let b = scene.lees_edwards();
    let particles = granular_edmd::model::init::particles(&b, &species, &counts, 0.11, 1).unwrap();
    let law = ConstantRestitution {
        e: scene.collision.restitution,
    };
    let mut sim: Simulation<_, _> =
        Simulation::new(b, law, &species, &particles, EngineOptions::default()).unwrap();
    let per = (n / 2) as u64;
    sim.run_collisions(10 * per, &mut ()).unwrap();
    let mut stats = CollisionStats::new(n, size, 100, true);
    let (mut plain, mut measured) = (0.0, 0.0);
    for _ in 0..blocks {
        let t = Instant::now();
        sim.run_collisions(per, &mut ()).unwrap();
        plain += t.elapsed().as_secs_f64();
        let t = Instant::now();
        stats.reset();
        let t0 = sim.time();
        sim.run_collisions(per, &mut stats).unwrap();
        let dt = sim.time() - t0;
        let fields = Fields::compute(
            &sim.particles(),
            &[1.0],
            size,
            100,
            Some((&stats.cell_stress, dt)),
        );
        std::hint::black_box(fields.mean_cell_temperature());
        measured += t.elapsed().as_secs_f64();
    }
    println!(
        "measurement overhead, N={n}: {blocks} blocks of 1 collision/particle each way: plain {plain:.2} s, measured {measured:.2} s, ratio {:.3}",
        measured / plain
    );
}

/// Set-up of System I with `n` disks, `repeat` times with the engine's set-up on one thread
/// and on every core, alternating: seconds of the initial condition and of the engine's
/// construction (overlap check, cells, first predictions, calendar), and their medians.
fn setup_ab(n: usize, repeat: usize) {
    let scene = PeriodicScene::system_i(&[format!("system.n_particles={n}")]).unwrap();
    let (species, counts) = scene.species();
    let law = ConstantRestitution {
        e: scene.collision.restitution,
    };
    let mut times: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for k in 0..2 * repeat {
        let threads = [Some(1), None][k % 2];
        let start = Instant::now();
        let b = scene.lees_edwards();
        let particles = granular_edmd::model::init::particles(
            &b,
            &species,
            &counts,
            scene.initial.temperature,
            1,
        )
        .unwrap();
        let placed = start.elapsed().as_secs_f64();
        let options = EngineOptions {
            cell_size: scene.engine.cell_size,
            setup_threads: threads,
            ..EngineOptions::default()
        };
        let sim: Simulation<_, _, CalendarQueue> =
            Simulation::new(b, law, &species, &particles, options).unwrap();
        let built = start.elapsed().as_secs_f64() - placed;
        println!(
            "setup_threads {threads:?}: initial condition {placed:.3} s, engine {built:.3} s, total {:.3} s",
            placed + built
        );
        times[k % 2].push(placed + built);
        drop(sim);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (one, all) = (median(&mut times[0]), median(&mut times[1]));
    println!(
        "N = {n}: median set-up {one:.3} s on one thread, {all:.3} s on every core ({} available): ratio {:.3}",
        std::thread::available_parallelism().map_or(1, |c| c.get()),
        one / all
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--overhead") {
        overhead(200_000, 20);
        return;
    }
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    if args.iter().any(|a| a == "--setup") {
        let n = value("--n").map_or(2_000_000, |n| n.parse().expect("--n takes an integer"));
        let repeat = value("--repeat").map_or(3, |r| r.parse().expect("--repeat takes an integer"));
        setup_ab(n, repeat);
        return;
    }
    let cpp: f64 = value("--cpp").map_or(10.0, |c| c.parse().expect("--cpp takes a number"));
    let repeat: usize =
        value("--repeat").map_or(1, |r| r.parse().expect("--repeat takes an integer"));
    if let Some(n) = value("--n") {
        let n: usize = n.parse().expect("--n takes an integer");
        if let Some(i) = args.iter().position(|a| a == "--ab") {
            let pair = args
                .get(i + 1)
                .filter(|a| !a.starts_with("--"))
                .map_or("tournament,queue", |a| a.as_str());
            let names: Vec<&str> = pair.split(',').collect();
            assert_eq!(names.len(), 2, "--ab takes two calendars, A,B");
            calendars_ab([names[0], names[1]], n, cpp, repeat);
            return;
        }
        match value("--calendar").as_deref() {
            Some("heap") => measure::<IndexedHeap>(n, cpp, repeat, "heap"),
            Some("tournament") => measure::<TournamentTree>(n, cpp, repeat, "tournament"),
            Some("queue") | None => measure::<CalendarQueue>(n, cpp, repeat, "queue"),
            Some(other) => panic!("unknown calendar {other}: heap, tournament or queue"),
        }
        return;
    }
    let me = std::env::current_exe().expect("own path");
    let cases: [(usize, &str); 6] = [
        (200_000, "heap"),
        (200_000, "tournament"),
        (200_000, "queue"),
        (2_000, "queue"),
        (20_000, "queue"),
        (2_000_000, "queue"),
    ];
    println!(
        "System I (e = 0.6, ν = 0.05, U = 100, unit box), {cpp} collisions per particle in steady state"
    );
    for (n, cal) in cases {
        let status = Command::new(&me)
            .args([
                "--n",
                &n.to_string(),
                "--calendar",
                cal,
                "--cpp",
                &cpp.to_string(),
            ])
            .status()
            .expect("run a case");
        assert!(status.success());
    }
}
