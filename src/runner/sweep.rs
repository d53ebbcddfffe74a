//! Sweeps: one scene of any kind over a grid of key values and seed replicas, in parallel (feature `parallel`), task by task on a cluster, merged by `collect`.

use crate::error::{Error, Result};
use crate::scenes::periodic::PeriodicScene;
use crate::scenes::{AnyScene, Kind, Progress, SceneKind};
use std::path::Path;

/// One task of a sweep: a point of the parameter grid and, with replicas, a seed.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Task {
    /// Its folder under the sweep's output folder, e.g. `collision.restitution=0.5,seed=2`.
    pub name: String,
    /// `(key, value)` per swept key, values as written.
    pub values: Vec<(String, String)>,
    /// The seed of this replica (`initial.seed`, or `run.seed` of Couette and chute scenes;
    /// `None` without `--seeds`).
    pub seed: Option<u64>,
}

/// One finished run of a sweep of scenes of kind `K` (periodic by default).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(bound = "")]
pub struct SweepRun<K: SceneKind = PeriodicScene> {
    /// The task.
    pub task: Task,
    /// The run's summary.
    pub summary: K::Summary,
}

/// The tasks of a sweep: the Cartesian product of the swept values (the first key varying
/// slowest), each repeated for `seeds` replicas (seed = the scene's seed + 0, 1, …).
pub fn tasks(params: &[(String, Vec<String>)], seeds: Option<(u64, usize)>) -> Vec<Task> {
    let mut points: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for (key, values) in params {
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((key.clone(), v.clone()));
                    q
                })
            })
            .collect();
    }
    let replicas: Vec<Option<u64>> = match seeds {
        Some((base, k)) => (0..k as u64).map(|r| Some(base + r)).collect(),
        None => vec![None],
    };
    points
        .into_iter()
        .flat_map(|values| {
            replicas.iter().map(move |&seed| {
                let mut parts: Vec<String> =
                    values.iter().map(|(k, v)| format!("{k}={v}")).collect();
                if let Some(s) = seed {
                    parts.push(format!("seed={s}"));
                }
                Task {
                    name: parts.join(","),
                    values: values.clone(),
                    seed,
                }
            })
        })
        .collect()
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
    /// Overrides applied to every run before the swept keys.
    pub overrides: Vec<String>,
    /// The swept keys (dotted, or a bare name found in one table) and their values as TOML
    /// literals: the tasks are the grid of all combinations.
    pub params: Vec<(String, Vec<String>)>,
    /// Replicas per grid point, seeds counted up from the scene's own (`initial.seed`, or
    /// `run.seed` of Couette and chute scenes).
    pub seeds: Option<usize>,
    /// Run only this task (0-based), e.g. one element of a cluster's job array; the others
    /// are left to other processes and `collect` merges them.
    pub task_index: Option<usize>,
    /// The number of tasks the caller expects (a job array's size); a sweep of another size
    /// is an error before anything runs.
    pub task_count: Option<usize>,
    /// Runs at a time.
    pub jobs: usize,
    /// Continue an earlier sweep in the same folder: a task with checkpoints resumes from
    /// them, a task whose folder holds a complete run of the same scene is taken as done,
    /// the others start afresh.
    pub resume: bool,
}

/// File listing a sweep's scene kind and tasks (written by every invocation, read by
/// [`collect`]).
pub const TASKS_FILE: &str = "sweep-tasks.json";

/// The content of [`TASKS_FILE`].
#[derive(serde::Serialize, serde::Deserialize)]
struct TaskList {
    /// [`SceneKind::KIND`] of the swept scene.
    kind: String,
    tasks: Vec<Task>,
}
/// File a failed task leaves in its folder, with the error.
pub const ERROR_FILE: &str = "error.txt";

