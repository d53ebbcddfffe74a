//! Checks of scene values shared by every scene kind; errors name the scene key.

use crate::error::{Error, Result};

/// Values beyond this overflow kinetic energies and squared distances in f64.
const ABSURD: f64 = 1e100;

/// `v` finite, above 0 and at most 1e100.
pub(crate) fn positive_finite(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 && v <= ABSURD {
        Ok(())
    } else {
        Err(Error::scene(
            key,
            v,
            "a finite number above 0, at most 1e100",
        ))
    }
}

/// `v` finite and at most 1e100 in magnitude.
pub(crate) fn finite(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v.abs() <= ABSURD {
        Ok(())
    } else {
        Err(Error::scene(
            key,
            v,
            "a finite number, at most 1e100 in size",
        ))
    }
}

/// Longest scene name, bytes: a sweep's folder adds `-sweep` to it.
pub(crate) const MAX_NAME_BYTES: usize = 100;

/// Longest folder name a sweep task may have, bytes (file systems allow 255).
pub(crate) const MAX_TASK_NAME_BYTES: usize = 200;

/// `name` (the value of `key`) is one file-name component of at most `max` bytes: not empty,
/// no `/` or `\`, no `..` (nor `.` alone), no control characters. A scene names its run's
/// folder under `out/` and its sweep tasks' folders; only `--out` puts a run elsewhere.
pub(crate) fn file_name(key: &str, name: &str, max: usize) -> Result<()> {
    let problem = if name.is_empty() {
        Some("it is empty".to_string())
    } else if name.contains(['/', '\\']) {
        Some("it holds a path separator".into())
    } else if name == "." || name.contains("..") {
        Some("it holds `..` or is `.`".into())
    } else if name.chars().any(char::is_control) {
        Some("it holds a control character".into())
    } else if name.len() > max {
        Some(format!("it is {} bytes long", name.len()))
    } else {
        None
    };
    match problem {
        None => Ok(()),
        Some(p) => Err(Error::scene(
            key,
            format!("{name:?}"),
            format!(
                "a single file-name component: at most {max} bytes, without `/`, `\\`, `..` or \
                 control characters ({p}; the output folder is chosen with --out)"
            ),
        )),
    }
}
