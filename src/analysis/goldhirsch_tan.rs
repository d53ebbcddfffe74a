//! Goldhirsch & Tan's cumulative-distribution fit of the single-particle velocity
//! distribution `f1 = exp(−b0 − b1 v − b2 v²)` with Fourier harmonics (`PHYSICS.md` §5).
//!
//! Velocities are scaled by `v_s = √⟨|c|²⟩` for the numerics; every coefficient is reported
//! in the units of the input (`b0` carries the normalization `∫ f d²c = 1`).

use super::least_squares::{fit, linear};
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use rand::RngExt;
use serde::Serialize;
use super::velocities::Window;
use std::f64::consts::PI;

/// Speed nodes of the cumulative grid.
pub const SPEED_NODES: usize = 48;
/// Angle intervals of the cumulative grid (nodes at `2π l / L`, `l = 0..=L`).
pub const ANGLE_NODES: usize = 64;
/// Harmonics of the second fit, `b_i(θ) = b_i0 + Σ_{j≤6} b_ij sin 2j(θ + δ_j)`.
pub use super::f1_form::HARMONICS;
/// At most this many `ψ*` terms `A_p(v) sin 2p(θ + δ)`.
pub const PSI_TERMS: usize = 4;
/// Speed quantiles between which the second fit is made: `f*` is reliable there; beyond,
/// the saturating amplitudes `A_p(v)` of `ψ*` lose the tail's anisotropy (Goldhirsch & Tan
/// note that `f**` underestimates the tail).
pub const SECOND_FIT_RANGE: (f64, f64) = (0.05, 0.8);
/// A ψ* term is kept when its large-speed amplitude exceeds this over √M.
pub const NOISE_FACTOR: f64 = 0.25;
/// Alternative speed ranges whose spread is added to the bootstrap error (the method's own
/// sensitivity, which resampling cannot see).
pub const SYSTEMATIC_RANGES: [(f64, f64); 3] = [(0.05, 0.7), (0.1, 0.8), (0.05, 0.9)];

