//! Coverage study of the two f1 estimators on samples of known f1: bias (rms relative error of
//! b1(θ), b2(θ)) and the distribution of (estimate − truth)/error per coefficient, against M.
//! `cargo run --release --features examples --example f1_coverage [-- --samples K]`.

use granular_edmd::analysis::f1_form::GtForm;
use granular_edmd::analysis::f1_likelihood::{self as mle, LikelihoodOptions};
use granular_edmd::analysis::goldhirsch_tan::{FitOptions, fit_velocities};
use std::time::Instant;

#[path = "common/args.rs"]
mod args;

/// The known f1 of the study (scaled so that ⟨|c|²⟩ ≈ 1 … 2).
fn cases() -> Vec<(&'static str, GtForm)> {
    let gaussian = |k: [f64; 3]| {
        let det = k[0] * k[2] - k[1] * k[1];
        let (a, b, c) = (k[2] / det, -k[1] / det, k[0] / det);
        let (s, co) = (b / 2.0, (a - c) / 4.0);
        GtForm {
            b2: [(a + c) / 4.0, s.hypot(co), 0.0, 0.0, 0.0, 0.0, 0.0],
            delta: [0.5 * co.atan2(s), 0.0, 0.0, 0.0, 0.0, 0.0],
            ..Default::default()
        }
    };
    vec![
        ("isotropic Gaussian", gaussian([0.5, 0.0, 0.5])),
        ("anisotropic Gaussian", gaussian([0.75, 0.15, 0.35])),
        (
            "GT-like, j ≤ 2",
            GtForm {
                b0: [0.0, 0.1, 0.03, 0.0, 0.0, 0.0, 0.0],
                b1: [0.5, 0.15, 0.05, 0.0, 0.0, 0.0, 0.0],
                b2: [1.0, 0.25, 0.08, 0.0, 0.0, 0.0, 0.0],
                delta: [0.3, -0.2, 0.0, 0.0, 0.0, 0.0],
            },
        ),
        (
            "GT-like, j ≤ 3",
            GtForm {
                b0: [0.0, 0.1, 0.05, 0.03, 0.0, 0.0, 0.0],
                b1: [0.4, 0.2, 0.1, 0.05, 0.0, 0.0, 0.0],
                b2: [1.2, 0.3, 0.1, 0.05, 0.0, 0.0, 0.0],
                delta: [0.1, 0.2, -0.1, 0.0, 0.0, 0.0],
            },
        ),
    ]
    .into_iter()
    .map(|(n, f)| (n, f.normalized().unwrap().canonical()))
    .collect()
}

/// z-scores of the truth's coefficients: `b_i,0` and the `b_i,j`, `δ_j` of the harmonics it
/// has (an absent harmonic's shared-phase amplitude is a magnitude, not Gaussian), skipping
/// coefficients a fit did not estimate (zero error).
fn z_scores(fit: &GtForm, err: &GtForm, truth: &GtForm) -> Vec<f64> {
    let mut z = Vec::new();
    for (f, e, t) in [
        (&fit.b0, &err.b0, &truth.b0),
        (&fit.b1, &err.b1, &truth.b1),
        (&fit.b2, &err.b2, &truth.b2),
    ] {
        for j in 0..=3 {
            if e[j] > 0.0 && (j == 0 || t[j] != 0.0) {
                z.push((f[j] - t[j]) / e[j]);
            }
        }
    }
    for j in 0..3 {
        if err.delta[j] > 0.0 && truth.b2[j + 1] != 0.0 {
            z.push((fit.delta[j] - truth.delta[j]) / err.delta[j]);
        }
    }
    z
}

fn summary(name: &str, rms: &[[f64; 2]], z: &[f64], secs: f64) {
    let n = rms.len() as f64;
    let mean = |k: usize| rms.iter().map(|r| r[k]).sum::<f64>() / n;
    let inside = z.iter().filter(|z| z.abs() < 2.0).count() as f64 / z.len() as f64;
    let z2 = z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64;
    let bias = z.iter().sum::<f64>() / z.len() as f64;
    println!(
        "    {name:<4} rms b1(θ) {:6.2}%  b2(θ) {:6.2}%   |z|<2: {:5.1}% of {:4}   ⟨z²⟩ {:5.2}  ⟨z⟩ {:+5.2}   {:.3} s/fit",
        100.0 * mean(0),
        100.0 * mean(1),
        100.0 * inside,
        z.len(),
        z2,
        bias,
        secs / n
    );
}

fn main() {
    let samples: usize = args::arg("--samples", "20").parse().expect("--samples N");
    for (name, truth) in cases() {
        println!("{name}: {truth:?}");
        for m in [10_000usize, 100_000, 1_000_000] {
            let k = if m >= 1_000_000 {
                samples.div_ceil(3)
            } else {
                samples
            };
            let (mut rm, mut zm, mut tm) = (Vec::new(), Vec::new(), 0.0);
            let (mut rg, mut zg, mut tg) = (Vec::new(), Vec::new(), 0.0);
            for s in 0..k {
                let c = truth.sample(m, 1000 + s as u64).unwrap();
                let t = Instant::now();
                let f = mle::fit(&c, &LikelihoodOptions::default()).unwrap();
                tm += t.elapsed().as_secs_f64();
                let (g, e) = (f.coefficients.form(), f.coefficients.errors());
                rm.push([
                    g.rms_relative_error(&truth, 1),
                    g.rms_relative_error(&truth, 2),
                ]);
                zm.extend(z_scores(&g, &e, &truth));
                let t = Instant::now();
                let boot = if m >= 1_000_000 { 8 } else { 16 };
                let (gt, _) = fit_velocities(
                    &c,
                    FitOptions {
                        bootstrap: boot,
                        seed: s as u64,
                    },
                )
                .unwrap();
                tg += t.elapsed().as_secs_f64();
                let (g, e) = (gt.coefficients.form(), gt.coefficients.errors());
                rg.push([
                    g.rms_relative_error(&truth, 1),
                    g.rms_relative_error(&truth, 2),
                ]);
                zg.extend(z_scores(&g, &e, &truth));
            }
            println!("  M = {m}, {k} samples");
            summary("mle", &rm, &zm, tm);
            summary("gt", &rg, &zg, tg);
        }
    }
}
