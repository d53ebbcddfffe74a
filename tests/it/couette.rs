//! Couette flows between bumpy walls: conservation checks on the strip averages, momentum
//! balance against the wall forces, Haff's scaling with absorbing walls.

use granular_edmd::measure::{KineticStrips, Strips};
use granular_edmd::prelude::*;
use granular_edmd::scenes::couette::{self, CouetteScene};

fn scene(overrides: &[&str]) -> CouetteScene {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    CouetteScene::parse(couette::CASE_I, "case I", &o).unwrap()
}

#[test]
fn strip_averages_integrate_back_to_the_particle_count_and_momentum() {
    let sc = scene(&["run.duration=2.0", "run.profile_window=[1.0, 2.0]"]);
    let walls = sc.boundary();
    let (species, counts) = sc.species();
    let p = granular_edmd::model::init::particles(&walls, &species, &counts, 1.0, 4).unwrap();
    let mut sim: Simulation<_, _> = Simulation::new(
        walls,
        ConstantRestitution { e: 0.99 },
        &species,
        &p,
        EngineOptions::default(),
    )
    .unwrap();
    sim.run_collisions(20_000, &mut ()).unwrap();
    let parts = sim.particles();
    let ly = walls.size[1];
    let strips = Strips {
        y0: 0.0,
        dy: 0.25,
        count: (ly / 0.25).ceil() as usize,
        lx: walls.size[0],
    };
    let k = KineticStrips::compute(&strips, &parts, &species);
    let area: f64 = k.solid.iter().sum();
    let n = area / std::f64::consts::FRAC_PI_4;
    assert!(
        (n - parts.len() as f64).abs() < 1e-9 * n,
        "{n} vs {}",
        parts.len()
    );
    let px: f64 = parts.iter().map(|p| p.velocity[0]).sum();
    let py: f64 = parts.iter().map(|p| p.velocity[1]).sum();
    let (sx, sy) = k
        .momentum
        .iter()
        .fold((0.0, 0.0), |a, m| (a.0 + m[0], a.1 + m[1]));
    let scale = parts.iter().map(|p| p.velocity[0].abs()).sum::<f64>();
    assert!((sx - px).abs() < 1e-12 * scale && (sy - py).abs() < 1e-12 * scale);
}

#[test]
fn the_channel_shear_stress_equals_the_force_on_the_walls_in_steady_flow() {
    // Steady case I at full speed: x momentum put in by the top wall per unit length and
    // time must cross the channel (S_yx from the strips, kinetic + collisional) unchanged.
    let sc = scene(&[
        "wall_speed={kind=\"constant\", speed=1.0}",
        "run.duration=16.0",
        "run.profile_window=[6.0, 16.0]",
        "run.tracers=0",
    ]);
    let out = couette::run(&sc, None, &mut |_| {}).unwrap();
    let s = &out.summary;
    let (a, b) = (s.shear_stress, s.wall_shear_stress);
    let sigma = (a.stderr.powi(2) + b.stderr.powi(2)).sqrt();
    assert!(
        (a.mean - b.mean).abs() < 3.0 * sigma,
        "strips {a:?} vs wall {b:?}"
    );
    // In a steady state the walls' power is dissipated.
    let (p, d) = (s.wall_power, s.dissipation_rate);
    eprintln!("S_yx strips {a:?} wall {b:?}; power {p} dissipation {d}");
    assert!(p > 0.0 && d > 0.0);
    // Energy balance: power − dissipation = dE/dt averaged over the window, and the
    // kinetic energy (≈ N T ≈ 400 here) fluctuates by a few per cent, so over 10 t_r = 500
    // time units |dE/dt| ≲ 0.05 against d ≈ 21: a 2% bound has a margin of ten.
    assert!((p - d).abs() < 0.02 * d, "power {p} vs dissipation {d}");
}

#[test]
fn haff_scaling_with_absorbing_walls_stresses_grow_as_u_squared() {
    // Hard disks have no time scale of their own: at wall speed 3U every stress is 9× the
    // one at U (S* is scaled by u_s²), and S_yx/S_yy does not depend on U. Runs differ in
    // round-off from the start, so they are statistically independent samples.
    let run = |u: f64| {
        let sc = scene(&[
            &format!("wall_speed={{kind=\"constant\", speed={u}}}"),
            "channel.restitution=0.9",
            "channel.wall_restitution=0.8",
            "run.duration=14.0",
            "run.profile_window=[4.0, 14.0]",
            "run.tracers=0",
            "run.seed=2",
        ]);
        couette::run(&sc, None, &mut |_| {}).unwrap().summary
    };
    let (a, b) = (run(1.0), run(3.0));
    let close = |x: granular_edmd::measure::stats::Estimate,
                 y: granular_edmd::measure::stats::Estimate,
                 what: &str| {
        let sigma = (x.stderr.powi(2) + y.stderr.powi(2)).sqrt();
        assert!(
            (x.mean - y.mean).abs() < 3.0 * sigma,
            "{what}: {x:?} vs {y:?}"
        );
    };
    close(a.normal_stress, b.normal_stress, "S_yy / (ρ w_s²)");
    close(a.shear_stress, b.shear_stress, "S_yx / (ρ w_s u_s b)");
    close(a.w, b.w, "w / w_s");
}

