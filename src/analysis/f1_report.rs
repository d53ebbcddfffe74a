//! Both f1 estimators on one set of velocities, and their output: `fit.json` (GT's
//! coefficients at the top level, the likelihood fit under `"mle"`), NPY tables and plots.

use super::f1_likelihood::{self as mle, LikelihoodFit, LikelihoodOptions};
use super::goldhirsch_tan::{self as gt, Fit, FitOptions, Tables};
use super::screen::{Outliers, Screening, screen};
use super::velocities::Window;
use crate::error::{Error, Result};
use crate::model::geometry::Vec2;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// Which estimators to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Goldhirsch–Tan's cumulative-distribution fit.
    Gt,
    /// The maximum-likelihood fit.
    Mle,
    /// Both (the default).
    Both,
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "gt" => Ok(Method::Gt),
            "mle" => Ok(Method::Mle),
            "both" => Ok(Method::Both),
            _ => Err(format!("method `{s}`: use gt, mle or both")),
        }
    }
}

/// Wall times of the estimators, seconds.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Seconds {
    /// Goldhirsch–Tan, bootstrap included.
    pub gt: Option<f64>,
    /// Likelihood fit.
    pub mle: Option<f64>,
}

/// What `fit.json` holds.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The estimator the summary and the plots lead with: the likelihood fit when it ran
    /// (its error on known f1 is the smaller, see `docs/f1-fit.md`), else GT.
    pub lead: &'static str,
    /// Density and temperature windows the velocities came from (`null` for a plain array).
    pub window: Option<[Window; 2]>,
    /// Goldhirsch–Tan's fit, flattened into the top level.
    #[serde(flatten)]
    pub gt: Option<Fit>,
    /// The likelihood fit.
    pub mle: Option<LikelihoodFit>,
    /// What the screen of the velocities found and did: the robust scale, the outliers, a
    /// lattice ([`super::screen`]).
    pub screening: Screening,
    /// Wall times.
    pub seconds: Seconds,
    /// With `both`: the estimator that failed and why (the other one's result stands).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// Runs the chosen estimators on fluctuating velocities `c`, screened first
