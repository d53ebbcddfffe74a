//! The run machinery every scene kind shares: the run loop and its engine type, checkpoint schedules, stop requests, the run folder's lock, memory estimates, what every summary says, and sweeps.

pub mod dispatch;
pub mod drive;
pub mod lock;
pub mod resources;
pub mod schedule;
pub mod stop;
pub mod summary;
pub mod sweep;
