//! Run checkpoints: a run's whole state in a checksummed file, written atomically, found again on resume.
//!
//! A checkpoint holds the scene the run came from, the program version, the run driver's
//! state (phase, samples and accumulators so far, the engine with its random-free state) and
//! a CRC-32 of all of it. File layout (little endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `GEDMDCKP` |
//! | 4 | [`FILE_FORMAT`] |
//! | 2 + k | length and text of the writing program's version, e.g. `0.1.0 engine 4 run 1` |
//! | 8 | body length |
//! | body | postcard: the saved scene, the sequence number, the driver's state |
//! | 4 | CRC-32 of everything before it |
//!
//! Files are `<out>/checkpoints/checkpoint-<sequence>.bin`, written to a temporary name,
//! flushed to disk (`fsync`), renamed, and the folder flushed; the two newest are kept. The
//! version is checked before the body is decoded, so a checkpoint of another version is a
//! clear error, never a misread.

use crate::chute::ChuteScene;
use crate::couette::CouetteScene;
use crate::error::{Error, Result};
use crate::scene::Scene;
pub use crate::schedule::Schedule;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Version of the file layout above.
pub const FILE_FORMAT: u32 = 2;
const MAGIC: &[u8; 8] = b"GEDMDCKP";
/// Sub-folder of a run's output folder that holds its checkpoints.
pub const FOLDER: &str = "checkpoints";
/// Checkpoints kept per run (the newest ones).
pub const KEEP: usize = 2;

/// What wrote a checkpoint: the crate version and the formats of the engine's and the run
/// drivers' states. A checkpoint continues only in a program with the same identity.
pub fn program_identity() -> String {
    format!(
        "{} engine {} run {}",
        env!("CARGO_PKG_VERSION"),
        crate::engine::STATE_FORMAT,
        RUN_FORMAT
    )
}

/// Version of the run drivers' saved state (bumped whenever it changes; 3: the engine's law
/// is saved as a [`crate::law::AnyLaw`]).
pub(crate) const RUN_FORMAT: u32 = 3;

/// The scene a checkpoint came from, as resolved (file and overrides applied).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SavedScene {
    /// A periodic or Lees–Edwards scene.
    Periodic(Scene),
    /// A wall-driven Couette scene.
    Couette(CouetteScene),
    /// A gravity-driven chute scene.
    Chute(ChuteScene),
}

impl SavedScene {
    /// The scene's name.
    pub fn name(&self) -> &str {
        match self {
            SavedScene::Periodic(s) => &s.name,
            SavedScene::Couette(s) => &s.name,
            SavedScene::Chute(s) => &s.name,
        }
    }

    /// The scene as TOML (the form a scene file has; a parsed scene reads back equal).
    pub fn to_toml(&self) -> Result<String> {
        match self {
            SavedScene::Periodic(s) => toml::to_string(s),
            SavedScene::Couette(s) => toml::to_string(s),
            SavedScene::Chute(s) => toml::to_string(s),
        }
        .map_err(|e| Error::Input(format!("scene `{}` as TOML: {e}", self.name())))
    }

    /// The scene's kind as stored in a checkpoint.
    fn kind(&self) -> u8 {
        match self {
            SavedScene::Periodic(_) => 0,
            SavedScene::Couette(_) => 1,
            SavedScene::Chute(_) => 2,
        }
    }

    /// The kind of scene a TOML text is (by its tables).
    fn kind_of(text: &str) -> u8 {
        if ChuteScene::is_chute(text) {
            2
        } else if CouetteScene::is_couette(text) {
            1
        } else {
            0
        }
    }

    /// The scene of this kind from TOML written by [`Self::to_toml`] (not validated).
    fn from_toml(kind: u8, text: &str) -> std::result::Result<Self, String> {
        let e = |e: toml::de::Error| e.to_string();
        Ok(match kind {
            0 => SavedScene::Periodic(toml::from_str(text).map_err(e)?),
            1 => SavedScene::Couette(toml::from_str(text).map_err(e)?),
            2 => SavedScene::Chute(toml::from_str(text).map_err(e)?),
            k => return Err(format!("unknown scene kind {k}")),
        })
    }

