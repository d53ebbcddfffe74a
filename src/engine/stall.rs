//! The stall watchdog: stops a run whose simulated time all but stops while events go on.
//!
//! At every clock rebase (every `rebase_every` events per particle, at least 1000 events) the
//! engine compares the simulated time the window took with the time its particle events
//! (collisions, wall contacts, cell crossings, re-predictions; not the clock's own slides,
//! wall updates and rebases) should have taken at the rate the state's time scales allow:
//! `R = N [3 ω_E + 2 (⟨|v_x|⟩ + u_f)/w + ⟨|v_y|⟩/h]`, with `ω_E` Enskog's collision frequency
//! at the global density and at `T + (γ̇ σ)²` (so a cold sheared gas is not mistaken for a
//! stalled one), `u_f` the fastest imposed frame speed (shear or walls), `w × h` the cell.
//! `R` bounds the rate of a healthy run from above: crossings and wall re-checks are bounded
//! by the speeds; collisions exceed Enskog's rate only inside clusters, by at most
//! `χ(ν_local)/χ(ν)` (≤ 50 for any unjammed local packing, ν_local ≤ 0.89) times the
//! equation-of-state error of `χ` near jamming (≤ 3) and a window's fluctuation (≤ 2).
//! A window that took less than [`STALL_RATIO`] = 1e-4 of the predicted time — over 30 times
//! below that worst healthy case — is suspect; two suspect windows in a row are a stall. A
//! true stall (Zeno sequence, inelastic collapse spread over many particles or walls, zero
//! relative speeds at contact) shrinks the windows geometrically, so it trips the watchdog
//! within a few windows whatever the threshold; the threshold only has to clear healthy runs.

/// Smallest accepted ratio of simulated to predicted time over a window.
pub const STALL_RATIO: f64 = 1e-4;

/// The watchdog's state between rebases (saved in checkpoints).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct StallWatch {
    /// Particle events counted at the last check.
    events: u64,
    /// Rate bound at the last check (events per unit time).
    rate: f64,
    /// Smallest ratio of simulated to predicted time seen.
    slowest: f64,
    /// Velocity-change counters per particle when the current suspect window began.
    suspect: Option<Vec<u32>>,
}

impl Default for StallWatch {
    fn default() -> Self {
        Self {
            events: 0,
            rate: 0.0,
            slowest: f64::INFINITY,
            suspect: None,
        }
    }
}

/// What a check found.
pub(crate) enum Verdict {
    /// Time advanced as expected (or the window was too short to judge).
    Fine,
    /// The first slow window: the caller should record the counters.
    Suspect,
    /// A second slow window in a row: the counters recorded at the first one.
    Stalled {
        /// Counters when the first slow window began.
        counters: Vec<u32>,
        /// Events of the window.
        events: u64,
        /// Ratio of simulated to predicted time.
        ratio: f64,
    },
}

/// Windows with fewer particle events are not judged.
const MIN_EVENTS: u64 = 1000;

impl StallWatch {
    /// Starts watching at the current counts and rate bound.
    pub fn start(events: u64, rate: f64) -> Self {
        Self {
            events,
            rate,
            ..Self::default()
        }
    }

    /// Judges a window that ended with `events` particle events in all and took simulated
    /// time `elapsed`, when the state now allows at most `rate` events per unit time.
    pub fn judge(&mut self, events: u64, elapsed: f64, rate: f64) -> Verdict {
        let window = events.saturating_sub(self.events);
        let bound = self.rate.max(rate);
        self.events = events;
        self.rate = rate;
        if window < MIN_EVENTS || bound.is_nan() || bound <= 0.0 {
            return Verdict::Fine;
        }
        let ratio = elapsed * bound / window as f64;
        self.slowest = self.slowest.min(ratio);
        if ratio >= STALL_RATIO {
            self.suspect = None;
            return Verdict::Fine;
        }
        match self.suspect.take() {
            None => Verdict::Suspect,
            Some(counters) => Verdict::Stalled {
                counters,
                events: window,
                ratio,
            },
        }
    }

    /// Records the counters at the start of a suspect window.
    pub fn suspect(&mut self, counters: Vec<u32>) {
        self.suspect = Some(counters);
    }

    /// Smallest ratio of simulated to predicted time over the windows judged so far
    /// (`∞` before the first).
    pub fn slowest(&self) -> f64 {
        self.slowest
    }
}
