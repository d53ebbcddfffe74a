//! The collisional source by quadrature from its definition: Gauss rules in velocity (full- and half-range Hermite) and in the contact direction, one code for 2 and 3 dimensions.
//!
//! The velocities of the pair are written `c₁ = u + V + G/2`, `c₂ = u + V − G/2` (Jacobian 1),
//! so that the Maxwellian factors become the weights `φ_{T/2}(V) φ_{2T}(G)` of Gauss–Hermite
//! rules. For each contact direction `k`, `G` is taken in a frame `(k, t…)`: its normal part
//! `G·k ≥ 0` (the step `Θ(g·k)`) on a half-range Hermite rule (weight `e^{−x²}` on `[0, ∞)`),
//! its tangential parts on full-range ones. Everything else in the integrand is a polynomial,
//! which these rules integrate exactly once they have enough nodes.

// Tensor components in index notation, as the equations write them.
#![allow(clippy::needless_range_loop)]

use super::{Checked, Gradients, Grains, Options, Source, State, check};
use crate::error::Result;
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// The source of `state`, integrated from the definition (the module's doc), without
/// gradients.
pub fn source(state: &State, grains: &Grains, options: &Options) -> Result<Source> {
    Ok(integrate(state, grains, options, &[])?.0)
}

/// The source of `state` with the gradients of its fields at the contact point: the
/// homogeneous part of [`source`] plus the terms linear in the gradients (the product
/// `f(c₁, r − Dk/2) f(c₂, r + Dk/2)` linearised in space and, with
/// [`Options::own_centre`], each particle's fluctuation measured from the mean velocity at
/// its own centre). With [`Options::gradients`] off, the gradients are left out.
pub fn source_at(
    state: &State,
    gradients: &Gradients,
    grains: &Grains,
    options: &Options,
) -> Result<Source> {
    if !options.gradients {
        return source(state, grains, options);
    }
    let (mut whole, linear) = integrate(state, grains, options, std::slice::from_ref(gradients))?;
    for i in 0..3 {
        for j in 0..3 {
            whole.second[i][j] += linear[0][i][j];
        }
    }
    Ok(whole)
}

/// One gradient set seen along a contact direction `k`: the directional derivatives
/// `(k·∇)` of `n`, `u`, `T` and `A`.
struct Along {
    density: f64,
    velocity: [f64; 3],
    temperature: f64,
    a: [[f64; 3]; 3],
}

fn along(g: &Gradients, k: &[f64; 3], d: usize, t: f64, a: &[[f64; 3]; 3]) -> Along {
    let dot = |v: &[f64; 3]| (0..d).map(|l| k[l] * v[l]).sum::<f64>();
    let mut m = [[0.0; 3]; 3];
    let mut velocity = [0.0; 3];
    for i in 0..d {
        velocity[i] = dot(&g.velocity[i]);
        for j in 0..d {
            m[i][j] = dot(&g.moments[i][j]);
        }
    }
    let temperature = (0..d).map(|i| m[i][i]).sum::<f64>() / d as f64;
    // A = (M − T I)/T²: its derivative is (M' − T' I)/T² − 2 T' A / T.
    let mut da = [[0.0; 3]; 3];
    for i in 0..d {
        for j in 0..d {
            let delta = if i == j { temperature } else { 0.0 };
            da[i][j] = (m[i][j] - delta) / (t * t) - 2.0 * temperature * a[i][j] / t;
        }
    }
    Along {
        density: dot(&g.density),
        velocity,
        temperature,
        a: da,
    }
}

