//! Rough disks in scenes of every kind: bad roughness keys are refused by name; a sheared
//! rough gas balances shear work against translational plus rotational dissipation, and its
//! antisymmetric stress is the spin angular momentum the collisions exchange; rough Couette
//! walls carry the channel's shear stress; a rough chute keeps its energy budget (spins
//! included) to round-off; a stopped rough run resumes to the uninterrupted summary; smooth
//! summaries gain no spin keys.

use granular_edmd::measure::CollisionStats;
use granular_edmd::measure::stats::Estimate;
use granular_edmd::model::spin::Roughness;
use granular_edmd::prelude::*;
use granular_edmd::scenes::{BUNDLED, bundled};

fn scene(name: &str, overrides: &[&str]) -> Result<AnyScene> {
    let text = bundled(name).expect("bundled scene");
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    AnyScene::parse(text, name, &o)
}

fn refused_key(name: &str, assignment: &str) -> String {
    match scene(name, &[assignment]) {
        Err(Error::Scene { key, .. }) => key,
        other => panic!("{name} with {assignment}: {other:?}"),
    }
}

#[test]
fn bad_roughness_keys_are_refused_naming_the_key() {
    assert!(BUNDLED.iter().any(|(n, _)| *n == "system_i"));
    let cases = [
        ("system_i", "collision.tangential_restitution", "1.5"),
        ("system_i", "collision.tangential_restitution", "-1.01"),
        ("system_i", "collision.tangential_restitution", "nan"),
        ("system_i", "collision.friction", "-0.1"),
        ("system_i", "collision.friction", "inf"),
        ("system_i", "collision.friction", "nan"),
        ("system_i", "system.inertia", "0.0"),
        ("system_i", "system.inertia", "1.2"),
        ("system_i", "system.inertia", "nan"),
        ("babic_case_i", "channel.tangential_restitution", "2.0"),
        ("babic_case_i", "channel.friction", "-1.0"),
        ("babic_case_i", "channel.inertia", "-0.5"),
        ("babic_case_i", "channel.wall_tangential_restitution", "1.1"),
        ("babic_case_i", "channel.wall_friction", "nan"),
        ("intruder_phi2", "intruder.inertia", "0.0"),
        ("chute_azanza", "chute.tangential_restitution", "-3.0"),
        ("chute_azanza", "chute.friction", "-0.2"),
        ("chute_azanza", "chute.inertia", "1.5"),
        ("chute_azanza", "chute.base_tangential_restitution", "1.5"),
        ("chute_azanza", "chute.base_friction", "-inf"),
    ];
    for (name, key, value) in cases {
        assert_eq!(refused_key(name, &format!("{key}={value}")), key);
    }
    // A species' own moment of inertia.
    let two = [
        "system.n_particles=200",
        "species=[{count = 100}, {count = 100, inertia = 0.0}]",
    ];
    match scene("system_i", &two) {
        Err(Error::Scene { key, .. }) => assert_eq!(key, "species[1].inertia"),
        other => panic!("{other:?}"),
    }
    // Couette walls' spinless tangential rule does not mix with rough disks.
    let both = [
        "channel.tangential_restitution=0.0",
        "channel.bump_diameter=0.0",
        "channel.tangential=0.5",
    ];
    match scene("babic_case_i", &both) {
        Err(Error::Scene { key, .. }) => assert_eq!(key, "channel.tangential"),
        other => panic!("{other:?}"),
    }
    // The limits themselves are allowed.
    for ok in [
        "collision.tangential_restitution=1.0",
        "collision.friction=0.0",
        "system.inertia=1.0",
    ] {
        scene("system_i", &[ok]).unwrap();
    }
}

/// `|a − b|` within `k` combined standard errors.
fn agree(a: &Estimate, b: &Estimate, k: f64) -> bool {
    (a.mean - b.mean).abs() <= k * (a.stderr.powi(2) + b.stderr.powi(2)).sqrt()
}

