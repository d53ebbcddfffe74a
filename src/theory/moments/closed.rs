//! The collisional source of a homogeneous state in closed form (derived in the manual's physics chapter, §8).
//!
//! With `V = (C₁ + C₂)/2` and `G = C₁ − C₂`, `φ_T(C₁) φ_T(C₂) = φ_{T/2}(V) φ_{2T}(G)`; the change
//! of `C₁C₁ + C₂C₂` at a collision depends on `G` and `k` alone, so the integral over `V` of the
//! product of the two Hermite factors leaves the distribution of `G`,
//! `n² φ_{2T}(G) Q(G)`, `Q = 1 + ¼ G·A·G + q[⅛ T² tr A² + (G·A·G)²/64 − ⅛ T G·A²·G]`
//! (`q` = 1 with the quadratic terms, 0 without). The hemisphere integrals over `k` and the
//! isotropic Gaussian moments of `G` then give every term.

use super::{Checked, Grains, Source, State, check};
use crate::error::Result;
use std::f64::consts::PI;

/// Hemisphere integrals `∫_{ĝ·k>0} (ĝ·k)^p … dk` over the unit sphere `S^{d−1}`:
/// `a₀ = ∫ (ĝ·k)`, `a₂ = ∫ (ĝ·k)³` and `∫ (ĝ·k)³ k kᵀ = b₃ ĝĝᵀ + c₃ I`.
struct Hemisphere {
    a0: f64,
    a2: f64,
    b3: f64,
    c3: f64,
}

fn hemisphere(dim: usize) -> Hemisphere {
    if dim == 2 {
        Hemisphere {
            a0: 2.0,
            a2: 4.0 / 3.0,
            b3: 4.0 / 5.0,
            c3: 4.0 / 15.0,
        }
    } else {
        Hemisphere {
            a0: PI,
            a2: PI / 2.0,
            b3: PI / 4.0,
            c3: PI / 12.0,
        }
    }
}

/// `Γ(k/2)` for `k ≥ 1`, by `Γ(x + 1) = x Γ(x)` from `Γ(1/2) = √π` and `Γ(1) = 1`: exact to
/// round-off.
fn half_gamma(k: usize) -> f64 {
    let (mut x, mut g) = if k % 2 == 1 {
        (0.5, PI.sqrt())
    } else {
        (1.0, 1.0)
    };
    while 2.0 * x < k as f64 {
        g *= x;
        x += 1.0;
    }
    g
}

/// The source of `state` in closed form: exact for the truncated Hermite distribution of a
/// homogeneous state, with or without the terms quadratic in `b`.
pub fn closed_form(state: &State, grains: &Grains, quadratic: bool) -> Result<Source> {
    let Checked {
        dim: d,
        temperature: t,
        a,
    } = check(state, grains)?;
    let df = d as f64;
    // ⟨|G|^s⟩ for G ~ N(0, 2T I_d).
    let r = |s: usize| (4.0 * t).powf(s as f64 / 2.0) * half_gamma(d + s) / half_gamma(d);
    let (r1, r3, r5, r7) = (r(1), r(3), r(5), r(7));
    let mut a2 = [[0.0; 3]; 3];
    for i in 0..d {
        for j in 0..d {
            a2[i][j] = (0..d).map(|k| a[i][k] * a[k][j]).sum();
        }
    }
    let tr_a2: f64 = (0..d).map(|i| a2[i][i]).sum();
    let q = if quadratic { 1.0 } else { 0.0 };
    let (s4, s6) = (df * (df + 2.0), df * (df + 2.0) * (df + 4.0));
    let h = hemisphere(d);
    let alpha = 0.5 * (1.0 + grains.restitution);
    let scale =
        grains.mass * grains.g0 * state.density.powi(2) * grains.diameter.powi(d as i32 - 1) / 2.0;
    // ⟨|G|³ Q⟩ and ⟨|G| G_i G_j Q⟩.
    let y = r3
        + q * (t * t * tr_a2 * r3 / 8.0 + r7 * 2.0 * tr_a2 / (64.0 * s4)
            - t * r5 * tr_a2 / (8.0 * df));
    let mut second = [[0.0; 3]; 3];
    for i in 0..d {
        for j in 0..d {
            let delta = if i == j { 1.0 } else { 0.0 };
            let x = r3 * delta / df
                + r5 * a[i][j] / (2.0 * s4)
                + q * (t * t * tr_a2 * r3 * delta / (8.0 * df)
                    + r7 * (2.0 * delta * tr_a2 + 8.0 * a2[i][j]) / (64.0 * s6)
                    - t * r5 * (tr_a2 * delta + 2.0 * a2[i][j]) / (8.0 * s4));
            second[i][j] = scale
                * ((2.0 * alpha * alpha * h.b3 - 2.0 * alpha * h.a2) * x
                    + 2.0 * alpha * alpha * h.c3 * y * delta);
        }
    }
    let mean_g = r1
        + q * (t * t * tr_a2 * r1 / 8.0 + r5 * 2.0 * tr_a2 / (64.0 * s4)
            - t * r3 * tr_a2 / (8.0 * df));
    Ok(Source {
        second,
        momentum: [0.0; 3],
        collision_rate: scale / grains.mass * h.a0 * mean_g,
    })
}
