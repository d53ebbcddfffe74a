//! The `granular-edmd` command line: run scenes and write their summaries.

use clap::{Parser, Subcommand};
use granular_edmd::checkpoint::Checkpoint;
use granular_edmd::error::{Error, Result};
use granular_edmd::scenes::couette::CouetteScene;
use granular_edmd::scenes::periodic::PeriodicScene;
use granular_edmd::scenes::{AnyScene, Kind, KindWork, SceneKind};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

/// Event-driven molecular dynamics of inelastic hard disks.
///
/// With no arguments, runs Goldhirsch & Tan's System I (200000 disks under Lees–Edwards shear).
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene (default: the bundled System I) and write `summary.json`. A scene with a
    /// `[channel]` table is a wall-driven Couette flow (e.g. `data/scenes/babic_case_i.toml`),
    /// one with a `[chute]` table a gravity-driven chute flow (`data/scenes/chute_azanza.toml`).
    Run(RunArgs),
    /// Fit the velocity distribution f1 = exp(−b0 − b1 v − b2 v²) (maximum likelihood and
    /// Goldhirsch–Tan) to an `(M, 2)` NPY array of fluctuating velocities or to a run's
    /// windows; writes `fit.json`, NPY tables and plots.
    Fit(FitArgs),
    /// Babic's steady kinetic theory for a Couette scene, without running it: mean w/w_s,
    /// S_yx*, S_yy*, c at the centre line and at the wall (and `--json` for the profiles).
    Theory(TheoryArgs),
    /// Run a scene over a grid of key values (and seed replicas), in parallel or one task
    /// per process (job arrays); one folder per task plus `sweep.json` and `sweep.csv`.
    Sweep(SweepArgs),
}

