//! What checkpoints cost: System I run with and without frequent checkpoints, alternating in
//! one process, and the size of a checkpoint.
//!
//! ```text
//! cargo run --release --features examples --example checkpoint_cost -- [--n 200000] [--every 2] [--repeat 2]
//! ```
//!
//! Each pair runs the same scene (elastic 5, transient 5, sampling 20 collisions per
//! particle, the bundled `[measure]` table) once without checkpoints and once with one every
//! `--every` collisions per particle; the time a checkpoint costs is the difference of the
//! event-loop times over the number written. The default schedule (every 10 wall-clock
//! minutes) then costs that time every 600 s.

use granular_edmd::scenes::periodic::PeriodicScene;

#[path = "common/args.rs"]
mod args;

fn flag(name: &str, default: f64) -> f64 {
    args::arg(name, "").parse().unwrap_or(default)
}

fn main() -> granular_edmd::error::Result<()> {
    let n = flag("--n", 200000.0) as usize;
    let every = flag("--every", 2.0);
    let repeat = flag("--repeat", 2.0) as usize;
    let dir = std::env::temp_dir().join(format!("gedmd-checkpoint-cost-{}", std::process::id()));
    let scene = |checkpoints: bool| {
        let mut o = vec![
            format!("system.n_particles={n}"),
            "run.elastic_collisions_per_particle=5".into(),
            "run.transient_collisions_per_particle=5".into(),
            "run.sampling_collisions_per_particle=20".into(),
            "run.checkpoint_minutes=0".into(),
            "measure.plots=false".into(),
        ];
        if checkpoints {
            o.push(format!("run.checkpoint_every={every}"));
        }
        PeriodicScene::system_i(&o)
    };
    let (plain, with) = (scene(false)?, scene(true)?);
    let (mut ratios, mut per_checkpoint, mut largest) = (Vec::new(), Vec::new(), 0u64);
    for _ in 0..repeat {
        let _ = std::fs::remove_dir_all(&dir);
        let a = granular_edmd::scenes::periodic::run(&plain, Some(&dir), &mut |_| {})?;
        let _ = std::fs::remove_dir_all(&dir);
        let ck = dir.join(granular_edmd::io::checkpoint::FOLDER);
        let mut seen = std::collections::HashSet::new();
        let b = granular_edmd::scenes::periodic::run(&with, Some(&dir), &mut |_| {
            for e in std::fs::read_dir(&ck).into_iter().flatten().flatten() {
                largest = largest.max(e.metadata().map_or(0, |m| m.len()));
                if e.file_name().to_string_lossy().ends_with(".bin") {
                    seen.insert(e.file_name());
                }
            }
        })?;
        let written = seen.len();
        let loop_time = |s: &granular_edmd::scenes::periodic::PeriodicSummary| {
            let p = s.phase_seconds;
            p.elastic + p.transient + p.sampling
        };
        ratios.push(b.run.collisions_per_second / a.run.collisions_per_second);
        per_checkpoint.push((loop_time(&b) - loop_time(&a)) / written as f64);
        println!(
            "without: {:.3e} collisions/s; with one every {every} cpp ({written} written): {:.3e} collisions/s",
            a.run.collisions_per_second, b.run.collisions_per_second
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let t = mean(&per_checkpoint);
    println!(
        "N = {n}: throughput with/without {:.3} (mean of {repeat}); {t:.3} s per checkpoint; \
         largest checkpoint {:.1} MB; at the default 10 minutes: {:.2}% of the run",
        mean(&ratios),
        largest as f64 / 1e6,
        100.0 * t.max(0.0) / 600.0
    );
    Ok(())
}
