//! The run fuzzer: valid scenes of every kind (periodic, Lees–Edwards, mixtures, Couette
//! channels flat and bumpy, intruders, binary mixtures; extreme but accepted values of every
//! key) are run with outputs on under an event budget (`engine.max_events`) and a memory
//! limit (`engine.memory_limit_gib`). Each must finish, stop with a typed error, or be refused
//! before it starts — never panic, abort or run past its time budget. The same for `fit` on
//! generated velocity arrays. Seeded and reproducible; `GEDMD_FUZZ_CASES=N` runs N cases per
//! property instead of the CI default (a longer local mode).

use granular_edmd::error::Error;
use granular_edmd::scenes::couette::{self, CouetteScene};
use granular_edmd::scenes::periodic::{PeriodicScene, SYSTEM_I};
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngAlgorithm, TestRng, TestRunner};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// Wall-clock budget of one case; a case past it is a hang.
const CASE_SECONDS: u64 = 60;
/// Engine events per case.
const MAX_EVENTS: u64 = 200_000;
/// The least share of cases that must run to the end (finish, or fit), against refusals and
/// typed stops, so that a property that saw only refusals cannot pass. The generators aim at
/// valid inputs; with the seeds below, 206 of 300 periodic cases, 222 of 300 Couette cases
/// and 61 of 200 velocity arrays (most of the rest deliberately tiny or degenerate) ran to
/// the end. Another seed or generator moves a share by its binomial spread, √(p(1−p)/n):
/// 2.7%, 2.5% and 3.3% at the default case counts. Each floor sits five spreads below the
/// measured share, so that reseeding does not trip it and a change that refuses or stops a
/// sixth of the valid inputs does.
const MIN_FINISHED_PERIODIC: f64 = 0.55;
/// See [`MIN_FINISHED_PERIODIC`].
const MIN_FINISHED_COUETTE: f64 = 0.60;
/// See [`MIN_FINISHED_PERIODIC`].
const MIN_FITTED: f64 = 0.14;

fn cases(default: u32) -> u32 {
    std::env::var("GEDMD_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn runner(default_cases: u32, seed: u8) -> TestRunner {
    let config = Config {
        cases: cases(default_cases),
        max_shrink_iters: 0,
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    };
    TestRunner::new_with_rng(
        config,
        TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]),
    )
}

/// Runs `job` on its own thread; a panic or a run past the budget fails the case.
fn guarded<T: Send + 'static>(
    what: &str,
    job: impl FnOnce() -> T + Send + 'static,
) -> Result<T, TestCaseError> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(job());
    });
    match rx.recv_timeout(Duration::from_secs(CASE_SECONDS)) {
        Ok(v) => Ok(v),
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => Err(TestCaseError::fail(format!(
            "{what}: still running after {CASE_SECONDS} s"
        ))),
        Err(_) => Err(TestCaseError::fail(format!("{what}: panicked"))),
    }
}

/// A log-uniform number in [lo, hi].
fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..=hi.ln()).prop_map(f64::exp)
}

/// Extreme and ordinary values of a restitution in [lo, 1].
fn restitution(hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(1e-9),
        Just(hi.min(1.0 - 1e-9)),
        Just(hi),
        0.0..=hi,
    ]
}

