//! The library alone, in twenty lines: a sheared inelastic gas built in code, run, and read.
//!
//! `cargo run --release --example quickstart` (works with `default-features = false` too).

use granular_edmd::prelude::*;

fn main() -> Result<()> {
    // 5000 disks of diameter 1 at area fraction 0.1, sheared at rate 1 by Lees–Edwards images.
    let side = (5000.0 * std::f64::consts::PI / 0.4_f64).sqrt();
    let boundary = LeesEdwards {
        size: [side, side],
        shear_velocity: side,
    };
    let species = [Species {
        diameter: 1.0,
        mass: 1.0,
    }];
    let particles = granular_edmd::init::particles(&boundary, &species, &[5000], 1.0, 1)?;
    let law = ConstantRestitution { e: 0.8 };
    let mut sim: Simulation<_, _> = Simulation::new(
        boundary,
        law,
        &species,
        &particles,
        EngineOptions::default(),
    )?;
    // 50 collisions per particle to the steady state, then 20 more observed.
    sim.run_collisions(50 * 5000 / 2, &mut ())?;
    let mut virial = Virial::default();
    sim.run_collisions(20 * 5000 / 2, &mut virial)?;
    let (t, flatness) = granular_edmd::run::temperature_and_flatness(&sim);
    println!(
        "T = {t:.4} (σγ)², flatness {flatness:.3}, {} collisions observed",
        virial.collisions
    );
    Ok(())
}
