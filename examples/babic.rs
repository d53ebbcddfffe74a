//! Babic's Couette flows: steady profiles and transients of cases I–IV against the kinetic
//! theory, limit cycles of the cyclic flows A1–A3, cost of each run.
//!
//! `cargo run --release --example babic [-- --out out/babic --img docs/img]`
//! Runs the seven bundled scenes (two at a time), writes each run's folder, the plots
//! `babic_case_i_profile.png`, `babic_transients.png`, `babic_cycles.png`, and prints
//! Markdown tables.

#[path = "common/args.rs"]
mod args;
use args::arg;

use granular_edmd::couette::{self, CouetteRunOutput, CouetteScene, SpeedSpec};
use granular_edmd::plot::{self, Series};
use granular_edmd::theory::{BABIC_A, BABIC_B, BABIC_STEADY, babic_transient};
use rayon::prelude::*;
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(arg("--out", "out/babic"));
    let img = PathBuf::from(arg("--img", "out/babic"));
    std::fs::create_dir_all(&img).unwrap();
    let names = [
        "babic_case_i",
        "babic_case_ii",
        "babic_case_iii",
        "babic_case_iv",
        "babic_a1",
        "babic_a2",
        "babic_a3",
    ];
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let runs: Vec<(CouetteScene, CouetteRunOutput)> = names
        .par_iter()
        .map(|name| {
            let scene = CouetteScene::load(&root.join(format!("{name}.toml")), &[]).unwrap();
            let result = couette::run(&scene, &mut |_, _| {}).unwrap();
            couette::write(&result, &out.join(name), true).unwrap();
            (scene, result)
        })
        .collect();

    println!(
        "| case | N | w/w_s | theory | S_yx* | theory | S_yy* | theory | c centre | theory | c wall | theory | collisions/s | events/collision | s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (k, (scene, r)) in runs.iter().take(4).enumerate() {
        let s = &r.summary;
        let t = BABIC_STEADY[k];
        let e = |x: &granular_edmd::stats::Estimate| format!("{:.4} ± {:.4}", x.mean, x.stderr);
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.3e} | {:.2} | {:.1} |",
            scene.name,
            s.n_particles,
            e(&s.w),
            t[0],
            e(&s.shear_stress),
            t[1],
            e(&s.normal_stress),
            t[2],
            e(&s.concentration_centre),
            t[3],
            e(&s.concentration_wall),
            t[4],
            s.collisions_per_second,
            s.events_per_collision,
            s.wall_seconds
        );
    }

    // Case I steady profile.
    let p = &runs[0].1.profile;
    let pts = |v: &[granular_edmd::stats::Estimate]| -> Vec<(f64, f64)> {
        p.y.iter().zip(v).map(|(y, e)| (*y, e.mean)).collect()
    };
    let inside: Vec<usize> = (0..p.y.len()).filter(|&i| p.y[i].abs() <= 1.0).collect();
    let pick = |v: Vec<(f64, f64)>| inside.iter().map(|&i| v[i]).collect::<Vec<_>>();
    let errs = inside.iter().map(|&i| p.w[i].stderr).collect();
    plot::lines(
        &img.join("babic_case_i_profile.png"),
        "case I steady: w/w_s across the channel (strips of 0.25σ, 17–25 t_r)",
        "y / L",
        "w / w_s",
        &[
            Series::points("simulation", pick(pts(&p.w)), Some(errs)),
            Series::line(
                "kinetic theory mean 0.3875",
                vec![(-1.0, 0.3875), (1.0, 0.3875)],
            ),
            Series::line("Babic's DEM range 0.38", vec![(-1.0, 0.38), (1.0, 0.38)]),
            Series::line("… to 0.40", vec![(-1.0, 0.40), (1.0, 0.40)]),
        ],
    )
    .unwrap();

    // Transients after the jump, against the zeroth-order solution (b = 0.2: cases I–III).
    let mut series = Vec::new();
    for (scene, r) in runs.iter().take(4) {
        let at = match scene.wall_speed {
            SpeedSpec::Step { at, .. } => at,
            _ => 0.0,
        };
        series.push(Series::line(
            &scene.name,
            r.series
                .iter()
                .map(|row| (row.time - at, row.w))
                .filter(|p| p.0 > -3.0)
                .collect(),
        ));
    }
    let w_inf = BABIC_A / BABIC_B;
    series.push(Series::line(
        "zeroth order (b = 0.2)",
        (0..=300)
            .map(|i| {
                let t = -3.0 + 18.0 * i as f64 / 300.0;
                let w = if t < 0.0 {
                    0.5 * w_inf
                } else {
                    w_inf * babic_transient(t, BABIC_A, BABIC_B, 1.0 / 3.0)
                };
                (t, w)
            })
            .collect(),
    ));
    plot::lines(
        &img.join("babic_transients.png"),
        "width-averaged w after the wall speed doubles",
        "(t − t_jump) / t_r",
        "w / w_s",
        &series,
    )
    .unwrap();

    // Limit cycles.
    let cycles: Vec<Series> = runs[4..]
        .iter()
        .map(|(scene, r)| Series::line(&scene.name, r.cycle.iter().map(|c| (c[0], c[1])).collect()))
        .collect();
    plot::lines(
        &img.join("babic_cycles.png"),
        "cyclic flows: phase-averaged width-averaged w over the limit cycle",
        "wall phase Ωt mod 2π",
        "w / w_s",
        &cycles,
    )
    .unwrap();
    println!();
    println!(
        "| cyclic | Ω t_d | w/w_s mean | min | max | S_yy* mean | collisions/s | events/collision | s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (scene, r) in &runs[4..] {
        let omega = match scene.wall_speed {
            SpeedSpec::Harmonic { omega_td, .. } => omega_td,
            _ => f64::NAN,
        };
        let w: Vec<f64> = r.cycle.iter().map(|c| c[1]).collect();
        let s = &r.summary;
        println!(
            "| {} | {} | {:.4} ± {:.4} | {:.4} | {:.4} | {:.4} | {:.3e} | {:.2} | {:.1} |",
            scene.name,
            omega,
            s.w.mean,
            s.w.stderr,
            w.iter().cloned().fold(f64::INFINITY, f64::min),
            w.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            s.normal_stress.mean,
            s.collisions_per_second,
            s.events_per_collision,
            s.wall_seconds
        );
    }
}
