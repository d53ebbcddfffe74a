//! Ctrl-C: the command line stops at the next sample, writes its summary marked incomplete
//! and only whole files (each written to a temporary name, then renamed), and exits with the
//! status of a resumable stop (75).

#[cfg(target_os = "linux")]
use std::os::unix::process::CommandExt;
use std::process::Command;
use std::time::{Duration, Instant};

#[test]
fn an_interrupted_run_writes_a_consistent_incomplete_summary() {
    let dir = std::env::temp_dir().join(format!("gedmd-interrupt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut child = Command::new(env!("CARGO_BIN_EXE_granular-edmd"))
        .args(["run", "--quiet", "--out"])
        .arg(&dir)
        .args([
            "--set",
            "system.n_particles=20000",
            "--set",
            "run.transient_collisions_per_particle=0",
            "--set",
            "run.sampling_collisions_per_particle=100000",
            "--set",
            "measure.snapshots=3",
            "--set",
            "measure.plots=false",
        ])
        .with_sigint_at_default()
        .spawn()
        .expect("start the CLI");
    // Wait until sampling has begun, then interrupt.
    std::thread::sleep(Duration::from_secs(2));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let start = Instant::now();
    let exit = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(30) {
            // Not left running (it would take hours) when the test fails.
            let _ = child.kill();
            panic!("the run did not stop after Ctrl-C");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(exit.code(), Some(75), "stopped with a checkpoint: {exit:?}");
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary written");
    let summary: serde_json::Value = serde_json::from_str(&text).expect("whole JSON");
    assert_eq!(summary["complete"], false);
    assert!(summary["samples"].as_u64().unwrap() < 200_000);
    let ts = granular_edmd::io::npy::read_f64(&dir.join("timeseries.npy")).expect("whole NPY");
    assert_eq!(ts.shape[1], 3);
    // No temporary files left behind.
    let leftovers: Vec<_> = walk(&dir)
        .into_iter()
        .filter(|p| p.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    std::fs::remove_dir_all(&dir).ok();
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = vec![];
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = entry.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// A command whose child starts with SIGINT at its default action. A shell without job
/// control starts background jobs with SIGINT ignored, and the command line then rightly
/// leaves it ignored (as under `nohup`): so that this test also runs under such a job (a CI
/// script started with `&`), the child gets the disposition an interactive shell gives it.
trait SigintAtDefault {
    fn with_sigint_at_default(&mut self) -> &mut Self;
}

impl SigintAtDefault for Command {
    fn with_sigint_at_default(&mut self) -> &mut Self {
        // SAFETY: between fork and exec only `signal`, which is async-signal-safe, is called.
        #[cfg(target_os = "linux")]
        unsafe {
            self.pre_exec(|| {
                libc::signal(libc::SIGINT, libc::SIG_DFL);
                Ok(())
            });
        }
        self
    }
}
