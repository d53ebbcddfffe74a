//! From a scene's choices to engine types: the collision law and the event calendar, chosen in one place for every scene kind.

use crate::engine::calendar::{Calendar, CalendarQueue, IndexedHeap, TournamentTree};
use crate::law::{CollisionLaw, ConstantRestitution, Elastic, SpeedThreshold, TcModel};
use crate::scene::CalendarKind;

/// What a scene says about collisions: restitution, optionally protected by the TC model or
/// a speed threshold (not both; scenes validate that).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawChoice {
    /// Normal restitution `e`.
    pub restitution: f64,
    /// TC model duration.
    pub tc: Option<f64>,
    /// Speed threshold below which collisions are elastic.
    pub g_min: Option<f64>,
}

/// Work generic over the law and the calendar: a run driver.
pub trait WithEngineTypes {
    /// What the work returns.
    type Output;
    /// Does the work with law `law` and calendar type `C`.
    fn run<L: CollisionLaw, C: Calendar + Default>(self, law: L) -> Self::Output;
}

/// Calls `work` with the law and calendar the scene chose: the TC model if `tc` is set, else
/// the speed threshold if `g_min` is set, else the elastic law at `e = 1` and constant
/// restitution below.
pub fn dispatch<W: WithEngineTypes>(law: LawChoice, calendar: CalendarKind, work: W) -> W::Output {
    let e = law.restitution;
    match (law.tc, law.g_min) {
        (Some(tc), _) => with_calendar(calendar, work, TcModel { e, tc }),
        (None, Some(g_min)) => with_calendar(calendar, work, SpeedThreshold { e, g_min }),
        (None, None) if e == 1.0 => with_calendar(calendar, work, Elastic),
        (None, None) => with_calendar(calendar, work, ConstantRestitution { e }),
    }
}

fn with_calendar<W: WithEngineTypes, L: CollisionLaw>(
    calendar: CalendarKind,
    work: W,
    law: L,
) -> W::Output {
    match calendar {
        CalendarKind::CalendarQueue => work.run::<L, CalendarQueue>(law),
        CalendarKind::Tournament => work.run::<L, TournamentTree>(law),
        CalendarKind::Heap => work.run::<L, IndexedHeap>(law),
    }
}
