//! The source along a chute's height as polynomials, tabulated once per restitution: quadratic in the anisotropy, linear in the dimensionless height gradients.
//!
//! In a chute (`u = u_x(y) x̂`, no shear in `z`) write `M = T (I + B)` with `B` traceless and
//! its free entries `z` (2D: `B_yy, B_xy`, with `B_xx = −B_yy`; 3D: `B_xx, B_yy, B_xy`, with
//! `B_zz = −B_xx − B_yy`). The definition's integrand is a polynomial in `B` of degree two
//! times Gaussians, so
//! `χ(m C_i C_j) = m g₀ n² D^{d−1} T^{3/2} [Q⁰_ij(z) + Σ_s γ_s Q^s_ij(z)]`
//! with the dimensionless gradients `γ = (D n′/n, D T′/T, D u_x′/√T, D z′)` and each `Q`
//! quadratic in `z`. [`Table::new`] finds every `Q` from the quadrature at the points of a
//! design on which a quadratic is determined (0, `±h e_a`, `h (e_a + e_b)`), so that a chute
//! profile evaluates polynomials instead of integrals.

// Tensor components in index notation, as the equations write them.
#![allow(clippy::needless_range_loop)]

use super::quadrature::integrate;
use super::{Gradients, Grains, Options, State};
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// The components a chute needs: `xx, yy, zz, xy` (`zz` is 0 in 2D).
pub(crate) const OUTPUTS: usize = 4;

/// The tabulated source of one dimension, restitution and set of options.
pub(crate) struct Table {
    dim: usize,
    /// Per part (0: homogeneous, then one per gradient), per output, the coefficients of the
    /// monomials [`monomials`] of `z`.
    parts: Vec<[Vec<f64>; OUTPUTS]>,
    /// Collisions per unit volume and time over `n² D^{d−1} √T` (`g₀` = 1), as the same
    /// polynomial.
    rate: Vec<f64>,
}

/// Free entries of `B`: 2 in 2D, 3 in 3D.
pub(crate) fn free(dim: usize) -> usize {
    dim
}

/// `B` from its free entries `z`.
pub(crate) fn b_matrix(dim: usize, z: &[f64]) -> [[f64; 3]; 3] {
    let mut b = [[0.0; 3]; 3];
    if dim == 2 {
        b[1][1] = z[0];
        b[0][0] = -z[0];
        b[0][1] = z[1];
    } else {
        b[0][0] = z[0];
        b[1][1] = z[1];
        b[2][2] = -z[0] - z[1];
        b[0][1] = z[2];
    }
    b[1][0] = b[0][1];
    b
}

/// The monomials of degree up to two in `z`: 1, `z_a`, `z_a z_b` (`a ≤ b`).
fn monomials(z: &[f64]) -> Vec<f64> {
    let mut out = vec![1.0];
    out.extend_from_slice(z);
    for a in 0..z.len() {
        for b in a..z.len() {
            out.push(z[a] * z[b]);
        }
    }
    out
}

fn dot(c: &[f64], m: &[f64]) -> f64 {
    c.iter().zip(m).map(|(a, b)| a * b).sum()
}

impl Table {
    /// Tabulates the source for grains of restitution `restitution` in `dim` dimensions.
    pub(crate) fn new(dim: usize, restitution: f64, options: &Options) -> Result<Self> {
        let p = free(dim);
        let h = 0.25;
        let mut design: Vec<Vec<f64>> = vec![vec![0.0; p]];
        for a in 0..p {
            for s in [h, -h] {
                let mut z = vec![0.0; p];
                z[a] = s;
                design.push(z);
            }
        }
        for a in 0..p {
            for b in a + 1..p {
                let mut z = vec![0.0; p];
                z[a] = h;
                z[b] = h;
                design.push(z);
            }
        }
        let grains = Grains {
            diameter: 1.0,
            mass: 1.0,
            restitution,
            g0: 1.0,
        };
        // The unit gradients along y (axis 1) at T = n = D = 1.
        let gradients = |m: &[[f64; 3]; 3]| -> Vec<Gradients> {
            let mut out = Vec::new();
            let mut g = Gradients::default();
            g.density[1] = 1.0;
            out.push(g);
            let mut g = Gradients::default();
            for i in 0..3 {
                for j in 0..3 {
                    g.moments[i][j][1] = m[i][j];
                }
            }
            out.push(g);
            let mut g = Gradients::default();
            g.velocity[0][1] = 1.0;
            out.push(g);
            for a in 0..p {
                let mut unit = vec![0.0; p];
                unit[a] = 1.0;
                let e = b_matrix(dim, &unit);
                let mut g = Gradients::default();
                for i in 0..3 {
                    for j in 0..3 {
                        g.moments[i][j][1] = e[i][j];
                    }
                }
                out.push(g);
            }
            out
        };
        let parts = 4 + p;
        let evaluate = |z: &Vec<f64>| {
            let b = b_matrix(dim, z);
            let mut m = [[0.0; 3]; 3];
            for i in 0..dim {
                for j in 0..dim {
                    m[i][j] = b[i][j] + if i == j { 1.0 } else { 0.0 };
                }
            }
            let state = State {
                dim,
                density: 1.0,
                velocity: [0.0; 3],
                moments: m,
            };
            integrate(&state, &grains, options, &gradients(&m))
        };
        // The design's points are independent integrals (3D: ~10⁶ nodes each).
        #[cfg(feature = "parallel")]
        let sources: Vec<_> = {
            use rayon::prelude::*;
            design.par_iter().map(evaluate).collect()
        };
        #[cfg(not(feature = "parallel"))]
        let sources: Vec<_> = design.iter().map(evaluate).collect();
        let mut values = vec![[const { Vec::new() }; OUTPUTS]; parts];
        let mut rates = Vec::new();
        let rows: Vec<Vec<f64>> = design.iter().map(|z| monomials(z)).collect();
        let pick = |s: &[[f64; 3]; 3]| [s[0][0], s[1][1], s[2][2], s[0][1]];
        for result in sources {
            let (whole, linear) = result?;
            for (o, v) in pick(&whole.second).into_iter().enumerate() {
                values[0][o].push(v);
            }
            for (part, l) in linear.iter().enumerate() {
                for (o, v) in pick(l).into_iter().enumerate() {
                    values[part + 1][o].push(v);
                }
            }
            rates.push(whole.collision_rate);
        }
        let k = rows.len();
        let vandermonde = DMatrix::from_fn(k, k, |r, c| rows[r][c]);
        let lu = vandermonde.lu();
        let solve = |v: &[f64]| -> Result<Vec<f64>> {
            lu.solve(&DVector::from_column_slice(v))
                .map(|x| x.iter().copied().collect())
                .ok_or_else(|| Error::Input("moment table: singular design".into()))
        };
        let mut table = Table {
            dim,
            parts: Vec::with_capacity(parts),
            rate: solve(&rates)?,
        };
        for part in &values {
            let mut coef = [const { Vec::new() }; OUTPUTS];
            for o in 0..OUTPUTS {
                coef[o] = solve(&part[o])?;
            }
            table.parts.push(coef);
        }
        Ok(table)
    }

