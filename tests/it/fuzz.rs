//! Property tests (bounded, in the suite): the scene parser and the NPY reader never panic,
//! whatever they are given, and bad values are errors that name their key.

use granular_edmd::scene::{SYSTEM_I, Scene};
use proptest::prelude::*;

/// Every numeric key of the bundled scene.
const KEYS: [&str; 12] = [
    "system.n_particles",
    "system.area_fraction",
    "boundary.shear_velocity",
    "collision.restitution",
    "collision.tc",
    "collision.g_min",
    "initial.temperature",
    "run.elastic_collisions_per_particle",
    "run.transient_collisions_per_particle",
    "run.sampling_collisions_per_particle",
    "run.sample_interval",
    "engine.cell_size",
];

#[test]
fn every_key_rejects_wrong_types_and_absurd_values_by_name() {
    for key in KEYS
        .iter()
        .chain(&["measure.grid", "measure.snapshots", "initial.seed"])
    {
        for value in [
            "\"text\"", "-1", "0", "nan", "inf", "-inf", "1e300", "[1, 2]", "true",
        ] {
            match Scene::system_i(&[format!("{key}={value}")]) {
                Ok(s) => assert!(s.validate().is_ok()),
                Err(e) => {
                    let msg = e.to_string();
                    let leaf = key.rsplit('.').next().unwrap();
                    assert!(
                        msg.contains(leaf),
                        "`{key}={value}` gave an error that does not name the key: {msg}"
                    );
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn scene_parser_never_panics_on_any_text(text in ".{0,400}") {
        let _ = Scene::parse(&text, "fuzz", &[]);
    }

    #[test]
    fn scene_parser_never_panics_on_mutated_scenes(cut in 0usize..SYSTEM_I.len(), insert in ".{0,20}") {
        let mut text = SYSTEM_I[..SYSTEM_I.floor_char_boundary(cut)].to_string();
        text.push_str(&insert);
        text.push_str(&SYSTEM_I[SYSTEM_I.floor_char_boundary(cut)..]);
        let _ = Scene::parse(&text, "fuzz", &[]);
    }

    #[test]
    fn any_key_value_override_is_handled(key in prop::sample::select(KEYS.to_vec()), value in prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:e}")),
        any::<i64>().prop_map(|v| v.to_string()),
        ".{0,12}",
    ]) {
        if let Ok(scene) = Scene::system_i(&[format!("{key}={value}")]) {
            prop_assert!(scene.validate().is_ok());
        }
    }

    #[test]
    fn npy_reader_never_panics_on_bytes(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let _ = granular_edmd::npy::parse_f64(&bytes, "fuzz");
        let _ = granular_edmd::npy::parse_u32(&bytes, "fuzz");
    }

    #[test]
    fn npy_reader_never_panics_on_mutated_files(pos in 0usize..200, byte in any::<u8>(), cut in 0usize..240) {
        let mut bytes = npy_bytes();
        let p = pos % bytes.len();
        bytes[p] = byte;
        bytes.truncate(cut.max(1).min(bytes.len()));
        let _ = granular_edmd::npy::parse_f64(&bytes, "fuzz");
        let _ = granular_edmd::npy::parse_u32(&bytes, "fuzz");
    }
}

/// A valid (3, 2) float64 NPY file.
fn npy_bytes() -> Vec<u8> {
    let dir = std::env::temp_dir().join(format!("gedmd-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("a.npy");
    granular_edmd::npy::write_f64(&p, &[3, 2], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
    std::fs::read(&p).unwrap()
}
