//! The intruder study in 2D (seed 002): a large disk of diameter ratio φ = 1, 2, 3 between
//! bumpy walls at ±U — its height histogram (trapping at the mid-plane), the power spectrum
//! of its transverse trajectory (`P ∝ f^β`, Table 1: β ≈ −2.4, −2.8, −3.06), its rms
//! transverse velocity and force against φ, and what each run cost.
//!
//! `cargo run --release --features examples --example intruder [-- --out out/intruder --img out/intruder --duration 400 --friction yes]`:
//! with `--friction yes`, the frictional twins (`intruder_phi{1,2,3}_friction.toml`: Walton's
//! μ = 0.02 on disks and bumps, as in the paper).

#[path = "../common/args.rs"]
mod args;
use args::arg;

use granular_edmd::analysis::spectrum::{log_slope, mean_spectrum};
use granular_edmd::io::plot::{self, Series};
use granular_edmd::scenes::couette::{self, CouetteScene};
use rayon::prelude::*;
use std::path::PathBuf;

/// Frequency range (per t_r) of the slope fit: above the inverse crossing time of the gap,
/// below the inverse time between a disk's collisions (both set from case parameters:
/// crossing 2L/w ≈ 16σ/(0.35 w_s) ≈ 3 t_r, collisions every ≈ 0.02 t_r).
const FIT_RANGE: (f64, f64) = (0.5, 5.0);

fn main() {
    let out = PathBuf::from(arg("--out", "out/intruder"));
    let img = PathBuf::from(arg("--img", "out/intruder"));
    let duration: f64 = arg("--duration", "400").parse().unwrap();
    let suffix = if arg("--friction", "no") == "yes" {
        "_friction"
    } else {
        ""
    };
    std::fs::create_dir_all(&img).unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let runs: Vec<_> = [1, 2, 3]
        .par_iter()
        .map(|phi| {
            let name = format!("intruder_phi{phi}{suffix}");
            let scene = CouetteScene::load(
                &root.join(format!("{name}.toml")),
                &[
                    format!("run.duration={duration}"),
                    format!("run.profile_window=[{}, {duration}]", 0.05 * duration),
                ],
            )
            .unwrap();
            let r = couette::run(&scene, Some(&out.join(&name)), &mut |_| {}).unwrap();
            (*phi, scene, r)
        })
        .collect();
    let (mut hist, mut spectra) = (Vec::new(), Vec::new());
    println!(
        "| φ | N | mean height y/L | rms v_y / w_s | rms force / (m w_s²/σ) | β (fit {}–{} per t_r) | w̄/w_s | S_yx* | T_rot/T | collisions/s | events/collision | s |",
        FIT_RANGE.0, FIT_RANGE.1
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (phi, scene, r) in &runs {
        let window = scene.run.profile_window[0];
        let l = scene.channel.half_width;
        let traj: Vec<f64> = r
            .intruder
            .iter()
            .filter(|row| row[0] > window)
            .map(|row| row[2] / l)
            .collect();
        let bins = 32;
        let mut h = vec![0.0; bins];
        for y in &traj {
            let b = (((y + 1.0) / 2.0 * bins as f64) as usize).min(bins - 1);
            h[b] += 1.0 / traj.len() as f64;
        }
        hist.push(Series::line(
            &format!("φ = {phi}"),
            h.iter()
                .enumerate()
                .map(|(b, v)| (-1.0 + (b as f64 + 0.5) * 2.0 / bins as f64, *v))
                .collect(),
        ));
        // Four quarter-length segments give a mean spectrum and a spread for the slope.
        let dt = scene.run.sample_interval;
        let q = traj.len() / 4;
        let segments: Vec<Vec<f64>> = (0..4).map(|k| traj[k * q..(k + 1) * q].to_vec()).collect();
        let spec = mean_spectrum(&segments, dt);
        let (beta, err) = log_slope(&spec, FIT_RANGE.0, FIT_RANGE.1);
        spectra.push(Series::line(
            &format!("φ = {phi}"),
            spec.iter()
                .filter(|p| p.1 > 0.0)
                .map(|p| (p.0.log10(), p.1.log10()))
                .collect(),
        ));
        let s = &r.summary;
        let [height, v, f] = s.intruder.unwrap();
        let t_ratio = s
            .rotational_temperature
            .map_or(0.0, |t| t.mean / s.w.mean.powi(2));
        println!(
            "| {phi} | {} | {:.3} ± {:.3} | {:.4} ± {:.4} | {:.3} ± {:.3} | {:.2} ± {:.2} | {:.4} ± {:.4} | {:.4} ± {:.4} | {t_ratio:.3} | {:.3e} | {:.2} | {:.1} |",
            s.run.n_particles,
            height.mean,
            height.stderr,
            v.mean,
            v.stderr,
            f.mean,
            f.stderr,
            beta,
            err,
            s.w.mean,
            s.w.stderr,
            s.shear_stress.mean,
            s.shear_stress.stderr,
            s.run.collisions_per_second,
            s.run.events_per_collision,
            s.run.wall_seconds
        );
    }
    plot::lines(
        &img.join(format!("intruder_height{suffix}.png")),
        "intruder height histogram (trapping at the mid-plane)",
        "y / L",
        "fraction of samples",
        &hist,
    )
    .unwrap();
    plot::lines(
        &img.join(format!("intruder_spectrum{suffix}.png")),
        "power spectrum of the intruder's transverse trajectory",
        "log10 f t_r",
        "log10 P",
        &spectra,
    )
    .unwrap();
}
