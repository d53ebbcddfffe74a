//! Fits that measured data cannot fool: stray velocities at 10³–10³⁰⁰ times the scale,
//! velocities on a pixel grid and a known non-Gaussian f1, each giving the clean fit within
//! its errors or an error that names the defect (`analysis::screen`).

use granular_edmd::analysis::f1_form::GtForm;
use granular_edmd::analysis::f1_likelihood::LikelihoodOptions;
use granular_edmd::analysis::f1_report::{Method, Report, fit};
use granular_edmd::analysis::goldhirsch_tan::FitOptions;
use granular_edmd::analysis::screen::Outliers;
use granular_edmd::model::geometry::Vec2;

/// An isotropic Maxwellian of unit component variance: b2,0 = ½, b1,0 = 0.
fn maxwellian(m: usize, seed: u64) -> Vec<Vec2> {
    GtForm {
        b0: [0.0; 7],
        b1: [0.0; 7],
        b2: [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        delta: [0.0; 6],
    }
    .sample(m, seed)
    .unwrap()
}

fn both(c: &[Vec2], outliers: Outliers) -> granular_edmd::error::Result<Report> {
    fit(
        c,
        Method::Both,
        FitOptions {
            bootstrap: 8,
            seed: 1,
        },
        &LikelihoodOptions::default(),
        outliers,
    )
    .map(|(r, _)| r)
}

/// `[b0,0, b1,0, b2,0]` and their errors, for each estimator.
fn isotropic(r: &Report) -> [([f64; 3], [f64; 3]); 2] {
    let m = r
        .mle
        .as_ref()
        .expect("a likelihood fit")
        .coefficients
        .clone();
    let g =
        r.gt.as_ref()
            .expect("a Goldhirsch–Tan fit")
            .coefficients
            .clone();
    [
        (
            [m.b0[0], m.b1[0], m.b2[0]],
            [m.b0_err[0], m.b1_err[0], m.b2_err[0]],
        ),
        (
            [g.b0[0], g.b1[0], g.b2[0]],
            [g.b0_err[0], g.b1_err[0], g.b2_err[0]],
        ),
    ]
}

/// The fits of `dirty` equal those of `clean` within `share` of the clean errors.
fn same_fit(clean: &Report, dirty: &Report, share: f64, what: &str) {
    for (k, ((a, e), (b, _))) in isotropic(clean)
        .iter()
        .zip(isotropic(dirty).iter())
        .enumerate()
    {
        for i in 0..3 {
            assert!(
                (a[i] - b[i]).abs() < share * e[i],
                "{what}, estimator {k}, b{i},0: {} against the clean {} ± {}",
                b[i],
                a[i],
                e[i]
            );
        }
    }
}

/// One or ten stray velocities, at 10³ to 10³⁰⁰ times the scale, are dropped by default and
/// leave both fits where the clean data put them: removing 0.05% of the velocities moves an
/// estimate by ~√0.0005 ≈ 0.02 of its error (0.25 allowed, Goldhirsch–Tan's bootstrap of 8
/// being itself uncertain by a quarter).
#[test]
fn a_few_stray_velocities_are_dropped_and_change_nothing() {
    let c = maxwellian(20_000, 3);
    let clean = both(&c, Outliers::Auto).unwrap();
    assert_eq!(clean.screening.outliers, 0);
    assert!((clean.screening.robust_sigma - 1.0).abs() < 0.03);
    for count in [1, 10] {
        for factor in [1e3, 1e30, 1e300] {
            let mut d = c.clone();
            for v in d.iter_mut().step_by(1999).take(count) {
                v[0] *= factor;
                v[1] = -v[1] * factor;
            }
            let r = both(&d, Outliers::Auto).unwrap();
            let s = &r.screening;
            assert_eq!(
                (s.outliers, s.used, s.action),
                (count, 20_000 - count, "dropped")
            );
            assert_eq!(s.outlier_indices[0], 0);
            assert!(
                r.warnings[0].contains(&format!("dropped {count} outlier")),
                "{:?}",
                r.warnings
            );
            let clean_minus: Vec<Vec2> = (0..c.len())
                .filter(|i| !(i % 1999 == 0 && i / 1999 < count))
                .map(|i| c[i])
                .collect();
            let reference = both(&clean_minus, Outliers::Auto).unwrap();
            same_fit(&reference, &r, 1e-9, &format!("{count} at ×{factor:e}"));
            same_fit(
                &clean,
                &r,
                0.25,
                &format!("{count} at ×{factor:e}, against all clean"),
            );
            // Refused when asked, and named.
            let e = both(&d, Outliers::Refuse).unwrap_err().to_string();
            assert!(e.contains(&format!("{count} of 20000 velocities")), "{e}");
        }
    }
}

/// 1% of stray velocities is more than the default drops: an error naming the count, the
/// farthest and the choices; dropped on request, the fit is the clean one within its errors.
#[test]
fn a_share_of_stray_velocities_is_refused_by_default_and_dropped_on_request() {
    let c = maxwellian(20_000, 4);
    let clean = both(&c, Outliers::Auto).unwrap();
    let mut d = c.clone();
    for v in d.iter_mut().step_by(100) {
        v[0] *= 1e6;
    }
    let e = both(&d, Outliers::Auto).unwrap_err().to_string();
    assert!(
        e.contains("200 of 20000 velocities (1.00%)") && e.contains("--outliers drop"),
        "{e}"
    );
    let r = both(&d, Outliers::Drop).unwrap();
    assert_eq!(r.screening.used, 19_800);
    // 1% fewer velocities: within one clean error (the estimates move by ~0.1 of it).
    same_fit(&clean, &r, 1.0, "1% dropped");
    // Kept, an estimator that fails says the outliers are the likely cause.
    if let Ok(r) = both(&d, Outliers::Keep) {
        for w in &r.warnings {
            assert!(w.contains("outlier"), "{w}");
        }
    }
}

/// Velocities on a grid: a step of 0.05σ biases the temperature by q²/12 = 2×10⁻⁴, below 5% of
/// its error at M = 20000, and the fits equal the continuous data's within their errors; 0.1σ
/// and 0.5σ are refused, naming the lattice and its step.
#[test]
fn velocities_on_a_lattice_are_fitted_when_fine_and_refused_when_coarse() {
    let c = maxwellian(20_000, 5);
    let clean = both(&c, Outliers::Auto).unwrap();
    let round = |q: f64| -> Vec<Vec2> {
        c.iter()
            .map(|v| [(v[0] / q).round() * q, (v[1] / q).round() * q])
            .collect()
    };
    let r = both(&round(0.05), Outliers::Auto).unwrap();
    let l = r.screening.lattice.as_ref().expect("a lattice found");
    assert!((l.step - 0.05).abs() < 1e-12 && l.tolerated);
    assert!(r.warnings.iter().any(|w| w.contains("lattice")));
    same_fit(&clean, &r, 1.0, "step 0.05");
    for q in [0.1, 0.5] {
        let e = both(&round(q), Outliers::Auto).unwrap_err().to_string();
        assert!(e.contains(&format!("lattice of step {q:.4e}")), "{q}: {e}");
    }
    // Continuous data have no lattice, float32 data neither.
    assert!(clean.screening.lattice.is_none());
    let f32s: Vec<Vec2> = c
        .iter()
        .map(|v| [v[0] as f32 as f64, v[1] as f32 as f64])
        .collect();
    assert!(
        both(&f32s, Outliers::Auto)
            .unwrap()
            .screening
            .lattice
            .is_none()
    );
}

/// A known non-Gaussian f1 (b1,0 = 1: a distribution flattened at low speeds) has no
/// outliers and no lattice, and both fits recover it within three errors.
#[test]
fn a_non_gaussian_f1_passes_the_screen_untouched() {
    let truth = GtForm {
        b0: [0.0; 7],
        b1: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        b2: [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        delta: [0.0; 6],
    }
    .normalized()
    .unwrap();
    let c = truth.sample(20_000, 6).unwrap();
    let r = both(&c, Outliers::Auto).unwrap();
    assert_eq!((r.screening.outliers, r.screening.action), (0, "none"));
    assert!(
        r.screening.lattice.is_none() && r.warnings.is_empty(),
        "{:?}",
        r.warnings
    );
    for (k, (b, e)) in isotropic(&r).iter().enumerate() {
        for (i, t) in [truth.b1[0], truth.b2[0]].iter().enumerate() {
            assert!(
                (b[i + 1] - t).abs() < 3.0 * e[i + 1],
                "estimator {k}, b{},0 {} ± {} vs {t}",
                i + 1,
                b[i + 1],
                e[i + 1]
            );
        }
    }
}

#[test]
fn degenerate_velocities_are_named_as_such() {
    let mut c = maxwellian(4000, 7);
    for v in c.iter_mut().take(3000) {
        *v = [0.25, -0.5];
    }
    let e = both(&c, Outliers::Auto).unwrap_err().to_string();
    assert!(e.contains("degenerate velocities"), "{e}");
}
