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

mod chute {
    //! The steady chute of the method of moments: its first integrals, its convergence in
    //! step and quadrature, the paper's statements about its 3D profiles, and bad input.
    use granular_edmd::theory::moments::Options;
    use granular_edmd::theory::moments::chute::{ChuteOptions, ChuteProblem, ChuteProfile, Stop};
    use granular_edmd::theory::moments::experiments::Experiment;

    fn options(step: f64, nodes: usize) -> ChuteOptions {
        ChuteOptions {
            step,
            source: Options {
                nodes,
                ..Options::default()
            },
            ..ChuteOptions::default()
        }
    }

    /// The value of a profile's column at height `y` (a multiple of every step used).
    fn at(p: &ChuteProfile, column: &[f64], y: f64) -> f64 {
        let j =
            p.y.iter()
                .position(|v| (v - y).abs() < 1e-9)
                .expect("a step lands there");
        column[j]
    }

    /// `P_yy + g cos θ ∫ρ` and `P_xy − g sin θ ∫ρ` (with sidewalls `+ ∫f`, the plates' force)
    /// are linear invariants of the system, which Runge–Kutta keeps to round-off; with no load
    /// on the top, `P_xy = −tan θ P_yy` at every height.
    #[test]
    fn the_momentum_balances_first_integrals_hold_at_every_height() {
        for ex in Experiment::ALL {
            let mut problem = ex.setup(2).problem;
            let given = problem.base.b_xy;
            for (b_xy, plates) in [
                (given, [0.0, 0.0]),
                (None, [0.0, 0.0]),
                (given, [0.0375, 0.0]),
                (given, [0.0, 0.2]),
            ] {
                problem.base.b_xy = b_xy;
                [problem.plate_friction, problem.plate_retardation] = plates;
                // In 2D without a load on the top the disks' anisotropy reverses upward until
                // M_xy² = tan²θ M_yy² exceeds M_xx M_yy; with plates, which damp M_yy, the
                // same happens higher up: the profile up to there.
                let (p, failure) = problem.integrate(&ChuteOptions::default());
                let p = p.unwrap();
                if let Some(e) = failure {
                    assert!(
                        (b_xy.is_none() || plates != [0.0; 2])
                            && e.to_string().contains("not positive definite"),
                        "{e}"
                    );
                }
                assert!(p.y.len() > 50, "{ex:?} {plates:?}: {} steps", p.y.len());
                for (name, v) in [("normal", &p.normal_integral), ("shear", &p.shear_integral)] {
                    let scale = p.normal_integral[0];
                    let drift = v.iter().map(|x| (x - v[0]).abs()).fold(0.0, f64::max);
                    assert!(
                        drift < 1e-12 * scale,
                        "{ex:?} {plates:?} {name}: drift {drift:e}"
                    );
                }
                if b_xy.is_none() {
                    let tan = problem.angle.tan();
                    for (j, &s) in p.shear_integral.iter().enumerate() {
                        let ratio = (s + tan * p.normal_integral[j]).abs();
                        assert!(ratio < 1e-12 * p.normal_integral[0]);
                    }
                }
            }
        }
    }

    /// Fourth-order Runge–Kutta: halving the step divides the error by ~16; the quadrature's
    /// rules are exact at 5 nodes, so 7 change nothing beyond round-off.
    #[test]
    fn the_profiles_converge_in_step_and_do_not_depend_on_the_quadrature() {
        let problem = Experiment::Drake.setup(2).problem;
        let solve = |step: f64, nodes: usize| problem.solve(&options(step, nodes)).unwrap();
        let (coarse, mid, fine) = (solve(0.2, 5), solve(0.1, 5), solve(0.05, 5));
        for y in [1.0, 2.0, 4.0] {
            for (name, get) in [
                (
                    "u",
                    (|p: &ChuteProfile| p.velocity.clone()) as fn(&ChuteProfile) -> Vec<f64>,
                ),
                ("T", |p| p.temperature.clone()),
                ("M_yy/M_xx", |p| p.anisotropy.clone()),
            ] {
                let (a, b, c) = (
                    at(&coarse, &get(&coarse), y),
                    at(&mid, &get(&mid), y),
                    at(&fine, &get(&fine), y),
                );
                let ratio = (a - b) / (b - c);
                assert!(
                    (8.0..32.0).contains(&ratio),
                    "{name} at y = {y}: error ratio {ratio} ({a}, {b}, {c})"
                );
            }
        }
        let more = solve(0.1, 7);
        for (a, b) in mid.temperature.iter().zip(&more.temperature) {
            assert!((a - b).abs() < 1e-10 * a, "nodes 5 vs 7: {a} vs {b}");
        }
    }

