//! Goldhirsch & Tan §IV on our runs: b_i,0 against T at fixed ρ (Fig. 12) and against ρ at
//! fixed T (Fig. 14), the phases δ_j against T (Fig. 10), (b1,0)²/b2,0 against e for four
//! density windows (Fig. 15), and the fit's uncertainty against snapshots and N.
//!
//! Needs `cargo run --release` (System I, `out/system_i`) and
//! `cargo run --release --example fig1` (`out/fig1/e=*`) first; then
//! `cargo run --release --example fit_study` writes `out/fit_study/`.

use granular_edmd::analysis::goldhirsch_tan::{self as gt, Fit, FitOptions};
use granular_edmd::analysis::velocities::{self as vel, Window};
use granular_edmd::engine::Particle;
use granular_edmd::plot::{Series, lines};
use granular_edmd::stats::linear_fit;
use std::path::Path;
use std::time::Instant;

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(dir.join("summary.json")).expect("run the scenes first"),
    )
    .unwrap()
}

fn fit_window(snaps: &[Vec<Particle>], rho: f64, t: f64, rel_t: f64) -> Option<Fit> {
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
    gt::fit_velocities(
        &c,
        FitOptions {
            bootstrap: 8,
            seed: 3,
        },
    )
    .ok()
    .map(|(f, _)| f)
}

/// Nondimensional zeroth harmonics: b0,0, √(2T) b1,0, 2T b2,0 with errors.
fn nondim(f: &Fit, t: f64) -> [(f64, f64); 3] {
    let s = (2.0 * t).sqrt();
    [
        (f.b0[0], f.b0_err[0]),
        (s * f.b1[0], s * f.b1_err[0]),
        (2.0 * t * f.b2[0], 2.0 * t * f.b2_err[0]),
    ]
}

/// One Markdown row of a window's fit.
fn row(label: &str, f: &Fit, nd: &[(f64, f64); 3]) {
    println!(
        "| {label} | {} | {:.3} ± {:.3} | {:.3} ± {:.3} | {:.3} ± {:.3} | {:.3} ± {:.3} |",
        f.particles,
        nd[0].0,
        nd[0].1,
        nd[1].0,
        nd[1].1,
        nd[2].0,
        nd[2].1,
        f.delta[0],
        f.delta_err[0]
    );
}

