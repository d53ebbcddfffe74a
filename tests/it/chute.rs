//! Chute scenes: key errors, the exact energy budget, steady flow's balances, the command line.

use granular_edmd::scenes::chute::{self, ChuteScene};

fn azanza(overrides: &[&str]) -> granular_edmd::error::Result<ChuteScene> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    ChuteScene::parse(chute::scene::AZANZA, "chute_azanza.toml", &o)
}

#[test]
fn the_bundled_chutes_parse_and_bad_keys_are_errors_naming_them() {
    azanza(&[]).unwrap();
    ChuteScene::parse(chute::scene::DRAKE, "chute_drake.toml", &[]).unwrap();
    let steady = ChuteScene::parse(chute::scene::STEADY, "chute_steady.toml", &[]).unwrap();
    assert_eq!(steady.n_particles(), 2000);
    let cases: &[(&[&str], &str)] = &[
        (&["chute.angle=-0.1"], "chute.angle"),
        (&["chute.angle=1.6"], "chute.angle"),
        (&["chute.holdup=0"], "chute.holdup"),
        (&["chute.length=2"], "chute.length"),
        (&["chute.restitution=1.2"], "chute.restitution"),
        (&["chute.base_restitution=-0.5"], "chute.base_restitution"),
        (&["chute.bump_diameter=-1"], "chute.bump_diameter"),
        (&["chute.bump_diameter=20"], "chute.bump_diameter"),
        (&["chute.bump_gap=0.3"], "chute.bump_gap"),
        (&["chute.tc=0"], "chute.tc"),
        (&["chute.g_min=0.01"], "chute.g_min"),
        (&["chute.grid_height=2"], "chute.grid_height"),
        (&["chute.grid_height=5"], "chute.grid_height"),
        (&["run.duration=-1"], "run.duration"),
        (&["run.profile_window=[10, 5]"], "run.profile_window"),
        (&["run.sample_interval=400"], "run.sample_interval"),
        (&["run.bin=0"], "run.bin"),
        (&["experiment.diameter_m=0"], "experiment.diameter_m"),
        (&["chute.slope=0.3"], "slope"),
        (&["engine.cell_size=0.5"], "engine.cell_size"),
        (
            &["chute.sidewalls={model=\"collision_friction\",friction=-0.1}"],
            "chute.sidewalls.friction",
        ),
        (
            &["chute.sidewalls={model=\"random_contacts\",rate=0,retardation=0.1}"],
            "chute.sidewalls.rate",
        ),
        (
            &["chute.sidewalls={model=\"random_contacts\",rate=1,retardation=-0.1}"],
            "chute.sidewalls.retardation",
        ),
        (&["chute.sidewalls={model=\"glue\"}"], "glue"),
    ];
    for (set, key) in cases {
        let err = azanza(set)
            .err()
            .unwrap_or_else(|| panic!("{set:?} accepted"));
        assert!(err.to_string().contains(key), "{set:?}: {err}");
    }
}

/// A small chute at a given angle; its window is the second half of the run.
fn small(angle: f64, duration: f64) -> ChuteScene {
    let d = duration.to_string();
    let w = format!("run.profile_window=[{}, {duration}]", 0.5 * duration);
    let a = format!("chute.angle={angle}");
    azanza(&[&a, "chute.length=20", &format!("run.duration={d}"), &w]).unwrap()
}

