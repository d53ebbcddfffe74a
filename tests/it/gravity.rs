//! Gravity in the engine: bouncing on a floor, parabolic flights, first contacts with bumps.

use granular_edmd::model::init;
use granular_edmd::prelude::*;

const UNIT: [Species; 1] = [Species {
    diameter: 1.0,
    mass: 1.0,
}];

fn one_disk(base: Wall, gravity: [f64; 2], r: [f64; 2], v: [f64; 2]) -> Simulation<Chute, Elastic> {
    let b = Chute {
        size: [12.0, 12.0],
        base,
        gravity,
    };
    let p = [Particle {
        position: r,
        velocity: v,
        species: 0,
    }];
    // Cells of one diameter, so that flights cross many.
    let options = EngineOptions {
        cell_size: Some(1.0),
        ..EngineOptions::default()
    };
    Simulation::new(b, Elastic, &UNIT, &p, options).unwrap()
}

fn energy(p: &Particle, g: [f64; 2]) -> f64 {
    let v = p.velocity;
    0.5 * (v[0] * v[0] + v[1] * v[1]) - g[1] * p.position[1]
}

#[test]
fn a_disk_on_an_elastic_floor_keeps_its_energy_over_a_million_bounces() {
    // Vertical gravity: E = ½ v² + g y is conserved exactly by the flights and by elastic
    // reflections; each event rounds at the 1e-16 level, so a million bounces (and the
    // crossings between them) may drift by at most ~1e-10 even if every rounding added up.
    let g = [0.0, -1.0];
    let mut sim = one_disk(Wall::flat(1.0), g, [3.3, 4.0], [0.37, 0.0]);
    let e0 = energy(&sim.particles()[0], g);
    while sim.counts().wall < 1_000_000 {
        sim.step(&mut ()).unwrap();
    }
    let p = sim.particles()[0];
    let drift = (energy(&p, g) - e0) / e0;
    assert!(drift.abs() < 1e-10, "relative energy drift {drift:e}");
    // It bounces to the same height: the flight time between bounces is 2 v_y / g with
    // v_y = √(2 g (4 − ½)).
    let period = 2.0 * (2.0 * 3.5f64).sqrt();
    let expected = 1_000_000.0 * period;
    assert!(
        (sim.time() - expected).abs() < 1.5 * period,
        "{} vs {expected}",
        sim.time()
    );
}

#[test]
fn a_free_flight_follows_the_closed_form_parabola_across_cells() {
    let g = [0.4, -1.3];
    // Thrown above the grid's top (12): apex 2 + 6²/2.6 ≈ 15.8.
    let (r0, v0) = ([1.0, 2.0], [2.5, 6.0]);
    let mut sim = one_disk(Wall::flat(1.0), g, r0, v0);
    let lx = 12.0;
    // Time to fall back to y = ½ (the floor contact): 2 + 6t − 0.65 t² = 0.5.
    let t_floor = (6.0 + (36.0f64 + 4.0 * 0.65 * 1.5).sqrt()) / (2.0 * 0.65);
    let mut t = 0.0;
    let mut crossings = 0;
    while t < 0.98 * t_floor {
        t += 0.0173;
        sim.run_until(t, &mut ()).unwrap();
        let p = sim.particles_at(t)[0];
        let x = (r0[0] + v0[0] * t + 0.5 * g[0] * t * t).rem_euclid(lx);
        let y = r0[1] + v0[1] * t + 0.5 * g[1] * t * t;
        let (vx, vy) = (v0[0] + g[0] * t, v0[1] + g[1] * t);
        assert!((p.position[0] - x).abs() < 1e-12, "x at {t}");
        assert!((p.position[1] - y).abs() < 1e-12, "y at {t}");
        assert!((p.velocity[0] - vx).abs() < 1e-12 && (p.velocity[1] - vy).abs() < 1e-12);
        crossings = sim.counts().cell_crossing;
    }
    assert!(crossings > 10, "the flight crossed cells ({crossings})");
    assert_eq!(sim.counts().wall, 0);
    sim.run_until(t_floor + 1e-6, &mut ()).unwrap();
    assert_eq!(
        sim.counts().wall,
        1,
        "the floor is hit at the predicted time"
    );
}

