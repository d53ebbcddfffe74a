//! The Goldhirsch–Tan fit on samples from known distributions: an isotropic Maxwellian, an
//! anisotropic Gaussian, and an f1 with harmonics; the cumulative tables; bad inputs.

use granular_edmd::analysis::goldhirsch_tan::{FitOptions, HARMONICS, fit_velocities};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;

fn gaussian(m: usize, k: [[f64; 2]; 2], seed: u64) -> Vec<[f64; 2]> {
    // Cholesky of the covariance.
    let l00 = k[0][0].sqrt();
    let l10 = k[1][0] / l00;
    let l11 = (k[1][1] - l10 * l10).sqrt();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..m)
        .map(|_| {
            let (a, b): (f64, f64) = (
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
            );
            [l00 * a, l10 * a + l11 * b]
        })
        .collect()
}

/// Error scale of b_i(θ): the coefficients' errors added in quadrature.
fn b_err(e: &[f64; 7]) -> f64 {
    e.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// b_i(θ) from a fit's coefficients.
fn b_of(c: &[f64; 7], delta: &[f64; HARMONICS], t: f64) -> f64 {
    c[0] + (1..=HARMONICS)
        .map(|j| c[j] * (2.0 * j as f64 * (t + delta[j - 1])).sin())
        .sum::<f64>()
}

#[test]
fn isotropic_maxwellian_gives_2t_b2_equal_one_and_no_harmonics() {
    let t = 0.5;
    let c = gaussian(200_000, [[t, 0.0], [0.0, t]], 1);
    let (fit, tables) = fit_velocities(
        &c,
        FitOptions {
            bootstrap: 12,
            seed: 2,
        },
    )
    .unwrap();
    let z = |v: f64, e: f64| v / e;
    assert!(
        z(
            2.0 * t * fit.coefficients.b2[0] - 1.0,
            2.0 * t * fit.coefficients.b2_err[0]
        )
        .abs()
            < 3.0,
        "2T b2,0 = {} ± {}",
        2.0 * t * fit.coefficients.b2[0],
        2.0 * t * fit.coefficients.b2_err[0]
    );
    assert!(
        z(fit.coefficients.b1[0], fit.coefficients.b1_err[0]).abs() < 3.0,
        "b1,0 = {} ± {}",
        fit.coefficients.b1[0],
        fit.coefficients.b1_err[0]
    );
    assert!(
        ((fit.coefficients.b0[0] - (2.0 * PI * t).ln()) / fit.coefficients.b0_err[0]).abs() < 3.0,
        "b0,0 = {} ± {}",
        fit.coefficients.b0[0],
        fit.coefficients.b0_err[0]
    );
    for j in 1..=HARMONICS {
        for (name, b, e) in [
            ("b0", fit.coefficients.b0, fit.coefficients.b0_err),
            ("b1", fit.coefficients.b1, fit.coefficients.b1_err),
            ("b2", fit.coefficients.b2, fit.coefficients.b2_err),
        ] {
            assert!(
                b[j].abs() < 3.0 * e[j] + 1e-3,
                "{name},{j} = {} ± {}",
                b[j],
                e[j]
            );
        }
    }
    // Cumulative tables: ψ is periodic with zero mean; h counts exactly.
    let (k, l) = (tables.speeds.len(), tables.angles.len());
    for kk in 0..k {
        let row = &tables.psi[kk * l..(kk + 1) * l];
        assert!((row[0][0] - row[l - 1][0]).abs() < 1e-12);
        let mean: f64 = (0..l - 1)
            .map(|i| 0.5 * (row[i][0] + row[i + 1][0]))
            .sum::<f64>()
            / (l - 1) as f64;
        assert!(mean.abs() < 1e-12);
    }
    let u_max = tables.speeds[k - 1];
    let below = c
        .iter()
        .filter(|v| (v[0] * v[0] + v[1] * v[1]).sqrt() / fit.velocity_scale < u_max)
        .count();
    assert!((tables.h[k * l - 1] - below as f64 / c.len() as f64).abs() < 1e-12);
    // Every particle is below some speed: the fraction at the last node is within 0.1% of 1.
    assert!((1.0 - tables.h[k * l - 1]) < 2e-3);
    // Stress checks: from f* (integrated up to the last speed node, the 99.9% quantile)
    // within 1% of the data's over the same speeds (the tail beyond holds ~0.8% of ⟨v²⟩).
    let inside: Vec<[f64; 2]> = c
        .iter()
        .copied()
        .filter(|v| (v[0] * v[0] + v[1] * v[1]).sqrt() / fit.velocity_scale < u_max)
        .collect();
    let data = [
        inside.iter().map(|v| v[0] * v[0]).sum::<f64>() / c.len() as f64,
        0.0,
        inside.iter().map(|v| v[1] * v[1]).sum::<f64>() / c.len() as f64,
    ];
    for a in [0, 2] {
        let rel = fit.stress_once_fitted[a] / data[a] - 1.0;
        assert!(rel.abs() < 0.01, "stress {a}: {rel}");
    }
}

/// The angular structure: b(θ) within 3σ at every angle, σ the coefficients' bootstrap
/// errors in quadrature.
#[test]
fn anisotropic_gaussian_gives_the_b2_of_its_covariance() {
    let k = [[1.5, 0.3], [0.3, 0.7]];
    let c = gaussian(300_000, k, 3);
    let (fit, _) = fit_velocities(
        &c,
        FitOptions {
            bootstrap: 12,
            seed: 4,
        },
    )
    .unwrap();
    let det = k[0][0] * k[1][1] - k[0][1] * k[0][1];
    let (ia, ib, ic) = (k[1][1] / det, -k[0][1] / det, k[0][0] / det);
    // b2(θ) = ½ u·K⁻¹·u for a Gaussian.
    let exact = |t: f64| {
        0.5 * (ia * t.cos() * t.cos() + 2.0 * ib * t.cos() * t.sin() + ic * t.sin() * t.sin())
    };
    let (e1, e2) = (
        b_err(&fit.coefficients.b1_err),
        b_err(&fit.coefficients.b2_err),
    );
    for i in 0..32 {
        let t = PI * i as f64 / 32.0;
        let got = b_of(&fit.coefficients.b2, &fit.coefficients.delta, t);
        let b1 = b_of(&fit.coefficients.b1, &fit.coefficients.delta, t);
        assert!(
            (got - exact(t)).abs() < 3.0 * e2,
            "θ = {t}: b2 = {got}, exact {} (error {e2})",
            exact(t)
        );
        assert!(b1.abs() < 3.0 * e1, "θ = {t}: b1 = {b1} (error {e1})");
    }
}

#[test]
fn known_f1_isotropic_parts_are_recovered() {
    let (fit, _, _) = known_f1_fit();
    assert!(
        ((fit.coefficients.b1[0] - 0.4) / fit.coefficients.b1_err[0]).abs() < 3.0,
        "b1,0 = {} ± {}",
        fit.coefficients.b1[0],
        fit.coefficients.b1_err[0]
    );
    assert!(
        ((fit.coefficients.b2[0] - 1.0) / fit.coefficients.b2_err[0]).abs() < 3.0,
        "b2,0 = {} ± {}",
        fit.coefficients.b2[0],
        fit.coefficients.b2_err[0]
    );
}

/// As for the anisotropic Gaussian. (This f1 breaks Goldhirsch–Tan's single-phase ψ*: its
/// angular factor exp(−κ sin 2(θ+δ)) has cos 4(θ+δ) terms; the fit still lands within errors.)
#[test]
fn known_f1_harmonics_are_recovered() {
    let (fit, b1, b2) = known_f1_fit();
    for i in 0..16 {
        let t = PI * i as f64 / 16.0;
        let (g1, g2) = (
            b_of(&fit.coefficients.b1, &fit.coefficients.delta, t),
            b_of(&fit.coefficients.b2, &fit.coefficients.delta, t),
        );
        let (e1, e2) = (
            b_err(&fit.coefficients.b1_err),
            b_err(&fit.coefficients.b2_err),
        );
        assert!(
            (g1 - b1(t)).abs() < 3.0 * e1,
            "θ {t}: b1 {g1} vs {} (error {e1})",
            b1(t)
        );
        assert!(
            (g2 - b2(t)).abs() < 3.0 * e2,
            "θ {t}: b2 {g2} vs {} (error {e2})",
            b2(t)
        );
    }
}

type Angular = fn(f64) -> f64;

fn known_f1_fit() -> (
    granular_edmd::analysis::goldhirsch_tan::Fit,
    Angular,
    Angular,
) {
    // f1 ∝ exp(−b1(θ) v − b2(θ) v²) with b1 = 0.4 + 0.1 sin 2(θ + 0.3), b2 = 1 + 0.25 sin 2(θ + 0.3).
    let b1: Angular = |t| 0.4 + 0.1 * (2.0 * (t + 0.3)).sin();
    let b2: Angular = |t| 1.0 + 0.25 * (2.0 * (t + 0.3)).sin();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let mut c = Vec::new();
    // Rejection from v e^{−0.7 v²} (radial) × uniform θ; the density in (v, θ) is v f1.
    let bound = 1.0;
    while c.len() < 300_000 {
        let t: f64 = rng.random_range(0.0..2.0 * PI);
        let g: f64 = StandardNormal.sample(&mut rng);
        let h: f64 = StandardNormal.sample(&mut rng);
        let v = ((g * g + h * h) / (2.0 * 0.7)).sqrt();
        let ratio = (-(b1(t) * v + b2(t) * v * v) + 0.7 * v * v).exp();
        assert!(ratio <= bound);
        if rng.random_range(0.0..bound) < ratio {
            c.push([v * t.cos(), v * t.sin()]);
        }
    }
    let (fit, _) = fit_velocities(
        &c,
        FitOptions {
            bootstrap: 12,
            seed: 8,
        },
    )
    .unwrap();
    (fit, b1, b2)
}

#[test]
fn bad_inputs_are_errors_that_say_what_was_found() {
    let e = fit_velocities(&[[1.0, 0.0]; 10], FitOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("10 velocities") && e.contains("2000"), "{e}");
    let mut c = gaussian(5000, [[1.0, 0.0], [0.0, 1.0]], 9);
    c[17] = [f64::NAN, 0.0];
    let e = fit_velocities(&c, FitOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("velocity 17"), "{e}");
    let dir = std::env::temp_dir().join(format!("gedmd-gt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("v.npy");
    granular_edmd::io::npy::write_f64(&p, &[4, 3], &[0.0; 12]).unwrap();
    let e = granular_edmd::analysis::velocities::velocities_from_npy(&p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("[4, 3]") && e.contains("(M, 2)"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn windows_select_cells_and_explain_an_empty_selection() {
    use granular_edmd::analysis::velocities::{Window, window_velocities};
    use granular_edmd::engine::Particle;
    // A 2×2 grid on a unit box: a dense, warm cell (0,0) of 3000 particles moving with
    // mean (5, 0), and sparse cold cells elsewhere.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    let mut snap = Vec::new();
    for _ in 0..3000 {
        let (a, b): (f64, f64) = (
            StandardNormal.sample(&mut rng),
            StandardNormal.sample(&mut rng),
        );
        snap.push(Particle {
            position: [rng.random_range(0.0..0.5), rng.random_range(0.0..0.5)],
            velocity: [5.0 + a, b],
            species: 0,
        });
    }
    for k in 0..30 {
        let x = 0.5 + 0.49 * (k as f64 / 30.0);
        snap.push(Particle {
            position: [x, 0.75],
            velocity: [0.01 * k as f64, 0.0],
            species: 0,
        });
    }
    let snaps = vec![snap];
    let dense = Window {
        centre: 12_000.0,
        half_width: 1000.0,
    };
    let warm = Window {
        centre: 1.0,
        half_width: 0.2,
    };
    let c = window_velocities(&snaps, &[1.0], [1.0, 1.0], 2, dense, warm).unwrap();
    assert_eq!(c.len(), 3000);
    let mean: f64 = c.iter().map(|v| v[0]).sum::<f64>() / 3000.0;
    assert!(
        mean.abs() < 1e-12,
        "velocities are relative to the cell mean: {mean}"
    );
    let e = window_velocities(
        &snaps,
        &[1.0],
        [1.0, 1.0],
        2,
        Window {
            centre: 1e6,
            half_width: 1.0,
        },
        warm,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("hold 0 cells and 0 particles") && e.contains("suggests density"),
        "{e}"
    );
}

/// z-scores `(estimate − truth)/error` of the coefficients a known f1 has: every `b_i,0`, and
/// the `b_i,j`, `δ_j` of its harmonics (an absent harmonic's amplitude is a magnitude, not
/// Gaussian).
fn z_scores(
    fit: &granular_edmd::analysis::goldhirsch_tan::Fit,
    truth: &granular_edmd::analysis::f1_form::GtForm,
) -> Vec<f64> {
    let mut z = Vec::new();
    for (f, e, t) in [
        (&fit.coefficients.b0, &fit.coefficients.b0_err, &truth.b0),
        (&fit.coefficients.b1, &fit.coefficients.b1_err, &truth.b1),
        (&fit.coefficients.b2, &fit.coefficients.b2_err, &truth.b2),
    ] {
        for j in 0..=HARMONICS {
            if j == 0 || t[j] != 0.0 {
                z.push((f[j] - t[j]) / e[j]);
            }
        }
    }
    for j in 0..HARMONICS {
        if truth.b2[j + 1] != 0.0 {
            z.push((fit.coefficients.delta[j] - truth.delta[j]) / fit.coefficients.delta_err[j]);
        }
    }
    z
}

/// Coverage of the bootstrap errors at M = 1.5·10⁵ (halved from 3·10⁵ in 2026-12 for CI's
/// time; this build gives |z| < 2 in 0.953, ⟨z²⟩ = 0.973 at 3·10⁵ and 0.974, 0.816 at
/// 1.5·10⁵). The bias of the fit before the repair's second step is small against the noise
/// at these sizes (at 3·10⁵ it passed too, with 0.947 and 1.23):
/// `no_bias_at_a_million_velocities` is the test it fails. 10 samples each of an isotropic and an
/// anisotropic Gaussian and of a GT-like f1 with b1 ≠ 0 and two harmonics: 190 z-scores, of
/// which some 130 independent (b1,0 and b2,0 are strongly correlated). With 16 bootstrap
/// replicates an error is itself uncertain by ~18%, so z follows Student's t with 15 degrees
/// of freedom: P(|z| < 2) = 0.936 (± 0.021 over 130), ⟨z²⟩ = 1.15 (± 0.16); the bounds are
/// about 4σ.
#[test]
fn bootstrap_errors_cover_as_they_should() {
    use granular_edmd::analysis::f1_form::GtForm;
    let iso = GtForm {
        b2: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ..Default::default()
    };
    let aniso = GtForm {
        b2: [1.15, -0.52, 0.0, 0.0, 0.0, 0.0, 0.0],
        delta: [0.46, 0.0, 0.0, 0.0, 0.0, 0.0],
        ..Default::default()
    };
    let gt_like = GtForm {
        b0: [0.0, 0.1, 0.03, 0.0, 0.0, 0.0, 0.0],
        b1: [0.5, 0.15, 0.05, 0.0, 0.0, 0.0, 0.0],
        b2: [1.0, 0.25, 0.08, 0.0, 0.0, 0.0, 0.0],
        delta: [0.3, -0.2, 0.0, 0.0, 0.0, 0.0],
    };
    let mut z = Vec::new();
    for (k, truth) in [iso, aniso, gt_like].into_iter().enumerate() {
        let truth = truth.normalized().unwrap().canonical();
        for s in 0..10 {
            let c = truth.sample(150_000, 500 + 10 * k as u64 + s).unwrap();
            let options = FitOptions {
                bootstrap: 16,
                seed: s,
            };
            z.extend(z_scores(&fit_velocities(&c, options).unwrap().0, &truth));
        }
    }
    let inside = z.iter().filter(|z| z.abs() < 2.0).count() as f64 / z.len() as f64;
    let z2 = z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64;
    eprintln!(
        "{} z-scores: |z| < 2 in {inside:.3}, ⟨z²⟩ = {z2:.3}",
        z.len()
    );
    assert_eq!(z.len(), 190);
    assert!((0.85..=1.0).contains(&inside), "|z| < 2 in {inside}");
    assert!((0.5..=1.8).contains(&z2), "⟨z²⟩ = {z2}");
}

/// No bias at M = 10⁶ where the old first fit had one: 16 samples of an anisotropic Gaussian
/// (the hardest case for a fixed basis — its directions decay at rates 0.7 to 1.8 in scaled
/// units), coefficients only. Each coefficient's mean deviation from the truth must lie within
/// 4.5 standard errors of the mean (the samples' own spread; Student's t with 15 degrees of
/// freedom exceeds 4.5 with probability 4×10⁻⁴). The fit before the repair's second step fails
/// it: on these samples b0,0 −0.0082 ± 0.0011, b1,0 +0.024 ± 0.003, b2,0 −0.015 ± 0.002,
/// b1,1 −0.021 ± 0.004, b2,1 +0.014 ± 0.002 (5–7 standard errors).
#[test]
fn no_bias_at_a_million_velocities() {
    use granular_edmd::analysis::f1_form::GtForm;
    let truth = GtForm {
        b2: [1.15, -0.52, 0.0, 0.0, 0.0, 0.0, 0.0],
        delta: [0.46, 0.0, 0.0, 0.0, 0.0, 0.0],
        ..Default::default()
    }
    .normalized()
    .unwrap()
    .canonical();
    let n = 16;
    let deviations: Vec<[f64; 6]> = (0..n)
        .map(|s| {
            let c = truth.sample(1_000_000, 900 + s).unwrap();
            let options = FitOptions {
                bootstrap: 0,
                seed: 0,
            };
            let f = fit_velocities(&c, options).unwrap().0.coefficients;
            [
                f.b0[0] - truth.b0[0],
                f.b1[0] - truth.b1[0],
                f.b2[0] - truth.b2[0],
                f.b1[1] - truth.b1[1],
                f.b2[1] - truth.b2[1],
                f.delta[0] - truth.delta[0],
            ]
        })
        .collect();
    for (k, name) in ["b0,0", "b1,0", "b2,0", "b1,1", "b2,1", "δ_1"]
        .iter()
        .enumerate()
    {
        let mean = deviations.iter().map(|d| d[k]).sum::<f64>() / n as f64;
        let var = deviations
            .iter()
            .map(|d| (d[k] - mean).powi(2))
            .sum::<f64>()
            / (n - 1) as f64;
        let sem = (var / n as f64).sqrt();
        eprintln!("{name}: mean deviation {mean:+.5} ± {sem:.5}");
        assert!(mean.abs() < 4.5 * sem, "{name}: {mean} ± {sem}");
    }
}
