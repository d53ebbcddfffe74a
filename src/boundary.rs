//! Boundary conditions of the box: periodic, and Lees–Edwards shear.

use crate::geometry::Vec2;

/// A boundary condition of the rectangular box `[0, Lx) × [0, Ly)`, periodic in x.
///
/// The engine is generic over it, so an unsheared box compiles without any shear code.
pub trait Boundary: Clone + std::fmt::Debug + Send + Sync + 'static {
    /// Whether image rows slide (Lees–Edwards); enables sliding cell rows and row-slide events.
    const SHEARED: bool;
    /// Box size `[Lx, Ly]`.
    fn size(&self) -> Vec2;
    /// Velocity `U` of the image row above the box relative to the box (0 if unsheared).
    fn shear_velocity(&self) -> f64;
    /// Shear rate `γ = U / Ly`.
    fn shear_rate(&self) -> f64 {
        self.shear_velocity() / self.size()[1]
    }
    /// Mean streaming velocity `u_x(y)` imposed by the boundary, zero at the centre line.
    fn streaming_velocity(&self, y: f64) -> f64 {
        if Self::SHEARED {
            self.shear_rate() * (y - 0.5 * self.size()[1])
        } else {
            0.0
        }
    }
}

/// Fully periodic box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Periodic {
    /// Box size `[Lx, Ly]`.
    pub size: Vec2,
}

impl Boundary for Periodic {
    const SHEARED: bool = false;
    fn size(&self) -> Vec2 {
        self.size
    }
    fn shear_velocity(&self) -> f64 {
        0.0
    }
}

/// Lees–Edwards box: the image row above moves with `+U x̂` and is displaced by `Δ(t) = U t mod Lx`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeesEdwards {
    /// Box size `[Lx, Ly]`.
    pub size: Vec2,
    /// Velocity jump `U` between image rows.
    pub shear_velocity: f64,
}

impl Boundary for LeesEdwards {
    const SHEARED: bool = true;
    fn size(&self) -> Vec2 {
        self.size
    }
    fn shear_velocity(&self) -> f64 {
        self.shear_velocity
    }
}

/// Folds `x` into `[0, l)`.
#[inline(always)]
pub fn fold(x: f64, l: f64) -> f64 {
    let y = x - l * (x / l).floor();
    if y >= l { y - l } else { y }
}

/// Folds `x` into `[-l/2, l/2)`.
#[inline(always)]
pub fn fold_centered(x: f64, l: f64) -> f64 {
    x - l * (x / l).round()
}
