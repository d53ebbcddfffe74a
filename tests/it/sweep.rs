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
    // So is a task index past the end, naming the range.
    let past = sweep(&dir("past"), &["--tasks", "8", "--task-index", "8"]);
    assert!(!past.status.success());
    assert!(
        String::from_utf8_lossy(&past.stderr).contains("0 to 7 (this sweep has 8 tasks)"),
        "{}",
        String::from_utf8_lossy(&past.stderr)
    );
    assert!(!dir("past").join("sweep-tasks.json").exists());
    for d in [one, array, dir("wrong"), dir("past")] {
        std::fs::remove_dir_all(d).ok();
    }
}

/// The CLI, with status and output.
fn cli(args: &[&str], out: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("run the CLI")
}

fn csv(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{path:?}: {e}"))
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// A chute scene sweeps like a periodic one: its own result columns, replicas by `run.seed`,
/// each task the very run `granular-edmd run` gives with the same keys, and a job array's
/// task merged by `collect`.
#[test]
fn chute_scenes_sweep_over_angles_and_seeds() {
    let (grid, direct, array) = (dir("chute"), dir("chute-direct"), dir("chute-array"));
    let keys = [
        "--set",
        "chute.length=20",
        "--set",
        "run.duration=40",
        "--set",
        "run.profile_window=[20, 40]",
    ];
    let mut args = vec![
        "sweep",
        "data/scenes/chute_azanza.toml",
        "--quiet",
        "--jobs",
        "2",
        "--param",
        "chute.angle=0.3,0.45",
        "--seeds",
        "2",
    ];
    args.extend(keys);
    let o = cli(&args, &grid);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("4 finished, 0 failed, 0 missing"),
        "{stdout}"
    );
    assert!(stdout.contains("flow_velocity = "), "{stdout}");
    let table = csv(&grid.join("sweep.csv"));
    assert_eq!(table.len(), 5);
    assert_eq!(
        &table[0][..4],
        ["chute.angle", "seed", "flow_velocity", "flow_velocity_err"]
    );
    assert_eq!(
        &table[0][table[0].len() - 3..],
        ["time", "wall_seconds", "collisions_per_second"]
    );
    assert_eq!((&table[3][0][..], &table[3][1][..]), ("0.45", "1"));
    assert_eq!(table[3][table[0].len() - 3], "40");
    // The steeper chute flows faster, in both replicas.
    let u = |row: usize| table[row][2].parse::<f64>().unwrap();
    assert!(u(3) > u(1) && u(4) > u(2), "{table:?}");
    // Replicas differ (seeds 1 and 2) and their mean is in sweep-mean.csv.
    assert_ne!(table[3][2], table[4][2]);
    let mean = csv(&grid.join("sweep-mean.csv"));
    assert_eq!(mean.len(), 3);
    assert_eq!(&mean[0][..3], ["chute.angle", "replicas", "flow_velocity"]);
    let m: f64 = mean[2][2].parse().unwrap();
    assert!((m - 0.5 * (u(3) + u(4))).abs() < 1e-12 * m.abs());

    // Task 0.45/seed 2 is the run `granular-edmd run` makes with those keys.
    let mut run = vec![
        "run",
        "data/scenes/chute_azanza.toml",
        "--quiet",
        "--set",
        "chute.angle=0.45",
        "--set",
        "run.seed=2",
    ];
    run.extend(keys);
    assert!(cli(&run, &direct).status.success());
    let profile = |d: &Path| std::fs::read_to_string(d.join("profile.csv")).unwrap();
    assert_eq!(
        profile(&grid.join("chute.angle=0.45,seed=2")),
        profile(&direct)
    );

    // One task of a job array, then collect: the rest are missing, the table has its row.
    let mut one = args.clone();
    one.extend(["--tasks", "4", "--task-index", "3"]);
    assert!(cli(&one, &array).status.success());
    let c = Command::new(BIN)
        .args(["sweep", "collect"])
        .arg(&array)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&c.stdout);
    assert!(c.status.success(), "{text}");
    assert!(text.contains("1 finished, 0 failed, 3 missing"), "{text}");
    assert_eq!(csv(&array.join("sweep.csv"))[1][2], table[4][2]);
    for d in [grid, direct, array] {
        std::fs::remove_dir_all(d).ok();
    }
}

/// A Couette scene sweeps too (columns of its own); a value its scene refuses stops the sweep
/// before anything runs, naming the key.
#[test]
fn couette_scenes_sweep_and_bad_values_are_refused_up_front() {
    let out = dir("couette");
    let sweep = |values: &str| {
        let param = format!("channel.restitution={values}");
        cli(
            &[
                "sweep",
                "data/scenes/babic_case_i.toml",
                "--quiet",
                "--param",
                &param,
                "--set",
                "channel.length=40",
                "--set",
                "wall_speed.at=1",
                "--set",
                "run.duration=3",
                "--set",
                "run.profile_window=[2, 3]",
                "--set",
                "run.tracers=0",
            ],
            &out,
        )
    };
    let bad = sweep("0.9,1.5");
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("channel.restitution"), "{stderr}");
    assert!(!out.join("channel.restitution=0.9").exists());
    let o = sweep("0.9,0.97");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("2 finished, 0 failed, 0 missing"),
        "{stdout}"
    );
    assert!(stdout.contains("w_over_ws = "), "{stdout}");
    let table = csv(&out.join("sweep.csv"));
    assert_eq!(table.len(), 3);
    assert_eq!(
        &table[0][..3],
        ["channel.restitution", "w_over_ws", "w_over_ws_err"]
    );
    // Both channels flow: a width-mean velocity between the walls' −u_w and +u_w.
    for row in &table[1..] {
        let w: f64 = row[1].parse().unwrap();
        assert!(w > 0.0 && w < 1.0, "{row:?}");
    }
    std::fs::remove_dir_all(out).ok();
}
