//! Kernel benchmarks: pair prediction and the two event calendars.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use granular_edmd::engine::calendar::{Calendar, IndexedHeap, TournamentTree};
use granular_edmd::model::geometry::contact_time;
use rand::{RngExt, SeedableRng};
use std::hint::black_box;

fn pair_prediction(c: &mut Criterion) {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    let pairs: Vec<([f64; 2], [f64; 2])> = (0..1024)
        .map(|_| {
            (
                [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)],
                [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)],
            )
        })
        .collect();
    c.bench_function("contact_time/1024 pairs", |b| {
        b.iter(|| {
            let mut best = f64::INFINITY;
            for &(r, v) in &pairs {
                if let Some(t) = contact_time(black_box(r), black_box(v), 1.0) {
                    best = best.min(t);
                }
            }
            best
        })
    });
}

/// The engine's access pattern: take the earliest slot, reschedule it a little later, and
/// reschedule a second random slot (a collision partner).
fn churn<C: Calendar>(cal: &mut C, rng: &mut rand_pcg::Pcg64, n: usize, ops: usize) -> f64 {
    let mut acc = 0.0;
    for _ in 0..ops {
        let (slot, t) = cal.first();
        acc += t;
        cal.set(slot, t + rng.random_range(0.0..1.0));
        let other = rng.random_range(0..n);
        cal.set(other, t + rng.random_range(0.0..1.0));
    }
    acc
}

fn calendars(c: &mut Criterion) {
    let mut group = c.benchmark_group("calendar churn (1000 pop+2 updates)");
    for n in [2_000usize, 200_000, 2_000_000] {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let mut tree = TournamentTree::with_slots(n);
        let mut heap = IndexedHeap::with_slots(n);
        for s in 0..n {
            let t = rng.random_range(0.0..1.0);
            tree.set(s, t);
            heap.set(s, t);
        }
        group.bench_with_input(BenchmarkId::new("tournament", n), &n, |b, &n| {
            b.iter(|| churn(&mut tree, &mut rng, n, 1000))
        });
        group.bench_with_input(BenchmarkId::new("priority-queue", n), &n, |b, &n| {
            b.iter(|| churn(&mut heap, &mut rng, n, 1000))
        });
    }
    group.finish();
}

criterion_group!(benches, pair_prediction, calendars);
criterion_main!(benches);
