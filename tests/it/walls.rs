//! Walls: the contact rule, confinement, speed programs, energy with elastic walls at rest.

use granular_edmd::model::init;
use granular_edmd::prelude::*;

#[derive(Default)]
struct WallLog(Vec<WallRecord>);

impl Observer for WallLog {
    fn wall(&mut self, r: &WallRecord) {
        self.0.push(*r);
    }
}

const UNIT: [Species; 1] = [Species {
    diameter: 1.0,
    mass: 1.0,
}];

fn channel(
    walls: [Wall; 2],
    size: [f64; 2],
    n: usize,
    t0: f64,
    seed: u64,
) -> (Walls, Vec<Particle>) {
    let b = Walls { size, walls };
    let p = init::particles(&b, &UNIT, &[n], t0, seed).unwrap();
    (b, p)
}

fn one_disk(walls: [Wall; 2], r: [f64; 2], v: [f64; 2]) -> Simulation<Walls, ConstantRestitution> {
    let b = Walls {
        size: [12.0, 12.0],
        walls,
    };
    let p = [Particle {
        position: r,
        velocity: v,
        species: 0,
    }];
    Simulation::new(
        b,
        ConstantRestitution { e: 1.0 },
        &UNIT,
        &p,
        EngineOptions::default(),
    )
    .unwrap()
}

/// Runs to the first wall contact and returns it.
fn first_contact<L: CollisionLaw>(sim: &mut Simulation<Walls, L>) -> WallRecord {
    let mut log = WallLog::default();
    for _ in 0..100_000 {
        sim.step(&mut log).unwrap();
        if let Some(r) = log.0.first() {
            return *r;
        }
    }
    panic!("no wall contact");
}

#[test]
fn a_moving_flat_wall_keeps_the_tangential_velocity_and_scales_the_normal_one() {
    let e = 0.7;
    let mut bottom = Wall::flat(e);
    bottom.speed = WallSpeed::Constant { speed: 2.5 };
    let mut sim = one_disk([bottom, Wall::flat(1.0)], [3.0, 4.0], [0.3, -1.2]);
    let r = first_contact(&mut sim);
    assert_eq!((r.wall, r.bump), (0, None));
    // Contact when the centre is one radius above the wall, at t = (4 − 0.5)/1.2.
    assert!((r.time - 3.5 / 1.2).abs() < 1e-12);
    let v = [
        r.velocity_before[0] + r.impulse[0],
        r.velocity_before[1] + r.impulse[1],
    ];
    assert_eq!(
        v[0], 0.3,
        "a smooth wall exerts no tangential force, whatever its speed"
    );
    assert!((v[1] - e * 1.2).abs() < 1e-12);
    let lost = 0.5 * (1.0 - e * e) * 1.2 * 1.2;
    assert!((r.energy_lost - lost).abs() < 1e-12);
}

#[test]
fn a_moving_bump_conserves_the_tangential_relative_velocity_and_loses_the_normal_energy() {
    let (e, u) = (0.6, 1.7);
    let bottom = Wall::bumpy(e, 1.0, u);
    let mut sim = one_disk([bottom, Wall::flat(1.0)], [3.3, 4.0], [0.2, -1.0]);
    let r = first_contact(&mut sim);
    let b = r.bump.expect("bumpy wall");
    // Geometry at contact: centre distance = 1 (radius 0.5 + bump radius 0.5).
    let n = [-2.0 * r.to_contact[0], -2.0 * r.to_contact[1]];
    assert!(((n[0] * n[0] + n[1] * n[1]).sqrt() - 1.0).abs() < 1e-12);
    let bump_x = u * r.time + b as f64;
    let dx = r.position[0] - bump_x;
    let dx = dx - 12.0 * (dx / 12.0).round();
    assert!((dx - n[0]).abs() < 1e-9 && (r.position[1] - n[1]).abs() < 1e-9);
    let g0 = [r.velocity_before[0] - u, r.velocity_before[1]];
    let g1 = [g0[0] + r.impulse[0], g0[1] + r.impulse[1]];
    let (t, dot) = ([-n[1], n[0]], |a: [f64; 2], b: [f64; 2]| {
        a[0] * b[0] + a[1] * b[1]
    });
    assert!(
        (dot(g1, t) - dot(g0, t)).abs() < 1e-12,
        "tangential relative velocity kept"
    );
    assert!(
        (dot(g1, n) + e * dot(g0, n)).abs() < 1e-12,
        "normal one reversed × e_w"
    );
    let lost = 0.5 * (1.0 - e * e) * dot(g0, n).powi(2);
    assert!((r.energy_lost - lost).abs() < 1e-12);
    assert!(r.energy_lost > 0.0);
}

