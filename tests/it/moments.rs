//! The method of moments' collisional source: the quadrature of its definition against the
//! closed form of a homogeneous state (2D and 3D, across restitutions and anisotropies), the
//! conservation laws, the paper's collision interval (Strumendo & Canu Eq. 31), Haff's
//! per-collision cooling, and the uniform-shear limit against the dilute Grad closure.

use granular_edmd::theory::moments::{Grains, Options, State, closed_form, simple_shear, source};
use granular_edmd::theory::rough_dilute_shear;
use std::f64::consts::PI;

/// `M = T (I + B)` with `B` traceless: the diagonal `bxx, byy` (bzz = −bxx − byy in 3D) and
/// the shear part `bxy`.
fn state(dim: usize, t: f64, bxx: f64, byy: f64, bxy: f64, u: [f64; 3]) -> State {
    let mut m = [[0.0; 3]; 3];
    m[0][0] = t * (1.0 + bxx);
    m[1][1] = t * (1.0 + byy);
    if dim == 3 {
        m[2][2] = t * (1.0 - bxx - byy);
    }
    m[0][1] = t * bxy;
    m[1][0] = t * bxy;
    State {
        dim,
        density: 0.37,
        velocity: u,
        moments: m,
    }
}

fn grains(e: f64) -> Grains {
    Grains {
        diameter: 1.3,
        mass: 2.1,
        restitution: e,
        g0: 1.7,
    }
}

/// The scale of a source, `m g₀ n² D^{d−1} T^{3/2}`, that its errors are measured on (a
/// source can vanish: elastic collisions of a Maxwellian gas change no moment).
fn scale(s: &State, g: &Grains) -> f64 {
    let t = (0..s.dim).map(|i| s.moments[i][i]).sum::<f64>() / s.dim as f64;
    g.mass * g.g0 * s.density.powi(2) * g.diameter.powi(s.dim as i32 - 1) * t.powf(1.5)
}

/// The integrand is a polynomial times the rules' Gaussian weights, so the quadrature is
/// exact up to round-off (~10⁷ terms in 3D, summed node by node: 1e-12 of the scale).
#[test]
fn quadrature_of_the_definition_equals_the_closed_form() {
    let opts = |quadratic| Options {
        quadratic,
        ..Options::default()
    };
    for dim in [2, 3] {
        for e in [0.0, 0.5, 0.84, 1.0] {
            for (bxx, byy, bxy) in [
                (0.0, 0.0, 0.0),
                (0.052 * 2.0, -0.026 * 2.0, -0.337),
                (0.232, -0.116, -0.525),
                (-0.3, 0.3, 0.2),
            ] {
                // In 2D, B is traceless with bxx = −byy.
                let byy = if dim == 2 { -bxx } else { byy };
                for quadratic in [true, false] {
                    let s = state(dim, 0.8, bxx, byy, bxy, [0.0; 3]);
                    let q = source(&s, &grains(e), &opts(quadratic)).unwrap();
                    let c = closed_form(&s, &grains(e), quadratic).unwrap();
                    let tol = 1e-12 * scale(&s, &grains(e));
                    for i in 0..dim {
                        for j in 0..dim {
                            assert!(
                                (q.second[i][j] - c.second[i][j]).abs() < tol,
                                "d={dim} e={e} b=({bxx},{byy},{bxy}) q={quadratic} [{i}][{j}]: {} vs {}",
                                q.second[i][j],
                                c.second[i][j]
                            );
                        }
                    }
                    let rel = (q.collision_rate - c.collision_rate).abs() / c.collision_rate;
                    assert!(rel < 1e-12, "collision rate d={dim}: {rel}");
                }
            }
        }
    }
}

#[test]
fn momentum_is_conserved_the_mean_velocity_drops_out_and_elastic_collisions_keep_the_energy() {
    for dim in [2, 3] {
        let at_rest = state(dim, 1.2, 0.2, -0.1, -0.4, [0.0; 3]);
        let moving = state(dim, 1.2, 0.2, -0.1, -0.4, [7.0, -4.0, 2.5]);
        for e in [0.6, 1.0] {
            let a = source(&at_rest, &grains(e), &Options::default()).unwrap();
            let b = source(&moving, &grains(e), &Options::default()).unwrap();
            let scale = scale(&at_rest, &grains(e));
            for i in 0..dim {
                assert!(
                    a.momentum[i].abs() < 1e-12 * scale,
                    "χ(mC) = {:?}",
                    a.momentum
                );
                assert!(
                    b.momentum[i].abs() < 1e-10 * scale,
                    "χ(mC) = {:?}",
                    b.momentum
                );
                for j in 0..dim {
                    // |u| ≈ 8√T: the lab velocities carry 2 more digits of round-off.
                    assert!(
                        (a.second[i][j] - b.second[i][j]).abs() < 1e-10 * scale,
                        "shift d={dim}: {} vs {}",
                        a.second[i][j],
                        b.second[i][j]
                    );
                }
            }
            let trace: f64 = (0..dim).map(|i| a.second[i][i]).sum();
            if e == 1.0 {
                assert!(trace.abs() < 1e-12 * scale, "elastic trace {trace}");
            } else {
                assert!(trace < 0.0, "inelastic collisions dissipate: trace {trace}");
            }
        }
    }
}

