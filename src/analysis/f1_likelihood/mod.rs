//! Maximum-likelihood fit of `f1 = exp(−b0(θ) − b1(θ) v − b2(θ) v²)` with each `b_i(θ)` a
//! Fourier series in `cos 2jθ`, `sin 2jθ`: an exact estimator beside Goldhirsch–Tan's.
//!
//! `ln f` is linear in the coefficients, so the family is exponential: the data enter only
//! through means of `v^p cos 2jθ`, `v^p sin 2jθ` (one pass), the negative log-likelihood is
//! convex, and Newton's method with the exact Hessian (the model's covariance of those
//! features, by quadrature: closed-form-accurate Gauss–Legendre in `v`, trapezoid in `θ`)
//! converges in a handful of steps. Errors are the sandwich `H⁻¹ S H⁻¹ / M` (`S` the data's
//! covariance of the features), which equals the inverse Fisher information when the form
//! holds and stays right when it does not; [`LikelihoodFit::misspecification`] is their
//! largest ratio. An optional speed window gives the truncated likelihood. Fitted over all
//! speeds, the model's kinetic stress equals the data's to round-off (the moment property of
//! exponential families, reported as [`LikelihoodFit::stress_mismatch`]).

pub mod family;
pub mod goodness;
pub mod shared_phase;

use crate::analysis::f1_form::{Coefficients, GtForm, HARMONICS};
use crate::error::{Error, Result};
use crate::model::geometry::Vec2;
use family::{Basis, Harmonic, K, Moments, normalization};
use goodness::ChiSquareTest;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// Fewest velocities (in the window) per fitted parameter.
pub const MIN_PER_PARAMETER: usize = 10;

/// Options of the likelihood fit.
#[derive(Clone, Copy, Debug)]
pub struct LikelihoodOptions {
    /// Highest harmonic `J`; `None` chooses it by the Bayesian information criterion among
    /// `0 ..= 6`.
    pub harmonics: Option<usize>,
    /// Speed window `[v_min, v_max]` in input units (truncated likelihood);
    /// `[0, ∞)` uses every velocity.
    pub speed_window: [f64; 2],
}

impl Default for LikelihoodOptions {
    fn default() -> Self {
        Self {
            harmonics: None,
            speed_window: [0.0, f64::INFINITY],
        }
    }
}

/// One candidate of the harmonic-order selection.
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    /// `J`.
    pub harmonics: usize,
    /// Maximized log-likelihood (input units).
    pub log_likelihood: f64,
    /// `−2 ln L + (6J + 2) ln M`.
    pub bic: f64,
}

/// Fourier coefficients of one `b_i(θ) = Σ_j cos_j cos 2jθ + sin_j sin 2jθ` (`cos[0]` the
/// constant, `sin[0] = 0`), with errors.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Fourier {
    /// Cosine coefficients, `j = 0..=6`.
    pub cos: [f64; 7],
    /// Their errors.
    pub cos_err: [f64; 7],
    /// Sine coefficients, `j = 0..=6`.
    pub sin: [f64; 7],
    /// Their errors.
    pub sin_err: [f64; 7],
}

/// The likelihood fit: Goldhirsch–Tan's shared-phase coefficients (same keys and convention
/// as the GT fit: `b_i,0 … b_i,6`, `δ_1 … δ_6`, input units, harmonics above `J` zero with
/// zero error), the free form, and the checks.
#[derive(Clone, Debug, Serialize)]
pub struct LikelihoodFit {
    /// Velocities in the speed window.
    pub particles: usize,
    /// Speed window `[v_min, v_max]` (input units; `null` = unbounded).
    pub speed_window: [f64; 2],
    /// Velocity scale `√⟨|c|²⟩` used internally.
    pub velocity_scale: f64,
    /// Chosen `J`.
    pub harmonics: usize,
    /// Log-likelihood and BIC of each `J` tried.
    pub selection: Vec<Candidate>,
    /// The shared-phase coefficients (`b_0,0` normalizes f over the window; phases in
    /// `(−π/4j, π/4j]`) with their sandwich errors.
    #[serde(flatten)]
    pub coefficients: Coefficients,
    /// Free form of `b0`, `b1`, `b2`.
    pub free: [Fourier; 3],
    /// Test of the shared phases: the minimum-distance χ² with `2J` degrees of freedom.
    pub shared_phase_test: ChiSquareTest,
    /// Pearson's χ² over 10 speed × 16 angle bins.
    pub goodness_of_fit: ChiSquareTest,
    /// Largest ratio of the sandwich error to the inverse-Fisher error over the free
    /// coefficients (≈ 1 when the form holds).
    pub misspecification: f64,
    /// Kinetic stress `⟨c_a c_b⟩` `[xx, xy, yy]` of the data in the window.
    pub stress_data: [f64; 3],
    /// The same from the fitted f.
    pub stress_model: [f64; 3],
    /// Largest `|model − data|` of the stress over its trace: round-off without a window.
    pub stress_mismatch: f64,
    /// Newton iterations of the chosen fit.
    pub newton_iterations: usize,
}

