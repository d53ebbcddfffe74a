//! Goldhirsch & Tan §IV on our runs: b_i,0 against T at fixed ρ (Fig. 12) and against ρ at
//! fixed T (Fig. 14), the phases δ_j against T (Fig. 10), (b1,0)²/b2,0 against e for four
//! density windows (Fig. 15), and the fit's uncertainty against snapshots and N. Each window
//! is fitted three ways: Goldhirsch–Tan's method, the likelihood fit over the speeds of GT's
//! second fit, and the likelihood fit over all speeds.
//!
//! Needs `cargo run --release` (System I, `out/system_i`) and
//! `cargo run --release --features examples --example fig1` (`out/fig1/e=*`) first; then
//! `cargo run --release --features examples --example fit_study` writes `out/fit_study/`.

use granular_edmd::analysis::f1_form::Coefficients;
use granular_edmd::analysis::f1_likelihood::{self as mle, LikelihoodOptions};
use granular_edmd::analysis::goldhirsch_tan::{self as gt, FitOptions};
use granular_edmd::analysis::velocities::{self as vel, Window};
use granular_edmd::engine::Particle;
use granular_edmd::io::plot::{Series, lines};
use granular_edmd::measure::stats::linear_fit;
use std::path::Path;
use std::time::Instant;

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(dir.join("summary.json")).expect("run the scenes first"),
    )
    .unwrap()
}

/// Estimator labels, in the order of [`Estimates::zeroth`].
const ESTIMATORS: [&str; 3] = ["GT", "MLE, GT's speeds", "MLE, all speeds"];
/// File-name tags of the estimators.
const TAGS: [&str; 3] = ["gt", "mle_window", "mle"];

/// Zeroth harmonics `b_i,0`, their errors and `δ_1 ± err` of one fit.
struct Zeroth {
    b: [(f64, f64); 3],
    delta1: (f64, f64),
}

impl Zeroth {
    fn of(f: &Coefficients) -> Self {
        Self {
            b: [
                (f.b0[0], f.b0_err[0]),
                (f.b1[0], f.b1_err[0]),
                (f.b2[0], f.b2_err[0]),
            ],
            delta1: (f.delta[0], f.delta_err[0]),
        }
    }

    /// Nondimensional b0,0, √(2T) b1,0, 2T b2,0 with errors.
    fn nondim(&self, t: f64) -> [(f64, f64); 3] {
        let s = [1.0, (2.0 * t).sqrt(), 2.0 * t];
        std::array::from_fn(|i| (s[i] * self.b[i].0, s[i] * self.b[i].1))
    }

    /// (b1,0)²/b2,0 with its error.
    fn fig15(&self) -> (f64, f64) {
        let ((b1, e1), (b2, e2)) = (self.b[1], self.b[2]);
        let r = b1 * b1 / b2;
        (
            r,
            (r * ((2.0 * e1 / b1).powi(2) + (e2 / b2).powi(2)).sqrt()).abs(),
        )
    }
}

/// One window's velocities fitted by the three estimators (`None` where one failed).
struct Estimates {
    particles: usize,
    fits: [Option<Zeroth>; 3],
}

fn fit_window(snaps: &[Vec<Particle>], rho: f64, t: f64, rel_t: f64) -> Option<Estimates> {
    let c = vel::window_velocities(
        snaps,
        &[1.0],
        [1.0, 1.0],
        100,
        Window {
            centre: rho,
            half_width: 0.2e5,
        },
        Window {
            centre: t,
            half_width: rel_t * t,
        },
    )
    .ok()?;
    let gt = gt::fit_velocities(
        &c,
        FitOptions {
            bootstrap: 16,
            seed: 3,
        },
    )
    .ok()
    .map(|(f, _)| f);
    let likelihood = |speed_window: [f64; 2]| {
        let options = LikelihoodOptions {
            speed_window,
            ..Default::default()
        };
        mle::fit(&c, &options)
            .ok()
            .map(|f| Zeroth::of(&f.coefficients))
    };
    let window = gt.as_ref().and_then(|g| likelihood(g.speed_range));
    Some(Estimates {
        particles: c.len(),
        fits: [
            gt.as_ref().map(|f| Zeroth::of(&f.coefficients)),
            window,
            likelihood([0.0, f64::INFINITY]),
        ],
    })
}