/// Arguments of `run`.
#[derive(clap::Args, Debug)]
struct RunArgs {
    /// Scene TOML file; omitted: the bundled `data/scenes/system_i.toml` (with `--resume`:
    /// the checkpoint's scene).
    scene: Option<PathBuf>,
    /// Output folder (default: `out/<scene name>`).
    #[arg(long, conflicts_with = "resume")]
    out: Option<PathBuf>,
    /// Override a scene key, e.g. `--set collision.restitution=0.9` (repeatable). With
    /// `--resume`, only the checkpoint schedule, `engine.max_events` and
    /// `engine.memory_limit_gib` may change.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Continue the run in this output folder from its newest valid checkpoint (written
    /// every `run.checkpoint_minutes`, `run.checkpoint_every` and on Ctrl-C).
    #[arg(long, value_name = "DIR")]
    resume: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Arguments of `fit`.
#[derive(clap::Args, Debug)]
struct FitArgs {
    /// NPY file of fluctuating velocities, shape (M, 2), float32 or float64.
    #[arg(long, conflicts_with = "run")]
    velocities: Option<PathBuf>,
    /// A measured run's folder (snapshots/ and summary.json, for the box): fit the cells
    /// in the density and temperature windows.
    #[arg(long, requires_all = ["density", "temperature"])]
    run: Option<PathBuf>,
    /// Density window CENTRE:HALF_WIDTH (number per unit area), e.g. 2.8e5:0.2e5.
    #[arg(long, value_parser = window)]
    density: Option<granular_edmd::analysis::velocities::Window>,
    /// Temperature window CENTRE:HALF_WIDTH, e.g. 0.11:0.0075.
    #[arg(long, value_parser = window)]
    temperature: Option<granular_edmd::analysis::velocities::Window>,
    /// Coarse-graining cells per side for the windows.
    #[arg(long, default_value_t = 100)]
    grid: usize,
    /// Output folder.
    #[arg(long, default_value = "out/fit")]
    out: PathBuf,
    /// Bootstrap replicates for the Goldhirsch–Tan uncertainties.
    #[arg(long, default_value_t = 16)]
    bootstrap: usize,
    /// Estimators: gt, mle or both.
    #[arg(long, default_value = "both")]
    method: granular_edmd::analysis::f1_report::Method,
    /// Harmonics J of the likelihood fit (default: chosen by BIC among 0..=6).
    #[arg(long)]
    harmonics: Option<usize>,
    /// Speed window of the likelihood fit, VMIN:VMAX (truncated likelihood), e.g. 0.05:0.6.
    #[arg(long, value_parser = speed_window)]
    speed_window: Option<[f64; 2]>,
}

/// Arguments of `theory`.
#[derive(clap::Args, Debug)]
struct TheoryArgs {
    /// Couette scene TOML file (with a `[channel]` table).
    scene: PathBuf,
    /// Override a scene key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Print the whole solution (profiles included) as JSON.
    #[arg(long)]
    json: bool,
}

/// Arguments of `sweep`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
struct SweepArgs {
    #[command(subcommand)]
    action: Option<SweepAction>,
    /// Scene TOML file; omitted: the bundled System I.
    scene: Option<PathBuf>,
    /// A swept key and its values, e.g. `restitution=0.3,0.6,0.9` (a bare key is looked
    /// up among the scene's tables); repeat for a grid of all combinations.
    #[arg(long = "param", value_name = "KEY=V1,V2,…")]
    params: Vec<String>,
    /// Replicas per grid point, with the scene's seed (`initial.seed`; `run.seed` of Couette
    /// and chute scenes) counted up.
    #[arg(long)]
    seeds: Option<usize>,
    /// Run only task I (0-based; e.g. `$SLURM_ARRAY_TASK_ID`); `sweep collect` merges.
    #[arg(long, value_name = "I")]
    task_index: Option<usize>,
    /// The number of tasks the job array has: an error if the sweep has another.
    #[arg(long, value_name = "N")]
    tasks: Option<usize>,
    /// Print the tasks (index and folder) and their number, run nothing.
    #[arg(long)]
    list: bool,
    /// Output folder (default: `out/<scene name>-sweep`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a scene key for every run (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Runs at a time (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Continue a sweep in its folder: unfinished tasks resume from their checkpoints,
    /// finished ones are kept, the rest start.
    #[arg(long)]
    resume: bool,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

#[derive(Subcommand, Debug)]
enum SweepAction {
    /// Merge the finished tasks of a sweep folder (written by any number of processes) into
    /// `sweep.json`, `sweep.csv` and `sweep-mean.csv` (replicas averaged, with errors); list
    /// the failed and missing tasks.
    Collect {
        /// The sweep's output folder.
        dir: PathBuf,
    },
}

/// Exit status of a run or sweep stopped early with a checkpoint (a signal, the wall-clock
/// budget): `run --resume` (`sweep --resume`) continues it. 75 is `EX_TEMPFAIL` of
/// `sysexits.h`: "try again later".
const EXIT_STOPPED: i32 = 75;

/// How a command ended, when it did not fail.
enum Outcome {
    /// Its work is done (or there was none).
    Done,
    /// Stopped early with a checkpoint to resume from.
    Stopped,
}

fn main() {
    let cli = Cli::parse();
    handle_signals();
    let command = cli.command.unwrap_or(Command::Run(RunArgs {
        scene: None,
        out: None,
        overrides: vec![],
        resume: None,
        quiet: false,
    }));
    match dispatch(command) {
        Ok(Outcome::Done) => {}
        Ok(Outcome::Stopped) => std::process::exit(EXIT_STOPPED),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}

/// SIGINT (Ctrl-C), SIGTERM, SIGUSR1 and SIGHUP: the first asks the run to stop at its next
/// sample boundary, with a checkpoint; a second ends the process at once, as the signal does
/// by default (the checkpoints already written are whole: each is written to a temporary
/// name, then renamed).
#[cfg(unix)]
fn handle_signals() {
    use granular_edmd::stop::{Stop, request_stop_for, stop_requested};
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGUSR1};
    // A signal ignored when the program started stays ignored: SIGHUP under `nohup`, SIGINT
    // in a shell's background job.
    let handled = [SIGINT, SIGTERM, SIGUSR1, SIGHUP]
        .into_iter()
        .filter(|&s| !ignored(s));
    let Ok(mut signals) = signal_hook::iterator::Signals::new(handled) else {
        eprintln!("warning: signal handlers could not be installed: a signal ends a run at once");
        return;
    };
    std::thread::spawn(move || {
        for signal in signals.forever() {
            if stop_requested().is_some() {
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
            request_stop_for(match signal {
                SIGINT => Stop::Interrupt,
                SIGTERM => Stop::Terminate,
                SIGUSR1 => Stop::User1,
                _ => Stop::Hangup,
            });
        }
    });
}

/// Whether `signal` was ignored when the program started.
#[cfg(target_os = "linux")]
fn ignored(signal: i32) -> bool {
    // SAFETY: `sigaction` with no new action only reads the current one into `old`, a
    // zeroed plain C struct.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0
            && old.sa_sigaction == libc::SIG_IGN
    }
}

/// Elsewhere, every signal is taken as handled by default.
#[cfg(all(unix, not(target_os = "linux")))]
fn ignored(_signal: i32) -> bool {
    false
}

/// Without Unix signals, runs end as the platform ends them.
#[cfg(not(unix))]
fn handle_signals() {}

fn dispatch(command: Command) -> Result<Outcome> {
    match command {
        Command::Run(a) => run_command(a),
        Command::Fit(a) => fit_command(a).map(|()| Outcome::Done),
        Command::Theory(a) => theory_command(a).map(|()| Outcome::Done),
        Command::Sweep(SweepArgs {
            action: Some(SweepAction::Collect { dir }),
            ..
        }) => collect_command(&dir),
        Command::Sweep(a) => sweep_command(a),
    }
}

/// `granular-edmd run`.
fn run_command(
    RunArgs {
        scene,
        out,
        overrides,
        resume,
        quiet,
    }: RunArgs,
) -> Result<Outcome> {
    let Some(dir) = resume else {
        let scene = match &scene {
            Some(path) => AnyScene::load(path, &overrides)?,
            None => AnyScene::Periodic(PeriodicScene::system_i(&overrides)?),
        };
        let out = out.unwrap_or_else(|| Path::new("out").join(scene.name()));
        return run_any(&scene, &out, None, quiet);
    };
    if !granular_edmd::checkpoint::any(&dir) {
        if complete(&dir) {
            println!(
                "{}: the run there is complete (summary.json); nothing to resume",
                dir.display()
            );
            return Ok(Outcome::Done);
        }
        // Nothing of a run there yet, and a scene given: its first start (a job script's
        // one command for the first start and every requeue).
        if let Some(path) = &scene
            && granular_edmd::checkpoint::read_scene(&dir)?.is_none()
        {
            let scene = AnyScene::load(path, &overrides)?;
            return run_any(&scene, &dir, None, quiet);
        }
        // Killed before its first checkpoint: the same run again, from its scene.
        if let Some(saved) = AnyScene::of_folder(&dir)? {
            let scene = match &scene {
                Some(path) => AnyScene::load(path, &overrides)?,
                None => saved.with_overrides(&overrides)?,
            };
            saved.check_same(&scene)?;
            eprintln!(
                "no checkpoint in {} yet: running {} again from the start",
                dir.display(),
                scene.name()
            );
            return run_any(&scene, &dir, None, quiet);
        }
    }
    let checkpoint = granular_edmd::checkpoint::latest(&dir)?;
    for s in &checkpoint.skipped {
        eprintln!("warning: skipped {s}");
    }
    let saved = AnyScene::of_checkpoint(&checkpoint)?;
    let scene = match &scene {
        Some(path) => AnyScene::load(path, &overrides)?,
        None if overrides.is_empty() => saved.clone(),
        None => saved.with_overrides(&overrides)?,
    };
    saved.check_same(&scene)?;
    eprintln!(
        "resuming {} from {}",
        saved.name(),
        checkpoint.path.display()
    );
    run_any(&scene, &dir, Some(&checkpoint), quiet)
}

/// `granular-edmd fit`.
fn fit_command(
    FitArgs {
        velocities,
        run,
        density,
        temperature,
        grid,
        out,
        bootstrap,
        method,
        harmonics,
        speed_window,
    }: FitArgs,
) -> Result<()> {
    use granular_edmd::analysis::goldhirsch_tan as gt;
    let window = density.zip(temperature).map(|(d, t)| [d, t]);
    let c = match (velocities, run, density, temperature) {
        (Some(v), _, _, _) => granular_edmd::analysis::velocities::velocities_from_npy(&v)?,
        (None, Some(dir), Some(d), Some(t)) => {
            granular_edmd::analysis::velocities::run_window_velocities(&dir, grid, d, t)?
        }
        _ => {
            return Err(Error::Input(
                "give --velocities FILE, or --run DIR with --density and --temperature".into(),
            ));
        }
    };
    use granular_edmd::analysis::f1_report as report;
    let mle_options = granular_edmd::analysis::f1_likelihood::LikelihoodOptions {
        harmonics,
        speed_window: speed_window.unwrap_or([0.0, f64::INFINITY]),
    };
    let (mut rep, tables) = report::fit(
        &c,
        method,
        gt::FitOptions { bootstrap, seed: 1 },
        &mle_options,
    )?;
    rep.window = window;
    warn(&rep.warnings);
    warn(&report::write(&out, &rep, tables.as_ref())?);
    println!(
        "{}
wrote {}",
        report::summary_line(&rep),
        out.join("fit.json").display()
    );
    Ok(())
}

/// `granular-edmd theory`.
fn theory_command(
    TheoryArgs {
        scene,
        overrides,
        json,
    }: TheoryArgs,
) -> Result<()> {
    let text = std::fs::read_to_string(&scene).map_err(|e| Error::io(&scene, e))?;
    if Kind::of(&text) != Kind::Couette {
        return Err(Error::Input(format!(
            "{}: Babic's theory is for Couette scenes (with a [channel] table)",
            scene.display()
        )));
    }
    let scene = CouetteScene::parse(&text, &scene.display().to_string(), &overrides)?;
    scene.validate()?;
    let t = std::time::Instant::now();
    let s = scene.theory()?;
    let ms = 1e3 * t.elapsed().as_secs_f64();
    if json {
        // Plain data (NaN becomes null): cannot fail.
        println!("{}", serde_json::to_string_pretty(&s).expect("plain data"));
    } else {
        println!(
            "{}: Babic's steady theory: w/w_s = {:.4}, S_yx* = {:.4}, S_yy* = {:.4}, c centre {:.4}, c wall {:.4}, slip {:.4} ({ms:.1} ms)",
            scene.name, s.w_over_ws, s.s_yx, s.s_yy, s.c_centre, s.c_wall, s.slip
        );
    }
    Ok(())
}

/// `granular-edmd sweep`.
fn sweep_command(args: SweepArgs) -> Result<Outcome> {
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
    let spec = granular_edmd::sweep::SweepSpec {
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
    let outcome = granular_edmd::sweep::sweep::<K>(&spec, &out, &|k, p| {
        handles[k].set_position((1000.0 * p.done / p.total) as u64);
        handles[k].set_message(p.phase);
    })?;
    handles.iter().for_each(ProgressBar::finish_and_clear);
    report_sweep(&out, &outcome)
}

/// `granular-edmd sweep collect DIR`, for the kind of scene the sweep in `dir` ran.
fn collect_command(dir: &Path) -> Result<Outcome> {
    /// `collect` waiting for the type of the sweep's kind.
    struct Collect<'a>(&'a Path);
    impl KindWork for Collect<'_> {
        type Output = Result<Outcome>;
        fn run<K: SceneKind>(self) -> Result<Outcome> {
            report_sweep(self.0, &granular_edmd::sweep::collect::<K>(self.0)?)
        }
    }
    granular_edmd::sweep::kind_in(dir)?.work(Collect(dir))
}

/// Prints a sweep's finished, failed, stopped, missing and busy tasks (each finished one
/// with its first result); failed tasks make it an error, stopped ones (resumable) the
/// outcome [`Outcome::Stopped`].
fn report_sweep<K: SceneKind>(
    out: &Path,
    o: &granular_edmd::sweep::SweepOutcome<K>,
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

fn speed_window(s: &str) -> std::result::Result<[f64; 2], String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("`{s}`: expected VMIN:VMAX"))?;
    let parse = |x: &str| {
        x.trim()
            .parse::<f64>()
            .map_err(|e| format!("`{x}` in `{s}`: {e}"))
    };
    let (a, b) = (parse(a)?, parse(b)?);
    if !(a >= 0.0 && b > a) {
        return Err(format!("`{s}`: need 0 ≤ VMIN < VMAX"));
    }
    Ok([a, b])
}