fn periodic_scene(overrides: &[&str]) -> PeriodicScene {
    match scene("system_i", overrides).unwrap() {
        AnyScene::Periodic(s) => s,
        _ => unreachable!(),
    }
}

#[test]
fn a_sheared_rough_gas_balances_its_energy_and_its_spins_follow_the_vorticity() {
    let s = periodic_scene(&[
        "system.n_particles=4000",
        "collision.tangential_restitution=0.0",
        "run.transient_collisions_per_particle=40",
        "run.sampling_collisions_per_particle=60",
        "measure.snapshots=0",
        "measure.plots=false",
    ]);
    let r = periodic::run(&s, None, &mut |_| {}).unwrap();
    let m = r.measured.as_ref().unwrap();
    // Steady state: the shear's work is the dissipation, translational plus rotational.
    // The two are correlated sample by sample, so the combined error is an upper bound.
    assert!(
        agree(&m.dissipation_rate, &m.shear_work_rate, 3.0),
        "{:?} against {:?}",
        m.dissipation_rate,
        m.shear_work_rate
    );
    // A constant mean spin: no net couple, so the antisymmetric stress is 0 on average,
    // while the spins turn with half the vorticity, −γ/2.
    let anti = m.stress_antisymmetric.unwrap();
    assert!(anti.mean.abs() <= 4.0 * anti.stderr, "{anti:?}");
    let spin = r.mean_spin.unwrap();
    let gamma = r.shear_rate;
    assert!(
        (spin.mean + 0.5 * gamma).abs() <= 4.0 * spin.stderr + 0.02 * gamma,
        "⟨ω⟩ = {spin:?}, −γ/2 = {}",
        -0.5 * gamma
    );
    let t_rot = r.rotational_temperature.unwrap();
    assert!(t_rot.mean > 0.0 && t_rot.mean < r.temperature.mean);
}

#[test]
fn the_antisymmetric_stress_is_the_spin_momentum_collisions_exchange() {
    // Each collision turns both disks by I Δω = R P: Σ I Δω = Σ σ P = −2 × the
    // antisymmetric sum, exactly.
    let species = [Species {
        diameter: 0.02,
        mass: 1.0,
    }];
    let b = LeesEdwards {
        size: [1.0, 1.0],
        shear_velocity: 5.0,
    };
    let gas = Gas {
        species: &species,
        counts: &[1000],
        temperature: 1.0,
        seed: 4,
    };
    let particles = gas.place(&b).unwrap();
    let law = ConstantRestitution { e: 0.8 };
    let mut sim = Simulation::new(b, law, &species, &particles, EngineOptions::default()).unwrap();
    let rule = Roughness {
        tangential_restitution: 0.3,
        friction: Some(0.4),
    };
    sim.set_roughness(rule, &[0.5], None).unwrap();
    let moment = 0.5 * 0.25 * 0.02f64.powi(2);
    let spin_momentum = |w: Vec<f64>| moment * w.iter().sum::<f64>();
    let mut stats = CollisionStats::new(1000, [1.0, 1.0], 4, false);
    let before = spin_momentum(sim.spins().unwrap());
    sim.run_collisions(20_000, &mut stats).unwrap();
    let change = spin_momentum(sim.spins().unwrap()) - before;
    assert!(change.abs() > 0.0);
    assert!(
        (change + 2.0 * stats.antisymmetric).abs() < 1e-10 * change.abs().max(1e-12),
        "ΔL_spin = {change}, −2 × antisymmetric = {}",
        -2.0 * stats.antisymmetric
    );
}