/// Brute-force audit (every pair, every bump, every image) at intervals over a long run.
fn audit_run<L: CollisionLaw>(mut sim: Simulation<Walls, L>, events: u64) -> Simulation<Walls, L> {
    let mut log = WallLog::default();
    for k in 0..events {
        sim.step(&mut log).unwrap();
        if k % 997 == 0
            && let Err(e) = sim.audit(1e-9)
        {
            panic!("after {k} events: {e}");
        }
    }
    let c = sim.counts();
    assert!(c.wall > 200, "walls were hit ({c:?})");
    // Every wall event is a real contact (no event wasted on a receding disk).
    assert_eq!(log.0.len() as u64, c.wall, "{c:?}");
    sim
}

#[test]
fn no_disk_crosses_a_wall_or_a_bump() {
    // Touching bumps moving opposite ways, gapped bumps (their backing plane is reachable
    // only through gaps wider than a disk: here 1.2 > 1), a rough flat wall, a step and a
    // harmonic program; dense and dilute; cells of one diameter and automatic.
    let mut gapped = Wall::bumpy(0.8, 0.8, -1.0);
    gapped.bumps.as_mut().unwrap().gap = 1.2;
    let mut rough = Wall::flat(0.9);
    rough.tangential = 0.5;
    rough.speed = WallSpeed::Step {
        before: 0.0,
        after: 2.0,
        at: 3.0,
    };
    let mut harmonic = Wall::bumpy(0.9, 1.0, 0.0);
    harmonic.speed = WallSpeed::Harmonic {
        amplitude: 3.0,
        omega: 0.5,
        interval: 0.05,
    };
    // A fast wall with rare updates (rows at rest): only the re-checks along the bumps
    // keep its contacts right.
    let mut fast = Wall::bumpy(0.9, 1.0, 0.0);
    fast.speed = WallSpeed::Harmonic {
        amplitude: 20.0,
        omega: 0.05,
        interval: 10.0,
    };
    let cases = [
        ([Wall::flat(0.9), fast], 0.2, None),
        (
            [Wall::bumpy(0.9, 1.0, -1.0), Wall::bumpy(0.9, 1.0, 1.0)],
            0.5,
            None,
        ),
        ([gapped, rough], 0.3, Some(1.0)),
        ([harmonic, Wall::bumpy(1.0, 1.25, 0.5)], 0.6, None),
        ([Wall::flat(1.0), gapped], 0.05, Some(1.0)),
    ];
    for (k, (walls, nu, cell)) in cases.into_iter().enumerate() {
        let size = [20.0, 14.0];
        let n = (nu * size[0] * (size[1] - 3.0) / std::f64::consts::FRAC_PI_4) as usize;
        let (b, p) = channel(walls, size, n, 1.0, 7 + k as u64);
        let options = EngineOptions {
            cell_size: cell,
            ..EngineOptions::default()
        };
        let sim: Simulation<_, _> =
            Simulation::new(b, ConstantRestitution { e: 0.9 }, &UNIT, &p, options).unwrap();
        audit_run(sim, 150_000);
    }
}

#[test]
fn elastic_walls_at_rest_keep_an_elastic_gas_energy_constant() {
    for walls in [
        [Wall::flat(1.0), Wall::flat(1.0)],
        [Wall::bumpy(1.0, 1.0, 0.0), Wall::bumpy(1.0, 0.5, 0.0)],
    ] {
        let (b, p) = channel(walls, [30.0, 30.0], 300, 1.0, 3);
        let mut sim = Simulation::new(b, Elastic, &UNIT, &p, EngineOptions::default()).unwrap();
        let energy = |s: &Simulation<Walls, Elastic>| {
            s.particles()
                .iter()
                .map(|p| 0.5 * (p.velocity[0].powi(2) + p.velocity[1].powi(2)))
                .sum::<f64>()
        };
        let e0 = energy(&sim);
        sim.run_collisions(300_000, &mut ()).unwrap();
        let drift = (energy(&sim) / e0 - 1.0).abs();
        assert!(drift < 1e-11, "relative energy drift {drift:e}");
        assert!(sim.counts().wall > 10_000);
        sim.audit(1e-9).unwrap();
    }
}

