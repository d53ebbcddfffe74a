//! Collision laws: how much normal relative velocity a collision restores.

/// The restitution rule of a collision. The engine is generic over it, so that laws that
/// need no per-particle history (elastic, speed threshold) carry none.
pub trait CollisionLaw:
    Clone + std::fmt::Debug + Send + Sync + serde::Serialize + serde::de::DeserializeOwned + 'static
{
    /// Whether the law needs each particle's last collision time.
    fn tracks_history(&self) -> bool;
    /// Whether the law can produce an inelastic collapse (so the engine must watch for one).
    fn can_collapse(&self) -> bool;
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
    #[inline(always)]
    fn tracks_history(&self) -> bool {
        false
    }
    #[inline(always)]
    fn can_collapse(&self) -> bool {
        false
    }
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
    #[inline(always)]
    fn tracks_history(&self) -> bool {
        true
    }
    #[inline(always)]
    fn can_collapse(&self) -> bool {
        true
    }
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
    #[inline(always)]
    fn tracks_history(&self) -> bool {
        true
    }
    #[inline(always)]
    fn can_collapse(&self) -> bool {
        false
    }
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
    #[inline(always)]
    fn tracks_history(&self) -> bool {
        false
    }
    #[inline(always)]
    fn can_collapse(&self) -> bool {
        false
    }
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

/// Any of the laws above, chosen at run time: what scene drivers run, so that the engine is
/// compiled once per boundary rather than once per law and boundary. Each call is one match
/// on a value that never changes during a run (a branch the processor predicts).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum AnyLaw {
    /// [`Elastic`].
    Elastic(Elastic),
    /// [`ConstantRestitution`].
    Constant(ConstantRestitution),
    /// [`TcModel`].
    Tc(TcModel),
    /// [`SpeedThreshold`].
    Threshold(SpeedThreshold),
}

impl AnyLaw {
    /// The law a scene describes: the TC model if `tc` is set, else the speed threshold if
    /// `g_min` is set, else the elastic law at `e = 1` and constant restitution below (TC
    /// and threshold together are refused by scene validation).
    pub fn choose(restitution: f64, tc: Option<f64>, g_min: Option<f64>) -> Self {
        let e = restitution;
        match (tc, g_min) {
            (Some(tc), _) => AnyLaw::Tc(TcModel { e, tc }),
            (None, Some(g_min)) => AnyLaw::Threshold(SpeedThreshold { e, g_min }),
            (None, None) if e == 1.0 => AnyLaw::Elastic(Elastic),
            (None, None) => AnyLaw::Constant(ConstantRestitution { e }),
        }
    }
}

/// Calls `$body` with `$l` bound to the law inside `$any`.
macro_rules! each_law {
    ($any:expr, $l:ident => $body:expr) => {
        match $any {
            AnyLaw::Elastic($l) => $body,
            AnyLaw::Constant($l) => $body,
            AnyLaw::Tc($l) => $body,
            AnyLaw::Threshold($l) => $body,
        }
    };
}

impl CollisionLaw for AnyLaw {
    #[inline(always)]
    fn tracks_history(&self) -> bool {
        each_law!(self, l => l.tracks_history())
    }
    #[inline(always)]
    fn can_collapse(&self) -> bool {
        each_law!(self, l => l.can_collapse())
    }
    #[inline(always)]
    fn restitution(&self, gn: f64, since_i: f64, since_j: f64) -> f64 {
        each_law!(self, l => l.restitution(gn, since_i, since_j))
    }
    /// The same kind of law made elastic, so that what it tracks stays allocated when the
    /// run continues at its own restitution.
    fn elastic_variant(&self) -> Self {
        match self {
            AnyLaw::Elastic(l) => AnyLaw::Elastic(l.elastic_variant()),
            AnyLaw::Constant(l) => AnyLaw::Constant(l.elastic_variant()),
            AnyLaw::Tc(l) => AnyLaw::Tc(l.elastic_variant()),
            AnyLaw::Threshold(l) => AnyLaw::Threshold(l.elastic_variant()),
        }
    }
    fn nominal(&self) -> f64 {
        each_law!(self, l => l.nominal())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The run-time law answers as the law it holds, for every input the engine passes.
    #[test]
    fn any_law_answers_as_its_law() {
        let laws = [
            AnyLaw::choose(1.0, None, None),
            AnyLaw::choose(0.6, None, None),
            AnyLaw::choose(0.6, Some(1e-3), None),
            AnyLaw::choose(0.6, None, Some(0.5)),
        ];
        assert!(matches!(laws[0], AnyLaw::Elastic(_)));
        assert!(matches!(laws[1], AnyLaw::Constant(_)));
        assert!(matches!(laws[2], AnyLaw::Tc(_)));
        assert!(matches!(laws[3], AnyLaw::Threshold(_)));
        let inner: [&dyn Fn(f64, f64, f64) -> f64; 4] = [
            &|g, a, b| Elastic.restitution(g, a, b),
            &|g, a, b| ConstantRestitution { e: 0.6 }.restitution(g, a, b),
            &|g, a, b| TcModel { e: 0.6, tc: 1e-3 }.restitution(g, a, b),
            &|g, a, b| SpeedThreshold { e: 0.6, g_min: 0.5 }.restitution(g, a, b),
        ];
        let flags = [(false, false), (true, true), (true, false), (false, false)];
        for ((law, f), (history, collapse)) in laws.iter().zip(inner).zip(flags) {
            assert_eq!(
                (law.tracks_history(), law.can_collapse()),
                (history, collapse)
            );
            assert_eq!(
                law.elastic_variant().tracks_history(),
                history,
                "{law:?}: its elastic start must keep what it tracks"
            );
            for gn in [0.0, 0.4, 0.5, 2.0] {
                for since in [0.0, 5e-4, 1e-3, f64::INFINITY] {
                    assert_eq!(law.restitution(gn, since, 1.0), f(gn, since, 1.0));
                    assert_eq!(law.elastic_variant().restitution(gn, since, 1.0), 1.0);
                }
            }
        }
    }
}