fn window(s: &str) -> std::result::Result<granular_edmd::analysis::velocities::Window, String> {
    let (c, h) = s
        .split_once(':')
        .ok_or("CENTRE:HALF_WIDTH, e.g. 0.11:0.0075")?;
    let parse = |v: &str| v.trim().parse::<f64>().map_err(|e| format!("`{v}`: {e}"));
    let (centre, half_width) = (parse(c)?, parse(h)?);
    if !(centre.is_finite() && half_width.is_finite() && half_width > 0.0) {
        return Err("finite centre and a positive half width".into());
    }
    Ok(granular_edmd::analysis::velocities::Window { centre, half_width })
}

/// Prints a run's or a fit's warnings to standard error.
fn warn(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// Runs (or resumes) a scene of any kind into `out`.
fn run_any(
    scene: &AnyScene,
    out: &Path,
    checkpoint: Option<&Checkpoint>,
    quiet: bool,
) -> Result<Outcome> {
    /// A run waiting for the type of its scene's kind.
    struct Run<'a> {
        scene: &'a AnyScene,
        out: &'a Path,
        checkpoint: Option<&'a Checkpoint>,
        quiet: bool,
    }
    impl KindWork for Run<'_> {
        type Output = Result<Outcome>;
        fn run<K: SceneKind>(self) -> Result<Outcome> {
            let scene = K::of_any(self.scene).expect("a scene of its own kind");
            run_kind(scene, self.out, self.checkpoint, self.quiet)
        }
    }
    scene.kind().work(Run {
        scene,
        out,
        checkpoint,
        quiet,
    })
}

