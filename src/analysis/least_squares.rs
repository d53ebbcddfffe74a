//! Small weighted linear least-squares fits.

use nalgebra::{DMatrix, DVector};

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
