//! The method of moments in dilute simple shear of smooth disks: the steady state of the
//! second-moment balance with the collisional source linear in b (the Grad closure) and with
//! its quadratic terms (Strumendo & Canu's choice), at area fraction 0.05 (`g₀` = 1).
//! `cargo run --release --features examples --example moments_shear`

use granular_edmd::theory::moments::{Grains, simple_shear};

fn main() -> Result<(), granular_edmd::error::Error> {
    let nu: f64 = 0.05;
    let n = 4.0 * nu / std::f64::consts::PI;
    println!("| e | closure | T/(σγ)² | (P_xx−P_yy)/p | P_xy/p | M_yy/M_xx |");
    println!("|---|---|---|---|---|---|");
    for e in [0.9, 0.7, 0.6] {
        let grains = Grains {
            diameter: 1.0,
            mass: 1.0,
            restitution: e,
            g0: 1.0,
        };
        for (name, quadratic) in [("linear", false), ("quadratic", true)] {
            let s = simple_shear(2, n, &grains, quadratic)?;
            println!(
                "| {e} | {name} | {:.1} | {:.3} | {:.3} | {:.3} |",
                s.temperature, s.normal_stress_difference, s.shear_stress_ratio, s.anisotropy
            );
        }
    }
    Ok(())
}
