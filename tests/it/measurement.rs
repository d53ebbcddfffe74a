//! Measurements: the collisional stress of an elastic gas is Henderson's pressure and
//! isotropic; under shear the work of the shear equals the dissipation; the kinetic stress
//! uses peculiar velocities; a measured run writes fields that add back up to the particles.

use crate::common;
use granular_edmd::measure::CollisionStats;
use granular_edmd::measure::stats::block_average;
use granular_edmd::prelude::*;

#[test]
fn collisional_stress_of_an_elastic_gas_is_hendersons_and_isotropic() {
    let (n, nu) = (1000, 0.3);
    let (b, species, particles) = common::gas(n, nu, 1.0, 8, |size| Periodic { size });
    let size = b.size;
    let mut sim: Simulation<_, _> =
        Simulation::new(b, Elastic, &species, &particles, EngineOptions::default()).unwrap();
    sim.run_collisions(20_000, &mut ()).unwrap();
    let mut stats = CollisionStats::new(n, size, 10, true);
    let (mut z, mut aniso, mut shear) = (vec![], vec![], vec![]);
    for _ in 0..100 {
        stats.reset();
        let t0 = sim.time();
        sim.run_collisions(5_000, &mut stats).unwrap();
        let dt = sim.time() - t0;
        let t = common::temperature(&sim);
        let s = stats.stress.map(|v| v / dt);
        z.push(1.0 + 0.5 * (s[0] + s[2]) / (n as f64 * t));
        aniso.push((s[0] - s[2]) / (n as f64 * t));
        shear.push(s[1] / (n as f64 * t));
        // The per-cell sums add up to the global one.
        let total: f64 = stats.cell_stress.iter().map(|c| c[0] + c[2]).sum();
        assert!((total - (stats.stress[0] + stats.stress[2])).abs() < 1e-9 * total);
    }
    let henderson = granular_edmd::theory::henderson_z(nu);
    let z = block_average(&z);
    assert!(
        (z.mean - henderson).abs() < 3.0 * z.stderr,
        "Z = {} ± {} vs {henderson}",
        z.mean,
        z.stderr
    );
    for (name, s) in [
        ("xx − yy", block_average(&aniso)),
        ("xy", block_average(&shear)),
    ] {
        assert!(
            s.mean.abs() < 3.0 * s.stderr,
            "{name}: {} ± {}",
            s.mean,
            s.stderr
        );
    }
}

#[test]
fn shear_work_equals_dissipation_in_steady_shear() {
    let n = 2000;
    let (b, species, particles) = common::gas(n, 0.1, 1.0, 3, |size| LeesEdwards {
        size,
        shear_velocity: 8.0,
    });
    let (size, gamma) = (b.size, b.shear_rate());
    let mut sim: Simulation<_, _> = Simulation::new(
        b,
        ConstantRestitution { e: 0.8 },
        &species,
        &particles,
        EngineOptions::default(),
    )
    .unwrap();
    sim.run_collisions(100_000, &mut ()).unwrap(); // to steady state
    let mut stats = CollisionStats::new(n, size, 10, false);
    let mut balance = vec![];
    for _ in 0..200 {
        stats.reset();
        let t0 = sim.time();
        sim.run_collisions(2_000, &mut stats).unwrap();
        let dt = sim.time() - t0;
        let kin = granular_edmd::scenes::periodic::kinetic_stress(&sim);
        let pxy = (kin[1] + stats.stress[1] / dt) / (size[0] * size[1]);
        let dissipation = stats.dissipated / (dt * size[0] * size[1]);
        balance.push((-pxy * gamma - dissipation) / dissipation);
    }
    let b = block_average(&balance);
    assert!(
        b.mean.abs() < 3.0 * b.stderr,
        "(work − dissipation)/dissipation = {} ± {}",
        b.mean,
        b.stderr
    );
    assert!(
        b.stderr < 0.05,
        "balance too noisy to mean anything: ± {}",
        b.stderr
    );
}

