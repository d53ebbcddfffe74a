//! Scene kinds (periodic/Lees–Edwards, Couette, chute) behind one trait, for code that handles any scene: sweeps, the command line.

use crate::error::Result;
use crate::io::checkpoint::Checkpoint;
use crate::measure::stats::Estimate;
use crate::runner::resources::Item;
use crate::runner::summary::SummaryCore;
use crate::scenes::chute::{self, ChuteScene};
use crate::scenes::couette::{self, CouetteScene};
use crate::scenes::periodic::{self, PeriodicScene, PeriodicSummary};
use crate::scenes::{AnyScene, Cost, Kind, Progress};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::Path;

/// A kind of scene: how to read one, check it, run it into a folder and read its summary.
pub trait SceneKind: Clone + Send + Sync + Sized {
    /// What a run writes as `summary.json`.
    type Summary: Serialize + DeserializeOwned + Clone + std::fmt::Debug + Send;
    /// The kind.
    const KIND: Kind;
    /// The key of the seed of the initial condition (sweep replicas count it up).
    const SEED_KEY: &'static str;
    /// What [`Progress`] counts: `collisions`, or the unit of simulated time (`t_r`,
    /// `√(D/g)`).
    const PROGRESS_UNIT: &'static str;
    /// Reads a scene from TOML text with `key=value` overrides (`source_name` labels errors).
    fn parse(text: &str, source_name: &str, overrides: &[String]) -> Result<Self>;
    /// The scene's name.
    fn name(&self) -> &str;
    /// The seed of its initial condition.
    fn seed(&self) -> u64;
    /// Checks every value; errors name the key.
    fn validate(&self) -> Result<()>;
    /// What the scene asks that will not work as the user may expect (a run goes ahead);
    /// the run's summary repeats them.
    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }
    /// What its run will hold in memory, by the key that sizes it.
    fn memory(&self) -> Vec<Item>;
    /// Its `engine.memory_limit_gib`.
    fn memory_limit_gib(&self) -> Option<f64>;
    /// The scene as one of any kind.
    fn any(&self) -> AnyScene;
    /// The scene inside `any`, if it is of this kind.
    fn of_any(any: &AnyScene) -> Option<&Self>;
    /// Runs the scene (or continues it from `checkpoint`) into `dir`, writing every output
    /// there, and returns its summary as `summary.json` holds it (warnings included): the
    /// kind's `run` or `resume`.
    fn run_in(
        &self,
        dir: &Path,
        checkpoint: Option<&Checkpoint>,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Self::Summary>;
    /// What the summary says about the run itself.
    fn core(summary: &Self::Summary) -> &SummaryCore;
    /// Whether the summary is of a complete run.
    fn complete(summary: &Self::Summary) -> bool {
        Self::core(summary).complete
    }
    /// The scalar results a sweep tabulates: name, value, standard error.
    fn scalars(summary: &Self::Summary) -> Vec<(&'static str, Estimate)>;
    /// What the run cost.
    fn cost(summary: &Self::Summary) -> Cost;
    /// What a finished run tells its user: its size and cost, then its main results with
    /// their errors (one line each).
    fn report(summary: &Self::Summary) -> [String; 2];
}

/// Work generic over the scene kind, done for a kind chosen at run time ([`Kind::work`]):
/// the one place where code for any scene meets the three kinds.
pub trait KindWork {
    /// What the work returns.
    type Output;
    /// Does the work for scenes of kind `K`.
    fn run<K: SceneKind>(self) -> Self::Output;
}

impl Kind {
    /// Does `work` for this kind's scene type.
    pub fn work<W: KindWork>(self, work: W) -> W::Output {
        match self {
            Kind::Periodic => work.run::<PeriodicScene>(),
            Kind::Couette => work.run::<CouetteScene>(),
            Kind::Chute => work.run::<ChuteScene>(),
        }
    }
}

/// An estimate that was not measured (`NaN ± NaN`).
fn unmeasured() -> Estimate {
    crate::measure::stats::block_average(&[])
}

impl SceneKind for PeriodicScene {
    type Summary = PeriodicSummary;
    const KIND: Kind = Kind::Periodic;
    const SEED_KEY: &'static str = "initial.seed";
    const PROGRESS_UNIT: &'static str = "collisions";
    fn parse(text: &str, source_name: &str, overrides: &[String]) -> Result<Self> {
        PeriodicScene::parse(text, source_name, overrides)
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn seed(&self) -> u64 {
        self.initial.seed
    }
    fn validate(&self) -> Result<()> {
        PeriodicScene::validate(self)
    }
    fn warnings(&self) -> Vec<String> {
        PeriodicScene::warnings(self)
    }
    fn memory(&self) -> Vec<Item> {
        PeriodicScene::memory(self)
    }
    fn memory_limit_gib(&self) -> Option<f64> {
        self.engine.memory_limit_gib
    }
    fn any(&self) -> AnyScene {
        AnyScene::Periodic(self.clone())
    }
    fn of_any(any: &AnyScene) -> Option<&Self> {
        match any {
            AnyScene::Periodic(s) => Some(s),
            _ => None,
        }
    }
    fn run_in(
        &self,
        dir: &Path,
        checkpoint: Option<&Checkpoint>,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<PeriodicSummary> {
        match checkpoint {
            Some(c) => periodic::resume(self, c, dir, progress),
            None => periodic::run(self, Some(dir), progress),
        }
    }
    fn core(summary: &PeriodicSummary) -> &SummaryCore {
        &summary.run
    }
    fn scalars(m: &PeriodicSummary) -> Vec<(&'static str, Estimate)> {
        let (tc, nsd, ssr) = match &m.measured {
            Some(x) => (
                x.temperature_cell.unwrap_or_else(unmeasured),
                x.normal_stress_difference_ratio,
                x.shear_stress_ratio,
            ),
            None => (unmeasured(), unmeasured(), unmeasured()),
        };
        vec![
            ("temperature", m.temperature),
            ("temperature_cell", tc),
            ("flatness", m.flatness),
            ("pressure", m.pressure),
            ("normal_stress_difference_ratio", nsd),
            ("shear_stress_ratio", ssr),
        ]
    }
    fn cost(m: &PeriodicSummary) -> Cost {
        Cost {
            length_name: "collisions_per_particle",
            length: m.collisions_per_particle,
            wall_seconds: m.run.wall_seconds,
            collisions_per_second: m.run.collisions_per_second,
        }
    }
    fn report(m: &PeriodicSummary) -> [String; 2] {
        [
            format!(
                "{}: N = {}, e = {}, {:.1} collisions/particle in {:.1} s ({:.3e} collisions/s, {:.2} other events per collision)",
                m.run.scene,
                m.run.n_particles,
                m.restitution,
                m.collisions_per_particle,
                m.run.wall_seconds,
                m.run.collisions_per_second,
                m.run.events_per_collision
            ),
            format!(
                "T = {}{}, flatness = {}, p = {}",
                m.temperature.show(|x| format!("{x:.5}")),
                rotational(&m.rotational_temperature, "T_rot", |x| format!("{x:.5}")),
                m.flatness.show(|x| format!("{x:.4}")),
                m.pressure.show(|x| format!("{x:.4e}")),
            ),
        ]
    }
}

/// `, NAME = value ± error` of a rough run's rotational temperature (nothing for smooth
/// disks).
fn rotational(t: &Option<Estimate>, name: &str, f: impl Fn(f64) -> String) -> String {
    t.map(|t| format!(", {name} = {}", t.show(f)))
        .unwrap_or_default()
}

impl SceneKind for CouetteScene {
    type Summary = couette::CouetteSummary;
    const KIND: Kind = Kind::Couette;
    const SEED_KEY: &'static str = "run.seed";
    const PROGRESS_UNIT: &'static str = "t_r";
    fn parse(text: &str, source_name: &str, overrides: &[String]) -> Result<Self> {
        CouetteScene::parse(text, source_name, overrides)
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn seed(&self) -> u64 {
        self.run.seed
    }
    fn validate(&self) -> Result<()> {
        CouetteScene::validate(self)
    }
    fn memory(&self) -> Vec<Item> {
        CouetteScene::memory(self)
    }
    fn memory_limit_gib(&self) -> Option<f64> {
        self.engine.memory_limit_gib
    }
    fn any(&self) -> AnyScene {
        AnyScene::Couette(self.clone())
    }
    fn of_any(any: &AnyScene) -> Option<&Self> {
        match any {
            AnyScene::Couette(s) => Some(s),
            _ => None,
        }
    }
    fn run_in(
        &self,
        dir: &Path,
        checkpoint: Option<&Checkpoint>,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<couette::CouetteSummary> {
        Ok(match checkpoint {
            Some(c) => couette::resume(self, c, dir, progress)?,
            None => couette::run(self, Some(dir), progress)?,
        }
        .summary)
    }
    fn core(summary: &couette::CouetteSummary) -> &SummaryCore {
        &summary.run
    }
    fn scalars(s: &couette::CouetteSummary) -> Vec<(&'static str, Estimate)> {
        vec![
            ("w_over_ws", s.w),
            ("shear_stress", s.shear_stress),
            ("wall_shear_stress", s.wall_shear_stress),
            ("normal_stress", s.normal_stress),
            ("concentration_centre", s.concentration_centre),
            ("concentration_wall", s.concentration_wall),
        ]
    }
    fn cost(s: &couette::CouetteSummary) -> Cost {
        Cost {
            length_name: "time",
            length: s.run.time,
            wall_seconds: s.run.wall_seconds,
            collisions_per_second: s.run.collisions_per_second,
        }
    }
    fn report(s: &couette::CouetteSummary) -> [String; 2] {
        let f4 = |x: f64| format!("{x:.4}");
        [
            format!(
                "{}: N = {}, {:.1} t_r in {:.1} s ({:.3e} collisions/s, {:.2} other events per collision)",
                s.run.scene,
                s.run.n_particles,
                s.run.time,
                s.run.wall_seconds,
                s.run.collisions_per_second,
                s.run.events_per_collision
            ),
            format!(
                "w/w_s = {}{}, S_yx* = {} (wall {}), S_yy* = {}, c centre {} wall {}",
                s.w.show(f4),
                rotational(&s.rotational_temperature, "T_rot/w_s²", f4),
                s.shear_stress.show(f4),
                s.wall_shear_stress.show(f4),
                s.normal_stress.show(f4),
                s.concentration_centre.show(f4),
                s.concentration_wall.show(f4),
            ),
        ]
    }
}

impl SceneKind for ChuteScene {
    type Summary = chute::ChuteSummary;
    const KIND: Kind = Kind::Chute;
    const SEED_KEY: &'static str = "run.seed";
    const PROGRESS_UNIT: &'static str = "√(D/g)";
    fn parse(text: &str, source_name: &str, overrides: &[String]) -> Result<Self> {
        ChuteScene::parse(text, source_name, overrides)
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn seed(&self) -> u64 {
        self.run.seed
    }
    fn validate(&self) -> Result<()> {
        ChuteScene::validate(self)
    }
    fn memory(&self) -> Vec<Item> {
        ChuteScene::memory(self)
    }
    fn memory_limit_gib(&self) -> Option<f64> {
        self.engine.memory_limit_gib
    }
    fn any(&self) -> AnyScene {
        AnyScene::Chute(self.clone())
    }
    fn of_any(any: &AnyScene) -> Option<&Self> {
        match any {
            AnyScene::Chute(s) => Some(s),
            _ => None,
        }
    }
    fn run_in(
        &self,
        dir: &Path,
        checkpoint: Option<&Checkpoint>,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<chute::ChuteSummary> {
        Ok(match checkpoint {
            Some(c) => chute::resume(self, c, dir, progress)?,
            None => chute::run(self, Some(dir), progress)?,
        }
        .summary)
    }
    fn core(summary: &chute::ChuteSummary) -> &SummaryCore {
        &summary.run
    }
    fn scalars(s: &chute::ChuteSummary) -> Vec<(&'static str, Estimate)> {
        let [t, ux, anisotropy] = s.at_0_1;
        vec![
            ("flow_velocity", s.flow_velocity),
            ("acceleration", s.acceleration),
            ("energy_imbalance", s.energy_imbalance),
            ("base_friction_ratio", s.base_friction_ratio),
            ("slip_velocity", s.slip_velocity),
            ("decay_length", s.decay_length),
            ("temperature_at_0_1", t),
            ("velocity_at_0_1", ux),
            ("anisotropy_at_0_1", anisotropy),
        ]
    }
    fn cost(s: &chute::ChuteSummary) -> Cost {
        Cost {
            length_name: "time",
            length: s.run.time,
            wall_seconds: s.run.wall_seconds,
            collisions_per_second: s.run.collisions_per_second,
        }
    }
    fn report(s: &chute::ChuteSummary) -> [String; 2] {
        let f = |x: f64| format!("{x:.4}");
        [
            format!(
                "{}: N = {}, θ = {} rad, e = {}, {:.0} √(D/g) in {:.1} s ({:.3e} collisions/s, {:.2} other events per collision)",
                s.run.scene,
                s.run.n_particles,
                s.angle,
                s.restitution,
                s.run.time,
                s.run.wall_seconds,
                s.run.collisions_per_second,
                s.run.events_per_collision
            ),
            format!(
                "{}: U = {} √(gD){}, dU/dt = {}, (power − dissipation)/power = {}, base friction/weight = {}, slip = {}; ν = 0.1 at y = {:.2} D (T = {}, u_x = {}, M_yy/M_xx = {})",
                s.verdict,
                s.flow_velocity.show(f),
                rotational(&s.rotational_temperature, "T_rot", f),
                s.acceleration.show(|x| format!("{x:.2e}")),
                s.energy_imbalance.show(f),
                s.base_friction_ratio.show(f),
                s.slip_velocity.show(f),
                s.height_at_0_1,
                s.at_0_1[0].show(f),
                s.at_0_1[1].show(f),
                s.at_0_1[2].show(f),
            ),
        ]
    }
}
