//! The stability suite (fast cases; `cargo run --release --features examples --example stability -- --long` runs
//! the long ones): every case either runs with its invariants intact or stops with the
//! error it should, never a panic, a hang or an overlap; runs are deterministic and restart
//! bit-identically from a checkpoint.

use crate::common::{self, stability};
use granular_edmd::prelude::*;

#[test]
fn every_case_holds_or_fails_loudly() {
    let records = stability::suite(false);
    eprintln!("{}", stability::HEADER);
    for r in &records {
        eprintln!("{}", r.row());
    }
    for r in &records {
        let protected = r.name.contains("TC") && !r.name.contains("no TC");
        let may_collapse = !protected
            && !r.name.contains("elastic")
            && !r.name.contains("e=1,")
            && !r.name.contains("e=1 ");
        if r.ok() {
            assert!(r.min_gap > -1e-9, "{}: overlap {}", r.name, r.min_gap);
            assert!(
                r.momentum_drift < 1e-10,
                "{}: momentum drift {}",
                r.name,
                r.momentum_drift
            );
            if let Some(e) = r.energy_drift {
                assert!(e.abs() < 1e-10, "{}: energy drift {e}", r.name);
            }
        } else {
            assert!(
                may_collapse && r.outcome.starts_with("collapse error"),
                "{}: {}",
                r.name,
                r.outcome
            );
        }
    }
}

fn sheared_gas(seed: u64) -> Simulation<LeesEdwards, ConstantRestitution> {
    let (b, species, particles) = common::gas(1000, 0.1, 1.0, seed, |size| LeesEdwards {
        size,
        shear_velocity: 10.0,
    });
    Simulation::new(
        b,
        ConstantRestitution { e: 0.8 },
        &species,
        &particles,
        EngineOptions::default(),
    )
    .unwrap()
}

fn bits(sim: &Simulation<LeesEdwards, ConstantRestitution>) -> Vec<u64> {
    sim.particles()
        .iter()
        .flat_map(|p| {
            [p.position[0], p.position[1], p.velocity[0], p.velocity[1]].map(f64::to_bits)
        })
        .collect()
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let (mut a, mut b) = (sheared_gas(4), sheared_gas(4));
    a.run_collisions(50_000, &mut ()).unwrap();
    b.run_collisions(50_000, &mut ()).unwrap();
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    let mut c = sheared_gas(5);
    c.run_collisions(50_000, &mut ()).unwrap();
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn a_restart_from_a_checkpoint_continues_bit_identically() {
    let mut whole = sheared_gas(6);
    let mut first = sheared_gas(6);
    // Stop in the middle of a rebase interval, with stale plans and pending slides.
    first.run_collisions(23_457, &mut ()).unwrap();
    let bytes = first.checkpoint();
    drop(first);
    let mut resumed = Simulation::<LeesEdwards, ConstantRestitution>::restore(&bytes).unwrap();
    resumed.run_collisions(40_000, &mut ()).unwrap();
    whole.run_collisions(63_457, &mut ()).unwrap();
    assert_eq!(bits(&whole), bits(&resumed));
    assert_eq!(whole.counts(), resumed.counts());
    // Corrupt or foreign bytes are errors, not panics.
    assert!(
        Simulation::<LeesEdwards, ConstantRestitution>::restore(&bytes[..bytes.len() / 2]).is_err()
    );
    assert!(Simulation::<LeesEdwards, ConstantRestitution>::restore(b"nonsense").is_err());
}

/// Boxes under eight cells a side try every image; the audit finds every touching pair
/// scheduled there too (periodic and Lees–Edwards, 2 to 10 disks).
#[test]
fn small_boxes_pass_the_audit() {
    for k in [2usize, 3, 10] {
        let size = stability::box_for(k, 0.05, 1.0);
        let sp = stability::unit();
        let b = LeesEdwards {
            size,
            shear_velocity: 1.0,
        };
        let p = granular_edmd::model::init::particles(&b, &sp, &[k], 1.0, 2).unwrap();
        let mut le: Simulation<_, _> = Simulation::new(
            b,
            ConstantRestitution { e: 0.9 },
            &sp,
            &p,
            EngineOptions::default(),
        )
        .unwrap();
        let mut pe: Simulation<_, _> = Simulation::new(
            Periodic { size },
            Elastic,
            &sp,
            &p,
            EngineOptions::default(),
        )
        .unwrap();
        for step in 0..20_000 {
            le.step(&mut ()).unwrap();
            pe.step(&mut ()).unwrap();
            le.audit(1e-9)
                .unwrap_or_else(|e| panic!("N={k} Lees–Edwards step {step}: {e}"));
            pe.audit(1e-9)
                .unwrap_or_else(|e| panic!("N={k} periodic step {step}: {e}"));
        }
    }
}
