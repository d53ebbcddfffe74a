//! Sweeps through the library, in every build: with the `parallel` feature on a thread pool,
//! without it one task after another; either way each task's summary is the one its scene
//! gives when run alone.

use granular_edmd::runner::sweep::{SweepSpec, sweep};
use granular_edmd::scenes::periodic::{PeriodicScene, SYSTEM_I};

#[test]
fn each_task_of_a_sweep_gives_the_summary_of_its_scene_run_alone() {
    let out = std::env::temp_dir().join(format!("gedmd-sweep-lib-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let overrides: Vec<String> = [
        "system.n_particles=400",
        "run.elastic_collisions_per_particle=2",
        "run.transient_collisions_per_particle=4",
        "run.sampling_collisions_per_particle=4",
        "measure.plots=false",
    ]
    .map(String::from)
    .to_vec();
    let spec = SweepSpec {
        scene_text: SYSTEM_I.to_string(),
        source_name: "<bundled system_i.toml>".into(),
        overrides: overrides.clone(),
        params: vec![(
            "collision.restitution".into(),
            vec!["0.5".into(), "0.9".into()],
        )],
        seeds: None,
        task_index: None,
        task_count: None,
        jobs: 2,
        resume: false,
    };
    let outcome = sweep::<PeriodicScene>(&spec, &out, &|_, _| {}).unwrap();
    assert!(outcome.failed.is_empty() && outcome.missing.is_empty());
    assert_eq!(outcome.runs.len(), 2);
    for (run, e) in outcome.runs.iter().zip(["0.5", "0.9"]) {
        let mut alone = overrides.clone();
        alone.push(format!("collision.restitution={e}"));
        let scene = PeriodicScene::system_i(&alone).unwrap();
        let summary = granular_edmd::scenes::periodic::run(&scene, None, &mut |_| {}).unwrap();
        assert_eq!(run.summary.temperature, summary.temperature, "e = {e}");
        assert_eq!(run.summary.collisions, summary.collisions, "e = {e}");
    }
    // The two restitutions give clearly different gases (the tasks are not one run twice).
    let [a, b] = [0, 1].map(|k| outcome.runs[k].summary.temperature.mean);
    assert!(a < 0.8 * b, "T(e = 0.5) = {a}, T(e = 0.9) = {b}");
    std::fs::remove_dir_all(&out).ok();
}
