//! Rough disks in the engine: elastic perfectly rough collisions keep translational plus
//! rotational energy to round-off over 10⁶ collisions of a mixture (spins follow their disks
//! through the engine's re-sorting); an elastic rough gas reaches equipartition
//! `T_rot = T_tr`; a smooth rule stores nothing and changes no event; spins survive a
//! checkpoint bit for bit.

use granular_edmd::model::spin::Roughness;
use granular_edmd::prelude::*;

/// A binary mixture of 2000 disks at area fraction 0.2 (diameters 1 and 1.4, masses 1 and 2)
/// in a periodic box, melted elastically.
fn mixture(seed: u64) -> Simulation<Periodic, ConstantRestitution> {
    let species = [
        Species {
            diameter: 1.0,
            mass: 1.0,
        },
        Species {
            diameter: 1.4,
            mass: 2.0,
        },
    ];
    let counts = [1200, 800];
    let area: f64 = species
        .iter()
        .zip(counts)
        .map(|(s, k)| k as f64 * std::f64::consts::PI * s.diameter * s.diameter / 4.0)
        .sum();
    let side = (area / 0.2).sqrt();
    let b = Periodic { size: [side, side] };
    let gas = Gas {
        species: &species,
        counts: &counts,
        temperature: 1.0,
        seed,
    };
    let particles = gas.place(&b).unwrap();
    let law = ConstantRestitution { e: 1.0 };
    Simulation::new(b, law, &species, &particles, EngineOptions::default()).unwrap()
}

fn translational_energy<B: Boundary, L: CollisionLaw>(sim: &Simulation<B, L>) -> f64 {
    let masses = [1.0, 2.0];
    sim.particles()
        .iter()
        .map(|p| 0.5 * masses[p.species as usize] * (p.velocity[0].powi(2) + p.velocity[1].powi(2)))
        .sum()
}

const ROUGH: Roughness = Roughness {
    tangential_restitution: 1.0,
    friction: None,
};

#[test]
fn elastic_perfectly_rough_disks_keep_their_energy_over_a_million_collisions() {
    let mut sim = mixture(1);
    let spins: Vec<f64> = (0..2000)
        .map(|i| ((i * 37 % 101) as f64 - 50.0) / 25.0)
        .collect();
    sim.set_roughness(ROUGH, &[0.5, 0.3], Some(&spins)).unwrap();
    assert_eq!(sim.spins().unwrap(), spins);
    let e0 = translational_energy(&sim) + sim.rotational_energy();
    sim.run_collisions(1_000_000, &mut ()).unwrap();
    let e1 = translational_energy(&sim) + sim.rotational_energy();
    eprintln!("energy {e0} → {e1}, relative {:.1e}", (e1 - e0) / e0);
    assert!(((e1 - e0) / e0).abs() < 1e-9, "{e0} → {e1}");
    // Energy moved between the two: the rule acted.
    assert!(sim.rotational_energy() > 0.0);
}

#[test]
fn an_elastic_rough_gas_reaches_equipartition() {
    // Spins start at rest: T_rot rises to T_tr, both to 2/3 of the start (one rotational
    // degree of freedom per two translational ones), then fluctuate about equality.
    let (mut ratios, n) = (vec![], 2000.0);
    for seed in 0..12 {
        let mut sim = mixture(10 + seed);
        sim.set_roughness(ROUGH, &[0.5, 0.3], None).unwrap();
        sim.run_collisions(40_000, &mut ()).unwrap();
        for _ in 0..20 {
            sim.run_collisions(4_000, &mut ()).unwrap();
            let t_tr = translational_energy(&sim) / n;
            ratios.push(sim.rotational_temperature().unwrap() / t_tr);
        }
    }
    let m = ratios.iter().sum::<f64>() / ratios.len() as f64;
    // Per sample, T_rot/T_tr of 2000 disks fluctuates by ~4%; samples 2 collisions per
    // particle apart are close to independent, so the mean of 240 is good to ~0.3%.
    let sd =
        (ratios.iter().map(|r| (r - m).powi(2)).sum::<f64>() / (ratios.len() - 1) as f64).sqrt();
    let se = sd / (ratios.len() as f64).sqrt();
    eprintln!("T_rot/T_tr = {m:.4} ± {se:.4} (sample sd {sd:.4})");
    assert!((m - 1.0).abs() < 4.0 * se, "T_rot/T_tr = {m} ± {se}");
}

#[test]
fn a_smooth_rule_stores_no_spin_and_changes_no_event() {
    let mut plain = mixture(3);
    let mut smooth = mixture(3);
    for rule in [
        Roughness::SMOOTH,
        Roughness {
            tangential_restitution: 0.5,
            friction: Some(0.0),
        },
    ] {
        smooth.set_roughness(rule, &[0.5, 0.5], None).unwrap();
        assert!(smooth.spins().is_none() && smooth.rotational_temperature().is_none());
    }
    plain.run_collisions(50_000, &mut ()).unwrap();
    smooth.run_collisions(50_000, &mut ()).unwrap();
    assert_eq!(plain.checkpoint(), smooth.checkpoint());
}

#[test]
fn spins_survive_a_checkpoint_bit_for_bit() {
    let mut a = mixture(4);
    let coulomb = Roughness {
        tangential_restitution: 0.6,
        friction: Some(0.3),
    };
    a.set_roughness(coulomb, &[0.5, 0.4], None).unwrap();
    a.run_collisions(30_000, &mut ()).unwrap();
    let mut b: Simulation<Periodic, ConstantRestitution> =
        Simulation::restore(&a.checkpoint()).unwrap();
    a.run_collisions(30_000, &mut ()).unwrap();
    b.run_collisions(30_000, &mut ()).unwrap();
    assert_eq!(a.spins(), b.spins());
    assert_eq!(a.checkpoint(), b.checkpoint());
    // Bad settings are errors.
    assert!(a.set_roughness(coulomb, &[0.5], None).is_err());
    assert!(a.set_roughness(coulomb, &[0.5, 1.5], None).is_err());
    let bad = Roughness {
        tangential_restitution: 1.5,
        friction: None,
    };
    assert!(a.set_roughness(bad, &[0.5, 0.5], None).is_err());
}
