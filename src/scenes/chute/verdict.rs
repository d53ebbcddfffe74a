//! A chute run's summary from its samples: block averages, the steady-flow verdict, the balances.

use super::profiles::spread;
use super::scene::{BLOCKS, ChuteScene};
use super::summary::{ChuteSample, ChuteSummary, HeightProfile};
use crate::engine::EventCounts;
use crate::measure::stats::{Estimate, block_average, linear_fit};

pub(super) struct Blocks<'a> {
    pub(super) samples: &'a [usize; BLOCKS],
    pub(super) time: &'a [f64; BLOCKS],
    pub(super) energy: &'a [[f64; 4]; BLOCKS],
    pub(super) slip: &'a [[f64; 2]; BLOCKS],
}

pub(super) fn summarize(
    scene: &ChuteScene,
    series: &[ChuteSample],
    profile: &HeightProfile,
    blocks: Blocks,
) -> ChuteSummary {
    let n = scene.n_particles() as f64;
    let [w0, w1] = scene.run.profile_window;
    let mut warnings = Vec::new();
    let window: Vec<&ChuteSample> = series
        .iter()
        .filter(|s| s.time > w0 && s.time <= w1)
        .collect();
    let u: Vec<f64> = window.iter().map(|s| s.flow_velocity).collect();
    let flow_velocity = if u.is_empty() {
        nan_estimate()
    } else {
        block_average(&u)
    };
    // Acceleration: a line through the blocks' mean velocities.
    let used: Vec<usize> = (0..BLOCKS).filter(|&b| blocks.samples[b] > 0).collect();
    let mut bt = Vec::new();
    let mut bu = Vec::new();
    for &b in &used {
        let rows: Vec<&&ChuteSample> = window
            .iter()
            .filter(|s| block_of(s.time - 0.5 * scene.run.sample_interval, w0, w1) == Some(b))
            .collect();
        if !rows.is_empty() {
            bt.push(rows.iter().map(|s| s.time).sum::<f64>() / rows.len() as f64);
            bu.push(rows.iter().map(|s| s.flow_velocity).sum::<f64>() / rows.len() as f64);
        }
    }
    let acceleration = if bt.len() >= 3 {
        let (slope, _, cov, _) = linear_fit(&bt, &bu, None);
        Estimate {
            mean: slope,
            stderr: cov[0][0].sqrt(),
            block_size: 1,
            blocks: bt.len(),
            converged: bt.len() == BLOCKS,
        }
    } else {
        nan_estimate()
    };
    let span = w1 - w0;
    let verdict = if acceleration.mean.is_nan() {
        "undetermined"
    } else if acceleration.mean.abs() <= 3.0 * acceleration.stderr {
        "steady"
    } else if acceleration.mean > 0.0 {
        "accelerating"
    } else {
        "decelerating"
    };
    if verdict == "undetermined" {
        warnings.push("too few samples in the window to tell whether the flow is steady".into());
    } else if verdict != "steady" {
        warnings.push(format!(
            "the flow is {verdict} over the window: dU/dt = {:.3e} ± {:.1e} (U changes by {:.1}% over it); the profiles are not of a steady state",
            acceleration.mean,
            acceleration.stderr,
            100.0 * acceleration.mean * span / flow_velocity.mean.abs().max(1e-300)
        ));
    }
    let per_block = |k: usize| -> Vec<f64> {
        used.iter()
            .map(|&b| blocks.energy[b][k] / (n * blocks.time[b]))
            .collect()
    };
    let total_t: f64 = used.iter().map(|&b| blocks.time[b]).sum();
    let pooled = |k: usize| used.iter().map(|&b| blocks.energy[b][k]).sum::<f64>() / (n * total_t);
    let gravity_power = spread(pooled(0), &per_block(0));
    let dissipation_rate = spread(pooled(1), &per_block(1));
    let imbalance_blocks: Vec<f64> = used
        .iter()
        .map(|&b| (blocks.energy[b][0] - blocks.energy[b][1]) / blocks.energy[b][0])
        .collect();
    let energy_imbalance = spread(1.0 - pooled(1) / pooled(0), &imbalance_blocks);
    let g_x = scene.chute.angle.sin();
    let friction_blocks: Vec<f64> = per_block(2).iter().map(|f| -f / g_x).collect();
    let base_friction_ratio = spread(-pooled(2) / g_x, &friction_blocks);
    // The plates' share of the pull, with sidewalls only.
    let plate_friction_ratio = scene.chute.sidewalls.is_some().then(|| {
        let plate_blocks: Vec<f64> = per_block(3).iter().map(|f| -f / g_x).collect();
        spread(-pooled(3) / g_x, &plate_blocks)
    });
    let slip_blocks: Vec<f64> = used
        .iter()
        .map(|&b| blocks.slip[b][1] / blocks.slip[b][0])
        .collect();
    let slip_pooled = used.iter().map(|&b| blocks.slip[b][1]).sum::<f64>()
        / used.iter().map(|&b| blocks.slip[b][0]).sum::<f64>();
    let slip_velocity = spread(slip_pooled, &slip_blocks);
    // The upper layer: above the solid fraction's maximum.
    let nu: Vec<f64> = profile.solid_fraction.iter().map(|e| e.mean).collect();
    let top = nu
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(j, _)| j);
    let mut height_at_0_1 = f64::NAN;
    let mut at_0_1 = [nan_estimate(), nan_estimate(), nan_estimate()];
    for j in top..nu.len().saturating_sub(1) {
        if nu[j] >= 0.1 && nu[j + 1] < 0.1 {
            let f = (nu[j] - 0.1) / (nu[j] - nu[j + 1]);
            height_at_0_1 = profile.y[j] + f * (profile.y[j + 1] - profile.y[j]);
            let lerp = |v: &[Estimate]| Estimate {
                mean: v[j].mean + f * (v[j + 1].mean - v[j].mean),
                stderr: v[j].stderr.max(v[j + 1].stderr),
                ..v[j]
            };
            at_0_1 = [
                lerp(&profile.temperature),
                lerp(&profile.velocity_x),
                lerp(&profile.anisotropy),
            ];
            break;
        }
    }
    let (mut fy, mut fl, mut fs) = (Vec::new(), Vec::new(), Vec::new());
    let mut range = [f64::INFINITY, f64::NEG_INFINITY];
    for (j, &v) in nu.iter().enumerate().skip(top) {
        let e = &profile.solid_fraction[j];
        if v > 0.01 && v < 0.2 && e.stderr > 0.0 {
            fy.push(profile.y[j]);
            fl.push(v.ln());
            fs.push(e.stderr / v);
        }
        let a = profile.anisotropy[j].mean;
        if v > 0.02 && v < 0.3 && a.is_finite() {
            range = [range[0].min(a), range[1].max(a)];
        }
    }
    let decay_length = if fy.len() >= 3 {
        let (slope, _, cov, _) = linear_fit(&fy, &fl, Some(&fs));
        Estimate {
            mean: -1.0 / slope,
            stderr: cov[0][0].sqrt() / (slope * slope),
            block_size: 1,
            blocks: fy.len(),
            converged: true,
        }
    } else {
        nan_estimate()
    };
    let si = scene
        .experiment
        .map(|x| {
            let v = (x.gravity * x.diameter_m).sqrt();
            [at_0_1[0].mean * v * v, at_0_1[1].mean * v, v]
        })
        .filter(|v| v.iter().all(|x| x.is_finite()));
    ChuteSummary {
        run: crate::runner::summary::SummaryCore {
            scene: scene.name.clone(),
            n_particles: scene.n_particles(),
            time: 0.0,
            events: EventCounts::default(),
            collisions_per_second: 0.0,
            events_per_collision: 0.0,
            wall_seconds: 0.0,
            slowest_progress: f64::NAN,
            complete: true,
            stopped: None,
            warnings,
        },
        angle: scene.chute.angle,
        holdup: scene.chute.holdup,
        restitution: scene.chute.restitution,
        window: [w0, w1],
        verdict: verdict.into(),
        flow_velocity,
        rotational_temperature: None,
        acceleration,
        gravity_power,
        dissipation_rate,
        energy_imbalance,
        energy_residual: 0.0,
        base_dissipation_share: 0.0,
        base_friction_ratio,
        plate_friction_ratio,
        plate_dissipation_share: None,
        slip_velocity,
        height_at_0_1,
        at_0_1,
        decay_length,
        anisotropy_min: if range[0].is_finite() {
            range[0]
        } else {
            f64::NAN
        },
        anisotropy_max: if range[1].is_finite() {
            range[1]
        } else {
            f64::NAN
        },
        si,
        moments: None,
    }
}

pub(super) fn block_of(t: f64, w0: f64, w1: f64) -> Option<usize> {
    (t > w0 && t < w1).then(|| (((t - w0) / (w1 - w0) * BLOCKS as f64) as usize).min(BLOCKS - 1))
}

fn nan_estimate() -> Estimate {
    Estimate {
        mean: f64::NAN,
        stderr: f64::NAN,
        block_size: 0,
        blocks: 0,
        converged: false,
    }
}
