//! The readers a hostile file reaches, as byte-in entry points: shared by the fuzzer
//! (`examples/fuzz_readers.rs`) and the regression test of its corpus (`tests/it/corpus.rs`).
#![allow(dead_code)] // each user takes the entry points it needs

use granular_edmd::analysis::velocities::{Window, run_window_velocities};
use granular_edmd::io::{checkpoint, npy};
use granular_edmd::scenes::AnyScene;
use std::path::Path;

/// The readers fuzzed, by name (the corpus's folder names).
pub const TARGETS: [&str; 4] = ["npy", "scene", "checkpoint", "snapshot"];

/// What a reader said: nothing (it read the input), or its error.
pub type Outcome = Result<(), String>;

fn said<T>(r: granular_edmd::error::Result<T>) -> Outcome {
    r.map(|_| ()).map_err(|e| e.to_string())
}

/// The NPY readers of floats and of integers (the integers' error when both refuse).
pub fn npy(bytes: &[u8]) -> Outcome {
    said(npy::parse_f64(bytes, "fuzz")).or_else(|_| said(npy::parse_u32(bytes, "fuzz")))
}

/// The scene parser: the bytes (as text) up to a first NUL line are the scene, each line
/// after it an override `KEY=VALUE`; a scene that parses is also written back and reparsed.
pub fn scene(bytes: &[u8]) -> Outcome {
    let text = String::from_utf8_lossy(bytes);
    let (scene, overrides) = text.split_once("\n\0\n").unwrap_or((&text, ""));
    let overrides: Vec<String> = overrides.lines().map(String::from).collect();
    said(AnyScene::parse(scene, "fuzz.toml", &overrides).map(|s| {
        if let Ok(t) = s.to_toml() {
            let _ = AnyScene::parse(&t, "fuzz.toml", &[]);
        }
    }))
}

/// The checkpoint reader on a file of these bytes in `dir`, then the scene it holds.
pub fn checkpoint(bytes: &[u8], dir: &Path) -> Outcome {
    let path = dir.join("checkpoint-000001.bin");
    std::fs::write(&path, bytes).map_err(|e| e.to_string())?;
    said(checkpoint::read(&path).and_then(|c| AnyScene::of_checkpoint(&c)))
}

/// The snapshot reader of `fit --run`: these bytes as the velocities of snapshot 0 of the run
/// folder `run` (which holds a valid run otherwise), then the windows' velocities.
pub fn snapshot(bytes: &[u8], run: &Path) -> Outcome {
    let path = run.join("snapshots").join("000_velocities.npy");
    std::fs::write(&path, bytes).map_err(|e| e.to_string())?;
    let wide = |centre: f64| Window {
        centre,
        half_width: 1e300,
    };
    said(run_window_velocities(run, 4, wide(0.0), wide(0.0)))
}

/// Re-seals a checkpoint whose body was changed: its length and checksum made right again,
/// so that the reader goes past them into the body (magic 8, format 4, id length 2, id, body
/// length 8, body, CRC-32 4).
pub fn reseal(bytes: &mut [u8]) {
    let Some(id_len) = bytes
        .get(12..14)
        .map(|b| u16::from_le_bytes([b[0], b[1]]) as usize)
    else {
        return;
    };
    let header = 14 + id_len + 8;
    if bytes.len() < header + 4 {
        return;
    }
    let body = (bytes.len() - header - 4) as u64;
    bytes[header - 8..header].copy_from_slice(&body.to_le_bytes());
    let end = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..end]);
    bytes[end..].copy_from_slice(&crc.to_le_bytes());
}
