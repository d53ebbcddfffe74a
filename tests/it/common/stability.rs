//! The stability suite's runner: one case, its invariants and its outcome.
#![allow(dead_code)]

use granular_edmd::prelude::*;
use std::time::Instant;

/// What one case measured.
#[derive(Clone, Debug)]
pub struct Record {
    pub name: String,
    pub outcome: String,
    pub collisions: u64,
    pub events_per_collision: f64,
    pub momentum_drift: f64,
    pub energy_drift: Option<f64>,
    pub min_gap: f64,
    pub collision_rate: f64,
    pub seconds: f64,
}

impl Record {
    pub fn ok(&self) -> bool {
        self.outcome == "ok"
    }

    pub fn row(&self) -> String {
        format!(
            "| {} | {} | {} | {:.2} | {:.1e} | {} | {:.1e} | {:.3e} | {:.1} |",
            self.name,
            self.outcome,
            self.collisions,
            self.events_per_collision,
            self.momentum_drift,
            self.energy_drift
                .map_or("—".to_string(), |e| format!("{e:.1e}")),
            self.min_gap,
            self.collision_rate,
            self.seconds
        )
    }
}

pub const HEADER: &str = "| case | outcome | collisions | events/collision | momentum drift | energy drift | smallest gap (σ) | collisions/particle/time | s |\n|---|---|---|---|---|---|---|---|---|";

fn momentum<B: Boundary, L: CollisionLaw>(sim: &Simulation<B, L>) -> [f64; 2] {
    sim.peculiar_velocities()
        .iter()
        .fold([0.0; 2], |p, (v, m)| [p[0] + m * v[0], p[1] + m * v[1]])
}

fn energy<B: Boundary, L: CollisionLaw>(sim: &Simulation<B, L>) -> f64 {
    sim.peculiar_velocities()
        .iter()
        .map(|(v, m)| 0.5 * m * (v[0] * v[0] + v[1] * v[1]))
        .sum()
}

/// Builds the particles and runs `collisions` collisions (or stops at an error).
#[allow(clippy::too_many_arguments)]
pub fn case<B: Boundary, L: CollisionLaw>(
    name: &str,
    boundary: B,
    law: L,
    species: &[Species],
    counts: &[usize],
    t0: f64,
    collisions: u64,
    options: EngineOptions,
) -> Record {
    let start = Instant::now();
    eprintln!("running: {name}");
    let mut rec = Record {
        name: name.into(),
        outcome: String::new(),
        collisions: 0,
        events_per_collision: f64::NAN,
        momentum_drift: f64::NAN,
        energy_drift: None,
        min_gap: f64::NAN,
        collision_rate: f64::NAN,
        seconds: 0.0,
    };
    let particles = match granular_edmd::model::init::particles(&boundary, species, counts, t0, 1) {
        Ok(p) => p,
        Err(e) => {
            rec.outcome = format!("error: {e}");
            return rec;
        }
    };
    let elastic = law.nominal() == 1.0 && !B::SHEARED;
    let mut sim: Simulation<B, L> =
        match Simulation::new(boundary, law, species, &particles, options) {
            Ok(s) => s,
            Err(e) => {
                rec.outcome = format!("error: {e}");
                return rec;
            }
        };
    let (p0, e0) = (momentum(&sim), energy(&sim));
    let scale = sim
        .peculiar_velocities()
        .iter()
        .map(|(v, m)| m * (v[0].abs() + v[1].abs()))
        .sum::<f64>();
    let result = sim.run_collisions(collisions, &mut ());
    rec.outcome = match result {
        Ok(()) => "ok".into(),
        Err(e @ Error::Collapse { .. }) => format!(
            "collapse error after {} collisions: {}",
            sim.counts().collision,
            short(&e.to_string())
        ),
        Err(e) => format!("error: {e}"),
    };
    let c = sim.counts();
    let p1 = momentum(&sim);
    rec.collisions = c.collision;
    rec.events_per_collision = (c.total() - c.collision) as f64 / c.collision.max(1) as f64;
    rec.momentum_drift = ((p1[0] - p0[0]).abs() + (p1[1] - p0[1]).abs()) / scale.max(1e-300);
    rec.energy_drift = elastic.then(|| (energy(&sim) - e0) / e0);
    rec.min_gap = sim.min_gap();
    rec.collision_rate = 2.0 * c.collision as f64 / (sim.len() as f64 * sim.time());
    rec.seconds = start.elapsed().as_secs_f64();
    eprintln!("{}", rec.row());
    rec
}

