//! Probes: a measurement of one's own sees every stretch's end and the end of the run, for
//! every scene kind, and its error ends the run.

use granular_edmd::error::{Error, Result};
use granular_edmd::runner::drive::{Probe, Sample};
use granular_edmd::scenes::periodic::PeriodicScene;

/// Records the progress clock and `Σ |v|²/(2N)` (unit masses) of every sample.
#[derive(Default)]
struct Recorder {
    clock: Vec<f64>,
    temperature: Vec<f64>,
    finished: Vec<bool>,
}

impl Probe for Recorder {
    fn sample(&mut self, s: &Sample) -> Result<()> {
        let n = s.particles.len() as f64;
        let t = s
            .particles
            .iter()
            .map(|p| 0.5 * (p.velocity[0].powi(2) + p.velocity[1].powi(2)))
            .sum::<f64>()
            / n;
        self.clock.push(s.progress.1);
        self.temperature.push(t);
        Ok(())
    }
    fn finish(&mut self, complete: bool) -> Result<()> {
        self.finished.push(complete);
        Ok(())
    }
}

#[test]
fn a_probe_sees_the_samples_the_run_averages() {
    let scene = PeriodicScene::system_i(&[
        "system.n_particles=2000".into(),
        "boundary.kind=periodic".into(),
        "boundary.shear_velocity=0".into(),
        "run.elastic_collisions_per_particle=2".into(),
        "run.transient_collisions_per_particle=3".into(),
        "run.sampling_collisions_per_particle=10".into(),
    ])
    .unwrap();
    let mut rec = Recorder::default();
    let s =
        granular_edmd::scenes::periodic::run_probed(&scene, None, &mut rec, &mut |_| {}).unwrap();
    // One sample per stretch: 2 + 3 in the first phases, then the 10 sampled.
    assert_eq!(rec.clock.len(), 15, "{:?}", rec.clock);
    assert_eq!(rec.finished, [true]);
    assert!(rec.clock.windows(2).all(|w| w[1] > w[0]));
    // The run's own T is the mean over its sampled stretches: the probe's last ten.
    let last = &rec.temperature[rec.temperature.len() - s.samples..];
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    let rel = (mean - s.temperature.mean).abs() / s.temperature.mean;
    assert!(rel < 1e-12, "probe {mean}, run {}", s.temperature.mean);
}

#[test]
fn couette_and_chute_runs_take_probes_and_a_pair_is_both() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/babic_case_i.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let scene = granular_edmd::scenes::couette::CouetteScene::parse(
        &text,
        path,
        &[
            "run.duration=2.0".into(),
            "run.profile_window=[1.0, 2.0]".into(),
        ],
    )
    .unwrap();
    let (mut a, mut b) = (Recorder::default(), Recorder::default());
    let out = granular_edmd::scenes::couette::run_probed(
        &scene,
        None,
        &mut (&mut a, &mut b),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(a.clock.len(), out.series.len());
    assert_eq!(a.clock, b.clock);
    assert_eq!(a.finished, [true]);
    // The series' times are the probe's clock (both in t_r).
    for (row, t) in out.series.iter().zip(&a.clock) {
        assert!((row.time - t).abs() < 1e-9, "{} {t}", row.time);
    }

    let chute = granular_edmd::scenes::chute::ChuteScene::parse(
        granular_edmd::scenes::chute::scene::AZANZA,
        "chute_azanza.toml",
        &[
            "chute.length=20".into(),
            "run.duration=4".into(),
            "run.profile_window=[2, 4]".into(),
            "run.sample_interval=0.1".into(),
        ],
    )
    .unwrap();
    let mut c = Recorder::default();
    let out = granular_edmd::scenes::chute::run_probed(&chute, None, &mut c, &mut |_| {}).unwrap();
    assert_eq!(c.clock.len(), out.series.len());
    for (row, t) in out.series.iter().zip(&c.clock) {
        assert!((row.time - t).abs() < 1e-9, "{} {t}", row.time);
    }
    // Kinetic energy per disk: the probe's and the run's series agree.
    let k = out.series.last().unwrap().kinetic_energy;
    let rel = (c.temperature.last().unwrap() - k).abs() / k;
    assert!(rel < 1e-12, "{rel}");
}

/// Fails at its third sample.
struct Failing(usize);

impl Probe for Failing {
    fn sample(&mut self, _: &Sample) -> Result<()> {
        self.0 += 1;
        if self.0 == 3 {
            return Err(Error::InvalidState("the probe gave up".into()));
        }
        Ok(())
    }
}

#[test]
fn a_probe_error_ends_the_run_with_it() {
    let scene = PeriodicScene::system_i(&["system.n_particles=2000".into()]).unwrap();
    let e = granular_edmd::scenes::periodic::run_probed(&scene, None, &mut Failing(0), &mut |_| {})
        .unwrap_err();
    assert!(e.to_string().contains("the probe gave up"), "{e}");
}
