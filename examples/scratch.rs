use granular_edmd::prelude::*;
fn main() {
    let boundary = LeesEdwards { size: [20.0, 20.0], shear_velocity: 2.0 };
    let species = [Species { diameter: 1.0, mass: 1.0 }];
    let particles: Vec<Particle> = (0..50)
        .map(|i| Particle {
            position: [2.0 * (i % 10) as f64 + 1.0, 4.0 * (i / 10) as f64 + 1.0],
            velocity: [0.3 * ((i * 7 % 5) as f64 - 2.0), 0.2 * ((i * 3 % 5) as f64 - 2.0)],
            species: 0,
        })
        .collect();
    let mut sim: Simulation<_, _> = Simulation::new(boundary, ConstantRestitution { e: 0.9 }, &species, &particles, EngineOptions::default()).unwrap();
    let mut log = CollisionLog::default();
    for step in 0..100000 {
        let before = log.0.len();
        match sim.step(&mut log) {
            Ok(k) => { if let Err(e) = sim.audit(1e-9) { println!("step {step} after {k:?}: {e}"); break; } }
            Err(e) => { println!("{e}"); break; }
        }
        if log.0.len() > before { let c = log.0.last().unwrap(); if c.i==23||c.j==23 { println!("{step} {:?}", c); } }
    }
}
