//! The library in a few lines: a scene built in code, run with a progress line, its results
//! read with their error bars. `cargo run --release --example quickstart` (also with
//! `default-features = false`).

use granular_edmd::prelude::*;

fn main() -> Result<()> {
    // Goldhirsch & Tan's System I with 5000 disks instead of 200000, at restitution 0.8.
    let mut scene = PeriodicScene::system_i(&[])?;
    scene.system.n_particles = 5000;
    scene.collision.restitution = 0.8;
    let show = |p: Progress| eprint!("\r{} {:.0}%  ", p.phase, 100.0 * p.done / p.total);
    let summary = periodic::run(&scene, None, &mut { show })?;
    let (t, p) = (summary.temperature, summary.pressure);
    println!(
        "\nT = {:.5} ± {:.5}, p = {:.1} ± {:.1}",
        t.mean, t.stderr, p.mean, p.stderr
    );
    println!("{:.2e} collisions/s", summary.run.collisions_per_second);
    Ok(())
}
