//! Steps 4–5: the cumulative distribution `h(v, θ)` by counting, its split into `φ(v)` and
//! the periodic part `ψ(θ, v)`, and ψ's Fourier coefficients counted exactly per particle.

use super::model::{ANGLE_NODES, PSI_TERMS, SECOND_FIT_RANGE, SPEED_NODES};
use std::f64::consts::PI;

/// The speed quantile of the last node: the sparse tail beyond is not fitted.
const TOP: f64 = 0.999;

/// One counted component in speed shells: the increments of a cumulative quantity across
/// each shell `[u_{k−1}, u_k)` and their sampling variances.
#[derive(Clone, Debug)]
pub struct Shells {
    /// Increment across shell `k`.
    pub increment: Vec<f64>,
    /// Its variance (independent across shells: the counts are multinomial).
    pub variance: Vec<f64>,
}

impl Shells {
    /// The cumulative values at the speed nodes `u_k`.
    pub fn cumulative(&self) -> Vec<f64> {
        self.increment
            .iter()
            .scan(0.0, |s, d| {
                *s += d;
                Some(*s)
            })
            .collect()
    }
}

/// The counted tables of one sample (scaled speeds `u = v / v_s`).
pub struct Cumulative {
    /// The speeds at the quantiles of [`SECOND_FIT_RANGE`].
    pub fit_range: (f64, f64),
    /// The median speed.
    pub median: f64,
    /// Speed nodes `u_k`, `k = 1..=K`.
    pub grid_u: Vec<f64>,
    /// Angle nodes `θ_l`, `l = 0..=L`.
    pub grid_t: Vec<f64>,
    /// `h(u_k, θ_l)`, `(K, L+1)` row-major.
    pub h: Vec<f64>,
    /// `φ(u_k)`.
    pub phi: Vec<f64>,
    /// `2π φ` in shells (the fraction of particles per shell).
    pub phi_shells: Shells,
    /// `ψ(θ_l, u_k)`, `(K, L+1)`.
    pub psi: Vec<f64>,
    /// ψ's coefficients of `(sin 2pθ, cos 2pθ)`, `p = 1..=PSI_TERMS`, in shells: across a
    /// shell they grow by `(1/πwM) Σ (cos wθ_n, −sin wθ_n)` over its particles, `w = 2p` —
    /// exact, no angle grid.
    pub fourier: [(Shells, Shells); PSI_TERMS],
}

impl Cumulative {
    /// Counts velocities `c` in units of the velocity scale `vs`.
    pub fn count(c: &[[f64; 2]], vs: f64) -> Self {
        let m = c.len() as f64;
        let mut speeds: Vec<f64> = c
            .iter()
            .map(|v| {
                let (x, y) = (v[0] / vs, v[1] / vs);
                (x * x + y * y).sqrt()
            })
            .collect();
        let [lo, median, hi, u_max] = [SECOND_FIT_RANGE.0, 0.5, SECOND_FIT_RANGE.1, TOP].map(|q| {
            let i = ((speeds.len() - 1) as f64 * q) as usize;
            *speeds.select_nth_unstable_by(i, f64::total_cmp).1
        });
        let (k_n, l_n) = (SPEED_NODES, ANGLE_NODES);
        let du = u_max / k_n as f64;
        let grid_u: Vec<f64> = (1..=k_n).map(|k| k as f64 * du).collect();
        let grid_t: Vec<f64> = (0..=l_n)
            .map(|l| 2.0 * PI * l as f64 / l_n as f64)
            .collect();

        // h(u_k, θ_l): a histogram, then cumulative sums in both directions; ψ's Fourier
        // coefficients: sums and sums of squares per speed shell.
        let mut hist = vec![0.0; k_n * l_n];
        let mut counts = vec![0.0; k_n];
        let mut sums = vec![[(0.0, 0.0); PSI_TERMS]; k_n];
        let mut squares = vec![[(0.0, 0.0); PSI_TERMS]; k_n];
        for v in c {
            let v = [v[0] / vs, v[1] / vs];
            let r2 = v[0] * v[0] + v[1] * v[1];
            let k = (r2.sqrt() / du) as usize;
            if k < k_n {
                let t = v[1].atan2(v[0]).rem_euclid(2.0 * PI);
                let l = ((t / (2.0 * PI) * l_n as f64) as usize).min(l_n - 1);
                hist[k * l_n + l] += 1.0;
                counts[k] += 1.0;
                // cos 2pθ, sin 2pθ by complex powers of e^{2iθ} = (x + iy)²/r².
                let (c2, s2) = if r2 > 0.0 {
                    ((v[0] * v[0] - v[1] * v[1]) / r2, 2.0 * v[0] * v[1] / r2)
                } else {
                    (1.0, 0.0)
                };
                let (mut cp, mut sp) = (c2, s2);
                for (s, q) in sums[k].iter_mut().zip(squares[k].iter_mut()) {
                    s.0 += cp;
                    s.1 -= sp;
                    q.0 += cp * cp;
                    q.1 += sp * sp;
                    (cp, sp) = (cp * c2 - sp * s2, sp * c2 + cp * s2);
                }
            }
        }
        let phi_shells = Shells {
            increment: counts.iter().map(|n| n / m).collect(),
            // An empty shell still bounds the rate by about one particle.
            variance: counts.iter().map(|n| n.max(1.0) / (m * m)).collect(),
        };
        let fourier = std::array::from_fn(|p| {
            let scale = 1.0 / (PI * 2.0 * (p + 1) as f64 * m);
            let part = |get: fn(&(f64, f64)) -> f64| Shells {
                increment: sums.iter().map(|s| get(&s[p]) * scale).collect(),
                variance: squares
                    .iter()
                    .map(|q| get(&q[p]).max(0.5) * scale * scale)
                    .collect(),
            };
            (part(|s| s.0), part(|s| s.1))
        });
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
            fit_range: (lo, hi),
            median,
            grid_u,
            grid_t,
            h,
            phi,
            phi_shells,
            psi,
            fourier,
        }
    }

    /// ψ at speed node `k`, all angle nodes.
    pub fn psi_row(&self, k: usize) -> &[f64] {
        let l = self.grid_t.len();
        &self.psi[k * l..(k + 1) * l]
    }
}