/// `--set` overrides of the bundled System I that make a valid-looking scene, and whether to
/// keep its `[measure]` table.
fn periodic_overrides() -> impl Strategy<Value = (Vec<String>, bool)> {
    let n = prop_oneof![Just(2usize), Just(3), 2usize..40, 40usize..3000];
    let nu = prop_oneof![Just(1e-7), log_uniform(1e-7, 0.3), 0.3..0.85];
    let aspect = prop_oneof![Just(1.0), log_uniform(0.02, 50.0)];
    let shear = prop_oneof![
        Just(0.0),
        log_uniform(1e-9, 1e9),
        log_uniform(1e-9, 1e9).prop_map(|v| -v)
    ];
    let protection = prop_oneof![
        Just(String::new()),
        log_uniform(1e-12, 1e3).prop_map(|t| format!("collision.tc={t:e}")),
        log_uniform(1e-12, 1e3).prop_map(|g| format!("collision.g_min={g:e}")),
    ];
    let species = prop_oneof![
        Just(None),
        (
            0.05..0.95f64,
            log_uniform(0.1, 10.0),
            log_uniform(1e-3, 1e3)
        )
            .prop_map(Some),
    ];
    let measure = prop_oneof![
        Just(None),
        (0.0..1.0f64, 0usize..4, any::<bool>()).prop_map(Some),
        (0.0..1.0f64, 0usize..4, any::<bool>()).prop_map(Some),
    ];
    (
        (n, nu, aspect, shear, restitution(1.0), protection),
        (
            species,
            log_uniform(1e-12, 1e12),
            0..i64::MAX as u64,
            (0.0..2.0f64, 0.0..2.0f64, 0.1..3.0f64, 0.02..1.0f64),
            prop_oneof![Just(None), (1.0..100.0f64).prop_map(Some)],
            0..3u8,
            any::<bool>(),
            measure,
        ),
    )
        .prop_map(
            |(
                (n, nu, aspect, shear, e, protection),
                (species, t0, seed, (el, tr, sa, si), cell, calendar, reorder, measure),
            )| {
                let mut o = vec![
                    format!("system.n_particles={n}"),
                    format!("system.area_fraction={nu:e}"),
                    format!("system.box=[1.0, {aspect:e}]"),
                    format!(
                        "boundary.kind=\"{}\"",
                        if shear == 0.0 {
                            "periodic"
                        } else {
                            "lees_edwards"
                        }
                    ),
                    format!("boundary.shear_velocity={shear:e}"),
                    format!("collision.restitution={e:e}"),
                    format!("initial.temperature={t0:e}"),
                    format!("initial.seed={seed}"),
                    format!("run.elastic_collisions_per_particle={el}"),
                    format!("run.transient_collisions_per_particle={tr}"),
                    format!("run.sampling_collisions_per_particle={sa}"),
                    format!("run.sample_interval={}", si * sa),
                    format!(
                        "engine.calendar=\"{}\"",
                        ["heap", "tournament", "calendar_queue"][calendar as usize]
                    ),
                    format!("engine.reorder={reorder}"),
                    format!("engine.max_events={MAX_EVENTS}"),
                    "engine.memory_limit_gib=1".into(),
                ];
                if !protection.is_empty() {
                    o.push(protection);
                }
                // Cell sizes up to ~50 disks a cell: beyond, every event tests hundreds of pairs
                // and a run is slow per event rather than stalled (the scene warns about it).
                if let Some(c) = cell {
                    let d = (4.0 * nu * aspect / (std::f64::consts::PI * n as f64)).sqrt();
                    let most = (50.0 * aspect / n as f64).sqrt() / d;
                    o.push(format!("engine.cell_size={}", c.min(most.max(1.0))));
                }
                if let Some((share, ratio, mass)) = species {
                    let k = ((share * n as f64) as usize).clamp(1, n - 1);
                    o.push(format!(
                        "species=[{{count = {k}}}, {{count = {}, diameter_ratio = {ratio:e}, mass = {mass:e}}}]",
                        n - k
                    ));
                }
                if let Some((g, snapshots, plots)) = measure {
                    // Up to 100 cells a disk (a warning) and at most 300 a side.
                    let max = (100.0 * n as f64).sqrt().min(300.0);
                    let grid = 1 + (g * (max - 1.0)) as usize;
                    o.push(format!("measure.grid={grid}"));
                    o.push(format!("measure.snapshots={snapshots}"));
                    o.push(format!("measure.plots={plots}"));
                }
                (o, measure.is_some())
            },
        )
}

