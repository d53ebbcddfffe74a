//! Power spectra of sampled trajectories and their log–log slope (the intruder study's `P ∝ f^β`).

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

/// One-sided periodogram of `x` sampled every `dt` (mean removed, Hann window): frequencies
/// `k/(n dt)` for `k = 1 … n/2` and their power.
pub fn power_spectrum(x: &[f64], dt: f64) -> Vec<(f64, f64)> {
    let n = x.len();
    if n < 4 {
        return Vec::new();
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let hann = |k: usize| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos();
    let mut buf: Vec<Complex<f64>> = x
        .iter()
        .enumerate()
        .map(|(k, v)| Complex::new((v - mean) * hann(k), 0.0))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    (1..=n / 2)
        .map(|k| {
            (
                k as f64 / (n as f64 * dt),
                buf[k].norm_sqr() * dt / n as f64,
            )
        })
        .collect()
}

/// Averages spectra of several equally long trajectories.
pub fn mean_spectrum(series: &[Vec<f64>], dt: f64) -> Vec<(f64, f64)> {
    let mut acc: Vec<(f64, f64)> = Vec::new();
    for s in series {
        let p = power_spectrum(s, dt);
        if acc.is_empty() {
            acc = p;
        } else {
            for (a, b) in acc.iter_mut().zip(p) {
                a.1 += b.1;
            }
        }
    }
    let k = series.len().max(1) as f64;
    acc.iter().map(|&(f, p)| (f, p / k)).collect()
}

/// Least-squares slope `β` (with its standard error) of `log P` against `log f` over
/// `f_lo ≤ f ≤ f_hi`, on log-spaced bins (each bin's mean power) so that the many high
/// frequencies do not dominate.
pub fn log_slope(spectrum: &[(f64, f64)], f_lo: f64, f_hi: f64) -> (f64, f64) {
    let bins = 24;
    let (l0, l1) = (f_lo.ln(), f_hi.ln());
    let mut sums = vec![(0.0, 0.0, 0usize); bins];
    for &(f, p) in spectrum {
        if f < f_lo || f > f_hi || p <= 0.0 {
            continue;
        }
        let b = (((f.ln() - l0) / (l1 - l0)) * bins as f64).min(bins as f64 - 1.0) as usize;
        sums[b].0 += f.ln();
        sums[b].1 += p;
        sums[b].2 += 1;
    }
    let (xs, ys): (Vec<f64>, Vec<f64>) = sums
        .iter()
        .filter(|s| s.2 > 0)
        .map(|s| (s.0 / s.2 as f64, (s.1 / s.2 as f64).ln()))
        .unzip();
    if xs.len() < 3 {
        return (f64::NAN, f64::NAN);
    }
    let (slope, _, cov, _) = crate::measure::stats::linear_fit(&xs, &ys, None);
    (slope, cov[0][0].sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn a_random_walk_has_slope_minus_two_and_white_noise_zero() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let (n, dt) = (1 << 14, 0.1);
        let (mut walks, mut noises) = (Vec::new(), Vec::new());
        for _ in 0..16 {
            let noise: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
            let walk: Vec<f64> = noise
                .iter()
                .scan(0.0, |s, v| {
                    *s += v;
                    Some(*s)
                })
                .collect();
            walks.push(walk);
            noises.push(noise);
        }
        let fmax = 0.5 / dt;
        let (b_walk, e_walk) = log_slope(&mean_spectrum(&walks, dt), fmax / 300.0, fmax / 5.0);
        let (b_noise, e_noise) = log_slope(&mean_spectrum(&noises, dt), fmax / 300.0, fmax);
        assert!(
            (b_walk + 2.0).abs() < 0.1 + 3.0 * e_walk,
            "walk slope {b_walk} ± {e_walk}"
        );
        assert!(
            b_noise.abs() < 0.05 + 3.0 * e_noise,
            "noise slope {b_noise} ± {e_noise}"
        );
    }
}
