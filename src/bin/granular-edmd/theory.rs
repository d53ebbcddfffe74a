//! `granular-edmd theory`: Babic's steady theory for a Couette scene, without running it.

use granular_edmd::error::{Error, Result};
use granular_edmd::scenes::Kind;
use granular_edmd::scenes::couette::CouetteScene;
use std::path::PathBuf;

/// Arguments of `theory`.
#[derive(clap::Args, Debug)]
pub(crate) struct TheoryArgs {
    /// Couette scene TOML file (with a `[channel]` table).
    pub(crate) scene: PathBuf,
    /// Override a scene key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(crate) overrides: Vec<String>,
    /// Print the whole solution (profiles included) as JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// `granular-edmd theory`.
pub(crate) fn theory_command(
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