/// `--set` overrides of the bundled Couette case I.
fn couette_overrides() -> impl Strategy<Value = Vec<String>> {
    let l = prop_oneof![Just(1.0), 1.0..8.0f64];
    let pitches = 3usize..60;
    let bumps = prop_oneof![
        Just((0.0, 0.0)),
        (log_uniform(0.05, 3.0), prop_oneof![Just(0.0), 0.0..2.0f64])
    ];
    let speed = prop_oneof![
        log_uniform(1e-6, 1e6).prop_map(|u| vec![
            "wall_speed={kind = \"constant\", speed = 1.0}".to_string(),
            format!("wall_speed.speed={u:e}")
        ]),
        (log_uniform(1e-6, 10.0), 0.0..2.0f64).prop_map(|(b, at)| vec![
            format!("wall_speed={{kind = \"step\", before = {b:e}, after = 1.0, at = {at}}}")
        ]),
        (log_uniform(0.01, 100.0), 7.0..50.0f64).prop_map(|(w, u)| vec![format!(
            "wall_speed={{kind = \"harmonic\", u_rms = 1.0, omega_td = {w:e}, updates_per_period = {u}}}"
        )]),
    ];
    // Diameter ratios as fractions of L (they must stay below it).
    let extra = prop_oneof![
        Just(None),
        (0.05..0.95f64, 0.05..0.95f64).prop_map(|(d, s)| Some((0, d, s))),
        (0.05..0.95f64, -1.0..=1.0f64).prop_map(|(d, h)| Some((1, d, h))),
    ];
    (
        (
            l,
            pitches,
            bumps,
            log_uniform(0.03, 0.75),
            restitution(0.999),
        ),
        (
            prop_oneof![Just(None), restitution(1.0).prop_map(Some)],
            -1.0..=1.0f64,
            prop_oneof![Just(None), log_uniform(1e-9, 1.0).prop_map(Some)],
            speed,
            extra,
        ),
        (
            log_uniform(0.01, 2.0),
            1usize..200,
            log_uniform(0.01, 1.0),
            0usize..20,
            0usize..12,
            log_uniform(1e-9, 10.0),
            // TOML integers are i64.
            0..i64::MAX as u64,
        ),
    )
        .prop_map(
            |(
                (l, pitches, (d, gap), nu, e),
                (e_w, tangential, tc, speed, extra),
                (duration, samples, strip, tracers, bins, t0, seed),
            )| {
                // Whole pitches, more than 3 bump diameters and at least 3 σ.
                let length = if d > 0.0 {
                    let least = (3.0f64.max(3.0 * d) / (d + gap)).floor() as usize + 1;
                    pitches.max(least) as f64 * (d + gap)
                } else {
                    3.0 + pitches as f64
                };
                let interval = duration / samples as f64;
                let mut o = vec![
                    format!("channel.half_width={l}"),
                    format!("channel.length={length}"),
                    format!("channel.area_fraction={nu}"),
                    format!("channel.restitution={e:e}"),
                    format!("channel.bump_diameter={d:e}"),
                    format!("channel.bump_gap={gap}"),
                    format!("run.duration={duration:e}"),
                    format!("run.sample_interval={interval:e}"),
                    format!("run.profile_window=[0.0, {duration:e}]"),
                    format!("run.strip={}", strip * 2.0 * l),
                    format!("run.tracers={tracers}"),
                    format!("run.phase_bins={bins}"),
                    format!("run.temperature={t0:e}"),
                    format!("run.seed={seed}"),
                    format!("engine.max_events={MAX_EVENTS}"),
                    "engine.memory_limit_gib=1".into(),
                ];
                if d == 0.0 {
                    o.push(format!("channel.tangential={tangential}"));
                }
                if let Some(w) = e_w {
                    o.push(format!("channel.wall_restitution={w:e}"));
                }
                if let Some(tc) = tc {
                    o.push(format!("channel.tc={tc:e}"));
                }
                o.extend(speed);
                match extra {
                    Some((0, d, share)) => o.push(format!(
                        "mixture={{diameter_ratio = {:e}, area_share = {share}}}",
                        d * l
                    )),
                    Some((_, d, h)) => o.push(format!(
                        "intruder={{diameter_ratio = {:e}, height = {h}}}",
                        d * l
                    )),
                    None => {}
                }
                o
            },
        )
}

/// Outcomes, counted for the report at the end of each property.
#[derive(Default)]
struct Tally {
    refused: AtomicUsize,
    finished: AtomicUsize,
    stopped: AtomicUsize,
}

