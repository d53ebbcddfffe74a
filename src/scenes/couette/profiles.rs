//! Strip profiles of a Couette run and their phase averages over a cycle.

use super::scene::{CouetteScene, Scales};
use super::summary::{CouetteSummary, Profile, WidthAverage};
use crate::measure::Strips;
use crate::measure::stats::{Estimate, block_average};

pub(super) fn empty_summary(scene: &CouetteScene, n: usize, scales: Scales) -> CouetteSummary {
    let nan = block_average(&[]);
    CouetteSummary {
        run: crate::runner::summary::SummaryCore {
            scene: scene.name.clone(),
            complete: false,
            stopped: None,
            n_particles: n,
            time: 0.0,
            events: Default::default(),
            events_per_collision: 0.0,
            collisions_per_second: 0.0,
            wall_seconds: 0.0,
            slowest_progress: f64::INFINITY,
            warnings: Vec::new(),
        },
        scales,
        collisions: 0,
        w: nan,
        shear_stress: nan,
        normal_stress: nan,
        wall_shear_stress: nan,
        rotational_temperature: None,
        concentration_centre: nan,
        concentration_wall: nan,
        dissipation_rate: 0.0,
        wall_power: 0.0,
        intruder: None,
        theory: None,
    }
}

pub(super) fn profile(strips: &Strips, mid: f64, l: f64, samples: &[[Vec<f64>; 9]]) -> Profile {
    let mut p = Profile::default();
    for (j, s) in samples.iter().enumerate() {
        if s[0].is_empty() {
            continue;
        }
        p.y.push((strips.centre(j) - mid) / l);
        let e: Vec<Estimate> = s.iter().map(|x| block_average(x)).collect();
        p.concentration.push(e[0]);
        p.velocity.push(e[1]);
        p.transverse.push(e[2]);
        p.w.push(e[3]);
        for a in 0..3 {
            p.stress[a].push(e[4 + a]);
        }
        if !s[7].is_empty() {
            p.spin.push(e[7]);
            p.rotational_w.push(e[8]);
        }
    }
    p
}

/// Bins window samples by the wall's phase `Ω t mod 2π` (`omega` per `t_r`).
pub(super) fn phase_average(window: &[WidthAverage], omega: f64, bins: usize) -> Vec<[f64; 4]> {
    let mut acc = vec![[0.0; 4]; bins];
    let tau = 2.0 * std::f64::consts::PI;
    for r in window {
        let phase = (omega * r.time).rem_euclid(tau);
        let b = ((phase / tau * bins as f64) as usize).min(bins - 1);
        acc[b][0] += 1.0;
        acc[b][1] += r.w;
        acc[b][2] += r.shear_stress;
        acc[b][3] += r.normal_stress;
    }
    acc.iter()
        .enumerate()
        .filter(|(_, a)| a[0] > 0.0)
        .map(|(b, a)| {
            [
                (b as f64 + 0.5) / bins as f64 * tau,
                a[1] / a[0],
                a[2] / a[0],
                a[3] / a[0],
            ]
        })
        .collect()
}
