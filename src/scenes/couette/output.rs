//! A Couette run's outputs: summary.json, profiles, series and plots.

use super::summary::{CouetteRunOutput, TheoryProfile, WidthAverage};
use crate::error::{Error, Result};
use crate::measure::stats::Estimate;
use serde::Serialize;
use std::path::Path;

/// Writes `summary.json`, `series.npy` (`[t/t_r, w/w_s, S_yx*, S_yy*, wall S_yx*, u_w/u_s]`),
/// `profile.json`, `tracers.npy`, `intruder.npy`, `cycle.npy` and PNG plots into `dir`;
/// then, if the run is complete, removes the checkpoints [`run`](super::run()) wrote in `dir`.
pub fn write(out: &CouetteRunOutput, dir: &Path, plots: bool) -> Result<Vec<String>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let json = |name: &str, v: String| crate::io::write_atomic(&dir.join(name), v.as_bytes());
    let pretty = |v: &dyn ErasedJson| v.pretty();
    json("profile.json", pretty(&out.profile))?;
    let rows: Vec<f64> = out
        .series
        .iter()
        .flat_map(|r| {
            [
                r.time,
                r.w,
                r.shear_stress,
                r.normal_stress,
                r.wall_shear_stress,
                r.wall_speed,
            ]
        })
        .collect();
    crate::io::npy::write_f64(&dir.join("series.npy"), &[out.series.len(), 6], &rows)?;
    if !out.tracers.is_empty() {
        let flat: Vec<f64> = out.tracers.iter().flatten().flatten().copied().collect();
        let shape = [out.tracers.len(), out.tracers[0].len(), 2];
        crate::io::npy::write_f64(&dir.join("tracers.npy"), &shape, &flat)?;
    }
    if !out.intruder.is_empty() {
        let flat: Vec<f64> = out.intruder.iter().flatten().copied().collect();
        crate::io::npy::write_f64(&dir.join("intruder.npy"), &[out.intruder.len(), 7], &flat)?;
    }
    if !out.cycle.is_empty() {
        let flat: Vec<f64> = out.cycle.iter().flatten().copied().collect();
        crate::io::npy::write_f64(&dir.join("cycle.npy"), &[out.cycle.len(), 4], &flat)?;
    }
    let mut notes = Vec::new();
    if plots {
        use crate::io::plot::{Series, lines};
        let p = &out.profile;
        let pts = |v: &[Estimate]| p.y.iter().zip(v).map(|(y, e)| (*y, e.mean)).collect();
        let errs = |v: &[Estimate]| v.iter().map(|e| e.stderr).collect();
        let theory = |f: fn(&TheoryProfile) -> &Vec<f64>, name: &str| {
            p.theory.as_ref().map(|t| {
                Series::line(
                    name,
                    t.y.iter().copied().zip(f(t).iter().copied()).collect(),
                )
            })
        };
        let mut w = vec![Series::points("w/w_s", pts(&p.w), Some(errs(&p.w)))];
        w.extend(theory(|t| &t.w, "w/w_s, Babic's theory"));
        notes.extend(lines(
            &dir.join("profile_w.png"),
            "steady strip profile",
            "y / L",
            "w / w_s",
            &w,
        )?);
        notes.extend(lines(
            &dir.join("profile_c_u.png"),
            "steady strip profile",
            "y / L",
            "c, u/u_s",
            &[
                Series::points("c", pts(&p.concentration), Some(errs(&p.concentration))),
                Series::points("u/u_s", pts(&p.velocity), Some(errs(&p.velocity))),
            ]
            .into_iter()
            .chain(theory(|t| &t.concentration, "c, theory"))
            .chain(theory(|t| &t.velocity, "u/u_s, theory"))
            .collect::<Vec<_>>(),
        )?);
        let s = |f: fn(&WidthAverage) -> f64| out.series.iter().map(|r| (r.time, f(r))).collect();
        notes.extend(lines(
            &dir.join("series.png"),
            "width averages",
            "t / t_r",
            "scaled",
            &[
                Series::line("w/w_s", s(|r| r.w)),
                Series::line("S_yx*", s(|r| r.shear_stress)),
                Series::line("S_yy*", s(|r| r.normal_stress)),
            ],
        )?);
    }
    let mut summary = out.summary.clone();
    summary.run.warnings.extend(notes.iter().cloned());
    summary.run.portable(dir);
    json("summary.json", pretty(&summary))?;
    // A complete run needs its checkpoints no more (see `run_in`).
    if summary.run.complete {
        crate::io::checkpoint::clear_folder(dir)?;
    }
    Ok(notes)
}

/// Pretty JSON of plain data (object-safe, so one closure serves every type).
trait ErasedJson {
    fn pretty(&self) -> String;
}

impl<T: Serialize> ErasedJson for T {
    fn pretty(&self) -> String {
        // Only called on plain structs with string keys (NaN becomes null): cannot fail.
        serde_json::to_string_pretty(self).expect("plain data serializes")
    }
}