#[test]
fn the_energy_budget_closes_to_round_off() {
    // An accelerating flow (steep chute): K(t) − K(0) = W_g − D at every sample, where W_g is
    // integrated exactly from the momentum (changed only by gravity and base impulses). Each
    // of the ~10⁶ events rounds at 1e-16 relative, so even adding up they stay below 1e-9.
    let out = chute::run(&small(0.35, 200.0), None, &mut |_| {}).unwrap();
    let s = &out.summary;
    assert!(s.energy_residual < 1e-9, "residual {:e}", s.energy_residual);
    assert_eq!(s.verdict, "accelerating", "{s:?}");
    assert!(s.run.warnings.iter().any(|w| w.contains("accelerating")));
    // The summary reads back from its JSON, undefined values (null) included.
    let back: chute::ChuteSummary =
        serde_json::from_str(&serde_json::to_string(s).unwrap()).unwrap();
    assert_eq!(back.height_at_0_1.is_nan(), s.height_at_0_1.is_nan());
    assert_eq!(back.verdict, s.verdict);
    // The series says the same per sample.
    for r in &out.series {
        let k0 =
            out.series[0].kinetic_energy - out.series[0].gravity_work + out.series[0].dissipated;
        let lhs = r.kinetic_energy - r.gravity_work + r.dissipated;
        assert!((lhs - k0).abs() < 1e-9 * (k0 + r.gravity_work), "{r:?}");
    }
}

#[test]
fn on_a_flat_smooth_base_the_flow_accelerates_at_exactly_g_sin_theta() {
    // No x impulse from a smooth flat base and none in total from collisions: U(t) grows at
    // g sin θ exactly, and the base carries none of the weight along the chute.
    let scene = azanza(&[
        "chute.angle=0.3",
        "chute.bump_diameter=0",
        "run.duration=10",
        "run.profile_window=[0, 10]",
        "run.sample_interval=0.05",
    ])
    .unwrap();
    let s = chute::run(&scene, None, &mut |_| {}).unwrap().summary;
    let g = 0.3f64.sin();
    assert!(
        (s.acceleration.mean - g).abs() < 1e-9 * g,
        "{:?}",
        s.acceleration
    );
    assert!(
        s.base_friction_ratio.mean.abs() < 1e-12,
        "{:?}",
        s.base_friction_ratio
    );
    assert_eq!(s.verdict, "accelerating");
}

