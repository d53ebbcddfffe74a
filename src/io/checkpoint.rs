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

use crate::error::{Error, Result};
pub use crate::runner::schedule::Schedule;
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
/// is saved as a [`crate::model::law::AnyLaw`]).
pub(crate) const RUN_FORMAT: u32 = 3;

/// A scene as a checkpoint records it: the code of its kind and its TOML text. The
/// checkpoint format knows no scene kind; `crate::scenes::AnyScene` reads and writes these.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneText {
    /// The kind's code (see `crate::scenes::Kind`).
    pub kind: u8,
    /// The scene as TOML (overrides applied).
    pub toml: String,
}

/// The scene file a run writes into its output folder, `scene.toml`: the scene as run
/// (overrides applied), so that the folder says what made it.
pub const SCENE_FILE: &str = "scene.toml";

/// Creates the output folder `out` and writes the scene's TOML `text` into it as
/// [`SCENE_FILE`].
pub(crate) fn write_scene(out: &Path, text: &str) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    crate::io::write_atomic(&out.join(SCENE_FILE), text.as_bytes())
}

/// The text of the scene a run wrote into `out` ([`SCENE_FILE`]), if any, with the file's
/// path.
pub fn read_scene(out: &Path) -> Result<Option<(String, PathBuf)>> {
    let path = out.join(SCENE_FILE);
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    Ok(Some((text, path)))
}

/// Whether the run in `out` has written any checkpoint file (valid or not).
pub fn any(out: &Path) -> bool {
    let dir = out.join(FOLDER);
    dir.is_dir() && list(&dir).is_ok_and(|l| !l.is_empty())
}

/// Writes one run's checkpoints into `<out>/checkpoints`.
pub(crate) struct Writer {
    dir: PathBuf,
    scene: SceneText,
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
        scene: SceneText,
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
            .is_some_and(|e| crate::runner::schedule::reached(progress, self.last_progress, e));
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

fn encode(scene: &SceneText, sequence: u64, state: &[u8]) -> Result<Vec<u8>> {
    let body = Body {
        kind: scene.kind,
        scene: scene.toml.clone(),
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
    /// The scene the run came from (`crate::scenes::AnyScene::of_checkpoint` reads it).
    pub scene: SceneText,
    /// Its number in the run (0 for the first).
    pub sequence: u64,
    /// Newer files in the folder that could not be used, each named inside the run folder
    /// (`checkpoints/checkpoint-000007.bin`) with the reason (e.g. a file cut short by a
    /// crash); the checkpoint above is the newest valid one.
    pub skipped: Vec<String>,
    pub(crate) state: Vec<u8>,
}

impl Checkpoint {
    /// What a resumed run's summary says of [`Checkpoint::skipped`]: `skipped <file>: <reason>`.
    pub fn skipped_warnings(&self) -> impl Iterator<Item = String> + '_ {
        self.skipped.iter().map(|s| format!("skipped {s}"))
    }
}

/// Why a file is not a usable checkpoint; `Foreign` ones (another version) are never
/// skipped silently.
enum Bad {
    /// Damaged: truncated, corrupted, not a checkpoint at all.
    Damaged(String),
    /// Whole, but written by another program version.
    Foreign(String),
}

fn decode(bytes: &[u8]) -> std::result::Result<(SceneText, u64, Vec<u8>), Bad> {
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
    let scene = SceneText {
        kind: body.kind,
        toml: body.scene,
    };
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
            // Named inside the run folder, so that the summary reads the same wherever the
            // folder is.
            Err(Bad::Damaged(m)) => {
                let name = path.strip_prefix(out).unwrap_or(&path);
                skipped.push(format!("{}: {m}", name.display()));
            }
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

    fn scene() -> SceneText {
        SceneText {
            kind: 1,
            toml: "name = \"x\"\n".into(),
        }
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
}
