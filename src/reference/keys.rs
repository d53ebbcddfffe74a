//! Scene keys of every kind: type, unit, default, allowed range and what each does.
//!
//! Types, defaults and descriptions come from the scene types themselves (their serde
//! definitions and doc comments, through their JSON schemas); units and ranges from the table
//! here, which the tests hold to the schemas (every number has an entry, every entry a key)
//! and to the validation (a value just outside a range is refused, naming the key).

use crate::reference::schema::{self, Entry};
use crate::scenes::Kind;

/// One scene key as the reference states it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Key {
    /// Dotted path as `--set` takes it (`[]`: an array of tables, set in the file).
    pub key: String,
    /// Value type.
    #[serde(rename = "type")]
    pub kind: String,
    /// Unit (`1`: a pure number); empty for keys that are not numbers.
    pub unit: &'static str,
    /// Default when the key is left out; `None`: required.
    pub default: Option<String>,
    /// Allowed values in interval notation (`[0, 1]`, `(0, 1e100]`, `(0, ∞)`), with any
    /// condition that ties it to other keys after `;`; empty when the type says it all.
    pub range: &'static str,
    /// What it does.
    pub doc: String,
}

/// `(key, unit, range)`: the units and ranges of the keys every kind shares.
const SHARED: &[(&str, &str, &str)] = &[
    ("engine.cell_size", "largest diameter", "[1, 100]"),
    ("engine.max_events", "events", "[0, 1.8e19]"),
    ("engine.memory_limit_gib", "GiB", "(0, ∞)"),
    ("run.checkpoint_minutes", "minutes", "[0, ∞)"),
    ("run.max_wall_minutes", "minutes", "(0, ∞)"),
];

/// Periodic and Lees–Edwards scenes: lengths in the box's unit, masses in the default
/// species' mass, velocities in the unit the initial temperature is given in.
const PERIODIC: &[(&str, &str, &str)] = &[
    (
        "boundary.shear_velocity",
        "velocity",
        "[-1e100, 1e100]; 0 unless kind = \"lees_edwards\"",
    ),
    ("collision.friction", "1", "[0, ∞)"),
    (
        "collision.g_min",
        "velocity",
        "(0, 1e100]; not with collision.tc",
    ),
    ("collision.restitution", "1", "[0, 1]"),
    ("collision.tangential_restitution", "1", "[-1, 1]"),
    ("collision.tc", "time", "(0, 1e100]"),
    ("initial.seed", "1", "[0, 1.8e19]"),
    ("initial.temperature", "velocity²", "(0, 1e100]"),
    ("measure.grid", "cells per side", "[1, ∞)"),
    ("measure.snapshots", "snapshots", "[0, ∞)"),
    (
        "output.trajectory.every",
        "collisions per particle",
        "(0, ∞)",
    ),
    ("run.checkpoint_every", "collisions per particle", "(0, ∞)"),
    (
        "run.elastic_collisions_per_particle",
        "collisions per particle",
        "[0, 1e9]",
    ),
    (
        "run.sample_interval",
        "collisions per particle",
        "(0, 1e9]; at most the sampling phase",
    ),
    (
        "run.sampling_collisions_per_particle",
        "collisions per particle",
        "(0, 1e9]",
    ),
    (
        "run.transient_collisions_per_particle",
        "collisions per particle",
        "[0, 1e9]",
    ),
    (
        "species[].count",
        "disks",
        "[0, 1e8]; the counts add up to system.n_particles",
    ),
    ("species[].diameter_ratio", "1", "(0, 1e100]"),
    ("species[].inertia", "1", "(0, 1]"),
    ("species[].mass", "mass", "(0, 1e100]"),
    ("system.area_fraction", "1", "(0, 0.9069)"),
    (
        "system.box",
        "length",
        "(0, 1e100]; each side at least 3 diameters",
    ),
    ("system.inertia", "1", "(0, 1]"),
    ("system.n_particles", "disks", "[2, 1e8]"),
];

