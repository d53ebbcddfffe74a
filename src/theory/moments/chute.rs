//! Steady, fully developed dilute chute flow in the method of moments (Strumendo & Canu's Eqs. 34–39), integrated upward from a boundary height.
//!
//! Units: the grain diameter `D`, gravity `g` and the grain mass; heights from the boundary
//! height `y_b`. With `x` down the slope and `y` normal to it, `u = u_x(y)`, `P = ρM`
//! (collisional fluxes dropped) and the third moments closed by the paper's elementary
//! kinetic theory, `ρM_yii = −K̄ ρ τ T (1 + 2b_yy) ∂M_ii/∂y` and `M_yxy = 0`, the balances are
//!
//! - `P_yy′ = −ρ g cos θ`, `P_xy′ = ρ g sin θ` (momentum),
//! - `P_yy u_x′ = χ_xy` (the `C_x C_y` balance),
//! - `(ρ M_yxx)′ = χ_xx − 2 P_xy u_x′`, `(ρ M_yyy)′ = χ_yy`, `(ρ M_yzz)′ = χ_zz` (normal
//!   moments),
//!
//! a first-order system in `P_yy, P_xy`, the fluxes `F_i = ρ M_yii`, the `M_ii`, `u_x`, the
//! mass above `y_b` (and with sidewalls the plates' force above it).
//!
//! **Sidewalls** (2D, optional: [`ChuteProblem::plate_friction`]): the collision-triggered plate
//! friction of a chute run (`Δp = −μ_w′ J_n v̂` to each partner of every collision) takes
//! momentum `f = 2 μ_w′ Σ J_n` per unit area and time. In a dilute 2D gas the pairs' normal
//! impulses add up to `Σ J_n = tr Θ / D = 2 p_c / D`, with the Enskog collisional pressure
//! `p_c = ρ T (1 + e) ν g₀`, so `f = 4 μ_w′ ρ T (1 + e) ν g₀ / D`. Along `v̂ ≈ x̂ + C/u_x` (a fast
//! flow, `u_x ≫ √T`, to first order in `C/u_x`) it enters as `P_xy′ = ρ g sin θ − f`, a sink
//! `f M_xy/u_x` in the `C_x C_y` balance and `2 f M_yy/u_x` in the `C_y C_y` balance; nothing in
//! `C_x C_x` at that order. A constant Coulomb retardation `a_w`
//! ([`ChuteProblem::plate_retardation`], the random plate contacts' limit) is `f = ρ a_w`, with
//! the same sinks. `χ` carries the gradient terms, and is linear in `u_x′`, so the `C_xC_y`
//! balance is solved for `u_x′` at every evaluation. The integration is classical fourth-order
//! Runge–Kutta with a fixed step.

use super::Options;
use super::table::Table;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// How the collision interval `τ` of the closure is computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, schemars::JsonSchema)]
pub enum Interval {
    /// The collision rate of the truncated distribution at the local anisotropy, dilute
    /// (`g₀` = 1): the paper's Eq. 31, `τ = 1/[4nD²√(πT)(1 − b_xy²/60)]` for spheres with
    /// only `b_xy`, carried through for every `b`.
    #[default]
    Truncated,
    /// The Maxwellian's, `τ = 1/[4nD²√(πT)]` (spheres) or `1/[2nD√(πT)]` (disks): the
    /// simplification the paper makes for its Eq. 40.
    Maxwellian,
    /// [`Interval::Truncated`] divided by `g₀` (the dense gas's collision rate).
    Enskog,
}

/// The model's choices; [`Default`] is the paper's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChuteOptions {
    /// The collisional source.
    pub source: Options,
    /// The collision interval of the closure.
    pub interval: Interval,
    /// `K̄`, the mean distance to the last collision in units of `τ ⟨c⟩` (the paper's
    /// `K_y^{y±}`; 1 in its Sec. VIII).
    pub k_bar: f64,
    /// Multiply the source by `g₀` (the paper's Eq. 44, with the area fraction; in 3D from
    /// the volume fraction by Campbell and Brennen's conversion); without it, `g₀` = 1.
    pub g0: bool,
    /// Runge–Kutta step (in `D`).
    pub step: f64,
}

