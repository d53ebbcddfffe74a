//! The maximum-likelihood f1 fit on samples of known f1: recovery, coverage of its error
//! bars, their agreement with a bootstrap, the moment property, windows, the shared-phase
//! and goodness-of-fit tests, scale equivariance, bad inputs.

use granular_edmd::analysis::f1_form::GtForm;
use granular_edmd::analysis::f1_likelihood::{LikelihoodFit, LikelihoodOptions, fit};
use rand::{RngExt, SeedableRng};
use std::f64::consts::PI;

/// Goldhirsch–Tan-like f1 with two shared-phase harmonics and b1 ≠ 0.
fn gt_like() -> GtForm {
    GtForm {
        b0: [0.0, 0.1, 0.03, 0.0, 0.0, 0.0, 0.0],
        b1: [0.5, 0.15, 0.05, 0.0, 0.0, 0.0, 0.0],
        b2: [1.0, 0.25, 0.08, 0.0, 0.0, 0.0, 0.0],
        delta: [0.3, -0.2, 0.0, 0.0, 0.0, 0.0],
    }
    .normalized()
    .unwrap()
}

/// z-scores of the truth's coefficients (b_i,0 and the harmonics it has, with their phases).
fn z_scores(f: &LikelihoodFit, truth: &GtForm) -> Vec<f64> {
    let (g, e) = (f.coefficients.form(), f.coefficients.errors());
    let mut z = Vec::new();
    for i in 0..3 {
        let (gf, ef, tf) = match i {
            0 => (&g.b0, &e.b0, &truth.b0),
            1 => (&g.b1, &e.b1, &truth.b1),
            _ => (&g.b2, &e.b2, &truth.b2),
        };
        for j in 0..7 {
            if j == 0 || tf[j] != 0.0 {
                z.push((gf[j] - tf[j]) / ef[j]);
            }
        }
    }
    for j in 0..6 {
        if truth.b2[j + 1] != 0.0 {
            z.push((g.delta[j] - truth.delta[j]) / e.delta[j]);
        }
    }
    z
}

#[test]
fn a_known_gt_like_f1_is_recovered_from_a_million_velocities() {
    let truth = gt_like();
    let c = truth.sample(1_000_000, 11).unwrap();
    let f = fit(&c, &LikelihoodOptions::default()).unwrap();
    assert_eq!(f.harmonics, 2, "BIC picks the truth's J: {:?}", f.selection);
    let g = f.coefficients.form();
    // Targets of the issue (the Fisher errors predict ≈ 1% and ≈ 3% here).
    let (r1, r2) = (
        g.rms_relative_error(&truth, 1),
        g.rms_relative_error(&truth, 2),
    );
    assert!(r2 < 0.02 && r1 < 0.06, "rms b1 {r1}, b2 {r2}");
    for z in z_scores(&f, &truth) {
        assert!(z.abs() < 4.0, "z = {z}: {f:?}");
    }
    // Fitted over all speeds, the model's stress is the data's (moment property).
    assert!(f.stress_mismatch < 1e-12, "{}", f.stress_mismatch);
    assert!(f.goodness_of_fit.p_value > 1e-3, "{:?}", f.goodness_of_fit);
    assert!(
        f.shared_phase_test.p_value > 1e-3,
        "{:?}",
        f.shared_phase_test
    );
    assert!(
        (f.misspecification - 1.0).abs() < 0.05,
        "{}",
        f.misspecification
    );
    assert!(f.newton_iterations <= 20);
}

/// 30 independent samples of each of three known f1 at M = 2·10⁴, J fixed at the truth's:
/// ≈ 8 z-scores per sample, some 700 in all (n_eff ≳ 500): the fraction with |z| < 2 is
/// 0.9545 ± 0.009 and ⟨z²⟩ = 1 ± 0.06 if the errors mean what they say; the bounds are 4σ.
#[test]
fn error_bars_cover_as_they_should() {
    let iso = GtForm {
        b2: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ..Default::default()
    }
    .normalized()
    .unwrap();
    let aniso = GtForm {
        b2: [1.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0],
        delta: [0.4, 0.0, 0.0, 0.0, 0.0, 0.0],
        ..Default::default()
    }
    .normalized()
    .unwrap();
    let j3 = GtForm {
        b0: [0.0, 0.1, 0.05, 0.03, 0.0, 0.0, 0.0],
        b1: [0.4, 0.2, 0.1, 0.05, 0.0, 0.0, 0.0],
        b2: [1.2, 0.3, 0.1, 0.05, 0.0, 0.0, 0.0],
        delta: [0.1, 0.2, -0.1, 0.0, 0.0, 0.0],
    }
    .normalized()
    .unwrap();
    let mut z = Vec::new();
    for (truth, j) in [(iso, 0), (aniso, 1), (j3, 3)] {
        for s in 0..30 {
            let c = truth.sample(20_000, 100 + s).unwrap();
            let options = LikelihoodOptions {
                harmonics: Some(j),
                ..Default::default()
            };
            z.extend(z_scores(&fit(&c, &options).unwrap(), &truth));
        }
    }
    let inside = z.iter().filter(|z| z.abs() < 2.0).count() as f64 / z.len() as f64;
    let z2 = z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64;
    assert!(z.len() > 600);
    assert!((0.917..=0.992).contains(&inside), "|z| < 2 in {inside}");
    assert!((0.75..=1.25).contains(&z2), "⟨z²⟩ = {z2}");
}

