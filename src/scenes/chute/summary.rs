//! What a chute run reports: its samples, height profiles and summary.

use crate::measure::stats::Estimate;
use crate::theory::moments::chute::{Base, Stop};
use serde::{Deserialize, Serialize};

/// One sample of the whole flow.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ChuteSample {
    /// Time (`√(D/g)`).
    pub time: f64,
    /// Mean velocity along the chute, `P_x / N`.
    pub flow_velocity: f64,
    /// Kinetic energy per disk.
    pub kinetic_energy: f64,
    /// Work of gravity per disk since the start.
    pub gravity_work: f64,
    /// Energy dissipated per disk since the start.
    pub dissipated: f64,
    /// Height of the centre of mass.
    pub centre_height: f64,
}

/// Profiles against height over the window: pooled means, errors from the spread of
/// [`BLOCKS`](super::scene::BLOCKS) sub-windows.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct HeightProfile {
    /// Bin centres (in `D`, above the bumps' centre line).
    pub y: Vec<f64>,
    /// Solid fraction: the share of the bin's area covered by disks.
    pub solid_fraction: Vec<Estimate>,
    /// Mean velocity along the chute.
    pub velocity_x: Vec<Estimate>,
    /// Mean velocity normal to the base (0 in steady flow).
    pub velocity_y: Vec<Estimate>,
    /// Second moments of the velocity fluctuations `⟨δv_x²⟩`, `⟨δv_y²⟩`, `⟨δv_x δv_y⟩`.
    pub m_xx: Vec<Estimate>,
    /// `⟨δv_y²⟩`.
    pub m_yy: Vec<Estimate>,
    /// `⟨δv_x δv_y⟩`.
    pub m_xy: Vec<Estimate>,
    /// `M_yy / M_xx`.
    pub anisotropy: Vec<Estimate>,
    /// Granular temperature `T = (M_xx + M_yy)/2`.
    pub temperature: Vec<Estimate>,
    /// Rough disks: the mean spin `⟨ω⟩` (in `√(g/D)`); empty for smooth disks.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub spin: Vec<Estimate>,
    /// Rough disks: the rotational temperature `I (⟨ω²⟩ − ⟨ω⟩²)`; empty for smooth disks.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rotational_temperature: Vec<Estimate>,
    /// Kinetic stress `ρ M` (`[xx, xy, yy]`; `ρ` = disks per unit area, unit mass).
    pub kinetic_stress: Vec<[Estimate; 3]>,
    /// Collisional stress: each collision's `r_a J_b` spread over the bins its line of
    /// centres crosses (Irving–Kirkwood), per unit area and time (`[xx, xy, yy]`); a base
    /// contact counts as a collision with a partner at the contact point (the line from there
    /// to the disk's centre), so above the bumps' tops the stress is the whole of it.
    pub collisional_stress: Vec<[Estimate; 3]>,
    /// The third moments of the fluctuations `M_yxx = ⟨C_y C_x²⟩` and `M_yyy = ⟨C_y³⟩` (disks
    /// whose centre is in the bin): the fluxes of the second moments, `ρ M_yii`.
    #[serde(default)]
    pub third_moments: Vec<[Estimate; 2]>,
    /// The collisional source of the second moments `χ(m C_i C_j)` (`[xx, yy, xy]`): the
    /// change of `C_i C_j` at the disk–disk collisions whose contact point is in the bin, each
    /// disk's fluctuation about the mean velocity at its own centre, per unit area and time.
    #[serde(default)]
    pub collisional_source: Vec<[Estimate; 3]>,
    /// Disks per unit length whose centre is above height y, averaged over the bin: in
    /// steady flow the total stress (averaged over the bin likewise) carries their weight,
    /// `−P_xy = g sin θ · load` and `P_yy = g cos θ · load`.
    pub load: Vec<f64>,
}

/// A chute run's results in one place (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ChuteSummary {
    /// The run itself: scene, completeness, size, time, events, cost, warnings.
    #[serde(flatten)]
    pub run: crate::runner::summary::SummaryCore,
    /// Inclination (rad).
    pub angle: f64,
    /// Disks per unit length.
    pub holdup: f64,
    /// Disk–disk restitution.
    pub restitution: f64,
    /// Profile window.
    pub window: [f64; 2],
    /// `"steady"` (`|dU/dt|` within three errors of 0 over the window), `"accelerating"`,
    /// `"decelerating"`, or `"undetermined"` (too few samples).
    pub verdict: String,
    /// Mean flow velocity over the window.
    pub flow_velocity: Estimate,
    /// Rough disks: the rotational temperature `T_rot = Σ I (ω − ⟨ω⟩)²/N` of all disks over
    /// the window (in `gD`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotational_temperature: Option<Estimate>,
    /// `dU/dt` over the window (linear fit to the blocks' means), with its error.
    pub acceleration: Estimate,
    /// Mean power of gravity per disk over the window.
    pub gravity_power: Estimate,
    /// Mean dissipation rate per disk over the window.
    pub dissipation_rate: Estimate,
    /// `(power − dissipation)/power` over the window (0 in steady flow), error from the blocks.
    pub energy_imbalance: Estimate,
    /// Largest `|K(t) − K(0) − W_g + D|` over the run, relative to `K(0) + W_g` (round-off).
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub energy_residual: f64,
    /// Share of the dissipation at the base.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub base_dissipation_share: f64,
    /// Tangential force of the base over the weight's component along the chute, averaged over the
    /// window (1 in steady flow without sidewalls: the base carries the whole tangential weight).
    pub base_friction_ratio: Estimate,
    /// With sidewalls: the plates' force along the chute over the weight's component along it
    /// (in steady flow `base_friction_ratio + plate_friction_ratio` = 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plate_friction_ratio: Option<Estimate>,
    /// With sidewalls: the share of the dissipation the plates took.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plate_dissipation_share: Option<f64>,
    /// Mean velocity of the disks touching or next to the base (centres within half a
    /// diameter of contact).
    pub slip_velocity: Estimate,
    /// Height where the solid fraction falls through 0.1 (upper layer), `NaN` if it does not.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub height_at_0_1: f64,
    /// Temperature, velocity and `M_yy/M_xx` at that height (interpolated).
    pub at_0_1: [Estimate; 3],
    /// Decay length of the solid fraction above its maximum (fit of ln ν over 0.01–0.2).
    pub decay_length: Estimate,
    /// Smallest `M_yy/M_xx` over bins with 0.02 < ν < 0.3 above the maximum (`NaN`: none).
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub anisotropy_min: f64,
    /// Largest `M_yy/M_xx` over those bins.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub anisotropy_max: f64,
    /// Results in SI units where the scene names the experiment: `[T (m²/s²), u_x (m/s)]` at
    /// the height above, and the velocity scale `√(gD)` (m/s); absent where ν never falls
    /// through 0.1.
    pub si: Option<[f64; 3]>,
    /// The method of moments (2D) from the run's state where the solid fraction falls
    /// through 0.1, beside the run's profiles above it.
    #[serde(default)]
    pub moments: Option<MomentsBlock>,
}