/// The homogeneous source of `state` and, for each of `gradients`, the part of `χ(m C_i C_j)`
/// linear in it, in one pass over the nodes (they share the collision rule and the weights).
pub(crate) fn integrate(
    state: &State,
    grains: &Grains,
    options: &Options,
    gradients: &[Gradients],
) -> Result<(Source, Vec<[[f64; 3]; 3]>)> {
    let Checked {
        dim: d,
        temperature: t,
        a,
    } = check(state, grains)?;
    for g in gradients {
        super::check_gradients(g, d)?;
    }
    let n = options.nodes.clamp(2, 40);
    let full = gauss_hermite(n);
    let half = half_range_hermite(n);
    let alpha = 0.5 * (1.0 + grains.restitution);
    let (st, g_scale) = (t.sqrt(), 2.0 * t.sqrt());
    let norm = PI.powi(-(d as i32)); // π^{−d/2} for V and for G
    let pref = grains.g0 * state.density.powi(2) * grains.diameter.powi(d as i32 - 1) / 2.0;
    let half_d = 0.5 * grains.diameter;
    let quad = |c: &[f64; 3], m: &[[f64; 3]; 3]| {
        let mut h = 0.0;
        for i in 0..d {
            for j in 0..d {
                h += c[i] * m[i][j] * c[j];
            }
        }
        h
    };
    let u = state.velocity;
    let velocity_nodes = product(&full, d);
    let tangential_nodes = product(&full, d - 1);
    // Sums of sums (each velocity node's terms, then each direction's), so that the millions
    // of terms of a 3D integral lose no more than a few digits to round-off.
    let mut total = Sums::new(gradients.len());
    for (k, wk) in directions(d, 2 * n + 4) {
        let mut direction = Sums::new(gradients.len());
        let frame = tangents(d, &k);
        let alongs: Vec<Along> = gradients.iter().map(|g| along(g, &k, d, t, &a)).collect();
        for &(xn, wn) in &half {
            for (xt, wt) in &tangential_nodes {
                let mut g = [0.0; 3];
                for i in 0..d {
                    g[i] = g_scale
                        * (xn * k[i] + (0..d - 1).map(|s| xt[s] * frame[s][i]).sum::<f64>());
                }
                let gk = g_scale * xn;
                let w_g = wn * wt * gk;
                let mut node = Sums::new(gradients.len());
                for (y, wy) in &velocity_nodes {
                    // The pair's velocities in the lab, the collision rule on them, and the
                    // fluctuations C = c − u about the mean velocity at the contact point.
                    let mut c1 = [0.0; 3];
                    let mut c2 = [0.0; 3];
                    for i in 0..d {
                        c1[i] = u[i] + st * y[i] + 0.5 * g[i];
                        c2[i] = u[i] + st * y[i] - 0.5 * g[i];
                    }
                    let gk: f64 = (0..d).map(|i| (c1[i] - c2[i]) * k[i]).sum();
                    let mut c1p = [0.0; 3];
                    let mut c2p = [0.0; 3];
                    for i in 0..d {
                        c1p[i] = c1[i] - alpha * gk * k[i] - u[i];
                        c2p[i] = c2[i] + alpha * gk * k[i] - u[i];
                        c1[i] -= u[i];
                        c2[i] -= u[i];
                    }
                    let (h1, h2) = (0.5 * quad(&c1, &a), 0.5 * quad(&c2, &a));
                    let f = if options.quadratic {
                        (1.0 + h1) * (1.0 + h2)
                    } else {
                        1.0 + h1 + h2
                    };
                    let w = w_g * wy;
                    node.rate += w * f;
                    let mut delta = [[0.0; 3]; 3];
                    for i in 0..d {
                        node.momentum[i] += w * f * (c1p[i] + c2p[i] - c1[i] - c2[i]);
                        for j in 0..d {
                            delta[i][j] =
                                c1p[i] * c1p[j] + c2p[i] * c2p[j] - c1[i] * c1[j] - c2[i] * c2[j];
                        }
                    }
                    for i in 0..d {
                        for j in 0..d {
                            node.second[i][j] += w * f * delta[i][j];
                        }
                    }
                    for (s, g) in alongs.iter().enumerate() {
                        // (k·∇) ln(n φ_T) and (k·∇) h of each particle: particle 1 sits at
                        // r − Dk/2, particle 2 at r + Dk/2.
                        let log = |c: &[f64; 3]| {
                            let c2: f64 = (0..d).map(|i| c[i] * c[i]).sum();
                            let cu: f64 = (0..d).map(|i| c[i] * g.velocity[i]).sum();
                            g.density / state.density - d as f64 * g.temperature / (2.0 * t)
                                + c2 * g.temperature / (2.0 * t * t)
                                + cu / t
                        };
                        let hermite = |c: &[f64; 3]| {
                            let mut cau = 0.0;
                            for i in 0..d {
                                for j in 0..d {
                                    cau += c[i] * a[i][j] * g.velocity[j];
                                }
                            }
                            0.5 * quad(c, &g.a) - cau
                        };
                        let (e1, e2) = (log(&c1), log(&c2));
                        let (k1, k2) = (hermite(&c1), hermite(&c2));
                        let shape = if options.quadratic {
                            (1.0 + h1) * (1.0 + h2) * (e2 - e1) + (1.0 + h1) * k2 - (1.0 + h2) * k1
                        } else {
                            (1.0 + h1 + h2) * (e2 - e1) + k2 - k1
                        };
                        let out = &mut node.linear[s];
                        for i in 0..d {
                            for j in 0..d {
                                out[i][j] += w * half_d * shape * delta[i][j];
                            }
                        }
                        if options.own_centre {
                            // C₁ = c₁ − u(r − Dk/2) = C₁ + δ, C₂ = C₂ − δ, δ = (D/2)(k·∇)u:
                            // Δ(C_iC_j) gains −2α(g·k)(δ_i k_j + k_i δ_j), exactly.
                            for i in 0..d {
                                for j in 0..d {
                                    out[i][j] -= w
                                        * f
                                        * 2.0
                                        * alpha
                                        * gk
                                        * half_d
                                        * (g.velocity[i] * k[j] + k[i] * g.velocity[j]);
                                }
                            }
                        }
                    }
                }
                direction.add(&node, 1.0);
            }
        }
        total.add(&direction, wk);
    }
    let (rate_scale, scale) = (norm * pref, norm * pref * grains.mass);
    let mut source = Source {
        second: total.second,
        momentum: total.momentum,
        collision_rate: total.rate * rate_scale,
    };
    source.second.iter_mut().flatten().for_each(|v| *v *= scale);
    source.momentum.iter_mut().for_each(|v| *v *= scale);
    let mut linear = total.linear;
    linear
        .iter_mut()
        .flatten()
        .flatten()
        .for_each(|v| *v *= scale);
    Ok((source, linear))
}