/// A maximum of the likelihood for one basis.
struct Solution {
    basis: Basis,
    beta: Vec<f64>,
    ln_z: f64,
    model: Moments,
    nll: f64,
    iterations: usize,
}

fn newton(basis: Basis, data: &Moments, mut beta: Vec<f64>, lo: f64, hi: f64) -> Result<Solution> {
    let tbar = basis.means(data);
    let p = basis.len();
    let eval = |b: &[f64]| {
        normalization(&basis, b, lo, hi).map(|(ln_z, m)| {
            (
                b.iter().zip(&tbar).map(|(x, t)| x * t).sum::<f64>() + ln_z,
                ln_z,
                m,
            )
        })
    };
    let (mut nll, mut ln_z, mut model) = eval(&beta).ok_or_else(|| {
        Error::Input("the likelihood fit's starting point cannot be normalized".into())
    })?;
    let no_maximum_at = |beta: &[f64]| {
        let b2_min = (0..64)
            .map(|q| basis.b_at(beta, std::f64::consts::PI * q as f64 / 64.0)[2])
            .fold(f64::INFINITY, f64::min);
        let b2_mean = basis.index(2, Harmonic::Cos(0)).map_or(1.0, |x| beta[x]);
        if hi.is_infinite() && b2_min < 1e-3 * b2_mean.abs() {
            return Error::Input(format!(
                "the likelihood of the f1 form with J = {} has its maximum on the boundary \
                 b2(θ) → 0: the velocities' tail is heavier than exp(−b2 v²) allows; fit a \
                 speed window (e.g. --speed-window 0:V below the tail)",
                basis.j
            ));
        }
        Error::Input(format!(
            "the likelihood of the f1 form with J = {} has no maximum for these velocities: \
             they may be degenerate (on a line, or a few distinct values), hold far outliers, \
             or hardly fill the speed window",
            basis.j
        ))
    };
    for it in 1..=100 {
        let no_maximum = || no_maximum_at(&beta);
        let mean = basis.means(&model);
        let g = DVector::from_iterator(p, tbar.iter().zip(&mean).map(|(t, m)| t - m));
        let h = DMatrix::from_row_slice(p, p, &basis.covariance(&model));
        let d = h.cholesky().ok_or_else(no_maximum)?.solve(&(-&g));
        let lambda2 = -g.dot(&d);
        if lambda2 < 1e-24 {
            return Ok(Solution {
                basis,
                beta,
                ln_z,
                model,
                nll,
                iterations: it - 1,
            });
        }
        // Close to the optimum the full step is quadratically convergent and the objective's
        // round-off hides its decrease; further out, backtrack (Armijo).
        let mut t = 1.0;
        loop {
            let trial: Vec<f64> = beta.iter().zip(d.iter()).map(|(b, s)| b + t * s).collect();
            match eval(&trial) {
                Some((n, l, m)) if lambda2 < 1e-12 || n <= nll - 1e-4 * t * lambda2 => {
                    (beta, nll, ln_z, model) = (trial, n, l, m);
                    break;
                }
                _ if t < 1e-10 => return Err(no_maximum_at(&beta)),
                _ => t *= 0.5,
            }
        }
        if beta.iter().any(|b| !b.is_finite() || b.abs() > 1e12) {
            return Err(no_maximum_at(&beta));
        }
    }
    Err(no_maximum_at(&beta))
}

/// Inverse of a symmetric positive-definite matrix (row-major), or an error naming `what`.
fn inverse(a: &[f64], p: usize, what: &str) -> Result<DMatrix<f64>> {
    DMatrix::from_row_slice(p, p, a)
        .cholesky()
        .map(|c| c.inverse())
        .ok_or_else(|| {
            Error::Input(format!(
                "{what} is singular: the data do not fix the f1 form"
            ))
        })
}

