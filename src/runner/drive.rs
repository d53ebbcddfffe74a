//! The one run loop every scene kind goes through — stretches of the engine between samples, with stop requests, the event budget, checkpoints, trajectory frames and probes handled alike — and [`Probe`], a measurement of one's own that sees every sample and the end of a run.

use crate::error::Result;
use crate::io::checkpoint::{Checkpoint, SceneText, Schedule};
use crate::model::boundary::Boundary;
use crate::runner::dispatch::{Engine, choose_calendar};
use crate::runner::lock::FolderLock;

use crate::io::trajectory::Cell;
use crate::io::trajectory::OutputSpec;
use crate::model::particle::Particle;
use crate::runner::stop::{Stop, stop_requested};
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
    pub trajectory: crate::io::trajectory::Mark,
}

/// The state of a run at the end of a stretch (what a trajectory frame writes and a
/// [`Probe`] sees).
#[derive(Clone, Debug)]
pub struct Sample {
    /// The disks in id order, at `time` (under shear, velocities are lab-frame).
    pub particles: Vec<Particle>,
    /// The box (and the Lees–Edwards offset as its tilt).
    pub cell: Cell,
    /// Simulated time, in the engine's unit (periodic runs, Couette runs) or `√(D/g)` (chutes).
    pub time: f64,
    /// The run's own clock: `("collisions_per_particle", c)` for periodic runs, `("t_r", t)`
    /// for Couette runs, `("t", t)` for chutes.
    pub progress: (&'static str, f64),
    /// Rough disks: the angular velocities in id order; `None` for smooth disks.
    pub spins: Option<Vec<f64>>,
}

/// A measurement of one's own, given to `run::run_probed`, `couette::run_probed` or
/// `chute::run_probed`: it sees the state at the end of every stretch (every sample interval;
/// periodic runs also in their elastic and transient phases — see [`Sample::progress`]) and is
/// told when the run ends. `()` is no probe; a pair `(a, b)` is both.
pub trait Probe {
    /// Whether the probe wants samples (building one copies every disk; `()` does not).
    fn wants_samples(&self) -> bool {
        true
    }
    /// Called after every stretch; an error ends the run with it.
    fn sample(&mut self, sample: &Sample) -> Result<()>;
    /// Called once at the end; `complete` is `false` when a stop request or the event budget
    /// ended the run early.
    fn finish(&mut self, complete: bool) -> Result<()> {
        let _ = complete;
        Ok(())
    }
}

impl Probe for () {
    fn wants_samples(&self) -> bool {
        false
    }
    fn sample(&mut self, _: &Sample) -> Result<()> {
        Ok(())
    }
}

impl<A: Probe, B: Probe> Probe for (A, B) {
    fn wants_samples(&self) -> bool {
        self.0.wants_samples() || self.1.wants_samples()
    }
    fn sample(&mut self, sample: &Sample) -> Result<()> {
        self.0.sample(sample)?;
        self.1.sample(sample)
    }
    fn finish(&mut self, complete: bool) -> Result<()> {
        self.0.finish(complete)?;
        self.1.finish(complete)
    }
}

impl<P: Probe + ?Sized> Probe for &mut P {
    fn wants_samples(&self) -> bool {
        (**self).wants_samples()
    }
    fn sample(&mut self, sample: &Sample) -> Result<()> {
        (**self).sample(sample)
    }
    fn finish(&mut self, complete: bool) -> Result<()> {
        (**self).finish(complete)
    }
}

impl Sample {
    /// A sample of a box periodic in x only (walls or a base below: Couette and chute runs).
    pub(crate) fn periodic_in_x(
        particles: Vec<Particle>,
        spins: Option<Vec<f64>>,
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
            spins,
        }
    }
}

/// What one call of [`Stages::step`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Step {
    /// Ran a stretch (probes see its end).
    Stretch,
    /// Went to the next phase without running (periodic runs).
    Phase,
    /// The event budget (`engine.max_events`) ended the stretch: the run stops.
    Budget,
}