impl Default for ChuteOptions {
    fn default() -> Self {
        ChuteOptions {
            source: Options::default(),
            interval: Interval::default(),
            k_bar: 1.0,
            g0: true,
            step: 0.02,
        }
    }
}

/// The state at the boundary height `y_b`, where the integration starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Base {
    /// Solid fraction: area fraction of disks in 2D, volume fraction of spheres in 3D.
    pub solid_fraction: f64,
    /// Granular temperature `T = tr M / d` (in `gD`).
    pub temperature: f64,
    /// Mean velocity down the slope (in `√(gD)`).
    pub velocity: f64,
    /// `b_xx = (M_xx/T − 1)/2`.
    pub b_xx: f64,
    /// `b_yy` (in 2D, `b_xx + b_yy` must be 0; in 3D `b_zz = −b_xx − b_yy`).
    pub b_yy: f64,
    /// `b_xy = M_xy/T`; `None` takes the value with no load on the layer's top,
    /// `b_xy = −tan θ (1 + 2b_yy)` (then `P_xy = −tan θ P_yy` at every height). With
    /// sidewalls the plates carry part of the layer's weight along the slope and that
    /// relation fails: give `b_xy` (a chute run gives its own).
    pub b_xy: Option<f64>,
}

/// A chute problem: its dimension, slope, grains and boundary state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChuteProblem {
    /// 2 (disks) or 3 (spheres).
    pub dim: usize,
    /// Inclination `θ` (rad).
    pub angle: f64,
    /// Normal restitution `e`.
    pub restitution: f64,
    /// The state at `y_b`.
    pub base: Base,
    /// The largest height above `y_b` to integrate to (in `D`).
    pub height: f64,
    /// Sidewalls: the effective plate friction `μ_w′` of collision-triggered plate friction
    /// (see the module doc; 0: none, the paper's equations; 2D only).
    pub plate_friction: f64,
    /// Sidewalls: a constant Coulomb retardation `a_w` of every moving grain (in `g`; the
    /// random plate contacts' limit of many contacts, `f = ρ a_w`; 0: none; 2D only).
    pub plate_retardation: f64,
}

/// Where and why the integration stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// `b_xy` reached 0 (the shear stress vanishes: the velocity's maximum, the paper's top of
    /// the flowing layer).
    ShearFree,
    /// The solid fraction fell below 10⁻⁶ of its value at `y_b` (the layer is empty).
    Empty,
    /// The problem's height was reached.
    Height,
}

/// The predicted profiles above `y_b`, one entry per step (units of the module doc).
#[derive(Clone, Debug, Default, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ChuteProfile {
    /// Height above `y_b`.
    pub y: Vec<f64>,
    /// Solid fraction.
    pub solid_fraction: Vec<f64>,
    /// Mean velocity `u_x`.
    pub velocity: Vec<f64>,
    /// `T = tr M / d`.
    pub temperature: Vec<f64>,
    /// `M_xx`.
    pub m_xx: Vec<f64>,
    /// `M_yy`.
    pub m_yy: Vec<f64>,
    /// `M_zz` (0 in 2D).
    pub m_zz: Vec<f64>,
    /// `M_xy`.
    pub m_xy: Vec<f64>,
    /// `b_xy = M_xy/T`.
    pub b_xy: Vec<f64>,
    /// The elementary kinetic theory's `b_xy* = −τ (1 + 2b_yy) u_x′` (the paper's Eq. 45).
    pub b_xy_star: Vec<f64>,
    /// `M_yy / M_xx`.
    pub anisotropy: Vec<f64>,
    /// The heat flux `q_y = ½ Σ_i ρ M_yii` (per unit grain mass).
    pub heat_flux: Vec<f64>,
    /// `P_yy + g cos θ ∫_{y_b}^y ρ dy`: constant in an exact solution.
    pub normal_integral: Vec<f64>,
    /// `P_xy − g sin θ ∫_{y_b}^y ρ dy` (with sidewalls `+ ∫_{y_b}^y f dy`, the plates'
    /// force): constant in an exact solution.
    pub shear_integral: Vec<f64>,
    /// Why the integration stopped.
    pub stop: Option<Stop>,
    /// The height of the last entry.
    pub top: f64,
    /// `b_xy` used at `y_b`.
    pub base_b_xy: f64,
    /// Grains per unit area (2D: length) above `y_b` in the solution.
    pub mass: f64,
}