#[test]
fn rough_couette_walls_carry_the_channels_shear_stress() {
    let s = match scene(
        "babic_case_i",
        &[
            "channel.tangential_restitution=0.2",
            "channel.friction=0.5",
            "channel.wall_tangential_restitution=0.4",
            "wall_speed.at=0.0",
            "run.duration=10.0",
            "run.profile_window=[4.0, 10.0]",
        ],
    )
    .unwrap()
    {
        AnyScene::Couette(s) => s,
        _ => unreachable!(),
    };
    let out = couette::run(&s, None, &mut |_| {}).unwrap();
    let sum = &out.summary;
    // The walls' force (tangential impulses included) against the strips' momentum flux,
    // r_y J_x of the rough collisions included.
    assert!(
        agree(&sum.wall_shear_stress, &sum.shear_stress, 4.0),
        "wall {:?}, channel {:?}",
        sum.wall_shear_stress,
        sum.shear_stress
    );
    // Steady: the walls' power is the dissipation (collisions and walls, spins included).
    let imbalance = (sum.wall_power - sum.dissipation_rate) / sum.wall_power;
    assert!(imbalance.abs() < 0.05, "imbalance {imbalance}");
    assert!(sum.rotational_temperature.unwrap().mean > 0.0);
    assert_eq!(out.profile.spin.len(), out.profile.y.len());
    // The spins turn against the shear (u grows with y, so ω < 0 in the middle).
    let mid = out.profile.y.len() / 2;
    assert!(
        out.profile.spin[mid].mean < 0.0,
        "{:?}",
        out.profile.spin[mid]
    );
}

#[test]
fn a_rough_chute_keeps_its_energy_budget_to_round_off() {
    let s = match scene(
        "chute_azanza",
        &[
            "chute.tangential_restitution=0.35",
            "chute.friction=0.3",
            "run.duration=60.0",
            "run.profile_window=[20.0, 60.0]",
        ],
    )
    .unwrap()
    {
        AnyScene::Chute(s) => s,
        _ => unreachable!(),
    };
    let out = chute::run(&s, None, &mut |_| {}).unwrap();
    assert!(
        out.summary.energy_residual < 1e-10,
        "residual {}",
        out.summary.energy_residual
    );
    assert!(out.summary.rotational_temperature.unwrap().mean > 0.0);
    assert_eq!(
        out.profile.rotational_temperature.len(),
        out.profile.y.len()
    );
}

#[test]
fn a_stopped_rough_run_resumes_to_the_uninterrupted_summary() {
    let keys = [
        "system.n_particles=2000",
        "collision.tangential_restitution=0.5",
        "collision.friction=0.2",
        "run.transient_collisions_per_particle=10",
        "run.sampling_collisions_per_particle=20",
        "run.checkpoint_every=5",
        "run.checkpoint_minutes=0",
        "measure.plots=false",
        "measure.snapshots=2",
    ];
    let whole = periodic::run(&periodic_scene(&keys), None, &mut |_| {}).unwrap();
    let dir = std::env::temp_dir().join(format!("gedmd-rough-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let stopped = periodic_scene(&[&keys[..], &["engine.max_events=150000"]].concat());
    let first = periodic::run(&stopped, Some(&dir), &mut |_| {}).unwrap();
    assert!(!first.run.complete);
    let cp = granular_edmd::io::checkpoint::latest(&dir).unwrap();
    let free = periodic_scene(&keys);
    let rest = periodic::resume(&free, &cp, &dir, &mut |_| {}).unwrap();
    assert!(rest.run.complete);
    assert_eq!(rest.rotational_temperature, whole.rotational_temperature);
    assert_eq!(rest.temperature, whole.temperature);
    assert_eq!(rest.rotational_energy, whole.rotational_energy);
    assert!(dir.join("snapshots/001_omegas.npy").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn smooth_summaries_carry_no_spin_keys() {
    let s = periodic_scene(&[
        "system.n_particles=500",
        "run.transient_collisions_per_particle=2",
        "run.sampling_collisions_per_particle=4",
        "measure.plots=false",
        "measure.snapshots=0",
    ]);
    let r = periodic::run(&s, None, &mut |_| {}).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    for key in ["rotational_temperature", "mean_spin", "rotational_energy"] {
        assert!(v.get(key).is_none(), "{key} in a smooth summary");
    }
    assert!(v["measured"].get("stress_antisymmetric").is_none());
    // A smooth scene's text has no roughness keys either (old checkpoints resume).
    let text = AnyScene::Periodic(s).to_toml().unwrap();
    assert!(!text.contains("tangential") && !text.contains("inertia"));
}
