//! Babic's steady 1D kinetic theory of Couette flow between bumpy walls (`docs/physics.md` §6),
//! solved by shooting from the centre line.
//!
//! Units: disk diameter `σ = 1`, wall speed `u_w = 1` (the equations are homogeneous in the
//! velocity scale), `y` from the centre line (0) to the wall's contact line (`L`). Per unit
//! material density: pressure `f_p w²`, shear stress `f_m w u'`, heat flux `−f_k w (w²)'`,
//! dissipation `h f_g w³` (`h = 1 − e`). Steady: `f_m w u' = S`, `f_p w² = P`,
//! `(f_k w (w²)')' + f_m w u'² − h f_g w³ = 0`; at `y = 0`: `u = 0`, `w' = 0`; at `y = L`
//! (Babic's Eqs. 8–9): `u + f_M u' = u_w`, `(w²)' = (f_m/f_k) f_M u'² − f_E h w²`; and the
//! mean concentration is `c0`. The unknowns `c(0)`, `S` and `w(0)` are found by Newton's
//! method on the three conditions at the wall, each shot integrated by fixed-step RK4.

use crate::error::{Error, Result};
use serde::Serialize;
use std::f64::consts::PI;

/// The problem: one Couette channel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Problem {
    /// Mean area fraction `c0` of the `2L` channel.
    pub area_fraction: f64,
    /// Disk–disk restitution `e` (< 1).
    pub restitution: f64,
    /// Disk–wall restitution `e_w` (≤ 1).
    pub wall_restitution: f64,
    /// Half-width `L/σ`.
    pub half_width: f64,
    /// Bump diameter `d/σ` (> 0: the theory's walls are bumpy).
    pub bump_diameter: f64,
    /// Gap `s/σ` between bumps (below one diameter, so that disks cannot fall in).
    pub bump_gap: f64,
}

/// A steady solution, in Babic's scales (`w_s = σ u_s/(L√h)`, `u_s` the wall speed).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Solution {
    /// `y/L` from the centre line (0) to the wall (1).
    pub y: Vec<f64>,
    /// Concentration `c(y)`.
    pub c: Vec<f64>,
    /// Mean velocity `u/u_s` (the top half; the bottom half is its mirror, `−u`).
    pub u: Vec<f64>,
    /// `w/w_s`.
    pub w: Vec<f64>,
    /// Width mean of `w/w_s`.
    pub w_over_ws: f64,
    /// `S_yx* = f_m w u' L/(w_s u_s)`.
    pub s_yx: f64,
    /// `S_yy* = f_p w²/w_s²`.
    pub s_yy: f64,
    /// `c` at the centre line.
    pub c_centre: f64,
    /// `c` at the wall.
    pub c_wall: f64,
    /// Slip velocity `1 − u(L)/u_s` at the wall.
    pub slip: f64,
}

/// Henderson's `χ = (1 − 7c/16)/(1 − c)²`.
fn chi(c: f64) -> f64 {
    (1.0 - 7.0 * c / 16.0) / (1.0 - c).powi(2)
}

/// The constitutive functions at concentration `c`.
#[derive(Clone, Copy, Debug)]
struct Constitutive {
    p: f64,
    m: f64,
    k: f64,
    g: f64,
    cchi: f64,
}

impl Constitutive {
    fn at(c: f64) -> Self {
        let cchi = c * chi(c);
        let sqrt_pi = PI.sqrt();
        Self {
            p: c * (1.0 + 2.0 * cchi),
            m: c * cchi / sqrt_pi * (1.0 + PI / 8.0 * (1.0 + 1.0 / cchi).powi(2)),
            k: 2.0 * c * cchi / sqrt_pi
                * (1.0 + 9.0 * PI / 16.0 * (1.0 + 2.0 / 3.0 / cchi).powi(2)),
            g: 8.0 * c * cchi / sqrt_pi,
            cchi,
        }
    }
}

/// The constitutive functions `[f_p, f_m, f_k, f_g]` at area fraction `c` (pressure `f_p w²`,
/// shear stress `f_m w u'`, heat flux `−f_k w (w²)'`, dissipation `h f_g w³`, per unit
/// material density, σ = 1): for checking a measured state against the theory locally.
pub fn constitutive(c: f64) -> [f64; 4] {
    let f = Constitutive::at(c);
    [f.p, f.m, f.k, f.g]
}

/// The pressure function `f_p(c) = c(1 + 2cχ)`.
fn f_p(c: f64) -> f64 {
    c * (1.0 + 2.0 * c * chi(c))
}

