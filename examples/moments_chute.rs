//! Strumendo & Canu's chute profiles (their Figs. 9–14) from their Tables I–II.
use granular_edmd::theory::moments::chute::ChuteOptions;
use granular_edmd::theory::moments::experiments::Experiment;

fn main() {
    let dim: usize = std::env::args().nth(1).map_or(3, |s| s.parse().unwrap());
    for ex in Experiment::ALL {
        let setup = ex.setup(dim);
        let t0 = std::time::Instant::now();
        let p = setup.problem.solve(&ChuteOptions::default());
        println!("{:?} {:.2}s", ex, t0.elapsed().as_secs_f64());
        match p {
            Err(e) => println!("  {e}"),
            Ok(p) => {
                println!("  stop {:?} top {:.2} mass {:.4}", p.stop, p.top, p.mass);
                let k = p.y.len();
                for i in (0..k).step_by((k / 12).max(1)).chain([k - 1]) {
                    println!(
                        "  y {:6.2} nu {:.4} u {:.3} T {:.3} Myy/Mxx {:.3} bxy {:.3} bxy* {:.3} q {:.3e} I1 {:.6e} I2 {:.6e}",
                        p.y[i],
                        p.solid_fraction[i],
                        p.velocity[i],
                        p.temperature[i],
                        p.anisotropy[i],
                        p.b_xy[i],
                        p.b_xy_star[i],
                        p.heat_flux[i],
                        p.normal_integral[i],
                        p.shear_integral[i]
                    );
                }
            }
        }
    }
}