#[test]
fn extreme_channels_run_or_stop_with_a_clear_error() {
    let base = [
        "run.duration=3.0",
        "run.profile_window=[1.0, 3.0]",
        "run.tracers=0",
    ];
    let run = |extra: &[&str]| {
        let mut o: Vec<&str> = base.to_vec();
        o.extend_from_slice(extra);
        couette::run(&scene(&o), None, &mut |_| {})
    };
    // Absorbing walls with very inelastic disks collapse, and say how to protect the run;
    // with the TC model (which also covers wall contacts) the channel runs.
    for e in ["0.0", "0.1"] {
        let r = run(&[
            &format!("channel.restitution={e}"),
            "channel.wall_restitution=0.0",
        ]);
        match r {
            Err(Error::Collapse { .. }) => {
                assert!(r.unwrap_err().to_string().contains("channel.tc"));
            }
            other => panic!(
                "e = {e}: expected a collapse error, got {:?}",
                other.map(|o| o.summary)
            ),
        }
    }
    // (At e = 0 the protected run goes on too, but sticky clusters collide ~10³ times more
    // often: too long for the suite.)
    let protected = run(&[
        "channel.restitution=0.1",
        "channel.wall_restitution=0.0",
        "channel.tc=1e-4",
    ])
    .unwrap();
    assert!(protected.summary.run.complete && protected.summary.w.mean > 0.0);
    // Dense, nearly elastic; a Mach-10⁴ start; three disks; rough flat walls; tiny bumps
    // with wide gaps (the backing plane is reached).
    for extra in [
        vec!["channel.area_fraction=0.75"],
        vec![
            "wall_speed={kind=\"constant\", speed=1e4}",
            "run.temperature=1e-8",
            "run.duration=40.0",
        ],
        vec!["channel.area_fraction=0.002"],
        vec!["channel.bump_diameter=0.0", "channel.tangential=1.0"],
        vec!["channel.bump_diameter=0.2", "channel.bump_gap=1.8"],
    ] {
        let r = run(&extra).unwrap_or_else(|e| panic!("{extra:?}: {e}"));
        assert!(r.summary.run.complete, "{extra:?}");
        assert!(
            r.summary.collisions > 0 || r.summary.run.n_particles < 10,
            "{extra:?}"
        );
    }
    // Bad values name their key.
    for (bad, key) in [
        ("channel.restitution=1.0", "channel.restitution"),
        ("channel.area_fraction=0.9", "channel.area_fraction"),
        ("channel.bump_gap=0.3", "bump_gap"),
        ("run.profile_window=[5.0, 1.0]", "run.profile_window"),
        ("intruder={diameter_ratio=6.0}", "intruder.diameter_ratio"),
        ("channel.tc=-1.0", "channel.tc"),
    ] {
        let o: Vec<String> = [bad].iter().map(|s| s.to_string()).collect();
        let err = CouetteScene::parse(couette::CASE_I, "case I", &o).unwrap_err();
        assert!(err.to_string().contains(key), "{bad}: {err}");
    }
}

#[test]
fn a_binary_mixture_by_area_share_has_the_asked_areas_and_runs() {
    let sc = scene(&[
        "mixture={diameter_ratio=1.4, area_share=0.3}",
        "run.duration=3.0",
        "run.profile_window=[1.0, 3.0]",
    ]);
    let (species, counts) = sc.species();
    let area =
        |k: usize| counts[k] as f64 * std::f64::consts::FRAC_PI_4 * species[k].diameter.powi(2);
    let solid = 0.5 * 2.0 * 5.0 * 100.0;
    // Counts are rounded: each area is within half a disk of its share.
    assert!((area(1) - 0.3 * solid).abs() <= 0.5 * area(1) / counts[1] as f64 + 1e-9);
    assert!((area(0) - 0.7 * solid).abs() <= 0.5 * area(0) / counts[0] as f64 + 1e-9);
    assert_eq!(species[1].mass, 1.4 * 1.4);
    let out = couette::run(&sc, None, &mut |_| {}).unwrap();
    assert!(out.summary.run.complete && out.summary.collisions > 0);
    for (bad, key) in [
        (
            "mixture={diameter_ratio=1.4, area_share=1.0}",
            "mixture.area_share",
        ),
        (
            "mixture={diameter_ratio=0.0, area_share=0.5}",
            "mixture.diameter_ratio",
        ),
    ] {
        let err = CouetteScene::parse(couette::CASE_I, "case I", &[bad.to_string()]).unwrap_err();
        assert!(err.to_string().contains(key), "{bad}: {err}");
    }
    let both = [
        "mixture={diameter_ratio=1.4, area_share=0.5}".to_string(),
        "intruder={diameter_ratio=3.0}".to_string(),
    ];
    assert!(CouetteScene::parse(couette::CASE_I, "case I", &both).is_err());
}
