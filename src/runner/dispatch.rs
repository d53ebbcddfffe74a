//! From a scene's choices to engine types: the collision law and the event calendar, both chosen at run time, so each boundary's engine is compiled once.

use crate::engine::Simulation;
use crate::engine::calendar::{AnyCalendar, CalendarKind};
use crate::model::boundary::Boundary;
use crate::model::law::AnyLaw;

/// The engine as run drivers use it: its law and calendar chosen at run time.
pub type Engine<B> = Simulation<B, AnyLaw, AnyCalendar>;

/// Gives `sim` a calendar of kind `kind` if it has another (engines are built and restored
/// with the default kind).
pub fn choose_calendar<B: Boundary>(sim: &mut Engine<B>, kind: CalendarKind) {
    if sim.calendar().kind() != kind {
        sim.use_calendar(|slots| AnyCalendar::new(kind, slots));
    }
}