/// ([`super::screen`]: outliers as `outliers` says, a coarse lattice refused); a fit whose f1
/// cannot be normalised is that estimator's failure.
pub fn fit(
    c: &[Vec2],
    method: Method,
    gt_options: FitOptions,
    mle_options: &LikelihoodOptions,
    outliers: Outliers,
) -> Result<(Report, Option<Tables>)> {
    // Options are checked before any fitting: a bad option is the user's error, not a
    // failure of one estimator to fall back from.
    if method != Method::Mle && gt_options.bootstrap < 2 {
        return Err(Error::Input(format!(
            "--bootstrap {}: the Goldhirsch–Tan uncertainties need at least 2 replicates",
            gt_options.bootstrap
        )));
    }
    if method != Method::Gt
        && let Some(j) = mle_options
            .harmonics
            .filter(|&j| j > super::f1_form::HARMONICS)
    {
        return Err(Error::Input(format!(
            "--harmonics {j}: at most {}",
            super::f1_form::HARMONICS
        )));
    }
    super::velocities::check(c, 1)?;
    let (used, screening) = screen(c, outliers)?;
    let c = &used[..];
    let mut warnings = Vec::new();
    if screening.action == "dropped" {
        warnings.push(format!(
            "dropped {} outlier(s) of {} velocities, farther than {:.3e} from the median (the \
             farthest at {:.3e}; indices {:?}); --outliers keep fits them too",
            screening.outliers,
            screening.velocities,
            screening.threshold,
            screening.largest,
            screening.outlier_indices
        ));
    }
    if let Some(l) = &screening.lattice {
        warnings.push(format!(
            "the velocities sit on a lattice of step {:.3e}: its bias on the temperature, \
             {:.1e}, is below {} of the statistical error, so the fits treat them as continuous",
            l.step,
            l.bias,
            super::screen::LATTICE_TOLERANCE
        ));
    }
    let mut seconds = Seconds::default();
    let gt_result = (method != Method::Mle).then(|| {
        let t = Instant::now();
        let r = gt::fit_velocities(c, gt_options).and_then(|(f, t)| {
            normalizable(&f.coefficients.form(), f64::INFINITY).map(|()| (f, t))
        });
        seconds.gt = Some(t.elapsed().as_secs_f64());
        r
    });
    let mle_result = (method != Method::Gt).then(|| {
        let t = Instant::now();
        let r = mle::fit(c, mle_options).and_then(|f| {
            normalizable(&f.coefficients.form(), mle_options.speed_window[1]).map(|()| f)
        });
        seconds.mle = Some(t.elapsed().as_secs_f64());
        r
    });
    // An estimator that fails on data with outliers kept says so: they, not the data's
    // shape, are the likely cause.
    let kept = (screening.action == "kept").then(|| {
        format!(
            " — the data keep {} outlier(s) farther than {:.3e} from the median (the farthest at \
             {:.3e}): drop them with --outliers drop (Python outliers=\"drop\")",
            screening.outliers, screening.threshold, screening.largest
        )
    });
    let blame = |e: Error| match (&kept, e) {
        (Some(k), Error::Input(m)) => Error::Input(format!("{m}{k}")),
        (_, e) => e,
    };
    let gt_result = gt_result.map(|r| r.map_err(blame));
    let mle_result = mle_result.map(|r| r.map_err(blame));
    // With both, one estimator failing leaves the other's result, with a warning; an
    // estimator asked for alone, or both failing, is an error.
    let (gt_fit, tables, mle_fit) = match (gt_result, mle_result) {
        (Some(Err(g)), Some(Err(m))) => {
            return Err(Error::Input(format!(
                "neither estimator could fit: Goldhirsch–Tan: {g}; likelihood: {m}"
            )));
        }
        (Some(Err(g)), Some(Ok(m))) => {
            warnings.push(format!("Goldhirsch–Tan fit failed: {g}"));
            (None, None, Some(m))
        }
        (Some(Ok((f, t))), Some(Err(m))) => {
            warnings.push(format!("likelihood fit failed: {m}"));
            (Some(f), Some(t), None)
        }
        (g, m) => {
            let (f, t) = g.transpose()?.unzip();
            (f, t, m.transpose()?)
        }
    };
    let report = Report {
        lead: if mle_fit.is_some() { "mle" } else { "gt" },
        window: None,
        gt: gt_fit,
        mle: mle_fit,
        screening,
        seconds,
        warnings,
    };
    Ok((report, tables))
}

/// An f1 `exp(−b0 − b1 v − b2 v²)` over speeds up to `v_max` has a finite normalisation when
/// `v_max` is finite or `b2(θ) > 0` at every angle; checked on 720 angles.
fn normalizable(f: &super::f1_form::GtForm, v_max: f64) -> Result<()> {
    if v_max.is_finite() {
        return Ok(());
    }
    let n = 720;
    let (worst, at) = (0..n)
        .map(|k| {
            let t = std::f64::consts::PI * k as f64 / n as f64;
            (f.b(2, t), t)
        })
        .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a });
    if worst > 0.0 {
        return Ok(());
    }
    Err(Error::Input(format!(
        "the fitted f1 cannot be normalised: b2(θ) = {worst:.4} at θ = {at:.3} (it must be \
         positive at every angle for speeds without bound); the data are not of the form \
         exp(−b0 − b1 v − b2 v²): check them for a lattice, a tail or a second population"
    )))
}

