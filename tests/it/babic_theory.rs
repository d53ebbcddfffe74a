//! Babic's steady kinetic theory (`theory::babic`): his table, the ε → 0 limit, mass and
//! boundary conditions of the profiles, errors where the problem has no solution.

use granular_edmd::theory::babic::Problem;
use granular_edmd::theory::{BABIC_A, BABIC_B, BABIC_STEADY};

const CASES: [(f64, f64); 4] = [(0.99, 5.0), (0.96, 5.0), (0.84, 5.0), (0.96, 10.0)];

#[test]
fn the_four_rows_of_babics_table_to_three_digits() {
    for ((e, l), row) in CASES.iter().zip(BABIC_STEADY) {
        let s = Problem::babic(*e, *l).solve().unwrap();
        let got = [s.w_over_ws, s.s_yx, s.s_yy, s.c_centre, s.c_wall];
        for (g, t) in got.iter().zip(row) {
            // The table has four digits; three must agree (half a unit of the third).
            assert!(
                (g - t).abs() <= 5e-4,
                "e = {e}, L = {l}: {got:?} against {row:?}"
            );
        }
    }
}

#[test]
fn the_nearly_elastic_limit_is_babics_zeroth_order() {
    // ε = (1 − e)(L/σ)² → 0: w uniform at w0∞ = A/B (b = σ/L = 0.2), c uniform at c0.
    let s = Problem::babic(1.0 - 1e-6, 5.0).solve().unwrap();
    let w_max = s.w.iter().cloned().fold(0.0, f64::max);
    let w_min = s.w.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(w_max - w_min < 1e-4, "{w_min} … {w_max}");
    // A and B are printed to 3 digits: their ratio to about 1e-3.
    assert!(
        (s.w_over_ws - BABIC_A / BABIC_B).abs() < 2e-3,
        "{}",
        s.w_over_ws
    );
    assert!((s.c_centre - 0.5).abs() < 1e-4 && (s.c_wall - 0.5).abs() < 1e-4);
}

#[test]
fn profiles_hold_the_mass_and_the_centre_line_conditions() {
    for (e, l) in CASES {
        let p = Problem::babic(e, l);
        let s = p.solve().unwrap();
        let n = s.y.len() - 1;
        // Trapezoid over the half-channel: the mean concentration is c0.
        let mean: f64 = (0..n)
            .map(|k| 0.5 * (s.c[k] + s.c[k + 1]) * (s.y[k + 1] - s.y[k]))
            .sum();
        assert!((mean - p.area_fraction).abs() < 1e-5, "{mean}");
        // u = 0 and w' = 0 on the centre line; u rises to the wall; w has a minimum or
        // maximum there and c its mirror image (p = f_p(c) w² is constant).
        assert_eq!(s.u[0], 0.0);
        // (second order in the step: a millionth of the rise across the channel here)
        assert!((s.w[1] - s.w[0]).abs() < 1e-3 * (s.w[n] - s.w[0]).abs());
        assert!(s.u.windows(2).all(|u| u[1] > u[0]));
        assert!(s.slip > 0.0 && s.slip < 1.0);
        let rising_w = s.w[n] > s.w[0];
        assert_eq!(rising_w, s.c[n] < s.c[0]);
    }
}

#[test]
fn where_there_is_no_solution_the_error_says_why() {
    let e = |p: Problem| p.solve().unwrap_err().to_string();
    let base = Problem::babic(0.96, 5.0);
    assert!(
        e(Problem {
            area_fraction: 0.89,
            ..base
        })
        .contains("area fraction")
    );
    assert!(
        e(Problem {
            wall_restitution: 1.2,
            ..base
        })
        .contains("wall restitution")
    );
    assert!(
        e(Problem {
            half_width: -5.0,
            ..base
        })
        .contains("half-width")
    );
    assert!(
        e(Problem {
            restitution: 1.0,
            ..base
        })
        .contains("restitution")
    );
    assert!(
        e(Problem {
            bump_diameter: 0.0,
            ..base
        })
        .contains("bumpy")
    );
    assert!(
        e(Problem {
            bump_gap: 1.5,
            ..base
        })
        .contains("gap")
    );
}

/// The target is 10 ms a case, measured alone (`granular-edmd theory` prints the time: 4–7 ms
/// for cases I–IV on the 2-core VM). Here other tests share the cores, so the assertion only
/// guards against a gross regression: twice the target.
#[test]
fn a_case_takes_well_under_ten_milliseconds() {
    let t = std::time::Instant::now();
    let reps = 20;
    for _ in 0..reps {
        for (e, l) in CASES {
            Problem::babic(e, l).solve().unwrap();
        }
    }
    let per_case = t.elapsed().as_secs_f64() / (reps * CASES.len()) as f64;
    println!("{:.2} ms per case", 1e3 * per_case);
    assert!(per_case < 20e-3, "{per_case} s per case");
}

#[test]
fn couette_runs_carry_the_theory_of_their_scene() {
    use granular_edmd::scenes::couette::{self, CouetteScene};
    let scene = CouetteScene::parse(
        couette::CASE_I,
        "case I",
        &["engine.max_events=200000".into()],
    )
    .unwrap();
    let t = scene.theory().unwrap();
    assert!((t.s_yx - BABIC_STEADY[0][1]).abs() < 5e-4);
    let out = couette::run(&scene, None, &mut |_| {}).unwrap();
    let numbers = out.summary.theory.unwrap();
    assert_eq!(numbers.w_over_ws, t.w_over_ws);
    // The profile across the whole channel: y from −1 to 1, c and w even, u odd.
    let p = out.profile.theory.unwrap();
    let n = p.y.len();
    assert_eq!((p.y[0], p.y[n - 1]), (-1.0, 1.0));
    for k in 0..n {
        assert_eq!(p.y[k], -p.y[n - 1 - k]);
        assert_eq!(p.concentration[k], p.concentration[n - 1 - k]);
        assert_eq!(p.velocity[k], -p.velocity[n - 1 - k]);
    }
    // A cyclic scene has no steady theory: null, and a warning says why.
    let a1 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/scenes/babic_a1.toml"
    ))
    .unwrap();
    let scene = CouetteScene::parse(&a1, "A1", &["engine.max_events=100000".into()]).unwrap();
    let out = couette::run(&scene, None, &mut |_| {}).unwrap();
    assert!(out.summary.theory.is_none());
    assert!(
        out.summary
            .run
            .warnings
            .iter()
            .any(|w| w.contains("cyclic")),
        "{:?}",
        out.summary.run.warnings
    );
}