/// Highest concentration the solver accepts (the disks' densest packing is 0.9069).
const C_MAX: f64 = 0.9;

/// `f_p'(c) = 1 + 4cχ + 2c²χ'`.
fn f_p_slope(c: f64) -> f64 {
    let dchi = (2.0 * (1.0 - 7.0 * c / 16.0) - 7.0 / 16.0 * (1.0 - c)) / (1.0 - c).powi(3);
    1.0 + 4.0 * c * chi(c) + 2.0 * c * c * dchi
}

/// `c` with `f_p(c) = x` (f_p rises monotonically from 0), `None` beyond [`C_MAX`]: Newton's
/// method from `guess`, kept inside a bisection bracket.
fn concentration(x: f64, guess: f64) -> Option<f64> {
    if x.is_nan() || x <= 0.0 || x > f_p(C_MAX) {
        return None;
    }
    let (mut lo, mut hi) = (0.0, C_MAX);
    let mut c = guess.clamp(1e-6, C_MAX - 1e-6);
    for _ in 0..200 {
        let f = f_p(c) - x;
        if f > 0.0 {
            hi = c;
        } else {
            lo = c;
        }
        let next = c - f / f_p_slope(c);
        let next = if next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
        if (next - c).abs() <= 1e-15 * c || hi - lo <= 1e-15 * c {
            return Some(next);
        }
        c = next;
    }
    Some(c)
}

/// The wall coefficients `f_M` (slip) and `f_E` (energy) at the wall's concentration.
fn wall(problem: &Problem, f: &Constitutive) -> (f64, f64) {
    let (d, s) = (problem.bump_diameter, problem.bump_gap);
    let r = (1.0 + d) / 2.0;
    let phi = ((d + s) / (d + 1.0)).asin();
    let k = (2.0 / PI).sqrt();
    let g1 = k * phi / phi.sin();
    let g2 = k * (phi / phi.sin() - phi.cos());
    let g4 = k * (2.0 / 3.0) * phi.sin().powi(2);
    let f_b = PI / (8.0 * 2f64.sqrt()) * (1.0 + 5.0 / 8.0 / f.cchi);
    let h1 = g4 * (r + f_b) - g2 * r;
    let h = 1.0 - problem.restitution;
    let h_w = 1.0 - problem.wall_restitution;
    ((f.m / f.p - h1) / g2, g1 * (f.p / f.k) * (h_w / h))
}

/// Steps of each shot across the half-channel.
const STEPS: usize = 200;

