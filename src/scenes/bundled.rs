//! The scenes bundled with the crate (`data/scenes/*.toml`), by name, built into the library so that every program linking it (the Python package among them) has them.

use super::chute::scene::{AZANZA, DRAKE, STEADY};
use super::couette::CASE_I;
use super::periodic::SYSTEM_I;

/// Every bundled scene: its name (the file's stem) and its TOML text.
pub const BUNDLED: [(&str, &str); 19] = [
    ("system_i", SYSTEM_I),
    ("babic_case_i", CASE_I),
    (
        "babic_case_ii",
        include_str!("../../data/scenes/babic_case_ii.toml"),
    ),
    (
        "babic_case_iii",
        include_str!("../../data/scenes/babic_case_iii.toml"),
    ),
    (
        "babic_case_iv",
        include_str!("../../data/scenes/babic_case_iv.toml"),
    ),
    ("babic_a1", include_str!("../../data/scenes/babic_a1.toml")),
    ("babic_a2", include_str!("../../data/scenes/babic_a2.toml")),
    ("babic_a3", include_str!("../../data/scenes/babic_a3.toml")),
    (
        "intruder_phi1",
        include_str!("../../data/scenes/intruder_phi1.toml"),
    ),
    (
        "intruder_phi2",
        include_str!("../../data/scenes/intruder_phi2.toml"),
    ),
    (
        "intruder_phi3",
        include_str!("../../data/scenes/intruder_phi3.toml"),
    ),
    (
        "intruder_phi1_friction",
        include_str!("../../data/scenes/intruder_phi1_friction.toml"),
    ),
    (
        "intruder_phi2_friction",
        include_str!("../../data/scenes/intruder_phi2_friction.toml"),
    ),
    (
        "intruder_phi3_friction",
        include_str!("../../data/scenes/intruder_phi3_friction.toml"),
    ),
    ("chute_steady", STEADY),
    ("chute_azanza", AZANZA),
    ("chute_drake", DRAKE),
    (
        "chute_azanza_sidewalls",
        include_str!("../../data/scenes/chute_azanza_sidewalls.toml"),
    ),
    (
        "chute_drake_sidewalls",
        include_str!("../../data/scenes/chute_drake_sidewalls.toml"),
    ),
];

/// The TOML text of the bundled scene `name` (`system_i`, `babic_case_i`, …), if there is one.
pub fn bundled(name: &str) -> Option<&'static str> {
    BUNDLED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_scene_file_is_bundled_under_its_name_and_parses() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes");
        let mut files: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        files.sort();
        let mut names: Vec<String> = super::BUNDLED.iter().map(|(n, _)| n.to_string()).collect();
        names.sort();
        assert_eq!(files, names);
        for (name, text) in super::BUNDLED {
            let s = super::super::AnyScene::parse(text, name, &[]).unwrap();
            assert_eq!(s.name(), name);
        }
    }
}
