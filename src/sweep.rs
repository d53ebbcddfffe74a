//! Sweeps: one scene run over a list of values of one key, in parallel (rayon, feature `parallel`).

use crate::error::{Error, Result};
use crate::run::{Progress, RunSummary, run};
use crate::scene::Scene;
use std::path::Path;

/// One run of a sweep.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SweepRun {
    /// The swept key's value, as written.
    pub value: String,
    /// The run's summary.
    pub summary: RunSummary,
}

/// Resolves a key: dotted keys stand as they are; a bare name (`restitution`) is looked up
/// among the scene's tables and must name exactly one key.
pub fn resolve_key(scene_text: &str, key: &str) -> Result<String> {
    if key.contains('.') {
        return Ok(key.to_string());
    }
    let table: toml::Table = scene_text
        .parse()
        .map_err(|e: toml::de::Error| Error::Input(format!("scene: {e}")))?;
    let mut found: Vec<String> = table
        .iter()
        .filter_map(|(name, v)| {
            v.as_table()
                .filter(|t| t.contains_key(key))
                .map(|_| format!("{name}.{key}"))
        })
        .collect();
    if table.contains_key(key) {
        found.push(key.to_string());
    }
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(Error::scene(
            "--param",
            key,
            "a key of the scene, e.g. collision.restitution",
        )),
        _ => Err(Error::scene(
            "--param",
            key,
            format!("ambiguous: one of {}", found.join(", ")),
        )),
    }
}

/// What to sweep.
#[derive(Clone, Debug)]
pub struct SweepSpec {
    /// Scene TOML text.
    pub scene_text: String,
    /// Its name for error messages.
    pub source_name: String,
    /// Overrides applied to every run before the swept key.
    pub overrides: Vec<String>,
    /// The swept key (dotted, or a bare name found in one table).
    pub key: String,
    /// Its values, as TOML literals.
    pub values: Vec<String>,
    /// Runs at a time.
    pub jobs: usize,
    /// Continue an earlier sweep in the same folder: a task with checkpoints resumes from
    /// them, a task whose folder holds a complete run of the same scene is taken as done,
    /// the others start afresh.
    pub resume: bool,
}

/// Runs the scene once per value, `jobs` at a time, writing each run to
/// `out/<key>=<value>/` and the combined table to `out/sweep.json` and `out/sweep.csv`.
/// `progress` receives the run's index.
pub fn sweep(
    spec: &SweepSpec,
    out: &Path,
    progress: &(dyn Fn(usize, Progress) + Sync),
) -> Result<Vec<SweepRun>> {
    let SweepSpec {
        scene_text,
        source_name,
        overrides,
        key,
        values,
        jobs,
        resume,
    } = spec;
    let jobs = *jobs;
    if values.is_empty() {
        return Err(Error::scene(
            "--param",
            key,
            "at least one value: key=v1,v2,…",
        ));
    }
    let key = resolve_key(scene_text, key)?;
    // Validate every scene before running any.
    let scenes: Vec<Scene> = values
        .iter()
        .map(|v| {
            let mut o = overrides.to_vec();
            o.push(format!("{key}={v}"));
            Scene::parse(scene_text, source_name, &o)
        })
        .collect::<Result<_>>()?;
    // Memory: the `jobs` costliest runs at once must fit the limit together.
    for scene in &scenes {
        scene.validate()?;
    }
    let mut costs: Vec<(f64, &Scene)> = scenes
        .iter()
        .map(|s| (s.memory().iter().map(|i| i.bytes).sum(), s))
        .collect();
    costs.sort_by(|a, b| b.0.total_cmp(&a.0));
    if let Some((_, worst)) = costs.first() {
        let concurrent: Vec<crate::resources::Item> = costs
            .iter()
            .take(jobs.max(1))
            .flat_map(|(_, s)| s.memory())
            .collect();
        crate::resources::check(
            &concurrent,
            crate::resources::limit(worst.engine.memory_limit_gib),
        )
        .map_err(|e| match e {
            Error::Scene {
                key,
                value,
                allowed,
            } => Error::Scene {
                key,
                value,
                allowed: format!("{allowed} (with {jobs} runs at a time: lower --jobs)"),
            },
            e => e,
        })?;
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let task = |k: usize, (scene, value): (&Scene, &String)| -> Result<SweepRun> {
        let dir = out.join(format!("{key}={value}"));
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        let mut show = |p| progress(k, p);
        let summary = match *resume {
            true if dir.join(crate::checkpoint::FOLDER).is_dir() => {
                let checkpoint = crate::checkpoint::latest(&dir)?;
                crate::run::resume(scene, &checkpoint, &dir, &mut show)?
            }
            true => match finished(&dir, scene)? {
                Some(summary) => summary,
                None => run(scene, Some(&dir), &mut show)?,
            },
            false => run(scene, Some(&dir), &mut show)?,
        };
        Ok(SweepRun {
            value: value.clone(),
            summary,
        })
    };
    #[cfg(feature = "parallel")]
    let runs: Vec<SweepRun> = {
        use rayon::prelude::*;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs.max(1))
            .build()
            .map_err(|e| Error::Input(format!("thread pool: {e}")))?;
        pool.install(|| {
            scenes
                .par_iter()
                .zip(values)
                .enumerate()
                .map(|(k, sv)| task(k, sv))
                .collect::<Result<_>>()
        })?
    };
    // Without the `parallel` feature the tasks run one after the other.
    #[cfg(not(feature = "parallel"))]
    let runs: Vec<SweepRun> = scenes
        .iter()
        .zip(values)
        .enumerate()
        .map(|(k, sv)| task(k, sv))
        .collect::<Result<_>>()?;
    // Plain structs with string keys (NaN becomes null): cannot fail.
    let json = serde_json::to_string_pretty(&runs).expect("sweep serializes");
    crate::io::write_atomic(&out.join("sweep.json"), json.as_bytes())?;
    crate::io::write_atomic(&out.join("sweep.csv"), table(&key, &runs).as_bytes())?;
    Ok(runs)
}