#[test]
fn a_step_in_wall_speed_takes_effect_exactly_at_its_time() {
    let at = 2.375;
    let mut top = Wall::bumpy(1.0, 1.0, 0.0);
    top.speed = WallSpeed::Step {
        before: 0.5,
        after: 2.0,
        at,
    };
    let (b, p) = channel([Wall::bumpy(1.0, 1.0, 0.0), top], [20.0, 12.0], 60, 1.0, 5);
    let mut sim: Simulation<_, _> = Simulation::new(
        b,
        ConstantRestitution { e: 0.9 },
        &UNIT,
        &p,
        EngineOptions::default(),
    )
    .unwrap();
    loop {
        let before = sim.time();
        let kind = sim.step(&mut ()).unwrap();
        if kind == EventKind::WallUpdate {
            assert_eq!(sim.time(), at, "the step fires at its time");
            assert!(before <= at);
            assert_eq!(sim.wall_speeds(), [0.0, 2.0]);
            break;
        }
        assert!(sim.time() <= at);
        assert_eq!(sim.wall_speeds(), [0.0, 0.5]);
    }
    sim.run_collisions(20_000, &mut ()).unwrap();
    let x = sim.wall_displacements()[1];
    let exact = 0.5 * at + 2.0 * (sim.time() - at);
    let folded = (x - exact) - 20.0 * ((x - exact) / 20.0).round();
    assert!(folded.abs() < 1e-9, "displacement {x} vs {exact} (mod Lx)");
    assert_eq!(sim.counts().wall_update, 1);
    sim.audit(1e-9).unwrap();
}

