//! Step 9's checks: kinetic stress of the data, `f*` and `f**`; `ln f*` against the
//! generalized Gaussian and the Maxwellian.

use crate::model::geometry::Vec2;
use std::f64::consts::PI;

/// `⟨c_a c_b⟩` of velocities, `[xx, xy, yy]`.
pub fn data_stress(c: &[Vec2]) -> [f64; 3] {
    let m = c.len() as f64;
    let mut s = [0.0; 3];
    for v in c {
        s[0] += v[0] * v[0] / m;
        s[1] += v[0] * v[1] / m;
        s[2] += v[1] * v[1] / m;
    }
    s
}

/// `⟨c_a c_b⟩` of a density `f(u, θ)` in scaled speeds up to `u_top`, in units of `v_s`.
pub fn model_stress(f: &dyn Fn(f64, f64) -> f64, u_top: f64, vs: f64) -> [f64; 3] {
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
}

/// The generalized Gaussian with second moments `k = [xx, xy, yy]` at `(u, θ)`.
pub fn gaussian(k: [f64; 3], u: f64, t: f64) -> f64 {
    let det = k[0] * k[2] - k[1] * k[1];
    let (x, y) = (u * t.cos(), u * t.sin());
    (-(0.5 * (k[2] * x * x - 2.0 * k[1] * x * y + k[0] * y * y) / det)).exp()
        / (2.0 * PI * det.sqrt())
}

/// rms of `ln f − ln g` over speeds `us` and angles `ts` where `f > 0`.
pub fn rms_ln(
    f: &dyn Fn(f64, f64) -> f64,
    g: &dyn Fn(f64, f64) -> f64,
    us: &[f64],
    ts: &[f64],
) -> f64 {
    let (mut s, mut n) = (0.0, 0.0);
    for &u in us {
        for &t in ts {
            let fv = f(u, t);
            if fv > 0.0 {
                s += (fv.ln() - g(u, t).ln()).powi(2);
                n += 1.0;
            }
        }
    }
    (s / n).sqrt()
}
