//! `granular-edmd theory`: Babic's steady theory for a Couette scene, without running it; `theory chute`: the method of moments' steady chute of an experiment.

use granular_edmd::error::{Error, Result};
use granular_edmd::scenes::Kind;
use granular_edmd::scenes::couette::CouetteScene;
use granular_edmd::theory::moments::chute::{ChuteOptions, ChuteProfile, Interval};
use granular_edmd::theory::moments::experiments::{Experiment, Setup};
use std::path::{Path, PathBuf};

/// Arguments of `theory`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub(crate) struct TheoryArgs {
    /// A theory that needs no scene.
    #[command(subcommand)]
    pub(crate) of: Option<Of>,
    /// Couette scene TOML file (with a `[channel]` table).
    pub(crate) scene: Option<PathBuf>,
    /// Override a scene key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(crate) overrides: Vec<String>,
    /// Print the whole solution (profiles included) as JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// Theories without a scene.
#[derive(clap::Subcommand, Debug)]
pub(crate) enum Of {
    /// Strumendo & Canu's method of moments for the steady dilute chute of an experiment of
    /// their Tables I–II, integrated up from its boundary height.
    Chute(ChuteArgs),
}

/// Arguments of `theory chute`.
#[derive(clap::Args, Debug)]
pub(crate) struct ChuteArgs {
    /// The experiment whose boundary values and grains are used: azanza or drake.
    #[arg(long, default_value = "azanza")]
    experiment: String,
    /// 3 (spheres, as the paper) or 2 (disks).
    #[arg(long, default_value_t = 3)]
    dim: usize,
    /// `b_xy` at the boundary height: the paper's (Table I), or with no load on the top
    /// (`zero-load`: −tan θ (1 + 2 b_yy)), or a number.
    #[arg(long, default_value = "table")]
    b_xy: String,
    /// The closure's collision interval: truncated (the paper's Eq. 31), maxwellian or enskog.
    #[arg(long, default_value = "truncated")]
    interval: String,
    /// The closure's K̄.
    #[arg(long, default_value_t = 1.0)]
    k_bar: f64,
    /// Leave out the gradient terms of the source.
    #[arg(long)]
    no_gradients: bool,
    /// Measure fluctuations from the contact point's mean velocity, not each grain's own.
    #[arg(long)]
    no_own_centre: bool,
    /// Leave out the terms quadratic in b of the source.
    #[arg(long)]
    linear: bool,
    /// Runge–Kutta step (in D).
    #[arg(long, default_value_t = 0.02)]
    step: f64,
    /// Largest height above the boundary height (in D).
    #[arg(long, default_value_t = 30.0)]
    height: f64,
    /// Sidewalls in 2D: the effective friction μ_w′ of collision-triggered plate friction
    /// (0: none, the paper's equations); needs a given `--b-xy`, not `zero-load`.
    #[arg(long, default_value_t = 0.0)]
    plate_friction: f64,
    /// Folder for profile.csv, profile.npy, theory.json and profile.png.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// `granular-edmd theory`.
pub(crate) fn theory_command(args: TheoryArgs) -> Result<()> {
    if let Some(Of::Chute(a)) = args.of {
        return chute(a);
    }
    let Some(scene) = args.scene else {
        return Err(Error::Input(
            "theory: give a Couette scene file, or `theory chute` (see --help)".into(),
        ));
    };
    let text = std::fs::read_to_string(&scene).map_err(|e| Error::io(&scene, e))?;
    if Kind::of(&text) != Kind::Couette {
        return Err(Error::Input(format!(
            "{}: Babic's theory is for Couette scenes (with a [channel] table); for the method of moments' chute, `theory chute`",
            scene.display()
        )));
    }
    let scene = CouetteScene::parse(&text, &scene.display().to_string(), &args.overrides)?;
    scene.validate()?;
    let t = std::time::Instant::now();
    let s = scene.theory()?;
    let ms = 1e3 * t.elapsed().as_secs_f64();
    if args.json {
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

/// The columns written: name, unit, values (SI where the experiment gives the scales).
fn columns(p: &ChuteProfile, s: &Setup) -> Vec<(&'static str, &'static str, Vec<f64>)> {
    let (d, g) = (s.diameter, s.gravity);
    let scale = |v: &[f64], f: f64| v.iter().map(|x| x * f).collect::<Vec<f64>>();
    vec![
        (
            "y_over_d",
            "D above the base",
            scale(&p.y, 1.0).iter().map(|y| y + s.base_height).collect(),
        ),
        (
            "y",
            "m above the base",
            p.y.iter().map(|y| (y + s.base_height) * d).collect(),
        ),
        ("solid_fraction", "1", p.solid_fraction.clone()),
        ("velocity", "m/s", scale(&p.velocity, (g * d).sqrt())),
        ("temperature", "m²/s²", scale(&p.temperature, g * d)),
        ("m_xx", "m²/s²", scale(&p.m_xx, g * d)),
        ("m_yy", "m²/s²", scale(&p.m_yy, g * d)),
        ("m_zz", "m²/s²", scale(&p.m_zz, g * d)),
        ("m_xy", "m²/s²", scale(&p.m_xy, g * d)),
        ("anisotropy", "1 (M_yy/M_xx)", p.anisotropy.clone()),
        ("b_xy", "1", p.b_xy.clone()),
        ("b_xy_star", "1 (Eq. 45)", p.b_xy_star.clone()),
        (
            "heat_flux",
            "W/kg·m (q_y/ρ_grains)",
            scale(&p.heat_flux, (g * d).powf(1.5)),
        ),
    ]
}

fn chute(a: ChuteArgs) -> Result<()> {
    let experiment = Experiment::parse(&a.experiment)?;
    if a.dim != 2 && a.dim != 3 {
        return Err(Error::Input(format!(
            "--dim {}: 2 (disks) or 3 (spheres)",
            a.dim
        )));
    }
    let mut setup = experiment.setup(a.dim);
    setup.problem.height = a.height;
    setup.problem.plate_friction = a.plate_friction;
    setup.problem.base.b_xy = match a.b_xy.as_str() {
        "table" => Some(setup.table_b_xy),
        "zero-load" => None,
        v => Some(
            v.parse::<f64>()
                .map_err(|_| Error::Input(format!("--b-xy {v}: table, zero-load or a number")))?,
        ),
    };
    let interval = match a.interval.as_str() {
        "truncated" => Interval::Truncated,
        "maxwellian" => Interval::Maxwellian,
        "enskog" => Interval::Enskog,
        v => {
            return Err(Error::Input(format!(
                "--interval {v}: truncated, maxwellian or enskog"
            )));
        }
    };
    let mut options = ChuteOptions {
        interval,
        k_bar: a.k_bar,
        step: a.step,
        ..ChuteOptions::default()
    };
    options.source.gradients = !a.no_gradients;
    options.source.own_centre = !a.no_own_centre;
    options.source.quadratic = !a.linear;
    let clock = std::time::Instant::now();
    let p = setup.problem.solve(&options)?;
    let seconds = clock.elapsed().as_secs_f64();
    let cols = columns(&p, &setup);
    let last = p.y.len() - 1;
    let value = |name: &str, j: usize| {
        cols.iter()
            .find(|c| c.0 == name)
            .map_or(f64::NAN, |c| c.2[j])
    };
    let summary = serde_json::json!({
        "experiment": experiment,
        "dim": a.dim,
        "setup": setup,
        "base_b_xy": p.base_b_xy,
        "stop": p.stop,
        "top_over_d": p.top + setup.base_height,
        "seconds": seconds,
        "columns": cols.iter().map(|c| serde_json::json!({"name": c.0, "unit": c.1})).collect::<Vec<_>>(),
        "base": cols.iter().map(|c| (c.0.to_string(), serde_json::json!(c.2[0]))).collect::<serde_json::Map<String, serde_json::Value>>(),
        "top": cols.iter().map(|c| (c.0.to_string(), serde_json::json!(c.2[last]))).collect::<serde_json::Map<String, serde_json::Value>>(),
    });
    if let Some(dir) = &a.out {
        write(dir, &cols, &summary, &p, &setup)?;
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).expect("plain data")
        );
    } else {
        let range = |name: &str| {
            let c = &cols.iter().find(|c| c.0 == name).expect("a column").2;
            let (lo, hi) = c
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(*v), h.max(*v))
                });
            format!("{lo:.3}–{hi:.3}")
        };
        println!(
            "{} ({}D): from y_b = {} D up to {:.2} D ({:?}); ν {:.4} → {:.4}, u {:.3} → {:.3} m/s, T {} m²/s², M_yy/M_xx {}, b_xy {:.3} → {:.3} ({seconds:.2} s)",
            experiment.name(),
            a.dim,
            setup.base_height,
            p.top + setup.base_height,
            p.stop.expect("a solved profile says why it stopped"),
            value("solid_fraction", 0),
            value("solid_fraction", last),
            value("velocity", 0),
            value("velocity", last),
            range("temperature"),
            range("anisotropy"),
            value("b_xy", 0),
            value("b_xy", last),
        );
    }
    Ok(())
}

