//! System I in steady state for the measuring examples: a warm-up of elastic, then inelastic collisions.

use granular_edmd::engine::calendar::Calendar;
use granular_edmd::prelude::*;
use granular_edmd::scenes::periodic::PeriodicScene;

/// System I with `n` disks (the scene's box and area fraction) after `warmup` × (5 elastic
/// and then 10 inelastic) collisions per particle, with the scene's engine options changed
/// by `tune` (rebasing and re-sorting, cell size, prefetching).
pub fn system_i<C: Calendar>(
    n: usize,
    warmup: f64,
    tune: impl FnOnce(&mut EngineOptions),
) -> Simulation<LeesEdwards, ConstantRestitution, C> {
    let scene = PeriodicScene::system_i(&[format!("system.n_particles={n}")]).unwrap();
    let (species, counts) = scene.species();
    let b = scene.lees_edwards();
    let particles =
        granular_edmd::model::init::particles(&b, &species, &counts, scene.initial.temperature, 1)
            .unwrap();
    let law = ConstantRestitution {
        e: scene.collision.restitution,
    };
    let mut options = EngineOptions {
        cell_size: scene.engine.cell_size,
        ..EngineOptions::default()
    };
    tune(&mut options);
    let mut sim: Simulation<_, _, C> =
        Simulation::with_calendar(b, law.elastic_variant(), &species, &particles, options).unwrap();
    let per = |c: f64| (c * warmup * n as f64 / 2.0) as u64;
    sim.run_collisions(per(5.0), &mut ()).unwrap();
    sim.set_law(law);
    sim.run_collisions(per(10.0), &mut ()).unwrap();
    sim
}
