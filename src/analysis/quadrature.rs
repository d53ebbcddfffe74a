//! Quadrature for the f1 family: composite Gauss–Legendre in speed, the trapezoid rule in angle.

use std::f64::consts::PI;

/// Nodes and weights of the 8-point Gauss–Legendre rule on `[−1, 1]` (positive half).
const GL8: [(f64, f64); 4] = [
    (0.183_434_642_495_65, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887),
    (0.796_666_477_413_627, 0.222_381_034_453_374),
    (0.960_289_856_497_536, 0.101_228_536_290_376),
];

/// Speed panels of the composite rule (8 nodes each).
const PANELS: usize = 16;

/// Exponent range kept above the minimum of `b1 u + b2 u²`: `e^{−50}` of the peak is dropped.
const EXPONENT_RANGE: f64 = 50.0;

/// Nodes `(x, w)` of the composite 8-point Gauss–Legendre rule on `[a, b]` with `panels`
/// panels.
pub fn gauss_legendre(a: f64, b: f64, panels: usize) -> impl Iterator<Item = (f64, f64)> {
    let h = (b - a) / panels as f64;
    (0..panels).flat_map(move |p| {
        let mid = a + (p as f64 + 0.5) * h;
        GL8.iter().flat_map(move |&(x, w)| {
            [
                (mid - 0.5 * h * x, 0.5 * h * w),
                (mid + 0.5 * h * x, 0.5 * h * w),
            ]
        })
    })
}

/// Speed moments of one direction: `R_n = ∫ u^{n+1} exp(−b1 u − b2 u² + e_min) du` over the
/// window `[lo, hi]` for `n = 0..=4`, with `e_min` the exponent's minimum over the window
/// (returned; the true moments are `R_n e^{−e_min}`). `hi` may be infinite when `b2 > 0`;
/// `None` when the integral diverges or is not finite.
pub fn speed_moments(b1: f64, b2: f64, lo: f64, hi: f64) -> Option<([f64; 5], f64)> {
    let e = |u: f64| b1 * u + b2 * u * u;
    if !(b1.is_finite() && b2.is_finite()) || (hi.is_infinite() && b2 <= 0.0) {
        return None;
    }
    let (a, b, e_min) = if b2 > 0.0 {
        // The exponent exceeds its minimum by at most EXPONENT_RANGE where
        // (u − v)² ≤ R/b2 + (u0 − v)², v the vertex, u0 the window's nearest point to it.
        let v = -b1 / (2.0 * b2);
        let u0 = v.clamp(lo, hi);
        let (r, d) = (EXPONENT_RANGE / b2, (u0 - v).abs());
        let s = (r + d * d).sqrt();
        // s − d without cancellation, for a vertex far outside the window.
        let ext = r / (s + d);
        let a = if v > hi { u0 - ext } else { v - s };
        let b = if v < lo { u0 + ext } else { v + s };
        (a.max(lo), b.min(hi), e(u0))
    } else {
        (lo, hi, e(lo).min(e(hi)))
    };
    if !(a.is_finite() && b.is_finite()) || b <= a {
        return None;
    }
    let mut r = [0.0; 5];
    for (u, w) in gauss_legendre(a, b, PANELS) {
        let g = w * u * (e_min - e(u)).exp();
        let mut p = g;
        for rn in &mut r {
            *rn += p;
            p *= u;
        }
    }
    r.iter().all(|x| x.is_finite()).then_some((r, e_min))
}

/// Angle nodes of the trapezoid rule on `[0, π)` for π-periodic integrands, with the weight
/// that integrates over the full circle `[0, 2π)`.
pub fn angles(nodes: usize) -> (Vec<f64>, f64) {
    (
        (0..nodes).map(|q| PI * q as f64 / nodes as f64).collect(),
        2.0 * PI / nodes as f64,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_of_degree_15() {
        let s: f64 = gauss_legendre(0.0, 1.0, 1)
            .map(|(x, w)| w * x.powi(15))
            .sum();
        assert!((s - 1.0 / 16.0).abs() < 1e-15, "{s}");
        let s: f64 = gauss_legendre(-1.0, 2.0, 3)
            .map(|(x, w)| w * x.powi(14))
            .sum();
        assert!((s - (2f64.powi(15) + 1.0) / 15.0).abs() < 1e-10, "{s}");
    }

    #[test]
    fn speed_moments_of_a_rayleigh_distribution() {
        // ∫₀^∞ u e^{−u²} du = ½, ∫ u³ e^{−u²} = ½, ∫ u² e^{−u²} = √π/4.
        let (r, e0) = speed_moments(0.0, 1.0, 0.0, f64::INFINITY).unwrap();
        assert_eq!(e0, 0.0);
        assert!((r[0] - 0.5).abs() < 1e-14, "{}", r[0]);
        assert!((r[1] - PI.sqrt() / 4.0).abs() < 1e-14, "{}", r[1]);
        assert!((r[2] - 0.5).abs() < 1e-14, "{}", r[2]);
        assert!((r[4] - 1.0).abs() < 1e-14, "{}", r[4]);
        // A window [1, 2]: ∫ u e^{−u²} = (e^{−1} − e^{−4})/2.
        let (r, e0) = speed_moments(0.0, 1.0, 1.0, 2.0).unwrap();
        let exact = 0.5 * ((-1f64).exp() - (-4f64).exp());
        assert!((r[0] * (-e0).exp() - exact).abs() < 1e-15);
        // A shifted peak far out (b1 < 0) and pure exponential decay.
        let (r, e0) = speed_moments(-40.0, 1.0, 0.0, f64::INFINITY).unwrap();
        assert!(e0 == -400.0 && r[0].is_finite() && r[0] > 0.0);
        let (r, _) = speed_moments(3.0, 1e-12, 0.0, f64::INFINITY).unwrap();
        assert!((r[0] - 1.0 / 9.0).abs() < 1e-9, "{}", r[0]);
        assert!(speed_moments(1.0, -1.0, 0.0, f64::INFINITY).is_none());
        assert!(speed_moments(1.0, -1.0, 0.0, 3.0).is_some());
    }
}
