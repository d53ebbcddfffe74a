//! The one run loop every scene kind goes through: stretches of the engine between samples, with stop requests, the event budget, checkpoints and trajectory frames handled alike.

use crate::boundary::Boundary;
use crate::checkpoint::{SavedScene, Schedule};
use crate::dispatch::Engine;
use crate::error::Result;
use crate::law::CollisionLaw;
use crate::particle::Particle;
use crate::stop::stop_requested;
use crate::trajectory::Cell;
use crate::trajectory::OutputSpec;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// What the loop keeps in every kind's saved state, so that a resumed run goes on counting
/// wall time, checkpoints and trajectory frames where the killed one stopped.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub(crate) struct Bookkeeping {
    /// Wall seconds of the run before this process took it over (resumed runs).
    pub wall_before: f64,
    /// Number of the next checkpoint.
    pub next_checkpoint: u64,
    /// Where the trajectory file stands.
    pub trajectory: crate::trajectory::Mark,
}

/// One trajectory frame: the disks in id order, the cell, the simulated time and the
/// progress label written with it.
pub(crate) struct Frame {
    pub particles: Vec<Particle>,
    pub cell: Cell,
    pub time: f64,
    pub progress: (&'static str, f64),
}

impl Frame {
    /// A frame of a box periodic in x only (walls or a base below, Couette and chute runs).
    pub fn periodic_in_x(
        particles: Vec<Particle>,
        size: [f64; 2],
        time: f64,
        progress: (&'static str, f64),
    ) -> Self {
        let periodic = [true, false];
        let cell = Cell {
            size,
            tilt: 0.0,
            periodic,
        };
        Self {
            particles,
            cell,
            time,
            progress,
        }
    }
}

/// A scene kind's run as the loop sees it: where it stands, how it advances by one stretch
/// (measuring what it measures after it — its probe), and what it saves.
pub(crate) trait Stages<B: Boundary, L: CollisionLaw> {
    /// Where the run stands on the clock its checkpoints and trajectory frames are
    /// scheduled by (collisions per particle, or time in the scene's unit).
    fn clock(&self, sim: &Engine<B, L>) -> f64;
    /// Whether the run has reached its end.
    fn finished(&self) -> bool;
    /// Advances by one stretch and measures; `Ok(false)` when the event budget
    /// (`engine.max_events`) ended the stretch.
    fn step(&mut self, sim: &mut Engine<B, L>) -> Result<bool>;
    /// What the kind carries from one stretch to the next (saved in checkpoints with the
    /// engine's own state).
    type State: Serialize;
    /// The kind's state.
    fn state(&self) -> &Self::State;
    /// The loop's part of the saved state.
    fn bookkeeping(&mut self) -> &mut Bookkeeping;
    /// The frame for a trajectory at this point.
    fn frame(&self, sim: &Engine<B, L>) -> Frame;
    /// Called before a checkpoint is written, for kinds that account wall time by phase.
    fn pause(&mut self) {}
}

/// Where a run writes: its output folder, the scene checkpoints save, their schedule, the
/// `[output]` table and the species' diameters (for trajectories).
pub(crate) struct Outputs<'a> {
    pub dir: Option<&'a Path>,
    pub scene: SavedScene,
    pub schedule: Schedule,
    pub output: &'a Option<OutputSpec>,
    pub diameters: &'a [f64],
}

/// Runs `stages` on `sim` to their end or until a stop request or the event budget ends
/// them; `Ok(true)` when they reached their end. A trajectory frame is written whenever one is
/// due before a stretch (so the first and the last state are in it), and a checkpoint when one
/// is due and at a stop request. `start` is when this process took the run over.
pub(crate) fn drive<B: Boundary, L: CollisionLaw, S: Stages<B, L>>(
    sim: &mut Engine<B, L>,
    stages: &mut S,
    outputs: Outputs,
    start: Instant,
) -> Result<bool> {
    let book = *stages.bookkeeping();
    let mut writer = outputs.dir.map(|dir| {
        crate::checkpoint::Writer::new(
            dir,
            outputs.scene,
            outputs.schedule,
            stages.clock(sim),
            book.next_checkpoint,
        )
    });
    let mut trajectory = crate::trajectory::Writer::for_scene(
        outputs.dir,
        outputs.output,
        outputs.diameters,
        book.trajectory,
    )?;
    loop {
        if let Some(tr) = trajectory.as_mut()
            && tr.due(stages.clock(sim))
        {
            let f = stages.frame(sim);
            tr.frame(&f.particles, f.cell, f.time, f.progress)?;
            stages.bookkeeping().trajectory = tr.mark;
        }
        if stages.finished() {
            return Ok(true);
        }
        let stop = stop_requested();
        if let Some(w) = writer.as_mut()
            && (stop || w.due(stages.clock(sim)))
        {
            stages.pause();
            let book = stages.bookkeeping();
            book.next_checkpoint = w.next + 1;
            let wall = book.wall_before;
            book.wall_before += start.elapsed().as_secs_f64();
            let state = crate::checkpoint::encode_state(&(stages.state(), sim.checkpoint()));
            stages.bookkeeping().wall_before = wall;
            w.write(stages.clock(sim), &state)?;
        }
        if stop || !stages.step(sim)? {
            return Ok(false);
        }
    }
}
