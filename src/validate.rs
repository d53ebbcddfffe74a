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
