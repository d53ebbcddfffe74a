//! Closed-form kinetic theory used by checks, examples and plots (`docs/physics.md` §4).

pub mod babic;
pub mod moments;

use std::f64::consts::PI;

/// Henderson's pair correlation at contact for disks, `χ = (1 − 7ν/16)/(1 − ν)²`.
pub fn chi(nu: f64) -> f64 {
    (1.0 - 7.0 * nu / 16.0) / (1.0 - nu).powi(2)
}

/// Enskog–Henderson compressibility factor of elastic disks, `Z = (1 + ν²/8)/(1 − ν)²`.
pub fn henderson_z(nu: f64) -> f64 {
    (1.0 + nu * nu / 8.0) / (1.0 - nu).powi(2)
}

/// 2D Sonine coefficient of the homogeneous cooling state (van Noije–Ernst).
pub fn sonine_a2(e: f64) -> f64 {
    16.0 * (1.0 - e) * (1.0 - 2.0 * e * e) / (57.0 - 25.0 * e + 30.0 * e * e * (1.0 - e))
}

/// Haff's law per collision: `d ln T / d(C/N) = −(1−e²)(1 + 3a₂/16)/(1 − a₂/16)`, with `C`
/// the number of collisions; independent of density.
pub fn haff_slope_per_collision(e: f64) -> f64 {
    let a2 = sonine_a2(e);
    -(1.0 - e * e) * (1.0 + 3.0 * a2 / 16.0) / (1.0 - a2 / 16.0)
}

/// Dilute simple shear, Grad / generalized-Gaussian closure (Jenkins & Richman's dilute
/// limit, Goldhirsch & Tan Eq. 2): `T/(σγ)² = π(3+e) / [4ν²(1−e)(1+e)²(7−3e)²]`.
pub fn dilute_shear_temperature(e: f64, nu: f64, sigma: f64, shear_rate: f64) -> f64 {
    (sigma * shear_rate).powi(2) * PI * (3.0 + e)
        / (4.0 * nu * nu * (1.0 - e) * (1.0 + e).powi(2) * (7.0 - 3.0 * e).powi(2))
}

/// Dilute Grad normal stress difference `(P_xx − P_yy)/p = 8(1−e)/(7−3e)`.
pub fn dilute_normal_stress_difference(e: f64) -> f64 {
    8.0 * (1.0 - e) / (7.0 - 3.0 * e)
}

/// Dilute shear stress ratio `P_xy/p = −2 √((1−e)(3+e)) / (7−3e)`, from the steady energy
/// balance `−P_xy γ = ζ n T` with Haff's `ζ` and [`dilute_shear_temperature`] (derived
/// here, not printed in the seeds; the sign is that of `−γ`).
pub fn dilute_shear_stress_ratio(e: f64) -> f64 {
    -2.0 * ((1.0 - e) * (3.0 + e)).sqrt() / (7.0 - 3.0 * e)
}

/// Goldhirsch & Tan's empirical fit (their Eq. 1 as printed, OCR): `T = A (γσ/ν)² [1/(1−e²) + B]`
/// with `A = 0.080`, `B = −0.54`.
pub fn goldhirsch_tan_fit(e: f64, nu: f64, sigma: f64, shear_rate: f64) -> f64 {
    0.080 * (shear_rate * sigma / nu).powi(2) * (1.0 / (1.0 - e * e) - 0.54)
}

/// Babic's zeroth-order (ε → 0) energy balance for Couette flow between bumpy walls
/// (`docs/physics.md` §6, \[R\]): `dw0/dt̃ = A² u_w² − B² w0²` in the scaled units of the paper.
pub fn babic_zeroth_order_rate(w0: f64, wall_speed: f64, a: f64, b: f64) -> f64 {
    a * a * wall_speed * wall_speed - b * b * w0 * w0
}

/// Babic's zeroth-order constants for cases I–III (`b = σ/L = 0.2`): `A = 0.764`, `B = 1.967`.
pub const BABIC_A: f64 = 0.764;
/// See [`BABIC_A`].
pub const BABIC_B: f64 = 1.967;

/// Transient of the zeroth-order solution after a wall-speed jump at `t̃ = 0`:
/// `w0/w0∞ = (1 − C e^{−2ABt̃}) / (1 + C e^{−2ABt̃})`; `C = 1/3` for the jump from half the
/// final speed (`w0` starts at half its final value).
pub fn babic_transient(t: f64, a: f64, b: f64, c: f64) -> f64 {
    let x = c * (-2.0 * a * b * t).exp();
    (1.0 - x) / (1.0 + x)
}