/// Writes `fit.json`, the NPY tables and the plots into `dir`. Everything is computed before
/// the first file is written, and each file is written atomically. Returns the plots' notes
/// on points left out (for the log).
pub fn write(dir: &Path, report: &Report, tables: Option<&Tables>) -> Result<Vec<String>> {
    let json = serde_json::to_string_pretty(report)
        .map_err(|e| Error::Input(format!("fit.json could not be serialized: {e}")))?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    crate::io::write_atomic(&dir.join("fit.json"), json.as_bytes())?;
    let form = report.mle.as_ref().map(|m| m.coefficients.form());
    if let Some(m) = &form {
        let coef: Vec<f64> = m.b0.iter().chain(&m.b1).chain(&m.b2).copied().collect();
        crate::io::npy::write_f64(&dir.join("mle_coefficients.npy"), &[3, 7], &coef)?;
        crate::io::npy::write_f64(&dir.join("mle_delta.npy"), &[gt::HARMONICS], &m.delta)?;
    }
    if let (Some(f), Some(t)) = (&report.gt, tables) {
        gt::write(dir, f, t)?;
        return gt::plots(dir, f, t, form.as_ref());
    } else if let Some(m) = &form {
        let n = 128;
        let series: Vec<crate::io::plot::Series> = ["b0", "b1", "b2"]
            .iter()
            .enumerate()
            .map(|(i, name)| {
                crate::io::plot::Series::line(
                    name,
                    (0..=n)
                        .map(|k| {
                            let t = std::f64::consts::TAU * k as f64 / n as f64;
                            (t, m.b(i, t))
                        })
                        .collect(),
                )
            })
            .collect();
        let note = crate::io::plot::lines(
            &dir.join("mle_b_theta.png"),
            "b_i(θ), maximum likelihood (input units)",
            "θ",
            "b_i",
            &series,
        )?;
        return Ok(note.into_iter().collect());
    }
    Ok(Vec::new())
}

/// One line for the terminal: the leading estimator's isotropic coefficients.
pub fn summary_line(report: &Report) -> String {
    let line = |name: &str, n: usize, b: [&[f64; 7]; 6]| {
        format!(
            "{name} ({n} velocities): b0,0 = {:.4} ± {:.4}, b1,0 = {:.4} ± {:.4}, b2,0 = {:.4} ± {:.4}",
            b[0][0], b[1][0], b[2][0], b[3][0], b[4][0], b[5][0]
        )
    };
    let mut parts = Vec::new();
    if let Some(m) = &report.mle {
        parts.push(line(
            &format!("likelihood, J = {}", m.harmonics),
            m.particles,
            [
                &m.coefficients.b0,
                &m.coefficients.b0_err,
                &m.coefficients.b1,
                &m.coefficients.b1_err,
                &m.coefficients.b2,
                &m.coefficients.b2_err,
            ],
        ));
    }
    if let Some(f) = &report.gt {
        parts.push(line(
            "Goldhirsch–Tan",
            f.particles,
            [
                &f.coefficients.b0,
                &f.coefficients.b0_err,
                &f.coefficients.b1,
                &f.coefficients.b1_err,
                &f.coefficients.b2,
                &f.coefficients.b2_err,
            ],
        ));
    }
    parts.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::f1_form::GtForm;

    /// `b2(θ) = 0.5 + 0.7 sin 2θ` is negative near θ = 3π/4: no normalisation over all speeds,
    /// a finite one below a speed bound.
    #[test]
    fn an_f1_whose_b2_is_negative_somewhere_is_refused_without_a_speed_bound() {
        let mut f = GtForm {
            b0: [0.0; 7],
            b1: [0.0; 7],
            b2: [0.5, 0.7, 0.0, 0.0, 0.0, 0.0, 0.0],
            delta: [0.0; 6],
        };
        let e = normalizable(&f, f64::INFINITY).unwrap_err().to_string();
        assert!(
            e.contains("cannot be normalised") && e.contains("b2(θ) = -0.2"),
            "{e}"
        );
        assert!(normalizable(&f, 3.0).is_ok());
        f.b2[1] = 0.4;
        assert!(normalizable(&f, f64::INFINITY).is_ok());
    }
}