fn verbose() -> bool {
    std::env::var("GEDMD_FUZZ_VERBOSE").is_ok()
}

impl Tally {
    /// The scene if it parsed and passed `check`; else counts (and in verbose mode prints)
    /// it as refused up front.
    fn admit<S>(
        &self,
        parsed: Result<S, Error>,
        check: impl Fn(&S) -> Result<(), Error>,
    ) -> Option<S> {
        match parsed.and_then(|s| check(&s).map(|_| s)) {
            Ok(s) => Some(s),
            Err(e) => {
                if verbose() {
                    println!("refused: {e}");
                }
                self.refused.fetch_add(1, Ordering::Relaxed);
                None
            }
        }
    }

    /// Runs one case with its outputs in a fresh folder, under the time budget: it must
    /// finish with a sane result (`job` returns whether it is) or stop with an acceptable
    /// typed error.
    fn run(
        &self,
        case: &[String],
        tag: &str,
        job: impl FnOnce(&std::path::Path) -> Result<bool, Error> + Send + 'static,
    ) -> Result<(), TestCaseError> {
        let dir = out_dir(tag);
        let d = dir.clone();
        let result = guarded(&format!("{case:?}"), move || job(&d))?;
        let _ = std::fs::remove_dir_all(&dir);
        match result {
            Ok(sane) => {
                prop_assert!(sane, "{case:?}: a non-finite result");
                self.finished.fetch_add(1, Ordering::Relaxed);
            }
            Err(e) => {
                prop_assert!(acceptable(&e), "{case:?}: {e}");
                if verbose() {
                    println!("stopped: {e}");
                }
                self.stopped.fetch_add(1, Ordering::Relaxed);
            }
        }
        Ok(())
    }

    /// Prints the outcomes and checks that at least `share` of the cases ran to the end:
    /// a property that only saw refusals and stops would test nothing.
    fn report(&self, what: &str, share: f64) {
        let [refused, finished, stopped] =
            [&self.refused, &self.finished, &self.stopped].map(|c| c.load(Ordering::Relaxed));
        println!(
            "{what}: {refused} refused up front, {finished} finished, {stopped} stopped with a typed error"
        );
        let all = refused + finished + stopped;
        assert!(
            finished as f64 >= share * all as f64,
            "{what}: only {finished} of {all} cases finished, fewer than {share} of them"
        );
    }
}

/// Errors a valid scene may still end with: none of them is a panic or a wrong answer. An
/// `InvalidState` (the engine finding its own state broken: overlaps, a missed event) is not
/// among them: from a scene that passed validation it is a bug.
fn acceptable(e: &Error) -> bool {
    matches!(
        e,
        Error::Scene { .. }
            | Error::InfeasiblePacking(_)
            | Error::Collapse { .. }
            | Error::Stall { .. }
            | Error::NoEvents
    )
}