/// Couette scenes: `σ = m = 1`, speeds in the wall-speed scale `u_s`, times in `t_r`.
const COUETTE: &[(&str, &str, &str)] = &[
    ("channel.area_fraction", "1", "(0, 0.8)"),
    ("channel.bump_diameter", "σ", "[0, 1e100]"),
    ("channel.bump_gap", "σ", "[0, 1e100]"),
    ("channel.friction", "1", "[0, ∞)"),
    ("channel.g_min", "u_s", "(0, 1e100]; not with channel.tc"),
    ("channel.half_width", "σ", "[1, 1e100]"),
    ("channel.inertia", "1", "(0, 1]"),
    (
        "channel.length",
        "σ",
        "[3, 1e100]; a whole number of bump pitches",
    ),
    ("channel.restitution", "1", "[0, 1)"),
    ("channel.tangential", "1", "[-1, 1]; −1 with rough disks"),
    ("channel.tangential_restitution", "1", "[-1, 1]"),
    ("channel.tc", "σ/u_s", "(0, 1e100]"),
    ("channel.wall_friction", "1", "[0, ∞)"),
    ("channel.wall_restitution", "1", "[0, 1]"),
    ("channel.wall_tangential_restitution", "1", "[-1, 1]"),
    (
        "intruder.diameter_ratio",
        "σ",
        "(0, 1e100]; it fits in the channel",
    ),
    ("intruder.height", "L", "[-1, 1]"),
    ("intruder.inertia", "1", "(0, 1]"),
    ("intruder.mass_ratio", "m", "(0, 1e100]"),
    ("mixture.area_share", "1", "(0, 1)"),
    (
        "mixture.diameter_ratio",
        "σ",
        "(0, 1e100]; it fits in the channel",
    ),
    ("mixture.inertia", "1", "(0, 1]"),
    ("mixture.mass_ratio", "m", "(0, 1e100]"),
    ("output.trajectory.every", "t_r", "(0, ∞)"),
    ("run.checkpoint_every", "t_r", "(0, ∞)"),
    ("run.duration", "t_r", "(0, 1e100]"),
    ("run.phase_bins", "bins", "[0, ∞)"),
    (
        "run.profile_window",
        "t_r",
        "[0, 1e100]; 0 ≤ start < end ≤ duration",
    ),
    (
        "run.sample_interval",
        "t_r",
        "(0, 1e100]; at most 10⁷ samples",
    ),
    ("run.seed", "1", "[0, 1.8e19]"),
    ("run.strip", "σ", "[0.01, 1e100]; at most 2L"),
    ("run.temperature", "u_s²", "(0, 1e100]"),
    ("run.tracers", "disks", "[0, ∞); at most the flow disks"),
    ("wall_speed.after", "u_s", "[-1e100, 1e100]"),
    ("wall_speed.at", "t_r", "[0, 1e100]"),
    ("wall_speed.before", "u_s", "[-1e100, 1e100]"),
    ("wall_speed.omega_td", "1", "(0, 1e100]"),
    ("wall_speed.speed", "u_s", "[-1e100, 1e100]"),
    ("wall_speed.u_rms", "u_s", "[-1e100, 1e100]"),
    (
        "wall_speed.updates_per_period",
        "updates",
        "[6.283185307179586, ∞)",
    ),
];