/// Strumendo & Canu's Eq. 31: τ = 1/[4nD²√(πT)(1 − b_xy²/60)] for spheres with only b_xy
/// (g₀ = 1); the `b_xy²/60` comes from the terms quadratic in b.
#[test]
fn the_collision_interval_is_the_papers_eq_31() {
    for bxy in [0.0, -0.337, -0.525] {
        let s = state(3, 0.145, 0.0, 0.0, bxy, [0.0; 3]);
        let g = Grains {
            g0: 1.0,
            ..grains(0.9)
        };
        let eq31 = 1.0
            / (4.0
                * s.density
                * g.diameter.powi(2)
                * (PI * 0.145f64).sqrt()
                * (1.0 - bxy * bxy / 60.0));
        let closed = closed_form(&s, &g, true)
            .unwrap()
            .collision_interval(s.density);
        assert!(
            (closed / eq31 - 1.0).abs() < 1e-13,
            "b_xy = {bxy}: {closed} vs {eq31}"
        );
        // The quadrature to its precision (the first test: 1e-12).
        let tau = source(&s, &g, &Options::default())
            .unwrap()
            .collision_interval(s.density);
        assert!(
            (tau / eq31 - 1.0).abs() < 1e-12,
            "b_xy = {bxy}: {tau} vs {eq31}"
        );
    }
}

/// A Maxwellian gas loses `(1 − e²) m ⟨(g·k)²⟩/4 = (1 − e²) m T` at a collision, so
/// `d ln T / d(C/N) = −(1 − e²)` for disks (energy `mT` a disk) and `−(2/3)(1 − e²)` for
/// spheres (`3mT/2`), `C/N` the collisions per particle: Haff's law without its Sonine term.
#[test]
fn a_maxwellian_gas_cools_as_haffs_law_per_collision() {
    for (dim, per) in [(2, 1.0), (3, 2.0 / 3.0)] {
        for e in [0.3, 0.8, 0.99] {
            let s = state(dim, 2.0, 0.0, 0.0, 0.0, [0.0; 3]);
            let g = grains(e);
            let chi = source(&s, &g, &Options::default()).unwrap();
            let t = 2.0;
            let trace: f64 = (0..dim).map(|i| chi.second[i][i]).sum();
            // d ln T/dt = ½ tr χ / (n m d T / 2); collisions per particle per time = rate / n.
            let slope =
                (trace / (s.density * g.mass * dim as f64 * t)) / (chi.collision_rate / s.density);
            assert!(
                (slope + per * (1.0 - e * e)).abs() < 1e-12,
                "d={dim} e={e}: {slope}"
            );
        }
    }
}

/// Linear in b, the moment balance of dilute simple shear is the Grad closure that
/// `theory::rough_dilute_shear` solves in closed form (β = −1: smooth disks).
#[test]
fn uniform_shear_with_the_linear_closure_is_the_dilute_grad_solution() {
    for e in [0.5, 0.7, 0.9, 0.99] {
        let nu = 0.05;
        let g = Grains {
            diameter: 1.0,
            mass: 1.0,
            restitution: e,
            g0: 1.0,
        };
        let n = 4.0 * nu / PI;
        let s = simple_shear(2, n, &g, false).unwrap();
        let r = rough_dilute_shear(e, -1.0, 0.5, nu);
        for (what, ours, theirs) in [
            ("T/(σγ)²", s.temperature, r.temperature),
            (
                "(Pxx−Pyy)/p",
                s.normal_stress_difference,
                r.normal_stress_difference,
            ),
            ("Pxy/p", s.shear_stress_ratio, r.shear_stress_ratio),
        ] {
            assert!(
                (ours / theirs - 1.0).abs() < 1e-8,
                "e = {e}: {what} {ours} against {theirs}"
            );
        }
    }
}

#[test]
fn states_that_no_distribution_has_are_named_errors() {
    let mut s = state(2, 1.0, 0.0, 0.0, 0.0, [0.0; 3]);
    s.moments[0][1] = 1.5;
    s.moments[1][0] = 1.5;
    let e = source(&s, &grains(0.9), &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not positive definite"), "{e}");
    s.moments[1][0] = 0.2;
    let e = closed_form(&s, &grains(0.9), true).unwrap_err().to_string();
    assert!(e.contains("not symmetric"), "{e}");
    let s = State {
        dim: 4,
        ..state(2, 1.0, 0.0, 0.0, 0.0, [0.0; 3])
    };
    let e = source(&s, &grains(0.9), &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("dimension 4"), "{e}");
    let s = state(3, 1.0, 0.0, 0.0, 0.0, [f64::NAN, 0.0, 0.0]);
    let e = source(&s, &grains(0.9), &Options::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not finite"), "{e}");
    let e = source(
        &state(3, 1.0, 0.0, 0.0, 0.0, [0.0; 3]),
        &grains(1.5),
        &Options::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("restitution = 1.5"), "{e}");
}

/// Strumendo & Canu's Eq. 40: without gradients and without the terms quadratic in b, the
/// balance χ_yy = 0 (and χ_zz = 0) of a layer whose temperature does not vary gives
/// `b_yy = b_zz = −5(e − 1)/(6(e − 3))`, `b_xx = −2 b_yy`.
#[test]
fn the_papers_eq_40_is_the_linear_homogeneous_balance() {
    for e in [0.5, 0.84, 0.95] {
        let byy = -5.0 * (e - 1.0) / (6.0 * (e - 3.0));
        // M_ii = T(1 + 2 b_ii).
        let s = state(3, 0.2, -4.0 * byy, 2.0 * byy, 0.0, [0.0; 3]);
        let g = grains(e);
        let chi = closed_form(&s, &g, false).unwrap().second;
        let scale = scale(&s, &g);
        assert!(
            chi[1][1].abs() < 1e-13 * scale,
            "e = {e}: χ_yy = {}",
            chi[1][1]
        );
        assert!(
            chi[2][2].abs() < 1e-13 * scale,
            "e = {e}: χ_zz = {}",
            chi[2][2]
        );
        // The quadratic terms move it: the balance is then at another b_yy.
        let quadratic = closed_form(&s, &g, true).unwrap().second;
        assert!(quadratic[1][1].abs() > 1e-6 * scale);
    }
}
