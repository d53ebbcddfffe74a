//! Elastic hard disks in a periodic box: exact energy conservation, no overlaps, the
//! Enskog–Henderson equation of state, and a Maxwellian (flatness 2).

use crate::common;
use granular_edmd::measure::stats::block_average;
use granular_edmd::prelude::*;
use std::f64::consts::PI;

#[test]
fn elastic_periodic_gas_conserves_energy_and_obeys_henderson() {
    let (n, nu) = (1000, 0.3);
    let (b, species, particles) = common::gas(n, nu, 1.0, 3, |size| Periodic { size });
    let mut sim: Simulation<_, _> =
        Simulation::new(b, Elastic, &species, &particles, EngineOptions::default()).unwrap();
    // Melt the random packing: 40 collisions per particle.
    sim.run_collisions(20_000, &mut ()).unwrap();
    let e0 = common::temperature(&sim);
    let (mut z, mut kappa, mut identity) = (vec![], vec![], vec![]);
    let blocks = 200;
    let per_block = 1_000_000 / blocks;
    for _ in 0..blocks {
        let mut virial = Virial::default();
        let t0 = sim.time();
        sim.run_collisions(per_block, &mut virial).unwrap();
        let dt = sim.time() - t0;
        let (t, k) = granular_edmd::scenes::periodic::temperature_and_flatness(&sim);
        // p A = N T + Σ σ J / (2 Δt): Z − 1 is the collisional part over N T.
        z.push(1.0 + virial.sum / (2.0 * dt * n as f64 * t));
        kappa.push(k);
        // Enskog: Z − 1 = (√π/4) σ ω / √T, ω = 2 × collisions / (N Δt).
        let omega = 2.0 * per_block as f64 / (n as f64 * dt);
        identity.push(virial.sum / (2.0 * dt * n as f64 * t) - PI.sqrt() / 4.0 * omega / t.sqrt());
    }
    let e1 = common::temperature(&sim);
    assert!(
        ((e1 - e0) / e0).abs() < 1e-10,
        "energy drift {}",
        (e1 - e0) / e0
    );
    let min_gap = sim.audit(1e-9).unwrap();
    assert!(min_gap > -1e-9, "overlap {min_gap}");

    let z = block_average(&z);
    let henderson = granular_edmd::theory::henderson_z(nu);
    assert!(z.converged);
    assert!(
        (z.mean - henderson).abs() < 3.0 * z.stderr,
        "Z = {} ± {}, Henderson {henderson}",
        z.mean,
        z.stderr
    );
    let id = block_average(&identity);
    assert!(
        id.mean.abs() < 3.0 * id.stderr + 1e-12,
        "Z − 1 − (√π/4)σω/√T = {} ± {}",
        id.mean,
        id.stderr
    );
    let k = block_average(&kappa);
    // (The microcanonical constraint shifts it by O(1/N), far below the error bar.)
    assert!(
        (k.mean - 2.0).abs() < 3.0 * k.stderr,
        "flatness {} ± {}",
        k.mean,
        k.stderr
    );
    eprintln!(
        "Z = {:.5} ± {:.5} (Henderson {henderson:.5}), flatness {:.4} ± {:.4}, identity {:.2e} ± {:.1e}",
        z.mean, z.stderr, k.mean, k.stderr, id.mean, id.stderr
    );
}
