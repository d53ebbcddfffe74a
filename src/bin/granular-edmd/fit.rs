//! `granular-edmd fit`: both f1 fits of velocities from an NPY file or a run's windows.

use crate::warn;
use granular_edmd::error::{Error, Result};
use std::path::PathBuf;

/// Arguments of `fit`.
#[derive(clap::Args, Debug)]
pub(crate) struct FitArgs {
    /// NPY file of fluctuating velocities, shape (M, 2), float32 or float64.
    #[arg(long, conflicts_with = "run")]
    pub(crate) velocities: Option<PathBuf>,
    /// A measured run's folder (snapshots/ and summary.json, for the box): fit the cells
    /// in the density and temperature windows.
    #[arg(long, requires_all = ["density", "temperature"])]
    pub(crate) run: Option<PathBuf>,
    /// Density window CENTRE:HALF_WIDTH (number per unit area), e.g. 2.8e5:0.2e5.
    #[arg(long, value_parser = window)]
    pub(crate) density: Option<granular_edmd::analysis::velocities::Window>,
    /// Temperature window CENTRE:HALF_WIDTH, e.g. 0.11:0.0075.
    #[arg(long, value_parser = window)]
    pub(crate) temperature: Option<granular_edmd::analysis::velocities::Window>,
    /// Coarse-graining cells per side for the windows.
    #[arg(long, default_value_t = 100)]
    pub(crate) grid: usize,
    /// Output folder.
    #[arg(long, default_value = "out/fit")]
    pub(crate) out: PathBuf,
    /// Bootstrap replicates for the Goldhirsch–Tan uncertainties.
    #[arg(long, default_value_t = 16)]
    pub(crate) bootstrap: usize,
    /// Estimators: gt, mle or both.
    #[arg(long, default_value = "both")]
    pub(crate) method: granular_edmd::analysis::f1_report::Method,
    /// Harmonics J of the likelihood fit (default: chosen by BIC among 0..=6).
    #[arg(long)]
    pub(crate) harmonics: Option<usize>,
    /// Speed window of the likelihood fit, VMIN:VMAX (truncated likelihood), e.g. 0.05:0.6.
    #[arg(long, value_parser = speed_window)]
    pub(crate) speed_window: Option<[f64; 2]>,
    /// Velocities farther than 10 robust standard deviations from the median: auto (drop up
    /// to 0.1% of the data, refuse more), refuse, drop or keep.
    #[arg(long, default_value = "auto")]
    pub(crate) outliers: granular_edmd::analysis::screen::Outliers,
}

/// `granular-edmd fit`.
pub(crate) fn fit_command(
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
        outliers,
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
        outliers,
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
