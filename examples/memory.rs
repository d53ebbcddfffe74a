//! This machine's memory limits, for a memory-bound estimate of the engine's cost: the
//! latency of a dependent load by working-set size (pointer chasing through one random cycle
//! of cache lines), and how many independent loads to DRAM the core keeps in flight
//! (K interleaved chases: ns per load against K, the memory-level parallelism being the
//! single chase's latency over that).
//!
//! `cargo run --release --features examples --example memory -- [MIB]`: the chases of the
//! second table run over MIB mebibytes (default 1024, far beyond the last-level cache).

use rand::{RngExt, SeedableRng};
use std::hint::black_box;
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
}