/// Babic's steady solutions of the full 1D nearly-elastic kinetic theory (`docs/physics.md` §6,
/// \[R\]), cases I–IV: mean `w/w_s`, `S_yx*`, `S_yy*`, `c` at the centre line, `c` at the wall.
pub const BABIC_STEADY: [[f64; 5]; 4] = [
    [0.3875, 0.2254, 0.3096, 0.5018, 0.4965],
    [0.3848, 0.2214, 0.3054, 0.5071, 0.4861],
    [0.3751, 0.2057, 0.2887, 0.5304, 0.4443],
    [0.4327, 0.3002, 0.3854, 0.5184, 0.4653],
];

/// Homogeneous cooling of equal rough disks (reduced moment of inertia `q`, restitutions `e`
/// and constant `β`) in the Maxwellian approximation, derived in `docs/physics.md` §7 (after
/// Huthmann & Zippelius 1997 and Luding et al. 1998, in 2D): per collision per particle,
/// `dT_tr = −a T_tr + b T_rot`, `dT_rot = c T_tr − d T_rot`, with `η = q(1+β)/(2(1+q))`,
/// `a = (1−e²) + 2η(1−η)`, `b = 2η²/q`, `c = 4η²/q`, `d = (4η/q)(1 − η/q)`. Returns the
/// plateau `T_rot/T_tr` and the cooling rate `d ln T / d(C/N)` there.
pub fn rough_cooling(e: f64, beta: f64, q: f64) -> (f64, f64) {
    let eta = q * (1.0 + beta) / (2.0 * (1.0 + q));
    let a = (1.0 - e * e) + 2.0 * eta * (1.0 - eta);
    let b = 2.0 * eta * eta / q;
    let c = 4.0 * eta * eta / q;
    let d = 4.0 * eta / q * (1.0 - eta / q);
    if b == 0.0 {
        return (0.0, -a);
    }
    let x = ((a - d) + ((a - d).powi(2) + 4.0 * b * c).sqrt()) / (2.0 * b);
    (x, -a + b * x)
}

/// Dilute simple shear of equal rough disks (constant tangential restitution `β`, reduced
/// moment of inertia `q`), in the Grad closure of [`dilute_shear_temperature`] with
/// Maxwellian spins (derived in the book's physics chapter, §7; `β = −1` gives the smooth
/// results exactly).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughShear {
    /// `T/(σγ)²` at area fraction `ν`.
    pub temperature: f64,
    /// `T_rot/T_tr = η/(1 − η/q)`, `η = q(1+β)/(2(1+q))`: the spins' energy balance, which
    /// the shear does not feed.
    pub rotational_ratio: f64,
    /// `(P_xx − P_yy)/p = 2Z/D`.
    pub normal_stress_difference: f64,
    /// `P_xy/p = −√(Z(D − Z))/D` (the sign of `−γ`).
    pub shear_stress_ratio: f64,
}

