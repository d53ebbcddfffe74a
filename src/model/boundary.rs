//! Boundary conditions of the box: periodic, Lees–Edwards shear, walls and chutes.

use crate::model::geometry::Vec2;
use crate::model::wall::{Chute, Wall, Walls};

/// A boundary condition of the rectangular box `[0, Lx) × [0, Ly)`, periodic in x.
///
/// The engine is generic over it, so an unsheared box compiles without any shear code.
pub trait Boundary:
    Clone + std::fmt::Debug + Send + Sync + serde::Serialize + serde::de::DeserializeOwned + 'static
{
    /// Whether image rows slide (Lees–Edwards); enables sliding cell rows and row-slide events.
    const SHEARED: bool;
    /// Whether the box has walls at `y = 0` and `y = Ly` instead of being periodic in y;
    /// enables wall events. Boxes without walls compile without any wall code.
    const WALLS: bool = false;
    /// Whether a uniform acceleration acts on every disk (free flights are parabolas);
    /// boxes without it compile without any gravity code.
    const GRAVITY: bool = false;
    /// Box size `[Lx, Ly]`.
    fn size(&self) -> Vec2;
    /// The uniform acceleration `g` of every disk (`[0, 0]` without gravity).
    fn gravity(&self) -> Vec2 {
        [0.0; 2]
    }
    /// Velocity `U` of the image row above the box relative to the box (0 if unsheared).
    fn shear_velocity(&self) -> f64;
    /// The bottom and top walls (empty without walls).
    fn walls(&self) -> &[Wall] {
        &[]
    }
    /// The band `[y_lo, y_hi]` where centres of disks up to `max_radius` can be placed at
    /// the start without touching a wall.
    fn placement_band(&self, max_radius: f64) -> [f64; 2] {
        let _ = max_radius;
        [0.0, self.size()[1]]
    }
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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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

/// Round to nearest (ties to even) without a libm call: adding and subtracting 1.5·2⁵² leaves
/// the integer part, exactly, for |x| < 2⁵¹. Falls back to `f64::round` beyond.
#[inline(always)]
pub fn round_fast(x: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    if x.abs() < 2_251_799_813_685_248.0 {
        (x + MAGIC) - MAGIC
    } else {
        x.round()
    }
}

/// `floor` without a libm call (see [`round_fast`]).
#[inline(always)]
pub fn floor_fast(x: f64) -> f64 {
    let r = round_fast(x);
    if r > x { r - 1.0 } else { r }
}

/// Folds `x` into `[0, l)`.
#[inline(always)]
pub fn fold(x: f64, l: f64) -> f64 {
    if (0.0..l).contains(&x) {
        return x;
    }
    let y = x - l * floor_fast(x / l);
    if y >= l {
        y - l
    } else if y < 0.0 {
        y + l
    } else {
        y
    }
}

/// Folds `x` into `[-l/2, l/2]`.
#[inline(always)]
pub fn fold_centered(x: f64, l: f64) -> f64 {
    if x.abs() <= 0.5 * l {
        return x;
    }
    x - l * round_fast(x / l)
}

impl Boundary for Walls {
    const SHEARED: bool = false;
    const WALLS: bool = true;
    fn size(&self) -> Vec2 {
        self.size
    }
    fn shear_velocity(&self) -> f64 {
        0.0
    }
    fn walls(&self) -> &[Wall] {
        &self.walls
    }
    fn placement_band(&self, max_radius: f64) -> [f64; 2] {
        let lo = self.walls[0].reach(max_radius);
        let hi = self.size[1] - self.walls[1].reach(max_radius);
        [lo, hi]
    }
}

impl Boundary for Chute {
    const SHEARED: bool = false;
    const WALLS: bool = true;
    const GRAVITY: bool = true;
    fn size(&self) -> Vec2 {
        self.size
    }
    fn gravity(&self) -> Vec2 {
        self.gravity
    }
    fn shear_velocity(&self) -> f64 {
        0.0
    }
    fn walls(&self) -> &[Wall] {
        std::slice::from_ref(&self.base)
    }
    fn placement_band(&self, max_radius: f64) -> [f64; 2] {
        [self.base.reach(max_radius), self.size[1] - max_radius]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_rounding_and_folding_agree_with_libm() {
        let values = [
            0.0,
            0.49999999999999994,
            0.5,
            1.5,
            2.5,
            -0.5,
            -1.5,
            -2.7,
            3.2,
            1e17,
            -1e17,
            123456.789,
        ];
        for &x in &values {
            assert_eq!(floor_fast(x), x.floor(), "floor {x}");
            assert_eq!(round_fast(x), x.round_ties_even(), "round {x}");
        }
        for &x in &[-3.5, -1e-18, 0.0, 0.7, 1.0, 7.3, 1e12] {
            let f = fold(x, 2.0);
            assert!((0.0..2.0).contains(&f), "fold {x} -> {f}");
            assert!(((x - f) / 2.0 - ((x - f) / 2.0).round()).abs() < 1e-9);
            let c = fold_centered(x, 2.0);
            assert!((-1.0..=1.0).contains(&c), "centered {x} -> {c}");
        }
    }
}