/// One shot from the centre line: state `[u, T, q = f_k w T', ∫c, ∫w]` at every step, or
/// `None` if the temperature or the concentration leaves its range.
fn shoot(problem: &Problem, c_centre: f64, s: f64, t0: f64) -> Option<Vec<[f64; 5]>> {
    let l = problem.half_width;
    let h = 1.0 - problem.restitution;
    let p = f_p(c_centre) * t0;
    let rate = |x: &[f64; 5], guess: f64| -> Option<[f64; 5]> {
        let t = x[1];
        if t.is_nan() || t <= 0.0 {
            return None;
        }
        let c = concentration(p / t, guess)?;
        let f = Constitutive::at(c);
        let w = t.sqrt();
        let du = s / (f.m * w);
        Some([du, x[2] / (f.k * w), h * f.g * w * t - s * du, c, w])
    };
    let dy = l / STEPS as f64;
    let mut x = [0.0, t0, 0.0, 0.0, 0.0];
    let mut path = Vec::with_capacity(STEPS + 1);
    path.push(x);
    let add = |x: &[f64; 5], k: &[f64; 5], a: f64| std::array::from_fn(|i| x[i] + a * k[i]);
    let mut c = c_centre;
    for _ in 0..STEPS {
        let k1 = rate(&x, c)?;
        c = k1[3];
        let k2 = rate(&add(&x, &k1, 0.5 * dy), c)?;
        let k3 = rate(&add(&x, &k2, 0.5 * dy), k2[3])?;
        let k4 = rate(&add(&x, &k3, dy), k3[3])?;
        x = std::array::from_fn(|i| x[i] + dy / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
        path.push(x);
    }
    Some(path)
}

/// The three conditions at the wall for unknowns `(c(0), S, T(0))`, each of order one.
fn residual(problem: &Problem, unknowns: [f64; 3]) -> Option<[f64; 3]> {
    let [c0, s, t0] = unknowns;
    let path = shoot(problem, c0, s, t0)?;
    let x = path[STEPS];
    let l = problem.half_width;
    let h = 1.0 - problem.restitution;
    let p = f_p(c0) * t0;
    let c = concentration(p / x[1], c0)?;
    let f = Constitutive::at(c);
    let w = x[1].sqrt();
    let du = s / (f.m * w);
    let dt = x[2] / (f.k * w);
    let (f_mm, f_e) = wall(problem, &f);
    Some([
        x[0] + f_mm * du - 1.0,
        (dt - (f.m / f.k * f_mm * du * du - f_e * h * x[1])) * l / x[1],
        x[3] / l - problem.area_fraction,
    ])
}

impl Problem {
    /// Babic's case: touching bumps of one diameter, `e_w = e`, `c0 = 0.5`.
    pub fn babic(restitution: f64, half_width: f64) -> Self {
        Self {
            area_fraction: 0.5,
            restitution,
            wall_restitution: restitution,
            half_width,
            bump_diameter: 1.0,
            bump_gap: 0.0,
        }
    }

    fn validate(&self) -> Result<()> {
        let bad = |what: &str, v: f64, allowed: &str| {
            Err(Error::Input(format!(
                "Babic's theory: {what} = {v}: {allowed}"
            )))
        };
        let (c, e, ew) = (self.area_fraction, self.restitution, self.wall_restitution);
        if !(c > 0.0 && c < 0.8) {
            return bad(
                "area fraction",
                c,
                "in (0, 0.8): the theory has no solution near packing",
            );
        }
        if !(0.0..1.0).contains(&e) {
            return bad("restitution", e, "in [0, 1): its scales need e < 1");
        }
        if !(0.0..=1.0).contains(&ew) {
            return bad("wall restitution", ew, "in [0, 1]");
        }
        if !(self.half_width.is_finite() && self.half_width >= 1.0) {
            return bad("half-width L/σ", self.half_width, "a finite number ≥ 1");
        }
        if !(self.bump_diameter.is_finite() && self.bump_diameter > 0.0) {
            return bad(
                "bump diameter",
                self.bump_diameter,
                "above 0: the theory's walls are bumpy (smooth flat walls cannot drive the flow)",
            );
        }
        if !(self.bump_gap.is_finite() && self.bump_gap >= 0.0 && self.bump_gap < 1.0) {
            return bad(
                "bump gap",
                self.bump_gap,
                "in [0, σ): wider gaps let disks fall in",
            );
        }
        Ok(())
    }

    /// Solves the steady problem. Errors: parameters outside the theory's range, or no
    /// converged solution (the message says how far Newton's method got).
    pub fn solve(&self) -> Result<Solution> {
        self.validate()?;
        let (l, h) = (self.half_width, 1.0 - self.restitution);
        let w_s = 1.0 / (l * h.sqrt());
        // Start from the zeroth order: uniform c0, w ≈ 0.39 w_s, S_yx* ≈ 0.22.
        let mut x = [self.area_fraction, 0.22 * w_s / l, (0.39 * w_s).powi(2)];
        let norm = |r: &[f64; 3]| r.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut r = residual(self, x).ok_or_else(|| self.failed(f64::INFINITY))?;
        for _ in 0..60 {
            if norm(&r) < 1e-11 {
                break;
            }
            // Jacobian by forward differences, relative steps (the residual is smooth to
            // round-off, so 1e-7 leaves ~1e-8 relative error in the slopes).
            let mut jac = [[0.0; 3]; 3];
            for k in 0..3 {
                let step = 1e-7 * x[k].abs().max(1e-12);
                let mut xp = x;
                xp[k] += step;
                let rp = residual(self, xp).ok_or_else(|| self.failed(norm(&r)))?;
                for i in 0..3 {
                    jac[i][k] = (rp[i] - r[i]) / step;
                }
            }
            let dx = solve3(jac, r.map(|v| -v)).ok_or_else(|| self.failed(norm(&r)))?;
            // Damped step: halve until the residual falls and the unknowns stay positive.
            let mut a = 1.0;
            loop {
                let trial: [f64; 3] = std::array::from_fn(|k| x[k] + a * dx[k]);
                if trial.iter().all(|v| *v > 0.0)
                    && trial[0] < C_MAX
                    && let Some(rt) = residual(self, trial)
                    && norm(&rt) < norm(&r)
                {
                    x = trial;
                    r = rt;
                    break;
                }
                a *= 0.5;
                if a < 1e-6 {
                    return Err(self.failed(norm(&r)));
                }
            }
        }
        if norm(&r) >= 1e-9 {
            return Err(self.failed(norm(&r)));
        }
        self.solution(x)
    }

    fn failed(&self, residual: f64) -> Error {
        Error::Input(format!(
            "Babic's theory: no steady solution found for c0 = {}, e = {}, e_w = {}, L/σ = {}, \
             bumps {} σ with gaps {} σ (residual {residual:.1e}); ε = (1 − e)(L/σ)² = {:.3} \
             may be beyond the shooting method's reach",
            self.area_fraction,
            self.restitution,
            self.wall_restitution,
            self.half_width,
            self.bump_diameter,
            self.bump_gap,
            (1.0 - self.restitution) * self.half_width.powi(2)
        ))
    }

    fn solution(&self, [c0, s, t0]: [f64; 3]) -> Result<Solution> {
        let path = shoot(self, c0, s, t0).ok_or_else(|| self.failed(f64::NAN))?;
        let (l, h) = (self.half_width, 1.0 - self.restitution);
        let w_s = 1.0 / (l * h.sqrt());
        let p = f_p(c0) * t0;
        let c: Vec<f64> = path
            .iter()
            .map(|x| concentration(p / x[1], c0).unwrap_or(f64::NAN))
            .collect();
        Ok(Solution {
            y: (0..=STEPS).map(|k| k as f64 / STEPS as f64).collect(),
            u: path.iter().map(|x| x[0]).collect(),
            w: path.iter().map(|x| x[1].sqrt() / w_s).collect(),
            w_over_ws: path[STEPS][4] / l / w_s,
            s_yx: s * l / w_s,
            s_yy: p / (w_s * w_s),
            c_centre: c[0],
            c_wall: c[STEPS],
            slip: 1.0 - path[STEPS][0],
            c,
        })
    }
}

/// Solves a 3×3 linear system by Gaussian elimination with partial pivoting.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let pivot = (col..3).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].is_nan() || a[pivot][col] == 0.0 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let (top, rest) = a.split_at_mut(col + 1);
        let pivot_row = top[col];
        for (k, row) in rest.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            for (x, p) in row.iter_mut().zip(pivot_row).skip(col) {
                *x -= f * p;
            }
            b[col + 1 + k] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let tail: f64 = (row + 1..3).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - tail) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pressure_function_inverts_to_round_off() {
        for k in 1..22 {
            let c = 0.04 * k as f64;
            let back = concentration(f_p(c), 0.5).unwrap();
            assert!((back - c).abs() < 1e-14, "{c}: {back}");
        }
        assert!(concentration(f_p(0.95), 0.5).is_none());
    }

    #[test]
    fn constitutive_functions_have_their_dilute_hard_disk_limits() {
        // docs/physics.md §6: f_p → c, f_m → √π/8, f_k → √π/2 (a_m a_m1 a_m2², a_k a_k1 a_k2²),
        // f_g/c² → 8/√π, and χ → 1.
        let c = 1e-9;
        let f = Constitutive::at(c);
        let sqrt_pi = PI.sqrt();
        assert!((f.p / c - 1.0).abs() < 1e-8);
        assert!((f.m - sqrt_pi / 8.0).abs() < 1e-8);
        assert!((f.k - sqrt_pi / 2.0).abs() < 1e-8);
        assert!((f.g / (c * c) - 8.0 / sqrt_pi).abs() < 1e-8);
        // Dense: Henderson's pressure, f_p = c(1 + 2cχ) = c Z.
        let c = 0.5;
        assert!((Constitutive::at(c).p / c - crate::theory::henderson_z(c)).abs() < 1e-12);
    }

    #[test]
    fn the_slope_of_the_pressure_function_is_its_derivative() {
        for c in [0.01, 0.3, 0.6, 0.85] {
            let h = 1e-6;
            let fd = (f_p(c + h) - f_p(c - h)) / (2.0 * h);
            assert!((f_p_slope(c) - fd).abs() < 1e-6 * fd, "{c}");
        }
    }

    #[test]
    fn a_3x3_system_is_solved() {
        let a = [[2.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 4.0]];
        let x = solve3(a, [3.0, 5.0, 5.0]).unwrap();
        for (xi, want) in x.iter().zip([1.0, 1.0, 1.0]) {
            assert!((xi - want).abs() < 1e-14);
        }
        assert!(solve3([[0.0; 3]; 3], [1.0; 3]).is_none());
    }
}
