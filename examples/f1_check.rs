use granular_edmd::analysis::f1_form::GtForm;
use granular_edmd::analysis::f1_likelihood::{LikelihoodOptions, fit};
use granular_edmd::analysis::goldhirsch_tan::{FitOptions, fit_velocities};
fn main() {
    let truth = GtForm {
        b1: [0.5, 0.15, 0.05, 0.0, 0.0, 0.0, 0.0],
        b2: [1.0, 0.25, 0.08, 0.0, 0.0, 0.0, 0.0],
        b0: [0.0, 0.1, 0.03, 0.0, 0.0, 0.0, 0.0],
        delta: [0.3, -0.2, 0.0, 0.0, 0.0, 0.0],
    }
    .normalized()
    .unwrap();
    let m: usize = std::env::args()
        .nth(1)
        .map_or(1_000_000, |s| s.parse().unwrap());
    let seed: u64 = std::env::args().nth(2).map_or(5, |s| s.parse().unwrap());
    let c = truth.sample(m, seed).unwrap();
    let t = std::time::Instant::now();
    let f = fit(&c, &LikelihoodOptions::default()).unwrap();
    println!(
        "mle {:.3}s J={} it={}",
        t.elapsed().as_secs_f64(),
        f.harmonics,
        f.newton_iterations
    );
    let g = f.form();
    println!("truth {:?}", truth);
    println!("mle   {:?}", g);
    println!(
        "err b0 {:?}\n b1 {:?}\n b2 {:?}\n d {:?}",
        f.b0_err, f.b1_err, f.b2_err, f.delta_err
    );
    println!(
        "rms b1 {:.4} b2 {:.4}  stress mismatch {:e} gof {:?} sp {:?} missp {}",
        g.rms_relative_error(&truth, 1),
        g.rms_relative_error(&truth, 2),
        f.stress_mismatch,
        f.goodness_of_fit,
        f.shared_phase_test,
        f.misspecification
    );
    println!("{:?}", f.selection);
    let t = std::time::Instant::now();
    let (gt, _) = fit_velocities(
        &c,
        FitOptions {
            bootstrap: 0,
            seed: 1,
        },
    )
    .unwrap();
    let gg = GtForm {
        b0: gt.b0,
        b1: gt.b1,
        b2: gt.b2,
        delta: gt.delta,
    };
    println!(
        "gt {:.3}s rms b1 {:.4} b2 {:.4}",
        t.elapsed().as_secs_f64(),
        gg.rms_relative_error(&truth, 1),
        gg.rms_relative_error(&truth, 2)
    );
    println!("gt    {:?}", gg);
}