    /// This scene with the keys that may change on resume (checkpoint schedule, event budget,
    /// memory limit) taken from `other`.
    fn with_free_keys_of(&self, other: &SavedScene) -> SavedScene {
        let mut s = self.clone();
        match (&mut s, other) {
            (SavedScene::Periodic(a), SavedScene::Periodic(b)) => {
                a.run.checkpoint_every = b.run.checkpoint_every;
                a.run.checkpoint_minutes = b.run.checkpoint_minutes;
                a.engine.max_events = b.engine.max_events;
                a.engine.memory_limit_gib = b.engine.memory_limit_gib;
            }
            (SavedScene::Couette(a), SavedScene::Couette(b)) => {
                a.run.checkpoint_every = b.run.checkpoint_every;
                a.run.checkpoint_minutes = b.run.checkpoint_minutes;
                a.engine.max_events = b.engine.max_events;
                a.engine.memory_limit_gib = b.engine.memory_limit_gib;
            }
            (SavedScene::Chute(a), SavedScene::Chute(b)) => {
                a.run.checkpoint_every = b.run.checkpoint_every;
                a.run.checkpoint_minutes = b.run.checkpoint_minutes;
                a.engine.max_events = b.engine.max_events;
                a.engine.memory_limit_gib = b.engine.memory_limit_gib;
            }
            _ => {}
        }
        s
    }

    /// Checks that `given` (the scene a user asks to resume with) is the checkpoint's scene,
    /// except for the keys that may change on resume: `run.checkpoint_every`,
    /// `run.checkpoint_minutes`, `engine.max_events`, `engine.memory_limit_gib`. The error
    /// lists every key that differs with both values.
    pub fn check_same(&self, given: &SavedScene) -> Result<()> {
        let saved = self.with_free_keys_of(given);
        if &saved == given {
            return Ok(());
        }
        let kind = |s: &SavedScene| match s {
            SavedScene::Periodic(_) => "periodic or Lees–Edwards",
            SavedScene::Couette(_) => "Couette",
            SavedScene::Chute(_) => "chute",
        };
        if std::mem::discriminant(&saved) != std::mem::discriminant(given) {
            return Err(Error::Input(format!(
                "the checkpoint is of a {} scene, the scene given is a {} scene",
                kind(&saved),
                kind(given)
            )));
        }
        let json = |s: &SavedScene| {
            match s {
                SavedScene::Periodic(s) => serde_json::to_value(s),
                SavedScene::Couette(s) => serde_json::to_value(s),
                SavedScene::Chute(s) => serde_json::to_value(s),
            }
            .unwrap_or_default()
        };
        let mut diffs = Vec::new();
        differences("", &json(&saved), &json(given), &mut diffs);
        Err(Error::Input(format!(
            "the scene differs from the checkpoint's: {} (resume with the checkpoint's scene: \
             `run --resume DIR` alone; only run.checkpoint_every, run.checkpoint_minutes, \
             engine.max_events and engine.memory_limit_gib may change)",
            diffs.join("; ")
        )))
    }
}

/// Leaf keys where `a` and `b` differ, as `key: a in the checkpoint, b given`.
fn differences(key: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let sub = if key.is_empty() {
                    k.clone()
                } else {
                    format!("{key}.{k}")
                };
                differences(
                    &sub,
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                    out,
                );
            }
        }
        _ if a != b => out.push(format!("`{key}` = {a} in the checkpoint, {b} given")),
        _ => {}
    }
}

/// The scene file a run writes into its output folder, `scene.toml`: the scene as run
/// (overrides applied), so that the folder says what made it.
pub const SCENE_FILE: &str = "scene.toml";

/// Creates the output folder `out` and writes [`SCENE_FILE`] into it.
pub(crate) fn write_scene(out: &Path, scene: &SavedScene) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    crate::io::write_atomic(&out.join(SCENE_FILE), scene.to_toml()?.as_bytes())
}

/// The scene a run wrote into `out` ([`SCENE_FILE`]), if any.
pub fn read_scene(out: &Path) -> Result<Option<SavedScene>> {
    let path = out.join(SCENE_FILE);
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    SavedScene::from_toml(SavedScene::kind_of(&text), &text)
        .map(Some)
        .map_err(|e| Error::Input(format!("{}: {e}", path.display())))
}

/// Whether the run in `out` has written any checkpoint file (valid or not).
pub fn any(out: &Path) -> bool {
    let dir = out.join(FOLDER);
    dir.is_dir() && list(&dir).is_ok_and(|l| !l.is_empty())
}

/// Whether `progress` is `every` past `last` (to within rounding: progress is counted in
/// whole sample intervals).
pub(crate) fn reached(progress: f64, last: f64, every: f64) -> bool {
    progress - last >= every * (1.0 - 1e-9)
}