/// The reported (sandwich) errors against 40 bootstrap replicates at M = 10⁵: each
/// bootstrap standard deviation carries a relative error of 1/√78 ≈ 11%, so each ratio must
/// lie within ±40% (3.6σ) and their mean within ±12% (≈ 4σ over 14 coefficients).
#[test]
fn errors_agree_with_a_bootstrap() {
    let truth = gt_like();
    let c = truth.sample(100_000, 21).unwrap();
    let options = LikelihoodOptions {
        harmonics: Some(2),
        ..Default::default()
    };
    let f = fit(&c, &options).unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(22);
    let reps: Vec<LikelihoodFit> = (0..40)
        .map(|_| {
            let s: Vec<[f64; 2]> = (0..c.len())
                .map(|_| c[rng.random_range(0..c.len())])
                .collect();
            fit(&s, &options).unwrap()
        })
        .collect();
    let mut ratios = Vec::new();
    for i in 0..3 {
        for (k, side) in [(0usize, 0usize), (1, 0), (1, 1), (2, 0), (2, 1)] {
            if i == 0 && k == 0 {
                continue;
            }
            let get = |g: &LikelihoodFit| {
                let b = &g.free[i];
                if side == 0 { b.cos[k] } else { b.sin[k] }
            };
            let err = if side == 0 {
                f.free[i].cos_err[k]
            } else {
                f.free[i].sin_err[k]
            };
            let m = reps.iter().map(get).sum::<f64>() / 40.0;
            let sd = (reps.iter().map(|g| (get(g) - m).powi(2)).sum::<f64>() / 39.0).sqrt();
            ratios.push(sd / err);
        }
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    assert!(ratios.iter().all(|r| (0.6..=1.4).contains(r)), "{ratios:?}");
    assert!(
        (0.88..=1.12).contains(&mean),
        "mean ratio {mean}: {ratios:?}"
    );
}

#[test]
fn a_speed_window_gives_the_truncated_likelihood() {
    let truth = gt_like();
    let c = truth.sample(300_000, 31).unwrap();
    let options = LikelihoodOptions {
        harmonics: Some(2),
        speed_window: [0.2, 1.5],
    };
    let f = fit(&c, &options).unwrap();
    let inside = c
        .iter()
        .filter(|v| (0.2..=1.5).contains(&v[0].hypot(v[1])))
        .count();
    assert_eq!(f.particles, inside);
    // The f1 restricted to the window has the same b1, b2 and harmonics.
    let z = z_scores(&f, &truth);
    for z in &z[1..] {
        assert!(z.abs() < 4.0, "z = {z}: {f:?}");
    }
    // b0,0 normalizes f over the window: ∫_window f v dv dθ = 1.
    let g = f.coefficients.form();
    let (n, k) = (256, 400);
    let mut total = 0.0;
    for a in 0..n {
        let t = 2.0 * PI * (a as f64 + 0.5) / n as f64;
        for b in 0..k {
            let v = 0.2 + 1.3 * (b as f64 + 0.5) / k as f64;
            total +=
                (-g.minus_ln_density(v, t)).exp() * v * (2.0 * PI / n as f64) * (1.3 / k as f64);
        }
    }
    assert!((total - 1.0).abs() < 1e-4, "{total}");
}

#[test]
fn the_tests_detect_a_wrong_form_and_unshared_phases() {
    // f ∝ exp(−v⁴): −ln f is not quadratic in v. v⁴ = z²/2 with z standard normal.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(41);
    let c: Vec<[f64; 2]> = (0..100_000)
        .map(|_| {
            let z: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
            let v = (0.5 * z * z).powf(0.25);
            let t: f64 = rng.random_range(0.0..2.0 * PI);
            [v * t.cos(), v * t.sin()]
        })
        .collect();
    let f = fit(&c, &LikelihoodOptions::default()).unwrap();
    assert!(f.goodness_of_fit.p_value < 1e-6, "{:?}", f.goodness_of_fit);
    // b2's harmonic along sin 2θ, b1's along cos 2θ: the phases are not shared.
    let b1 = |t: f64| 0.3 + 0.3 * (2.0 * t).cos();
    let b2 = |t: f64| 1.0 + 0.3 * (2.0 * t).sin();
    let a = 0.35;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(43);
    let mut c = Vec::new();
    while c.len() < 200_000 {
        let t: f64 = rng.random_range(0.0..2.0 * PI);
        let x: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
        let v = (-x.ln() / a).sqrt();
        // Ratio to the proposal v e^{−a v²}: ≤ exp(b1²/(4(b2 − a))) ≤ e^{0.1} where b1 < 0
        // (never here: b1 ≥ 0), so ≤ 1.
        let ratio = (-b1(t) * v - (b2(t) - a) * v * v).exp();
        assert!(ratio <= 1.0);
        if rng.random_range(0.0..1.0) < ratio {
            c.push([v * t.cos(), v * t.sin()]);
        }
    }
    let f = fit(&c, &LikelihoodOptions::default()).unwrap();
    assert!(
        f.shared_phase_test.p_value < 1e-6,
        "{:?}",
        f.shared_phase_test
    );
    assert!(f.goodness_of_fit.p_value > 1e-3, "{:?}", f.goodness_of_fit);
}

#[test]
fn the_fit_is_scale_equivariant_over_many_decades() {
    let c = gt_like().sample(20_000, 51).unwrap();
    let options = LikelihoodOptions {
        harmonics: Some(2),
        ..Default::default()
    };
    let f = fit(&c, &options).unwrap().coefficients;
    for s in [1e-150, 1e-8, 1e8, 1e150] {
        let cs: Vec<[f64; 2]> = c.iter().map(|v| [v[0] * s, v[1] * s]).collect();
        let g = fit(&cs, &options).unwrap().coefficients;
        for j in 0..7 {
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
            assert!(
                rel(g.b2[j] * s * s, f.b2[j]) < 1e-8 || f.b2[j] == 0.0,
                "s {s} b2,{j}"
            );
            assert!(
                rel(g.b1[j] * s, f.b1[j]) < 1e-8 || f.b1[j] == 0.0,
                "s {s} b1,{j}"
            );
        }
        assert!((g.b0[0] - 2.0 * s.ln() - f.b0[0]).abs() < 1e-8);
    }
}

#[test]
fn bad_inputs_are_clear_errors() {
    let o = LikelihoodOptions::default();
    let e = |c: &[[f64; 2]], o: &LikelihoodOptions| fit(c, o).unwrap_err().to_string();
    // Two temperatures 16 apart: the tail is heavier than exp(−b2 v²) allows.
    let hot = GtForm {
        b2: [0.25, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ..Default::default()
    };
    let cold = GtForm {
        b2: [4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ..Default::default()
    };
    let mut mix = hot.sample(20_000, 62).unwrap();
    mix.extend(cold.sample(80_000, 63).unwrap());
    let m = e(&mix, &o);
    assert!(m.contains("boundary") || m.contains("no maximum"), "{m}");
    assert!(e(&[[1.0, 0.0]], &o).contains("1 velocities"));
    let mut c = gt_like().sample(5000, 61).unwrap();
    c[7] = [f64::NAN, 1.0];
    assert!(e(&c, &o).contains("velocity 7"));
    c[7] = [0.0, 0.0];
    let line: Vec<[f64; 2]> = c.iter().map(|v| [v[0], 0.0]).collect();
    assert!(e(&line, &o).contains("line"), "{}", e(&line, &o));
    let window = LikelihoodOptions {
        speed_window: [2.0, 1.0],
        ..o
    };
    assert!(e(&c, &window).contains("speed window"));
    let too_many = LikelihoodOptions {
        harmonics: Some(7),
        ..o
    };
    assert!(e(&c, &too_many).contains("at most 6"));
    let empty_window = LikelihoodOptions {
        speed_window: [100.0, 200.0],
        ..o
    };
    assert!(e(&c, &empty_window).contains("0 velocities in the speed window"));
}

#[test]
fn the_report_refuses_bad_options_and_keeps_the_estimator_that_works() {
    use granular_edmd::analysis::f1_report::{Method, fit as report};
    use granular_edmd::analysis::goldhirsch_tan::FitOptions;
    let c = gt_like().sample(20_000, 64).unwrap();
    let gt = |bootstrap| FitOptions { bootstrap, seed: 1 };
    let o = LikelihoodOptions::default();
    let auto = granular_edmd::analysis::screen::Outliers::Auto;
    let bad = |m, g, l: &LikelihoodOptions| report(&c, m, g, l, auto).unwrap_err().to_string();
    // An option one estimator cannot take is the user's error, even under `both`.
    assert!(bad(Method::Both, gt(1), &o).contains("--bootstrap 1"));
    let j7 = LikelihoodOptions {
        harmonics: Some(7),
        ..o
    };
    assert!(bad(Method::Both, gt(4), &j7).contains("--harmonics 7"));
    // The likelihood fit alone ignores the bootstrap option.
    assert!(report(&c, Method::Mle, gt(0), &o, auto).is_ok());
    // A speed window no velocity falls in: the likelihood fit fails, GT's result stands.
    let empty = LikelihoodOptions {
        speed_window: [100.0, 200.0],
        ..o
    };
    let (r, _) = report(&c, Method::Both, gt(4), &empty, auto).unwrap();
    assert!(r.gt.is_some() && r.mle.is_none());
    assert!(
        r.warnings[0].contains("likelihood fit failed"),
        "{:?}",
        r.warnings
    );
    assert_eq!(r.lead, "gt");
}
