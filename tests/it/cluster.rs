//! Runs that end the way clusters end them: SIGTERM and SIGUSR1 at random moments (some
//! while a checkpoint is being written) stop a run with a checkpoint and the status 75, and
//! resuming, in a moved folder too, ends with the uninterrupted run's outputs; a second signal
//! ends the run at once; the wall-clock budget stops and resumes alike; a second run into a
//! folder in use is refused at once and leaves the first's outputs as they would be; a sweep
//! task stopped by SIGTERM resumes.

use super::resume::{
    PERIODIC, SCHEDULE, assert_same_outputs, cli, dir, finish, periodic, random_delays,
    resume_args, sweep_args,
};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The exit status of a run stopped early with a checkpoint.
const STOPPED: i32 = 75;

/// Sampling at once, for 200 collisions per particle: with a long `run.sample_interval`,
/// intervals of a second or more.
const LONG_INTERVALS: &[&str] = &[
    "--set",
    "run.transient_collisions_per_particle=0",
    "--set",
    "run.sampling_collisions_per_particle=200",
];

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{name}");
}

/// Waits for `child` at most `limit`.
fn wait_at_most(child: &mut Child, limit: Duration) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        assert!(
            start.elapsed() < limit,
            "the run did not end within {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Whether a checkpoint is being written in `out` (its temporary file exists).
fn writing(out: &Path) -> bool {
    std::fs::read_dir(out.join("checkpoints"))
        .map(|d| {
            d.flatten()
                .any(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        })
        .unwrap_or(false)
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Runs the periodic scene into `out` and stops it with `name` again and again — at the
/// given delays, and every other time the moment a checkpoint write is seen under way — then
/// lets it finish. Every stop must exit with [`STOPPED`] and a summary that names the signal.
/// After the first stop, the run folder moves to `moved`. Returns the final folder and how many signals
/// fell inside a checkpoint write.
fn signal_and_resume(name: &str, out: &Path, moved: &Path, delays: &[f64]) -> usize {
    let mut at = out.to_path_buf();
    let mut during_write = 0;
    for (k, &delay) in delays.iter().enumerate() {
        if k == 1 {
            std::fs::rename(&at, moved).unwrap();
            at = moved.to_path_buf();
        }
        let a = if at.join("scene.toml").is_file() {
            resume_args(&at)
        } else {
            periodic(&at, SCHEDULE)
        };
        let mut child = cli(&a).stderr(Stdio::piped()).spawn().unwrap();
        let start = Instant::now();
        let on_write = k % 2 == 1;
        while start.elapsed().as_secs_f64() < delay && !(on_write && writing(&at)) {
            std::thread::sleep(Duration::from_micros(200));
        }
        during_write += writing(&at) as usize;
        signal(&child, name);
        let status = wait_at_most(&mut child, Duration::from_secs(30));
        let s = summary(&at);
        if s["complete"] == true {
            assert!(status.success(), "{status:?}");
            break;
        }
        assert_eq!(status.code(), Some(STOPPED), "{name}: {status:?}");
        assert_eq!(s["stopped"], name, "{s}");
        assert!(at.join("checkpoints").is_dir());
    }
    finish(cli(&resume_args(&at)));
    assert_eq!(at, moved, "the run ended before the folder moved");
    during_write
}

fn signals_stop_and_resume(name: &str, seed: u64) {
    let (whole, cut, moved) = (
        dir(&format!("{name}-whole")),
        dir(&format!("{name}-cut")),
        dir(&format!("{name}-moved")),
    );
    finish(cli(&periodic(&whole, SCHEDULE)));
    let delays = random_delays(seed, 6, 0.1..0.35);
    let during = signal_and_resume(name, &cut, &moved, &delays);
    eprintln!("{name} at {delays:.2?} s, {during} of them during a checkpoint write");
    assert_same_outputs(&whole, &moved);
    // Portable: the summary names no folder the run was in.
    let text = std::fs::read_to_string(moved.join("summary.json")).unwrap();
    for d in [&cut, &moved] {
        assert!(!text.contains(&d.display().to_string()), "{text}");
    }
    for d in [whole, cut, moved] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn sigterm_at_random_moments_stops_with_a_checkpoint_that_resumes_to_the_uninterrupted_outputs() {
    signals_stop_and_resume("SIGTERM", 31);
}

#[test]
fn sigusr1_at_random_moments_stops_with_a_checkpoint_that_resumes_to_the_uninterrupted_outputs() {
    signals_stop_and_resume("SIGUSR1", 32);
}

#[test]
fn a_second_signal_ends_the_run_at_once_and_its_checkpoints_still_resume() {
    let out = dir("second-signal");
    // Sample intervals of about a second: the first signal's stop waits for the next one.
    let long = [LONG_INTERVALS, &["--set", "run.sample_interval=50"]].concat();
    let mut child = cli(&periodic(&out, &[SCHEDULE, &long[..]].concat()))
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(600));
    signal(&child, "TERM");
    std::thread::sleep(Duration::from_millis(100));
    signal(&child, "TERM");
    let sent = Instant::now();
    let status = wait_at_most(&mut child, Duration::from_secs(30));
    assert_eq!(
        status.signal(),
        Some(15),
        "ended by SIGTERM itself: {status:?}"
    );
    assert!(
        sent.elapsed() < Duration::from_millis(500),
        "{:?} after the second signal",
        sent.elapsed()
    );
    // Whatever the second signal cut short, the folder resumes to the end.
    finish(cli(&resume_args(&out)));
    assert_eq!(summary(&out)["complete"], true);
    std::fs::remove_dir_all(out).ok();
}

#[test]
fn the_wall_budget_stops_with_a_checkpoint_and_resumes_to_the_uninterrupted_outputs() {
    let (whole, cut) = (dir("wall-whole"), dir("wall-cut"));
    finish(cli(&periodic(&whole, SCHEDULE)));
    // 0.6 s a process, of a run of about 1.5 s.
    let budget_s = 0.6;
    let budget = ["--set", "run.max_wall_minutes=0.01"];
    let mut stops = 0;
    for k in 0..20 {
        let a = match k {
            0 => periodic(&cut, &[SCHEDULE, &budget[..]].concat()),
            _ => resume_args(&cut),
        };
        let start = Instant::now();
        let out = cli(&a).stderr(Stdio::piped()).output().unwrap();
        let took = start.elapsed().as_secs_f64();
        let s = summary(&cut);
        if out.status.success() {
            assert_eq!(s["complete"], true);
            break;
        }
        stops += 1;
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(STOPPED), "{stderr}");
        assert_eq!(s["stopped"], "wall budget", "{s}");
        assert!(stderr.contains("--resume"), "{stderr}");
        let notes = s["warnings"].as_array().unwrap();
        assert!(
            notes
                .iter()
                .any(|w| w.as_str().unwrap().contains("--resume")),
            "{notes:?}"
        );
        // Every process makes progress, and stops within its budget (plus starting and
        // writing its outputs, which come after the loop the budget counts).
        eprintln!("process {k}: {took:.2} s");
        assert!(
            took < budget_s + 1.0,
            "{took:.2} s with a {budget_s} s budget"
        );
    }
    assert!(stops >= 1, "the budget never stopped the run");
    assert_same_outputs(&whole, &cut);
    for d in [whole, cut] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn a_second_run_into_a_folder_in_use_is_refused_at_once_and_the_first_runs_undisturbed() {
    let (alone, shared) = (dir("lock-alone"), dir("lock-shared"));
    finish(cli(&periodic(&alone, SCHEDULE)));
    let mut first = cli(&periodic(&shared, SCHEDULE))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !shared.join("scene.toml").is_file() {
        assert!(start.elapsed() < Duration::from_secs(10));
        std::thread::sleep(Duration::from_millis(2));
    }
    let other_scene = ["--set", "collision.restitution=0.9"];
    for second in [
        periodic(&shared, &[SCHEDULE, &other_scene[..]].concat()),
        resume_args(&shared),
    ] {
        let t = Instant::now();
        let out = cli(&second).stderr(Stdio::piped()).output().unwrap();
        let took = t.elapsed();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.contains(&format!("pid {}", first.id())) && stderr.contains("in use"),
            "{stderr}"
        );
        assert!(took < Duration::from_secs(1), "refused after {took:?}");
    }
    assert!(
        first.try_wait().unwrap().is_none(),
        "the first run should still be running (a slower machine would need a longer run)"
    );
    let status = wait_at_most(&mut first, Duration::from_secs(60));
    assert!(status.success(), "{status:?}");
    assert_same_outputs(&alone, &shared);
    for d in [alone, shared] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn a_sweep_stopped_by_sigterm_checkpoints_its_tasks_and_resumes() {
    let (whole, cut) = (dir("sweep-term-whole"), dir("sweep-term-cut"));
    let keys: Vec<&str> = PERIODIC.iter().skip(1).step_by(2).copied().collect();
    let sweep = |out: &Path| sweep_args(out, &keys);
    finish(cli(&sweep(&whole)));
    let mut child = cli(&sweep(&cut)).stderr(Stdio::piped()).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(800));
    signal(&child, "TERM");
    let status = wait_at_most(&mut child, Duration::from_secs(30));
    assert_eq!(status.code(), Some(STOPPED), "{status:?}");
    let stopped: Vec<_> = ["0.5", "0.7", "0.9"]
        .iter()
        .map(|e| cut.join(format!("collision.restitution={e}")))
        .filter(|d| d.join("checkpoints").is_dir())
        .collect();
    assert!(!stopped.is_empty(), "no task left a checkpoint");
    for d in &stopped {
        assert_eq!(summary(d)["stopped"], "SIGTERM");
    }
    let mut resume = sweep(&cut);
    resume.push("--resume".into());
    finish(cli(&resume));
    assert_same_outputs(&whole, &cut);
    for d in [whole, cut] {
        std::fs::remove_dir_all(d).ok();
    }
}

#[test]
fn the_wall_budget_also_ends_an_interval_that_outlasts_it() {
    let out = dir("wall-inside");
    // One interval of about 2 s against a budget of 0.6 s: the deadline inside the stretch
    // ends it (checked every 20 N events, ~0.2 s here), without a checkpoint. No elastic
    // phase: its short stretch first would let a loaded machine's pace stop the run before
    // the long interval began (status 75), which is not what this test is about.
    let budget = [
        "--set",
        "run.elastic_collisions_per_particle=0",
        "--set",
        "run.sample_interval=100",
        "--set",
        "run.max_wall_minutes=0.01",
    ];
    let long = [LONG_INTERVALS, &budget[..]].concat();
    let start = Instant::now();
    let o = cli(&periodic(&out, &[SCHEDULE, &long[..]].concat()))
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let took = start.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&o.stderr);
    // Not resumable with progress: not the status a job script requeues on.
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    let s = summary(&out);
    assert_eq!(s["complete"], false);
    assert_eq!(s["stopped"], "wall budget, inside an interval", "{s}");
    assert!(stderr.contains("raise run.max_wall_minutes"), "{stderr}");
    assert!(took < 0.6 + 1.0, "{took:.2} s with a 0.6 s budget");
    std::fs::remove_dir_all(out).ok();
}
