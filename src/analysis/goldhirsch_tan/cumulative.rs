//! Steps 4–5: the cumulative distribution `h(v, θ)` by counting, its split into `φ(v)` and
//! the periodic part `ψ(θ, v)`, and ψ's Fourier coefficients counted exactly per particle.

use super::{ANGLE_NODES, PSI_TERMS, SPEED_NODES};
use std::f64::consts::PI;

/// The counted tables of one sample (scaled speeds `u = v / v_s`).
pub struct Cumulative {
    /// Speeds, sorted.
    pub sorted: Vec<f64>,
    /// Speed nodes `u_k`, `k = 1..=K`.
    pub grid_u: Vec<f64>,
    /// Angle nodes `θ_l`, `l = 0..=L`.
    pub grid_t: Vec<f64>,
    /// `h(u_k, θ_l)`, `(K, L+1)` row-major.
    pub h: Vec<f64>,
    /// `φ(u_k)`.
    pub phi: Vec<f64>,
    /// `ψ(θ_l, u_k)`, `(K, L+1)`.
    pub psi: Vec<f64>,
    /// ψ's coefficients `(sin 2pθ, cos 2pθ)` at each speed node, `p = 1..=PSI_TERMS`:
    /// `(1/πwM) Σ_{v_n < u_k} (cos wθ_n, −sin wθ_n)`, `w = 2p` — exact, no angle grid.
    pub fourier: Vec<[(f64, f64); PSI_TERMS]>,
}

impl Cumulative {
    /// Counts `(u, θ)` pairs, `θ ∈ [0, 2π)`.
    pub fn count(polar: &[(f64, f64)]) -> Self {
        let m = polar.len() as f64;
        let mut sorted: Vec<f64> = polar.iter().map(|p| p.0).collect();
        sorted.sort_by(f64::total_cmp);
        let (k_n, l_n) = (SPEED_NODES, ANGLE_NODES);
        let u_max = sorted[((sorted.len() - 1) as f64 * 0.999) as usize];
        let du = u_max / k_n as f64;
        let grid_u: Vec<f64> = (1..=k_n).map(|k| k as f64 * du).collect();
        let grid_t: Vec<f64> = (0..=l_n)
            .map(|l| 2.0 * PI * l as f64 / l_n as f64)
            .collect();

        // h(u_k, θ_l): a histogram, then cumulative sums in both directions; ψ's Fourier
        // coefficients: per speed shell, then cumulative in speed.
        let mut hist = vec![0.0; k_n * l_n];
        let mut shells = vec![[(0.0, 0.0); PSI_TERMS]; k_n];
        for &(u, t) in polar {
            let k = (u / du) as usize;
            if k < k_n {
                let l = ((t / (2.0 * PI) * l_n as f64) as usize).min(l_n - 1);
                hist[k * l_n + l] += 1.0;
                // cos 2pθ, sin 2pθ by complex powers of e^{2iθ}.
                let (c2, s2) = ((2.0 * t).cos(), (2.0 * t).sin());
                let (mut cp, mut sp) = (c2, s2);
                for (p, sc) in shells[k].iter_mut().enumerate() {
                    let w = 2.0 * (p + 1) as f64;
                    sc.0 += cp / (PI * w * m);
                    sc.1 -= sp / (PI * w * m);
                    (cp, sp) = (cp * c2 - sp * s2, sp * c2 + cp * s2);
                }
            }
        }
        let mut fourier = shells.clone();
        for k in 1..k_n {
            let below = fourier[k - 1];
            for (f, b) in fourier[k].iter_mut().zip(below) {
                f.0 += b.0;
                f.1 += b.1;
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
        Self {
            sorted,
            grid_u,
            grid_t,
            h,
            phi,
            psi,
            fourier,
        }
    }

    /// The speed quantile `q`.
    pub fn quantile(&self, q: f64) -> f64 {
        self.sorted[((self.sorted.len() - 1) as f64 * q) as usize]
    }

    /// ψ at speed node `k`, all angle nodes.
    pub fn psi_row(&self, k: usize) -> &[f64] {
        let l = self.grid_t.len();
        &self.psi[k * l..(k + 1) * l]
    }
}
