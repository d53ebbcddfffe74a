//! The fuzzer's corpus as regression tests: every input `examples/fuzz_readers.rs` kept (the
//! first of each distinct error of each reader, and a few it read) goes through the same
//! reader again and must come back as a value or an error, never a panic.

use crate::common::readers;

use std::path::Path;

#[test]
fn every_corpus_input_reads_or_is_refused_without_a_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let work = std::env::temp_dir().join(format!("gedmd-corpus-{}", std::process::id()));
    let (ck, run) = (work.join("ck"), work.join("run"));
    std::fs::create_dir_all(&ck).unwrap();
    // The fuzzer's run folder for the snapshot reader (its velocities are each input).
    copy_dir(&root.join("snapshot-run"), &run);
    let mut seen = 0;
    for target in readers::TARGETS {
        let Ok(entries) = std::fs::read_dir(root.join(target)) else {
            continue;
        };
        for entry in entries.flatten() {
            let bytes = std::fs::read(entry.path()).unwrap();
            let outcome = std::panic::catch_unwind(|| match target {
                "npy" => readers::npy(&bytes),
                "scene" => readers::scene(&bytes),
                "checkpoint" => readers::checkpoint(&bytes, &ck),
                _ => readers::snapshot(&bytes, &run),
            });
            assert!(
                outcome.is_ok(),
                "{target}: {} panicked",
                entry.path().display()
            );
            seen += 1;
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    assert!(seen >= 80, "{seen} corpus inputs");
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let target = to.join(e.file_name());
        if e.path().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}