/// Chute scenes: lengths in the disk diameter `D`, times in `√(D/g)`, speeds in `√(gD)`.
const CHUTE: &[(&str, &str, &str)] = &[
    ("chute.angle", "rad", "[0, 1.5)"),
    ("chute.base_friction", "1", "[0, ∞)"),
    ("chute.base_restitution", "1", "[0, 1]"),
    ("chute.base_tangential_restitution", "1", "[-1, 1]"),
    ("chute.bump_diameter", "D", "[0, 1e100]"),
    ("chute.bump_gap", "D", "[0, 1e100]"),
    ("chute.friction", "1", "[0, ∞)"),
    ("chute.g_min", "√(gD)", "(0, 1e100]; not with chute.tc"),
    ("chute.grid_height", "D", "(0, 1e100]"),
    ("chute.holdup", "disks per D", "(0, 1e100]"),
    ("chute.inertia", "1", "(0, 1]"),
    (
        "chute.length",
        "D",
        "(0, 1e100]; a whole number of bump pitches",
    ),
    ("chute.restitution", "1", "[0, 1]"),
    ("chute.sidewalls.friction", "1", "[0, ∞)"),
    ("chute.sidewalls.rate", "per √(D/g)", "(0, ∞)"),
    ("chute.sidewalls.retardation", "g", "[0, ∞)"),
    ("chute.tangential_restitution", "1", "[-1, 1]"),
    ("chute.tc", "√(D/g)", "(0, 1e100]"),
    ("experiment.diameter_m", "m", "(0, 1e100]"),
    ("experiment.gravity", "m/s²", "(0, 1e100]"),
    ("output.trajectory.every", "√(D/g)", "(0, ∞)"),
    ("run.bin", "D", "(0, 1e100]"),
    ("run.checkpoint_every", "√(D/g)", "(0, ∞)"),
    ("run.duration", "√(D/g)", "(0, 1e100]"),
    ("run.initial_flow", "√(gD)", "(-1e6, 1e6)"),
    ("run.profile_height", "D", "(0, 1e100]"),
    (
        "run.profile_window",
        "√(D/g)",
        "[0, 1e100]; 0 ≤ start < end ≤ duration",
    ),
    (
        "run.sample_interval",
        "√(D/g)",
        "(0, 1e100]; at most the duration",
    ),
    ("run.seed", "1", "[0, 1.8e19]"),
    ("run.temperature", "gD", "(0, 1e100]"),
];

/// The units and ranges of `kind`'s keys (beyond the shared ones).
fn annotations(kind: Kind) -> &'static [(&'static str, &'static str, &'static str)] {
    match kind {
        Kind::Periodic => PERIODIC,
        Kind::Couette => COUETTE,
        Kind::Chute => CHUTE,
    }
}

/// The unit and range the tables give `key` of `kind`, if any.
pub fn annotation(kind: Kind, key: &str) -> Option<(&'static str, &'static str)> {
    annotations(kind)
        .iter()
        .chain(SHARED)
        .find(|(k, _, _)| *k == key)
        .map(|&(_, u, r)| (u, r))
}

/// The keys the tables annotate for `kind` (for the test that each is a key of the scene).
pub fn annotated(kind: Kind) -> impl Iterator<Item = &'static str> {
    annotations(kind).iter().chain(SHARED).map(|(k, _, _)| *k)
}

/// The schema of the scene type of `kind`, as its serde definition and doc comments give it.
pub fn scene_schema(kind: Kind) -> serde_json::Value {
    let s = match kind {
        Kind::Periodic => schemars::schema_for!(crate::scenes::periodic::PeriodicScene),
        Kind::Couette => schemars::schema_for!(crate::scenes::couette::CouetteScene),
        Kind::Chute => schemars::schema_for!(crate::scenes::chute::ChuteScene),
    };
    s.as_value().clone()
}

/// Every scene key of `kind`, with its unit and range.
pub fn scene_keys(kind: Kind) -> Vec<Key> {
    schema::entries(&scene_schema(kind))
        .into_iter()
        .map(
            |Entry {
                 key,
                 kind: ty,
                 default,
                 doc,
             }| {
                let (unit, range) = annotation(kind, &key).unwrap_or(("", ""));
                Key {
                    key,
                    kind: ty,
                    unit,
                    default,
                    range,
                    doc,
                }
            },
        )
        .collect()
}
