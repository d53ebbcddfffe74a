//! Standard error against wall time for System I's observables (T_particle, T_cell, flatness,
//! P_xy, P_xx − P_yy) at N = 2×10³, 2×10⁴, 2×10⁵: the 1/√t law and what a given accuracy costs.
//!
//! `cargo run --release --features examples --example error_vs_time [-- --out out/error_vs_time]`
//! Writes `error_vs_time.npy` (rows: N, samples, wall seconds, then value and standard error
//! of each observable), `error_vs_time.png` (log–log) and prints a Markdown table.

use granular_edmd::io::plot::{self, Series};
use granular_edmd::measure::stats::{block_average, linear_fit};
use granular_edmd::measure::{CollisionStats, Fields};
use granular_edmd::prelude::*;
use granular_edmd::scenes::periodic::PeriodicScene;
use granular_edmd::scenes::periodic::{kinetic_stress, temperature_and_flatness};
use std::time::Instant;

const NAMES: [&str; 5] = ["T_particle", "T_cell", "flatness", "P_xy", "P_xx-P_yy"];

/// Per-sample observables of one steady System I run, with the wall time at each sample.
fn series(n: usize, samples: usize) -> (Vec<[f64; 5]>, Vec<f64>) {
    let scene = PeriodicScene::system_i(&[format!("system.n_particles={n}")]).unwrap();
    let (species, counts) = scene.species();
    let size = scene.system.box_size;
    let b = scene.lees_edwards();
    let e = scene.collision.restitution;
    let t0 = granular_edmd::theory::dilute_shear_temperature(
        e,
        0.05,
        species[0].diameter,
        b.shear_rate(),
    );
    let particles = granular_edmd::model::init::particles(&b, &species, &counts, t0, 3).unwrap();
    let mut sim: Simulation<_, _> = Simulation::new(
        b,
        ConstantRestitution { e },
        &species,
        &particles,
        EngineOptions::default(),
    )
    .unwrap();
    let per_cpp = (n / 2) as u64;
    sim.run_collisions(30 * per_cpp, &mut ()).unwrap();
    let mut stats = CollisionStats::new(n, size, 100, true);
    let (mut rows, mut wall) = (vec![], vec![]);
    let area = size[0] * size[1];
    let start = Instant::now();
    for _ in 0..samples {
        stats.reset();
        let t = sim.time();
        sim.run_collisions(per_cpp, &mut stats).unwrap();
        let dt = sim.time() - t;
        let (temp, flat) = temperature_and_flatness(&sim);
        let fields = Fields::compute(&sim.particles(), &[1.0], size, 100, None);
        let k = kinetic_stress(&sim);
        let p = [0, 1, 2].map(|a| (k[a] + stats.stress[a] / dt) / area);
        rows.push([
            temp,
            fields.mean_cell_temperature(),
            flat,
            p[1],
            p[0] - p[2],
        ]);
        wall.push(start.elapsed().as_secs_f64());
    }
    (rows, wall)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = std::path::PathBuf::from(
        args.iter()
            .position(|a| a == "--out")
            .and_then(|i| args.get(i + 1))
            .cloned()
            .unwrap_or_else(|| "out/error_vs_time".into()),
    );
    std::fs::create_dir_all(&out).unwrap();
    let mut table = vec![];
    let mut curves: Vec<Series> = vec![];
    println!(
        "| N | observable | mean | rel. error × √(wall s) | wall s for 1% | wall s for 0.1% |"
    );
    println!("|---|---|---|---|---|---|");
    for (n, samples) in [(2_000usize, 1024usize), (20_000, 512), (200_000, 128)] {
        let (rows, wall) = series(n, samples);
        let mut lens = vec![];
        let mut len = 16;
        while len <= samples {
            lens.push(len);
            len *= 2;
        }
        let mut per_obs: Vec<Vec<(f64, f64)>> = vec![vec![]; 5];
        let mut converged = [false; 5];
        for &l in &lens {
            let mut row = vec![n as f64, l as f64, wall[l - 1]];
            for (k, obs) in per_obs.iter_mut().enumerate() {
                let x: Vec<f64> = rows[..l].iter().map(|r| r[k]).collect();
                let est = block_average(&x);
                row.extend([est.mean, est.stderr]);
                obs.push((wall[l - 1], (est.stderr / est.mean).abs()));
                converged[k] = est.converged;
            }
            table.extend(row);
        }
        for (k, obs) in per_obs.iter().enumerate() {
            // Fit log(rel. error) = slope log(t) + c over the prefixes: the law says slope −½.
            let (lx, ly): (Vec<f64>, Vec<f64>) = obs.iter().map(|&(t, e)| (t.ln(), e.ln())).unzip();
            let (slope, _, _, _) = linear_fit(&lx, &ly, None);
            // The longest series gives the most reliable error (short ones underestimate it
            // until the blocks outgrow the correlation time): cost constant from it.
            let &(t_last, e_last) = obs.last().unwrap();
            let c = e_last * t_last.sqrt();
            let mean = rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64;
            println!(
                "| {n} | {} | {mean:.4e} | {c:.3e} (slope {slope:.2}{}) | {:.3e} | {:.3e} |",
                NAMES[k],
                if converged[k] {
                    ""
                } else {
                    ", blocks not converged"
                },
                (c / 0.01).powi(2),
                (c / 0.001).powi(2)
            );
            if k == 0 || k == 3 {
                curves.push(Series::points(
                    &format!("{} N={n}", NAMES[k]),
                    obs.iter().map(|&(t, e)| (t.log10(), e.log10())).collect(),
                    None,
                ));
            }
        }
    }
    let cols = 3 + 2 * NAMES.len();
    granular_edmd::io::npy::write_f64(
        &out.join("error_vs_time.npy"),
        &[table.len() / cols, cols],
        &table,
    )
    .unwrap();
    curves.push(Series::line(
        "slope −1/2",
        (0..=20)
            .map(|i| (-1.0 + i as f64 * 0.15, -2.0 - 0.5 * i as f64 * 0.15))
            .collect(),
    ));
    plot::lines(
        &out.join("error_vs_time.png"),
        "relative standard error against wall time",
        "log10 wall seconds",
        "log10 relative error",
        &curves,
    )
    .unwrap();
}
