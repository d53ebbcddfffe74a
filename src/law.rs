//! Collision laws: how much normal relative velocity a collision restores.

/// The restitution rule of a collision. The engine is generic over it, so that laws that
/// need no per-particle history (elastic, speed threshold) carry none.
pub trait CollisionLaw:
    Clone + std::fmt::Debug + Send + Sync + serde::Serialize + serde::de::DeserializeOwned + 'static
{
    /// Whether the law needs each particle's last collision time.
    const TRACKS_HISTORY: bool;
    /// Whether the law can produce an inelastic collapse (so the engine must watch for one).
    const CAN_COLLAPSE: bool;
    /// Restitution for a collision with normal speed `gn`, `since_i`/`since_j` after the
    /// partners' previous collisions (`+∞` when not tracked).
    fn restitution(&self, gn: f64, since_i: f64, since_j: f64) -> f64;
    /// The same law made elastic (for the initial elastic phase).
    fn elastic_variant(&self) -> Self;
    /// Nominal restitution coefficient.
    fn nominal(&self) -> f64;
}

/// `e = 1`: energy-conserving hard disks.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Elastic;

impl CollisionLaw for Elastic {
    const TRACKS_HISTORY: bool = false;
    const CAN_COLLAPSE: bool = false;
    #[inline(always)]
    fn restitution(&self, _: f64, _: f64, _: f64) -> f64 {
        1.0
    }
    fn elastic_variant(&self) -> Self {
        Elastic
    }
    fn nominal(&self) -> f64 {
        1.0
    }
}

/// Constant normal restitution `e` with no protection against inelastic collapse.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConstantRestitution {
    /// Coefficient of normal restitution, `0 ≤ e ≤ 1`.
    pub e: f64,
}

impl CollisionLaw for ConstantRestitution {
    const TRACKS_HISTORY: bool = true;
    const CAN_COLLAPSE: bool = true;
    #[inline(always)]
    fn restitution(&self, _: f64, _: f64, _: f64) -> f64 {
        self.e
    }
    fn elastic_variant(&self) -> Self {
        Self { e: 1.0 }
    }
    fn nominal(&self) -> f64 {
        self.e
    }
}

/// TC model (Luding & McNamara 1998): elastic if either partner collided less than `tc` ago.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TcModel {
    /// Restitution of ordinary collisions.
    pub e: f64,
    /// Duration of contact `t_c`.
    pub tc: f64,
}

impl CollisionLaw for TcModel {
    const TRACKS_HISTORY: bool = true;
    const CAN_COLLAPSE: bool = false;
    #[inline(always)]
    fn restitution(&self, _: f64, since_i: f64, since_j: f64) -> f64 {
        if since_i < self.tc || since_j < self.tc {
            1.0
        } else {
            self.e
        }
    }
    fn elastic_variant(&self) -> Self {
        Self { e: 1.0, ..*self }
    }
    fn nominal(&self) -> f64 {
        self.e
    }
}

/// Restitution `e`, but elastic below the normal speed `g_min`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpeedThreshold {
    /// Restitution of collisions with `g_n ≥ g_min`.
    pub e: f64,
    /// Normal speed below which collisions are elastic.
    pub g_min: f64,
}

impl CollisionLaw for SpeedThreshold {
    const TRACKS_HISTORY: bool = false;
    const CAN_COLLAPSE: bool = false;
    #[inline(always)]
    fn restitution(&self, gn: f64, _: f64, _: f64) -> f64 {
        if gn < self.g_min { 1.0 } else { self.e }
    }
    fn elastic_variant(&self) -> Self {
        Self { e: 1.0, ..*self }
    }
    fn nominal(&self) -> f64 {
        self.e
    }
}
