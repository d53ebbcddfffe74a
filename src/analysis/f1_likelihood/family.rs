//! The exponential family behind the likelihood fit: its basis, sufficient statistics, and
//! normalization with its moments (by quadrature).

use crate::analysis::f1_form::HARMONICS;
use crate::analysis::quadrature::{angles, speed_moments};
use crate::model::geometry::Vec2;

/// Largest harmonic index `k` of `e^{2ikθ}` the moments hold (products of two basis terms).
pub const K: usize = 2 * HARMONICS + 1;

/// Angle nodes on `[0, π)` of the normalization.
const ANGLE_NODES: usize = 256;

/// Means of `u^n cos 2kθ` and `u^n sin 2kθ`, `n = 0..=4`, `k < K`: the sufficient statistics
/// and everything the Hessian needs.
#[derive(Clone, Debug, Default)]
pub struct Moments {
    /// `⟨u^n cos 2kθ⟩`.
    pub cos: [[f64; K]; 5],
    /// `⟨u^n sin 2kθ⟩`.
    pub sin: [[f64; K]; 5],
}

impl Moments {
    /// Moments of the scaled velocities `c / scale` whose speed lies in `[lo, hi]`, with the
    /// count of those.
    pub fn of_data(c: &[Vec2], scale: f64, lo: f64, hi: f64, kmax: usize) -> (Self, usize) {
        let mut m = Moments::default();
        let mut count = 0usize;
        for v in c {
            let (x, y) = (v[0] / scale, v[1] / scale);
            let u2 = x * x + y * y;
            let u = u2.sqrt();
            if !(u >= lo && u <= hi) {
                continue;
            }
            count += 1;
            // e^{2iθ} without trigonometric calls; θ is undefined at u = 0 (weight zero
            // for every term but the b0 harmonics; taken as θ = 0).
            let (c2, s2) = if u2 > 0.0 {
                ((x * x - y * y) / u2, 2.0 * x * y / u2)
            } else {
                (1.0, 0.0)
            };
            let (mut ck, mut sk) = (1.0, 0.0);
            for k in 0..=kmax {
                let mut p = 1.0;
                for n in 0..5 {
                    m.cos[n][k] += p * ck;
                    m.sin[n][k] += p * sk;
                    p *= u;
                }
                (ck, sk) = (ck * c2 - sk * s2, sk * c2 + ck * s2);
            }
        }
        let w = 1.0 / count.max(1) as f64;
        for n in 0..5 {
            for k in 0..=kmax {
                m.cos[n][k] *= w;
                m.sin[n][k] *= w;
            }
        }
        (m, count)
    }

    fn c(&self, n: usize, k: i64) -> f64 {
        self.cos[n][k.unsigned_abs() as usize]
    }

    fn s(&self, n: usize, k: i64) -> f64 {
        k.signum() as f64 * self.sin[n][k.unsigned_abs() as usize]
    }

    /// `⟨u^n h_a⟩` of one angular basis function.
    pub fn mean(&self, n: usize, a: Harmonic) -> f64 {
        match a {
            Harmonic::Cos(k) => self.c(n, k as i64),
            Harmonic::Sin(k) => self.s(n, k as i64),
        }
    }

    /// `⟨u^n h_a h_b⟩` by the product-to-sum identities.
    pub fn mean2(&self, n: usize, a: Harmonic, b: Harmonic) -> f64 {
        use Harmonic::{Cos, Sin};
        let (ka, kb) = (a.k() as i64, b.k() as i64);
        let (d, s) = (ka - kb, ka + kb);
        0.5 * match (a, b) {
            (Cos(_), Cos(_)) => self.c(n, d) + self.c(n, s),
            (Sin(_), Sin(_)) => self.c(n, d) - self.c(n, s),
            (Sin(_), Cos(_)) => self.s(n, s) + self.s(n, d),
            (Cos(_), Sin(_)) => self.s(n, s) - self.s(n, d),
        }
    }
}

/// An angular basis function: `cos 2kθ` (with `k = 0` the constant) or `sin 2kθ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Harmonic {
    /// `cos 2kθ`.
    Cos(usize),
    /// `sin 2kθ`.
    Sin(usize),
}

impl Harmonic {
    fn k(self) -> usize {
        match self {
            Harmonic::Cos(k) | Harmonic::Sin(k) => k,
        }
    }

    /// The value at angle `theta`.
    pub fn at(self, theta: f64) -> f64 {
        match self {
            Harmonic::Cos(k) => (2.0 * k as f64 * theta).cos(),
            Harmonic::Sin(k) => (2.0 * k as f64 * theta).sin(),
        }
    }
}