/// The maximum-likelihood fit of fluctuating velocities `c`.
pub fn fit(c: &[Vec2], options: &LikelihoodOptions) -> Result<LikelihoodFit> {
    crate::analysis::velocities::check(c, 1)?;
    let [v_lo, v_hi] = options.speed_window;
    if !(v_lo >= 0.0 && v_hi > v_lo && !v_hi.is_nan()) {
        return Err(Error::Input(format!(
            "speed window [{v_lo}, {v_hi}]: need 0 ≤ v_min < v_max"
        )));
    }
    if let Some(j) = options.harmonics.filter(|&j| j > HARMONICS) {
        return Err(Error::Input(format!(
            "{j} harmonics: at most {HARMONICS} (Goldhirsch–Tan's b_i,0 … b_i,6)"
        )));
    }
    let vs = crate::analysis::velocities::scale(c);
    let (lo, hi) = (v_lo / vs, v_hi / vs);
    let (data, m) = Moments::of_data(c, vs, lo, hi, K - 1);
    let inside: Vec<Vec2> = c
        .iter()
        .map(|v| [v[0] / vs, v[1] / vs])
        .filter(|v| (lo..=hi).contains(&v[0].hypot(v[1])))
        .collect();
    let largest = (0..=HARMONICS)
        .take_while(|&j| (6 * j + 2) * MIN_PER_PARAMETER <= m)
        .last()
        .ok_or_else(|| {
            Error::Input(format!(
                "{m} velocities in the speed window [{v_lo}, {v_hi}]: the fit needs at least {}",
                2 * MIN_PER_PARAMETER
            ))
        })?;
    let orders: Vec<usize> = match options.harmonics {
        Some(j) if j > largest => {
            return Err(Error::Input(format!(
                "{m} velocities cannot fix J = {j} harmonics ({} parameters, {MIN_PER_PARAMETER} velocities each)",
                6 * j + 2
            )));
        }
        Some(j) => (0..=j).collect(),
        None => (0..=largest).collect(),
    };
    // Start: the Gaussian of the data's second moments (isotropic part for J = 0).
    let (kxx, kxy, kyy) = (
        data.cos[2][0] + data.cos[2][1],
        data.sin[2][1],
        data.cos[2][0] - data.cos[2][1],
    );
    let det = 0.25 * (kxx * kyy - kxy * kxy);
    if det.is_nan() || det <= 1e-12 {
        return Err(Error::Input(
            "the velocities lie (nearly) on a line: their covariance is singular".into(),
        ));
    }
    let b2_iso = 0.25 * (kxx + kyy) / (2.0 * det);
    let mut beta = vec![0.0, b2_iso];
    let mut solutions: Vec<Solution> = Vec::new();
    let mut selection = Vec::new();
    for &j in &orders {
        let basis = Basis::new(j);
        let start: Vec<f64> = match solutions.last() {
            Some(prev) => basis
                .terms
                .iter()
                .map(|&(i, h)| prev.basis.index(i, h).map_or(0.0, |x| prev.beta[x]))
                .collect(),
            None => beta.clone(),
        };
        let s = newton(basis, &data, start, lo, hi)?;
        let log_likelihood = -(m as f64) * (s.nll + 2.0 * vs.ln());
        selection.push(Candidate {
            harmonics: j,
            log_likelihood,
            bic: -2.0 * log_likelihood + s.basis.len() as f64 * (m as f64).ln(),
        });
        beta.clone_from(&s.beta);
        solutions.push(s);
    }
    let chosen = match options.harmonics {
        Some(_) => solutions.len() - 1,
        None => (0..selection.len())
            .min_by(|&a, &b| selection[a].bic.total_cmp(&selection[b].bic))
            .unwrap_or(0),
    };
    let s = solutions.swap_remove(chosen);
    let p = s.basis.len();
    let hessian = s.basis.covariance(&s.model);
    let h_inv = inverse(&hessian, p, "the Fisher information")?;
    let spread = DMatrix::from_row_slice(p, p, &s.basis.covariance(&data));
    let sandwich = &h_inv * spread * &h_inv / m as f64;
    let fisher = &h_inv / m as f64;
    let misspecification = (0..p)
        .map(|a| (sandwich[(a, a)] / fisher[(a, a)]).sqrt())
        .fold(0.0, f64::max);
    let cov: Vec<f64> = sandwich.transpose().as_slice().to_vec();
    let err = |a: usize| cov[a * p + a].sqrt();

    // Free form, input units: b1 scales as 1/v_s, b2 as 1/v_s², b0,0 shifts by 2 ln v_s.
    let unit = [1.0, 1.0 / vs, 1.0 / (vs * vs)];
    let mut free: [Fourier; 3] = Default::default();
    for (a, &(i, h)) in s.basis.terms.iter().enumerate() {
        let f = &mut free[i];
        match h {
            Harmonic::Cos(k) => (f.cos[k], f.cos_err[k]) = (s.beta[a] * unit[i], err(a) * unit[i]),
            Harmonic::Sin(k) => (f.sin[k], f.sin_err[k]) = (s.beta[a] * unit[i], err(a) * unit[i]),
        }
    }
    // b0,0 = ln Z: its gradient is −E[T].
    let mean = s.basis.means(&s.model);
    let b00_var: f64 = (0..p)
        .map(|a| {
            (0..p)
                .map(|b| mean[a] * cov[a * p + b] * mean[b])
                .sum::<f64>()
        })
        .sum();
    free[0].cos[0] = s.ln_z + 2.0 * vs.ln();
    free[0].cos_err[0] = b00_var.sqrt();

    // Shared-phase form.
    let proj = shared_phase::project(&s.basis, &s.beta, &cov);
    let g = &proj.gamma;
    let gerr = |a: usize| proj.covariance[a * g.len() + a].sqrt();
    let mut form = GtForm::default();
    let mut errs = GtForm::default();
    form.b1[0] = g[0];
    errs.b1[0] = gerr(0);
    form.b2[0] = g[1];
    errs.b2[0] = gerr(1);
    for k in 1..=s.basis.j {
        let o = 2 + 4 * (k - 1);
        form.b0[k] = g[o];
        form.b1[k] = g[o + 1];
        form.b2[k] = g[o + 2];
        errs.b0[k] = gerr(o);
        errs.b1[k] = gerr(o + 1);
        errs.b2[k] = gerr(o + 2);
        form.delta[k - 1] = g[o + 3] / (2.0 * k as f64);
        errs.delta[k - 1] = gerr(o + 3) / (2.0 * k as f64);
    }
    let form = shared_normalization(form, lo, hi)?;
    let form_in = form.scaled(vs);
    let mut errs_in = GtForm {
        b0: errs.b0,
        b1: errs.b1.map(|e| e / vs),
        b2: errs.b2.map(|e| e / (vs * vs)),
        delta: errs.delta,
    };
    errs_in.b0[0] = free[0].cos_err[0];

    // Checks: the stress, and Pearson's χ².
    let stress = |mm: &Moments| {
        let v2 = vs * vs;
        [
            0.5 * (mm.cos[2][0] + mm.cos[2][1]) * v2,
            0.5 * mm.sin[2][1] * v2,
            0.5 * (mm.cos[2][0] - mm.cos[2][1]) * v2,
        ]
    };
    let (stress_data, stress_model) = (stress(&data), stress(&s.model));
    let trace = stress_data[0] + stress_data[2];
    let stress_mismatch = (0..3)
        .map(|a| (stress_model[a] - stress_data[a]).abs() / trace)
        .fold(0.0, f64::max);
    let goodness_of_fit = goodness::pearson(&inside, &s.basis, &s.beta, s.ln_z, lo, hi);
    Ok(LikelihoodFit {
        particles: m,
        speed_window: [v_lo, v_hi],
        velocity_scale: vs,
        harmonics: s.basis.j,
        selection,
        coefficients: Coefficients::new(&form_in, &errs_in),
        free,
        shared_phase_test: ChiSquareTest::new(proj.chi2, 2 * s.basis.j),
        goodness_of_fit,
        misspecification,
        stress_data,
        stress_model,
        stress_mismatch,
        newton_iterations: s.iterations,
    })
}

/// `b_0,0` of a shared-phase form (scaled units) normalizing it over the window.
fn shared_normalization(mut form: GtForm, lo: f64, hi: f64) -> Result<GtForm> {
    let basis = Basis::new(HARMONICS);
    form.b0[0] = 0.0;
    let beta: Vec<f64> = basis
        .terms
        .iter()
        .map(|&(i, h)| {
            let c = [&form.b0, &form.b1, &form.b2][i];
            match h {
                Harmonic::Cos(0) => c[0],
                Harmonic::Cos(k) => c[k] * (2.0 * k as f64 * form.delta[k - 1]).sin(),
                Harmonic::Sin(k) => c[k] * (2.0 * k as f64 * form.delta[k - 1]).cos(),
            }
        })
        .collect();
    let (ln_z, _) = normalization(&basis, &beta, lo, hi).ok_or_else(|| {
        Error::Input("the shared-phase form cannot be normalized (b2(θ) ≤ 0 somewhere)".into())
    })?;
    form.b0[0] = ln_z;
    Ok(form)
}