/// Writes one run's checkpoints into `<out>/checkpoints`.
pub(crate) struct Writer {
    dir: PathBuf,
    scene: SavedScene,
    schedule: Schedule,
    last_progress: f64,
    last_time: Instant,
    /// Sequence number of the next checkpoint.
    pub(crate) next: u64,
}

impl Writer {
    /// A writer for a run at `progress` whose next checkpoint gets number `next`.
    pub(crate) fn new(
        out: &Path,
        scene: SavedScene,
        schedule: Schedule,
        progress: f64,
        next: u64,
    ) -> Self {
        Self {
            dir: out.join(FOLDER),
            scene,
            schedule,
            last_progress: progress,
            last_time: Instant::now(),
            next,
        }
    }

    /// Whether a checkpoint is due at `progress`.
    pub(crate) fn due(&self, progress: f64) -> bool {
        let by_progress = self
            .schedule
            .every
            .is_some_and(|e| reached(progress, self.last_progress, e));
        let by_clock = self.schedule.minutes > 0.0
            && self.last_time.elapsed().as_secs_f64() >= 60.0 * self.schedule.minutes;
        by_progress || by_clock
    }

    /// Writes the driver's `state` at `progress` as the next checkpoint, then removes all
    /// but the newest [`KEEP`].
    pub(crate) fn write(&mut self, progress: f64, state: &[u8]) -> Result<PathBuf> {
        std::fs::create_dir_all(&self.dir).map_err(|e| Error::io(&self.dir, e))?;
        let path = self.dir.join(format!("checkpoint-{:06}.bin", self.next));
        let bytes = encode(&self.scene, self.next, state)?;
        write_durably(&path, &bytes)?;
        self.next += 1;
        self.last_progress = progress;
        self.last_time = Instant::now();
        for (_, old) in list(&self.dir)?.into_iter().rev().skip(KEEP) {
            std::fs::remove_file(&old).map_err(|e| Error::io(&old, e))?;
        }
        Ok(path)
    }
}

/// Removes the checkpoints in `out` of an earlier run, so that a run started afresh there
/// never leaves them to be resumed.
pub(crate) fn clear_folder(out: &Path) -> Result<()> {
    let dir = out.join(FOLDER);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    }
    Ok(())
}

/// Temporary file, `fsync`, rename, `fsync` of the folder: after a crash the file is either
/// the old one or the whole new one.
fn write_durably(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("bin.tmp");
    let mut f = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
    f.write_all(bytes).map_err(|e| Error::io(&tmp, e))?;
    f.sync_all().map_err(|e| Error::io(&tmp, e))?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))?;
    if let Some(dir) = path.parent()
        && let Ok(d) = std::fs::File::open(dir)
    {
        // Not every platform can sync a folder; the rename is then as durable as it gets.
        let _ = d.sync_all();
    }
    Ok(())
}

/// Body of a checkpoint file. The scene is kept as TOML text: scenes have tagged enums that
/// postcard cannot read back, and TOML is what a user can read in the file.
#[derive(Serialize, Deserialize)]
struct Body<'a> {
    /// 0 periodic, 1 Couette, 2 chute.
    kind: u8,
    scene: String,
    sequence: u64,
    #[serde(borrow)]
    state: &'a [u8],
}

fn encode(scene: &SavedScene, sequence: u64, state: &[u8]) -> Result<Vec<u8>> {
    let body = Body {
        kind: scene.kind(),
        scene: scene.to_toml()?,
        sequence,
        state,
    };
    // Plain data to memory: cannot fail.
    let body = postcard::to_allocvec(&body).expect("in-memory serialization");
    let id = program_identity();
    let mut b = Vec::with_capacity(body.len() + id.len() + 32);
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&FILE_FORMAT.to_le_bytes());
    b.extend_from_slice(&(id.len() as u16).to_le_bytes());
    b.extend_from_slice(id.as_bytes());
    b.extend_from_slice(&(body.len() as u64).to_le_bytes());
    b.extend_from_slice(&body);
    let crc = crc32fast::hash(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    Ok(b)
}

/// A checkpoint read back.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// The file.
    pub path: PathBuf,
    /// The scene the run came from.
    pub scene: SavedScene,
    /// Its number in the run (0 for the first).
    pub sequence: u64,
    /// Newer files in the folder that could not be used, each with the reason (e.g. a file
    /// cut short by a crash); the checkpoint above is the newest valid one.
    pub skipped: Vec<String>,
    pub(crate) state: Vec<u8>,
}

