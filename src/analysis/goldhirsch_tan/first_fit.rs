//! Steps 6–7: the once-fitted `φ*` and `ψ*` and their analytic derivative `f*`.
//!
//! Goldhirsch–Tan fit `φ` with `(1 − e^{−J})/2π` (`J` a quartic) and `ψ` with saturating
//! single-phase amplitudes `a (1 − e^{−Q(v)}) sin 2p(θ + δ)`. On samples of a known f1 those
//! forms bias `b(θ)` by several statistical errors: a quartic `J` cannot follow the radial
//! distribution of an f1 with `b1 ≠ 0`, and a saturating amplitude cannot follow a harmonic
//! whose cumulative weight changes sign or phase with speed. Here `φ` and each Fourier
//! component of `ψ` (`sin 2pθ` and `cos 2pθ`, counted exactly per particle) are linear
//! combinations of regularized incomplete gamma functions `P(m/2 + 1, a u²)`, whose speed
//! derivatives are `u^{m+1} e^{−a u²}` up to constants: the analytic derivative of the fit
//! is a Gaussian times a polynomial, and the fit is linear least squares.

use super::PSI_TERMS;
use super::cumulative::Cumulative;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};
use statrs::function::gamma::{checked_gamma_lr, gamma};

/// Basis functions per fitted component (on known f1 at M = 10⁶, 5, 6 and 8 functions
/// give the same accuracy within the noise; 10 starts fitting the noise).
pub const DEGREE: usize = 6;

/// Width parameter `a` of the basis relative to the isotropic `1/(2T)` of the scaled data:
/// below one, so that every direction of the data decays faster than the weight.
const WIDTH: f64 = 0.5;

/// `Σ_m c_m P(m/2 + 1, a u²)`.
#[derive(Clone, Debug)]
pub struct Series {
    a: f64,
    c: Vec<f64>,
}

impl Series {
    /// `P(m/2 + 1, a u²)`: 0 at `u = 0`, 1 for `a u² = ∞`, `NaN` outside its domain.
    fn basis(a: f64, m: usize, u: f64) -> f64 {
        let x = a * u * u;
        if x == 0.0 {
            0.0
        } else if x == f64::INFINITY {
            1.0
        } else {
            checked_gamma_lr(m as f64 / 2.0 + 1.0, x).unwrap_or(f64::NAN)
        }
    }

    /// `d/du P(m/2 + 1, a u²) = 2a u (√a u)^m e^{−a u²} / Γ(m/2 + 1)` for `m < DEGREE`.
    fn derivatives(a: f64, u: f64) -> [f64; DEGREE] {
        let x = a.sqrt() * u;
        let mut g = 2.0 * a * u * (-x * x).exp();
        std::array::from_fn(|m| {
            let v = g / gamma(m as f64 / 2.0 + 1.0);
            g *= x;
            v
        })
    }

    fn fit(a: f64, u: &[f64], y: &[f64]) -> Result<Self> {
        let x = DMatrix::from_fn(u.len(), DEGREE, |i, m| Self::basis(a, m, u[i]));
        // nalgebra's SVD panics on an empty matrix and need not converge on non-finite ones.
        if u.len() < DEGREE || u.len() != y.len() || x.iter().chain(y).any(|v| !v.is_finite()) {
            return Err(Error::Input(
                "the cumulative distribution could not be fitted (too few distinct speeds, or \
                 speeds out of range)"
                    .into(),
            ));
        }
        let c = x
            .svd(true, true)
            .solve(&DVector::from_column_slice(y), 1e-13)
            .map_err(|_| Error::Input("the cumulative distribution could not be fitted".into()))?;
        Ok(Self {
            a,
            c: c.as_slice().to_vec(),
        })
    }

    /// The value at `u`.
    pub fn value(&self, u: f64) -> f64 {
        self.c
            .iter()
            .enumerate()
            .map(|(m, c)| c * Self::basis(self.a, m, u))
            .sum()
    }

    /// The derivative, given the basis derivatives at the speed.
    fn derivative(&self, g: &[f64; DEGREE]) -> f64 {
        self.c.iter().zip(g).map(|(c, g)| c * g).sum()
    }
}

/// The first fit (scaled units).
#[derive(Clone, Debug)]
pub struct OnceFitted {
    phi: Series,
    /// `(sin 2pθ, cos 2pθ)` components of `ψ*`, `p = 1..=PSI_TERMS`.
    psi: Vec<(Series, Series)>,
    /// The phase `δ_p` of each harmonic (of its coefficients summed over speed nodes).
    pub phases: [f64; PSI_TERMS],
}

impl OnceFitted {
    /// `φ*(u)`.
    pub fn phi(&self, u: f64) -> f64 {
        self.phi.value(u)
    }

    /// `ψ*(θ, u)`.
    pub fn psi(&self, theta: f64, u: f64) -> f64 {
        self.psi
            .iter()
            .enumerate()
            .map(|(p, (s, c))| {
                let w = 2.0 * (p + 1) as f64;
                s.value(u) * (w * theta).sin() + c.value(u) * (w * theta).cos()
            })
            .sum()
    }

    /// `f*(u, θ) = [φ*'(u) + ∂u∂θ ψ*] / u`.
    pub fn density(&self, u: f64, theta: f64) -> f64 {
        let g = Series::derivatives(self.phi.a, u);
        let mixed: f64 = self
            .psi
            .iter()
            .enumerate()
            .map(|(p, (s, c))| {
                let w = 2.0 * (p + 1) as f64;
                w * (s.derivative(&g) * (w * theta).cos() - c.derivative(&g) * (w * theta).sin())
            })
            .sum();
        (self.phi.derivative(&g) + mixed) / u
    }

    /// Components of `ψ*` in use.
    pub fn terms(&self) -> usize {
        2 * self.psi.len()
    }
}

/// The first fit of counted tables, with the achieved ψ* residuals (below, above the median
/// speed) relative to each speed's largest |ψ| — Goldhirsch–Tan asked for 5% and 1%.
pub fn once_fitted(cum: &Cumulative, m: f64) -> Result<(OnceFitted, [f64; 2])> {
    let grid_u = &cum.grid_u;
    let a = WIDTH;
    let phi = Series::fit(a, grid_u, &cum.phi)?;
    let mut psi = Vec::with_capacity(PSI_TERMS);
    let mut phases = [0.0; PSI_TERMS];
    for p in 0..PSI_TERMS {
        let s: Vec<f64> = cum.fourier.iter().map(|f| f[p].0).collect();
        let c: Vec<f64> = cum.fourier.iter().map(|f| f[p].1).collect();
        phases[p] = c.iter().sum::<f64>().atan2(s.iter().sum()) / (2.0 * (p + 1) as f64);
        psi.push((Series::fit(a, grid_u, &s)?, Series::fit(a, grid_u, &c)?));
    }
    let once = OnceFitted { phi, psi, phases };
    let noise = super::NOISE_FACTOR / m.sqrt();
    let median = cum.quantile(0.5);
    let mut worst = [0.0f64; 2];
    for (k, &u) in grid_u.iter().enumerate() {
        let row = cum.psi_row(k);
        let scale = row.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if scale <= noise {
            continue;
        }
        let r = row
            .iter()
            .zip(&cum.grid_t)
            .map(|(v, &t)| (once.psi(t, u) - v).abs())
            .fold(0.0f64, f64::max)
            / scale;
        let side = usize::from(u > median);
        worst[side] = worst[side].max(r);
    }
    Ok((once, worst))
}
