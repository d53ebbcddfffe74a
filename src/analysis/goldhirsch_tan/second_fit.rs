//! Step 8: the twice-fitted `−ln f* = b0(θ) + b1(θ) v + b2(θ) v²` per angle, then each
//! `b_i(θ)` as harmonics whose phases `δ_j` are shared by `b0`, `b1`, `b2`.

use super::first_fit::OnceFitted;
use super::model::HARMONICS;
use crate::analysis::least_squares::linear;
use crate::error::{Error, Result};

/// Speeds of the per-angle fit between `u_lo` and `u_hi`.
const SPEEDS: usize = 40;

/// `[b0, b1, b2](θ_l)` for each angle node (scaled units).
pub fn b_theta(once: &OnceFitted, angles: &[f64], u_lo: f64, u_hi: f64) -> Result<Vec<[f64; 3]>> {
    let us: Vec<f64> = (0..SPEEDS)
        .map(|i| u_lo + (u_hi - u_lo) * i as f64 / (SPEEDS - 1) as f64)
        .collect();
    angles
        .iter()
        .map(|&t| {
            let (x, y): (Vec<f64>, Vec<f64>) = us
                .iter()
                .map(|&u| (u, once.density(u, t)))
                .filter(|p| p.1 > 0.0 && p.1.is_finite())
                .map(|(u, f)| (u, -f.ln()))
                .unzip();
            let c = linear(&[|_| 1.0, |u| u, |u| u * u], &x, &y, &vec![1.0; x.len()]).ok_or_else(
                || {
                    Error::Input(
                        "the once-fitted distribution is not positive over the fitted speeds"
                            .into(),
                    )
                },
            )?;
            Ok([c[0], c[1], c[2]])
        })
        .collect()
}

/// Coefficients `b_i,0 … b_i,6` and shared phases `δ_j` of `b_θ` on equally spaced angle
/// nodes covering `[0, 2π)`: per harmonic, the rank-one fit of the (sin, cos) coefficients.
pub fn harmonics(b_theta: &[[f64; 3]], angles: &[f64]) -> ([[f64; 7]; 3], [f64; HARMONICS]) {
    let l_n = b_theta.len() as f64;
    let mut coef = [[0.0; 7]; 3];
    let mut deltas = [0.0; HARMONICS];
    for (i, c) in coef.iter_mut().enumerate() {
        c[0] = b_theta.iter().map(|b| b[i]).sum::<f64>() / l_n;
    }
    for j in 1..=HARMONICS {
        let w = 2.0 * j as f64;
        let mut ab = [[0.0; 2]; 3];
        for (bt, &t) in b_theta.iter().zip(angles) {
            for i in 0..3 {
                ab[i][0] += 2.0 * bt[i] * (w * t).sin() / l_n;
                ab[i][1] += 2.0 * bt[i] * (w * t).cos() / l_n;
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
    (coef, deltas)
}
