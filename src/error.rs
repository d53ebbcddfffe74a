//! The crate's error type: every failure a user can cause is one of these, never a panic.

use std::path::PathBuf;

/// Errors reported by scenes, the engine, and the analysis.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene value is out of its allowed range or of the wrong kind.
    #[error("scene key `{key}` = {value}: {allowed}")]
    Scene {
        /// Dotted key, e.g. `collision.restitution`.
        key: String,
        /// The offending value as written.
        value: String,
        /// What is allowed instead.
        allowed: String,
    },
    /// The scene file could not be parsed.
    #[error("scene {source_name}: {message}")]
    SceneSyntax {
        /// File name or `<bundled>`.
        source_name: String,
        /// Parser message (names the line and key).
        message: String,
    },
    /// The requested packing cannot be built.
    #[error("infeasible initial condition: {0}")]
    InfeasiblePacking(String),
    /// Particles given to the engine are invalid (overlap, outside the box, non-finite).
    #[error("invalid particles: {0}")]
    InvalidState(String),
    /// An inelastic collapse: a few particles collide infinitely often in finite time.
    #[error(
        "inelastic collapse at t = {time:.6e}: particles {particles:?} collided {collisions} times \
         in a row less than {interval:.3e} apart. Hard disks with constant restitution {restitution} \
         collapse here; protect the run with the TC model (a duration of e.g. {suggested_tc:.3e}) \
         or a speed threshold{keys}"
    )]
    Collapse {
        /// Time of the collision that tripped the detector.
        time: f64,
        /// Particle ids involved.
        particles: Vec<u32>,
        /// Consecutive rapid collisions seen.
        collisions: u32,
        /// The interval below which a collision counts as rapid.
        interval: f64,
        /// Restitution in force.
        restitution: f64,
        /// A TC duration of about 1e-4 mean free times.
        suggested_tc: f64,
        /// The scene keys of those remedies (empty from the engine; see
        /// [`Error::naming_keys`]).
        keys: String,
    },
    /// Simulated time stopped advancing while events went on (see
    /// [`crate::engine::stall`]).
    #[error(
        "simulation stalled at t = {time:.6e}: {events} events advanced the time by only \
         {ratio:.1e} of what the state's collision, crossing and wall time scales predict \
         (twice in a row below 1e-4); most active particles {particles:?}{place}. {advice}{keys}"
    )]
    Stall {
        /// Time at which the watchdog fired.
        time: f64,
        /// Particle events in the last window.
        events: u64,
        /// Simulated over predicted time in that window.
        ratio: f64,
        /// Ids of the particles whose velocity changed most often.
        particles: Vec<u32>,
        /// Where the most active particle is (and its wall, if any).
        place: String,
        /// What to change, in engine terms.
        advice: String,
        /// The scene keys of those quantities (empty from the engine; see
        /// [`Error::naming_keys`]).
        keys: String,
    },
    /// The event limit set with `Simulation::set_event_limit` (scene key
    /// `engine.max_events`) was reached; run drivers end the run there, marked incomplete.
    #[error("event limit reached after {events} events")]
    EventLimit {
        /// Events executed.
        events: u64,
    },
    /// The deadline set with `Simulation::set_deadline` (the hard end of the scene key
    /// `run.max_wall_minutes`) passed inside a stretch; run drivers end the run there, marked
    /// incomplete.
    #[error("wall-clock deadline passed after {events} events")]
    WallLimit {
        /// Events executed.
        events: u64,
    },
    /// The calendar is empty: no particle will ever have another event.
    #[error("no future events: every particle is at rest relative to its cell and neighbours")]
    NoEvents,
    /// The run was interrupted by the user.
    #[error("interrupted")]
    Interrupted,
    /// Invalid input data for an analysis.
    #[error("{0}")]
    Input(String),
    /// A run checkpoint cannot be used (damaged, of another version, or missing).
    #[error("checkpoint {path}: {reason}")]
    Checkpoint {
        /// The file or folder.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// Another run holds the run folder (see [`crate::runner::lock`]).
    #[error(
        "{dir} is in use by another run ({holder}): wait for it to end, or give this run \
         another folder (--out)"
    )]
    Locked {
        /// The run folder.
        dir: PathBuf,
        /// Who holds it, as its lock file says: `pid 4242 on host node17`.
        holder: String,
    },
    /// File system error with the path involved.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// A scene kind's keys for the remedies of collapse and stall errors.
#[derive(Clone, Copy, Debug)]
pub struct RemedyKeys {
    /// The TC model's duration.
    pub tc: &'static str,
    /// The speed threshold, if the scene kind has one.
    pub speed_threshold: Option<&'static str>,
    /// The disks' restitution.
    pub restitution: &'static str,
    /// The walls' restitution, if the scene kind has walls.
    pub wall_restitution: Option<&'static str>,
}

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for a [`Error::Scene`] error.
    pub fn scene(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        Error::Scene {
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// A collapse or stall error with the scene keys that set the remedies its advice names
    /// (the TC duration, the speed threshold if the scene kind has one, the restitutions);
    /// other errors unchanged. The engine speaks of quantities, scenes of keys.
    pub fn naming_keys(self, keys: &RemedyKeys) -> Self {
        let list = |wall: bool| {
            let mut k = vec![format!("TC duration `{}`", keys.tc)];
            if let Some(g) = keys.speed_threshold {
                k.push(format!("speed threshold `{g}`"));
            }
            k.push(format!("restitution `{}`", keys.restitution));
            if let (true, Some(w)) = (wall, keys.wall_restitution) {
                k.push(format!("wall restitution `{w}`"));
            }
            format!(" (scene keys: {})", k.join(", "))
        };
        let mut e = self;
        match &mut e {
            Error::Collapse { keys: k, .. } => *k = list(false),
            Error::Stall { keys: k, place, .. } => *k = list(place.contains("wall")),
            _ => {}
        }
        e
    }

    /// Wraps an I/O error with its path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