/// What a sweep (or [`collect`]) ended with.
#[derive(Clone, Debug)]
pub struct SweepOutcome<K: SceneKind = PeriodicScene> {
    /// Finished runs, in task order.
    pub runs: Vec<SweepRun<K>>,
    /// Tasks that failed, with their errors (recorded in their folders' `error.txt`).
    pub failed: Vec<(Task, String)>,
    /// Tasks stopped early with a checkpoint (a signal, the wall budget; not the event
    /// budget): `--resume` continues them.
    pub stopped: Vec<Task>,
    /// Tasks with no complete run yet (left to other processes, running, or killed).
    pub missing: Vec<Task>,
    /// Tasks this invocation left alone because another run holds their folder (see
    /// [`crate::runner::lock`]), with the error naming the holder; [`collect`] never fills it.
    pub busy: Vec<(Task, String)>,
}

impl SweepSpec {
    /// The scene of every task, validated, with the tasks (resolved keys); `K` is the
    /// scene's kind (see [`crate::scenes::Kind::of`]).
    pub fn scenes<K: SceneKind>(&self) -> Result<Vec<(Task, K)>> {
        self.grid::<K>()?
            .into_iter()
            .map(|t| {
                let scene = self.scene_of(&t)?;
                Ok((t, scene))
            })
            .collect()
    }

    /// Task `index` alone with its validated scene: what one worker of a sweep needs, without
    /// parsing every other task's scene.
    pub fn task<K: SceneKind>(&self, index: usize) -> Result<(Task, K)> {
        let mut grid = self.grid::<K>()?;
        let k = chosen(grid.len(), Some(index))?[0];
        let task = grid.swap_remove(k);
        let scene = self.scene_of(&task)?;
        Ok((task, scene))
    }

    /// The tasks (resolved keys, folder names, seeds), checked against `task_count`.
    fn grid<K: SceneKind>(&self) -> Result<Vec<Task>> {
        if self.params.is_empty() || self.params.iter().any(|(_, v)| v.is_empty()) {
            return Err(Error::scene(
                "--param",
                self.params
                    .iter()
                    .map(|(k, _)| k.as_str())
                    .collect::<Vec<_>>()
                    .join(" "),
                "at least one key with values: key=v1,v2,…",
            ));
        }
        if self.seeds == Some(0) {
            return Err(Error::scene("--seeds", 0, "at least one replica"));
        }
        let params: Vec<(String, Vec<String>)> = self
            .params
            .iter()
            .map(|(k, v)| Ok((resolve_key(&self.scene_text, k)?, v.clone())))
            .collect::<Result<_>>()?;
        let base = K::parse(&self.scene_text, &self.source_name, &self.overrides)?;
        let tasks = tasks(&params, self.seeds.map(|k| (base.seed(), k)));
        if let Some(n) = self.task_count
            && n != tasks.len()
        {
            return Err(Error::scene(
                "--tasks",
                n,
                format!("this sweep has {} tasks", tasks.len()),
            ));
        }
        Ok(tasks)
    }

    /// Task `t`'s scene: the overrides, then its values and seed; validated, and its folder
    /// name checked.
    fn scene_of<K: SceneKind>(&self, t: &Task) -> Result<K> {
        crate::model::validate::file_name(
            "--param (the task's folder)",
            &t.name,
            crate::model::validate::MAX_TASK_NAME_BYTES,
        )?;
        let mut o = self.overrides.clone();
        o.extend(t.values.iter().map(|(k, v)| format!("{k}={v}")));
        if let Some(seed) = t.seed {
            o.push(format!("{}={seed}", K::SEED_KEY));
        }
        let scene = K::parse(&self.scene_text, &self.source_name, &o)?;
        scene.validate()?;
        Ok(scene)
    }
}

/// The indices of the tasks to run out of `count`: `index` alone, or all of them.
fn chosen(count: usize, index: Option<usize>) -> Result<Vec<usize>> {
    match index {
        Some(i) if i >= count => Err(Error::scene(
            "--task-index",
            i,
            format!(
                "0 to {} (this sweep has {count} tasks)",
                count.saturating_sub(1)
            ),
        )),
        Some(i) => Ok(vec![i]),
        None => Ok((0..count).collect()),
    }
}