    /// Strumendo & Canu's statements about their Fig. 9–14 (spheres, Azanza's Table I):
    /// solid fraction falling, velocity rising to a maximum where `b_xy` reaches zero, `T`
    /// nearly constant, `M_yy < T < M_xx`, and `b_xy` near the elementary `b_xy*` (Eq. 45).
    #[test]
    fn the_papers_3d_chute_has_the_profiles_it_describes() {
        let setup = Experiment::Azanza.setup(3);
        let p = setup.problem.solve(&ChuteOptions::default()).unwrap();
        assert_eq!(p.stop, Some(Stop::ShearFree));
        let k = p.y.len();
        for j in 1..k {
            assert!(p.solid_fraction[j] < p.solid_fraction[j - 1]);
            assert!(p.velocity[j] >= p.velocity[j - 1]);
            assert!(p.b_xy[j] > p.b_xy[j - 1]);
            assert!(p.m_yy[j] < p.temperature[j] && p.temperature[j] < p.m_xx[j]);
        }
        let t0 = p.temperature[0];
        for t in &p.temperature {
            assert!((t / t0 - 1.0).abs() < 0.1, "T {t} against {t0} at the base");
        }
        for j in 0..k - 1 {
            let ratio = p.b_xy_star[j] / p.b_xy[j];
            assert!(
                (0.8..1.2).contains(&ratio),
                "b_xy*/b_xy = {ratio} at {}",
                p.y[j]
            );
        }
    }

    #[test]
    fn unrealizable_boundaries_and_bad_values_are_named_errors() {
        let base = Experiment::Azanza.setup(2).problem;
        type Change = Box<dyn Fn(&mut ChuteProblem)>;
        let cases: Vec<(Change, &str)> = vec![
            (
                Box::new(|p| p.base.b_xy = Some(-2.0)),
                "not positive definite",
            ),
            (Box::new(|p| p.base.solid_fraction = 0.95), "solid fraction"),
            (Box::new(|p| p.base.b_xx = 0.3), "b_xx + b_yy = 0"),
            (Box::new(|p| p.base.temperature = f64::NAN), "temperature"),
            (Box::new(|p| p.angle = 0.0), "angle"),
            (Box::new(|p| p.dim = 4), "dimension"),
            (Box::new(|p| p.plate_friction = -0.1), "plate friction"),
            (
                Box::new(|p| p.plate_retardation = f64::NAN),
                "plate retardation",
            ),
            (
                Box::new(|p| {
                    p.dim = 3;
                    p.plate_friction = 0.02;
                }),
                "2D channel",
            ),
            (
                Box::new(|p| {
                    p.base.b_xy = None;
                    p.plate_friction = 0.02;
                }),
                "give the base b_xy",
            ),
        ];
        for (change, needle) in cases {
            let mut p = base;
            change(&mut p);
            let e = p.solve(&ChuteOptions::default()).unwrap_err().to_string();
            assert!(e.contains(needle), "{needle}: {e}");
        }
    }

    /// The plates carry part of the weight's pull along the slope: from the same boundary
    /// state the shear stress rises upward by less than gravity's pull on the disks in
    /// between (exactly that much without plates), and near the boundary by the share
    /// `f/(ρ g sin θ) = 4 μ_w′ T (1 + e) ν g₀ / sin θ` of the boundary state (the module doc's
    /// force; it changes by a few per cent over the first 0.1 D).
    #[test]
    fn sidewalls_carry_part_of_the_pull() {
        use granular_edmd::theory::moments::chute::contact_g0;
        let plain = Experiment::Drake.setup(2).problem;
        let mu = 0.0375;
        let walls = ChuteProblem {
            plate_friction: mu,
            ..plain
        };
        // (With plates the profile leaves the realizable states at 5.4 D: see above.)
        let (a, b) = (
            plain.integrate(&ChuteOptions::default()).0.unwrap(),
            walls.integrate(&ChuteOptions::default()).0.unwrap(),
        );
        let (s, c) = plain.angle.sin_cos();
        let n = |p: &ChuteProfile, y: f64| at(p, &p.solid_fraction, y) * 4.0 / std::f64::consts::PI;
        // P_xy(y) − P_xy(0) against g sin θ ∫ρ dy = tan θ (P_yy(0) − P_yy(y)).
        let share = |p: &ChuteProfile, y: f64| {
            let rise = n(p, y) * at(p, &p.m_xy, y) - n(p, 0.0) * p.m_xy[0];
            let pull = s / c * (n(p, 0.0) * p.m_yy[0] - n(p, y) * at(p, &p.m_yy, y));
            rise / pull
        };
        for y in [0.1, 1.0, 2.0] {
            assert!((share(&a, y) - 1.0).abs() < 1e-9, "{}", share(&a, y));
            assert!(share(&b, y) < 0.9, "y = {y}: {}", share(&b, y));
        }
        let (nu, t) = (b.solid_fraction[0], b.temperature[0]);
        let expected = 4.0 * mu * t * (1.0 + plain.restitution) * nu * contact_g0(2, nu) / s;
        let plates = 1.0 - share(&b, 0.1);
        assert!(
            (plates / expected - 1.0).abs() < 0.05,
            "plates' share {plates}, {expected} expected"
        );
    }
}
