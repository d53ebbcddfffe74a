//! The fit's fixed choices (grid, term counts, the second fit's range) and what it returns: options, coefficients, tables.

use crate::analysis::f1_form::Coefficients;
use serde::Serialize;

/// Speed nodes of the cumulative grid.
pub const SPEED_NODES: usize = 48;
/// Angle intervals of the cumulative grid (nodes at `2π l / L`, `l = 0..=L`).
pub const ANGLE_NODES: usize = 64;
/// Harmonics of the second fit, `b_i(θ) = b_i0 + Σ_{j≤6} b_ij sin 2j(θ + δ_j)`.
pub use crate::analysis::f1_form::HARMONICS;
/// At most this many `ψ*` terms `A_p(v) sin 2p(θ + δ)`.
pub const PSI_TERMS: usize = 4;
/// Speed quantiles between which the second fit is made. Measured on samples of known f1
/// (isotropic and anisotropic Gaussians, a GT-like f1 with b1 ≠ 0; 10 samples of 10⁶ each):
/// widening the range from 5–80% to 2–90% lowers the rms error of `b1(θ)`, `b2(θ)` by
/// 1.3–1.6× with no bias detectable in any coefficient; above 90% the sparse tail's `f*`
/// biases the harmonics of the anisotropic Gaussian (by ~1σ per sample at 95%, and the errors
/// grow again at 98%).
pub const SECOND_FIT_RANGE: (f64, f64) = (0.02, 0.9);
/// A ψ* term is kept when its large-speed amplitude exceeds this over √M.
pub const NOISE_FACTOR: f64 = 0.25;

/// Options of a fit.
#[derive(Clone, Copy, Debug)]
pub struct FitOptions {
    /// Bootstrap replicates (resampling particles) for the errors; 0 for the coefficients
    /// alone (errors NaN), 1 is an error. With the feature `parallel` they are fitted on all
    /// cores; the result does not depend on the number of threads.
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            bootstrap: 16,
            seed: 1,
        }
    }
}

/// The fitted distribution and its checks; `fit.json` is this, serialized.
#[derive(Clone, Debug, Serialize)]
pub struct Fit {
    /// Particles in the window.
    pub particles: usize,
    /// Velocity scale `v_s = √⟨|c|²⟩` used internally.
    pub velocity_scale: f64,
    /// The coefficients; errors are the bootstrap spread (NaN without a bootstrap).
    #[serde(flatten)]
    pub coefficients: Coefficients,
    /// Phases `δ_p` of the first fit's `ψ*` harmonics `p = 1…4`.
    pub psi_phases: [f64; PSI_TERMS],
    /// `ψ*` components fitted: `sin 2pθ` and `cos 2pθ` of each harmonic `p ≤ 4` (Goldhirsch
    /// and Tan chose terms by a tolerance; here all are fitted and `psi_residual` reports it).
    pub psi_terms: usize,
    /// Basis functions `P(m/2 + 1, a v²)` of the first fit (the Akaike-weighted mean over
    /// the sizes averaged) for `φ*` and each `ψ*` component (`sin 2θ`, `cos 2θ`, `sin 4θ`, …).
    pub first_fit_basis: Vec<f64>,
    /// Largest `|ψ* − ψ|` relative to `max_θ |ψ|` below and above the median speed (the
    /// tolerance is met when these are ≤ 0.05 and ≤ 0.01).
    pub psi_residual: [f64; 2],
    /// Kinetic stress `⟨c_a c_b⟩` of the data, `[xx, xy, yy]`.
    pub stress_data: [f64; 3],
    /// The same from `f*` (once-fitted).
    pub stress_once_fitted: [f64; 3],
    /// The same from `f**` (twice-fitted).
    pub stress_twice_fitted: [f64; 3],
    /// rms of `ln f* − ln f_R` over the fitted speeds and all angles (generalized Gaussian).
    pub rms_ln_once_minus_gaussian: f64,
    /// rms of `ln f* − ln f_M` (isotropic Maxwellian at the data's temperature).
    pub rms_ln_once_minus_maxwellian: f64,
    /// Speed range `[v_lo, v_hi]` of the second fit (input units).
    pub speed_range: [f64; 2],
}

/// Intermediate arrays of a fit, for output and plots (scaled speeds `u = v / v_s`).
#[derive(Clone, Debug, Default)]
pub struct Tables {
    /// Speed nodes `u_k`, `k = 1..=K`.
    pub speeds: Vec<f64>,
    /// Angle nodes `θ_l`, `l = 0..=L`.
    pub angles: Vec<f64>,
    /// `h(u_k, θ_l)`, `(K, L+1)` row-major.
    pub h: Vec<f64>,
    /// `φ(u_k)` data and fit.
    pub phi: Vec<[f64; 2]>,
    /// `ψ(θ_l, u_k)` data and fit, `(K, L+1)`.
    pub psi: Vec<[f64; 2]>,
    /// `f*(u_k, θ_l)`, `(K, L)` (scaled units).
    pub f_once: Vec<f64>,
    /// `b_i(θ_l)` data and harmonic fit, `(L, 3, 2)`.
    pub b_theta: Vec<[[f64; 2]; 3]>,
}
