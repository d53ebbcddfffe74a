//! Memory a run will hold, estimated from its scene before it starts, against a limit.
//!
//! Every large allocation of a run — the engine's arrays, coarse-graining fields, strip
//! samples, tracers, series — is estimated from the scene and named by the key that sizes
//! it. A run whose total exceeds the limit (`engine.memory_limit_gib`, default half the
//! physical memory) is refused before it starts, with an error naming the key that costs
//! most, instead of aborting on an allocation hours later.

use crate::error::{Error, Result};

/// One estimated allocation and the scene key that sizes it.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    /// The key the user wrote (or the table it came from).
    pub key: String,
    /// Its value, as the error shows it.
    pub value: String,
    /// What is held.
    pub what: &'static str,
    /// Estimated bytes.
    pub bytes: f64,
}

impl Item {
    /// An allocation of `count` records of `record` bytes each, sized by `key = value`.
    pub fn new(
        (key, value): (&str, impl std::fmt::Display),
        what: &'static str,
        count: f64,
        record: f64,
    ) -> Self {
        Self {
            key: key.to_string(),
            value: value.to_string(),
            what,
            bytes: count * record,
        }
    }
}

/// Bytes per particle held by the engine (disk, plan, id, calendar node, history and
/// collapse streak; measured 170 B in System I, rounded up).
const ENGINE_BYTES_PER_PARTICLE: f64 = 200.0;
/// Bytes per cell (list head) and per cell row (offsets, speeds, calendar slot).
const ENGINE_BYTES_PER_CELL: f64 = 4.0;
const ENGINE_BYTES_PER_ROW: f64 = 40.0;

/// The engine's arrays for `n` particles in `cells` cells of `rows` rows, sized by
/// `key = value` (the particle count, or the table that sets it).
pub fn engine(
    (key, value): (&str, impl std::fmt::Display),
    n: usize,
    cells: f64,
    rows: f64,
) -> Item {
    Item {
        key: key.into(),
        value: value.to_string(),
        what: "the engine (particles, cells, calendar)",
        bytes: n as f64 * ENGINE_BYTES_PER_PARTICLE
            + cells * ENGINE_BYTES_PER_CELL
            + rows * ENGINE_BYTES_PER_ROW,
    }
}

/// Cells the engine will use in a `size` box for `n` particles of largest diameter `dmax`,
/// with `cell_size` in diameters (automatic: 0.57 particles per cell), at least 3 a side.
pub fn cells(size: [f64; 2], n: usize, dmax: f64, cell_size: Option<f64>) -> (f64, f64) {
    let side = match cell_size {
        Some(c) => c * dmax,
        None => (0.57 * size[0] * size[1] / n.max(1) as f64)
            .sqrt()
            .max(dmax),
    };
    let a = |l: f64| (l / side).floor().max(3.0);
    (a(size[0]) * a(size[1]), a(size[1]))
}

/// Default share of the physical memory a run may hold.
pub const DEFAULT_SHARE: f64 = 0.5;
/// Physical memory assumed where it cannot be read (`/proc/meminfo` is Linux only).
const ASSUMED_PHYSICAL: f64 = 8.0 * GIB;
const GIB: f64 = 1024.0 * 1024.0 * 1024.0;

/// Physical memory in bytes (Linux: `MemTotal`; elsewhere 8 GiB is assumed).
pub fn physical_memory() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            let line = t.lines().find(|l| l.starts_with("MemTotal:"))?;
            line.split_whitespace().nth(1)?.parse::<f64>().ok()
        })
        .map_or(ASSUMED_PHYSICAL, |kib| kib * 1024.0)
}

/// The limit in bytes: `limit_gib` if given, else [`DEFAULT_SHARE`] of the physical memory.
pub fn limit(limit_gib: Option<f64>) -> f64 {
    limit_gib.map_or(DEFAULT_SHARE * physical_memory(), |g| g * GIB)
}

/// Refuses a run whose `items` add up to more than `limit` bytes, naming the costliest key.
pub fn check(items: &[Item], limit: f64) -> Result<()> {
    let total: f64 = items.iter().map(|i| i.bytes).sum();
    if total <= limit {
        return Ok(());
    }
    let Some(worst) = items.iter().max_by(|a, b| a.bytes.total_cmp(&b.bytes)) else {
        return Ok(());
    };
    let list: Vec<String> = items
        .iter()
        .filter(|i| i.bytes >= 0.01 * total)
        .map(|i| format!("{} {:.3} GiB (`{}`)", i.what, i.bytes / GIB, i.key))
        .collect();
    Err(Error::scene(
        &worst.key,
        &worst.value,
        format!(
            "the run would hold ~{:.3} GiB — {} — above the memory limit of {:.3} GiB \
             (`engine.memory_limit_gib`, default half the physical memory); lower the costliest \
             key or raise the limit",
            total / GIB,
            list.join(", "),
            limit / GIB
        ),
    ))
}

/// Checks `engine.memory_limit_gib` itself.
pub fn validate_limit(limit_gib: Option<f64>) -> Result<()> {
    match limit_gib {
        Some(g) if !(g.is_finite() && g > 0.0) => Err(Error::scene(
            "engine.memory_limit_gib",
            g,
            "a positive number of GiB, or leave it out for half the physical memory",
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_above_the_limit_naming_the_costliest_key() {
        let items = [
            engine(("system.n_particles", 1000), 1000, 2000.0, 40.0),
            Item::new(("measure.grid", 1000), "fields", 1e6, 100.0),
        ];
        assert!(check(&items, 1e9).is_ok());
        let e = check(&items, 1e7).unwrap_err().to_string();
        assert!(
            e.contains("measure.grid") && e.contains("memory_limit_gib"),
            "{e}"
        );
    }

    #[test]
    fn physical_memory_is_positive() {
        assert!(physical_memory() > 0.0);
        assert_eq!(limit(Some(2.0)), 2.0 * GIB);
    }
}
