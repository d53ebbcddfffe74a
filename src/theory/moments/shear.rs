//! Steady homogeneous simple shear in the method of moments: the second-moment balance `ρ(M_ik ∂_k u_j + M_jk ∂_k u_i) = χ_ij` solved for the temperature and the anisotropy.

use super::{Grains, State, closed_form};
use crate::error::{Error, Result};

/// The steady state of dilute simple shear `u_x = γ y`, in the units the state is measured in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shear {
    /// `T/(Dγ)²`.
    pub temperature: f64,
    /// `(M_xx − M_yy)/T`: the normal stress difference over the pressure (dilute, `P = ρM`).
    pub normal_stress_difference: f64,
    /// `M_xy/T = b_xy`: the shear stress over the pressure.
    pub shear_stress_ratio: f64,
    /// `M_yy/M_xx`.
    pub anisotropy: f64,
}

/// Solves the balance of homogeneous simple shear at number density `density` (the closed
/// form of the source; its temperature scale drops out, so the solution is found at `T` = 1
/// and scaled). `quadratic` keeps the terms quadratic in `b`.
pub fn simple_shear(dim: usize, density: f64, grains: &Grains, quadratic: bool) -> Result<Shear> {
    if grains.restitution >= 1.0 {
        return Err(Error::Input(
            "simple shear: an elastic gas has no steady shear (restitution below 1 needed)".into(),
        ));
    }
    // Unknowns: the diagonal B_xx … (all but the last, which keeps tr B = 0), B_xy, and γ.
    let unknowns = dim + 1;
    let residual = |x: &[f64]| -> Result<Vec<f64>> {
        let mut m = [[0.0; 3]; 3];
        let mut trace = 0.0;
        for i in 0..dim - 1 {
            m[i][i] = 1.0 + x[i];
            trace += x[i];
        }
        m[dim - 1][dim - 1] = 1.0 - trace;
        m[0][1] = x[dim - 1];
        m[1][0] = x[dim - 1];
        let gamma = x[dim];
        let state = State {
            dim,
            density,
            velocity: [0.0; 3],
            moments: m,
        };
        let chi = closed_form(&state, grains, quadratic)?.second;
        let rho = density * grains.mass;
        let mut r: Vec<f64> = (0..dim)
            .map(|i| {
                chi[i][i]
                    - if i == 0 {
                        2.0 * rho * m[0][1] * gamma
                    } else {
                        0.0
                    }
            })
            .collect();
        r.push(chi[0][1] - rho * m[1][1] * gamma);
        Ok(r)
    };
    // The collision frequency at T = 1 sets the scale of γ.
    let nu = 4.0 * density * grains.diameter.powi(dim as i32 - 1);
    let mut x = vec![0.0; unknowns];
    x[0] = 0.1;
    x[dim - 1] = -0.2;
    x[dim] = nu;
    for _ in 0..100 {
        let r = residual(&x)?;
        let size: f64 = r.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let scale = density * grains.mass * nu;
        if size < 1e-13 * scale {
            let m = |i: usize| {
                if i + 1 < dim {
                    1.0 + x[i]
                } else {
                    1.0 - x[..dim - 1].iter().sum::<f64>()
                }
            };
            let (mxx, myy) = (m(0), m(1));
            return Ok(Shear {
                temperature: 1.0 / (grains.diameter * x[dim]).powi(2),
                normal_stress_difference: mxx - myy,
                shear_stress_ratio: x[dim - 1],
                anisotropy: myy / mxx,
            });
        }
        // Newton with a finite-difference Jacobian, steps halved while they do not reduce |r|.
        let mut jac = nalgebra::DMatrix::zeros(unknowns, unknowns);
        for j in 0..unknowns {
            let h = 1e-7 * x[j].abs().max(if j == dim { nu } else { 1.0 });
            let mut xp = x.clone();
            xp[j] += h;
            let rp = residual(&xp)?;
            for i in 0..unknowns {
                jac[(i, j)] = (rp[i] - r[i]) / h;
            }
        }
        let rhs = nalgebra::DVector::from_iterator(unknowns, r.iter().map(|v| -v));
        let Some(step) = jac.lu().solve(&rhs) else {
            break;
        };
        let mut lambda = 1.0;
        loop {
            let trial: Vec<f64> = x
                .iter()
                .zip(step.iter())
                .map(|(a, b)| a + lambda * b)
                .collect();
            if let Ok(rt) = residual(&trial) {
                let trial_size: f64 = rt.iter().map(|v| v.abs()).fold(0.0, f64::max);
                if trial_size < size || lambda < 1e-3 {
                    x = trial;
                    break;
                }
            }
            lambda /= 2.0;
            if lambda < 1e-3 {
                break;
            }
        }
    }
    Err(Error::Input(format!(
        "simple shear: the moment balance did not converge at restitution {}",
        grains.restitution
    )))
}