/// Partial sums of the integrals: the collision rate, `Δ(C_i C_j)` and its parts linear in
/// each gradient set.
struct Sums {
    rate: f64,
    momentum: [f64; 3],
    second: [[f64; 3]; 3],
    linear: Vec<[[f64; 3]; 3]>,
}

impl Sums {
    fn new(gradients: usize) -> Self {
        Sums {
            rate: 0.0,
            momentum: [0.0; 3],
            second: [[0.0; 3]; 3],
            linear: vec![[[0.0; 3]; 3]; gradients],
        }
    }

    fn add(&mut self, other: &Sums, weight: f64) {
        self.rate += weight * other.rate;
        for i in 0..3 {
            self.momentum[i] += weight * other.momentum[i];
            for j in 0..3 {
                self.second[i][j] += weight * other.second[i][j];
                for (mine, theirs) in self.linear.iter_mut().zip(&other.linear) {
                    mine[i][j] += weight * theirs[i][j];
                }
            }
        }
    }
}

/// Contact directions on the unit circle (uniform angles: exact for trigonometric
/// polynomials of degree below `m`) or sphere (Gauss–Legendre in `cos θ` × uniform in φ), with
/// weights summing to the surface `2π` or `4π`.
fn directions(dim: usize, m: usize) -> Vec<([f64; 3], f64)> {
    let uniform = |j: usize| 2.0 * PI * (j as f64 + 0.5) / m as f64;
    if dim == 2 {
        return (0..m)
            .map(|j| {
                (
                    [uniform(j).cos(), uniform(j).sin(), 0.0],
                    2.0 * PI / m as f64,
                )
            })
            .collect();
    }
    let mut out = Vec::new();
    for (mu, w) in gauss_legendre(m / 2 + 1) {
        let s = (1.0 - mu * mu).sqrt();
        for j in 0..m {
            let p = uniform(j);
            out.push(([s * p.cos(), s * p.sin(), mu], w * 2.0 * PI / m as f64));
        }
    }
    out
}

