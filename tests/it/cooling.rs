//! Homogeneous cooling: the temperature falls with the number of collisions as Haff's law
//! says, `T = T0 exp(−(1−e²) C/N)` with the 2D Sonine correction, while the gas is homogeneous.

use crate::common;
use granular_edmd::prelude::*;

/// Least-squares slope of y against x.
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// e = 0.98 in a box of 89 σ keeps the gas homogeneous over the 20 collisions per particle
/// fitted. (At e = 0.9, N = 2000, the box exceeds the shear-instability length: vortices
/// hold part of the kinetic energy, which then decays 1.7% slower per collision than
/// Haff's law — a real effect, measured here at −0.1856 ± 0.0006 against −0.1887.)
#[test]
fn homogeneous_cooling_follows_haffs_law() {
    let (n, nu, e) = (1000, 0.1, 0.98);
    // d ln T / d(C/N) = −ζ/(ω/2) = −(1−e²)(1 + 3a2/16)/(1 − a2/16): no χ, no density.
    let expected = granular_edmd::theory::haff_slope_per_collision(e);
    let mut slopes = vec![];
    for seed in 0..8 {
        let (b, species, particles) = common::gas(n, nu, 1.0, seed, |size| Periodic { size });
        let mut sim: Simulation<_, _> =
            Simulation::new(b, Elastic, &species, &particles, EngineOptions::default()).unwrap();
        sim.run_collisions(10 * n as u64, &mut ()).unwrap(); // melt, elastic
        let mut sim = sim.with_law(ConstantRestitution { e });
        let (mut x, mut y) = (vec![], vec![]);
        let t0 = common::temperature(&sim);
        // Skip the first collision per particle: the Sonine deviation a2 builds up first.
        sim.run_collisions(n as u64 / 2, &mut ()).unwrap();
        for k in 0..=40 {
            x.push((n as u64 / 2 + k * n as u64 / 2) as f64 / n as f64);
            y.push((common::temperature(&sim) / t0).ln());
            sim.run_collisions(n as u64 / 2, &mut ()).unwrap();
        }
        slopes.push(slope(&x, &y));
    }
    let m = slopes.iter().sum::<f64>() / slopes.len() as f64;
    let var = slopes.iter().map(|s| (s - m).powi(2)).sum::<f64>() / (slopes.len() - 1) as f64;
    let se = (var / slopes.len() as f64).sqrt();
    eprintln!("slope {m:.5} ± {se:.5}, Haff–Sonine {expected:.5}");
    assert!(
        (m - expected).abs() < 3.0 * se,
        "slope {m} ± {se}, expected {expected}"
    );
}