/// What one task of a sweep ended with (see [`run_task`]).
#[derive(Clone, Debug, PartialEq)]
pub enum TaskStatus {
    /// A complete run: this one, or one found in its folder when resuming.
    Finished,
    /// Stopped early with a checkpoint (a signal, the wall budget): a resumed sweep
    /// continues it.
    Stopped,
    /// The run failed; the error, also written to the task folder's `error.txt`.
    Failed(String),
    /// Another run holds the task's folder (the error names it); left alone.
    Busy(String),
    /// Not begun: a stop had been requested before its turn.
    NotStarted,
}

impl SweepSpec {
    /// Every task with its validated scene, after checking that `jobs` of the costliest
    /// runs fit the memory limit together; creates `out` and writes the task list there
    /// (`sweep-tasks.json`). Nothing runs: a bad key or value is an error before any task
    /// starts.
    pub fn plan<K: SceneKind>(&self, out: &Path, jobs: usize) -> Result<Vec<(Task, K)>> {
        let all = self.scenes::<K>()?;
        let chosen: Vec<&K> = chosen(all.len(), self.task_index)?
            .into_iter()
            .map(|k| &all[k].1)
            .collect();
        let jobs = jobs.max(1).min(chosen.len());
        // Memory: the `jobs` costliest runs at once must fit the limit together.
        let mut costs: Vec<(f64, &K)> = chosen
            .iter()
            .map(|&s| (s.memory().iter().map(|m| m.bytes).sum(), s))
            .collect();
        costs.sort_by(|a, b| b.0.total_cmp(&a.0));
        if let Some((_, worst)) = costs.first() {
            let concurrent: Vec<crate::runner::resources::Item> = costs
                .iter()
                .take(jobs)
                .flat_map(|(_, s)| s.memory())
                .collect();
            crate::runner::resources::check(
                &concurrent,
                crate::runner::resources::limit(worst.memory_limit_gib()),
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
        let list = TaskList {
            kind: K::KIND.name().into(),
            tasks: all.iter().map(|(t, _)| t.clone()).collect(),
        };
        // Plain structs with string keys: cannot fail.
        let json = serde_json::to_string_pretty(&list).expect("tasks serialize");
        crate::io::write_atomic(&out.join(TASKS_FILE), json.as_bytes())?;
        Ok(all)
    }
}

/// Runs one task of a sweep into `out/<task name>/`, as every task of [`sweep`] runs: under
/// the folder's lock; with `resume`, a folder with checkpoints continues from them and one
/// holding a complete run of the same scene is taken as done. A failed run is written to
/// the folder's `error.txt` and reported, not returned as an error: only a failure to record
/// it is one.
pub fn run_task<K: SceneKind>(
    task: &Task,
    scene: &K,
    out: &Path,
    resume: bool,
    progress: &mut dyn FnMut(Progress),
) -> Result<TaskStatus> {
    // After a stop request, tasks not yet begun are left for a resumed sweep.
    if crate::runner::stop::stop_requested().is_some() {
        return Ok(TaskStatus::NotStarted);
    }
    let dir = out.join(&task.name);
    // The task's folder is this run's before anything is written there (its run takes the
    // same lock again).
    let _lock = match crate::runner::lock::FolderLock::take(&dir) {
        Err(e @ Error::Locked { .. }) => return Ok(TaskStatus::Busy(e.to_string())),
        lock => lock?,
    };
    let error_file = dir.join(ERROR_FILE);
    if error_file.exists() {
        std::fs::remove_file(&error_file).map_err(|e| Error::io(&error_file, e))?;
    }
    let result = match resume {
        true if dir.join(crate::io::checkpoint::FOLDER).is_dir() => {
            crate::io::checkpoint::latest(&dir).and_then(|c| scene.run_in(&dir, Some(&c), progress))
        }
        true => match finished(&dir, scene) {
            Ok(Some(summary)) => Ok(summary),
            Ok(None) => scene.run_in(&dir, None, progress),
            Err(e) => Err(e),
        },
        false => scene.run_in(&dir, None, progress),
    };
    match result {
        Ok(summary) if K::complete(&summary) => Ok(TaskStatus::Finished),
        Ok(_) => Ok(TaskStatus::Stopped),
        Err(e) => {
            crate::io::write_atomic(&error_file, format!("{e}\n").as_bytes())?;
            Ok(TaskStatus::Failed(e.to_string()))
        }
    }
}

/// Runs the sweep's tasks (all, or `task_index` alone), `jobs` at a time, each into
/// `out/<task name>/` ([`run_task`]); a failed task is recorded (`error.txt`) and the others
/// go on. Writes the task list (`sweep-tasks.json`) and, over the tasks finished so far,
/// `sweep.json`, `sweep.csv` and, with replicas, `sweep-mean.csv` (see [`collect`]).
/// `progress` receives the task's index.
pub fn sweep<K: SceneKind>(
    spec: &SweepSpec,
    out: &Path,
    progress: &(dyn Fn(usize, Progress) + Sync),
) -> Result<SweepOutcome<K>> {
    let all = spec.plan::<K>(out, spec.jobs)?;
    let chosen = chosen(all.len(), spec.task_index)?;
    let busy = std::sync::Mutex::new(Vec::new());
    let task = |k: usize| -> Result<()> {
        let (t, scene) = &all[k];
        if let TaskStatus::Busy(e) = run_task(t, scene, out, spec.resume, &mut |p| progress(k, p))?
        {
            // A poisoned list only means another task panicked; the list is still whole.
            let mut b = busy.lock().unwrap_or_else(|p| p.into_inner());
            b.push((t.clone(), e));
        }
        Ok(())
    };
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(spec.jobs.max(1).min(chosen.len()))
            .build()
            .map_err(|e| Error::Input(format!("thread pool: {e}")))?;
        pool.install(|| chosen.par_iter().try_for_each(|&k| task(k)))?;
    }
    // Without the `parallel` feature the tasks run one after the other.
    #[cfg(not(feature = "parallel"))]
    chosen.iter().try_for_each(|&k| task(k))?;
    // One task of a job array leaves the merged tables to `collect` (other tasks may be
    // finishing at the same moment).
    let mut outcome = if spec.task_index.is_some() {
        scan(out)
    } else {
        collect(out)
    }?;
    outcome.busy = busy.into_inner().unwrap_or_else(|p| p.into_inner());
    outcome.busy.sort_by_key(|(t, _)| t.name.clone());
    Ok(outcome)
}

/// The scene kind ([`SceneKind::KIND`]) of the sweep in `out`, from its task list (lists
/// written before sweeps took every kind are of periodic scenes).
pub fn kind_in(out: &Path) -> Result<Kind> {
    let list = read_tasks(out)?;
    Kind::named(&list.kind).ok_or_else(|| {
        Error::Input(format!(
            "{}: a sweep of unknown kind `{}`",
            out.join(TASKS_FILE).display(),
            list.kind
        ))
    })
}

fn read_tasks(out: &Path) -> Result<TaskList> {
    let path = out.join(TASKS_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let bad = |e: serde_json::Error| Error::Input(format!("{}: {e}", path.display()));
    match serde_json::from_str::<TaskList>(&text) {
        Ok(list) => Ok(list),
        // The earlier format: a bare list of tasks, of a periodic sweep.
        Err(e) => match serde_json::from_str::<Vec<Task>>(&text) {
            Ok(tasks) => Ok(TaskList {
                kind: PeriodicScene::KIND.name().into(),
                tasks,
            }),
            Err(_) => Err(bad(e)),
        },
    }
}

/// The summary of a complete run of `scene` in `dir`, if that is what `dir` holds; a
/// folder holding a run of another scene is an error naming the keys that differ.
fn finished<K: SceneKind>(dir: &Path, scene: &K) -> Result<Option<K::Summary>> {
    let here = scene.any();
    let Some(saved) = AnyScene::of_folder(dir)? else {
        return Ok(None);
    };
    saved
        .check_same(&here)
        .map_err(|e| Error::Input(format!("{}: a run of another scene: {e}", dir.display())))?;
    let path = dir.join("summary.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    let summary: K::Summary = serde_json::from_str(&text)
        .map_err(|e| Error::Input(format!("{}: {e}", path.display())))?;
    Ok(K::complete(&summary).then_some(summary))
}

/// Merges the finished tasks of the sweep in `out` (from any number of processes or
/// machines) into `sweep.json` and `sweep.csv`, and, with replicas, `sweep-mean.csv`:
/// per grid point the mean over its replicas with the standard error of that mean
/// (`s/√K`); lists failed tasks (their `error.txt`) and missing ones. `K` must be the
/// sweep's kind (see [`kind_in`]).
pub fn collect<K: SceneKind>(out: &Path) -> Result<SweepOutcome<K>> {
    let outcome = scan(out)?;
    // Plain structs with string keys (NaN becomes null): cannot fail.
    let json = serde_json::to_string_pretty(&outcome.runs).expect("sweep serializes");
    crate::io::write_atomic(&out.join("sweep.json"), json.as_bytes())?;
    crate::io::write_atomic(&out.join("sweep.csv"), table(&outcome.runs).as_bytes())?;
    if outcome.runs.iter().any(|r| r.task.seed.is_some()) {
        crate::io::write_atomic(
            &out.join("sweep-mean.csv"),
            replica_means(&outcome.runs).as_bytes(),
        )?;
    }
    Ok(outcome)
}

/// The state of every task of the sweep in `out`, from its folders.
fn scan<K: SceneKind>(out: &Path) -> Result<SweepOutcome<K>> {
    let list = read_tasks(out)?;
    if list.kind != K::KIND.name() {
        return Err(Error::Input(format!(
            "{} holds a sweep of {} scenes, not {}",
            out.display(),
            list.kind,
            K::KIND.name()
        )));
    }
    let mut outcome = SweepOutcome {
        runs: Vec::new(),
        failed: Vec::new(),
        stopped: Vec::new(),
        missing: Vec::new(),
        busy: Vec::new(),
    };
    for t in list.tasks {
        let dir = out.join(&t.name);
        if let Ok(e) = std::fs::read_to_string(dir.join(ERROR_FILE)) {
            outcome.failed.push((t, e.trim().to_string()));
            continue;
        }
        let summary = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|text| serde_json::from_str::<K::Summary>(&text).ok());
        match summary {
            Some(summary) if K::complete(&summary) => {
                outcome.runs.push(SweepRun { task: t, summary })
            }
            Some(s)
                if K::core(&s)
                    .stopped
                    .is_some_and(crate::runner::stop::Stop::resumable)
                    && crate::io::checkpoint::any(&dir) =>
            {
                outcome.stopped.push(t)
            }
            _ => outcome.missing.push(t),
        }
    }
    Ok(outcome)
}

/// The scalar results of a run that the tables report: name, value, standard error.
fn scalars<K: SceneKind>(m: &K::Summary) -> Vec<(&'static str, f64, f64)> {
    K::scalars(m)
        .into_iter()
        .map(|(n, e)| (n, e.mean, e.stderr))
        .collect()
}

/// Replicas averaged per grid point: mean of each scalar over the replicas and the standard
/// error of that mean from their spread (`s/√K`; empty with one replica).
pub fn replica_means<K: SceneKind>(runs: &[SweepRun<K>]) -> String {
    let Some(first) = runs.first() else {
        return String::new();
    };
    let keys: Vec<&str> = first.task.values.iter().map(|(k, _)| k.as_str()).collect();
    let mut s = keys.join(",");
    s += ",replicas";
    for (name, _, _) in scalars::<K>(&first.summary) {
        s += &format!(",{name},{name}_err");
    }
    s += "\n";
    let mut points: Vec<&Vec<(String, String)>> = Vec::new();
    for r in runs {
        if !points.contains(&&r.task.values) {
            points.push(&r.task.values);
        }
    }
    for p in points {
        let group: Vec<&SweepRun<K>> = runs.iter().filter(|r| &r.task.values == p).collect();
        let k = group.len() as f64;
        let cols: Vec<Vec<f64>> = group
            .iter()
            .map(|r| scalars::<K>(&r.summary).iter().map(|c| c.1).collect())
            .collect();
        s += &p
            .iter()
            .map(|(_, v)| v.as_str())
            .collect::<Vec<_>>()
            .join(",");
        s += &format!(",{}", group.len());
        for c in 0..cols[0].len() {
            let mean = cols.iter().map(|r| r[c]).sum::<f64>() / k;
            let var = cols.iter().map(|r| (r[c] - mean).powi(2)).sum::<f64>() / (k - 1.0);
            let err = if group.len() > 1 {
                (var / k).sqrt()
            } else {
                f64::NAN
            };
            s += &format!(",{mean},{err}");
        }
        s += "\n";
    }
    s
}

/// The sweep as CSV: the swept values (and the seed), each scalar with its standard error,
/// then the run's length and cost.
pub fn table<K: SceneKind>(runs: &[SweepRun<K>]) -> String {
    let Some(first) = runs.first() else {
        return String::new();
    };
    let mut s: String = first
        .task
        .values
        .iter()
        .map(|(k, _)| k.clone())
        .collect::<Vec<_>>()
        .join(",");
    if first.task.seed.is_some() {
        s += ",seed";
    }
    for (name, _, _) in scalars::<K>(&first.summary) {
        s += &format!(",{name},{name}_err");
    }
    s += &format!(
        ",{},wall_seconds,collisions_per_second\n",
        K::cost(&first.summary).length_name
    );
    for r in runs {
        let m = &r.summary;
        s += &r
            .task
            .values
            .iter()
            .map(|(_, v)| v.as_str())
            .collect::<Vec<_>>()
            .join(",");
        if let Some(seed) = r.task.seed {
            s += &format!(",{seed}");
        }
        for (_, v, e) in scalars::<K>(m) {
            s += &format!(",{v},{e}");
        }
        let c = K::cost(m);
        s += &format!(
            ",{},{:.3},{:.1}\n",
            c.length, c.wall_seconds, c.collisions_per_second
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_form_the_grid_with_replicas() {
        let p = vec![
            ("a.x".to_string(), vec!["1".to_string(), "2".to_string()]),
            (
                "b.y".to_string(),
                vec!["3".to_string(), "4".to_string(), "5".to_string()],
            ),
        ];
        let t = tasks(&p, Some((7, 2)));
        assert_eq!(t.len(), 12);
        assert_eq!(t[0].name, "a.x=1,b.y=3,seed=7");
        assert_eq!(t[1].name, "a.x=1,b.y=3,seed=8");
        assert_eq!(t[11].name, "a.x=2,b.y=5,seed=8");
        assert_eq!(tasks(&p, None).len(), 6);
    }

    #[test]
    fn task_lists_name_their_kind_and_older_ones_are_periodic() {
        let dir = std::env::temp_dir().join(format!("gedmd-tasks-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let older = r#"[{"name": "a.x=1", "values": [["a.x", "1"]], "seed": null}]"#;
        std::fs::write(dir.join(TASKS_FILE), older).unwrap();
        assert_eq!(kind_in(&dir).unwrap(), Kind::Periodic);
        assert_eq!(read_tasks(&dir).unwrap().tasks[0].name, "a.x=1");
        let list = TaskList {
            kind: "chute".into(),
            tasks: tasks(&[("chute.angle".into(), vec!["0.2".into()])], Some((1, 2))),
        };
        std::fs::write(dir.join(TASKS_FILE), serde_json::to_string(&list).unwrap()).unwrap();
        assert_eq!(kind_in(&dir).unwrap(), Kind::Chute);
        let e = scan::<PeriodicScene>(&dir).unwrap_err().to_string();
        assert!(e.contains("a sweep of chute scenes, not periodic"), "{e}");
        std::fs::write(dir.join(TASKS_FILE), "{").unwrap();
        assert!(kind_in(&dir).unwrap_err().to_string().contains(TASKS_FILE));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bare_keys_resolve_to_their_table() {
        let s = crate::scenes::periodic::SYSTEM_I;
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
