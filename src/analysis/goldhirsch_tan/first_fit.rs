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
//!
//! A basis of fixed size still leaves an approximation error that does not shrink with the
//! sample (on an isotropic Gaussian, six functions biased `b2,0` by 0.6% and `b1,0` by 0.010,
//! 2.8σ of the mean over 20 samples of 10⁶). So each component is fitted to its counted shell
//! increments weighted by their multinomial variances — the generalized least squares of the
//! cumulative — for every basis size up to [`MAX_BASIS`], and the sizes are averaged with
//! Akaike weights: the basis grows with the data, its error stays below the noise, and the
//! fit stays a smooth function of the data.

use super::cumulative::{Cumulative, Shells};
use super::model::{NOISE_FACTOR, PSI_TERMS};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};
use statrs::function::gamma::checked_gamma_lr;

/// Largest number of basis functions per fitted component.
pub const MAX_BASIS: usize = 12;

/// Width parameter `a` of the basis relative to the isotropic `1/(2T)` of the scaled data:
/// below one, so that every direction of the data decays faster than the weight.
const WIDTH: f64 = 0.5;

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

/// `d/du P(m/2 + 1, a u²) = 2a u (√a u)^m e^{−a u²} / Γ(m/2 + 1)`, `m < MAX_BASIS`.
fn derivatives(a: f64, u: f64) -> [f64; MAX_BASIS] {
    let x = a.sqrt() * u;
    let g = 2.0 * a * u * (-x * x).exp();
    // 1/Γ(m/2 + 1) by Γ(s + 1) = s Γ(s) from Γ(1) = 1 and Γ(3/2) = √π/2.
    let mut inv_gamma = [1.0, 2.0 / std::f64::consts::PI.sqrt()];
    let mut power = g;
    std::array::from_fn(|m| {
        if m >= 2 {
            inv_gamma[m % 2] /= m as f64 / 2.0;
        }
        let v = power * inv_gamma[m % 2];
        power *= x;
        v
    })
}

/// `Σ_m c_m P(m/2 + 1, a u²)` with as many terms as the data support.
#[derive(Clone, Debug)]
pub struct Series {
    c: Vec<f64>,
    /// The Akaike-weighted mean basis size.
    size: f64,
}

impl Series {
    /// The fit of counted shells: generalized least squares of the increments
    /// `Σ_m c_m [P_m(u_k) − P_m(u_{k−1})]` for each basis size, the one of least AIC kept.
    /// `nodes[k][m] = P_m(u_k)`.
    fn fit(nodes: &[[f64; MAX_BASIS]], shells: &Shells) -> Result<Self> {
        let k_n = nodes.len();
        let failed = || {
            Error::Input(
                "the cumulative distribution could not be fitted (too few distinct speeds, or \
                 speeds out of range)"
                    .into(),
            )
        };
        let sd: Vec<f64> = shells.variance.iter().map(|v| v.sqrt()).collect();
        let full = DMatrix::from_fn(k_n, MAX_BASIS, |k, m| {
            let below = if k > 0 { nodes[k - 1][m] } else { 0.0 };
            (nodes[k][m] - below) / sd[k]
        });
        let y = DVector::from_iterator(k_n, shells.increment.iter().zip(&sd).map(|(d, s)| d / s));
        // nalgebra's SVD panics on an empty matrix and need not converge on non-finite ones.
        if k_n <= MAX_BASIS
            || shells.increment.len() != k_n
            || full.iter().chain(y.iter()).any(|v| !v.is_finite())
        {
            return Err(failed());
        }
        // Each basis size's fit and AIC; the sizes are averaged with Akaike weights
        // `e^{−ΔAIC/2}` rather than the best one picked, so that the fit is a smooth function
        // of the data (a picked size jumps from sample to sample, and a bootstrap then
        // under-estimates the spread).
        let fits: Vec<(f64, DVector<f64>)> = (1..=MAX_BASIS)
            .filter_map(|d| {
                let x = full.columns(0, d).into_owned();
                let c = x.clone().svd(true, true).solve(&y, 1e-13).ok()?;
                let aic = (&x * &c - &y).norm_squared() + 2.0 * d as f64;
                aic.is_finite().then_some((aic, c))
            })
            .collect();
        if fits.is_empty() {
            return Err(failed());
        }
        let least = fits.iter().map(|f| f.0).fold(f64::INFINITY, f64::min);
        let weights: Vec<f64> = fits.iter().map(|f| (-(f.0 - least) / 2.0).exp()).collect();
        let total: f64 = weights.iter().sum();
        let mut c = vec![0.0; MAX_BASIS];
        let mut size = 0.0;
        for ((_, cd), w) in fits.iter().zip(&weights) {
            for (a, b) in c.iter_mut().zip(cd.iter()) {
                *a += w / total * b;
            }
            size += w / total * cd.len() as f64;
        }
        Ok(Self { c, size })
    }

