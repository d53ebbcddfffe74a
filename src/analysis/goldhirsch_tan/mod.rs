//! Goldhirsch & Tan's cumulative-distribution fit of the single-particle velocity
//! distribution `f1 = exp(−b0 − b1 v − b2 v²)` with Fourier harmonics (`docs/physics.md` §5).
//!
//! Velocities are scaled by `v_s = √⟨|c|²⟩` for the numerics; every coefficient is reported
//! in the units of the input (`b0` carries the normalization `∫ f d²c = 1`).

mod checks;
mod cumulative;
mod first_fit;
mod model;
mod output;
mod second_fit;

pub use model::{
    ANGLE_NODES, Fit, FitOptions, HARMONICS, NOISE_FACTOR, PSI_TERMS, SECOND_FIT_RANGE,
    SPEED_NODES, Tables,
};
pub use output::{generalized_gaussian, plots, twice_fitted, write};

use super::f1_form::{Coefficients, GtForm};
use crate::error::{Error, Result};
use crate::model::geometry::Vec2;
use cumulative::Cumulative;
use rand::RngExt;
use std::f64::consts::PI;

/// The fit of fluctuating velocities `c` (already relative to their local mean).
pub fn fit_velocities(c: &[Vec2], options: FitOptions) -> Result<(Fit, Tables)> {
    if options.bootstrap == 1 {
        return Err(Error::Input(
            "1 bootstrap replicate: the uncertainties need at least 2 (16 by default; 0 for \
             the coefficients alone)"
                .into(),
        ));
    }
    super::velocities::check(c, super::velocities::MIN_PARTICLES)?;
    let (mut fit0, tables) = fit_once(c)?;
    // One seed per replicate, drawn from the fit's seed: the replicates are the same however
    // many threads fit them (feature `parallel`: all cores).
    let mut rng = crate::model::init::rng(options.seed);
    let seeds: Vec<u64> = (0..options.bootstrap).map(|_| rng.random()).collect();
    let replicate = |seed: &u64| {
        let mut rng = crate::model::init::rng(*seed);
        let sample: Vec<Vec2> = (0..c.len())
            .map(|_| c[rng.random_range(0..c.len())])
            .collect();
        fit_once(&sample).ok().map(|(f, _)| align(f, &fit0))
    };
    #[cfg(feature = "parallel")]
    let reps: Vec<Fit> = {
        use rayon::prelude::*;
        seeds.par_iter().filter_map(replicate).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let reps: Vec<Fit> = seeds.iter().filter_map(replicate).collect();
    // The spread over replicates; without a bootstrap the errors are unknown (NaN).
    let error = |get: &dyn Fn(&Coefficients) -> f64| {
        if reps.len() < 2 {
            return f64::NAN;
        }
        // Relative to the largest replicate, so that no magnitude overflows.
        let top = reps
            .iter()
            .map(|f| get(&f.coefficients).abs())
            .fold(0.0, f64::max);
        if top == 0.0 {
            return 0.0;
        }
        let m = reps.iter().map(|f| get(&f.coefficients) / top).sum::<f64>() / reps.len() as f64;
        let var = reps
            .iter()
            .map(|f| (get(&f.coefficients) / top - m).powi(2))
            .sum::<f64>()
            / (reps.len() - 1) as f64;
        top * var.sqrt()
    };
    let errors = |coef: fn(&Coefficients) -> &[f64; 7]| -> [f64; 7] {
        std::array::from_fn(|k| error(&|f| coef(f)[k]))
    };
    let k = &mut fit0.coefficients;
    (k.b0_err, k.b1_err, k.b2_err) = (errors(|f| &f.b0), errors(|f| &f.b1), errors(|f| &f.b2));
    k.delta_err = std::array::from_fn(|j| error(&|f| f.delta[j]));
    Ok((fit0, tables))
}

/// Expresses a replicate's harmonics in the reference's phase convention, so that bootstrap
/// spreads are not inflated by equivalent representations: `b sin 2j(θ + δ)` equals
/// `(−1)^k b sin 2j(θ + δ + kπ/2j)`.
fn align(mut f: Fit, reference: &Fit) -> Fit {
    let c = &mut f.coefficients;
    for j in 0..HARMONICS {
        let step = PI / (2.0 * (j + 1) as f64);
        let k = ((reference.coefficients.delta[j] - c.delta[j]) / step).round();
        c.delta[j] += k * step;
        if (k as i64).rem_euclid(2) == 1 {
            c.b0[j + 1] = -c.b0[j + 1];
            c.b1[j + 1] = -c.b1[j + 1];
            c.b2[j + 1] = -c.b2[j + 1];
        }
    }
    f
}

fn fit_once(c: &[Vec2]) -> Result<(Fit, Tables)> {
    let m = c.len() as f64;
    let vs = super::velocities::scale(c);
    let cum = Cumulative::count(c, vs);
    let (once, psi_residual) = first_fit::once_fitted(&cum, m)?;
    let (u_lo, u_hi) = cum.fit_range;
    let angles = &cum.grid_t[..ANGLE_NODES];
    let b_theta = second_fit::b_theta(&once, angles, u_lo, u_hi)?;
    let (coef, deltas) = second_fit::harmonics(&b_theta, angles);
    let scaled = GtForm {
        b0: coef[0],
        b1: coef[1],
        b2: coef[2],
        delta: deltas,
    };
    // Back to input units: f(c) = f̃(c/v_s)/v_s².
    let form = scaled.scaled(vs);

    let data = checks::data_stress(c);
    let u_top = cum.grid_u[SPEED_NODES - 1];
    let stress_once = checks::model_stress(&|u, t| once.density(u, t), u_top, vs);
    let twice = |u: f64, t: f64| (-scaled.minus_ln_density(u, t)).exp();
    let stress_twice = checks::model_stress(&twice, 3.0 * u_top, vs);
    let k = data.map(|x| x / (vs * vs));
    let temp = 0.5 * (k[0] + k[2]);
    let us: Vec<f64> = (0..40)
        .map(|i| u_lo + (u_hi - u_lo) * i as f64 / 39.0)
        .collect();
    let f_once = |u: f64, t: f64| once.density(u, t);
    let rms_gauss = checks::rms_ln(&f_once, &|u, t| checks::gaussian(k, u, t), &us, angles);
    let rms_maxwell = checks::rms_ln(
        &f_once,
        &|u, _| (-(u * u) / (2.0 * temp)).exp() / (2.0 * PI * temp),
        &us,
        angles,
    );

    let (k_n, l_n) = (SPEED_NODES, ANGLE_NODES);
    let grid_t = &cum.grid_t;
    let grid_u = &cum.grid_u;
    let tables = Tables {
        speeds: grid_u.clone(),
        angles: grid_t.clone(),
        h: cum.h.clone(),
        phi: (0..k_n)
            .map(|k| [cum.phi[k], once.phi(grid_u[k])])
            .collect(),
        psi: (0..k_n * (l_n + 1))
            .map(|i| {
                [
                    cum.psi[i],
                    once.psi(grid_t[i % (l_n + 1)], grid_u[i / (l_n + 1)]),
                ]
            })
            .collect(),
        f_once: (0..k_n * l_n)
            .map(|i| once.density(grid_u[i / l_n], grid_t[i % l_n]))
            .collect(),
        b_theta: b_theta
            .iter()
            .zip(angles)
            .map(|(b, &t)| std::array::from_fn(|i| [b[i], scaled.b(i, t)]))
            .collect(),
    };
    let fit = Fit {
        particles: c.len(),
        velocity_scale: vs,
        coefficients: Coefficients::new(
            &form,
            &GtForm {
                b0: [f64::NAN; 7],
                b1: [f64::NAN; 7],
                b2: [f64::NAN; 7],
                delta: [f64::NAN; HARMONICS],
            },
        ),
        psi_phases: once.phases,
        psi_terms: once.terms(),
        first_fit_basis: once.basis_sizes(),
        psi_residual,
        stress_data: data,
        stress_once_fitted: stress_once,
        stress_twice_fitted: stress_twice,
        rms_ln_once_minus_gaussian: rms_gauss,
        rms_ln_once_minus_maxwellian: rms_maxwell,
        speed_range: [u_lo * vs, u_hi * vs],
    };
    Ok((fit, tables))
}

#[cfg(all(test, feature = "parallel"))]
mod tests {
    use super::*;

    #[test]
    fn the_bootstrap_does_not_depend_on_the_thread_count() {
        let truth = GtForm {
            b2: [1.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
            delta: [0.3, 0.0, 0.0, 0.0, 0.0, 0.0],
            ..Default::default()
        };
        let c = truth.sample(20_000, 1).unwrap();
        let options = FitOptions {
            bootstrap: 6,
            seed: 9,
        };
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| fit_velocities(&c, options).unwrap().0.coefficients)
        };
        assert_eq!(on(1), on(2));
    }
}