/// Whether `dir` holds a complete run (`summary.json` with `"complete": true`).
fn complete(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v["complete"] == true)
}

/// Runs (or resumes) a scene of any kind into `out` with a progress bar and prints its
/// warnings and results.
fn run_kind<K: SceneKind>(
    scene: &K,
    out: &Path,
    checkpoint: Option<&Checkpoint>,
    quiet: bool,
) -> Result<Outcome> {
    scene.validate()?;
    granular_edmd::resources::check(
        &scene.memory(),
        granular_edmd::resources::limit(scene.memory_limit_gib()),
    )?;
    let mut printed = scene.warnings();
    warn(&printed);
    printed.extend(checkpoint.iter().flat_map(|c| c.skipped_warnings()));
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1)
    };
    let counts_collisions = K::PROGRESS_UNIT == "collisions";
    let template = if counts_collisions {
        "{msg:>9} [{bar:40}] {pos}/{len} collisions  {rate}  eta {eta}"
    } else {
        "{msg} [{bar:40}] {percent}%  eta {eta}"
    };
    bar.set_style(
        ProgressStyle::with_template(template)
            .expect("static template")
            .with_key(
                "rate",
                |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    // A write into the bar's line buffer cannot fail.
                    let _ = write!(w, "{:.1e} coll/s", state.per_sec());
                },
            )
            .progress_chars("=> "),
    );
    let mut show = |p: granular_edmd::scenes::Progress| {
        if counts_collisions {
            bar.set_length(p.total as u64);
            bar.set_position(p.done as u64);
            bar.set_message(p.phase);
        } else {
            bar.set_length(1000);
            bar.set_position((1000.0 * p.done / p.total) as u64);
            bar.set_message(format!("{:.1}/{} {}", p.done, p.total, K::PROGRESS_UNIT));
        }
    };
    let summary = scene.run_in(out, checkpoint, &mut show)?;
    bar.finish_and_clear();
    let core = K::core(&summary);
    // The event budget is a bound the user set, not a pause: its run is left as it is.
    let resumable = core
        .stopped
        .is_some_and(granular_edmd::stop::Stop::resumable)
        && granular_edmd::checkpoint::any(out);
    // The summary's note on how to resume names no folder; this one does.
    let new: Vec<String> = core
        .warnings
        .iter()
        .filter(|w| !(printed.contains(w) || resumable && w.contains("<this folder>")))
        .cloned()
        .collect();
    warn(&new);
    if let Some(stop) = core.stopped {
        eprintln!(
            "stopped early by {}: the summary covers the samples taken (marked incomplete){}",
            stop.describe(),
            if resumable {
                format!(
                    "; continue it with `granular-edmd run --resume {}`",
                    out.display()
                )
            } else {
                String::new()
            }
        );
    }
    let [cost, results] = K::report(&summary);
    println!("{cost}");
    println!("{results}; wrote {}", out.display());
    Ok(if resumable {
        Outcome::Stopped
    } else {
        Outcome::Done
    })
}
