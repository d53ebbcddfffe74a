//! The stall watchdog: runs whose simulated time stops while events go on end with
//! `Error::Stall` naming where; no bundled scene comes near its threshold.

use granular_edmd::engine::stall::STALL_RATIO;
use granular_edmd::error::Error;
use granular_edmd::scenes::couette::{self, CouetteScene};
use granular_edmd::scenes::periodic::PeriodicScene;

#[test]
fn sticky_pairs_under_the_tc_model_stall_with_an_error() {
    // e = 0 leaves pairs touching at zero normal speed; the TC model cannot help, and the
    // clock stops at one instant while collisions go on (issue 15's second plot case).
    let scene = PeriodicScene::system_i(&[
        "system.n_particles=2000".into(),
        "collision.restitution=0".into(),
        "collision.tc=1e-3".into(),
        // When the first pair sticks depends on the run's last bits; with the 32-byte flight
        // state it sticks at t = 0.0853, just before the default run's last collision, and
        // the watchdog needs two stalled windows (2 × 20 N events) to conclude.
        "run.sampling_collisions_per_particle=100".into(),
    ])
    .unwrap();
    match granular_edmd::scenes::periodic::run(&scene, None, &mut |_| {}) {
        Err(e @ Error::Stall { .. }) => {
            let text = e.to_string();
            assert!(text.contains("most active particles ["), "{text}");
            assert!(
                text.contains("TC model") && text.contains("`collision.tc`"),
                "{text}"
            );
        }
        other => panic!("expected a stall, got {other:?}"),
    }
}

#[test]
fn an_absorbing_wall_stall_names_the_wall() {
    // Babic's case I at e = 0.3 with absorbing walls: the Zeno sequence sits at a wall.
    let scene = CouetteScene::parse(
        couette::CASE_I,
        "case I",
        &[
            "channel.restitution=0.3".into(),
            "channel.wall_restitution=0".into(),
        ],
    )
    .unwrap();
    let height = granular_edmd::model::boundary::Boundary::size(&scene.boundary())[1];
    match couette::run(&scene, None, &mut |_| {}) {
        Err(e @ Error::Stall { .. }) => {
            let text = e.to_string();
            // Which wall the Zeno sequence starts at depends on the run's last bits; the
            // message must name the one at the height it reports.
            let y: f64 = text
                .split("(x, y) = (")
                .nth(1)
                .and_then(|rest| rest.split(')').next())
                .and_then(|xy| xy.split(", ").nth(1))
                .and_then(|y| y.parse().ok())
                .unwrap_or_else(|| panic!("no place in {text}"));
            let wall = if y < 0.5 * height { "bottom" } else { "top" };
            assert!(text.contains(&format!("at the {wall} wall")), "{text}");
            assert!(text.contains("`channel.wall_restitution`"), "{text}");
            assert!(!text.contains("collision."), "{text}");
        }
        other => panic!("expected a stall, got {:?}", other.map(|o| o.summary)),
    }
}

/// The smallest progress ratio a healthy run may show: a hundred times the threshold.
const MARGIN: f64 = 100.0 * STALL_RATIO;

#[test]
fn bundled_scenes_stay_far_from_the_threshold() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let mut judged = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let budget = "engine.max_events=1000000".to_string();
        use granular_edmd::scenes::Kind;
        let kind = Kind::of(&text);
        let slowest = if kind == Kind::Chute {
            let scene =
                granular_edmd::scenes::chute::ChuteScene::parse(&text, "bundled", &[budget])
                    .unwrap();
            granular_edmd::scenes::chute::run(&scene, None, &mut |_| {})
                .unwrap()
                .summary
                .run
                .slowest_progress
        } else if kind == Kind::Couette {
            let scene = CouetteScene::parse(&text, "bundled", &[budget]).unwrap();
            couette::run(&scene, None, &mut |_| {})
                .unwrap()
                .summary
                .run
                .slowest_progress
        } else {
            // System I at a tenth of its size, so that the budget (10⁶ events, halved from
            // 2×10⁶ in 2026-12 for CI's time: every scene is still judged) spans two windows.
            let scene = PeriodicScene::parse(
                &text,
                "bundled",
                &[budget, "system.n_particles=20000".into()],
            )
            .unwrap();
            granular_edmd::scenes::periodic::run(&scene, None, &mut |_| {})
                .unwrap()
                .run
                .slowest_progress
        };
        assert!(
            slowest > MARGIN,
            "{}: slowest progress {slowest:e}",
            path.display()
        );
        judged += slowest.is_finite() as usize;
    }
    assert!(judged >= 10, "only {judged} scenes had a judged window");
}
