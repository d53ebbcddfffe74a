//! Wall time of the Goldhirsch–Tan fit on 10⁶ velocities (an anisotropic Gaussian sample),
//! without and with the bootstrap: `cargo run --release --features examples --example fit_speed`.

use granular_edmd::analysis::goldhirsch_tan::{FitOptions, fit_velocities};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::time::Instant;

fn main() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    let c: Vec<[f64; 2]> = (0..1_000_000)
        .map(|_| {
            let (a, b): (f64, f64) = (
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
            );
            [0.35 * a, 0.1 * a + 0.25 * b]
        })
        .collect();
    for bootstrap in [0, 16] {
        let t = Instant::now();
        let (fit, _) = fit_velocities(&c, FitOptions { bootstrap, seed: 2 }).unwrap();
        println!(
            "10⁶ velocities, bootstrap {bootstrap}: {:.2} s (b2,0 = {:.3} ± {:.3})",
            t.elapsed().as_secs_f64(),
            fit.coefficients.b2[0],
            fit.coefficients.b2_err[0]
        );
    }
}
