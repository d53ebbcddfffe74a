//! Nonlinear least squares of a scalar model `y ≈ model(params, x)` with the
//! `levenberg-marquardt` crate (finite-difference Jacobian), and small linear fits.

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn};

/// A model `f(params, x)`.
pub type Model = fn(&[f64], f64) -> f64;

struct Curve<'a> {
    x: &'a [f64],
    y: &'a [f64],
    weight: &'a [f64],
    model: Model,
    params: DVector<f64>,
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Curve<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, p: &DVector<f64>) {
        self.params.copy_from(p);
    }

    fn params(&self) -> DVector<f64> {
        self.params.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let p = self.params.as_slice();
        let r = DVector::from_iterator(
            self.x.len(),
            self.x
                .iter()
                .zip(self.y)
                .zip(self.weight)
                .map(|((&x, &y), &w)| w * ((self.model)(p, x) - y)),
        );
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let p = self.params.as_slice().to_vec();
        let mut j = DMatrix::zeros(self.x.len(), p.len());
        for k in 0..p.len() {
            let h = 1e-7 * (1.0 + p[k].abs());
            let (mut up, mut down) = (p.clone(), p.clone());
            up[k] += h;
            down[k] -= h;
            for (i, (&x, &w)) in self.x.iter().zip(self.weight).enumerate() {
                j[(i, k)] = w * ((self.model)(&up, x) - (self.model)(&down, x)) / (2.0 * h);
            }
        }
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// Minimizes `Σ w² (model(p, x) − y)²` from `start`; returns the parameters and the final
/// weighted sum of squares. Falls back to `start` if the minimizer fails.
pub fn fit(model: Model, x: &[f64], y: &[f64], weight: &[f64], start: &[f64]) -> (Vec<f64>, f64) {
    let problem = Curve {
        x,
        y,
        weight,
        model,
        params: DVector::from_column_slice(start),
    };
    let (done, report) = LevenbergMarquardt::new().minimize(problem);
    let p = done.params.as_slice().to_vec();
    if report.objective_function.is_finite() && p.iter().all(|v| v.is_finite()) {
        (p, 2.0 * report.objective_function)
    } else {
        (start.to_vec(), f64::INFINITY)
    }
}

/// Weighted linear least squares `y ≈ Σ_k c_k basis_k(x)`; `None` if singular, with fewer
/// points than basis functions, or with `x`, `y`, `weight` of different lengths.
pub fn linear(basis: &[fn(f64) -> f64], x: &[f64], y: &[f64], weight: &[f64]) -> Option<Vec<f64>> {
    if basis.is_empty() || x.len() < basis.len() || y.len() != x.len() || weight.len() != x.len() {
        return None;
    }
    let a = DMatrix::from_fn(x.len(), basis.len(), |i, k| weight[i] * basis[k](x[i]));
    let b = DVector::from_iterator(x.len(), y.iter().zip(weight).map(|(y, w)| y * w));
    // nalgebra's SVD need not converge on non-finite entries.
    if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
        return None;
    }
    let svd = a.svd(true, true);
    svd.solve(&b, 1e-12).ok().map(|c| c.as_slice().to_vec())
}
