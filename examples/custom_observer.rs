//! Your own measurement: an observer that sees every collision, here the distribution of
//! impact speeds `g_n = −(v_j − v_i)·k` of a homogeneous cooling gas, beside the built-in
//! virial. For a Maxwellian gas at temperature `T` (unit masses) collisions sample `g_n`
//! with density `∝ g_n exp(−g_n²/4T)`, so `⟨g_n⟩ = √(πT)`; inelastic cooling makes the
//! distribution deviate slightly.
//!
//! `cargo run --release --example custom_observer` (works with `default-features = false`).

use granular_edmd::engine::observer::{CollisionRecord, Observer, Virial};
use granular_edmd::prelude::*;

/// Histogram of normal impact speeds in bins of `width`.
struct ImpactSpeeds {
    width: f64,
    counts: Vec<u64>,
    sum: f64,
}

impl Observer for ImpactSpeeds {
    fn collision(&mut self, c: &CollisionRecord) {
        let [vi, vj] = c.velocities_before;
        let k = c.impulse.normal;
        let g = -((vj[0] - vi[0]) * k[0] + (vj[1] - vi[1]) * k[1]);
        let bin = ((g / self.width) as usize).min(self.counts.len() - 1);
        self.counts[bin] += 1;
        self.sum += g;
    }
}

fn main() -> Result<()> {
    let n = 4000;
    let side = (n as f64 * std::f64::consts::PI / 0.4_f64).sqrt(); // area fraction 0.1
    let boundary = Periodic { size: [side, side] };
    let species = [Species {
        diameter: 1.0,
        mass: 1.0,
    }];
    let particles = granular_edmd::model::init::particles(&boundary, &species, &[n], 1.0, 3)?;
    let law = ConstantRestitution { e: 0.95 };
    let options = EngineOptions::default();
    let mut sim: Simulation<_, _> = Simulation::new(boundary, law, &species, &particles, options)?;
    sim.run_collisions(10 * n as u64 / 2, &mut ())?; // lose the initial condition
    let (t, _) = granular_edmd::scenes::periodic::temperature_and_flatness(&sim);
    let mut speeds = ImpactSpeeds {
        width: 0.25 * t.sqrt(),
        counts: vec![0; 24],
        sum: 0.0,
    };
    let mut virial = Virial::default();
    // Two observers at once: a pair of observers is an observer.
    sim.run_collisions(n as u64 / 2, &mut (&mut speeds, &mut virial))?;
    let (t_end, _) = granular_edmd::scenes::periodic::temperature_and_flatness(&sim);
    let mean = speeds.sum / virial.collisions as f64;
    let t_mid = 0.5 * (t + t_end);
    println!(
        "{} collisions: ⟨g_n⟩ = {mean:.4}, √(πT) = {:.4} at the mean T = {t_mid:.4}",
        virial.collisions,
        (std::f64::consts::PI * t_mid).sqrt()
    );
    for (k, c) in speeds.counts.iter().enumerate() {
        let g = (k as f64 + 0.5) * speeds.width;
        let bar = "#".repeat((200 * c / virial.collisions) as usize);
        println!("{g:6.3} {c:7} {bar}");
    }
    Ok(())
}
