//! A mutation fuzzer of the readers a hostile file reaches: the NPY reader, the scene parser
//! with its overrides, the checkpoint reader (raw mutations, and mutations of the body
//! re-sealed with a right length and checksum), and the snapshot reader of `fit --run`.
//! Each input is a seed (valid files the library writes) changed by 1–4 random edits (bit
//! flips, interesting bytes and numbers, insertions and deletions, duplicated ranges,
//! truncation; TOML tokens for scenes). Every call runs under `catch_unwind`, timed, with the
//! heap's peak counted. Reports inputs, reads, errors, panics, the slowest input and the
//! largest allocation beyond the input's size; `--corpus DIR` keeps the first input of up to 40
//! distinct errors (and a few that read) for the regression test `tests/it/corpus.rs`.
//!
//! `cargo run --release --features examples --example fuzz_readers -- [INPUTS_PER_TARGET] [--corpus tests/corpus] [--seed S]`

#[path = "../tests/it/common/readers.rs"]
mod readers;

use rand::{Rng, RngExt, SeedableRng};
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The system allocator, counting the bytes live and their peak.
struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

const TOKENS: [&str; 16] = [
    "=",
    "[",
    "]",
    "\"",
    "1e309",
    "-1",
    "nan",
    "inf",
    "\n",
    "[[",
    "{",
    "0x10",
    "99999999999999999999",
    "\n\0\nrun.seed=",
    "system.n_particles=",
    ".",
];

fn mutate(rng: &mut impl Rng, seed: &[u8], text: bool) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..rng.random_range(1..=4) {
        let at = |rng: &mut dyn rand::Rng, len: usize| rng.random_range(0..=len);
        match rng.random_range(0..if text { 8 } else { 7 }) {
            0 if !v.is_empty() => {
                let i = rng.random_range(0..v.len());
                v[i] ^= 1 << rng.random_range(0..8);
            }
            1 if !v.is_empty() => {
                let i = rng.random_range(0..v.len());
                v[i] = [0u8, 1, 0x7f, 0x80, 0xff, b'9', b'-', b'e'][rng.random_range(0..8)];
            }
            2 => {
                let i = at(rng, v.len());
                let n = rng.random_range(1..=16);
                let bytes: Vec<u8> = (0..n).map(|_| rng.random()).collect();
                v.splice(i..i, bytes);
            }
            3 if !v.is_empty() => {
                let i = rng.random_range(0..v.len());
                let n = rng.random_range(1..=16).min(v.len() - i);
                v.drain(i..i + n);
            }
            4 if !v.is_empty() => {
                let i = rng.random_range(0..v.len());
                let n = rng.random_range(1..=64).min(v.len() - i);
                let copy = v[i..i + n].to_vec();
                let j = at(rng, v.len());
                v.splice(j..j, copy);
            }
            5 => {
                let i = at(rng, v.len());
                v.truncate(i);
            }
            6 if v.len() >= 8 => {
                let i = rng.random_range(0..=v.len() - 8);
                let n: u64 = [
                    u64::MAX,
                    0,
                    1,
                    1e308f64.to_bits(),
                    f64::NAN.to_bits(),
                    (-0.0f64).to_bits(),
                    1 << 40,
                    u32::MAX as u64,
                ][rng.random_range(0..8)];
                v[i..i + 8].copy_from_slice(&n.to_le_bytes());
            }
            7 => {
                let i = at(rng, v.len());
                let t = TOKENS[rng.random_range(0..TOKENS.len())];
                v.splice(i..i, t.bytes());
            }
            _ => {}
        }
    }
    v
}

/// An error's kind: its text without digits, cut at 60 characters.
fn kind(e: &str) -> String {
    e.chars().filter(|c| !c.is_ascii_digit()).take(60).collect()
}

/// A reader of bytes.
type Reader<'a> = dyn Fn(&[u8]) -> readers::Outcome + 'a;