/// [`RoughShear`] for restitution `e`, tangential restitution `beta`, inertia `q`, area
/// fraction `nu`. With `α = (1+e)/2`, `η` as above and `x` the rotational ratio:
/// `Z = 2α(1−α) + η(1−η) − η²x/q` (energy loss), `D = (3/2)α(1−α) + α + η − 2αη + η(1−η)/4
/// + η²x/(4q)` (the relaxation of the stress deviator), and `T/(σγ)² = π(D − Z)/(64ν²D²Z)`.
pub fn rough_dilute_shear(e: f64, beta: f64, q: f64, nu: f64) -> RoughShear {
    let alpha = 0.5 * (1.0 + e);
    let eta = q * (1.0 + beta) / (2.0 * (1.0 + q));
    let x = eta / (1.0 - eta / q);
    let z = 2.0 * alpha * (1.0 - alpha) + eta * (1.0 - eta) - eta * eta * x / q;
    let d = 1.5 * alpha * (1.0 - alpha) + alpha + eta - 2.0 * alpha * eta
        + 0.25 * eta * (1.0 - eta)
        + 0.25 * eta * eta * x / q;
    RoughShear {
        temperature: PI * (d - z) / (64.0 * nu * nu * d * d * z),
        rotational_ratio: x,
        normal_stress_difference: 2.0 * z / d,
        shear_stress_ratio: -(z * (d - z)).sqrt() / d,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn babic_transient_solves_the_zeroth_order_equation() {
        let (a, b, c) = (BABIC_A, BABIC_B, 1.0 / 3.0);
        let w_inf = a / b; // steady state of dw/dt = A² − B² w² at u_w = 1
        assert!((w_inf - 0.388).abs() < 1e-3);
        assert!((babic_transient(0.0, a, b, c) - 0.5).abs() < 1e-15);
        assert!((babic_transient(50.0, a, b, c) - 1.0).abs() < 1e-12);
        for t in [0.0, 0.1, 0.5, 1.0, 2.0] {
            let h = 1e-6;
            let w = |t: f64| w_inf * babic_transient(t, a, b, c);
            let dw = (w(t + h) - w(t - h)) / (2.0 * h);
            assert!(
                (dw - babic_zeroth_order_rate(w(t), 1.0, a, b)).abs() < 1e-8,
                "t = {t}"
            );
        }
    }

    #[test]
    fn limits_and_identities() {
        // ν → 0: Z → 1, χ → 1; the two forms of Z agree: Z = 1 + 2νχ.
        for nu in [0.0, 0.1, 0.3, 0.5] {
            assert!((henderson_z(nu) - (1.0 + 2.0 * nu * chi(nu))).abs() < 1e-12);
        }
        // e → 1: T/(σγ)² → π/(32ν²(1−e²)).
        let e = 0.999_999;
        let t = dilute_shear_temperature(e, 0.05, 1.0, 1.0);
        let limit = PI / (32.0 * 0.0025 * (1.0 - e * e));
        assert!((t / limit - 1.0).abs() < 1e-5);
        assert_eq!(dilute_normal_stress_difference(1.0), 0.0);
        assert_eq!(sonine_a2(1.0), 0.0);
        assert_eq!(haff_slope_per_collision(1.0), 0.0);
        // P_xy/p from the energy balance: −P_xy γ = √π(1−e²) n σ √T · nT at the Grad T.
        let (e, nu, sigma, gamma) = (0.6, 0.05, 1.0, 2.0);
        let n = 4.0 * nu / (PI * sigma * sigma);
        let t = dilute_shear_temperature(e, nu, sigma, gamma);
        let zeta = PI.sqrt() * (1.0 - e * e) * n * sigma * t.sqrt();
        let ratio = -zeta * n * t / gamma / (n * t);
        assert!((ratio - dilute_shear_stress_ratio(e)).abs() < 1e-12);
    }

    #[test]
    fn rough_shear_is_the_smooth_grad_result_at_beta_minus_one() {
        for e in [0.3, 0.6, 0.9, 0.99] {
            let r = super::rough_dilute_shear(e, -1.0, 0.5, 0.05);
            let t = dilute_shear_temperature(e, 0.05, 1.0, 1.0);
            assert!((r.temperature / t - 1.0).abs() < 1e-12, "e = {e}");
            assert!(
                (r.normal_stress_difference - dilute_normal_stress_difference(e)).abs() < 1e-12
            );
            assert!((r.shear_stress_ratio - dilute_shear_stress_ratio(e)).abs() < 1e-12);
            assert_eq!(r.rotational_ratio, 0.0);
        }
        // Perfectly rough: equipartition of the spins; the cooling rate's a − b x of
        // rough_cooling is 2Z.
        for (e, beta) in [(0.9, 1.0), (0.7, 0.0), (0.95, -0.5)] {
            let r = super::rough_dilute_shear(e, beta, 0.5, 0.05);
            let eta = 0.5 * (1.0 + beta) / 3.0;
            let (a, b) = (
                (1.0 - e * e) + 2.0 * eta * (1.0 - eta),
                2.0 * eta * eta / 0.5,
            );
            let alpha = 0.5 * (1.0 + e);
            let z = 2.0 * alpha * (1.0 - alpha) + eta * (1.0 - eta)
                - eta * eta * r.rotational_ratio / 0.5;
            assert!((2.0 * z - (a - b * r.rotational_ratio)).abs() < 1e-12);
        }
        assert!(
            (super::rough_dilute_shear(0.9, 1.0, 0.5, 0.05).rotational_ratio - 1.0).abs() < 1e-12
        );
    }

    #[test]
    fn rough_cooling_has_its_limits() {
        // Elastic, perfectly rough: equipartition, no cooling.
        let (x, rate) = super::rough_cooling(1.0, 1.0, 0.5);
        assert!((x - 1.0).abs() < 1e-12 && rate.abs() < 1e-12, "{x} {rate}");
        // Smooth: no spin, the Maxwellian Haff rate −(1 − e²).
        assert_eq!(super::rough_cooling(0.9, -1.0, 0.5), (0.0, -(1.0 - 0.81)));
    }
}