fn short(s: &str) -> String {
    s.split(". ").next().unwrap_or(s).chars().take(90).collect()
}

/// Equal disks of diameter 1 at area fraction `nu` in a box of aspect `aspect` (Lx/Ly).
pub fn box_for(n: usize, nu: f64, aspect: f64) -> [f64; 2] {
    let area = n as f64 * std::f64::consts::PI / (4.0 * nu);
    let ly = (area / aspect).sqrt();
    [aspect * ly, ly]
}

pub fn unit() -> Vec<Species> {
    vec![Species {
        diameter: 1.0,
        mass: 1.0,
    }]
}

fn opts(cell_size: f64) -> EngineOptions {
    EngineOptions {
        cell_size: Some(cell_size),
        ..EngineOptions::default()
    }
}

fn auto() -> EngineOptions {
    EngineOptions::default()
}

/// One law for restitution `e` with an optional TC duration.
fn with_law<B: Boundary>(
    name: &str,
    b: B,
    e: f64,
    tc: Option<f64>,
    counts: usize,
    collisions: u64,
) -> Record {
    let sp = unit();
    match tc {
        Some(tc) => case(
            name,
            b,
            TcModel { e, tc },
            &sp,
            &[counts],
            1.0,
            collisions,
            auto(),
        ),
        None if e == 1.0 => case(name, b, Elastic, &sp, &[counts], 1.0, collisions, auto()),
        None => case(
            name,
            b,
            ConstantRestitution { e },
            &sp,
            &[counts],
            1.0,
            collisions,
            auto(),
        ),
    }
}

/// The suite; `long` adds the cases that take minutes (10⁹ events, N = 2×10⁶).
pub fn suite(long: bool) -> Vec<Record> {
    let mut out = vec![];
    let n = 1000;
    let size = box_for(n, 0.1, 1.0);
    for e in [0.0, 0.05, 0.3, 0.6, 0.9, 0.99, 1.0] {
        for tc in [None, Some(1e-4)] {
            let tag = if tc.is_some() { "TC 1e-4" } else { "no TC" };
            out.push(with_law(
                &format!("periodic ν=0.1, e={e}, {tag}"),
                Periodic { size },
                e,
                tc,
                n,
                20_000,
            ));
            let le = LeesEdwards {
                size,
                shear_velocity: 10.0,
            };
            out.push(with_law(
                &format!("Lees–Edwards ν=0.1, e={e}, {tag}"),
                le,
                e,
                tc,
                n,
                20_000,
            ));
        }
    }
    let dense = box_for(n, 0.5, 1.0);
    for tc in [None, Some(1e-4)] {
        let tag = if tc.is_some() { "TC 1e-4" } else { "no TC" };
        out.push(with_law(
            &format!("dense sheared ν=0.5, e=0.6, {tag}"),
            LeesEdwards {
                size: dense,
                shear_velocity: 10.0,
            },
            0.6,
            tc,
            n,
            50_000,
        ));
    }
    for nu in [1e-3, 0.05, 0.3, 0.6, 0.8] {
        out.push(with_law(
            &format!("elastic periodic ν={nu}"),
            Periodic {
                size: box_for(n, nu, 1.0),
            },
            1.0,
            None,
            n,
            100_000,
        ));
    }
    for mach in [0.1, 10.0, 100.0, 1e4] {
        let le = LeesEdwards {
            size,
            shear_velocity: 2.0 * mach,
        };
        out.push(with_law(
            &format!("shear, edge Mach {mach} at start, e=0.9"),
            le,
            0.9,
            None,
            n,
            20_000,
        ));
    }
    let thin = [200.0, 3.2];
    out.push(with_law(
        "box 3.2 σ tall, Lees–Edwards, e=0.9",
        LeesEdwards {
            size: thin,
            shear_velocity: 1.0,
        },
        0.9,
        None,
        100,
        20_000,
    ));
    out.push(with_law(
        "box 3.2 σ tall, periodic, elastic",
        Periodic { size: thin },
        1.0,
        None,
        100,
        20_000,
    ));
    for k in [2usize, 3, 10] {
        let s = box_for(k, 0.05, 1.0);
        out.push(with_law(
            &format!("N={k}, periodic, elastic"),
            Periodic { size: s },
            1.0,
            None,
            k,
            10_000,
        ));
        out.push(with_law(
            &format!("N={k}, Lees–Edwards, e=0.9"),
            LeesEdwards {
                size: s,
                shear_velocity: 1.0,
            },
            0.9,
            None,
            k,
            10_000,
        ));
    }
    let species = vec![
        Species {
            diameter: 1.0,
            mass: 1.0,
        },
        Species {
            diameter: 10.0,
            mass: 100.0,
        },
    ];
    let area = (2000.0 + 100.0) * std::f64::consts::PI / 4.0 / 0.2;
    let side = area.sqrt();
    out.push(case(
        "intruder, size ratio 10, elastic periodic",
        Periodic { size: [side, side] },
        Elastic,
        &species,
        &[2000, 1],
        1.0,
        50_000,
        opts(1.0),
    ));
    out.push(case(
        "intruder, size ratio 10, sheared e=0.9",
        LeesEdwards {
            size: [side, side],
            shear_velocity: 5.0,
        },
        ConstantRestitution { e: 0.9 },
        &species,
        &[2000, 1],
        1.0,
        50_000,
        opts(1.0),
    ));
    let events = if long { 1_000_000_000 } else { 5_000_000 };
    out.push(long_run(events));
    if long {
        let big = box_for(2_000_000, 0.05, 1.0);
        out.push(with_law(
            "N=2×10⁶, Lees–Edwards ν=0.05, e=0.6",
            LeesEdwards {
                size: big,
                shear_velocity: big[1] * 0.05,
            },
            0.6,
            None,
            2_000_000,
            20_000_000,
        ));
    }
    out
}

