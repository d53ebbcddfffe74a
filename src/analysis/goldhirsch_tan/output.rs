//! Output of the Goldhirsch–Tan fit: NPY tables and Figs. 7, 8, 9, 11, 13, 16, 17
//! (`fit.json` is written by [`crate::analysis::f1_report`]).

use super::model::{Fit, HARMONICS, Tables};
use crate::analysis::f1_form::GtForm;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// `f**(v, θ) = exp(−b0(θ) − b1(θ) v − b2(θ) v²)` of a fit, in input units.
pub fn twice_fitted(fit: &Fit, v: f64, theta: f64) -> f64 {
    (-fit.coefficients.form().minus_ln_density(v, theta)).exp()
}

/// The generalized Gaussian `f_R` with the data's second moment, in input units.
pub fn generalized_gaussian(fit: &Fit, v: f64, theta: f64) -> f64 {
    super::checks::gaussian(fit.stress_data, v, theta)
}

/// PNG plots of Goldhirsch & Tan's Figs. 7, 8, 9, 11, 13, 16 and 17 from a fit, in `dir`,
/// with the maximum-likelihood f1 (input units) overlaid on Figs. 11, 16 and 17 when given.
/// Returns the plots' notes on points left out.
pub fn plots(
    dir: &std::path::Path,
    fit: &Fit,
    t: &Tables,
    mle: Option<&GtForm>,
) -> Result<Vec<String>> {
    use crate::io::plot::{Series, lines};
    let mut notes = Vec::new();
    let vs = fit.velocity_scale;
    let (k, l) = (t.speeds.len(), t.angles.len());
    let v: Vec<f64> = t.speeds.iter().map(|u| u * vs).collect();
    let fig7: Vec<Series> = (1..=8)
        .map(|n| {
            let li = n * (l - 1) / 8;
            Series::line(
                &format!("θ = {n}π/4"),
                (0..k).map(|kk| (v[kk], t.h[kk * l + li])).collect(),
            )
        })
        .collect();
    notes.extend(lines(
        &dir.join("fig7_h.png"),
        "Fig. 7: cumulative h(v, θ)",
        "v",
        "h",
        &fig7,
    )?);
    let jdata: Vec<(f64, f64)> = (0..k)
        .filter(|&kk| 2.0 * PI * t.phi[kk][0] < 0.999)
        .map(|kk| (v[kk], -(1.0 - 2.0 * PI * t.phi[kk][0]).ln()))
        .collect();
    let jfit: Vec<(f64, f64)> = (0..k)
        .map(|kk| (v[kk], -(1.0 - 2.0 * PI * t.phi[kk][1]).ln()))
        .collect();
    notes.extend(lines(
        &dir.join("fig8_j.png"),
        "Fig. 8: J(v) = −ln(1 − 2πφ) and its fit",
        "v",
        "J",
        &[
            Series::points("data", jdata, None),
            Series::line("fit", jfit),
        ],
    )?);
    let mut fig9 = vec![];
    for frac in [0.1, 0.2, 0.3, 0.4, 0.6, 0.9] {
        let kk = ((k as f64 * frac) as usize).min(k - 1);
        let row = &t.psi[kk * l..(kk + 1) * l];
        fig9.push(Series::points(
            &format!("v = {:.3}", v[kk]),
            (0..l).map(|li| (t.angles[li], row[li][0])).collect(),
            None,
        ));
        fig9.push(Series::line(
            &format!("fit, v = {:.3}", v[kk]),
            (0..l).map(|li| (t.angles[li], row[li][1])).collect(),
        ));
    }
    notes.extend(lines(
        &dir.join("fig9_psi.png"),
        "Fig. 9: periodic part ψ(v, θ) and ψ*",
        "θ",
        "ψ",
        &fig9,
    )?);
    let mut fig11 = vec![];
    for (i, name) in ["b0", "b1·v_s", "b2·v_s²"].iter().enumerate() {
        let pts = |c: usize| {
            (0..l - 1)
                .map(|li| (t.angles[li], t.b_theta[li][i][c]))
                .collect()
        };
        fig11.push(Series::points(name, pts(0), None));
        fig11.push(Series::line(&format!("{name} harmonic fit"), pts(1)));
        if let Some(g) = mle {
            let shift = if i == 0 { -2.0 * vs.ln() } else { 0.0 };
            fig11.push(Series::line(
                &format!("{name} likelihood fit"),
                (0..l - 1)
                    .map(|li| {
                        (
                            t.angles[li],
                            g.b(i, t.angles[li]) * vs.powi(i as i32) + shift,
                        )
                    })
                    .collect(),
            ));
        }
    }
    notes.extend(lines(
        &dir.join("fig11_b.png"),
        "Fig. 11: b_i(θ) (scaled speeds) and Eq. 21 fits",
        "θ",
        "b_i",
        &fig11,
    )?);
    let tr = |s: [f64; 3]| s[0] + s[2];
    notes.extend(lines(
        &dir.join("fig13_stress.png"),
        "Fig. 13: Tr τ from data (1), f* (2), f** (3)",
        "source",
        "Tr ⟨c c⟩",
        &[Series::points(
            "Tr τ",
            vec![
                (1.0, tr(fit.stress_data)),
                (2.0, tr(fit.stress_once_fitted)),
                (3.0, tr(fit.stress_twice_fitted)),
            ],
            None,
        )],
    )?);
    let ln = |x: f64| if x > 0.0 { x.ln() } else { f64::NAN };
    let mut fig16 = vec![];
    for n in [0usize, 2] {
        let li = n * (l - 1) / 8;
        let th = t.angles[li];
        let once = (0..k)
            .map(|kk| (v[kk], ln(t.f_once[kk * (l - 1) + li] / (vs * vs))))
            .collect();
        fig16.push(Series::points(&format!("ln f*, θ = {n}π/4"), once, None));
        fig16.push(Series::line(
            &format!("ln f**, θ = {n}π/4"),
            v.iter()
                .map(|&x| (x, ln(twice_fitted(fit, x, th))))
                .collect(),
        ));
        fig16.push(Series::line(
            &format!("ln f_R, θ = {n}π/4"),
            v.iter()
                .map(|&x| (x, ln(generalized_gaussian(fit, x, th))))
                .collect(),
        ));
        if let Some(g) = mle {
            fig16.push(Series::line(
                &format!("ln f likelihood, θ = {n}π/4"),
                v.iter().map(|&x| (x, -g.minus_ln_density(x, th))).collect(),
            ));
        }
    }
    notes.extend(lines(
        &dir.join("fig16_ln_f_v.png"),
        "Fig. 16: ln f against v at fixed θ",
        "v",
        "ln f",
        &fig16,
    )?);
    let kk = (k * 6 / 10).min(k - 1);
    let v0 = v[kk];
    let mut fig17 = vec![
        Series::points(
            "ln f*",
            (0..l - 1)
                .map(|li| (t.angles[li], ln(t.f_once[kk * (l - 1) + li] / (vs * vs))))
                .collect(),
            None,
        ),
        Series::line(
            "ln f**",
            (0..l - 1)
                .map(|li| (t.angles[li], ln(twice_fitted(fit, v0, t.angles[li]))))
                .collect(),
        ),
        Series::line(
            "ln f_R",
            (0..l - 1)
                .map(|li| {
                    (
                        t.angles[li],
                        ln(generalized_gaussian(fit, v0, t.angles[li])),
                    )
                })
                .collect(),
        ),
    ];
    if let Some(g) = mle {
        fig17.push(Series::line(
            "ln f likelihood",
            (0..l - 1)
                .map(|li| (t.angles[li], -g.minus_ln_density(v0, t.angles[li])))
                .collect(),
        ));
    }
    notes.extend(lines(
        &dir.join("fig17_ln_f_theta.png"),
        &format!("Fig. 17: ln f against θ at v = {v0:.3}"),
        "θ",
        "ln f",
        &fig17,
    )?);
    Ok(notes)
}

