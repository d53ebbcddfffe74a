//! The `granular-edmd` command line: run scenes and write their summaries.

use clap::{Parser, Subcommand};
use granular_edmd::error::{Error, Result};
use granular_edmd::run::{Progress, run};
use granular_edmd::scene::Scene;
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
    /// Run a scene (default: the bundled System I) and write `summary.json`.
    Run {
        /// Scene TOML file; omitted: the bundled `data/scenes/system_i.toml`.
        scene: Option<PathBuf>,
        /// Output folder (default: `out/<scene name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scene key, e.g. `--set collision.restitution=0.9` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
}

fn main() {
    let cli = Cli::parse();
    let command = cli.command.unwrap_or(Command::Run {
        scene: None,
        out: None,
        overrides: vec![],
        quiet: false,
    });
    if let Err(e) = dispatch(command) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn dispatch(command: Command) -> Result<()> {
    match command {
        Command::Run {
            scene,
            out,
            overrides,
            quiet,
        } => {
            let scene = match &scene {
                Some(path) => Scene::load(path, &overrides)?,
                None => Scene::system_i(&overrides)?,
            };
            let out = out.unwrap_or_else(|| Path::new("out").join(&scene.name));
            run_scene(&scene, &out, quiet)
        }
    }
}

fn run_scene(scene: &Scene, out: &Path, quiet: bool) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{msg:>9} [{bar:40}] {pos}/{len} collisions  {per_sec}  eta {eta}",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    let summary = run(scene, Some(out), &mut |p: Progress| {
        bar.set_length(p.total);
        bar.set_position(p.collisions);
        bar.set_message(p.phase);
    })?;
    bar.finish_and_clear();
    let json = serde_json::to_string_pretty(&summary).expect("summary serializes");
    let path = out.join("summary.json");
    granular_edmd::io::write_atomic(&path, json.as_bytes())?;
    let t = &summary.temperature;
    println!(
        "{}: N = {}, e = {}, {:.1} collisions/particle in {:.1} s ({:.3e} collisions/s, {:.2} other events per collision)",
        summary.scene,
        summary.n_particles,
        summary.restitution,
        summary.collisions_per_particle,
        summary.wall_seconds,
        summary.collisions_per_second,
        summary.events_per_collision
    );
    println!(
        "T = {:.5} ± {:.5}, flatness = {:.4} ± {:.4}, p = {:.5e} ± {:.2e}; wrote {}",
        t.mean,
        t.stderr,
        summary.flatness.mean,
        summary.flatness.stderr,
        summary.pressure.mean,
        summary.pressure.stderr,
        path.display()
    );
    Ok(())
}
