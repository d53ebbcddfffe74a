//! Wall-driven Couette flows (Babic; the intruder study): scenes in channel units, runs, strip profiles.
//!
//! Units: flow-disk diameter `σ = 1` and mass `m = 1`; the wall-speed scale `u_s` (the steady
//! or final speed, or `u_rms` of a cyclic flow) sets Babic's scales `w_s = σ u_s/(L√η)`,
//! `t_r = L/(√η u_s)`, `t_d = L³√η/(σ² u_s)` with `η = 1 − e`. The top wall moves at
//! `+u_w(t)`, the bottom one at `−u_w(t)`; the channel coordinate `y` runs from `−L` to `L`
//! between the walls' contact lines (bump centres at `±[L + (σ + d)/2]`).

mod output;
mod profiles;
mod run;
pub(crate) mod scene;
mod summary;

pub use output::write;
pub use run::{resume, run, run_probed};
pub use scene::{
    CASE_I, Channel, CouetteRun, CouetteScene, IntruderSpec, MixtureSpec, Scales, SpeedSpec,
};
pub use summary::{
    CouetteRunOutput, CouetteSummary, Profile, TheoryNumbers, TheoryProfile, WidthAverage,
};