/// A chute run's outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct ChuteRunOutput {
    /// The summary.
    pub summary: ChuteSummary,
    /// One row per sample.
    pub series: Vec<ChuteSample>,
    /// Profiles against height over the window.
    pub profile: HeightProfile,
    /// The method of moments' profiles above the boundary height (heights from there), if
    /// the run has a layer that dilute.
    pub theory: Option<crate::theory::moments::chute::ChuteProfile>,
    /// Per profile bin, the method of moments at the run's local state: the source
    /// `[χ_xx, χ_yy, χ_xy]` and the closure's `[M_yxx, M_yyy]` (`NaN` where not computed).
    pub closure: Vec<[f64; 5]>,
}

/// The prediction and the run at one height.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MomentsPoint {
    /// Height (in `D`, the run's).
    pub y: f64,
    /// The theory's solid fraction, `u_x`, `T` and `M_yy/M_xx`.
    pub predicted: [f64; 4],
    /// The run's (interpolated between bin centres, with the larger of the two bins' errors).
    pub measured: [Estimate; 4],
}

/// The `moments` block of a chute summary (see [`crate::theory::moments::chute`] and `super::moments`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MomentsBlock {
    /// `"solved"`, or why there is no prediction (no layer as dilute as 0.1, or the profile left
    /// the realizable states: the height and the condition).
    pub status: String,
    /// The boundary height `y_b`, where the run's solid fraction falls through 0.1.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub base_height: f64,
    /// The boundary state taken from the run there: its solid fraction, `T`, `u_x` and
    /// `b_yy` (from `M_yy/M_xx`, `b_xx = −b_yy`); gradients of `T` and `b` zero (as the paper
    /// takes them), and `b_xy` with no load on the layer's top (the run has none); with
    /// sidewalls the run's `measured_b_xy` (the plates carry part of the layer, so the
    /// no-load value does not hold), and the plates' loss terms in the equations.
    pub base: Option<Base>,
    /// `b_xy` used at `y_b`: `−tan θ (1 + 2b_yy)`, with sidewalls `measured_b_xy`.
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub base_b_xy: f64,
    /// The run's kinetic `b_xy = M_xy/T` at `y_b` (its collisional stress carries the rest of
    /// the weight above).
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub measured_b_xy: f64,
    /// Where the integration ended (2 `D` above the run's top, the highest bin with solid
    /// fraction above 10⁻³, unless the layer empties or leaves the realizable states first).
    #[serde(deserialize_with = "crate::io::number_or_null")]
    pub top: f64,
    /// Why the integration stopped there.
    pub stop: Option<Stop>,
    /// Disks per unit length above `y_b`: the theory's `P_yy(y_b)/(g cos θ)` and the run's.
    pub load: [f64; 2],
    /// The prediction beside the run at 0.5, 1, 2, 4 and 8 `D` above `y_b` (where the run has
    /// disks).
    pub points: Vec<MomentsPoint>,
    /// The closure against the run's own collisions and third moments, in the upper layer at
    /// the bins nearest to solid fractions 0.3, 0.2, 0.1, 0.05 and 0.02.
    #[serde(default)]
    pub closure: Vec<ClosurePoint>,
    /// Wall seconds the theory took (the profile and the closure).
    pub wall_seconds: f64,
}

/// The closure at one bin: what the run measured beside what the method of moments gives at
/// the run's own local state there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ClosurePoint {
    /// Bin centre (in `D`).
    pub y: f64,
    /// The run's solid fraction there.
    pub solid_fraction: f64,
    /// The measured collisional source `χ(m C_i C_j)`, `[xx, yy, xy]` (per unit area and time).
    pub source: [Estimate; 3],
    /// The source of the truncated Hermite distribution with the bin's `n`, `M`, `g₀` and
    /// gradients (quadrature, gradient terms and own-centre fluctuations on).
    pub source_model: [f64; 3],
    /// The measured third moments `[M_yxx, M_yyy]`.
    pub third_moments: [Estimate; 2],
    /// The elementary closure's `−K̄ τ M_yy ∂M_ii/∂y` (`K̄` = 1, `τ` of the truncated
    /// distribution, dilute) with the bin's measured gradients.
    pub third_moments_model: [f64; 2],
}
