//! Homogeneous cooling of rough disks: the plateau of `T_rot/T_tr` and the cooling rate
//! `d ln T_tr / d(C/N)` (C collisions, N disks), measured over SEEDS seeds of N disks at area
//! fraction 0.05, against the Maxwellian theory (`theory::rough_cooling`).
//!
//! `cargo run --release --features examples --example rough_cooling -- [PRE [N [SEEDS]]]`:
//! the first PRE collisions per disk (C/N, default 10) are left out, for the plateau to
//! settle; N disks (default 1000), SEEDS runs (default 8). Small boxes (N = 200: about ten
//! mean free paths a side) stay below the clustering instability's length for longer.

use granular_edmd::model::spin::Roughness;
use granular_edmd::prelude::*;

fn main() {
    let (nu, q) = (0.05, 0.5);
    let arg = |k: usize, default: u64| {
        std::env::args().nth(k).map_or(default, |a| {
            a.parse().expect("PRE, N, SEEDS: whole numbers")
        })
    };
    let (pre, n, seeds) = (arg(1, 10), arg(2, 1000) as usize, arg(3, 8));
    println!("| e | β | T_rot/T_tr measured | theory | d ln T/d(C/N) measured | theory |");
    println!("|---|---|---|---|---|---|");
    for (e, beta) in [
        (0.95, -0.9),
        (0.95, -0.5),
        (0.95, 0.0),
        (0.95, 0.5),
        (0.95, 0.9),
        (0.95, 1.0),
        (0.8, 0.0),
    ] {
        let (mut plateaus, mut rates) = (vec![], vec![]);
        for seed in 0..seeds {
            let side = (n as f64 * std::f64::consts::PI / (4.0 * nu)).sqrt();
            let b = Periodic { size: [side, side] };
            let species = [Species {
                diameter: 1.0,
                mass: 1.0,
            }];
            let gas = Gas {
                species: &species,
                counts: &[n],
                temperature: 1.0,
                seed,
            };
            let particles = gas.place(&b).unwrap();
            let law = ConstantRestitution { e };
            let mut sim: Simulation<_, _> =
                Simulation::new(b, law, &species, &particles, EngineOptions::default()).unwrap();
            let rule = Roughness {
                tangential_restitution: beta,
                friction: None,
            };
            sim.set_roughness(rule, &[q], None).unwrap();
            // C/N = `pre` to the plateau, then C/N = 5 measured.
            sim.run_collisions(pre * n as u64, &mut ()).unwrap();
            let t = |s: &Simulation<_, _>| {
                granular_edmd::scenes::periodic::temperature_and_flatness(s).0
            };
            let (mut x, mut y, mut r) = (vec![], vec![], vec![]);
            for k in 0..=20 {
                let tt = t(&sim);
                x.push(k as f64 * 0.25); // C/N: collisions over particles
                y.push(tt.ln());
                r.push(sim.rotational_temperature().unwrap() / tt);
                sim.run_collisions(n as u64 / 4, &mut ()).unwrap();
            }
            let (mx, my) = (x.iter().sum::<f64>() / 21.0, y.iter().sum::<f64>() / 21.0);
            let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
            let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
            rates.push(sxy / sxx);
            plateaus.push(r.iter().sum::<f64>() / r.len() as f64);
        }
        let stats = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|a| (a - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
            (m, (var / v.len() as f64).sqrt())
        };
        let ((p, pe), (s, se)) = (stats(&plateaus), stats(&rates));
        let (tp, ts) = granular_edmd::theory::rough_cooling(e, beta, q);
        println!("| {e} | {beta} | {p:.4} ± {pe:.4} | {tp:.4} | {s:.4} ± {se:.4} | {ts:.4} |");
    }
}
