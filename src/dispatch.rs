//! From a scene's choices to engine types: the collision law and the event calendar, chosen in one place for every scene kind.

use crate::boundary::Boundary;
use crate::engine::Simulation;
use crate::engine::calendar::{AnyCalendar, CalendarKind};
use crate::law::{CollisionLaw, ConstantRestitution, Elastic, SpeedThreshold, TcModel};

/// The engine as run drivers use it: its calendar chosen at run time.
pub type Engine<B, L> = Simulation<B, L, AnyCalendar>;

/// Gives `sim` a calendar of kind `kind` if it has another (engines are built and restored
/// with the default kind).
pub fn choose_calendar<B: Boundary, L: CollisionLaw>(sim: &mut Engine<B, L>, kind: CalendarKind) {
    if sim.calendar().kind() != kind {
        sim.use_calendar(|slots| AnyCalendar::new(kind, slots));
    }
}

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

/// Work generic over the law: a run driver. The calendar is chosen at run time (the
/// driver's engine uses an [`AnyCalendar`] of
/// `calendar`'s kind), so each driver compiles once per law, not once per law and calendar.
pub trait WithEngineTypes {
    /// What the work returns.
    type Output;
    /// Does the work with law `law` and a calendar of kind `calendar`.
    fn run<L: CollisionLaw>(self, law: L, calendar: CalendarKind) -> Self::Output;
}

/// Calls `work` with the law and calendar the scene chose: the TC model if `tc` is set, else
/// the speed threshold if `g_min` is set, else the elastic law at `e = 1` and constant
/// restitution below.
pub fn dispatch<W: WithEngineTypes>(law: LawChoice, calendar: CalendarKind, work: W) -> W::Output {
    let e = law.restitution;
    match (law.tc, law.g_min) {
        (Some(tc), _) => work.run(TcModel { e, tc }, calendar),
        (None, Some(g_min)) => work.run(SpeedThreshold { e, g_min }, calendar),
        (None, None) if e == 1.0 => work.run(Elastic, calendar),
        (None, None) => work.run(ConstantRestitution { e }, calendar),
    }
}