fn main() {
    let out = Path::new("out/fit_study");
    std::fs::create_dir_all(out).unwrap();
    let si = Path::new("out/system_i");
    let snaps = granular_edmd::snapshot::read(si)
        .expect("run `cargo run --release` first")
        .frames;
    let rel = 0.0075 / 0.11;
    let names = ["b0,0", "√(2T) b1,0", "2T b2,0"];

    // Fig. 12 and Fig. 10: against T at ρ = 2.8e5.
    let ts = [0.08, 0.095, 0.11, 0.125, 0.14];
    let mut fig12: Vec<Vec<(f64, f64, f64)>> = vec![vec![]; 3];
    let mut fig10: Vec<Vec<(f64, f64, f64)>> = vec![vec![]; 6];
    println!(
        "| window | particles | b0,0 | √(2T) b1,0 | 2T b2,0 | δ_1 |\n|---|---|---|---|---|---|"
    );
    for &t in &ts {
        if let Some(f) = fit_window(&snaps, 2.8e5, t, rel) {
            let nd = nondim(&f, t);
            for (series, v) in fig12.iter_mut().zip(nd) {
                series.push((t, v.0, v.1));
            }
            for (j, series) in fig10.iter_mut().enumerate() {
                series.push((t, f.delta[j], f.delta_err[j]));
            }
            row(&format!("ρ 2.8e5, T {t}"), &f, &nd);
        }
    }
    // Fig. 14: against ρ at T = 0.11.
    let rhos = [1.6e5, 2.0e5, 2.4e5, 2.8e5, 3.2e5];
    let mut fig14: Vec<Vec<(f64, f64, f64)>> = vec![vec![]; 3];
    for &rho in &rhos {
        if let Some(f) = fit_window(&snaps, rho, 0.11, rel) {
            let nd = nondim(&f, 0.11);
            for (series, v) in fig14.iter_mut().zip(nd) {
                series.push((rho, v.0, v.1));
            }
            row(&format!("ρ {rho:.1e}, T 0.11"), &f, &nd);
        }
    }
    let mut report = serde_json::Map::new();
    for (fig, data, x) in [("fig12", &fig12, "T"), ("fig14", &fig14, "ρ")] {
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
                    "{fig}: {} = ({a:.4e} ± {:.1e}) {x} + ({b:.4} ± {:.4}), χ²/dof {chi2:.2}",
                    names[i],
                    cov[0][0].sqrt(),
                    cov[1][1].sqrt()
                );
                report.insert(format!("{fig} {}", names[i]), serde_json::json!({"slope": a, "slope_err": cov[0][0].sqrt(), "intercept": b, "intercept_err": cov[1][1].sqrt(), "chi2_per_dof": chi2, "points": pts}));
            }
            series.push(Series::points(
                names[i],
                pts.iter().map(|p| (p.0, p.1)).collect(),
                Some(pts.iter().map(|p| p.2).collect()),
            ));
        }
        lines(
            &out.join(format!("{fig}.png")),
            &format!("{fig}: nondimensional b_i,0 against {x}"),
            x,
            "b",
            &series,
        )
        .unwrap();
    }
    let fig10_series: Vec<Series> = fig10
        .iter()
        .enumerate()
        .map(|(j, pts)| {
            Series::points(
                &format!("δ_{}", j + 1),
                pts.iter().map(|p| (p.0, p.1)).collect(),
                Some(pts.iter().map(|p| p.2).collect()),
            )
        })
        .collect();
    lines(
        &out.join("fig10.png"),
        "Fig. 10: phases δ_j against T (ρ = 2.8e5)",
        "T",
        "δ",
        &fig10_series,
    )
    .unwrap();

    // Fig. 15: (b1,0)²/b2,0 against e, density windows at each system's mean T_cell.
    let es = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99];
    let windows = [1.6e5, 2.0e5, 2.4e5, 2.8e5];
    let mut fig15: Vec<Vec<(f64, f64, f64)>> = vec![vec![]; 4];
    println!("\n| e | mean T_cell | (b1,0)²/b2,0 at ρ = 1.6, 2.0, 2.4, 2.8 ×10⁵ |\n|---|---|---|");
    for &e in &es {
        let dir = Path::new("out/fig1").join(format!("e={e}"));
        let Ok(snaps) = granular_edmd::snapshot::read(&dir).map(|s| s.frames) else {
            continue;
        };
        let t = summary(&dir)["measured"]["temperature_cell"]["mean"]
            .as_f64()
            .unwrap();
        let mut cells = vec![];
        for (w, &rho) in windows.iter().enumerate() {
            match fit_window(&snaps, rho, t, rel) {
                Some(f) => {
                    let r = f.b1[0] * f.b1[0] / f.b2[0];
                    let err = r
                        * ((2.0 * f.b1_err[0] / f.b1[0]).powi(2) + (f.b2_err[0] / f.b2[0]).powi(2))
                            .sqrt();
                    fig15[w].push((e, r, err.abs()));
                    cells.push(format!("{r:.3} ± {:.3}", err.abs()));
                }
                None => cells.push("—".into()),
            }
        }
        println!("| {e} | {t:.4} | {} |", cells.join(" | "));
    }
    let fig15_series: Vec<Series> = fig15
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
        &out.join("fig15.png"),
        "Fig. 15: (b1,0)²/b2,0 against e",
        "e",
        "(b1,0)²/b2,0",
        &fig15_series,
    )
    .unwrap();
    report.insert("fig15".into(), serde_json::json!(fig15));

    // Step 5: the fit's uncertainty against the number of snapshots (N = 2e5) and against N.
    let per_cpp = summary(si)["phase_seconds"]["sampling"].as_f64().unwrap()
        / summary(si)["samples"].as_f64().unwrap();
    println!(
        "\n| N | snapshots | particles in window | b1,0 | b2,0 | τ_xx from f* vs data | fit s | run s for the snapshots |\n|---|---|---|---|---|---|---|---|"
    );
    let mut cost = vec![];
    let small_dir = out.join("n20000");
    let small =
        granular_edmd::scene::Scene::system_i(&["system.n_particles=20000".into()]).unwrap();
    std::fs::create_dir_all(&small_dir).unwrap();
    let s_small = granular_edmd::run::run(&small, Some(&small_dir), &mut |_| {}).unwrap();
    std::fs::write(
        small_dir.join("summary.json"),
        serde_json::to_string(&s_small).unwrap(),
    )
    .unwrap();
    let small_snaps = granular_edmd::snapshot::read(&small_dir).unwrap().frames;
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
                f.b1[0],
                f.b1_err[0],
                f.b2[0],
                f.b2_err[0],
                100.0 * stress,
                per * count as f64
            );
            cost.push(vec![
                n as f64,
                count as f64,
                f.particles as f64,
                f.b1[0],
                f.b1_err[0],
                f.b2[0],
                f.b2_err[0],
                stress,
                secs,
                per * count as f64,
            ]);
        }
    }
    let flat: Vec<f64> = cost.concat();
    granular_edmd::npy::write_f64(&out.join("fit_cost.npy"), &[cost.len(), 10], &flat).unwrap();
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