/// The features `u^i h(θ)` of `−ln f` up to harmonic `J`: `b0` without its constant (the
/// normalization), `b1` and `b2` with theirs. `6J + 2` in all.
#[derive(Clone, Debug)]
pub struct Basis {
    /// Highest harmonic `J`.
    pub j: usize,
    /// `(power i, harmonic)` of each feature.
    pub terms: Vec<(usize, Harmonic)>,
}

impl Basis {
    /// The basis up to harmonic `j`.
    pub fn new(j: usize) -> Self {
        let mut terms = Vec::new();
        for i in 0..3 {
            if i > 0 {
                terms.push((i, Harmonic::Cos(0)));
            }
            for k in 1..=j {
                terms.push((i, Harmonic::Cos(k)));
                terms.push((i, Harmonic::Sin(k)));
            }
        }
        Self { j, terms }
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether the basis is empty (never: `b1,0` and `b2,0` are always in it).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// Position of a term, if in the basis.
    pub fn index(&self, i: usize, h: Harmonic) -> Option<usize> {
        self.terms.iter().position(|&t| t == (i, h))
    }

    /// `[b0 − b0,0, b1, b2](θ)` at coefficients `beta`.
    pub fn b_at(&self, beta: &[f64], theta: f64) -> [f64; 3] {
        let mut b = [0.0; 3];
        for (&(i, h), &x) in self.terms.iter().zip(beta) {
            b[i] += x * h.at(theta);
        }
        b
    }

    /// Means of the features.
    pub fn means(&self, m: &Moments) -> Vec<f64> {
        self.terms.iter().map(|&(i, h)| m.mean(i, h)).collect()
    }

    /// Covariance of the features, row-major.
    pub fn covariance(&self, m: &Moments) -> Vec<f64> {
        let mu = self.means(m);
        let p = self.len();
        let mut c = vec![0.0; p * p];
        for (a, &(ia, ha)) in self.terms.iter().enumerate() {
            for (b, &(ib, hb)) in self.terms.iter().enumerate() {
                c[a * p + b] = m.mean2(ia + ib, ha, hb) - mu[a] * mu[b];
            }
        }
        c
    }
}

/// `ln Z` of the family at `beta` over the speed window, with the model's moments; `None`
/// where `Z` diverges (`b2(θ) ≤ 0` somewhere with an unbounded window).
pub fn normalization(basis: &Basis, beta: &[f64], lo: f64, hi: f64) -> Option<(f64, Moments)> {
    let (nodes, w) = angles(ANGLE_NODES);
    let kmax = 2 * basis.j;
    let mut per_node = Vec::with_capacity(nodes.len());
    for &t in &nodes {
        let b = basis.b_at(beta, t);
        let (r, e_min) = speed_moments(b[1], b[2], lo, hi)?;
        per_node.push((t, r, w.ln() - e_min - b[0]));
    }
    let top = per_node
        .iter()
        .map(|p| p.2)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut m = Moments::default();
    let mut z = 0.0;
    for (t, r, l) in per_node {
        let g = (l - top).exp();
        z += g * r[0];
        for k in 0..=kmax {
            let (c, s) = ((2.0 * k as f64 * t).cos(), (2.0 * k as f64 * t).sin());
            for (n, rn) in r.iter().enumerate() {
                m.cos[n][k] += g * rn * c;
                m.sin[n][k] += g * rn * s;
            }
        }
    }
    if !(z > 0.0 && z.is_finite()) {
        return None;
    }
    for n in 0..5 {
        for k in 0..=kmax {
            m.cos[n][k] /= z;
            m.sin[n][k] /= z;
        }
    }
    Some((top + z.ln(), m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_moments_match_direct_sums() {
        let c: Vec<Vec2> = (0..50)
            .map(|i| {
                let t = 0.37 * i as f64;
                let u = 0.2 + 0.05 * i as f64;
                [u * t.cos(), u * t.sin()]
            })
            .collect();
        let (m, n) = Moments::of_data(&c, 1.0, 0.0, f64::INFINITY, K - 1);
        assert_eq!(n, 50);
        let b = Basis::new(3);
        for &(ia, ha) in &b.terms {
            for &(ib, hb) in &b.terms {
                let direct: f64 = c
                    .iter()
                    .map(|v| {
                        let (u, t) = (v[0].hypot(v[1]), v[1].atan2(v[0]));
                        u.powi((ia + ib) as i32) * ha.at(t) * hb.at(t)
                    })
                    .sum::<f64>()
                    / 50.0;
                let got = m.mean2(ia + ib, ha, hb);
                assert!(
                    (got - direct).abs() < 1e-12,
                    "{ha:?} {hb:?}: {got} {direct}"
                );
            }
        }
    }
}
