//! Lees–Edwards shear: conservation of peculiar momentum, the scheduling invariant with cells
//! of exactly one diameter, and results that do not depend on the cell scheme.

use crate::common;
use granular_edmd::measure::stats::block_average;
use granular_edmd::prelude::*;

fn sheared(n: usize, nu: f64, u: f64, seed: u64) -> (LeesEdwards, Vec<Species>, Vec<Particle>) {
    common::gas(n, nu, 1.0, seed, |size| LeesEdwards {
        size,
        shear_velocity: u,
    })
}

#[test]
fn peculiar_momentum_is_conserved_under_shear() {
    let (b, species, particles) = sheared(2000, 0.1, 20.0, 1);
    let mut sim: Simulation<_, _> = Simulation::new(
        b,
        ConstantRestitution { e: 0.7 },
        &species,
        &particles,
        EngineOptions::default(),
    )
    .unwrap();
    let p0 = common::momentum(&sim);
    sim.run_collisions(100_000, &mut ()).unwrap();
    let p1 = common::momentum(&sim);
    // Scale: N × typical peculiar speed; round-off accumulates as a random walk.
    let scale = 2000.0 * common::temperature(&sim).sqrt();
    for a in 0..2 {
        assert!(
            (p1[a] - p0[a]).abs() < 1e-10 * scale,
            "component {a}: {} -> {}",
            p0[a],
            p1[a]
        );
    }
}

#[test]
fn every_touching_pair_is_scheduled_with_cells_of_one_diameter() {
    // Lx/σ is an integer here, so cells are exactly σ wide; strong shear makes many slides.
    let n = 300;
    let side = 40.0;
    let b = LeesEdwards {
        size: [side, side],
        shear_velocity: 40.0,
    };
    let species = vec![Species {
        diameter: 1.0,
        mass: 1.0,
    }];
    let particles = granular_edmd::model::init::particles(&b, &species, &[n], 1.0, 9).unwrap();
    let options = EngineOptions {
        cell_size: Some(1.0),
        ..EngineOptions::default()
    };
    let mut sim: Simulation<_, _> = Simulation::new(
        b,
        ConstantRestitution { e: 0.8 },
        &species,
        &particles,
        options,
    )
    .unwrap();
    assert_eq!(sim.grid_shape(), (40, 40));
    let mut slides = 0;
    for step in 0..60_000 {
        if sim.step(&mut ()).unwrap() == EventKind::RowSlide {
            slides += 1;
        }
        if step % 50 == 0 {
            sim.audit(1e-9)
                .unwrap_or_else(|e| panic!("step {step}: {e}"));
        }
    }
    assert!(slides > 1000, "only {slides} slides");
}

/// One sheared run: temperature samples after a transient.
fn temperatures(options: EngineOptions, seed: u64) -> Vec<f64> {
    let (b, species, particles) = sheared(1000, 0.1, 10.0, seed);
    let mut sim: Simulation<_, _> = Simulation::new(
        b,
        ConstantRestitution { e: 0.8 },
        &species,
        &particles,
        options,
    )
    .unwrap();
    sim.run_collisions(20_000, &mut ()).unwrap();
    (0..400)
        .map(|_| {
            sim.run_collisions(500, &mut ()).unwrap();
            common::temperature(&sim)
        })
        .collect()
}

#[test]
fn results_do_not_depend_on_cell_size_or_particle_order() {
    let schemes = [
        EngineOptions {
            cell_size: Some(1.0),
            reorder: false,
            ..EngineOptions::default()
        },
        EngineOptions {
            cell_size: Some(3.0),
            reorder: true,
            ..EngineOptions::default()
        },
        EngineOptions {
            cell_size: Some(6.0),
            reorder: true,
            ..EngineOptions::default()
        },
    ];
    // Early on the trajectories are the same collision by collision.
    let logs: Vec<Vec<(u32, u32, f64)>> = schemes
        .iter()
        .map(|&o| {
            let (b, species, particles) = sheared(1000, 0.1, 10.0, 4);
            let mut sim: Simulation<_, _> =
                Simulation::new(b, ConstantRestitution { e: 0.8 }, &species, &particles, o)
                    .unwrap();
            let mut log = CollisionLog::default();
            sim.run_collisions(2_000, &mut log).unwrap();
            log.0
                .iter()
                .map(|c| (c.i.min(c.j), c.i.max(c.j), c.time))
                .collect()
        })
        .collect();
    for log in &logs[1..] {
        for (k, (a, b)) in logs[0].iter().zip(log).enumerate() {
            assert_eq!((a.0, a.1), (b.0, b.1), "collision {k}");
            assert!(
                (a.2 - b.2).abs() < 1e-9 * a.2.max(1.0),
                "collision {k}: {} vs {}",
                a.2,
                b.2
            );
        }
    }
    // Later they decorrelate (chaos), but the statistics agree within error bars.
    let est: Vec<_> = schemes
        .iter()
        .map(|&o| block_average(&temperatures(o, 7)))
        .collect();
    for e in &est[1..] {
        let diff = e.mean - est[0].mean;
        let se = (e.stderr.powi(2) + est[0].stderr.powi(2)).sqrt();
        assert!(
            diff.abs() < 3.0 * se,
            "T {} ± {} vs {} ± {}",
            e.mean,
            e.stderr,
            est[0].mean,
            est[0].stderr
        );
    }
}