/// Solid fraction of number density `n` (in `D^{-d}`).
fn solid_fraction(dim: usize, n: f64) -> f64 {
    let pi = std::f64::consts::PI;
    if dim == 2 { n * pi / 4.0 } else { n * pi / 6.0 }
}

/// The pair correlation at contact of the paper's Eq. 44 (Verlet and Levesque's for disks),
/// of the area fraction; in 3D the volume fraction is converted first (Campbell & Brennen,
/// `ν = ν_2D^{3/2} 4/(3√π)`).
pub fn contact_g0(dim: usize, solid_fraction: f64) -> f64 {
    let area = if dim == 2 {
        solid_fraction
    } else {
        (solid_fraction * 3.0 * std::f64::consts::PI.sqrt() / 4.0).powf(2.0 / 3.0)
    };
    crate::theory::chi(area)
}

struct Model<'a> {
    problem: &'a ChuteProblem,
    options: &'a ChuteOptions,
    table: Table,
}

/// Unknowns: `P_yy, P_xy, F_1..F_d, M_11..M_dd, u_x, ∫ρ, ∫f` (`f` the plates' force).
type Y = Vec<f64>;

/// What one evaluation of the right-hand side derives from the unknowns.
struct Local {
    n: f64,
    m_xy: f64,
    temperature: f64,
    u_slope: f64,
    tau: f64,
}