/// Why a file is not a usable checkpoint; `Foreign` ones (another version) are never
/// skipped silently.
enum Bad {
    /// Damaged: truncated, corrupted, not a checkpoint at all.
    Damaged(String),
    /// Whole, but written by another program version.
    Foreign(String),
}

fn decode(bytes: &[u8]) -> std::result::Result<(SavedScene, u64, Vec<u8>), Bad> {
    let damaged = |m: String| Bad::Damaged(m);
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(damaged(
            "not a granular-edmd checkpoint (no magic number)".into(),
        ));
    }
    let mut at = MAGIC.len();
    let mut take = |n: usize| -> std::result::Result<&[u8], Bad> {
        let s = bytes.get(at..at + n).ok_or_else(|| {
            Bad::Damaged(format!(
                "truncated: the file ends at byte {} inside its header",
                bytes.len()
            ))
        })?;
        at += n;
        Ok(s)
    };
    let format = u32::from_le_bytes(take(4)?.try_into().unwrap_or_default());
    let id_len = u16::from_le_bytes(take(2)?.try_into().unwrap_or_default()) as usize;
    let id = String::from_utf8_lossy(take(id_len)?).into_owned();
    let body_len = u64::from_le_bytes(take(8)?.try_into().unwrap_or_default());
    let header = at;
    let expected = (header as u64).saturating_add(body_len).saturating_add(4);
    if (bytes.len() as u64) < expected {
        return Err(damaged(format!(
            "truncated: {} of {expected} bytes (cut short, e.g. by a crash while copying)",
            bytes.len()
        )));
    }
    if (bytes.len() as u64) > expected {
        return Err(damaged(format!(
            "{} bytes where the header announces {expected}",
            bytes.len()
        )));
    }
    let end = header + body_len as usize;
    let stored = u32::from_le_bytes(bytes[end..end + 4].try_into().unwrap_or_default());
    let crc = crc32fast::hash(&bytes[..end]);
    if crc != stored {
        return Err(damaged(format!(
            "corrupted: checksum {crc:08x}, the file says {stored:08x}"
        )));
    }
    if format != FILE_FORMAT || id != program_identity() {
        return Err(Bad::Foreign(format!(
            "written by granular-edmd {id} (file format {format}); this is {} (file format \
             {FILE_FORMAT}): continue it with the program that wrote it, or start the run again",
            program_identity()
        )));
    }
    let body: Body = postcard::from_bytes(&bytes[header..end])
        .map_err(|e| damaged(format!("its body does not decode ({e})")))?;
    let scene = SavedScene::from_toml(body.kind, &body.scene)
        .map_err(|e| damaged(format!("its scene does not read back ({e})")))?;
    Ok((scene, body.sequence, body.state.to_vec()))
}

/// Checkpoint files in `dir` by sequence number, oldest first (temporary files left by a
/// crash are ignored).
fn list(dir: &Path) -> Result<Vec<(u64, PathBuf)>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if let Some(seq) = name
            .strip_prefix("checkpoint-")
            .and_then(|s| s.strip_suffix(".bin"))
            .and_then(|s| s.parse::<u64>().ok())
        {
            files.push((seq, path));
        }
    }
    files.sort();
    Ok(files)
}

/// Reads one checkpoint file.
pub fn read(path: &Path) -> Result<Checkpoint> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    match decode(&bytes) {
        Ok((scene, sequence, state)) => Ok(Checkpoint {
            path: path.to_path_buf(),
            scene,
            sequence,
            skipped: Vec::new(),
            state,
        }),
        Err(Bad::Damaged(m) | Bad::Foreign(m)) => Err(Error::Checkpoint {
            path: path.to_path_buf(),
            reason: m,
        }),
    }
}

/// The newest valid checkpoint of the run whose output folder is `out`. Damaged newer files
/// (cut short, corrupted) are skipped and listed in [`Checkpoint::skipped`]; a checkpoint of
/// another program version is an error, as is a folder without any usable checkpoint.
pub fn latest(out: &Path) -> Result<Checkpoint> {
    let dir = out.join(FOLDER);
    if !dir.is_dir() {
        return Err(Error::Checkpoint {
            path: dir,
            reason: "no checkpoints here (a run writes them into <out>/checkpoints while it \
                     runs and removes them when it completes)"
                .into(),
        });
    }
    let mut skipped = Vec::new();
    for (_, path) in list(&dir)?.into_iter().rev() {
        let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
        match decode(&bytes) {
            Ok((scene, sequence, state)) => {
                return Ok(Checkpoint {
                    path,
                    scene,
                    sequence,
                    skipped,
                    state,
                });
            }
            Err(Bad::Damaged(m)) => skipped.push(format!("{}: {m}", path.display())),
            Err(Bad::Foreign(m)) => {
                return Err(Error::Checkpoint { path, reason: m });
            }
        }
    }
    Err(Error::Checkpoint {
        path: dir,
        reason: if skipped.is_empty() {
            "no checkpoint files here".into()
        } else {
            format!("no usable checkpoint: {}", skipped.join("; "))
        },
    })
}