struct Tally {
    inputs: usize,
    read: usize,
    errors: usize,
    panics: usize,
    slowest: f64,
    /// Largest heap peak during a call beyond the input's own size, bytes.
    largest: usize,
    kinds: BTreeMap<String, Vec<u8>>,
    readable: Vec<Vec<u8>>,
}

fn fuzz(
    name: &str,
    seeds: &[Vec<u8>],
    inputs: usize,
    rng: &mut rand_pcg::Pcg64Mcg,
    reader: &dyn Fn(&[u8]) -> readers::Outcome,
    reseal: bool,
) -> Tally {
    let mut t = Tally {
        inputs: 0,
        read: 0,
        errors: 0,
        panics: 0,
        slowest: 0.0,
        largest: 0,
        kinds: BTreeMap::new(),
        readable: Vec::new(),
    };
    let text = name == "scene";
    for k in 0..inputs {
        let seed = &seeds[k % seeds.len()];
        let mut input = if k < seeds.len() {
            seed.clone()
        } else {
            mutate(rng, seed, text)
        };
        if reseal && rng.random_bool(0.5) {
            readers::reseal(&mut input);
        }
        let before = LIVE.load(Ordering::Relaxed);
        PEAK.store(before, Ordering::Relaxed);
        let clock = Instant::now();
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| reader(&input)));
        let secs = clock.elapsed().as_secs_f64();
        let peak = PEAK.load(Ordering::Relaxed).saturating_sub(before);
        t.inputs += 1;
        t.slowest = t.slowest.max(secs);
        t.largest = t.largest.max(peak.saturating_sub(input.len()));
        match outcome {
            Ok(Ok(())) => {
                t.read += 1;
                if t.readable.len() < 4 {
                    t.readable.push(input);
                }
            }
            Ok(Err(e)) => {
                t.errors += 1;
                t.kinds.entry(kind(&e)).or_insert(input);
            }
            Err(_) => {
                t.panics += 1;
                t.kinds.entry(format!("PANIC {k}")).or_insert(input);
            }
        }
    }
    t
}