/// A scene kind's run as the loop sees it: where it stands, how it advances by one stretch
/// (measuring what it measures after it — its probe), and what it saves.
pub(crate) trait Stages<B: Boundary> {
    /// Where the run stands on the clock its checkpoints and trajectory frames are
    /// scheduled by (collisions per particle, or time in the scene's unit).
    fn clock(&self, sim: &Engine<B>) -> f64;
    /// Whether the run has reached its end.
    fn finished(&self) -> bool;
    /// Advances by one stretch and measures.
    fn step(&mut self, sim: &mut Engine<B>) -> Result<Step>;
    /// What the kind carries from one stretch to the next (saved in checkpoints with the
    /// engine's own state).
    type State: Serialize;
    /// The kind's state.
    fn state(&self) -> &Self::State;
    /// The loop's part of the saved state.
    fn bookkeeping(&mut self) -> &mut Bookkeeping;
    /// The frame for a trajectory at this point.
    fn frame(&self, sim: &Engine<B>) -> Sample;
    /// Called before a checkpoint is written, for kinds that account wall time by phase.
    fn pause(&mut self) {}
}

/// What every scene kind does before its run: with an output folder, locks it for this run
/// (see [`crate::runner::lock`]; the lock is held until the returned guard is dropped), writes the
/// scene into it as `scene.toml`, then, for a fresh run, removes the checkpoints an earlier
/// run left there. To resume, first checks that `resume` is a checkpoint of this scene (see
/// [`crate::scenes::spec::check_same`]).
pub(crate) fn begin(
    scene: &SceneText,
    out: Option<&Path>,
    resume: Option<&Checkpoint>,
) -> Result<Option<FolderLock>> {
    if let Some(ck) = resume {
        crate::scenes::spec::check_same(&ck.scene, scene)?;
    }
    let Some(dir) = out else {
        return Ok(None);
    };
    let lock = FolderLock::take(dir)?;
    crate::io::checkpoint::write_scene(dir, &scene.toml)?;
    if resume.is_none() {
        crate::io::checkpoint::clear_folder(dir)?;
    }
    Ok(Some(lock))
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Ending {
    /// At its end.
    Complete,
    /// Early, for this reason (with a checkpoint, when the run has a folder, except for the
    /// event budget).
    Stopped(Stop),
}

impl Ending {
    /// Whether the run reached its end.
    pub(crate) fn complete(self) -> bool {
        self == Ending::Complete
    }

    /// Why it stopped early, if it did.
    pub(crate) fn stopped(self) -> Option<Stop> {
        match self {
            Ending::Complete => None,
            Ending::Stopped(s) => Some(s),
        }
    }
}

/// The engine and driver state of a run: restored from `resume` when given (then `true`),
/// else made by `build`; either way then given the scene's calendar and event budget.
pub(crate) fn restore_or_build<B: Boundary, D: serde::de::DeserializeOwned>(
    resume: Option<&Checkpoint>,
    engine: &crate::scenes::spec::EngineSpec,
    build: impl FnOnce() -> Result<(Engine<B>, D)>,
) -> Result<(Engine<B>, D, bool)> {
    let (mut sim, state, restored) = match resume {
        Some(ck) => {
            let (state, bytes): (D, Vec<u8>) = crate::io::checkpoint::decode_state(ck)?;
            (crate::engine::Simulation::restore(&bytes)?, state, true)
        }
        None => {
            let (sim, state) = build()?;
            (sim, state, false)
        }
    };
    choose_calendar(&mut sim, engine.calendar);
    sim.set_event_limit(engine.max_events.unwrap_or(u64::MAX));
    Ok((sim, state, restored))
}

/// Where a run writes: its output folder, the scene checkpoints save, their schedule, the
/// `[output]` table and the species' diameters (for trajectories).
pub(crate) struct Outputs<'a> {
    pub dir: Option<&'a Path>,
    pub scene: SceneText,
    pub schedule: Schedule,
    pub output: &'a Option<OutputSpec>,
    pub diameters: &'a [f64],
}