#[test]
fn in_steady_flow_gravity_power_equals_dissipation_and_the_base_carries_the_weight() {
    // In a steady state the mean power of gravity equals the mean dissipation, and the base's
    // mean tangential force balances the weight's component along the chute. Both are checked
    // within three standard errors of the blocks' spread (plus the window's residual
    // acceleration, which the verdict requires to be within its own three errors).
    let out = chute::run(&steady_scene(), None, &mut |_| {}).unwrap();
    let s = &out.summary;
    assert_eq!(s.verdict, "steady", "{s:#?}");
    let imbalance = &s.energy_imbalance;
    assert!(
        imbalance.mean.abs() < 3.0 * imbalance.stderr,
        "power − dissipation: {imbalance:?}"
    );
    let f = &s.base_friction_ratio;
    assert!(
        (f.mean - 1.0).abs() < 3.0 * f.stderr,
        "base friction/weight {f:?}"
    );
    // Momentum balance at every height: the total stress carries the weight of the disks
    // whose centres lie above, −P_xy = g sin θ · load and P_yy = g cos θ · load (both
    // averaged over the bin). Base contacts count in the collisional stress, so the balance
    // holds in every bin above the bumps' tops (y = d_b/2 above their centre line); inside the
    // bumps' layer their bodies carry what the flow's stress does not. Tolerance: four
    // standard errors of the blocks plus 0.5% (the window's residual drift).
    let p = &out.profile;
    let theta = s.angle;
    let (bin, bump_top) = (p.y[1] - p.y[0], 0.5 * steady_scene().chute.bump_diameter);
    let mut checked = 0;
    for j in 0..p.y.len() {
        let (k, c) = (&p.kinetic_stress[j], &p.collisional_stress[j]);
        let bottom = p.y[j] - 0.5 * bin;
        if bottom < bump_top - 1e-9 || p.load[j] < 0.5 || !(k[1].mean + k[2].mean).is_finite() {
            continue;
        }
        for (comp, g) in [(1, -theta.sin()), (2, theta.cos())] {
            let total = k[comp].mean + c[comp].mean;
            let err = k[comp].stderr.hypot(c[comp].stderr) / total.abs();
            let ratio = total / (g * p.load[j]);
            assert!(
                (ratio - 1.0).abs() < 4.0 * err + 0.005,
                "y = {}: stress {comp} over its load {ratio} (± {err})",
                p.y[j]
            );
        }
        checked += 1;
    }
    assert!(checked >= 8, "{checked} bins checked");
    // Profiles: the mean normal velocity vanishes where disk centres are (bins between the
    // layers of the packing may hold none: no velocity there).
    for (v, nu) in out
        .profile
        .velocity_y
        .iter()
        .zip(&out.profile.solid_fraction)
    {
        if nu.mean > 0.05 && v.mean.is_finite() {
            assert!(
                v.mean.abs() < 4.0 * v.stderr + 1e-3,
                "u_y {v:?} at ν {nu:?}"
            );
        }
    }
    // The method of moments from the state where ν falls through 0.1: its boundary values are
    // the run's there, its profile falls from 0.1, and without a load on the top its P_yy at
    // y_b is the weight above it (the theory's own, beside the run's load); the closure is
    // evaluated at bins of the upper layer.
    let m = s.moments.as_ref().expect("a moments block");
    assert_eq!(m.status, "solved", "{m:#?}");
    let base = m.base.expect("boundary values");
    assert_eq!(base.solid_fraction, 0.1);
    assert!((base.temperature - s.at_0_1[0].mean).abs() < 1e-12);
    assert!((m.base_height - s.height_at_0_1).abs() < 1e-12);
    let theory = out.theory.as_ref().expect("a predicted profile");
    assert!(theory.solid_fraction.windows(2).all(|w| w[1] < w[0]));
    assert!((m.load[0] - theory.normal_integral[0] / theta.cos()).abs() < 1e-12);
    assert!(
        m.load.iter().all(|l| l.is_finite() && *l > 0.0),
        "{:?}",
        m.load
    );
    assert!(!m.closure.is_empty());
    for c in &m.closure {
        assert!(
            c.source_model
                .iter()
                .chain(&c.third_moments_model)
                .all(|v| v.is_finite()),
            "{c:?}"
        );
        assert!(c.source.iter().all(|e| e.mean.is_finite()), "{c:?}");
    }
}

/// A chute that flows steadily (see the angle scan in `docs/chute.md`): Azanza's base and hold-up at
/// θ = 0.19 with a TC duration of 10⁻³ √(D/g).
fn steady_scene() -> ChuteScene {
    azanza(&[
        "chute.angle=0.19",
        "chute.tc=1e-3",
        "run.duration=800",
        "run.profile_window=[400, 800]",
    ])
    .unwrap()
}

#[test]
fn a_chute_below_its_flowing_angle_stops_with_a_clear_error() {
    let err = chute::run(&small(0.05, 400.0), None, &mut |_| {})
        .expect_err("a static pile cannot be run");
    let text = err.to_string();
    assert!(text.contains("chute.tc"), "{text}");
    assert!(text.contains("static pile"), "{text}");
}

