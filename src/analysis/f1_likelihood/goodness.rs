//! Does the data follow the fitted form at all: Pearson's χ² over speed × angle bins.

use super::family::Basis;
use crate::analysis::quadrature::{gauss_legendre, speed_moments};
use crate::model::geometry::Vec2;
use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f64::consts::PI;

/// Speed bins (equal counts of the data) of the goodness-of-fit test.
pub const SPEED_BINS: usize = 10;
/// Angle bins over `[0, 2π)`.
pub const ANGLE_BINS: usize = 16;

/// A χ² statistic with its degrees of freedom and upper-tail probability.
#[derive(Clone, Debug, Serialize)]
pub struct ChiSquareTest {
    /// The statistic.
    pub chi2: f64,
    /// Degrees of freedom.
    pub dof: usize,
    /// Probability of a χ² at least this large if the hypothesis holds.
    pub p_value: f64,
}

impl ChiSquareTest {
    /// The test of `chi2` with `dof` degrees of freedom (`p = 1` when `dof = 0`).
    pub fn new(chi2: f64, dof: usize) -> Self {
        let p_value = ChiSquared::new(dof as f64).map_or(1.0, |d| d.sf(chi2));
        Self { chi2, dof, p_value }
    }
}

/// Pearson's χ² of the scaled speeds/angles `c` (already in the window `[lo, hi]`) against
/// the family at `beta` with normalization `ln_z`.
pub fn pearson(
    c: &[Vec2],
    basis: &Basis,
    beta: &[f64],
    ln_z: f64,
    lo: f64,
    hi: f64,
) -> ChiSquareTest {
    let mut speeds: Vec<f64> = c.iter().map(|v| v[0].hypot(v[1])).collect();
    speeds.sort_by(f64::total_cmp);
    let mut edges = vec![lo];
    edges.extend((1..SPEED_BINS).map(|b| speeds[b * speeds.len() / SPEED_BINS]));
    edges.push(hi);
    let mut observed = vec![0.0; SPEED_BINS * ANGLE_BINS];
    for v in c {
        let u = v[0].hypot(v[1]);
        let s = edges[1..SPEED_BINS].partition_point(|&e| e <= u);
        let t = v[1].atan2(v[0]).rem_euclid(2.0 * PI);
        let a = ((t / (2.0 * PI) * ANGLE_BINS as f64) as usize).min(ANGLE_BINS - 1);
        observed[s * ANGLE_BINS + a] += 1.0;
    }
    let m = c.len() as f64;
    let mut chi2 = 0.0;
    let width = 2.0 * PI / ANGLE_BINS as f64;
    for a in 0..ANGLE_BINS {
        let mut expected = [0.0; SPEED_BINS];
        for (t, w) in gauss_legendre(a as f64 * width, (a + 1) as f64 * width, 2) {
            let b = basis.b_at(beta, t);
            for (s, e) in expected.iter_mut().enumerate() {
                if let Some((r, e_min)) = speed_moments(b[1], b[2], edges[s], edges[s + 1]) {
                    *e += w * r[0] * (-e_min - b[0] - ln_z).exp();
                }
            }
        }
        for (s, e) in expected.iter().enumerate() {
            let e = e * m;
            if e > 0.0 {
                chi2 += (observed[s * ANGLE_BINS + a] - e).powi(2) / e;
            }
        }
    }
    let dof = (SPEED_BINS * ANGLE_BINS).saturating_sub(1 + basis.len());
    ChiSquareTest::new(chi2, dof)
}