impl Model<'_> {
    fn dim(&self) -> usize {
        self.problem.dim
    }

    fn fail(&self, y: f64, what: String) -> Error {
        Error::Input(format!(
            "moment chute ({}D, θ = {}, e = {}): at {y:.3} D above the boundary height {what}",
            self.dim(),
            self.problem.angle,
            self.problem.restitution
        ))
    }

    /// `τ` at number density `n`, temperature `t`, anisotropy `z` and `g₀`.
    fn interval(&self, n: f64, t: f64, z: &[f64], g0: f64) -> f64 {
        let zero = vec![0.0; z.len()];
        let rate = match self.options.interval {
            Interval::Maxwellian => self.table.rate(&zero),
            Interval::Truncated => self.table.rate(z),
            Interval::Enskog => g0 * self.table.rate(z),
        };
        // Per grain: 2 × (collisions per volume and time) / n = 2 n √T × rate.
        1.0 / (2.0 * n * t.sqrt() * rate)
    }

    /// The derivatives of the unknowns at height `y`, and what they were derived from.
    fn rate(&self, y: f64, x: &Y) -> Result<(Y, Local)> {
        let d = self.dim();
        let (s, c) = self.problem.angle.sin_cos();
        let (pyy, pxy) = (x[0], x[1]);
        let flux = &x[2..2 + d];
        let m: Vec<f64> = x[2 + d..2 + 2 * d].to_vec();
        if x.iter().any(|v| !v.is_finite()) {
            return Err(self.fail(y, "the solution is not finite".into()));
        }
        if m.iter().any(|&v| v <= 0.0) || pyy <= 0.0 {
            return Err(self.fail(
                y,
                format!("a normal moment or P_yy is not positive (M_ii = {m:?}, P_yy = {pyy:.4e}): the profile left the realizable states"),
            ));
        }
        let n = pyy / m[1];
        let m_xy = pxy / n;
        if m_xy * m_xy >= m[0] * m[1] {
            return Err(self.fail(
                y,
                format!(
                    "M is not positive definite (M_xy² = {:.4e} ≥ M_xx M_yy = {:.4e}): the shear stress outgrew the pressures",
                    m_xy * m_xy,
                    m[0] * m[1]
                ),
            ));
        }
        let t = m.iter().sum::<f64>() / d as f64;
        let z: Vec<f64> = if d == 2 {
            vec![m[1] / t - 1.0, m_xy / t]
        } else {
            vec![m[0] / t - 1.0, m[1] / t - 1.0, m_xy / t]
        };
        let nu = solid_fraction(d, n);
        let g0 = if self.options.g0 {
            contact_g0(d, nu)
        } else {
            1.0
        };
        if !(g0.is_finite() && g0 > 0.0) {
            return Err(self.fail(y, format!("the solid fraction {nu:.4} is out of range")));
        }
        let tau = self.interval(n, t, &z, g0);
        // The plates' force per unit area (zero without sidewalls) and its first-order sinks.
        let u = x[2 + 2 * d];
        let plates =
            4.0 * self.problem.plate_friction * n * t * (1.0 + self.problem.restitution) * nu * g0
                + n * self.problem.plate_retardation;
        if plates > 0.0 && u <= 0.0 {
            return Err(self.fail(
                y,
                format!("the plates' force needs a flow down the slope (u_x = {u:.4e})"),
            ));
        }
        let per_speed = if plates > 0.0 { plates / u } else { 0.0 };
        let k_bar = self.options.k_bar;
        // The closure inverted: ∂M_ii/∂y = −F_i/(K̄ n τ M_yy).
        let dm: Vec<f64> = flux.iter().map(|f| -f / (k_bar * n * tau * m[1])).collect();
        let (dpyy, dpxy) = (-n * c, n * s - plates);
        let dn = (dpyy - n * dm[1]) / m[1];
        let dt = dm.iter().sum::<f64>() / d as f64;
        let dmxy = (dpxy - m_xy * dn) / n;
        // z′ from M = T(I + B): B′ = M′/T − M T′/T².
        let dz: Vec<f64> = if d == 2 {
            vec![
                dm[1] / t - m[1] * dt / (t * t),
                dmxy / t - m_xy * dt / (t * t),
            ]
        } else {
            vec![
                dm[0] / t - m[0] * dt / (t * t),
                dm[1] / t - m[1] * dt / (t * t),
                dmxy / t - m_xy * dt / (t * t),
            ]
        };
        let grad = self.options.source.gradients;
        let mut gamma = vec![dn / n, dt / t];
        gamma.extend(dz.iter());
        if !grad {
            gamma.iter_mut().for_each(|g| *g = 0.0);
        }
        let (rest, shear) = self.table.source(&z, &gamma);
        let scale = g0 * n * n * t.powf(1.5);
        let shear_part = if grad { shear } else { [0.0; 4] };
        // P_yy u′ = scale (rest_xy + (u′/√T) shear_xy).
        let denominator = pyy - scale * shear_part[3] / t.sqrt();
        if denominator <= 0.0 {
            return Err(self.fail(
                y,
                "the C_xC_y balance has no solution for u_x′ (the gradient terms outweigh the pressure)".into(),
            ));
        }
        let du = (scale * rest[3] - per_speed * m_xy) / denominator;
        let gu = du / t.sqrt();
        let chi = |o: usize| scale * (rest[o] + gu * shear_part[o]);
        let mut out = vec![0.0; x.len()];
        out[0] = dpyy;
        out[1] = dpxy;
        out[2] = chi(0) - 2.0 * pxy * du;
        out[3] = chi(1) - 2.0 * per_speed * m[1];
        if d == 3 {
            out[4] = chi(2);
        }
        out[2 + d..2 + 2 * d].copy_from_slice(&dm);
        out[2 + 2 * d] = du;
        out[3 + 2 * d] = n;
        out[4 + 2 * d] = plates;
        Ok((
            out,
            Local {
                n,
                m_xy,
                temperature: t,
                u_slope: du,
                tau,
            },
        ))
    }
}