#[test]
fn disks_thrown_far_above_the_grid_come_back_and_are_never_missed() {
    // A grid of height 6: every disk flies far above it (apex ~ 30) and lands in the top row.
    let b = Chute::inclined([16.0, 6.0], Wall::bumpy(1.0, 1.0, 0.0), 0.2, 1.0);
    let mut p = init::particles(&b, &UNIT, &[20], 1.0, 3).unwrap();
    for q in &mut p {
        q.velocity[1] += 7.0;
    }
    let mut sim: Simulation<_, _> =
        Simulation::new(b, Elastic, &UNIT, &p, EngineOptions::default()).unwrap();
    let mut highest: f64 = 0.0;
    for k in 0..60_000u64 {
        sim.step(&mut ()).unwrap();
        if k % 101 == 0 {
            highest = sim
                .particles()
                .iter()
                .map(|q| q.position[1])
                .fold(highest, f64::max);
            if let Err(e) = sim.audit(1e-9) {
                panic!("after {k} events: {e}");
            }
        }
    }
    assert!(highest > 20.0, "disks flew high ({highest})");
    assert!(sim.counts().collision > 100 && sim.counts().wall > 100);
}

/// `n` disks at temperature 1 in chute `b`, restitution 0.9 under the TC model (as chute
/// scenes run).
fn inelastic(b: Chute, n: usize, seed: u64) -> Simulation<Chute, TcModel> {
    let p = init::particles(&b, &UNIT, &[n], 1.0, seed).unwrap();
    let law = TcModel { e: 0.9, tc: 1e-4 };
    Simulation::new(b, law, &UNIT, &p, EngineOptions::default()).unwrap()
}

/// Brute-force audit (every pair, every bump, every image) at intervals over a long run.
fn audit_run<L: CollisionLaw>(sim: &mut Simulation<Chute, L>, events: u64) {
    for k in 0..events {
        sim.step(&mut ()).unwrap();
        if k % 499 == 0
            && let Err(e) = sim.audit(1e-9)
        {
            panic!("after {k} events: {e}");
        }
    }
}

#[test]
fn every_bump_contact_under_gravity_is_a_first_contact() {
    // Small chutes over long runs: touching bumps, gapped bumps whose backing plane is
    // reachable (gap 1.3 > σ), bumps larger and smaller than the disks; steep and shallow
    // angles; inelastic with the TC model, as the chute scenes run.
    let mut gapped = Wall::bumpy(0.8, 0.7, 0.0);
    gapped.bumps.as_mut().unwrap().gap = 1.3;
    let cases = [
        (Wall::bumpy(0.9, 1.0, 0.0), 0.4, 0.3, 60),
        (gapped, 0.2, 0.15, 40),
        (Wall::bumpy(0.7, 2.0, 0.0), 0.7, 0.4, 70),
        (Wall::bumpy(1.0, 0.5, 0.0), 0.35, 0.2, 30),
    ];
    for (k, (base, angle, nu, n)) in cases.into_iter().enumerate() {
        let lx = 20.0;
        let h = n as f64 / (nu * lx) * std::f64::consts::FRAC_PI_4 + 3.0;
        let b = Chute::inclined([lx, h], base, angle, 1.0);
        let mut sim = inelastic(b, n, 5 + k as u64);
        audit_run(&mut sim, 120_000);
        let c = sim.counts();
        assert!(c.wall > 500, "case {k}: the base was hit ({c:?})");
    }
}

#[test]
fn a_restored_chute_continues_bit_identically() {
    let b = Chute::inclined([20.0, 10.0], Wall::bumpy(0.9, 1.0, 0.0), 0.3, 1.0);
    let mut sim = inelastic(b, 90, 9);
    let steps = |sim: &mut Simulation<Chute, TcModel>, n: usize| {
        for _ in 0..n {
            sim.step(&mut ()).unwrap();
        }
    };
    steps(&mut sim, 50_000);
    let bytes = sim.checkpoint();
    let mut copy: Simulation<Chute, TcModel> = Simulation::restore(&bytes).unwrap();
    steps(&mut sim, 100_000);
    steps(&mut copy, 100_000);
    assert_eq!(sim.particles(), copy.particles());
    assert_eq!(sim.counts(), copy.counts());
    assert!(sim.counts().rebase > 0 && sim.counts().wall > 0);
}

#[test]
fn gravity_pointing_away_from_the_base_is_refused() {
    let b = Chute {
        size: [12.0, 12.0],
        base: Wall::flat(1.0),
        gravity: [0.3, 0.2],
    };
    let p = [Particle {
        position: [2.0, 2.0],
        velocity: [0.0; 2],
        species: 0,
    }];
    let err = Simulation::<_, _>::new(b, Elastic, &UNIT, &p, EngineOptions::default())
        .err()
        .unwrap();
    assert!(err.to_string().contains("gravity"), "{err}");
}