/// Exact first contact of a free disk with a harmonically moving row of touching bumps of
/// unit pitch (bump radius 0.5, disk radius 0.5): bisection on the distance to the nearest
/// bump. Returns (time, velocity after).
fn exact_harmonic_contact(
    r0: [f64; 2],
    v: [f64; 2],
    a: f64,
    omega: f64,
    e: f64,
) -> (f64, [f64; 2]) {
    let gap = |t: f64| {
        let (x, y) = (r0[0] + v[0] * t, r0[1] + v[1] * t);
        let xr = x - a * (omega * t).sin() / omega;
        let dx = xr - xr.round();
        (dx * dx + y * y).sqrt() - 1.0
    };
    let (mut lo, mut hi) = (0.0, 0.0);
    while gap(hi) > 0.0 {
        lo = hi;
        hi += 1e-4;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if gap(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let t = hi;
    let (x, y) = (r0[0] + v[0] * t, r0[1] + v[1] * t);
    let xr = x - a * (omega * t).sin() / omega;
    let n = [xr - xr.round(), y];
    let len = (n[0] * n[0] + n[1] * n[1]).sqrt();
    let n = [n[0] / len, n[1] / len];
    let u = a * (omega * t).cos();
    let g = [v[0] - u, v[1]];
    let gn = g[0] * n[0] + g[1] * n[1];
    (
        t,
        [v[0] - (1.0 + e) * gn * n[0], v[1] - (1.0 + e) * gn * n[1]],
    )
}

#[test]
fn harmonic_walls_converge_as_the_update_interval_shrinks() {
    let (a, omega, e) = (1.5, 2.0, 0.8);
    let (r0, v) = ([3.27, 3.2], [0.15, -1.0]);
    let (t_exact, v_exact) = exact_harmonic_contact(r0, v, a, omega, e);
    let mut errors = Vec::new();
    for k in 0..5 {
        let interval = 0.2 / 2f64.powi(k);
        let mut bottom = Wall::bumpy(e, 1.0, 0.0);
        bottom.speed = WallSpeed::Harmonic {
            amplitude: a,
            omega,
            interval,
        };
        let mut sim = one_disk([bottom, Wall::flat(1.0)], r0, v);
        let r = first_contact(&mut sim);
        let v1 = [v[0] + r.impulse[0], v[1] + r.impulse[1]];
        let dv = ((v1[0] - v_exact[0]).powi(2) + (v1[1] - v_exact[1]).powi(2)).sqrt();
        errors.push(((r.time - t_exact).abs(), dv));
    }
    // Displacement is exact at the nodes and the contact uses the exact speed: both errors
    // are O(δ²). Within one interval the error's phase varies, so check the O(δ²) envelope
    // (displacement error ≤ AΩδ²/8, divided by the approach speed for the time; the speed
    // error at a time error dt is AΩ·dt) rather than a ratio between successive intervals.
    for (k, &(dt, dv)) in errors.iter().enumerate() {
        let delta = 0.2 / 2f64.powi(k as i32);
        let dx = a * omega * delta * delta / 8.0;
        assert!(
            dt <= 2.0 * dx / v[1].abs(),
            "contact time errors {errors:?}"
        );
        assert!(
            dv <= (1.0 + e) * (2.0 * dx + a * omega * dt) * 2.0,
            "velocity errors {errors:?}"
        );
    }
    assert!(errors[4].0 < 1e-4 && errors[4].1 < 1e-3, "{errors:?}");
}

#[test]
fn bad_walls_are_clear_errors() {
    let mut bad = Wall::bumpy(0.9, 1.0, 0.0);
    bad.bumps.as_mut().unwrap().gap = 0.3; // 20 / 1.3 is not a whole number of pitches
    let mut nan = Wall::flat(0.9);
    nan.speed = WallSpeed::Constant { speed: f64::NAN };
    for walls in [
        [bad, Wall::flat(1.0)],
        [Wall::flat(1.2), Wall::flat(1.0)],
        [nan, Wall::flat(1.0)],
    ] {
        let b = Walls {
            size: [20.0, 10.0],
            walls,
        };
        let p = [Particle {
            position: [5.0, 5.0],
            velocity: [0.0, 0.0],
            species: 0,
        }];
        let err = Simulation::<_, _>::new(b, Elastic, &UNIT, &p, EngineOptions::default())
            .expect_err("invalid wall accepted");
        assert!(err.to_string().contains("boundary."), "{err}");
    }
    // A disk inside a wall.
    let b = Walls {
        size: [20.0, 10.0],
        walls: [Wall::bumpy(1.0, 1.0, 0.0), Wall::flat(1.0)],
    };
    let p = [Particle {
        position: [5.0, 0.7],
        velocity: [0.0, 0.0],
        species: 0,
    }];
    let err = Simulation::<_, _>::new(b, Elastic, &UNIT, &p, EngineOptions::default()).err();
    assert!(
        err.unwrap()
            .to_string()
            .contains("overlaps the bottom wall")
    );
}

#[test]
fn a_big_intruder_stays_out_of_the_cells_and_is_never_missed() {
    // One disk of diameter 4 among unit disks: cells stay sized for the unit disks and the
    // intruder tests every particle; the brute-force audit (every pair, every bump) holds.
    let species = [
        Species {
            diameter: 1.0,
            mass: 1.0,
        },
        Species {
            diameter: 4.0,
            mass: 16.0,
        },
    ];
    let walls = Walls {
        size: [30.0, 16.0],
        walls: [Wall::bumpy(0.9, 1.0, -1.0), Wall::bumpy(0.9, 1.0, 1.0)],
    };
    let le = LeesEdwards {
        size: [30.0, 30.0],
        shear_velocity: 3.0,
    };
    let opts = EngineOptions {
        cell_size: Some(1.0),
        ..EngineOptions::default()
    };
    let p = init::particles(&walls, &species, &[120, 1], 1.0, 9).unwrap();
    let mut sim: Simulation<_, _> =
        Simulation::new(walls, ConstantRestitution { e: 0.9 }, &species, &p, opts).unwrap();
    assert_eq!(sim.grid_shape(), (30, 16), "cells of one small diameter");
    audit_steps(&mut sim);
    let p = init::particles(&le, &species, &[200, 1], 1.0, 9).unwrap();
    let mut sim: Simulation<_, _> =
        Simulation::new(le, ConstantRestitution { e: 0.9 }, &species, &p, opts).unwrap();
    assert_eq!(sim.grid_shape(), (30, 30));
    audit_steps(&mut sim);
}

fn audit_steps<B: Boundary>(sim: &mut Simulation<B, ConstantRestitution>) {
    for k in 0..120_000u64 {
        sim.step(&mut ()).unwrap();
        if k % 997 == 0
            && let Err(e) = sim.audit(1e-9)
        {
            panic!("after {k} events: {e}");
        }
    }
}

#[test]
fn a_restored_channel_continues_bit_identically() {
    let mut top = Wall::bumpy(0.9, 1.0, 0.0);
    top.speed = WallSpeed::Harmonic {
        amplitude: 2.0,
        omega: 0.3,
        interval: 0.1,
    };
    let (b, p) = channel(
        [Wall::bumpy(0.8, 1.0, -1.0), top],
        [20.0, 12.0],
        80,
        1.0,
        11,
    );
    let mut sim: Simulation<_, _> = Simulation::new(
        b,
        TcModel { e: 0.7, tc: 1e-3 },
        &UNIT,
        &p,
        EngineOptions::default(),
    )
    .unwrap();
    sim.run_collisions(20_000, &mut ()).unwrap();
    let bytes = sim.checkpoint();
    let mut copy: Simulation<Walls, TcModel> = Simulation::restore(&bytes).unwrap();
    sim.run_collisions(50_000, &mut ()).unwrap();
    copy.run_collisions(50_000, &mut ()).unwrap();
    assert_eq!(sim.particles(), copy.particles());
    assert_eq!(sim.counts(), copy.counts());
    assert_eq!(sim.wall_displacements(), copy.wall_displacements());
    assert!(sim.counts().wall_update > 0);
}