/// A long sheared run counted in events: overlaps and the Lees–Edwards shift after many rebases.
pub fn long_run(events: u64) -> Record {
    let start = Instant::now();
    let size = box_for(2000, 0.1, 1.0);
    let b = LeesEdwards {
        size,
        shear_velocity: 10.0,
    };
    let sp = unit();
    let particles = granular_edmd::model::init::particles(&b, &sp, &[2000], 1.0, 1).unwrap();
    let mut sim: Simulation<_, _> =
        Simulation::new(b, ConstantRestitution { e: 0.9 }, &sp, &particles, auto()).unwrap();
    let p0 = momentum(&sim);
    let mut min_gap = f64::INFINITY;
    let mut done = 0u64;
    while done < events {
        let chunk = (events - done).min(10_000_000);
        for _ in 0..chunk {
            sim.step(&mut ()).unwrap();
        }
        done += chunk;
        min_gap = min_gap.min(sim.min_gap());
    }
    let c = sim.counts();
    let p1 = momentum(&sim);
    // Δ(t) kept folded against U t computed afresh (whose own round-off is ~ulp(U t)).
    let reference = (10.0 * sim.time()).rem_euclid(size[0]);
    let d = (sim.shift() - reference).abs();
    let shift_error = d.min(size[0] - d) / size[0];
    let scale = 2000.0
        * sim
            .peculiar_velocities()
            .iter()
            .map(|(v, _)| v[0].abs() + v[1].abs())
            .sum::<f64>()
        / 2000.0;
    Record {
        name: format!(
            "long run: {events:.1e} events, Lees–Edwards, e=0.9, N=2000 (shift error {shift_error:.1e} Lx, {} rebases)",
            c.rebase
        ),
        outcome: if min_gap > -1e-9 && shift_error < 1e-9 {
            "ok".into()
        } else {
            "FAILED".into()
        },
        collisions: c.collision,
        events_per_collision: (c.total() - c.collision) as f64 / c.collision.max(1) as f64,
        momentum_drift: ((p1[0] - p0[0]).abs() + (p1[1] - p0[1]).abs()) / scale,
        energy_drift: None,
        min_gap,
        collision_rate: 2.0 * c.collision as f64 / (2000.0 * sim.time()),
        seconds: start.elapsed().as_secs_f64(),
    }
}