#[cfg(feature = "cli")]
#[test]
fn the_command_line_runs_a_chute_and_writes_its_outputs() {
    let dir = std::env::temp_dir().join(format!("gedmd-chute-{}", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_granular-edmd"))
        .args(["run", "data/scenes/chute_azanza.toml", "--quiet", "--out"])
        .arg(&dir)
        .args([
            "--set",
            "run.duration=60",
            "--set",
            "run.profile_window=[30, 60]",
        ])
        .status()
        .unwrap();
    assert!(status.success());
    for f in ["summary.json", "profile.csv", "series.csv"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let summary: chute::ChuteSummary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary.run.n_particles, 360);
    assert!(summary.run.events.collision > 0);
    assert!(
        !dir.join("checkpoints").exists(),
        "a complete run removes its checkpoints"
    );
    // Resuming a complete run says so and changes nothing.
    let resume = std::process::Command::new(env!("CARGO_BIN_EXE_granular-edmd"))
        .args(["run", "--resume"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(resume.status.success());
    assert!(String::from_utf8_lossy(&resume.stdout).contains("complete"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sidewalls_without_friction_change_nothing() {
    // μ_w′ = 0 and a_w = 0 give exactly the run without sidewalls: every sample and the
    // event counts (a_w = 0 draws no plate contacts at all).
    let plain = small(0.35, 40.0);
    let a = chute::run(&plain, None, &mut |_| {}).unwrap();
    assert!(a.summary.plate_friction_ratio.is_none());
    for model in [
        chute::Sidewalls::CollisionFriction { friction: 0.0 },
        chute::Sidewalls::RandomContacts {
            rate: 2.0,
            retardation: 0.0,
        },
    ] {
        let mut walls = plain.clone();
        walls.chute.sidewalls = Some(model);
        let b = chute::run(&walls, None, &mut |_| {}).unwrap();
        assert_eq!(a.summary.run.events, b.summary.run.events);
        for (x, y) in a.series.iter().zip(&b.series) {
            assert_eq!(format!("{x:?}"), format!("{y:?}"));
        }
        assert_eq!(b.summary.plate_dissipation_share, Some(0.0));
    }
}

#[test]
fn the_plates_take_momentum_and_energy_and_the_budgets_close() {
    // Azanza's chute at the experiment's 0.401 rad accelerates without sidewalls (the base
    // carries half the weight's component along the chute); with either model of the plates
    // it comes near a steady flow: plate friction μ_w′ = 0.02 at collisions (dU/dt under 1%
    // of g sin θ) or random contacts at λ = 2 taking a_w = 0.22 g (under 3%: 0.225 already
    // decelerates, 0.23 stops). The energy budget, now with the plates'
    // losses and their momentum in the gravity work, closes to round-off as without them; and
    // the momentum along the chute balances over the window: base + plates + (dU/dt)/(g sin θ)
    // = 1 (the acceleration from the window's linear fit; four standard errors of the three).
    for (model, steadiness) in [
        (chute::Sidewalls::CollisionFriction { friction: 0.02 }, 0.01),
        (
            chute::Sidewalls::RandomContacts {
                rate: 2.0,
                retardation: 0.22,
            },
            0.03,
        ),
    ] {
        let mut scene = azanza(&[
            "chute.length=20",
            "run.duration=300",
            "run.profile_window=[150.0, 300.0]",
        ])
        .unwrap();
        scene.chute.sidewalls = Some(model);
        let s = chute::run(&scene, None, &mut |_| {}).unwrap().summary;
        assert!(s.energy_residual < 1e-9, "residual {:e}", s.energy_residual);
        let plates = s.plate_friction_ratio.expect("plates' ratio");
        let share = s.plate_dissipation_share.expect("plates' share");
        assert!(
            plates.mean > 0.1 && (0.05..0.95).contains(&share),
            "{model:?}: {plates:?} {share}"
        );
        let g_x = s.angle.sin();
        let (base, a) = (&s.base_friction_ratio, &s.acceleration);
        let sum = base.mean + plates.mean + a.mean / g_x;
        let err = (base.stderr.powi(2) + plates.stderr.powi(2) + (a.stderr / g_x).powi(2)).sqrt();
        assert!(
            (sum - 1.0).abs() < 4.0 * err,
            "{model:?}: {sum} ± {err}: {base:?} {plates:?} {a:?}"
        );
        // Without them the acceleration is about half of g sin θ.
        assert!(a.mean.abs() < steadiness * g_x, "{model:?}: {a:?}");
    }
}

#[test]
fn a_fast_dilute_flow_with_coulomb_plates_is_the_flow_on_a_gentler_slope() {
    // Plate contacts at a high rate (λ = 50 per √(D/g)) act as a Coulomb retardation a_w
    // against each disk's velocity. In a fast dilute flow (U = 5 √(gD), T ≈ 1 gD) velocities
    // point nearly down the chute, so the plates take a_w from the pull g sin θ: the flow is
    // the one without plates at tan θ_eff = tan θ − a_w/(g cos θ) with the same g cos θ, that
    // is on the slope θ_eff under g′ = g cos θ / cos θ_eff (in g′'s units: speeds × √g′,
    // times / √g′). Compared at the end of 20 √(D/g), averaged over seeds.
    let (theta, a_w, u0, t0, duration) = (0.401_f64, 0.1, 5.0, 1.0, 20.0);
    let theta_eff = (theta.tan() - a_w / theta.cos()).atan();
    let g = theta.cos() / theta_eff.cos();
    let run = |angle: f64, scale: f64, plates: bool, seed: u64| {
        // `scale` = √g′: the run in units of g′ holds speeds / scale, times × scale.
        let set = |k: &str, v: f64| format!("{k}={v}");
        let mut scene = azanza(&[
            &set("chute.angle", angle),
            "chute.length=20",
            "chute.holdup=2",
            &set("chute.tc", 1e-3 * scale),
            &set("run.initial_flow", u0 / scale),
            &set("run.temperature", t0 / (scale * scale)),
            &set("run.duration", duration * scale),
            &set("run.sample_interval", 0.5 * scale),
            &format!(
                "run.profile_window=[{}, {}]",
                0.5 * duration * scale,
                duration * scale
            ),
            &set("run.seed", seed as f64),
        ])
        .unwrap();
        if plates {
            scene.chute.sidewalls = Some(chute::Sidewalls::RandomContacts {
                rate: 50.0 / scale,
                retardation: a_w,
            });
        }
        let out = chute::run(&scene, None, &mut |_| {}).unwrap();
        let last = out.series.last().unwrap();
        let u = last.flow_velocity * scale;
        // Fluctuation energy per disk, K − U²/2 = T (2D), in g D.
        let t = (last.kinetic_energy - 0.5 * last.flow_velocity.powi(2)) * scale * scale;
        (u, t)
    };
    let seeds = 1..=24u64;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let sem = |v: &[f64]| {
        let m = mean(v);
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / ((v.len() - 1) * v.len()) as f64).sqrt()
    };
    let mut cases = Vec::new();
    for (angle, scale, plates) in [
        (theta, 1.0, true),
        (theta_eff, g.sqrt(), false),
        (theta, 1.0, false),
    ] {
        let (u, t): (Vec<f64>, Vec<f64>) =
            seeds.clone().map(|s| run(angle, scale, plates, s)).unzip();
        eprintln!(
            "θ = {angle:.4}, plates {plates}: U = {:.3} ± {:.3}, T = {:.3} ± {:.3}",
            mean(&u),
            sem(&u),
            mean(&t),
            sem(&t)
        );
        cases.push([mean(&u), sem(&u), mean(&t), sem(&t)]);
    }
    let [plates, gentler, steep] = [cases[0], cases[1], cases[2]];
    let apart = |a: [f64; 4], b: [f64; 4], k: usize| (a[k] - b[k]) / a[k + 1].hypot(b[k + 1]);
    // The flow velocity agrees within 4σ, and the test can fail: without plates, on the same
    // slope, the flow is faster by many σ.
    assert!(apart(plates, gentler, 0).abs() < 4.0, "{cases:?}");
    assert!(apart(steep, plates, 0) > 4.0, "{cases:?}");
    // Not exactly the same flow: the retardation acts along each disk's own velocity, so it
    // also takes fluctuation energy, which the gentler slope does not: T is lower with plates
    // (by about 10% here), never higher.
    assert!(apart(plates, gentler, 2) < 4.0, "{cases:?}");
}