/// Unit vectors completing `k` to an orthonormal frame (one in 2D, two in 3D).
fn tangents(dim: usize, k: &[f64; 3]) -> [[f64; 3]; 2] {
    if dim == 2 {
        return [[-k[1], k[0], 0.0], [0.0; 3]];
    }
    let helper = if k[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let dot: f64 = (0..3).map(|i| helper[i] * k[i]).sum();
    let mut t1 = [0.0; 3];
    for i in 0..3 {
        t1[i] = helper[i] - dot * k[i];
    }
    let len = t1.iter().map(|x| x * x).sum::<f64>().sqrt();
    t1.iter_mut().for_each(|x| *x /= len);
    let t2 = [
        k[1] * t1[2] - k[2] * t1[1],
        k[2] * t1[0] - k[0] * t1[2],
        k[0] * t1[1] - k[1] * t1[0],
    ];
    [t1, t2]
}

/// The tensor product of a one-dimensional rule with itself, `dim` times (a 0-dimensional
/// product is the single node of weight 1).
fn product(rule: &[(f64, f64)], dim: usize) -> Vec<([f64; 3], f64)> {
    let mut out = vec![([0.0; 3], 1.0)];
    for axis in 0..dim {
        out = out
            .into_iter()
            .flat_map(|(x, w)| {
                rule.iter().map(move |&(xi, wi)| {
                    let mut y = x;
                    y[axis] = xi;
                    (y, w * wi)
                })
            })
            .collect();
    }
    out
}

/// The Gauss rule of the three-term recurrence `p_{k+1} = (x − a_k) p_k − b_k p_{k−1}` whose
/// weight has total mass `mu0` (Golub & Welsch 1969).
fn golub_welsch(a: &[f64], b: &[f64], mu0: f64) -> Vec<(f64, f64)> {
    let n = a.len();
    let mut jacobi = DMatrix::zeros(n, n);
    for k in 0..n {
        jacobi[(k, k)] = a[k];
        if k + 1 < n {
            let s = b[k + 1].sqrt();
            jacobi[(k, k + 1)] = s;
            jacobi[(k + 1, k)] = s;
        }
    }
    let eig = jacobi.symmetric_eigen();
    let mut rule: Vec<(f64, f64)> = (0..n)
        .map(|k| (eig.eigenvalues[k], mu0 * eig.eigenvectors[(0, k)].powi(2)))
        .collect();
    rule.sort_by(|x, y| x.0.total_cmp(&y.0));
    rule
}

/// Gauss–Hermite: weight `e^{−x²}` on the real line.
fn gauss_hermite(n: usize) -> Vec<(f64, f64)> {
    let b: Vec<f64> = (0..n).map(|k| k as f64 / 2.0).collect();
    golub_welsch(&vec![0.0; n], &b, PI.sqrt())
}

/// Gauss–Legendre on `[−1, 1]`.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let b: Vec<f64> = (0..n)
        .map(|k| {
            let k = k as f64;
            k * k / (4.0 * k * k - 1.0)
        })
        .collect();
    golub_welsch(&vec![0.0; n], &b, 2.0)
}

