//! `granular-edmd sweep`: a scene over a grid of key values and seeds, in parallel or as one task of a job array.

use crate::Outcome;
use granular_edmd::error::{Error, Result};
use granular_edmd::scenes::{Kind, KindWork, SceneKind};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

/// Arguments of `sweep`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub(crate) struct SweepArgs {
    #[command(subcommand)]
    pub(crate) action: Option<SweepAction>,
    /// Scene TOML file; omitted: the bundled System I.
    pub(crate) scene: Option<PathBuf>,
    /// A swept key and its values, e.g. `restitution=0.3,0.6,0.9` (a bare key is looked
    /// up among the scene's tables); repeat for a grid of all combinations.
    #[arg(long = "param", value_name = "KEY=V1,V2,…")]
    pub(crate) params: Vec<String>,
    /// Replicas per grid point, with the scene's seed (`initial.seed`; `run.seed` of Couette
    /// and chute scenes) counted up.
    #[arg(long)]
    pub(crate) seeds: Option<usize>,
    /// Run only task I (0-based; e.g. `$SLURM_ARRAY_TASK_ID`); `sweep collect` merges.
    #[arg(long, value_name = "I")]
    pub(crate) task_index: Option<usize>,
    /// The number of tasks the job array has: an error if the sweep has another.
    #[arg(long, value_name = "N")]
    pub(crate) tasks: Option<usize>,
    /// Print the tasks (index and folder) and their number, run nothing.
    #[arg(long)]
    pub(crate) list: bool,
    /// Output folder (default: `out/<scene name>-sweep`).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Override a scene key for every run (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(crate) overrides: Vec<String>,
    /// Runs at a time (default: one per core).
    #[arg(long)]
    pub(crate) jobs: Option<usize>,
    /// Continue a sweep in its folder: unfinished tasks resume from their checkpoints,
    /// finished ones are kept, the rest start.
    #[arg(long)]
    pub(crate) resume: bool,
    /// No progress bars.
    #[arg(long)]
    pub(crate) quiet: bool,
}

#[derive(clap::Subcommand, Debug)]
pub(crate) enum SweepAction {
    /// Merge the finished tasks of a sweep folder (written by any number of processes) into
    /// `sweep.json`, `sweep.csv` and `sweep-mean.csv` (replicas averaged, with errors); list
    /// the failed and missing tasks.
    Collect {
        /// The sweep's output folder.
        dir: PathBuf,
    },
}

/// `granular-edmd sweep`.
pub(crate) fn sweep_command(args: SweepArgs) -> Result<Outcome> {
    let (text, source) = match &args.scene {
        Some(path) => (
            std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?,
            path.display().to_string(),
        ),
        None => (
            granular_edmd::scenes::periodic::SYSTEM_I.to_string(),
            "<bundled system_i.toml>".to_string(),
        ),
    };
    Kind::of(&text).work(Sweep { args, text, source })
}

/// A sweep waiting for the type of its scene's kind.
struct Sweep {
    args: SweepArgs,
    text: String,
    source: String,
}

impl KindWork for Sweep {
    type Output = Result<Outcome>;
    fn run<K: SceneKind>(self) -> Result<Outcome> {
        sweep_kind::<K>(self.args, self.text, self.source)
    }
}

/// `granular-edmd sweep` over scenes of kind `K`.
fn sweep_kind<K: SceneKind>(
    SweepArgs {
        params,
        seeds,
        task_index,
        tasks,
        list,
        out,
        overrides,
        jobs,
        resume,
        quiet,
        ..
    }: SweepArgs,
    text: String,
    source: String,
) -> Result<Outcome> {
    let params = params
        .iter()
        .map(|p| {
            let Some((key, list)) = p.split_once('=') else {
                return Err(Error::scene(
                    "--param",
                    p,
                    "KEY=V1,V2,… e.g. restitution=0.3,0.6,0.9",
                ));
            };
            let values = list
                .split(',')
                .map(|v| v.trim().to_string())
                .filter(|v| !v.is_empty())
                .collect();
            Ok((key.trim().to_string(), values))
        })
        .collect::<Result<Vec<_>>>()?;
    let name = K::parse(&text, &source, &overrides)?.name().to_string();
    let out = out.unwrap_or_else(|| Path::new("out").join(format!("{name}-sweep")));
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let spec = granular_edmd::runner::sweep::SweepSpec {
        scene_text: text,
        source_name: source,
        overrides,
        params,
        seeds,
        task_index,
        task_count: tasks,
        jobs,
        resume,
    };
    let all = spec.scenes::<K>()?;
    if list {
        for (k, (t, _)) in all.iter().enumerate() {
            println!("{k} {}", t.name);
        }
        println!("{} tasks", all.len());
        return Ok(Outcome::Done);
    }
    let bars = indicatif::MultiProgress::new();
    if quiet {
        bars.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let style =
        ProgressStyle::with_template("{prefix:>24} {msg:>9} [{bar:30}] {percent:>3}%  eta {eta}")
            .expect("static template")
            .progress_chars("=> ");
    let handles: Vec<ProgressBar> = all
        .iter()
        .enumerate()
        .map(|(k, (t, _))| {
            if task_index.is_some_and(|i| i != k) {
                return ProgressBar::hidden();
            }
            let b = bars.add(ProgressBar::new(1000));
            b.set_style(style.clone());
            b.set_prefix(t.name.clone());
            b
        })
        .collect();
    let outcome = granular_edmd::runner::sweep::sweep::<K>(&spec, &out, &|k, p| {
        handles[k].set_position((1000.0 * p.done / p.total) as u64);
        handles[k].set_message(p.phase);
    })?;
    handles.iter().for_each(ProgressBar::finish_and_clear);
    report_sweep(&out, &outcome)
}

/// Prints a sweep's finished, failed, stopped, missing and busy tasks (each finished one
/// with its first result); failed tasks make it an error, stopped ones (resumable) the
/// outcome [`Outcome::Stopped`](crate::Outcome::Stopped).
pub(crate) fn report_sweep<K: SceneKind>(
    out: &Path,
    o: &granular_edmd::runner::sweep::SweepOutcome<K>,
) -> Result<Outcome> {
    for r in &o.runs {
        let (name, first) = K::scalars(&r.summary)[0];
        println!(
            "{}: {name} = {} ({:.1} s)",
            r.task.name,
            first.show(|x| format!("{x:.5}")),
            K::cost(&r.summary).wall_seconds
        );
    }
    let stopped = match o.stopped.len() {
        0 => String::new(),
        k => format!(", {k} stopped (resumable)"),
    };
    println!(
        "{} finished, {} failed, {} missing{stopped}; wrote {}",
        o.runs.len(),
        o.failed.len(),
        o.missing.len(),
        out.join("sweep.csv").display()
    );
    for t in &o.stopped {
        println!("stopped (resumable): {}", t.name);
    }
    for t in &o.missing {
        println!("missing: {}", t.name);
    }
    for (t, e) in &o.busy {
        eprintln!("busy: {}: {e}", t.name);
    }
    for (t, e) in &o.failed {
        eprintln!("failed: {}: {e}", t.name);
    }
    if !o.failed.is_empty() {
        Err(Error::Input(format!(
            "{} of the sweep's tasks failed (their folders hold error.txt)",
            o.failed.len()
        )))
    } else if o.stopped.is_empty() {
        Ok(Outcome::Done)
    } else {
        eprintln!(
            "{} tasks stopped early with checkpoints: run the same sweep again with --resume",
            o.stopped.len()
        );
        Ok(Outcome::Stopped)
    }
}