    /// `χ_ij/(m g₀ n² D^{d−1} T^{3/2})` (`xx, yy, zz, xy`) at anisotropy `z` without the velocity
    /// gradient's part, and that part per unit `γ_u = D u_x′/√T`; `gamma` holds the other
    /// gradients `(D n′/n, D T′/T, D z′)`.
    pub(crate) fn source(&self, z: &[f64], gamma: &[f64]) -> ([f64; OUTPUTS], [f64; OUTPUTS]) {
        let m = monomials(z);
        let mut rest = [0.0; OUTPUTS];
        let mut shear = [0.0; OUTPUTS];
        for o in 0..OUTPUTS {
            rest[o] = dot(&self.parts[0][o], &m)
                + gamma[0] * dot(&self.parts[1][o], &m)
                + gamma[1] * dot(&self.parts[2][o], &m)
                + (0..free(self.dim))
                    .map(|a| gamma[2 + a] * dot(&self.parts[4 + a][o], &m))
                    .sum::<f64>();
            shear[o] = dot(&self.parts[3][o], &m);
        }
        (rest, shear)
    }

    /// Collisions per unit volume and time over `n² D^{d−1} √T` (dilute).
    pub(crate) fn rate(&self, z: &[f64]) -> f64 {
        dot(&self.rate, &monomials(z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::moments::source_at;

    /// The polynomials reproduce the quadrature at states and gradients off the design.
    #[test]
    fn the_table_is_the_quadrature() {
        for dim in [2, 3] {
            let options = Options {
                nodes: if dim == 2 { 6 } else { 5 },
                ..Options::default()
            };
            let table = Table::new(dim, 0.8, &options).unwrap();
            let z: Vec<f64> = [-0.13, -0.31, 0.07][..dim].to_vec();
            let (n, t, dia) = (0.3, 1.7, 1.4);
            // Gradients along y: n′, T′, u′ and z′.
            let (dn, dt, du) = (-0.11, 0.05, 0.4);
            let dz: Vec<f64> = [0.02, -0.03, 0.01][..dim].to_vec();
            let b = b_matrix(dim, &z);
            let db = b_matrix(dim, &dz);
            let mut state = State {
                dim,
                density: n,
                velocity: [0.3, 0.0, 0.0],
                moments: [[0.0; 3]; 3],
            };
            let mut g = Gradients::default();
            g.density[1] = dn;
            g.velocity[0][1] = du;
            for i in 0..dim {
                for j in 0..dim {
                    let delta = if i == j { 1.0 } else { 0.0 };
                    state.moments[i][j] = t * (delta + b[i][j]);
                    // M′ = T′(I + B) + T B′.
                    g.moments[i][j][1] = dt * (delta + b[i][j]) + t * db[i][j];
                }
            }
            let grains = Grains {
                diameter: dia,
                mass: 1.0,
                restitution: 0.8,
                g0: 1.0,
            };
            let direct = source_at(&state, &g, &grains, &options).unwrap().second;
            let mut gamma = vec![dia * dn / n, dia * dt / t];
            gamma.extend(dz.iter().map(|x| dia * x));
            let (rest, shear) = table.source(&z, &gamma);
            let scale = n * n * dia.powi(dim as i32 - 1) * t.powf(1.5);
            let gu = dia * du / t.sqrt();
            let pick = [direct[0][0], direct[1][1], direct[2][2], direct[0][1]];
            for o in 0..OUTPUTS {
                let got = scale * (rest[o] + gu * shear[o]);
                assert!(
                    (got - pick[o]).abs() < 1e-11 * scale,
                    "{dim}D output {o}: table {got} vs quadrature {}",
                    pick[o]
                );
            }
        }
    }
}