/// Half-range Gauss–Hermite: weight `e^{−x²}` on `[0, ∞)`. Its recurrence has no closed form;
/// it comes from the Stieltjes procedure on a fine discretization of the weight (composite
/// Gauss–Legendre on `[0, 12]`, beyond which `e^{−x²}` is below 10⁻⁶²).
fn half_range_hermite(n: usize) -> Vec<(f64, f64)> {
    let (panels, per) = (48, 16);
    let local = gauss_legendre(per);
    let h = 12.0 / panels as f64;
    let fine: Vec<(f64, f64)> = (0..panels)
        .flat_map(|p| {
            let mid = (p as f64 + 0.5) * h;
            local
                .iter()
                .map(move |&(x, w)| {
                    let x = mid + 0.5 * h * x;
                    (x, 0.5 * h * w * (-x * x).exp())
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    let mut prev = vec![0.0; fine.len()];
    let mut cur = vec![1.0; fine.len()];
    let mut norm_prev = 1.0;
    for k in 0..n {
        let norm: f64 = fine.iter().zip(&cur).map(|(&(_, w), p)| w * p * p).sum();
        a[k] = fine
            .iter()
            .zip(&cur)
            .map(|(&(x, w), p)| w * x * p * p)
            .sum::<f64>()
            / norm;
        b[k] = if k == 0 { 0.0 } else { norm / norm_prev };
        let next: Vec<f64> = fine
            .iter()
            .zip(cur.iter().zip(&prev))
            .map(|(&(x, _), (p, q))| (x - a[k]) * p - b[k] * q)
            .collect();
        (prev, cur, norm_prev) = (cur, next, norm);
    }
    golub_welsch(&a, &b, PI.sqrt() / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The source of the pair product taken whole, not linearised: particle 1's distribution
    /// is the state at `r − εDk/2`, particle 2's at `r + εDk/2` (fields extrapolated linearly
    /// with `gradients`), each fluctuation about its own centre's mean velocity (or, without
    /// `own_centre`, the contact point's). 2D, fine rules about the contact point's
    /// Maxwellian: the Gaussian ratios make the integrand smooth but not polynomial.
    fn two_centres(
        state: &State,
        gradients: &Gradients,
        grains: &Grains,
        own_centre: bool,
        eps: f64,
    ) -> [[f64; 3]; 3] {
        let d = 2;
        let n_nodes = 14;
        let full = gauss_hermite(n_nodes);
        let half = half_range_hermite(n_nodes);
        let t = (state.moments[0][0] + state.moments[1][1]) / 2.0;
        let (st, g_scale) = (t.sqrt(), 2.0 * t.sqrt());
        let alpha = 0.5 * (1.0 + grains.restitution);
        let dia = grains.diameter;
        let mut out = [[0.0; 3]; 3];
        for (k, wk) in directions(d, 40) {
            let t1 = [-k[1], k[0], 0.0];
            // The two centres' states: fields at ∓ εD k/2.
            let at = |sign: f64| {
                let s = sign * eps * 0.5 * dia;
                let dot = |v: &[f64; 3]| k[0] * v[0] + k[1] * v[1];
                let n = state.density + s * dot(&gradients.density);
                let u = [
                    state.velocity[0] + s * dot(&gradients.velocity[0]),
                    state.velocity[1] + s * dot(&gradients.velocity[1]),
                ];
                let mut m = [[0.0; 2]; 2];
                for i in 0..2 {
                    for j in 0..2 {
                        m[i][j] = state.moments[i][j] + s * dot(&gradients.moments[i][j]);
                    }
                }
                (n, u, m)
            };
            let (one, two) = (at(-1.0), at(1.0));
            // f(c)/(n φ_T(c − u_contact)) for a centre's state.
            let ratio = |(n, u, m): &(f64, [f64; 2], [[f64; 2]; 2]), c: &[f64; 2]| {
                let ta = (m[0][0] + m[1][1]) / 2.0;
                let cc = [c[0] - u[0], c[1] - u[1]];
                let c0 = [c[0] - state.velocity[0], c[1] - state.velocity[1]];
                let mut h = 0.0;
                for i in 0..2 {
                    for j in 0..2 {
                        let delta = if i == j { ta } else { 0.0 };
                        h += cc[i] * (m[i][j] - delta) / (ta * ta) * cc[j];
                    }
                }
                let r2 = cc[0] * cc[0] + cc[1] * cc[1];
                let r0 = c0[0] * c0[0] + c0[1] * c0[1];
                n / state.density
                    * (t / ta)
                    * (-r2 / (2.0 * ta) + r0 / (2.0 * t)).exp()
                    * (1.0 + 0.5 * h)
            };
            for &(xn, wn) in &half {
                for &(xt, wt) in &full {
                    let g = [
                        g_scale * (xn * k[0] + xt * t1[0]),
                        g_scale * (xn * k[1] + xt * t1[1]),
                    ];
                    let gk = g_scale * xn;
                    for &(y0, w0) in &full {
                        for &(y1, w1) in &full {
                            let v = [state.velocity[0] + st * y0, state.velocity[1] + st * y1];
                            let c1 = [v[0] + 0.5 * g[0], v[1] + 0.5 * g[1]];
                            let c2 = [v[0] - 0.5 * g[0], v[1] - 0.5 * g[1]];
                            let w =
                                wk * wn * wt * w0 * w1 * gk * ratio(&one, &c1) * ratio(&two, &c2);
                            let (u1, u2) = if own_centre {
                                (one.1, two.1)
                            } else {
                                let u = [state.velocity[0], state.velocity[1]];
                                (u, u)
                            };
                            for i in 0..2 {
                                for j in 0..2 {
                                    let p = |c: &[f64; 2], u: &[f64; 2], s: f64| {
                                        (c[i] - u[i] + s * alpha * gk * k[i])
                                            * (c[j] - u[j] + s * alpha * gk * k[j])
                                    };
                                    out[i][j] += w
                                        * (p(&c1, &u1, -1.0) + p(&c2, &u2, 1.0)
                                            - p(&c1, &u1, 0.0)
                                            - p(&c2, &u2, 0.0));
                                }
                            }
                        }
                    }
                }
            }
        }
        let scale = grains.mass * grains.g0 * state.density.powi(2) * dia / 2.0 / PI.powi(2);
        out.iter_mut().flatten().for_each(|v| *v *= scale);
        out
    }

    /// The gradient terms are the derivative of the two-centre source at zero separation: an
    /// independent check of the linearisation (the log-derivatives of `n φ_T`, the derivative
    /// of `A` and the own-centre shift). Central differences at ε = 10⁻³ err by ~ε².
    #[test]
    fn the_gradient_terms_are_the_derivative_of_the_two_centre_source() {
        let state = State {
            dim: 2,
            density: 0.4,
            velocity: [0.3, -0.1, 0.0],
            moments: [[1.3, -0.25, 0.0], [-0.25, 0.8, 0.0], [0.0; 3]],
        };
        let mut g = Gradients {
            density: [-0.2, 0.15, 0.0],
            ..Gradients::default()
        };
        g.velocity[0] = [0.1, 0.7, 0.0];
        g.velocity[1] = [-0.2, 0.05, 0.0];
        g.moments[0][0] = [0.1, -0.3, 0.0];
        g.moments[1][1] = [0.2, 0.1, 0.0];
        g.moments[0][1] = [-0.05, 0.12, 0.0];
        g.moments[1][0] = g.moments[0][1];
        let grains = Grains {
            diameter: 1.2,
            mass: 1.0,
            restitution: 0.7,
            g0: 1.0,
        };
        let scale = state.density.powi(2) * grains.diameter;
        for own_centre in [true, false] {
            let options = Options {
                own_centre,
                ..Options::default()
            };
            let (_, linear) =
                integrate(&state, &grains, &options, std::slice::from_ref(&g)).unwrap();
            let eps = 1e-3;
            let plus = two_centres(&state, &g, &grains, own_centre, eps);
            let minus = two_centres(&state, &g, &grains, own_centre, -eps);
            for i in 0..2 {
                for j in 0..2 {
                    let derivative = (plus[i][j] - minus[i][j]) / (2.0 * eps);
                    assert!(
                        (derivative - linear[0][i][j]).abs() < 1e-6 * scale,
                        "own centre {own_centre}, χ_{i}{j}: linear part {} vs two-centre derivative {derivative}",
                        linear[0][i][j]
                    );
                }
            }
        }
    }

    /// ∫_0^∞ x^p e^{−x²} dx = Γ((p+1)/2)/2.
    #[test]
    fn the_rules_integrate_polynomials_exactly() {
        let hr = half_range_hermite(6);
        for p in 0..12 {
            let exact = statrs::function::gamma::gamma((p as f64 + 1.0) / 2.0) / 2.0;
            let got: f64 = hr.iter().map(|&(x, w)| w * x.powi(p)).sum();
            assert!(
                (got - exact).abs() < 1e-13 * exact,
                "x^{p}: {got} vs {exact}"
            );
        }
        let gh = gauss_hermite(6);
        for p in (0..12).step_by(2) {
            let exact = statrs::function::gamma::gamma((p as f64 + 1.0) / 2.0);
            let got: f64 = gh.iter().map(|&(x, w)| w * x.powi(p)).sum();
            assert!(
                (got - exact).abs() < 1e-13 * exact,
                "x^{p}: {got} vs {exact}"
            );
        }
        let surface: f64 = directions(3, 16).iter().map(|(_, w)| w).sum();
        assert!((surface - 4.0 * PI).abs() < 1e-12);
    }
}
