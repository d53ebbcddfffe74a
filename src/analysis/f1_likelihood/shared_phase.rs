//! From the free Fourier form to Goldhirsch–Tan's shared phases: the minimum-distance fit
//! under the free form's covariance, and its χ² as the test of whether the phases are shared.

use super::family::{Basis, Harmonic};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// The shared-phase parameters `[b1,0, b2,0, (b0,j, b1,j, b2,j, φ_j = 2jδ_j) for j ≤ J]`,
/// their covariance, and the χ² of the constraint with its degrees of freedom (`2J`).
pub struct Projection {
    /// Parameters.
    pub gamma: Vec<f64>,
    /// Their covariance, row-major.
    pub covariance: Vec<f64>,
    /// Minimum of `(β − g(γ))ᵀ C⁻¹ (β − g(γ))`.
    pub chi2: f64,
}

/// The free-form coefficients `β` of a shared-phase parameter vector.
fn free_of(basis: &Basis, gamma: &[f64]) -> Vec<f64> {
    basis
        .terms
        .iter()
        .map(|&(i, h)| match h {
            Harmonic::Cos(0) => gamma[i - 1],
            Harmonic::Cos(k) => gamma[2 + 4 * (k - 1) + i] * gamma[2 + 4 * (k - 1) + 3].sin(),
            Harmonic::Sin(k) => gamma[2 + 4 * (k - 1) + i] * gamma[2 + 4 * (k - 1) + 3].cos(),
        })
        .collect()
}

/// `∂β/∂γ`, `(P, 2 + 4J)` row-major.
fn jacobian(basis: &Basis, gamma: &[f64]) -> DMatrix<f64> {
    let mut jac = DMatrix::zeros(basis.len(), 2 + 4 * basis.j);
    for (r, &(i, h)) in basis.terms.iter().enumerate() {
        match h {
            Harmonic::Cos(0) => jac[(r, i - 1)] = 1.0,
            Harmonic::Cos(k) | Harmonic::Sin(k) => {
                let o = 2 + 4 * (k - 1);
                let (b, phi) = (gamma[o + i], gamma[o + 3]);
                let is_cos = matches!(h, Harmonic::Cos(_));
                jac[(r, o + i)] = if is_cos { phi.sin() } else { phi.cos() };
                jac[(r, o + 3)] = if is_cos {
                    b * phi.cos()
                } else {
                    -b * phi.sin()
                };
            }
        }
    }
    jac
}

/// The minimum-distance shared-phase fit of free coefficients `beta` with covariance `cov`.
pub fn project(basis: &Basis, beta: &[f64], cov: &[f64]) -> Projection {
    let p = basis.len();
    let coef = |i: usize, h: Harmonic| basis.index(i, h).map_or(0.0, |x| beta[x]);
    // Start: per harmonic, the principal axis of the (sin, cos) coefficients of b0, b1, b2.
    let mut gamma = vec![coef(1, Harmonic::Cos(0)), coef(2, Harmonic::Cos(0))];
    for k in 1..=basis.j {
        let sc: Vec<(f64, f64)> = (0..3)
            .map(|i| (coef(i, Harmonic::Sin(k)), coef(i, Harmonic::Cos(k))))
            .collect();
        let (sxx, sxy, syy) = sc.iter().fold((0.0, 0.0, 0.0), |a, &(s, c)| {
            (a.0 + s * s, a.1 + s * c, a.2 + c * c)
        });
        let phi = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        gamma.extend(sc.iter().map(|&(s, c)| s * phi.cos() + c * phi.sin()));
        gamma.push(phi);
    }
    let c = DMatrix::from_row_slice(p, p, cov);
    let w = c
        .clone()
        .cholesky()
        .map(|ch| ch.inverse())
        .unwrap_or_else(|| {
            c.clone()
                .pseudo_inverse(1e-300)
                .unwrap_or(DMatrix::identity(p, p))
        });
    let b = DVector::from_column_slice(beta);
    let chi2_of = |g: &[f64]| {
        let r = &b - DVector::from_vec(free_of(basis, g));
        (r.transpose() * &w * &r)[(0, 0)]
    };
    let mut chi2 = chi2_of(&gamma);
    let mut info = DMatrix::identity(gamma.len(), gamma.len());
    for _ in 0..50 {
        let jac = jacobian(basis, &gamma);
        info = jac.transpose() * &w * &jac;
        let r = &b - DVector::from_vec(free_of(basis, &gamma));
        let rhs = jac.transpose() * &w * r;
        // A whisper of damping keeps an undetermined phase (all b_i,j ≈ 0) solvable.
        let damped = &info + DMatrix::from_diagonal(&info.diagonal().map(|d| 1e-12 * d + 1e-300));
        let Some(step) = damped.lu().solve(&rhs) else {
            break;
        };
        let mut t = 1.0;
        let mut improved = false;
        while t > 1e-6 {
            let trial: Vec<f64> = gamma
                .iter()
                .zip(step.iter())
                .map(|(g, s)| g + t * s)
                .collect();
            let c2 = chi2_of(&trial);
            if c2 <= chi2 {
                let done = chi2 - c2 <= 1e-12 * (1.0 + chi2);
                gamma = trial;
                chi2 = c2;
                improved = !done;
                break;
            }
            t *= 0.5;
        }
        if !improved {
            break;
        }
    }
    // Phases in (−π/2, π/2] (δ_j in (−π/4j, π/4j]), the amplitudes' signs following.
    for k in 1..=basis.j {
        let o = 2 + 4 * (k - 1);
        let turns = ((gamma[o + 3] - PI / 2.0) / PI).ceil();
        gamma[o + 3] -= turns * PI;
        if (turns as i64).rem_euclid(2) == 1 {
            for i in 0..3 {
                gamma[o + i] = -gamma[o + i];
            }
        }
    }
    let cov = info
        .clone()
        .try_inverse()
        .or_else(|| info.pseudo_inverse(1e-300).ok())
        .unwrap_or_else(|| DMatrix::from_element(gamma.len(), gamma.len(), f64::INFINITY));
    Projection {
        covariance: cov.transpose().as_slice().to_vec(),
        gamma,
        chi2,
    }
}