fn write(
    dir: &Path,
    cols: &[(&'static str, &'static str, Vec<f64>)],
    summary: &serde_json::Value,
    p: &ChuteProfile,
    setup: &Setup,
) -> Result<()> {
    use std::fmt::Write as _;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let rows = p.y.len();
    let mut csv = cols.iter().map(|c| c.0).collect::<Vec<_>>().join(",");
    csv.push('\n');
    for j in 0..rows {
        let line: Vec<String> = cols.iter().map(|c| c.2[j].to_string()).collect();
        let _ = writeln!(csv, "{}", line.join(","));
    }
    granular_edmd::io::write_atomic(&dir.join("profile.csv"), csv.as_bytes())?;
    let data: Vec<f64> = (0..rows)
        .flat_map(|j| cols.iter().map(move |c| c.2[j]))
        .collect();
    granular_edmd::io::npy::write_f64(&dir.join("profile.npy"), &[rows, cols.len()], &data)?;
    let json = serde_json::to_string_pretty(summary).expect("plain data");
    granular_edmd::io::write_atomic(&dir.join("theory.json"), json.as_bytes())?;
    use granular_edmd::io::plot::{Series, lines};
    let y: Vec<f64> = p.y.iter().map(|y| y + setup.base_height).collect();
    let relative = |name: &str, v: &[f64]| {
        Series::line(name, y.iter().zip(v).map(|(y, x)| (*y, x / v[0])).collect())
    };
    let plain = |name: &str, v: &[f64]| {
        Series::line(name, y.iter().zip(v).map(|(y, v)| (*y, *v)).collect())
    };
    let note = lines(
        &dir.join("profile.png"),
        "method of moments: the steady dilute chute",
        "y / D",
        "ν/ν_b, u/u_b, T/T_b, M_yy/M_xx, −b_xy",
        &[
            relative("ν/ν_b", &p.solid_fraction),
            relative("u_x/u_b", &p.velocity),
            relative("T/T_b", &p.temperature),
            plain("M_yy/M_xx", &p.anisotropy),
            plain("−b_xy", &p.b_xy.iter().map(|b| -b).collect::<Vec<_>>()),
            plain(
                "−b_xy* (Eq. 45)",
                &p.b_xy_star.iter().map(|b| -b).collect::<Vec<_>>(),
            ),
        ],
    )?;
    if let Some(n) = note {
        eprintln!("note: {n}");
    }
    Ok(())
}