    /// The value at `u` for basis width `a`.
    fn value(&self, a: f64, u: f64) -> f64 {
        self.c
            .iter()
            .enumerate()
            .map(|(m, c)| c * basis(a, m, u))
            .sum()
    }

    /// The derivative, given the basis derivatives at the speed.
    fn derivative(&self, g: &[f64; MAX_BASIS]) -> f64 {
        self.c.iter().zip(g).map(|(c, g)| c * g).sum()
    }

    /// The Akaike-weighted mean number of basis functions.
    pub fn size(&self) -> f64 {
        self.size
    }
}

/// The first fit (scaled units).
#[derive(Clone, Debug)]
pub struct OnceFitted {
    /// Width of the basis.
    a: f64,
    phi: Series,
    /// `(sin 2pθ, cos 2pθ)` components of `ψ*`, `p = 1..=PSI_TERMS`.
    psi: Vec<(Series, Series)>,
    /// The phase `δ_p` of each harmonic (of its coefficients summed over speed nodes).
    pub phases: [f64; PSI_TERMS],
}

impl OnceFitted {
    /// `φ*(u)`.
    pub fn phi(&self, u: f64) -> f64 {
        self.phi.value(self.a, u)
    }

    /// The `(sin 2pθ, cos 2pθ)` coefficients of `ψ*` at `u`.
    fn psi_components(&self, u: f64) -> Vec<(f64, f64)> {
        self.psi
            .iter()
            .map(|(s, c)| (s.value(self.a, u), c.value(self.a, u)))
            .collect()
    }

    /// `ψ*(θ, u)` from its components at `u`.
    fn psi_from(components: &[(f64, f64)], theta: f64) -> f64 {
        components
            .iter()
            .enumerate()
            .map(|(p, (s, c))| {
                let w = 2.0 * (p + 1) as f64;
                s * (w * theta).sin() + c * (w * theta).cos()
            })
            .sum()
    }

    /// `ψ*(θ, u)`.
    pub fn psi(&self, theta: f64, u: f64) -> f64 {
        Self::psi_from(&self.psi_components(u), theta)
    }

    /// `f*(u, θ) = [φ*'(u) + ∂u∂θ ψ*] / u`.
    pub fn density(&self, u: f64, theta: f64) -> f64 {
        let g = derivatives(self.a, u);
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

    /// The Akaike-weighted mean basis size of `φ*` and of each `ψ*` component (`sin 2θ`,
    /// `cos 2θ`, `sin 4θ`, …).
    pub fn basis_sizes(&self) -> Vec<f64> {
        std::iter::once(self.phi.size())
            .chain(self.psi.iter().flat_map(|(s, c)| [s.size(), c.size()]))
            .collect()
    }
}

/// The first fit of counted tables, with the achieved ψ* residuals (below, above the median
/// speed) relative to each speed's largest |ψ| — Goldhirsch–Tan asked for 5% and 1%.
pub fn once_fitted(cum: &Cumulative, m: f64) -> Result<(OnceFitted, [f64; 2])> {
    let grid_u = &cum.grid_u;
    let a = WIDTH;
    let nodes: Vec<[f64; MAX_BASIS]> = grid_u
        .iter()
        .map(|&u| std::array::from_fn(|k| basis(a, k, u)))
        .collect();
    // φ = (fraction below) / 2π.
    let mut phi = Series::fit(&nodes, &cum.phi_shells)?;
    phi.c
        .iter_mut()
        .for_each(|c| *c /= 2.0 * std::f64::consts::PI);
    let mut psi = Vec::with_capacity(PSI_TERMS);
    let mut phases = [0.0; PSI_TERMS];
    for (p, (s, c)) in cum.fourier.iter().enumerate() {
        let total = |sh: &Shells| sh.cumulative().iter().sum::<f64>();
        phases[p] = total(c).atan2(total(s)) / (2.0 * (p + 1) as f64);
        psi.push((Series::fit(&nodes, s)?, Series::fit(&nodes, c)?));
    }
    let once = OnceFitted {
        a,
        phi,
        psi,
        phases,
    };
    let noise = NOISE_FACTOR / m.sqrt();
    let mut worst = [0.0f64; 2];
    for (k, &u) in grid_u.iter().enumerate() {
        let row = cum.psi_row(k);
        let scale = row.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if scale <= noise {
            continue;
        }
        let components = once.psi_components(u);
        let r = row
            .iter()
            .zip(&cum.grid_t)
            .map(|(v, &t)| (OnceFitted::psi_from(&components, t) - v).abs())
            .fold(0.0f64, f64::max)
            / scale;
        let side = usize::from(u > cum.median);
        worst[side] = worst[side].max(r);
    }
    Ok((once, worst))
}
