//! Strumendo & Canu's method of moments (Phys. Rev. E 66, 041304, 2002): the collisional source of the second moments, in 2 and 3 dimensions, by quadrature from its definition and in closed form for a homogeneous state.
//!
//! The single-particle distribution is the Hermite series about the local Maxwellian truncated
//! at second order (the paper's Eqs. 4–8),
//! `f(c) = n φ_T(C) [1 + Σ_{i≤j} b_ij H_ij(C/√T)]`, `C = c − u`, which is the same as
//! `f = n φ_T(C) [1 + ½ C·A·C]` with `A = (M − T I)/T²`, `M_ij = ⟨C_i C_j⟩`, `T = tr M / d`.
//! The collisional source of a property `ψ(c)` (Eq. 19) is
//!
//! `χ(ψ) = (D^{d−1}/2) ∫dk ∫dc₁ ∫dc₂ Θ(g·k) (g·k) [ψ(c₁′) + ψ(c₂′) − ψ(c₁) − ψ(c₂)] g₀ f(c₁) f(c₂)`,
//!
//! with `g = c₁ − c₂`, `k` the unit vector from disk 1 to disk 2 at contact, and
//! `c₁′ = c₁ − ½(1+e)(g·k)k`, `c₂′ = c₂ + ½(1+e)(g·k)k`. For `ψ = m C_i C_j` it is the
//! collisional rate of change of `ρ⟨C_i C_j⟩` per unit volume (area in 2D). For a homogeneous
//! state [`source`] integrates the definition numerically and [`closed_form`] evaluates the
//! closed form derived in the manual's physics chapter; the tests hold one against the other.
//! [`source_at`] adds the terms linear in the gradients of `n`, `u` and `M` (the paper's
//! Eq. 22 and, each particle's fluctuation measured from the mean velocity at its own centre,
//! Eq. A7). [`chute`] solves the paper's steady chute flow (Eqs. 34–39) with the closure of
//! its third moments (Eqs. 25–33).

pub mod chute;
mod closed;
pub mod experiments;
mod quadrature;
mod shear;
mod table;

pub use closed::closed_form;
pub use quadrature::{source, source_at};
pub use shear::{Shear, simple_shear};

use crate::error::{Error, Result};

/// A homogeneous local state in `dim` = 2 or 3 dimensions.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// 2 (disks) or 3 (spheres).
    pub dim: usize,
    /// Number density `n` (per unit area in 2D, per unit volume in 3D).
    pub density: f64,
    /// Mean velocity `u` (its first `dim` components are used).
    pub velocity: [f64; 3],
    /// Second moments `M_ij = ⟨C_i C_j⟩` of the fluctuation velocity (the leading `dim × dim`
    /// block is used); symmetric and positive definite.
    pub moments: [[f64; 3]; 3],
}

/// The grains and their collisions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grains {
    /// Diameter `D`.
    pub diameter: f64,
    /// Mass `m`.
    pub mass: f64,
    /// Normal restitution `e`, from 0 to 1.
    pub restitution: f64,
    /// The pair correlation at contact `g₀`, a factor of the source (1 in the dilute limit).
    pub g0: f64,
}

/// The modelling choices; [`Default`] is the paper's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Keep the terms quadratic in `b` of the product `f(c₁) f(c₂)` (the paper keeps them).
    pub quadratic: bool,
    /// Nodes of each one-dimensional rule of the quadrature (velocities and angles); the
    /// default integrates the source exactly, up to round-off, with or without gradients.
    pub nodes: usize,
    /// Keep the terms linear in the gradients (the product of the two particles'
    /// distributions linearised about the contact point, the paper's Eq. 22).
    pub gradients: bool,
    /// With gradients: measure each particle's fluctuation from the mean velocity at its own
    /// centre (the paper's Eq. A7), not at the contact point.
    pub own_centre: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            quadratic: true,
            nodes: 5,
            gradients: true,
            own_centre: true,
        }
    }
}

/// Gradients of the local fields at the contact point: `∂/∂r_l` along axis `l` (the leading
/// `dim` entries are used).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Gradients {
    /// `∂n/∂r_l`.
    pub density: [f64; 3],
    /// `∂u_i/∂r_l` as `velocity[i][l]`.
    pub velocity: [[f64; 3]; 3],
    /// `∂M_ij/∂r_l` as `moments[i][j][l]` (symmetric in `i, j`).
    pub moments: [[[f64; 3]; 3]; 3],
}