/// Options of a fit.
#[derive(Clone, Copy, Debug)]
pub struct FitOptions {
    /// Bootstrap replicates (resampling particles) for the statistical part of the errors.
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
    /// The density and temperature windows the velocities came from (`None` for a plain array).
    pub window: Option<[Window; 2]>,
    /// Velocity scale `v_s = √⟨|c|²⟩` used internally.
    pub velocity_scale: f64,
    /// `b0` coefficients `b_0,0 … b_0,6`.
    pub b0: [f64; 7],
    /// Standard errors of `b0`: bootstrap ⊕ spread over alternative second-fit speed ranges.
    pub b0_err: [f64; 7],
    /// `b1` coefficients.
    pub b1: [f64; 7],
    /// Errors of `b1`.
    pub b1_err: [f64; 7],
    /// `b2` coefficients.
    pub b2: [f64; 7],
    /// Errors of `b2`.
    pub b2_err: [f64; 7],
    /// Shared phases `δ_1 … δ_6` of the harmonics.
    pub delta: [f64; HARMONICS],
    /// Errors of the phases.
    pub delta_err: [f64; HARMONICS],
    /// Phase `δ` of the first fit's `ψ*`.
    pub psi_phase: f64,
    /// `ψ*` terms used: the fewest meeting Goldhirsch–Tan's tolerance (1% at speeds above
    /// the median, 5% below) among those whose amplitude exceeds the counting noise.
    pub psi_terms: usize,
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

/// The first fit (scaled units).
#[derive(Clone, Debug)]
struct OnceFitted {
    j: [f64; 3],
    delta: f64,
    a: [f64; PSI_TERMS],
    d: [[f64; 5]; PSI_TERMS],
    terms: usize,
}

impl OnceFitted {
    fn phi(&self, u: f64) -> f64 {
        (1.0 - (-jpoly(&self.j, u)).exp()) / (2.0 * PI)
    }
    fn amplitude(&self, p: usize, u: f64) -> f64 {
        self.a[p] * (1.0 - (-qpoly(&self.d[p], u)).exp())
    }
    fn psi(&self, theta: f64, u: f64) -> f64 {
        (0..self.terms)
            .map(|p| self.amplitude(p, u) * (2.0 * (p + 1) as f64 * (theta + self.delta)).sin())
            .sum()
    }
    /// `f*(u, θ) = [φ*'(u) + ∂u∂θ ψ*] / u`, normalized so that `∫∫ f u du dθ = 1`.
    fn density(&self, u: f64, theta: f64) -> f64 {
        let j = jpoly(&self.j, u);
        let dj = 2.0 * self.j[0] * u + 3.0 * self.j[1] * u * u + 4.0 * self.j[2] * u.powi(3);
        let mut s = dj * (-j).exp() / (2.0 * PI);
        for p in 0..self.terms {
            let q = qpoly(&self.d[p], u);
            let d = &self.d[p];
            let dq = 2.0 * d[0] * u
                + 3.0 * d[1] * u * u
                + 4.0 * d[2] * u.powi(3)
                + 5.0 * d[3] * u.powi(4)
                + 6.0 * d[4] * u.powi(5);
            let k = 2.0 * (p + 1) as f64;
            s += k * self.a[p] * dq * (-q).exp() * (k * (theta + self.delta)).cos();
        }
        s / u
    }
}

fn jpoly(j: &[f64; 3], u: f64) -> f64 {
    u * u * (j[0] + u * (j[1] + u * j[2]))
}

fn qpoly(d: &[f64; 5], u: f64) -> f64 {
    u * u * (d[0] + u * (d[1] + u * (d[2] + u * (d[3] + u * d[4]))))
}

fn phi_model(p: &[f64], u: f64) -> f64 {
    (1.0 - (-jpoly(&[p[0], p[1], p[2]], u)).exp()) / (2.0 * PI)
}

fn amplitude_model(p: &[f64], u: f64) -> f64 {
    p[0] * (1.0 - (-qpoly(&[p[1], p[2], p[3], p[4], p[5]], u)).exp())
}

/// The fit of fluctuating velocities `c` (already relative to their local mean).
pub fn fit_velocities(c: &[Vec2], options: FitOptions) -> Result<(Fit, Tables)> {
    super::velocities::check(c, super::velocities::MIN_PARTICLES)?;
    let (mut fit0, tables) = fit_once(c, SECOND_FIT_RANGE)?;
    let mut rng = crate::init::rng(options.seed);
    let mut reps: Vec<Fit> = Vec::new();
    for _ in 0..options.bootstrap {
        let sample: Vec<Vec2> = (0..c.len())
            .map(|_| c[rng.random_range(0..c.len())])
            .collect();
        if let Ok((f, _)) = fit_once(&sample, SECOND_FIT_RANGE) {
            reps.push(align(f, &fit0));
        }
    }
    // Systematic part: the spread of the coefficients when the second fit's speed range moves.
    let variants: Vec<Fit> = SYSTEMATIC_RANGES
        .iter()
        .filter_map(|&r| fit_once(c, r).ok().map(|(f, _)| align(f, &fit0)))
        .collect();
    let syst = |get: &dyn Fn(&Fit) -> f64| {
        variants
            .iter()
            .map(|f| (get(f) - get(&fit0)).abs())
            .fold(0.0, f64::max)
    };
    // Without a bootstrap the errors are the systematic part alone (a lower bound).
    let sd = |get: &dyn Fn(&Fit) -> f64| {
        if reps.len() < 2 {
            return 0.0;
        }
        let m = reps.iter().map(get).sum::<f64>() / reps.len() as f64;
        (reps.iter().map(|f| (get(f) - m).powi(2)).sum::<f64>() / (reps.len() - 1) as f64).sqrt()
    };
    let error = |get: &dyn Fn(&Fit) -> f64| sd(get).hypot(syst(get));
    let errors = |coef: fn(&Fit) -> &[f64; 7]| -> [f64; 7] {
        std::array::from_fn(|k| error(&|f| coef(f)[k]))
    };
    let (b0_err, b1_err, b2_err) = (errors(|f| &f.b0), errors(|f| &f.b1), errors(|f| &f.b2));
    let delta_err = std::array::from_fn(|k| error(&|f| f.delta[k]));
    fit0.b0_err = b0_err;
    fit0.b1_err = b1_err;
    fit0.b2_err = b2_err;
    fit0.delta_err = delta_err;
    Ok((fit0, tables))
}

/// Expresses a replicate's harmonics in the reference's phase convention, so that bootstrap
/// spreads are not inflated by equivalent representations: `b sin 2j(θ + δ)` equals
/// `(−1)^k b sin 2j(θ + δ + kπ/2j)`.
fn align(mut f: Fit, reference: &Fit) -> Fit {
    for j in 0..HARMONICS {
        let step = PI / (2.0 * (j + 1) as f64);
        let k = ((reference.delta[j] - f.delta[j]) / step).round();
        f.delta[j] += k * step;
        if (k as i64).rem_euclid(2) == 1 {
            f.b0[j + 1] = -f.b0[j + 1];
            f.b1[j + 1] = -f.b1[j + 1];
            f.b2[j + 1] = -f.b2[j + 1];
        }
    }
    f
}

fn fit_once(c: &[Vec2], range: (f64, f64)) -> Result<(Fit, Tables)> {
    let m = c.len() as f64;
    let vs = super::velocities::scale(c);
    let polar: Vec<(f64, f64)> = c
        .iter()
        .map(|v| {
            let u = (v[0] * v[0] + v[1] * v[1]).sqrt() / vs;
            let t = v[1].atan2(v[0]);
            (u, if t < 0.0 { t + 2.0 * PI } else { t })
        })
        .collect();
    let mut speeds: Vec<f64> = polar.iter().map(|p| p.0).collect();
    speeds.sort_by(f64::total_cmp);
    let quantile = |q: f64| speeds[((speeds.len() - 1) as f64 * q) as usize];
    let (k_n, l_n) = (SPEED_NODES, ANGLE_NODES);
    let u_max = quantile(0.999);
    let du = u_max / k_n as f64;
    let grid_u: Vec<f64> = (1..=k_n).map(|k| k as f64 * du).collect();
    let grid_t: Vec<f64> = (0..=l_n)
        .map(|l| 2.0 * PI * l as f64 / l_n as f64)
        .collect();

    // h(u_k, θ_l) by counting: a histogram, then cumulative sums in both directions.
    let mut hist = vec![0.0; k_n * l_n];
    for &(u, t) in &polar {
        let k = (u / du) as usize;
        if k < k_n {
            let l = ((t / (2.0 * PI) * l_n as f64) as usize).min(l_n - 1);
            hist[k * l_n + l] += 1.0;
        }
    }
    let mut h = vec![0.0; k_n * (l_n + 1)];
    for k in 0..k_n {
        for l in 1..=l_n {
            let below = if k > 0 {
                h[(k - 1) * (l_n + 1) + l] - h[(k - 1) * (l_n + 1) + l - 1]
            } else {
                0.0
            };
            h[k * (l_n + 1) + l] = h[k * (l_n + 1) + l - 1] + below + hist[k * l_n + l - 1] / m;
        }
    }
    let h_at = |k: usize, l: usize| h[k * (l_n + 1) + l];
    let phi: Vec<f64> = (0..k_n).map(|k| h_at(k, l_n) / (2.0 * PI)).collect();
    let mut psi = vec![0.0; k_n * (l_n + 1)];
    for k in 0..k_n {
        // Trapezoid rule for (1/2π)∫ h dθ over the nodes.
        let mean = (0..l_n)
            .map(|l| 0.5 * (h_at(k, l) + h_at(k, l + 1)))
            .sum::<f64>()
            / l_n as f64;
        for l in 0..=l_n {
            psi[k * (l_n + 1) + l] = h_at(k, l) - mean + (PI - grid_t[l]) * phi[k];
        }
    }

    // φ* = (1 − e^{−J})/2π: linear fit of −ln(1 − 2πφ) = J for a start, then LM on φ.
    let lin: Vec<(f64, f64)> = grid_u
        .iter()
        .zip(&phi)
        .filter(|(_, p)| 2.0 * PI * **p < 0.999 && **p > 0.0)
        .map(|(&u, &p)| (u, -(1.0 - 2.0 * PI * p).ln()))
        .collect();
    let (lx, ly): (Vec<f64>, Vec<f64>) = lin.iter().copied().unzip();
    let start = linear(
        &[|u| u * u, |u| u.powi(3), |u| u.powi(4)],
        &lx,
        &ly,
        &vec![1.0; lx.len()],
    )
    .ok_or_else(|| {
        Error::Input("the speed distribution could not be fitted (degenerate data)".into())
    })?;
    let (jp, _) = fit(phi_model, &grid_u, &phi, &vec![1.0; k_n], &start);

    // ψ*: the phase δ from the first harmonic, then each amplitude A_p(u) along it.
    let proj = |k: usize, p: usize| -> (f64, f64) {
        let w = 2.0 * p as f64;
        let (mut s, mut co) = (0.0, 0.0);
        for l in 0..l_n {
            let v = psi[k * (l_n + 1) + l];
            s += v * (w * grid_t[l]).sin();
            co += v * (w * grid_t[l]).cos();
        }
        (2.0 * s / l_n as f64, 2.0 * co / l_n as f64)
    };
    let (ss, cc) = (0..k_n)
        .map(|k| proj(k, 1))
        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    let delta = 0.5 * cc.atan2(ss);
    // A cumulative fraction at one node has a standard deviation of at most ½/√M.
    let noise = NOISE_FACTOR / m.sqrt();
    let mut once = OnceFitted {
        j: [jp[0], jp[1], jp[2]],
        delta,
        a: [0.0; PSI_TERMS],
        d: [[0.0; 5]; PSI_TERMS],
        terms: 0,
    };
    for p in 0..PSI_TERMS {
        let w = 2.0 * (p + 1) as f64;
        let amp: Vec<f64> = (0..k_n)
            .map(|k| {
                let (s, co) = proj(k, p + 1);
                s * (w * delta).cos() + co * (w * delta).sin()
            })
            .collect();
        let a_inf = amp[k_n - 4..].iter().sum::<f64>() / 4.0;
        if a_inf.abs() < noise {
            continue;
        }
        let lin: Vec<(f64, f64)> = grid_u
            .iter()
            .zip(&amp)
            .filter(|(_, a)| (**a / a_inf) > 0.0 && (**a / a_inf) < 0.98)
            .map(|(&u, &a)| (u, -(1.0 - a / a_inf).ln()))
            .collect();
        let (lx, ly): (Vec<f64>, Vec<f64>) = lin.iter().copied().unzip();
        let mut start = vec![a_inf];
        if lx.len() >= 5 {
            let basis: [fn(f64) -> f64; 5] = [
                |u| u * u,
                |u| u.powi(3),
                |u| u.powi(4),
                |u| u.powi(5),
                |u| u.powi(6),
            ];
            start.extend(
                linear(&basis, &lx, &ly, &vec![1.0; lx.len()])
                    .unwrap_or(vec![1.0, 0.0, 0.0, 0.0, 0.0]),
            );
        } else {
            start.extend([1.0, 0.0, 0.0, 0.0, 0.0]);
        }
        let (q, _) = fit(amplitude_model, &grid_u, &amp, &vec![1.0; k_n], &start);
        once.a[p] = q[0];
        once.d[p] = [q[1], q[2], q[3], q[4], q[5]];
        once.terms = once.terms.max(p + 1);
    }
    // Goldhirsch–Tan's rule: the fewest terms with ψ* within 1% of ψ at large speeds and 5%
    // at small ones (relative to each speed's largest |ψ|); all fitted terms if none meets it.
    let median = quantile(0.5);
    let candidate = once.clone();
    let residuals = |terms: usize| -> [f64; 2] {
        let trial = OnceFitted {
            terms,
            ..candidate.clone()
        };
        let mut worst = [0.0f64; 2];
        for k in 0..k_n {
            let row = &psi[k * (l_n + 1)..(k + 1) * (l_n + 1)];
            let scale = row.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if scale <= noise {
                continue;
            }
            let r = (0..=l_n)
                .map(|l| (trial.psi(grid_t[l], grid_u[k]) - row[l]).abs())
                .fold(0.0f64, f64::max)
                / scale;
            let side = usize::from(grid_u[k] > median);
            worst[side] = worst[side].max(r);
        }
        worst
    };
    let fitted = once.terms;
    once.terms = (1..=fitted)
        .find(|&t| {
            let r = residuals(t);
            r[0] <= 0.05 && r[1] <= 0.01
        })
        .unwrap_or(fitted);
    let psi_residual = residuals(once.terms);

    // Second fit: −ln f*(u, θ) = b0 + b1 u + b2 u² between two speed quantiles.
    let (u_lo, u_hi) = (quantile(range.0), quantile(range.1));
    let us: Vec<f64> = (0..40)
        .map(|i| u_lo + (u_hi - u_lo) * i as f64 / 39.0)
        .collect();
    let mut b_theta = vec![[0.0; 3]; l_n];
    for (l, bt) in b_theta.iter_mut().enumerate() {
        let pts: Vec<(f64, f64)> = us
            .iter()
            .map(|&u| (u, once.density(u, grid_t[l])))
            .filter(|p| p.1 > 0.0 && p.1.is_finite())
            .map(|(u, f)| (u, -f.ln()))
            .collect();
        let (x, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        let c =
            linear(&[|_| 1.0, |u| u, |u| u * u], &x, &y, &vec![1.0; x.len()]).ok_or_else(|| {
                Error::Input(
                    "the once-fitted distribution is not positive over the fitted speeds".into(),
                )
            })?;
        *bt = [c[0], c[1], c[2]];
    }
    // Harmonics with phases shared by b0, b1, b2: per j, the rank-one fit of (α_ij, β_ij).
    let mut coef = [[0.0; 7]; 3];
    let mut deltas = [0.0; HARMONICS];
    for i in 0..3 {
        coef[i][0] = b_theta.iter().map(|b| b[i]).sum::<f64>() / l_n as f64;
    }
    for j in 1..=HARMONICS {
        let w = 2.0 * j as f64;
        let mut ab = [[0.0; 2]; 3];
        for (l, bt) in b_theta.iter().enumerate() {
            for i in 0..3 {
                ab[i][0] += 2.0 * bt[i] * (w * grid_t[l]).sin() / l_n as f64;
                ab[i][1] += 2.0 * bt[i] * (w * grid_t[l]).cos() / l_n as f64;
            }
        }
        // Maximize Σ_i (α_i cos φ + β_i sin φ)²: principal axis of the 2×2 scatter.
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for v in &ab {
            sxx += v[0] * v[0];
            sxy += v[0] * v[1];
            syy += v[1] * v[1];
        }
        let phi = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        for i in 0..3 {
            coef[i][j] = ab[i][0] * phi.cos() + ab[i][1] * phi.sin();
        }
        deltas[j - 1] = phi / w;
    }
    // Back to input units: f(c) = f̃(c/v_s)/v_s².
    let mut b0 = coef[0];
    b0[0] += 2.0 * vs.ln();
    let b1 = coef[1].map(|b| b / vs);
    let b2 = coef[2].map(|b| b / (vs * vs));
    let twice = |u: f64, t: f64| -> f64 {
        let b = |i: usize| {
            coef[i][0]
                + (1..=HARMONICS)
                    .map(|j| coef[i][j] * (2.0 * j as f64 * (t + deltas[j - 1])).sin())
                    .sum::<f64>()
        };
        (-(b(0) + b(1) * u + b(2) * u * u)).exp()
    };

    // Checks: kinetic stress ⟨c_a c_b⟩ from the data, f* and f**; ln f* against f_R and f_M.
    let mut data = [0.0; 3];
    for v in c {
        data[0] += v[0] * v[0] / m;
        data[1] += v[0] * v[1] / m;
        data[2] += v[1] * v[1] / m;
    }
    let moment = |f: &dyn Fn(f64, f64) -> f64, u_top: f64| -> [f64; 3] {
        let (nu, nt) = (600, 128);
        let (hu, ht) = (u_top / nu as f64, 2.0 * PI / nt as f64);
        let mut s = [0.0; 3];
        for a in 0..nu {
            let u = (a as f64 + 0.5) * hu;
            for b in 0..nt {
                let t = (b as f64 + 0.5) * ht;
                let w = f(u, t) * u * u * u * hu * ht * vs * vs;
                s[0] += w * t.cos() * t.cos();
                s[1] += w * t.cos() * t.sin();
                s[2] += w * t.sin() * t.sin();
            }
        }
        s
    };
    let stress_once = moment(&|u, t| once.density(u, t), grid_u[k_n - 1]);
    let stress_twice = moment(&twice, 3.0 * u_max);
    let k = [
        data[0] / (vs * vs),
        data[1] / (vs * vs),
        data[2] / (vs * vs),
    ];
    let det = k[0] * k[2] - k[1] * k[1];
    let gauss = |u: f64, t: f64| {
        let (x, y) = (u * t.cos(), u * t.sin());
        (-(0.5 * (k[2] * x * x - 2.0 * k[1] * x * y + k[0] * y * y) / det)).exp()
            / (2.0 * PI * det.sqrt())
    };
    let temp = 0.5 * (k[0] + k[2]);
    let maxwell = |u: f64, _t: f64| (-(u * u) / (2.0 * temp)).exp() / (2.0 * PI * temp);
    let rms = |g: &dyn Fn(f64, f64) -> f64| {
        let (mut s, mut n) = (0.0, 0.0);
        for &u in &us {
            for &t in &grid_t[..l_n] {
                let f = once.density(u, t);
                if f > 0.0 {
                    s += (f.ln() - g(u, t).ln()).powi(2);
                    n += 1.0;
                }
            }
        }
        (s / n).sqrt()
    };

    let tables = Tables {
        speeds: grid_u.clone(),
        angles: grid_t.clone(),
        h: h.clone(),
        phi: (0..k_n).map(|k| [phi[k], once.phi(grid_u[k])]).collect(),
        psi: (0..k_n * (l_n + 1))
            .map(|i| {
                [
                    psi[i],
                    once.psi(grid_t[i % (l_n + 1)], grid_u[i / (l_n + 1)]),
                ]
            })
            .collect(),
        f_once: (0..k_n * l_n)
            .map(|i| once.density(grid_u[i / l_n], grid_t[i % l_n]))
            .collect(),
        b_theta: (0..l_n)
            .map(|l| {
                let t = grid_t[l];
                let model = |i: usize| {
                    coef[i][0]
                        + (1..=HARMONICS)
                            .map(|j| coef[i][j] * (2.0 * j as f64 * (t + deltas[j - 1])).sin())
                            .sum::<f64>()
                };
                [
                    [b_theta[l][0], model(0)],
                    [b_theta[l][1], model(1)],
                    [b_theta[l][2], model(2)],
                ]
            })
            .collect(),
    };
    let fit = Fit {
        particles: c.len(),
        window: None,
        velocity_scale: vs,
        b0,
        b0_err: [f64::NAN; 7],
        b1,
        b1_err: [f64::NAN; 7],
        b2,
        b2_err: [f64::NAN; 7],
        delta: deltas,
        delta_err: [f64::NAN; HARMONICS],
        psi_phase: delta,
        psi_terms: once.terms,
        psi_residual,
        stress_data: data,
        stress_once_fitted: stress_once,
        stress_twice_fitted: stress_twice,
        rms_ln_once_minus_gaussian: rms(&gauss),
        rms_ln_once_minus_maxwellian: rms(&maxwell),
        speed_range: [u_lo * vs, u_hi * vs],
    };
    Ok((fit, tables))
}

/// `f**(v, θ) = exp(−b0(θ) − b1(θ) v − b2(θ) v²)` of a fit, in input units.
pub fn twice_fitted(fit: &Fit, v: f64, theta: f64) -> f64 {
    let b = |c: &[f64; 7]| {
        c[0] + (1..=HARMONICS)
            .map(|j| c[j] * (2.0 * j as f64 * (theta + fit.delta[j - 1])).sin())
            .sum::<f64>()
    };
    (-(b(&fit.b0) + b(&fit.b1) * v + b(&fit.b2) * v * v)).exp()
}

/// The generalized Gaussian `f_R` with the data's second moment, in input units.
pub fn generalized_gaussian(fit: &Fit, v: f64, theta: f64) -> f64 {
    let k = fit.stress_data;
    let det = k[0] * k[2] - k[1] * k[1];
    let (x, y) = (v * theta.cos(), v * theta.sin());
    (-(0.5 * (k[2] * x * x - 2.0 * k[1] * x * y + k[0] * y * y) / det)).exp()
        / (2.0 * PI * det.sqrt())
}

/// PNG plots of Goldhirsch & Tan's Figs. 7, 8, 9, 11, 13, 16 and 17 from a fit, in `dir`.
pub fn plots(dir: &std::path::Path, fit: &Fit, t: &Tables) -> Result<()> {
    use crate::plot::{Series, lines};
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
    lines(
        &dir.join("fig7_h.png"),
        "Fig. 7: cumulative h(v, θ)",
        "v",
        "h",
        &fig7,
    )?;
    let jdata: Vec<(f64, f64)> = (0..k)
        .filter(|&kk| 2.0 * PI * t.phi[kk][0] < 0.999)
        .map(|kk| (v[kk], -(1.0 - 2.0 * PI * t.phi[kk][0]).ln()))
        .collect();
    let jfit: Vec<(f64, f64)> = (0..k)
        .map(|kk| (v[kk], -(1.0 - 2.0 * PI * t.phi[kk][1]).ln()))
        .collect();
    lines(
        &dir.join("fig8_j.png"),
        "Fig. 8: J(v) = −ln(1 − 2πφ) and its fit",
        "v",
        "J",
        &[
            Series::points("data", jdata, None),
            Series::line("fit", jfit),
        ],
    )?;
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
    lines(
        &dir.join("fig9_psi.png"),
        "Fig. 9: periodic part ψ(v, θ) and ψ*",
        "θ",
        "ψ",
        &fig9,
    )?;
    let mut fig11 = vec![];
    for (i, name) in ["b0", "b1·v_s", "b2·v_s²"].iter().enumerate() {
        let pts = |c: usize| {
            (0..l - 1)
                .map(|li| (t.angles[li], t.b_theta[li][i][c]))
                .collect()
        };
        fig11.push(Series::points(name, pts(0), None));
        fig11.push(Series::line(&format!("{name} harmonic fit"), pts(1)));
    }
    lines(
        &dir.join("fig11_b.png"),
        "Fig. 11: b_i(θ) (scaled speeds) and Eq. 21 fits",
        "θ",
        "b_i",
        &fig11,
    )?;
    let tr = |s: [f64; 3]| s[0] + s[2];
    lines(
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
    )?;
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
    }
    lines(
        &dir.join("fig16_ln_f_v.png"),
        "Fig. 16: ln f against v at fixed θ",
        "v",
        "ln f",
        &fig16,
    )?;
    let kk = (k * 6 / 10).min(k - 1);
    let v0 = v[kk];
    let fig17 = vec![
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
    lines(
        &dir.join("fig17_ln_f_theta.png"),
        &format!("Fig. 17: ln f against θ at v = {v0:.3}"),
        "θ",
        "ln f",
        &fig17,
    )
}

/// Writes `fit.json` and the NPY tables into `dir`.
pub fn write(dir: &std::path::Path, fit: &Fit, t: &Tables) -> Result<()> {
    use crate::npy::write_f64;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let json = serde_json::to_string_pretty(fit).expect("fit serializes");
    crate::io::write_atomic(&dir.join("fit.json"), json.as_bytes())?;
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
        .b0
        .iter()
        .chain(&fit.b1)
        .chain(&fit.b2)
        .copied()
        .collect();
    write_f64(&dir.join("coefficients.npy"), &[3, 7], &coef)?;
    write_f64(&dir.join("delta.npy"), &[HARMONICS], &fit.delta)
}