impl ChuteProblem {
    fn validate(&self, options: &ChuteOptions) -> Result<()> {
        let bad = |m: String| Err(Error::Input(format!("moment chute: {m}")));
        let b = &self.base;
        if self.dim != 2 && self.dim != 3 {
            return bad(format!("dimension {}: 2 (disks) or 3 (spheres)", self.dim));
        }
        if !(self.angle.is_finite() && self.angle > 0.0 && self.angle < 1.5) {
            return bad(format!(
                "angle = {}: from 0 to 1.5 rad, exclusive",
                self.angle
            ));
        }
        if !(0.0..=1.0).contains(&self.restitution) {
            return bad(format!(
                "restitution = {}: a number from 0 to 1",
                self.restitution
            ));
        }
        let top = if self.dim == 2 { 0.9 } else { 0.74 };
        if !(b.solid_fraction > 0.0 && b.solid_fraction < top) {
            return bad(format!(
                "base solid fraction = {}: above 0 and below {top}",
                b.solid_fraction
            ));
        }
        super::positive(
            "moment chute",
            &[
                ("base temperature", b.temperature),
                ("height", self.height),
                ("step", options.step),
                ("k_bar", options.k_bar),
            ],
        )?;
        if !b.velocity.is_finite() {
            return bad(format!("base velocity = {}: finite", b.velocity));
        }
        if self.dim == 2 && (b.b_xx + b.b_yy).abs() > 1e-9 {
            return bad(format!(
                "in 2D b_xx + b_yy = 0 (b_xx = {}, b_yy = {})",
                b.b_xx, b.b_yy
            ));
        }
        let plates = self.plate_friction > 0.0 || self.plate_retardation > 0.0;
        if plates && b.b_xy.is_none() {
            return bad(
                "with sidewalls give the base b_xy: the no-load value −tan θ (1 + 2b_yy) assumes \
                 that the base alone carries the layer"
                    .into(),
            );
        }
        for (what, v) in [
            ("plate friction", self.plate_friction),
            ("plate retardation", self.plate_retardation),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{what} = {v}: finite and ≥ 0 (0: no sidewalls)"));
            }
        }
        if self.dim == 3 && plates {
            return bad("sidewalls (a plate friction) are a 2D channel's: dimension 2".into());
        }
        if options.step > self.height {
            return bad(format!(
                "step {} is above the height {}",
                options.step, self.height
            ));
        }
        Ok(())
    }

    /// `b_xy` at `y_b` with no load on the layer's top.
    pub fn zero_load_b_xy(&self) -> f64 {
        -self.angle.tan() * (1.0 + 2.0 * self.base.b_yy)
    }

    /// Integrates the profile upward from `y_b` until `b_xy` reaches 0, the layer empties or
    /// the height is reached. Errors name the condition and the height where the profile
    /// leaves the realizable states.
    pub fn solve(&self, options: &ChuteOptions) -> Result<ChuteProfile> {
        match self.integrate(options) {
            (Some(profile), None) => Ok(profile),
            (_, Some(e)) => Err(e),
            (None, None) => unreachable!("an integration ends with a profile or an error"),
        }
    }

    /// [`ChuteProblem::solve`], keeping the profile up to where it failed: the profile (if
    /// it has a step) and the error (if any).
    pub fn integrate(&self, options: &ChuteOptions) -> (Option<ChuteProfile>, Option<Error>) {
        let model = match self.validate(options).and_then(|()| {
            Ok(Model {
                problem: self,
                options,
                table: Table::new(self.dim, self.restitution, &options.source)?,
            })
        }) {
            Ok(m) => m,
            Err(e) => return (None, Some(e)),
        };
        let b_xy = self.base.b_xy.unwrap_or_else(|| self.zero_load_b_xy());
        let mut profile = ChuteProfile {
            base_b_xy: b_xy,
            ..ChuteProfile::default()
        };
        let failure = self.steps(&model, options, &mut profile).err();
        let profile = (profile.y.len() >= 2).then_some(profile);
        (profile, failure)
    }

    fn steps(
        &self,
        model: &Model,
        options: &ChuteOptions,
        profile: &mut ChuteProfile,
    ) -> Result<()> {
        let d = self.dim;
        let b = &self.base;
        let t = b.temperature;
        let diag = [b.b_xx, b.b_yy, -b.b_xx - b.b_yy];
        let m: Vec<f64> = (0..d).map(|i| t * (1.0 + 2.0 * diag[i])).collect();
        let b_xy = profile.base_b_xy;
        let pi = std::f64::consts::PI;
        let n = b.solid_fraction / if d == 2 { pi / 4.0 } else { pi / 6.0 };
        let mut x: Y = vec![0.0; 5 + 2 * d];
        x[0] = n * m[1];
        x[1] = n * t * b_xy;
        x[2 + d..2 + 2 * d].copy_from_slice(&m);
        x[2 + 2 * d] = b.velocity;
        let h = options.step;
        let steps = (self.height / h).ceil() as usize;
        let (s, c) = self.angle.sin_cos();
        let record = |p: &mut ChuteProfile, y: f64, x: &Y, local: &Local| {
            let m = &x[2 + d..2 + 2 * d];
            let t = local.temperature;
            p.y.push(y);
            p.solid_fraction.push(solid_fraction(d, local.n));
            p.velocity.push(x[2 + 2 * d]);
            p.temperature.push(t);
            p.m_xx.push(m[0]);
            p.m_yy.push(m[1]);
            p.m_zz.push(if d == 3 { m[2] } else { 0.0 });
            p.m_xy.push(local.m_xy);
            p.b_xy.push(local.m_xy / t);
            p.b_xy_star.push(-local.tau * m[1] / t * local.u_slope);
            p.anisotropy.push(m[1] / m[0]);
            p.heat_flux.push(0.5 * x[2..2 + d].iter().sum::<f64>());
            p.normal_integral.push(x[0] + c * x[3 + 2 * d]);
            p.shear_integral
                .push(x[1] - s * x[3 + 2 * d] + x[4 + 2 * d]);
            p.top = y;
            p.mass = x[3 + 2 * d];
        };
        let (_, local) = model.rate(0.0, &x)?;
        record(profile, 0.0, &x, &local);
        let n0 = local.n;
        let rk4 = |x: &Y, y: f64, h: f64| -> Result<Y> {
            let axpy = |k: &Y, a: f64| -> Y { x.iter().zip(k).map(|(p, q)| p + a * q).collect() };
            let (k1, _) = model.rate(y, x)?;
            let (k2, _) = model.rate(y + 0.5 * h, &axpy(&k1, 0.5 * h))?;
            let (k3, _) = model.rate(y + 0.5 * h, &axpy(&k2, 0.5 * h))?;
            let (k4, _) = model.rate(y + h, &axpy(&k3, h))?;
            Ok((0..x.len())
                .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
                .collect())
        };
        for step in 0..steps {
            let y = step as f64 * h;
            let next = rk4(&x, y, h)?;
            if b_xy < 0.0 && next[1] >= 0.0 {
                // The shear stress vanishes inside this step: end on the crossing, a shorter
                // last step to where P_xy, interpolated linearly, is 0.
                let f = x[1] / (x[1] - next[1]);
                let end_y = y + f * h;
                if let Ok(end) = rk4(&x, y, f * h)
                    && let Ok((_, local)) = model.rate(end_y, &end)
                {
                    record(profile, end_y, &end, &local);
                }
                profile.stop = Some(Stop::ShearFree);
                return Ok(());
            }
            x = next;
            let (_, local) = model.rate(y + h, &x)?;
            record(profile, y + h, &x, &local);
            if local.n < 1e-6 * n0 {
                profile.stop = Some(Stop::Empty);
                return Ok(());
            }
        }
        profile.stop = Some(Stop::Height);
        Ok(())
    }
}
