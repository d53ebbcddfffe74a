//! Fingerprints of the engine's event sequence, so that refactoring the engine can prove it
//! changed nothing: the first 10⁵ events of three scenes hashed bit for bit.

use super::observer::{CollisionRecord, Observer};
use crate::model::wall::WallRecord;

/// FNV-1a over 64-bit words: fixed across platforms and Rust versions (std's hasher is not).
#[derive(Clone, Copy, Debug)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn f(&mut self, x: f64) {
        self.word(x.to_bits());
    }
}

/// Hashes every collision and wall contact an engine reports.
struct Recorder(Fnv);

impl Observer for Recorder {
    fn collision(&mut self, r: &CollisionRecord) {
        let h = &mut self.0;
        h.f(r.time);
        h.word(u64::from(r.i) << 32 | u64::from(r.j));
        for x in r
            .position_i
            .iter()
            .chain(&r.contact)
            .chain(r.velocities_before.iter().flatten())
        {
            h.f(*x);
        }
        h.f(r.impulse.magnitude);
        h.f(r.impulse.restitution);
    }
    fn wall(&mut self, r: &WallRecord) {
        let h = &mut self.0;
        h.f(r.time);
        h.word(u64::from(r.particle) << 8 | u64::from(r.wall));
        h.word(r.bump.map_or(u64::MAX, u64::from));
        for x in r.position.iter().chain(&r.impulse) {
            h.f(*x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::calendar::{
        AnyCalendar, Calendar, CalendarKind, CalendarQueue, TournamentTree,
    };
    use crate::engine::{EngineOptions, Simulation};
    use crate::model::law::{CollisionLaw, ConstantRestitution};
    use crate::scenes::couette::CouetteScene;

    const EVENTS: usize = 100_000;

    /// The hash of the first [`EVENTS`] events: kinds, times, and every collision and wall
    /// record (and the final particle state).
    fn digest<B: crate::model::boundary::Boundary, L: CollisionLaw, C: Calendar>(
        mut sim: Simulation<B, L, C>,
    ) -> u64 {
        let mut rec = Recorder(Fnv::new());
        for _ in 0..EVENTS {
            let kind = sim.step(&mut rec).unwrap();
            rec.0.word(kind as u64);
            rec.0.f(sim.time());
        }
        for p in sim.particles() {
            for x in p.position.iter().chain(&p.velocity) {
                rec.0.f(*x);
            }
        }
        rec.0.0
    }

    fn couette<C: Calendar>(path: &str) -> u64 {
        let text =
            std::fs::read_to_string(format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let scene = CouetteScene::parse(&text, path, &[]).unwrap();
        let walls = scene.boundary();
        let (species, _) = scene.species();
        let particles = crate::scenes::couette::scene::initial_particles(&scene, &walls).unwrap();
        let law = ConstantRestitution {
            e: scene.channel.restitution,
        };
        digest(
            Simulation::<_, _, C>::with_calendar(
                walls,
                law,
                &species,
                &particles,
                EngineOptions::default(),
            )
            .unwrap(),
        )
    }

    /// Recorded with the code as of this test's commit; a change to the engine that alters
    /// any of them must say why (an equivalent order of simultaneous events, say) and let the
    /// reference and audit tests decide.
    ///
    /// Re-recorded once (2026-12-17, particles sorted by cell at construction): the two
    /// disks of a colliding pair predict the same time bit for bit, the calendar runs the
    /// lower slot first, and the sort renumbers slots, so some collisions are reported as
    /// (j, i) instead of (i, j) — their position, contact vector and velocities then come in
    /// the other order. A fingerprint of each collision's time, unordered pair and impulse,
    /// each wall contact's time and disk, every event's kind and time and the final state
    /// was the same before and after in all three scenes (System I 0x5620_6abc_bb63_3c16,
    /// channel 0xb262_9652_02e6_bbb5, intruder 0xa83b_8e49_f91a_fe0c).
    ///
    /// Re-recorded (2026-12-20, the 32-byte flight state): a disk's position is now
    /// `r₀ + v t` from its flight's anchor at the clock's zero instead of `r + v (t − t_i)`
    /// from its last event, so times, positions and impulses differ in their last bits, and
    /// the differences grow as collisions amplify them. Dumped side by side from the old and
    /// new engines, System I's collisions (unordered pairs) were the same for the first
    /// 247 723 (1.2 per disk); their times differed by at most 1.5×10⁻¹⁰
    /// (relative) over the 72 107 collisions of the first 4×10⁵ events, and 3.4×10⁻⁸ just
    /// before the first difference.
    const SYSTEM_I: u64 = 0x8ceb_0363_b064_dd36;
    const CHANNEL: u64 = 0x9ab4_25fb_57d2_a988;
    const INTRUDER: u64 = 0xa976_6c22_f110_bdbe;

    fn system_i<C: Calendar>()
    -> Simulation<crate::model::boundary::LeesEdwards, ConstantRestitution, C> {
        let scene = crate::scenes::periodic::PeriodicScene::system_i(&[]).unwrap();
        let (species, counts) = scene.species();
        let b = scene.lees_edwards();
        let particles = crate::model::init::particles(
            &b,
            &species,
            &counts,
            scene.initial.temperature,
            scene.initial.seed,
        )
        .unwrap();
        let law = ConstantRestitution {
            e: scene.collision.restitution,
        };
        let options = EngineOptions {
            cell_size: scene.engine.cell_size,
            reorder: scene.engine.reorder,
            ..EngineOptions::default()
        };
        Simulation::with_calendar(b, law, &species, &particles, options).unwrap()
    }

    fn digests<C: Calendar>() -> [u64; 3] {
        [
            digest(system_i::<C>()),
            couette::<C>("data/scenes/babic_case_i.toml"),
            couette::<C>("data/scenes/intruder_phi2.toml"),
        ]
    }

    /// A flat sheared box of three cell rows and 41 columns, where every image is a candidate
    /// (fewer than 8 rows) and each row slide re-predicts every pair across its interface.
    /// Recorded 2026-12-24, before those slides gathered each row's disks once instead of
    /// walking every pair of cells.
    const FLAT_SHEARED: u64 = 0x5c2f_fcbc_78fd_4653;

    #[test]
    fn a_flat_sheared_box_gives_the_same_sequence() {
        let b = crate::model::boundary::LeesEdwards {
            size: [120.0, 5.0],
            shear_velocity: 4.0,
        };
        let species = [crate::model::particle::Species {
            diameter: 1.0,
            mass: 1.0,
        }];
        let particles = crate::model::init::particles(&b, &species, &[40], 1.0, 7).unwrap();
        let sim: Simulation<_, _> = Simulation::new(
            b,
            ConstantRestitution { e: 0.9 },
            &species,
            &particles,
            EngineOptions::default(),
        )
        .unwrap();
        // Fewer than 8 rows: every image is a candidate.
        assert!(sim.grid_shape().1 < 8, "{:?}", sim.grid_shape());
        let mut probe = sim.clone();
        for _ in 0..EVENTS {
            probe.step(&mut ()).unwrap();
        }
        // The path under test must be taken: 409 slides in this deterministic run.
        let slides = probe.counts().row_slide;
        assert!(slides > 100, "{slides} row slides");
        let got = digest(sim);
        println!("digest {got:#018x}");
        assert_eq!(got, FLAT_SHEARED);
    }

    #[test]
    fn the_event_sequences_are_unchanged() {
        let got = digests::<TournamentTree>();
        println!("digests {got:#018x?}");
        assert_eq!(got, [SYSTEM_I, CHANNEL, INTRUDER]);
    }

    /// Both fast calendars break ties by slot: the event sequence does not depend on which
    /// one runs.
    #[test]
    fn the_calendar_queue_gives_the_same_sequences() {
        assert_eq!(digests::<CalendarQueue>(), [SYSTEM_I, CHANNEL, INTRUDER]);
    }

    /// The drivers' calendar, chosen at run time and switched in after the engine was built
    /// with the default kind, gives the same sequence whatever its kind.
    #[test]
    fn a_calendar_chosen_at_run_time_gives_the_same_sequence() {
        for kind in [
            CalendarKind::Tournament,
            CalendarKind::Heap,
            CalendarKind::CalendarQueue,
        ] {
            let mut sim = system_i::<AnyCalendar>();
            sim.use_calendar(|slots| AnyCalendar::new(kind, slots));
            assert_eq!(sim.calendar().kind(), kind);
            assert_eq!(digest(sim), SYSTEM_I, "{kind:?}");
        }
    }
}