/// Checks that every named value is a finite number above 0; the error starts with `what`.
pub(crate) fn positive(what: &str, values: &[(&str, f64)]) -> Result<()> {
    match values.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        Some((name, v)) => Err(Error::Input(format!(
            "{what}: {name} = {v}: a finite number above 0"
        ))),
        None => Ok(()),
    }
}

/// Checks that the gradients are finite and those of `M` symmetric.
pub(crate) fn check_gradients(g: &Gradients, d: usize) -> Result<()> {
    let bad = |m: String| Err(Error::Input(format!("moment source: {m}")));
    for l in 0..d {
        if !g.density[l].is_finite() {
            return bad(format!("∂n/∂r_{l} = {} is not finite", g.density[l]));
        }
        for i in 0..d {
            if !g.velocity[i][l].is_finite() {
                return bad(format!(
                    "∂u_{i}/∂r_{l} = {} is not finite",
                    g.velocity[i][l]
                ));
            }
            for j in 0..d {
                let (a, b) = (g.moments[i][j][l], g.moments[j][i][l]);
                if !a.is_finite() || (a - b).abs() > 1e-12 * (a.abs() + b.abs()) {
                    return bad(format!(
                        "∂M_{i}{j}/∂r_{l} = {a} (∂M_{j}{i}/∂r_{l} = {b}): finite and symmetric"
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The collisional sources of a state.
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    /// `χ(m C_i C_j)`: mass × velocity² per unit volume per unit time.
    pub second: [[f64; 3]; 3],
    /// `χ(m C_i)`: zero for any state (momentum is conserved at every collision).
    pub momentum: [f64; 3],
    /// Collisions per unit volume per unit time, `(D^{d−1}/2) ∫∫∫ Θ(g·k)(g·k) g₀ f f`.
    pub collision_rate: f64,
}

impl Source {
    /// The mean time between two collisions of one particle, `n / (2 × collision_rate)`
    /// (the paper's τ, Eq. 31, in 3D).
    pub fn collision_interval(&self, density: f64) -> f64 {
        density / (2.0 * self.collision_rate)
    }
}

/// What the quadrature and the closed form both need: the dimension, `T` and `A`.
pub(crate) struct Checked {
    pub dim: usize,
    pub temperature: f64,
    /// `A = (M − T I)/T²` (leading `dim × dim` block).
    pub a: [[f64; 3]; 3],
}

/// Checks that `state` and `grains` describe a realizable state; errors name the condition.
pub(crate) fn check(state: &State, grains: &Grains) -> Result<Checked> {
    let bad = |m: String| Err(Error::Input(format!("moment source: {m}")));
    let d = state.dim;
    if d != 2 && d != 3 {
        return bad(format!("dimension {d}: 2 (disks) or 3 (spheres)"));
    }
    positive(
        "moment source",
        &[
            ("density", state.density),
            ("diameter", grains.diameter),
            ("mass", grains.mass),
            ("g0", grains.g0),
        ],
    )?;
    let e = grains.restitution;
    if !(0.0..=1.0).contains(&e) {
        return bad(format!("restitution = {e}: a number from 0 to 1"));
    }
    if state.velocity[..d].iter().any(|v| !v.is_finite()) {
        return bad(format!(
            "mean velocity {:?} is not finite",
            &state.velocity[..d]
        ));
    }
    let m = &state.moments;
    for i in 0..d {
        for j in 0..d {
            if !m[i][j].is_finite() {
                return bad(format!("M[{i}][{j}] = {} is not finite", m[i][j]));
            }
            if (m[i][j] - m[j][i]).abs() > 1e-12 * (m[i][i].abs() + m[j][j].abs()) {
                return bad(format!(
                    "M is not symmetric: M[{i}][{j}] = {} against M[{j}][{i}] = {}",
                    m[i][j], m[j][i]
                ));
            }
        }
    }
    // Positive definite: every leading minor above 0 (Sylvester).
    let minor2 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let minor3 = if d == 3 {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    } else {
        1.0
    };
    if !(m[0][0] > 0.0 && minor2 > 0.0 && minor3 > 0.0) {
        return bad(format!(
            "M = {:?} is not positive definite: no velocity distribution has these second moments",
            &m[..d].iter().map(|r| &r[..d]).collect::<Vec<_>>()
        ));
    }
    let t = (0..d).map(|i| m[i][i]).sum::<f64>() / d as f64;
    let mut a = [[0.0; 3]; 3];
    for i in 0..d {
        for j in 0..d {
            let delta = if i == j { t } else { 0.0 };
            a[i][j] = (m[i][j] - delta) / (t * t);
        }
    }
    Ok(Checked {
        dim: d,
        temperature: t,
        a,
    })
}
