//! Strumendo & Canu's chute (Phys. Rev. E 66, 041304, 2002; their Figs. 9–14) from their
//! Tables I–II, in 3D as the paper and in 2D for disks, with the paper's choices and with each
//! switched off: the table of `docs/chute.md`.
//!
//! `cargo run --release --features examples --example moments_chute`

use granular_edmd::theory::moments::chute::{ChuteOptions, ChuteProfile, Interval};
use granular_edmd::theory::moments::experiments::Experiment;

fn range(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        })
}

/// Decay length of the solid fraction: least squares of ln ν against y.
fn decay(p: &ChuteProfile) -> f64 {
    let n = p.y.len() as f64;
    let (sx, sy) = (
        p.y.iter().sum::<f64>(),
        p.solid_fraction.iter().map(|v| v.ln()).sum::<f64>(),
    );
    let sxx: f64 = p.y.iter().map(|y| y * y).sum();
    let sxy: f64 =
        p.y.iter()
            .zip(&p.solid_fraction)
            .map(|(y, v)| y * v.ln())
            .sum();
    -1.0 / ((n * sxy - sx * sy) / (n * sxx - sx * sx))
}

fn main() {
    println!(
        "| experiment | model | top (y/D) | ν: y_b → top | decay length (D) | u (m/s) | T (m²/s²) | M_yy/M_xx | b_xy*/b_xy | s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for ex in Experiment::ALL {
        for (dim, name, change) in [
            (
                3,
                "paper's choices",
                (|_o: &mut ChuteOptions| {}) as fn(&mut ChuteOptions),
            ),
            (3, "no gradient terms", |o| o.source.gradients = false),
            (3, "fluctuations about the contact point", |o| {
                o.source.own_centre = false
            }),
            (3, "linear in b", |o| o.source.quadratic = false),
            (3, "Maxwellian τ", |o| o.interval = Interval::Maxwellian),
            (2, "disks (2D)", |_o| {}),
        ] {
            let s = ex.setup(dim);
            let mut o = ChuteOptions::default();
            change(&mut o);
            let clock = std::time::Instant::now();
            let result = s.problem.solve(&o);
            let secs = clock.elapsed().as_secs_f64();
            let (v, t) = ((s.gravity * s.diameter).sqrt(), s.gravity * s.diameter);
            match result {
                Err(e) => println!("| {} | {name} | {e} | | | | | | | {secs:.1} |", ex.name()),
                Ok(p) => {
                    let k = p.y.len() - 1;
                    let (tl, th) = range(&p.temperature);
                    let (al, ah) = range(&p.anisotropy);
                    let ratio: Vec<f64> = (0..k).map(|j| p.b_xy_star[j] / p.b_xy[j]).collect();
                    let (rl, rh) = range(&ratio);
                    println!(
                        "| {} | {name} | {:.2} ({:?}) | {:.4} → {:.4} | {:.2} | {:.3} → {:.3} | {:.3}–{:.3} | {:.3}–{:.3} | {:.2}–{:.2} | {secs:.1} |",
                        ex.name(),
                        p.top + s.base_height,
                        p.stop.expect("a stop"),
                        p.solid_fraction[0],
                        p.solid_fraction[k],
                        decay(&p),
                        p.velocity[0] * v,
                        p.velocity[k] * v,
                        tl * t,
                        th * t,
                        al,
                        ah,
                        rl,
                        rh
                    );
                }
            }
        }
    }
}
