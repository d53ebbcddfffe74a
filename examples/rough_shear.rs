//! Simple shear of rough disks (System I's geometry, Lees–Edwards): `T/(σγ)²`, `T_rot/T_tr`,
//! `(P_xx − P_yy)/p` and `P_xy/p` against the dilute Grad theory with Maxwellian spins
//! (`theory::rough_dilute_shear`), for several restitutions and tangential restitutions,
//! and each as a ratio to the smooth run (`β = −1`) at the same `e`, where the finite
//! density's corrections largely cancel.
//!
//! `cargo run --release --features examples --example rough_shear -- [N [SEEDS]]`: N disks
//! (default 20000) at area fraction 0.05, SEEDS runs per case (default 2), each 40
//! collisions per particle of transient and 100 sampled.

use granular_edmd::measure::stats::Estimate;
use granular_edmd::prelude::*;
use granular_edmd::theory::rough_dilute_shear;

/// Mean and standard error of per-seed estimates (each seed's own error folded in when
/// there is one seed).
fn pool(v: &[Estimate]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().map(|e| e.mean).sum::<f64>() / n;
    if v.len() == 1 {
        return (m, v[0].stderr);
    }
    let var = v.iter().map(|e| (e.mean - m).powi(2)).sum::<f64>() / (n - 1.0);
    let within = v.iter().map(|e| e.stderr.powi(2)).sum::<f64>() / (n * n);
    (m, (var / n).max(within).sqrt())
}

fn main() {
    let arg = |k: usize, default: usize| {
        std::env::args()
            .nth(k)
            .map_or(default, |a| a.parse().expect("N, SEEDS: whole numbers"))
    };
    let (n, seeds) = (arg(1, 20000), arg(2, 2));
    let (nu, q) = (0.05, 0.5);
    println!(
        "| e | β | T/(σγ)² | theory | ÷ smooth | theory | T_rot/T | theory | (P_xx−P_yy)/p | theory | P_xy/p | theory |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for e in [0.9, 0.6] {
        let mut smooth = f64::NAN;
        for beta in [-1.0, -0.5, 0.0, 0.5, 1.0] {
            let mut cols: [Vec<Estimate>; 4] = Default::default();
            let mut sigma = 0.0;
            let mut gamma = 0.0;
            for seed in 0..seeds {
                let keys = [
                    format!("system.n_particles={n}"),
                    format!("collision.restitution={e}"),
                    format!("collision.tangential_restitution={beta}"),
                    format!("initial.seed={}", seed + 1),
                    "run.elastic_collisions_per_particle=0".into(),
                    "run.transient_collisions_per_particle=40".into(),
                    "run.sampling_collisions_per_particle=100".into(),
                    "measure.snapshots=0".into(),
                    "measure.plots=false".into(),
                    "measure.grid=10".into(),
                ];
                let scene = PeriodicScene::system_i(&keys).expect("scene");
                let r = periodic::run(&scene, None, &mut |_| {}).expect("run");
                sigma = r.diameters[0];
                gamma = r.shear_rate;
                let m = r.measured.expect("measured");
                cols[0].push(r.temperature);
                cols[1].push(r.rotational_temperature.unwrap_or(Estimate {
                    mean: 0.0,
                    stderr: 0.0,
                    block_size: 1,
                    blocks: 1,
                    converged: true,
                }));
                cols[2].push(m.normal_stress_difference_ratio);
                cols[3].push(m.shear_stress_ratio);
            }
            let scale = (sigma * gamma).powi(2);
            let (t, te) = pool(&cols[0]);
            let (t, te) = (t / scale, te / scale);
            let ratio: Vec<Estimate> = cols[1]
                .iter()
                .zip(&cols[0])
                .map(|(r, t)| Estimate {
                    mean: r.mean / t.mean,
                    stderr: r.mean / t.mean
                        * ((r.stderr / r.mean).powi(2) + (t.stderr / t.mean).powi(2)).sqrt(),
                    ..*r
                })
                .collect();
            let (x, xe) = pool(&ratio);
            let (nd, nde) = pool(&cols[2]);
            let (sr, sre) = pool(&cols[3]);
            let th = rough_dilute_shear(e, beta, q, nu);
            let smooth_th = rough_dilute_shear(e, -1.0, q, nu).temperature;
            if beta == -1.0 {
                smooth = t;
            }
            println!(
                "| {e} | {beta} | {t:.2} ± {te:.2} | {:.2} | {:.3} | {:.3} | {x:.3} ± {xe:.3} | {:.3} | {nd:.3} ± {nde:.3} | {:.3} | {sr:.3} ± {sre:.3} | {:.3} |",
                th.temperature,
                t / smooth,
                th.temperature / smooth_th,
                th.rotational_ratio,
                th.normal_stress_difference,
                th.shear_stress_ratio,
            );
        }
    }
}