/// The summary of a complete run of `scene` in `dir`, if that is what `dir` holds; a
/// folder holding a run of another scene is an error naming the keys that differ.
fn finished(dir: &Path, scene: &Scene) -> Result<Option<RunSummary>> {
    let here = crate::checkpoint::SavedScene::Periodic(scene.clone());
    let Some(saved) = crate::checkpoint::read_scene(dir, &here)? else {
        return Ok(None);
    };
    saved
        .check_same(&here)
        .map_err(|e| Error::Input(format!("{}: a run of another scene: {e}", dir.display())))?;
    let path = dir.join("summary.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    let summary: RunSummary = serde_json::from_str(&text)
        .map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
    Ok(summary.complete.then_some(summary))
}

/// The sweep as CSV: the value, then each scalar with its standard error.
pub fn table(key: &str, runs: &[SweepRun]) -> String {
    let mut s = format!(
        "{key},temperature,temperature_err,temperature_cell,temperature_cell_err,flatness,flatness_err,\
         pressure,pressure_err,normal_stress_difference_ratio,nsd_err,shear_stress_ratio,ssr_err,\
         collisions_per_particle,wall_seconds,collisions_per_second\n"
    );
    for r in runs {
        let m = &r.summary;
        let (tc, nsd, ssr) = match &m.measured {
            Some(x) => (
                x.temperature_cell
                    .map_or((f64::NAN, f64::NAN), |e| (e.mean, e.stderr)),
                (
                    x.normal_stress_difference_ratio.mean,
                    x.normal_stress_difference_ratio.stderr,
                ),
                (x.shear_stress_ratio.mean, x.shear_stress_ratio.stderr),
            ),
            None => (
                (f64::NAN, f64::NAN),
                (f64::NAN, f64::NAN),
                (f64::NAN, f64::NAN),
            ),
        };
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3},{:.1}\n",
            r.value,
            m.temperature.mean,
            m.temperature.stderr,
            tc.0,
            tc.1,
            m.flatness.mean,
            m.flatness.stderr,
            m.pressure.mean,
            m.pressure.stderr,
            nsd.0,
            nsd.1,
            ssr.0,
            ssr.1,
            m.collisions_per_particle,
            m.wall_seconds,
            m.collisions_per_second
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bare_keys_resolve_to_their_table() {
        let s = crate::scene::SYSTEM_I;
        assert_eq!(
            resolve_key(s, "restitution").unwrap(),
            "collision.restitution"
        );
        assert_eq!(resolve_key(s, "collision.tc").unwrap(), "collision.tc");
        assert!(
            resolve_key(s, "nonsense")
                .unwrap_err()
                .to_string()
                .contains("nonsense")
        );
    }
}