/// Runs `stages` on `sim` to their end or until a stop request, the wall-clock budget or the
/// event budget ends them. A trajectory frame is written whenever one is due before a stretch
/// (so the first and the last state are in it), a checkpoint when one is due and when the run
/// stops (but for the event budget, which stops inside a stretch); `probe` sees the state
/// after every stretch and the end. `start` is when this process took the run over: the wall
/// budget counts from it.
pub(crate) fn drive<B: Boundary, S: Stages<B>>(
    sim: &mut Engine<B>,
    stages: &mut S,
    outputs: Outputs,
    probe: &mut dyn Probe,
    start: Instant,
) -> Result<Ending> {
    let ending = run_loop(sim, stages, outputs, probe, start);
    sim.set_deadline(None);
    let ending = ending?;
    probe.finish(ending.complete())?;
    Ok(ending)
}

/// The longest stretch and checkpoint write so far in this process, seconds: what the wall
/// budget must leave room for.
#[derive(Default)]
struct Pace {
    stretch: Option<f64>,
    write: f64,
}

impl Pace {
    /// Whether a stretch and a checkpoint, with margin, no longer fit between `elapsed`
    /// and `budget`; never before this process has run its first stretch (so that every
    /// resume makes progress).
    fn out_of_time(&self, elapsed: f64, budget: Option<f64>) -> bool {
        match (budget, self.stretch) {
            (Some(b), Some(stretch)) => elapsed + 1.5 * stretch + 2.0 * self.write >= b,
            _ => false,
        }
    }
}

fn run_loop<B: Boundary, S: Stages<B>>(
    sim: &mut Engine<B>,
    stages: &mut S,
    outputs: Outputs,
    probe: &mut dyn Probe,
    start: Instant,
) -> Result<Ending> {
    let book = *stages.bookkeeping();
    let budget = outputs.schedule.max_wall_minutes.map(|m| 60.0 * m);
    let mut writer = outputs.dir.map(|dir| {
        crate::io::checkpoint::Writer::new(
            dir,
            outputs.scene,
            outputs.schedule,
            stages.clock(sim),
            book.next_checkpoint,
        )
    });
    let mut trajectory = crate::io::trajectory::Writer::for_scene(
        outputs.dir,
        outputs.output,
        outputs.diameters,
        book.trajectory,
    )?;
    // The hard end of the budget, inside a stretch that outlasts it.
    sim.set_deadline(budget.map(|b| start + std::time::Duration::from_secs_f64(b)));
    let mut pace = Pace::default();
    loop {
        if let Some(tr) = trajectory.as_mut()
            && tr.due(stages.clock(sim))
        {
            let f = stages.frame(sim);
            tr.frame(&f.particles, f.spins.as_deref(), f.cell, f.time, f.progress)?;
            stages.bookkeeping().trajectory = tr.mark;
        }
        if stages.finished() {
            return Ok(Ending::Complete);
        }
        let stop = stop_requested().or(pace
            .out_of_time(start.elapsed().as_secs_f64(), budget)
            .then_some(Stop::WallBudget));
        if let Some(w) = writer.as_mut()
            && (stop.is_some() || w.due(stages.clock(sim)))
        {
            let began = Instant::now();
            stages.pause();
            let book = stages.bookkeeping();
            book.next_checkpoint = w.next + 1;
            let wall = book.wall_before;
            book.wall_before += start.elapsed().as_secs_f64();
            let state = crate::io::checkpoint::encode_state(&(stages.state(), sim.checkpoint()));
            stages.bookkeeping().wall_before = wall;
            w.write(stages.clock(sim), &state)?;
            pace.write = pace.write.max(began.elapsed().as_secs_f64());
        }
        if let Some(s) = stop {
            return Ok(Ending::Stopped(s));
        }
        let began = Instant::now();
        match stages.step(sim)? {
            Step::Budget => {
                let late = budget.is_some_and(|b| start.elapsed().as_secs_f64() >= b);
                return Ok(Ending::Stopped(if late {
                    Stop::WallBudgetInside
                } else {
                    Stop::EventBudget
                }));
            }
            Step::Phase => {}
            Step::Stretch => {
                if probe.wants_samples() {
                    probe.sample(&stages.frame(sim))?;
                }
                let took = began.elapsed().as_secs_f64();
                pace.stretch = Some(pace.stretch.map_or(took, |s: f64| s.max(took)));
            }
        }
    }
}