fn seeds(work: &Path) -> BTreeMap<&'static str, Vec<Vec<u8>>> {
    use granular_edmd::scenes::periodic::{self, PeriodicScene, SYSTEM_I};
    let mut out = BTreeMap::new();
    // NPY: an (M, 2) float64 array and a u32 array, as the library writes them.
    let f = work.join("a.npy");
    let pairs: Vec<f64> = (0..64).map(|i| (i as f64 * 0.37).sin()).collect();
    granular_edmd::io::npy::write_f64(&f, &[32, 2], &pairs).expect("writes");
    let g = work.join("b.npy");
    granular_edmd::io::npy::write_u32(&g, &[5], &[0, 1, 2, 3, 4]).expect("writes");
    out.insert(
        "npy",
        vec![std::fs::read(&f).unwrap(), std::fs::read(&g).unwrap()],
    );
    // Scenes of every kind, one with overrides.
    out.insert(
        "scene",
        vec![
            SYSTEM_I.as_bytes().to_vec(),
            include_bytes!("../data/scenes/babic_case_i.toml").to_vec(),
            granular_edmd::scenes::chute::scene::AZANZA
                .as_bytes()
                .to_vec(),
            format!("{SYSTEM_I}\n\0\nsystem.n_particles=300\nrun.seed=2").into_bytes(),
        ],
    );
    // A small run stopped by its event budget, for its checkpoint; then a run to its end
    // with a snapshot (the snapshot target reads the last one's velocities as snapshot 0).
    let run = work.join("run");
    let run_with = |overrides: &[&str]| {
        let _ = std::fs::remove_dir_all(&run);
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let scene =
            PeriodicScene::parse(SYSTEM_I, "system_i.toml", &overrides).expect("a valid scene");
        periodic::run(&scene, Some(&run), &mut |_| {}).expect("runs");
    };
    run_with(&[
        "system.n_particles=200",
        "run.checkpoint_every=1",
        "engine.max_events=30000",
        "measure.snapshots=1",
        "measure.grid=4",
    ]);
    let newest = std::fs::read_dir(run.join("checkpoints"))
        .expect("checkpoints")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .max()
        .expect("a checkpoint");
    out.insert("checkpoint", vec![std::fs::read(newest).unwrap()]);
    run_with(&[
        "system.n_particles=2000",
        "measure.snapshots=1",
        "measure.grid=4",
    ]);
    let snaps = run.join("snapshots");
    let last = std::fs::read_dir(&snaps)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with("_velocities.npy"))
        .max()
        .expect("a snapshot");
    let v = std::fs::read(&last).unwrap();
    for e in std::fs::read_dir(&snaps).unwrap().flatten() {
        let p = e.path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name.ends_with(".npy") && !name.starts_with("000_") {
            let _ = std::fs::remove_file(&p);
        }
    }
    std::fs::write(snaps.join("000_velocities.npy"), &v).unwrap();
    out.insert("snapshot", vec![v]);
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let inputs: usize = args.first().and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
    };
    let corpus: Option<PathBuf> = flag("--corpus").map(PathBuf::from);
    let seed: u64 = flag("--seed").and_then(|s| s.parse().ok()).unwrap_or(1);
    let work = std::env::temp_dir().join(format!("gedmd-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&work).unwrap();
    let seeds = seeds(&work);
    // Panics are counted, not printed.
    std::panic::set_hook(Box::new(|_| {}));
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let (ck, run) = (work.join("ck"), work.join("run"));
    std::fs::create_dir_all(&ck).unwrap();
    println!(
        "| reader | inputs | read | errors | distinct errors | panics | slowest (ms) | largest allocation beyond the input |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let mut panics = 0;
    for name in readers::TARGETS {
        let reader: Box<Reader<'_>> = match name {
            "npy" => Box::new(readers::npy),
            "scene" => Box::new(readers::scene),
            "checkpoint" => Box::new(|b: &[u8]| readers::checkpoint(b, &ck)),
            _ => Box::new(|b: &[u8]| readers::snapshot(b, &run)),
        };
        let clock = Instant::now();
        let t = fuzz(
            name,
            &seeds[name],
            inputs,
            &mut rng,
            reader.as_ref(),
            name == "checkpoint",
        );
        panics += t.panics;
        println!(
            "| {name} | {} | {} | {} | {} | {} | {:.1} | {:.1} KiB | ({:.0} s)",
            t.inputs,
            t.read,
            t.errors,
            t.kinds.len(),
            t.panics,
            1e3 * t.slowest,
            t.largest as f64 / 1024.0,
            clock.elapsed().as_secs_f64()
        );
        if let Some(dir) = &corpus {
            let dir = dir.join(name);
            std::fs::create_dir_all(&dir).unwrap();
            // At most 40 distinct errors, spread over the sorted messages, and the read ones.
            let step = t.kinds.len().div_ceil(40).max(1);
            let kept = t.kinds.values().step_by(step);
            for (i, input) in kept.chain(&t.readable).enumerate() {
                std::fs::write(dir.join(format!("{seed}-{i:03}")), input).unwrap();
            }
        }
    }
    if let Some(dir) = &corpus {
        // The run folder the snapshot inputs go into (its velocities are the input).
        let to = dir.join("snapshot-run");
        std::fs::create_dir_all(to.join("snapshots")).unwrap();
        std::fs::copy(run.join("summary.json"), to.join("summary.json")).unwrap();
        for e in std::fs::read_dir(run.join("snapshots")).unwrap().flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if name != "000_velocities.npy" && (name.starts_with("000_") || name.ends_with(".json"))
            {
                std::fs::copy(e.path(), to.join("snapshots").join(&name)).unwrap();
            }
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    if panics > 0 {
        eprintln!("{panics} inputs panicked (kept in the corpus with --corpus)");
        std::process::exit(1);
    }
}