/// The driver state inside a checkpoint, decoded; a mismatch is a damaged checkpoint.
pub(crate) fn decode_state<T: serde::de::DeserializeOwned>(c: &Checkpoint) -> Result<T> {
    postcard::from_bytes(&c.state).map_err(|e| Error::Checkpoint {
        path: c.path.clone(),
        reason: format!("the run's state does not decode ({e})"),
    })
}

/// Encodes a driver state for [`Writer::write`].
pub(crate) fn encode_state<T: Serialize>(state: &T) -> Vec<u8> {
    // Plain data to memory: cannot fail.
    postcard::to_allocvec(state).expect("in-memory serialization")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> SavedScene {
        SavedScene::Periodic(Scene::system_i(&[]).unwrap())
    }

    #[test]
    fn a_file_reads_back_and_every_damage_is_named() {
        let bytes = encode(&scene(), 7, b"state").unwrap();
        let (s, seq, state) = decode(&bytes).ok().unwrap();
        assert_eq!((s, seq, state.as_slice()), (scene(), 7, &b"state"[..]));
        let reason = |b: &[u8]| match decode(b) {
            Err(Bad::Damaged(m) | Bad::Foreign(m)) => m,
            Ok(_) => "read".into(),
        };
        assert!(reason(&bytes[..bytes.len() - 9]).starts_with("truncated"));
        assert!(reason(&bytes[..12]).starts_with("truncated"));
        assert!(reason(b"hello").contains("not a granular-edmd checkpoint"));
        let mut flipped = bytes.clone();
        let k = flipped.len() / 2;
        flipped[k] ^= 0x10;
        assert!(reason(&flipped).starts_with("corrupted"));
        // Another version: same layout, another identity, a valid checksum.
        let id = program_identity();
        let mut foreign = bytes[..bytes.len() - 4].to_vec();
        let at = MAGIC.len() + 6;
        foreign[at] = b'9';
        let crc = crc32fast::hash(&foreign);
        foreign.extend_from_slice(&crc.to_le_bytes());
        assert!(matches!(decode(&foreign), Err(Bad::Foreign(_))));
        assert!(reason(&foreign).contains(&id));
    }

    #[test]
    fn every_bundled_scene_reads_back_equal() {
        for entry in std::fs::read_dir("data/scenes").unwrap() {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            let name = path.display().to_string();
            let scene = if ChuteScene::is_chute(&text) {
                SavedScene::Chute(ChuteScene::parse(&text, &name, &[]).unwrap())
            } else if CouetteScene::is_couette(&text) {
                SavedScene::Couette(CouetteScene::parse(&text, &name, &[]).unwrap())
            } else {
                SavedScene::Periodic(Scene::parse(&text, &name, &[]).unwrap())
            };
            let bytes = encode(&scene, 0, &[]).unwrap();
            let back = decode(&bytes).ok().unwrap().0;
            assert_eq!(back, scene, "{name}");
        }
    }

    #[test]
    fn scene_differences_are_listed_by_key() {
        let a = scene();
        let b = SavedScene::Periodic(
            Scene::system_i(&[
                "collision.restitution=0.7".into(),
                "run.checkpoint_every=3".into(),
                "engine.max_events=1000".into(),
            ])
            .unwrap(),
        );
        let e = a.check_same(&b).unwrap_err().to_string();
        assert!(
            e.contains("`collision.restitution` = 0.6 in the checkpoint, 0.7 given"),
            "{e}"
        );
        assert!(!e.contains("`run.checkpoint_every`"), "{e}");
        assert!(!e.contains("`engine.max_events`"), "{e}");
        let c = SavedScene::Periodic(
            Scene::system_i(&[
                "run.checkpoint_every=3".into(),
                "engine.max_events=9".into(),
            ])
            .unwrap(),
        );
        a.check_same(&c).unwrap();
    }
}