/// Writes the NPY tables into `dir`.
pub fn write(dir: &std::path::Path, fit: &Fit, t: &Tables) -> Result<()> {
    use crate::io::npy::write_f64;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let (k, l) = (t.speeds.len(), t.angles.len());
    write_f64(&dir.join("speeds.npy"), &[k], &t.speeds)?;
    write_f64(&dir.join("angles.npy"), &[l], &t.angles)?;
    write_f64(&dir.join("h.npy"), &[k, l], &t.h)?;
    write_f64(&dir.join("phi.npy"), &[k, 2], &t.phi.concat())?;
    write_f64(&dir.join("psi.npy"), &[k, l, 2], &t.psi.concat())?;
    write_f64(&dir.join("f_once.npy"), &[k, l - 1], &t.f_once)?;
    let bt: Vec<f64> = t
        .b_theta
        .iter()
        .flat_map(|b| b.iter().flatten().copied().collect::<Vec<_>>())
        .collect();
    write_f64(&dir.join("b_theta.npy"), &[l - 1, 3, 2], &bt)?;
    let coef: Vec<f64> = fit
        .coefficients
        .b0
        .iter()
        .chain(&fit.coefficients.b1)
        .chain(&fit.coefficients.b2)
        .copied()
        .collect();
    write_f64(&dir.join("coefficients.npy"), &[3, 7], &coef)?;
    write_f64(
        &dir.join("delta.npy"),
        &[HARMONICS],
        &fit.coefficients.delta,
    )
}
