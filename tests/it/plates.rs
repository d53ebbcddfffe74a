//! Sidewalls at random times in the engine: the contacts' rate, their spread over the disks, the limit of a constant Coulomb retardation, and checkpoints.

use crate::common;
use granular_edmd::engine::observer::{Observer, PlateRecord};
use granular_edmd::model::plates::PlateKicks;
use granular_edmd::prelude::*;

/// Counts each disk's plate contacts and adds up what the plates took.
#[derive(Default)]
struct Contacts {
    per_disk: Vec<u64>,
    impulse: [f64; 2],
    energy: f64,
}

impl Observer for Contacts {
    fn plate(&mut self, r: &PlateRecord) {
        self.per_disk[r.particle as usize] += 1;
        self.impulse[0] += r.impulse[0];
        self.impulse[1] += r.impulse[1];
        self.energy += r.energy_lost;
    }
}

/// `n` disks, one per row two diameters apart, all moving along x at unit speed: they never
/// meet (the kicks act along −v̂ and keep them on their rows), so that each disk's speed
/// is a record of its own plate contacts.
fn lanes(n: usize, kicks: PlateKicks) -> Simulation<Periodic, Elastic> {
    let species = [Species {
        diameter: 1.0,
        mass: 1.0,
    }];
    let particles: Vec<Particle> = (0..n)
        .map(|k| Particle {
            position: [1.0 + 7.0 * (k % 5) as f64, 1.0 + 2.0 * k as f64],
            velocity: [1.0, 0.0],
            species: 0,
        })
        .collect();
    let boundary = Periodic {
        size: [40.0, 2.0 * n as f64],
    };
    let mut sim = Simulation::new(
        boundary,
        Elastic,
        &species,
        &particles,
        EngineOptions::default(),
    )
    .unwrap();
    sim.set_plate_kicks(Some(kicks), 7).unwrap();
    sim
}

#[test]
fn contacts_come_at_rate_lambda_on_every_disk_alike() {
    // N λ t = 6000 contacts expected: Poisson, so within 4√6000 = 310. Spread over the disks
    // (a superposition of one stream per disk), each disk's count is Poisson with mean λ t = 30,
    // and Σ (k − λt)²/(λt) is χ² with N − 1 = 199 degrees of freedom: 199 ± 4√398.
    let (n, rate, t) = (200, 3.0, 10.0);
    let mut sim = lanes(
        n,
        PlateKicks {
            rate,
            retardation: 0.01,
        },
    );
    let mut seen = Contacts {
        per_disk: vec![0; n],
        ..Default::default()
    };
    sim.run_until(t, &mut seen).unwrap();
    let total: u64 = seen.per_disk.iter().sum();
    let expected = n as f64 * rate * t;
    assert_eq!(total, sim.counts().plate);
    assert_eq!(sim.counts().collision, 0);
    assert!(
        (total as f64 - expected).abs() < 4.0 * expected.sqrt(),
        "{total} contacts, {expected} expected"
    );
    let m = rate * t;
    let chi2: f64 = seen
        .per_disk
        .iter()
        .map(|&k| (k as f64 - m).powi(2) / m)
        .sum();
    let dof = (n - 1) as f64;
    assert!(
        (chi2 - dof).abs() < 4.0 * (2.0 * dof).sqrt(),
        "χ² = {chi2} for {dof} degrees of freedom"
    );
    // What the plates took is what the disks lost.
    let p: f64 = sim.particles().iter().map(|q| q.velocity[0]).sum();
    assert!(
        (p - (n as f64 + seen.impulse[0])).abs() < 1e-9,
        "{p} {seen:?}",
        seen = seen.impulse
    );
    let k: f64 = sim
        .particles()
        .iter()
        .map(|q| 0.5 * q.velocity[0].powi(2))
        .sum();
    assert!((k - (0.5 * n as f64 - seen.energy)).abs() < 1e-9);
}

#[test]
fn as_the_rate_grows_the_kicks_become_a_constant_coulomb_retardation() {
    // A disk kicked K times has lost K a_w/λ of its unit speed, K ~ Poisson(λ t): its speed's
    // mean is 1 − a_w t (the Coulomb retardation's), its variance a_w² t/λ → 0 as λ grows. At
    // each rate the disks' mean speed lies within 4 standard errors of 1 − a_w t, and their
    // sample variance within 4σ of a_w² t/λ (σ = √(2/(N−1)) of it, Poisson(λt ≥ 40) being
    // nearly normal): the spread about the constant retardation falls as λ^(−1/2).
    let (n, a, t) = (100, 0.05, 10.0);
    let mut spreads = Vec::new();
    for rate in [4.0, 40.0, 400.0] {
        let mut sim = lanes(
            n,
            PlateKicks {
                rate,
                retardation: a,
            },
        );
        sim.run_until(t, &mut ()).unwrap();
        let u: Vec<f64> = sim.particles_at(t).iter().map(|p| p.velocity[0]).collect();
        assert!(u.iter().all(|&u| u > 0.0), "a disk stopped");
        let mean = u.iter().sum::<f64>() / n as f64;
        let var = u.iter().map(|u| (u - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let expected = a * a * t / rate;
        assert!(
            (mean - (1.0 - a * t)).abs() < 4.0 * (expected / n as f64).sqrt(),
            "λ = {rate}: mean speed {mean}"
        );
        let ratio = var / expected;
        assert!(
            (ratio - 1.0).abs() < 4.0 * (2.0 / (n - 1) as f64).sqrt(),
            "λ = {rate}: variance {var}, {expected} expected"
        );
        spreads.push(var.sqrt());
    }
    assert!(spreads.windows(2).all(|w| w[1] < 0.5 * w[0]), "{spreads:?}");
}

#[test]
fn a_gas_with_plate_contacts_resumes_from_a_checkpoint_bit_for_bit() {
    // The stream's place is state: a simulation restored halfway draws the same contacts.
    // (Run by time: the plates slowly bring an unforced gas to rest.)
    let (b, species, particles) = common::gas(400, 0.2, 1.0, 5, |size| Periodic { size });
    let law = ConstantRestitution { e: 0.9 };
    let mut sim: Simulation<_, _> =
        Simulation::new(b, law, &species, &particles, EngineOptions::default()).unwrap();
    let kicks = PlateKicks {
        rate: 0.5,
        retardation: 0.01,
    };
    sim.set_plate_kicks(Some(kicks), 11).unwrap();
    sim.run_until(20.0, &mut ()).unwrap();
    let mut copy = Simulation::<Periodic, ConstantRestitution>::restore(&sim.checkpoint()).unwrap();
    let before = sim.counts().rebase;
    sim.run_until(40.0, &mut ()).unwrap();
    copy.run_until(40.0, &mut ()).unwrap();
    let c = sim.counts();
    assert!(c.plate > 5000 && c.rebase > before, "{c:?}");
    assert_eq!(sim.counts(), copy.counts());
    assert_eq!(
        format!("{:?}", sim.particles()),
        format!("{:?}", copy.particles())
    );
    // Bad settings are refused.
    for (rate, retardation) in [
        (0.0, 0.1),
        (f64::NAN, 0.1),
        (1.0, -0.1),
        (1.0, f64::INFINITY),
    ] {
        assert!(
            sim.set_plate_kicks(Some(PlateKicks { rate, retardation }), 1)
                .is_err()
        );
    }
}
