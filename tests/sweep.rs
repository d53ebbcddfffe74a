//! Sweeps that scale out: a grid of keys with seed replicas, run as one process or as the
//! tasks of a job array (one process per `--task-index`) merged by `sweep collect`, with
//! the same tables either way; a failed task is recorded and never stops the others.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_granular-edmd");

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gedmd-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A 2 × 2 grid with 2 replicas of a small System I; restitution 0.05 collapses (an error
/// that the TC model would prevent), 0.8 runs.
fn sweep(out: &Path, extra: &[&str]) -> Output {
    Command::new(BIN)
        .args([
            "sweep",
            "--quiet",
            "--param",
            "restitution=0.05,0.8",
            "--param",
            "area_fraction=0.05,0.1",
            "--seeds",
            "2",
            "--jobs",
            "2",
        ])
        .args([
            "--set",
            "system.n_particles=1000",
            "--set",
            "run.transient_collisions_per_particle=20",
            "--set",
            "run.sampling_collisions_per_particle=20",
            "--set",
            "measure.grid=8",
            "--set",
            "measure.snapshots=1",
            "--set",
            "measure.plots=false",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .output()
        .expect("run the CLI")
}

/// A CSV file without its last two (cost) columns.
fn results(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.rsplitn(3, ',').last().unwrap_or("").to_string())
        .collect()
}

#[test]
fn a_job_array_and_collect_give_the_single_process_tables() {
    let (one, array) = (dir("one"), dir("array"));
    let listed = sweep(&one, &["--list"]);
    let text = String::from_utf8_lossy(&listed.stdout);
    assert!(text.ends_with("8 tasks\n"), "{text}");
    assert!(text.contains("3 collision.restitution=0.05,system.area_fraction=0.1,seed=2"));

    // One process: the collapsing tasks fail, the others finish; exit status 1.
    let o = sweep(&one, &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("4 of the sweep's tasks failed"), "{stderr}");
    assert!(stderr.contains("inelastic collapse"), "{stderr}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("4 finished, 4 failed, 0 missing"),
        "{stdout}"
    );
    for t in [
        "0.8,system.area_fraction=0.05,seed=1",
        "0.8,system.area_fraction=0.1,seed=2",
    ] {
        let f = one.join(format!("collision.restitution={t}/summary.json"));
        assert!(f.is_file(), "{f:?}");
    }
    assert!(
        one.join("collision.restitution=0.05,system.area_fraction=0.1,seed=1/error.txt")
            .is_file()
    );

    // A job array of 8 (two processes at a time), then collect.
    let mut k = 0;
    while k < 8 {
        let run = |i: usize| {
            let (n, i) = ("8".to_string(), i.to_string());
            let (array, n, i) = (array.clone(), n, i);
            std::thread::spawn(move || sweep(&array, &["--tasks", &n, "--task-index", &i]))
        };
        let (a, b) = (run(k), run(k + 1));
        for h in [a, b] {
            h.join().unwrap();
        }
        k += 2;
    }
    assert!(
        !array.join("sweep.csv").exists(),
        "tasks leave merging to collect"
    );
    let c = Command::new(BIN)
        .args(["sweep", "collect"])
        .arg(&array)
        .output()
        .unwrap();
    assert_eq!(c.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&c.stdout).contains("4 finished, 4 failed, 0 missing"));
    assert_eq!(
        results(&one.join("sweep.csv")),
        results(&array.join("sweep.csv"))
    );
    // Replica means: the same, and each with the spread of its two replicas as error.
    let mean = std::fs::read_to_string(array.join("sweep-mean.csv")).unwrap();
    assert_eq!(
        mean,
        std::fs::read_to_string(one.join("sweep-mean.csv")).unwrap()
    );
    let rows: Vec<Vec<&str>> = mean.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3, "{mean}");
    assert_eq!(
        &rows[0][..5],
        [
            "collision.restitution",
            "system.area_fraction",
            "replicas",
            "temperature",
            "temperature_err"
        ]
    );
    let runs = std::fs::read_to_string(one.join("sweep.csv")).unwrap();
    let t: Vec<f64> = runs
        .lines()
        .skip(1)
        .take(2)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect();
    let (m, e): (f64, f64) = (rows[1][3].parse().unwrap(), rows[1][4].parse().unwrap());
    assert!((m - 0.5 * (t[0] + t[1])).abs() < 1e-12 * m);
    assert!(
        (e - 0.5 * (t[0] - t[1]).abs()).abs() < 1e-9 * m,
        "{e} from {t:?}"
    );

    // A job array of the wrong size is refused before anything runs.
    let wrong = sweep(&dir("wrong"), &["--tasks", "6", "--task-index", "0"]);
    assert!(String::from_utf8_lossy(&wrong.stderr).contains("this sweep has 8 tasks"));
    for d in [one, array, dir("wrong")] {
        std::fs::remove_dir_all(d).ok();
    }
}