fn cell((v, e): (f64, f64)) -> String {
    format!("{v:.3} ± {e:.3}")
}

/// Markdown rows of a window, one per estimator.
fn rows(label: &str, f: &Estimates, t: f64) {
    for (name, z) in ESTIMATORS.iter().zip(&f.fits) {
        let cells = match z {
            Some(z) => {
                let nd = z.nondim(t);
                format!("{} | {}", nd.map(cell).join(" | "), cell(z.delta1))
            }
            None => "— | — | — | —".into(),
        };
        println!("| {label} | {} | {name} | {cells} |", f.particles);
    }
}

/// Per estimator, per b_i: points `(x, value, error)`.
type Scan = [Vec<Vec<(f64, f64, f64)>>; 3];

fn main() {
    let out = Path::new("out/fit_study");
    std::fs::create_dir_all(out).unwrap();
    let si = Path::new("out/system_i");
    let snaps = granular_edmd::io::snapshot::read(si)
        .expect("run `cargo run --release` first")
        .frames;
    let rel = 0.0075 / 0.11;
    let names = ["b0,0", "√(2T) b1,0", "2T b2,0"];

    // Fig. 12 and Fig. 10: against T at ρ = 2.8e5; Fig. 14: against ρ at T = 0.11.
    let mut fig12: Scan = std::array::from_fn(|_| vec![vec![]; 3]);
    let mut fig14: Scan = std::array::from_fn(|_| vec![vec![]; 3]);
    let mut fig10: Vec<Vec<(f64, f64, f64)>> = vec![vec![]; 3];
    println!(
        "| window | particles | estimator | b0,0 | √(2T) b1,0 | 2T b2,0 | δ_1 |\n|---|---|---|---|---|---|---|"
    );
    let scans = [0.08, 0.095, 0.11, 0.125, 0.14]
        .map(|t| (2.8e5, t, t))
        .into_iter()
        .chain([1.6e5, 2.0e5, 2.4e5, 2.8e5, 3.2e5].map(|r| (r, 0.11, r)));
    for (k, (rho, t, x)) in scans.enumerate() {
        let Some(f) = fit_window(&snaps, rho, t, rel) else {
            continue;
        };
        let scan = if k < 5 { &mut fig12 } else { &mut fig14 };
        for (e, z) in f.fits.iter().enumerate() {
            let Some(z) = z else { continue };
            for (series, v) in scan[e].iter_mut().zip(z.nondim(t)) {
                series.push((x, v.0, v.1));
            }
            if k < 5 {
                fig10[e].push((t, z.delta1.0, z.delta1.1));
            }
        }
        rows(&format!("ρ {rho:.1e}, T {t}"), &f, t);
    }
    let mut report = serde_json::Map::new();
    for (fig, scan, x) in [("fig12", &fig12, "T"), ("fig14", &fig14, "ρ")] {
        for (e, data) in scan.iter().enumerate() {
            let mut series = vec![];
            for (i, pts) in data.iter().enumerate() {
                if pts.len() >= 3 {
                    let (xs, ys, es): (Vec<f64>, Vec<f64>, Vec<f64>) = (
                        pts.iter().map(|p| p.0).collect(),
                        pts.iter().map(|p| p.1).collect(),
                        pts.iter().map(|p| p.2.max(1e-9)).collect(),
                    );
                    let (a, b, cov, chi2) = linear_fit(&xs, &ys, Some(&es));
                    println!(
                        "{fig} ({}): {} = ({a:.4e} ± {:.1e}) {x} + ({b:.4} ± {:.4}), χ²/dof {chi2:.2}",
                        ESTIMATORS[e],
                        names[i],
                        cov[0][0].sqrt(),
                        cov[1][1].sqrt()
                    );
                    report.insert(format!("{fig} {} {}", TAGS[e], names[i]), serde_json::json!({"slope": a, "slope_err": cov[0][0].sqrt(), "intercept": b, "intercept_err": cov[1][1].sqrt(), "chi2_per_dof": chi2, "points": pts}));
                }
                series.push(Series::points(
                    names[i],
                    pts.iter().map(|p| (p.0, p.1)).collect(),
                    Some(pts.iter().map(|p| p.2).collect()),
                ));
            }
            lines(
                &out.join(format!("{fig}_{}.png", TAGS[e])),
                &format!(
                    "{fig}: nondimensional b_i,0 against {x} ({})",
                    ESTIMATORS[e]
                ),
                x,
                "b",
                &series,
            )
            .unwrap();
        }
    }
    let fig10_series: Vec<Series> = fig10
        .iter()
        .zip(ESTIMATORS)
        .map(|(pts, name)| {
            Series::points(
                &format!("δ_1, {name}"),
                pts.iter().map(|p| (p.0, p.1)).collect(),
                Some(pts.iter().map(|p| p.2).collect()),
            )
        })
        .collect();
    lines(
        &out.join("fig10.png"),
        "Fig. 10: phase δ_1 against T (ρ = 2.8e5)",
        "T",
        "δ_1",
        &fig10_series,
    )
    .unwrap();

    // Fig. 15: (b1,0)²/b2,0 against e, density windows at each system's mean T_cell.
    let es = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99];
    let windows = [1.6e5, 2.0e5, 2.4e5, 2.8e5];
    let mut fig15: Scan = std::array::from_fn(|_| vec![vec![]; 4]);
    println!(
        "\n| e | mean T_cell | estimator | (b1,0)²/b2,0 at ρ = 1.6 | 2.0 | 2.4 | 2.8 ×10⁵ |\n|---|---|---|---|---|---|---|"
    );
    for &e in &es {
        let dir = Path::new("out/fig1").join(format!("e={e}"));
        let Ok(snaps) = granular_edmd::io::snapshot::read(&dir).map(|s| s.frames) else {
            continue;
        };
        let t = summary(&dir)["measured"]["temperature_cell"]["mean"]
            .as_f64()
            .unwrap();
        let mut cells: [Vec<String>; 3] = Default::default();
        for (w, &rho) in windows.iter().enumerate() {
            let fits =
                fit_window(&snaps, rho, t, rel).map(|f| f.fits.map(|z| z.map(|z| z.fig15())));
            for k in 0..3 {
                match fits.as_ref().and_then(|f| f[k]) {
                    Some((r, err)) => {
                        fig15[k][w].push((e, r, err));
                        cells[k].push(cell((r, err)));
                    }
                    None => cells[k].push("—".into()),
                }
            }
        }
        for (k, row) in cells.iter().enumerate() {
            println!("| {e} | {t:.4} | {} | {} |", ESTIMATORS[k], row.join(" | "));
        }
    }
    for (k, per) in fig15.iter().enumerate() {
        let series: Vec<Series> = per
            .iter()
            .zip(windows)
            .map(|(pts, rho)| {
                Series::points(
                    &format!("ρ = {rho:.1e}"),
                    pts.iter().map(|p| (p.0, p.1)).collect(),
                    Some(pts.iter().map(|p| p.2).collect()),
                )
            })
            .collect();
        lines(
            &out.join(format!("fig15_{}.png", TAGS[k])),
            &format!("Fig. 15: (b1,0)²/b2,0 against e ({})", ESTIMATORS[k]),
            "e",
            "(b1,0)²/b2,0",
            &series,
        )
        .unwrap();
        report.insert(format!("fig15 {}", TAGS[k]), serde_json::json!(per));
    }

    // Step 5: the fit's uncertainty against the number of snapshots (N = 2e5) and against N.
    let per_cpp = summary(si)["phase_seconds"]["sampling"].as_f64().unwrap()
        / summary(si)["samples"].as_f64().unwrap();
    println!(
        "\n| N | snapshots | particles in window | b1,0 | b2,0 | τ_xx from f* vs data | fit s | run s for the snapshots |\n|---|---|---|---|---|---|---|---|"
    );
    let mut cost = vec![];
    let small_dir = out.join("n20000");
    let small = granular_edmd::scenes::periodic::PeriodicScene::system_i(&[
        "system.n_particles=20000".into(),
    ])
    .unwrap();
    std::fs::create_dir_all(&small_dir).unwrap();
    let s_small =
        granular_edmd::scenes::periodic::run(&small, Some(&small_dir), &mut |_| {}).unwrap();
    std::fs::write(
        small_dir.join("summary.json"),
        serde_json::to_string(&s_small).unwrap(),
    )
    .unwrap();
    let small_snaps = granular_edmd::io::snapshot::read(&small_dir)
        .unwrap()
        .frames;
    let small_t = s_small
        .measured
        .as_ref()
        .unwrap()
        .temperature_cell
        .unwrap()
        .mean;
    let small_per_cpp = s_small.phase_seconds.sampling / s_small.samples as f64;
    for (n, all, per, rho, t) in [
        (200_000usize, &snaps, per_cpp, 2.8e5, 0.11),
        (20_000, &small_snaps, small_per_cpp, 2.8e5 / 10.0, small_t),
    ] {
        for count in [1usize, 2, 5, 10, 20] {
            let sub = &all[..count.min(all.len())];
            let start = Instant::now();
            // N = 2e4 has ten times fewer particles per cell: scale the density window.
            let c = vel::window_velocities(
                sub,
                &[1.0],
                [1.0, 1.0],
                100,
                Window {
                    centre: rho,
                    half_width: rho * 0.2 / 2.8,
                },
                Window {
                    centre: t,
                    half_width: rel * t,
                },
            );
            let Ok(c) = c else {
                println!(
                    "| {n} | {count} | too few | — | — | — | — | {:.1} |",
                    per * count as f64
                );
                continue;
            };
            let Ok((f, _)) = gt::fit_velocities(
                &c,
                FitOptions {
                    bootstrap: 8,
                    seed: 3,
                },
            ) else {
                continue;
            };
            let secs = start.elapsed().as_secs_f64();
            let stress = f.stress_once_fitted[0] / f.stress_data[0] - 1.0;
            println!(
                "| {n} | {count} | {} | {:.3} ± {:.3} | {:.3} ± {:.3} | {:+.2}% | {secs:.2} | {:.1} |",
                f.particles,
                f.coefficients.b1[0],
                f.coefficients.b1_err[0],
                f.coefficients.b2[0],
                f.coefficients.b2_err[0],
                100.0 * stress,
                per * count as f64
            );
            cost.push(vec![
                n as f64,
                count as f64,
                f.particles as f64,
                f.coefficients.b1[0],
                f.coefficients.b1_err[0],
                f.coefficients.b2[0],
                f.coefficients.b2_err[0],
                stress,
                secs,
                per * count as f64,
            ]);
        }
    }
    let flat: Vec<f64> = cost.concat();
    granular_edmd::io::npy::write_f64(&out.join("fit_cost.npy"), &[cost.len(), 10], &flat).unwrap();
    let series: Vec<Series> = [200_000.0, 20_000.0]
        .iter()
        .map(|&n| {
            Series::points(
                &format!("b2,0 relative error, N = {n:e}"),
                cost.iter()
                    .filter(|r| r[0] == n)
                    .map(|r| (r[9].log10(), (r[6] / r[5]).abs().log10()))
                    .collect(),
                None,
            )
        })
        .collect();
    lines(
        &out.join("fit_cost.png"),
        "fit uncertainty against the run time of its snapshots",
        "log10 run seconds",
        "log10 relative error of b2,0",
        &series,
    )
    .unwrap();
    std::fs::write(
        out.join("fit_study.json"),
        serde_json::to_string_pretty(&report).unwrap(),
    )
    .unwrap();
}