fn out_dir(tag: &str) -> std::path::PathBuf {
    static K: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "gedmd-run-fuzz-{}-{tag}-{}",
        std::process::id(),
        K.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn periodic_and_sheared_scenes_finish_or_fail_cleanly() {
    let tally = Tally::default();
    runner(300, 11)
        .run(&periodic_overrides(), |(o, measure)| {
            let parsed = PeriodicScene::parse(SYSTEM_I, "fuzz", &o).map(|mut s| {
                if !measure {
                    s.measure = None;
                }
                s
            });
            let Some(scene) = tally.admit(parsed, |s| s.validate().and_then(|_| s.check_memory()))
            else {
                return Ok(());
            };
            if verbose() {
                println!("case {o:?}");
            }
            tally.run(&o, "p", move |d| {
                granular_edmd::scenes::periodic::run(&scene, Some(d), &mut |_| {})
                    .map(|s| s.collisions_per_particle.is_finite())
            })
        })
        .unwrap();
    tally.report("periodic / Lees–Edwards", MIN_FINISHED_PERIODIC);
}

#[test]
fn couette_scenes_finish_or_fail_cleanly() {
    let tally = Tally::default();
    runner(300, 12)
        .run(&couette_overrides(), |o| {
            let parsed = CouetteScene::parse(couette::CASE_I, "fuzz", &o);
            let Some(scene) = tally.admit(parsed, |s| s.validate().and_then(|_| s.check_memory()))
            else {
                return Ok(());
            };
            tally.run(&o, "c", move |d| {
                couette::run(&scene, Some(d), &mut |_| {})
                    .map(|out| out.summary.run.time.is_finite())
            })
        })
        .unwrap();
    tally.report("Couette", MIN_FINISHED_COUETTE);
}

/// Velocity arrays a user might hand to `fit`: any size, scale, shift, anisotropy,
/// duplicates, a few wild values.
fn velocity_arrays() -> impl Strategy<Value = Vec<f64>> {
    (
        prop_oneof![Just(0usize), 1usize..50, 2000usize..6000],
        log_uniform(1e-150, 1e150),
        prop_oneof![3 => Just(0.0), 1 => -0.3..0.3f64, 1 => -1e3..1e3f64],
        prop_oneof![Just(1.0), log_uniform(0.01, 100.0)],
        any::<u64>(),
        prop_oneof![Just(None), (0usize..3000, any::<f64>()).prop_map(Some)],
        0u8..4,
    )
        .prop_map(|(m, scale, shift, aniso, seed, wild, shape)| {
            use rand::{RngExt, SeedableRng};
            use rand_distr::{Distribution, StandardNormal};
            let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
            let mut v = Vec::with_capacity(2 * m);
            for k in 0..m {
                let (a, b): (f64, f64) = match shape {
                    // A lattice of a few distinct values.
                    0 => ((k % 3) as f64, (k % 2) as f64),
                    // Uniform in a square: lighter tails than the f1 form.
                    1 => (rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5),
                    // Gaussian, the usual case.
                    _ => (
                        StandardNormal.sample(&mut rng),
                        StandardNormal.sample(&mut rng),
                    ),
                };
                v.push(scale * (a * aniso + shift));
                v.push(scale * b);
            }
            if let Some((i, x)) = wild
                && !v.is_empty()
            {
                let n = v.len();
                v[i % n] = x;
            }
            v
        })
}

#[test]
fn fit_on_generated_velocities_finishes_or_fails_cleanly() {
    use granular_edmd::analysis::{f1_likelihood::LikelihoodOptions, f1_report, goldhirsch_tan};
    let (fitted, refused) = (AtomicUsize::new(0), AtomicUsize::new(0));
    runner(200, 13)
        .run(&velocity_arrays(), |v| {
            let dir = out_dir("f");
            let path = dir.join("v.npy");
            std::fs::create_dir_all(&dir).unwrap();
            granular_edmd::io::npy::write_f64(&path, &[v.len() / 2, 2], &v).unwrap();
            let d = dir.clone();
            let result = guarded("fit", move || {
                let c = granular_edmd::analysis::velocities::velocities_from_npy(&path)?;
                let (report, tables) = f1_report::fit(
                    &c,
                    f1_report::Method::Both,
                    goldhirsch_tan::FitOptions {
                        bootstrap: 2,
                        seed: 1,
                    },
                    &LikelihoodOptions::default(),
                    granular_edmd::analysis::screen::Outliers::Auto,
                )?;
                f1_report::write(&d, &report, tables.as_ref())
            })?;
            let _ = std::fs::remove_dir_all(&dir);
            match result {
                Ok(_) => fitted.fetch_add(1, Ordering::Relaxed),
                Err(e) => {
                    prop_assert!(matches!(e, Error::Input(_)), "{e}");
                    if verbose() {
                        println!("fit refused: {e}");
                    }
                    refused.fetch_add(1, Ordering::Relaxed)
                }
            };
            Ok(())
        })
        .unwrap();
    let (fitted, refused) = (fitted.into_inner(), refused.into_inner());
    println!("fit: {fitted} fitted, {refused} refused with a typed error");
    assert!(
        fitted as f64 >= MIN_FITTED * (fitted + refused) as f64,
        "fit: only {fitted} of {} arrays fitted, fewer than {MIN_FITTED} of them",
        fitted + refused
    );
}
