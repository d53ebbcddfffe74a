//! Goldhirsch & Tan's Fig. 1: steady temperature against 1/(1 − e²) at their parameters
//! (N = 200000, U = 100, Lx = Ly = 1, ν = 0.05), with the dilute Jenkins–Richman (Grad)
//! line, their printed empirical fit, our own fit of A and B, and the stress ratios.
//!
//! `cargo run --release --features examples --example fig1 [-- --n 200000 --transient 45 --sampling 50 --out out/fig1]`
//! Runs the sweep in parallel (one run per core), then writes `fig1.npy`, `fig1.png`,
//! `fig1_stress.png`, `fig1.json` and prints a Markdown table.

#[path = "../common/args.rs"]
mod args;
use args::arg;

use granular_edmd::io::plot::{self, Series};
use granular_edmd::measure::stats::linear_fit;
use granular_edmd::scenes::periodic::PeriodicScene;
use granular_edmd::scenes::periodic::{PeriodicSummary, run};
use granular_edmd::theory;
use rayon::prelude::*;
use std::path::PathBuf;

fn main() {
    let n = arg("--n", "200000");
    let out = PathBuf::from(arg("--out", "out/fig1"));
    let restitutions = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99];
    let base = PeriodicScene::system_i(&[format!("system.n_particles={n}")]).unwrap();
    let (species, _) = base.species();
    let (sigma, nu, gamma) = (
        species[0].diameter,
        base.system.area_fraction,
        base.boundary.shear_velocity / base.system.box_size[1],
    );
    let scale = (gamma * sigma / nu).powi(2);
    // Start each run at the dilute-theory temperature so the transient need not heat or
    // cool by orders of magnitude (e = 0.99 relaxes over ~1/(1−e²) collisions per particle).
    let scenes: Vec<PeriodicScene> = restitutions
        .iter()
        .map(|e| {
            let t0 = theory::dilute_shear_temperature(*e, nu, sigma, gamma);
            // Unprotected, System I collapses at e = 0.3 (found here at N = 200000); the TC
            // model with t_c = 10⁻⁵ mean free times (Enskog, at the dilute T) prevents it and
            // touches only collisions that follow another within t_c.
            let n_density = 4.0 * nu / (std::f64::consts::PI * sigma * sigma);
            let omega =
                2.0 * std::f64::consts::PI.sqrt() * n_density * sigma * theory::chi(nu) * t0.sqrt();
            PeriodicScene::system_i(&[
                format!("collision.tc={}", 1e-5 / omega),
                format!("system.n_particles={n}"),
                format!("collision.restitution={e}"),
                format!("initial.temperature={t0}"),
                format!(
                    "run.transient_collisions_per_particle={}",
                    arg("--transient", "45")
                ),
                format!(
                    "run.sampling_collisions_per_particle={}",
                    arg("--sampling", "50")
                ),
                "measure.plots=false".into(),
                "measure.snapshots=5".into(),
            ])
            .unwrap()
        })
        .collect();
    // One run per restitution, as many at a time as there are cores.
    let runs: Vec<PeriodicSummary> = scenes
        .par_iter()
        .map(|scene| {
            let dir = out.join(format!("e={}", scene.collision.restitution));
            std::fs::create_dir_all(&dir).unwrap();
            let s = run(scene, Some(&dir), &mut |_| {}).unwrap_or_else(|e| {
                eprintln!("e = {}: {e}", scene.collision.restitution);
                std::process::exit(1)
            });
            std::fs::write(
                dir.join("summary.json"),
                serde_json::to_string_pretty(&s).unwrap(),
            )
            .unwrap();
            eprintln!(
                "e = {}: {:.1} s",
                scene.collision.restitution, s.run.wall_seconds
            );
            s
        })
        .collect();

    let mut rows = vec![];
    let (mut x, mut yp, mut sp, mut yc, mut sc) = (vec![], vec![], vec![], vec![], vec![]);
    for (e, s) in restitutions.iter().zip(&runs) {
        let m = s.measured.as_ref().unwrap();
        let tc = m.temperature_cell.unwrap();
        let xi = 1.0 / (1.0 - e * e);
        x.push(xi);
        yp.push(s.temperature.mean / scale);
        sp.push(s.temperature.stderr / scale);
        yc.push(tc.mean / scale);
        sc.push(tc.stderr.max(1e-12) / scale);
        rows.push(serde_json::json!({
            "restitution": e, "x": xi,
            "temperature_particle": s.temperature, "temperature_cell": tc,
            "jenkins_richman": theory::dilute_shear_temperature(*e, nu, sigma, gamma),
            "goldhirsch_tan_fit": theory::goldhirsch_tan_fit(*e, nu, sigma, gamma),
            "normal_stress_difference_ratio": m.normal_stress_difference_ratio,
            "grad_normal_stress_difference_ratio": theory::dilute_normal_stress_difference(*e),
            "shear_stress_ratio": m.shear_stress_ratio,
            "dilute_shear_stress_ratio": theory::dilute_shear_stress_ratio(*e),
            "flatness": s.flatness, "wall_seconds": s.run.wall_seconds,
            "collisions_per_second": s.run.collisions_per_second,
        }));
    }
    let fit = |y: &[f64], s: &[f64]| {
        let (a, c, mut cov, chi2) = linear_fit(&x, y, Some(s));
        // The law is not exactly linear (χ²/dof ≫ 1): scale the errors by √(χ²/dof).
        let inflate = chi2.max(1.0);
        cov.iter_mut().flatten().for_each(|v| *v *= inflate);
        // T/(γσ/ν)² = A x + A B: A = slope, B = intercept / slope.
        let b = c / a;
        let db = ((cov[1][1] / (a * a)) + (c * c / a.powi(4)) * cov[0][0]
            - 2.0 * c / a.powi(3) * cov[0][1])
            .sqrt();
        (a, cov[0][0].sqrt(), b, db, chi2)
    };
    let fp = fit(&yp, &sp);
    let fc = fit(&yc, &sc);
    let summary = serde_json::json!({
        "n_particles": n, "sigma": sigma, "area_fraction": nu, "shear_rate": gamma,
        "fit_particle": {"A": fp.0, "A_err": fp.1, "B": fp.2, "B_err": fp.3, "chi2_per_dof": fp.4},
        "fit_cell": {"A": fc.0, "A_err": fc.1, "B": fc.2, "B_err": fc.3, "chi2_per_dof": fc.4},
        "goldhirsch_tan": {"A": 0.080, "B": -0.54},
        "rows": rows,
    });
    std::fs::write(
        out.join("fig1.json"),
        serde_json::to_string_pretty(&summary).unwrap(),
    )
    .unwrap();
    let mut table = vec![];
    for (k, e) in restitutions.iter().enumerate() {
        table.extend([
            *e,
            x[k],
            yp[k],
            sp[k],
            yc[k],
            sc[k],
            theory::dilute_shear_temperature(*e, nu, sigma, gamma) / scale,
        ]);
    }
    granular_edmd::io::npy::write_f64(&out.join("fig1.npy"), &[restitutions.len(), 7], &table)
        .unwrap();

    let xs: Vec<f64> = (0..=100)
        .map(|i| 1.0 + i as f64 * (x[x.len() - 1] - 1.0) / 100.0)
        .collect();
    let e_of = |x: f64| (1.0 - 1.0 / x).sqrt();
    let curve = |f: &dyn Fn(f64) -> f64| xs.iter().map(|&x| (x, f(x))).collect::<Vec<_>>();
    plot::lines(
        &out.join("fig1.png"),
        "Fig. 1: T/(γσ/ν)² against 1/(1−e²)",
        "1/(1 − e²)",
        "T / (γσ/ν)²",
        &[
            Series::points(
                "T_particle (this code)",
                x.iter().copied().zip(yp.iter().copied()).collect(),
                Some(sp.clone()),
            ),
            Series::points(
                "T_cell (this code)",
                x.iter().copied().zip(yc.iter().copied()).collect(),
                Some(sc.clone()),
            ),
            Series::line(
                "Jenkins–Richman dilute (Grad)",
                curve(&|x| theory::dilute_shear_temperature(e_of(x), nu, sigma, gamma) / scale),
            ),
            Series::line(
                "Goldhirsch–Tan Eq. 1 as printed",
                curve(&|x| 0.080 * (x - 0.54)),
            ),
            Series::line("our fit to T_particle", curve(&|x| fp.0 * (x + fp.2))),
        ],
    )
    .unwrap();
    let ratio = |key: &str| -> (Vec<(f64, f64)>, Vec<f64>) {
        let pts = rows
            .iter()
            .map(|r| {
                (
                    r["restitution"].as_f64().unwrap(),
                    r[key]["mean"].as_f64().unwrap(),
                )
            })
            .collect();
        let err = rows
            .iter()
            .map(|r| r[key]["stderr"].as_f64().unwrap())
            .collect();
        (pts, err)
    };
    let (nsd, nsd_e) = ratio("normal_stress_difference_ratio");
    let (ssr, ssr_e) = ratio("shear_stress_ratio");
    let es: Vec<f64> = (0..=100).map(|i| 0.3 + 0.69 * i as f64 / 100.0).collect();
    plot::lines(
        &out.join("fig1_stress.png"),
        "stress ratios against restitution",
        "e",
        "ratio",
        &[
            Series::points("(P_xx − P_yy)/p", nsd, Some(nsd_e)),
            Series::line(
                "Grad: 8(1−e)/(7−3e)",
                es.iter()
                    .map(|&e| (e, theory::dilute_normal_stress_difference(e)))
                    .collect(),
            ),
            Series::points("P_xy/p", ssr, Some(ssr_e)),
            Series::line(
                "dilute energy balance",
                es.iter()
                    .map(|&e| (e, theory::dilute_shear_stress_ratio(e)))
                    .collect(),
            ),
        ],
    )
    .unwrap();

    println!(
        "| e | 1/(1−e²) | T_particle/(γσ/ν)² | T_cell/(γσ/ν)² | JR dilute | GT Eq. 1 | (Pxx−Pyy)/p | Grad | Pxy/p | dilute | flatness | wall s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (k, r) in rows.iter().enumerate() {
        let e = restitutions[k];
        println!(
            "| {e} | {:.3} | {:.4} ± {:.4} | {:.4} ± {:.4} | {:.4} | {:.4} | {:.3} ± {:.3} | {:.3} | {:.3} ± {:.3} | {:.3} | {:.3} ± {:.3} | {:.0} |",
            x[k],
            yp[k],
            sp[k],
            yc[k],
            sc[k],
            theory::dilute_shear_temperature(e, nu, sigma, gamma) / scale,
            0.080 * (x[k] - 0.54),
            r["normal_stress_difference_ratio"]["mean"]
                .as_f64()
                .unwrap(),
            r["normal_stress_difference_ratio"]["stderr"]
                .as_f64()
                .unwrap(),
            theory::dilute_normal_stress_difference(e),
            r["shear_stress_ratio"]["mean"].as_f64().unwrap(),
            r["shear_stress_ratio"]["stderr"].as_f64().unwrap(),
            theory::dilute_shear_stress_ratio(e),
            r["flatness"]["mean"].as_f64().unwrap(),
            r["flatness"]["stderr"].as_f64().unwrap(),
            r["wall_seconds"].as_f64().unwrap(),
        );
    }
    println!(
        "fit to T_particle: A = {:.4} ± {:.4}, B = {:.3} ± {:.3} (χ²/dof {:.1})",
        fp.0, fp.1, fp.2, fp.3, fp.4
    );
    println!(
        "fit to T_cell:     A = {:.4} ± {:.4}, B = {:.3} ± {:.3} (χ²/dof {:.1})",
        fc.0, fc.1, fc.2, fc.3, fc.4
    );
    println!(
        "Goldhirsch–Tan as printed: A = 0.080, B = −0.54; dilute theory as e → 1: A = π/32 = {:.4}",
        std::f64::consts::PI / 32.0
    );
}
