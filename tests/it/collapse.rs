//! Inelastic collapse: without protection the run stops with an error that names the
//! particles and suggests the TC model; with the TC model the same run goes on.

use crate::common;
use granular_edmd::prelude::*;

fn dense_cooling_gas() -> (Periodic, Vec<Species>, Vec<Particle>) {
    common::gas(400, 0.5, 1.0, 2, |size| Periodic { size })
}

#[test]
fn unprotected_collapse_is_a_clear_error() {
    let (b, species, particles) = dense_cooling_gas();
    let mut sim: Simulation<_, _> = Simulation::new(
        b,
        ConstantRestitution { e: 0.1 },
        &species,
        &particles,
        EngineOptions::default(),
    )
    .unwrap();
    let start = std::time::Instant::now();
    let err = sim.run_collisions(10_000_000, &mut ()).unwrap_err();
    assert!(
        start.elapsed().as_secs_f64() < 20.0,
        "collapse took {:?} to detect",
        start.elapsed()
    );
    let Error::Collapse {
        particles,
        collisions,
        ..
    } = &err
    else {
        panic!("expected a collapse, got {err}")
    };
    assert!(particles.len() >= 2 && *collisions >= 64);
    let text = err.to_string();
    // The engine names quantities; the scene layer adds its keys.
    assert!(
        text.contains("TC model") && text.contains("particles") && !text.contains('`'),
        "{text}"
    );
}

#[test]
fn the_tc_model_prevents_the_collapse() {
    let (b, species, particles) = dense_cooling_gas();
    let law = TcModel { e: 0.1, tc: 1e-5 };
    let mut sim: Simulation<_, _> =
        Simulation::new(b, law, &species, &particles, EngineOptions::default()).unwrap();
    // 50 collisions per particle: far past the point where the unprotected gas collapses.
    sim.run_collisions(10_000, &mut ()).unwrap();
    assert!(sim.audit(1e-9).is_ok());
    let t = common::temperature(&sim);
    assert!(t.is_finite() && t > 0.0);
}

/// A law that tracks collision times, set after one that did not, starts with no history: no
/// collision before the switch counts as recent. With `tc` far longer than the run, a
/// history kept from an earlier TC phase would make the first collision after the switch
/// elastic; a fresh one makes it inelastic, and a collision of a disk that has collided since
/// the switch elastic again.
#[test]
fn a_law_that_tracks_what_the_one_before_did_not_starts_with_no_history() {
    use granular_edmd::model::law::AnyLaw;
    let (b, species, particles) = dense_cooling_gas();
    let tc = |tc| AnyLaw::Tc(TcModel { e: 0.5, tc });
    let mut sim: Simulation<_, AnyLaw> =
        Simulation::new(b, tc(1e-5), &species, &particles, EngineOptions::default()).unwrap();
    // 10 collisions per particle: every disk has a last collision time.
    sim.run_collisions(2_000, &mut ()).unwrap();
    sim.set_law(AnyLaw::Elastic(Elastic));
    sim.run_collisions(100, &mut ()).unwrap();
    sim.set_law(tc(1e30));
    let mut log = CollisionLog::default();
    sim.run_collisions(400, &mut log).unwrap();
    let first = &log.0[0];
    assert_eq!(first.impulse.restitution, 0.5);
    let mut seen = std::collections::HashSet::new();
    for r in &log.0 {
        let recent = seen.contains(&r.i) || seen.contains(&r.j);
        let expected = if recent { 1.0 } else { 0.5 };
        assert_eq!(r.impulse.restitution, expected, "collision {r:?}");
        seen.extend([r.i, r.j]);
    }
}
