//! Scenes: the bundled System I parses; every bad value is an error naming key, value and range.

use granular_edmd::prelude::*;
use granular_edmd::scenes::periodic::PeriodicScene;

fn bad(set: &str) -> String {
    match PeriodicScene::system_i(&[set.to_string()]) {
        Ok(_) => panic!("`{set}` was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn system_i_is_goldhirsch_tan() {
    let s = PeriodicScene::system_i(&[]).unwrap();
    assert_eq!(s.system.n_particles, 200_000);
    assert_eq!(s.system.area_fraction, 0.05);
    assert_eq!(s.system.box_size, [1.0, 1.0]);
    assert_eq!(s.collision.restitution, 0.6);
    assert_eq!(s.boundary.shear_velocity, 100.0);
    let (species, _) = s.species();
    // σ from N, ν and the box: ν = N π σ² / (4 Lx Ly).
    let sigma = (4.0 * 0.05 / (std::f64::consts::PI * 200_000.0)).sqrt();
    assert!((species[0].diameter - sigma).abs() < 1e-15);
    let file = PeriodicScene::load(std::path::Path::new("data/scenes/system_i.toml"), &[]).unwrap();
    assert_eq!(file, s);
}

#[test]
fn overrides_change_keys() {
    let s = PeriodicScene::system_i(&[
        "collision.restitution=0.9".into(),
        "system.box=[2.0, 1.0]".into(),
        "name=x".into(),
    ])
    .unwrap();
    assert_eq!(
        (s.collision.restitution, s.system.box_size, s.name.as_str()),
        (0.9, [2.0, 1.0], "x")
    );
}

#[test]
fn bad_values_name_the_key_the_value_and_the_range() {
    for (set, key, value) in [
        ("collision.restitution=1.5", "collision.restitution", "1.5"),
        (
            "collision.restitution=-0.1",
            "collision.restitution",
            "-0.1",
        ),
        ("collision.restitution=nan", "collision.restitution", "NaN"),
        ("system.area_fraction=0", "system.area_fraction", "0"),
        ("system.area_fraction=0.95", "system.area_fraction", "0.95"),
        ("system.area_fraction=inf", "system.area_fraction", "inf"),
        ("system.n_particles=1", "system.n_particles", "1"),
        ("system.box=[1.0, -1.0]", "system.box[1]", "-1"),
        ("initial.temperature=0", "initial.temperature", "0"),
        ("collision.tc=-1e-6", "collision.tc", "-0.000001"),
        (
            "run.sampling_collisions_per_particle=0",
            "run.sampling_collisions_per_particle",
            "0",
        ),
        ("run.sample_interval=1000", "run.sample_interval", "1000"),
        ("engine.cell_size=0.5", "engine.cell_size", "0.5"),
        ("run.max_wall_minutes=0", "run.max_wall_minutes", "0"),
        ("run.max_wall_minutes=-5", "run.max_wall_minutes", "-5"),
        ("run.max_wall_minutes=inf", "run.max_wall_minutes", "inf"),
        (
            "boundary.shear_velocity=nan",
            "boundary.shear_velocity",
            "NaN",
        ),
    ] {
        let msg = bad(set);
        assert!(
            msg.contains(key) && msg.contains(value),
            "`{set}` gave: {msg}"
        );
    }
}

#[test]
fn wrong_types_unknown_keys_and_broken_files_are_errors() {
    let msg = bad("collision.restitution=\"high\"");
    assert!(msg.contains("restitution"), "{msg}");
    let msg = bad("collision.restitutoin=0.5");
    assert!(msg.contains("restitutoin"), "{msg}");
    let msg = bad("boundary.kind=walls");
    assert!(
        msg.contains("walls") && msg.contains("lees_edwards"),
        "{msg}"
    );
    let msg = bad("system.n_particles=-5");
    assert!(msg.contains("n_particles"), "{msg}");
    let text = granular_edmd::scenes::periodic::SYSTEM_I;
    let cut = (0..=400)
        .rev()
        .find(|&i| text.is_char_boundary(i))
        .unwrap_or(0);
    let truncated = &text[..cut];
    let msg = PeriodicScene::parse(truncated, "cut.toml", &[])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("cut.toml"), "{msg}");
    let missing = PeriodicScene::load(std::path::Path::new("no/such/scene.toml"), &[]).unwrap_err();
    assert!(
        matches!(missing, Error::Io { .. }) && missing.to_string().contains("no/such/scene.toml")
    );
}

#[test]
fn a_box_too_small_for_three_diameters_is_an_error() {
    // Two disks at ν = 0.5 in a unit box have σ = 0.56: the box is under 3σ.
    let msg = PeriodicScene::system_i(&[
        "system.n_particles=2".into(),
        "system.area_fraction=0.5".into(),
    ])
    .unwrap_err()
    .to_string();
    assert!(
        msg.contains("system.box") && msg.contains("3 × the largest diameter"),
        "{msg}"
    );
    assert!(PeriodicScene::system_i(&["system.n_particles=20".into()]).is_ok());
}

#[test]
fn scene_names_that_would_leave_their_folder_are_refused_naming_the_key() {
    use granular_edmd::scenes::AnyScene;
    let long = "n".repeat(101);
    let names = [
        "\"../../escaped\"",
        "\"a/b\"",
        "\"/etc\"",
        "'a\\b'",
        "\"..\"",
        "\".\"",
        "\"x..y\"",
        "\"nul\\u0000byte\"",
        "\"line\\nbreak\"",
        "\"\"",
        &format!("\"{long}\""),
    ];
    let scenes = [
        ("periodic", granular_edmd::scenes::periodic::SYSTEM_I),
        ("couette", granular_edmd::scenes::couette::CASE_I),
        ("chute", granular_edmd::scenes::chute::scene::AZANZA),
    ];
    for (kind, text) in scenes {
        for name in names {
            let set = format!("name={name}");
            match AnyScene::parse(text, kind, std::slice::from_ref(&set)) {
                Ok(_) => panic!("{kind}: `{set}` was accepted"),
                Err(e) => {
                    let e = e.to_string();
                    assert!(e.starts_with("scene key `name`"), "{kind}: {e}");
                    assert!(e.contains("file-name component"), "{kind}: {e}");
                }
            }
        }
        // What a name may be: anything else, up to 100 bytes.
        for name in [
            "\"run-1_e=0.9 (long)\"",
            "\"ünïcode\"",
            &format!("\"{}\"", &long[1..]),
        ] {
            let set = format!("name={name}");
            AnyScene::parse(text, kind, &[set]).unwrap_or_else(|e| panic!("{kind}: {name}: {e}"));
        }
    }
}

#[test]
fn sweep_task_folders_from_values_with_separators_are_refused() {
    let spec = |value: &str| granular_edmd::runner::sweep::SweepSpec {
        scene_text: granular_edmd::scenes::periodic::SYSTEM_I.into(),
        source_name: "system_i".into(),
        overrides: vec![],
        params: vec![("name".into(), vec![value.into()])],
        seeds: None,
        task_index: None,
        task_count: None,
        jobs: 1,
        resume: false,
    };
    for value in ["\"a/b\"", "\"..\""] {
        let e = spec(value)
            .scenes::<PeriodicScene>()
            .unwrap_err()
            .to_string();
        assert!(e.contains("file-name component"), "{value}: {e}");
    }
}