#[test]
fn kinetic_stress_uses_peculiar_velocities() {
    let (b, species, particles) = common::gas(1000, 0.1, 1.0, 1, |size| LeesEdwards {
        size,
        shear_velocity: 30.0,
    });
    let mut sim: Simulation<_, _> = Simulation::new(
        b,
        ConstantRestitution { e: 0.9 },
        &species,
        &particles,
        EngineOptions::default(),
    )
    .unwrap();
    sim.run_collisions(20_000, &mut ()).unwrap();
    let k = granular_edmd::scenes::periodic::kinetic_stress(&sim);
    let t = common::temperature(&sim);
    // Trace = Σ m |c|² = 2 N T exactly, with c peculiar to the imposed profile ...
    assert!(((k[0] + k[2]) - 2.0 * 1000.0 * t).abs() < 1e-9 * k[0]);
    // ... whereas lab-frame velocities would add the streaming Σ u(y)² ≈ N (U²/12).
    let lab: f64 = sim
        .particles()
        .iter()
        .map(|p| p.velocity[0].powi(2) + p.velocity[1].powi(2))
        .sum();
    assert!(lab - (k[0] + k[2]) > 0.5 * 1000.0 * 30.0f64.powi(2) / 12.0);
}

#[test]
fn a_measured_run_writes_fields_that_add_up() {
    let dir = std::env::temp_dir().join(format!("gedmd-measure-{}", std::process::id()));
    let scene = granular_edmd::scenes::periodic::PeriodicScene::system_i(&[
        "system.n_particles=4000".into(),
        "run.elastic_collisions_per_particle=2".into(),
        "run.transient_collisions_per_particle=3".into(),
        "run.sampling_collisions_per_particle=5".into(),
        "measure.grid=20".into(),
        "measure.snapshots=3".into(),
        "measure.plots=false".into(),
    ])
    .unwrap();
    let summary = granular_edmd::scenes::periodic::run(&scene, Some(&dir), &mut |_| {}).unwrap();
    let density = granular_edmd::io::npy::read_f64(&dir.join("fields/density.npy")).unwrap();
    assert_eq!(density.shape, vec![3, 20, 20]);
    let cell_area = 1.0 / 400.0;
    for s in 0..3 {
        let total: f64 = density.data[s * 400..(s + 1) * 400].iter().sum::<f64>() * cell_area;
        assert!((total - 4000.0).abs() < 1e-6, "snapshot {s} holds {total}");
    }
    let pos = granular_edmd::io::npy::read_f64(&dir.join("snapshots/002_positions.npy")).unwrap();
    assert_eq!(pos.shape, vec![4000, 2]);
    let profiles = granular_edmd::io::npy::read_f64(&dir.join("profiles.npy")).unwrap();
    assert_eq!(profiles.shape[0], 20);
    let ts = granular_edmd::io::npy::read_f64(&dir.join("timeseries.npy")).unwrap();
    assert_eq!(ts.shape, vec![10, 3]);
    let m = summary.measured.expect("measured");
    assert!(m.temperature_cell.is_some() && m.stress_xy.mean < 0.0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn snapshots_read_back_with_their_species_and_masses() {
    let dir = std::env::temp_dir().join(format!("gedmd-snap-species-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let text = format!(
        "{}\n[[species]]\ncount = 1900\n[[species]]\ncount = 100\ndiameter_ratio = 2.0\nmass = 4.0\n",
        granular_edmd::scenes::periodic::SYSTEM_I
    );
    let scene = granular_edmd::scenes::periodic::PeriodicScene::parse(
        &text,
        "mixture",
        &[
            "system.n_particles=2000".into(),
            "run.transient_collisions_per_particle=1".into(),
            "run.sampling_collisions_per_particle=2".into(),
            "measure.grid=10".into(),
            "measure.snapshots=2".into(),
            "measure.plots=false".into(),
        ],
    )
    .unwrap();
    let summary = granular_edmd::scenes::periodic::run(&scene, Some(&dir), &mut |_| {}).unwrap();
    let snaps = granular_edmd::io::snapshot::read(&dir).unwrap();
    assert_eq!(snaps.frames.len(), 2);
    assert_eq!(snaps.masses(), vec![1.0, 4.0]);
    let d: Vec<f64> = snaps.species.iter().map(|s| s.diameter).collect();
    assert_eq!(d, summary.diameters);
    for f in &snaps.frames {
        assert_eq!(f.iter().filter(|p| p.species == 1).count(), 100);
        // Species in id order: the first 1900 ids are species 0.
        assert!(f[..1900].iter().all(|p| p.species == 0));
    }
    std::fs::remove_dir_all(&dir).ok();
}
