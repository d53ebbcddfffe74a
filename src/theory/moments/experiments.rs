//! The two chute experiments Strumendo & Canu compare with (their Tables I and II): Azanza, Chevoir & Moucheront (1999) and Drake (1991), as dimensionless chute problems.

use super::chute::{Base, ChuteProblem};
use crate::error::{Error, Result};
use serde::Serialize;

/// An experiment of the paper's Tables I–II.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Experiment {
    /// Azanza, Chevoir & Moucheront, J. Fluid Mech. 400, 199 (1999): 3 mm steel beads at 23°.
    Azanza,
    /// Drake, J. Fluid Mech. 225, 121 (1991): 6 mm cellulose acetate beads, dilute flow.
    Drake,
}

/// An experiment's problem and the scales that turn its units back into SI.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Setup {
    /// The problem in units of `D` and `g` (heights from `y_b`).
    #[serde(skip)]
    pub problem: ChuteProblem,
    /// Grain diameter (m).
    pub diameter: f64,
    /// Grain density (kg/m³).
    pub density: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// The boundary height above the base, `y_b/D`, where the paper takes its values.
    pub base_height: f64,
    /// `b_xy(y_b)` of Table I (the paper's value, adjusted so that `b_xy` vanishes at its
    /// layer's top).
    pub table_b_xy: f64,
}

impl Experiment {
    /// Every experiment, in the paper's order.
    pub const ALL: [Experiment; 2] = [Experiment::Azanza, Experiment::Drake];

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Experiment::Azanza => "azanza",
            Experiment::Drake => "drake",
        }
    }

    /// The experiment of a command-line name.
    pub fn parse(name: &str) -> Result<Self> {
        Experiment::ALL
            .into_iter()
            .find(|e| e.name() == name)
            .ok_or_else(|| {
                Error::Input(format!(
                    "unknown experiment '{name}': azanza (Azanza et al. 1999) or drake (Drake 1991)"
                ))
            })
    }

    /// The paper's problem in `dim` dimensions (3: as the paper; 2: the same boundary values
    /// for disks, the area fraction from the volume fraction by Campbell & Brennen's
    /// conversion and `b_xx = −b_yy`).
    pub fn setup(self, dim: usize) -> Setup {
        // Table I: ν, T (m²/s²), u_x (m/s), b_yy, b_xx, b_xy at y_b; Table II: e, θ, D, ρ_p.
        let (nu, t, u, byy, bxx, bxy, e, angle, d, rho, yb) = match self {
            Experiment::Azanza => (
                0.027, 0.145, 1.432, -0.026, 0.052, -0.337, 0.95, 0.401, 3e-3, 7800.0, 10.5,
            ),
            Experiment::Drake => (
                0.034, 0.265, 3.210, -0.058, 0.116, -0.525, 0.84, 0.746, 6e-3, 1319.0, 12.0,
            ),
        };
        let g = 9.81;
        let gd = g * d;
        let solid_fraction = if dim == 2 {
            (nu * 3.0 * std::f64::consts::PI.sqrt() / 4.0).powf(2.0 / 3.0)
        } else {
            nu
        };
        Setup {
            problem: ChuteProblem {
                dim,
                angle,
                restitution: e,
                base: Base {
                    solid_fraction,
                    temperature: t / gd,
                    velocity: u / gd.sqrt(),
                    b_xx: if dim == 2 { -byy } else { bxx },
                    b_yy: byy,
                    b_xy: Some(bxy),
                },
                height: 30.0,
                plate_friction: 0.0,
                plate_retardation: 0.0,
            },
            diameter: d,
            density: rho,
            gravity: g,
            base_height: yb,
            table_b_xy: bxy,
        }
    }
}
