//! This machine's memory limits, for a memory-bound estimate of the engine's cost: the
//! latency of a dependent load by working-set size (pointer chasing through one random cycle
//! of cache lines), and how many independent loads to DRAM the core keeps in flight
//! (K interleaved chases: ns per load against K, the memory-level parallelism being the
//! single chase's latency over that).
//!
//! Two more tables bound what a second core can add to one run: the same chases on both
//! cores at once, each over its own cycle (the memory shared by the cores), and the time to
//! hand a cache line from one core to the other (the cost of one core reading what the other
//! just wrote, as strips of one run would to learn each other's clocks).
//!
//! `cargo run --release --features examples --example memory -- [MIB]`: the chases of the
//! second and third tables run over MIB mebibytes (default 1024, far beyond the last-level
//! cache).

use rand::{RngExt, SeedableRng};
use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// One cache line: the index of the next line to visit, padded to 64 bytes.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Line {
    next: u64,
    _pad: [u64; 7],
}

/// `lines` cache lines linked into one random cycle (Sattolo's algorithm), so that every
/// load depends on the one before and no prefetcher can guess the next.
fn cycle(lines: usize, seed: u64) -> Vec<Line> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut order: Vec<usize> = (0..lines).collect();
    for i in (1..lines).rev() {
        let j = rng.random_range(0..i);
        order.swap(i, j);
    }
    let mut v = vec![
        Line {
            next: 0,
            _pad: [0; 7]
        };
        lines
    ];
    for k in 0..lines {
        v[order[k]].next = order[(k + 1) % lines] as u64;
    }
    v
}

/// Nanoseconds per load of `chases` interleaved dependent chases, `steps` loads each.
fn chase(v: &[Line], chases: usize, steps: usize) -> f64 {
    let n = v.len();
    let mut at: Vec<usize> = (0..chases).map(|k| k * n / chases).collect();
    // Warm the page tables and caches that can hold anything.
    for _ in 0..steps / 10 {
        for p in at.iter_mut() {
            *p = v[*p].next as usize;
        }
    }
    let start = Instant::now();
    for _ in 0..steps {
        for p in at.iter_mut() {
            *p = v[*p].next as usize;
        }
    }
    black_box(&at);
    start.elapsed().as_secs_f64() * 1e9 / (steps * chases) as f64
}

/// [`chase`] on two threads at once, each over its own cycle: nanoseconds per load of each.
fn chase_pair(a: &[Line], b: &[Line], chases: usize, steps: usize) -> [f64; 2] {
    std::thread::scope(|s| {
        let ta = s.spawn(|| chase(a, chases, steps));
        let tb = s.spawn(|| chase(b, chases, steps));
        [
            ta.join().expect("a chase thread panicked"),
            tb.join().expect("a chase thread panicked"),
        ]
    })
}

/// Nanoseconds per one-way hand-off of one cache line between two threads: each waits for
/// the count the other wrote, then writes the next.
fn handoff(rounds: u64) -> f64 {
    let count = AtomicU64::new(0);
    let start = Instant::now();
    std::thread::scope(|s| {
        for parity in [0, 1] {
            let count = &count;
            s.spawn(move || {
                let mut k = parity;
                while k < 2 * rounds {
                    while count.load(Ordering::Acquire) != k {
                        std::hint::spin_loop();
                    }
                    count.store(k + 1, Ordering::Release);
                    k += 2;
                }
            });
        }
    });
    start.elapsed().as_secs_f64() * 1e9 / (2 * rounds) as f64
}

fn main() {
    let mib: usize = std::env::args()
        .nth(1)
        .map_or(1024, |a| a.parse().expect("MIB: a whole number"));
    println!("| working set | ns per dependent load |");
    println!("|---|---|");
    let mut kib = 16;
    while kib <= mib * 1024 {
        let v = cycle(kib * 1024 / 64, 1);
        let steps = (20_000_000 / (1 + kib / 65536)).max(2_000_000);
        println!("| {kib} KiB | {:.2} |", chase(&v, 1, steps));
        kib *= 4;
    }
    let v = cycle(mib * 1024 * 1024 / 64, 2);
    let single = chase(&v, 1, 2_000_000);
    println!();
    println!("| chases in flight ({mib} MiB) | ns per load | loads in flight (latency / that) |");
    println!("|---|---|---|");
    for k in [1, 2, 4, 8, 16, 32] {
        let ns = if k == 1 {
            single
        } else {
            chase(&v, k, 2_000_000 / k.min(8))
        };
        println!("| {k} | {ns:.2} | {:.1} |", single / ns);
    }
    // Alone and both cores at once, alternately (three rounds), so that the machine's load
    // is the same for both.
    let w = cycle(mib * 1024 * 1024 / 64, 3);
    println!();
    println!(
        "| chases in flight ({mib} MiB each) | ns per load, one core alone | each of two cores at once | ratio |"
    );
    println!("|---|---|---|---|");
    for k in [1, 8] {
        for _ in 0..3 {
            let alone = chase(&v, k, 2_000_000 / k);
            let both = chase_pair(&v, &w, k, 2_000_000 / k);
            let mean = 0.5 * (both[0] + both[1]);
            println!("| {k} | {alone:.2} | {mean:.2} | {:.2} |", mean / alone);
        }
    }
    println!();
    println!("| one cache line handed between the two cores | ns per hand-off |");
    println!("|---|---|");
    for _ in 0..3 {
        println!("| 10⁶ hand-offs | {:.1} |", handoff(1_000_000));
    }
}
