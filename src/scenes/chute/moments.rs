//! The method of moments beside a chute run: the 2D theory integrated up from the run's own state where its solid fraction falls to 0.1, and the prediction against the run's profiles.

use super::summary::{ClosurePoint, HeightProfile, MomentsBlock, MomentsPoint};
use crate::measure::stats::Estimate;
use crate::theory::moments::chute::{Base, ChuteOptions, ChuteProblem, ChuteProfile};

/// Heights above the boundary height where the prediction is set beside the run (in `D`).
const HEIGHTS: [f64; 5] = [0.5, 1.0, 2.0, 4.0, 8.0];

impl MomentsBlock {
    pub(super) fn without(status: String) -> Self {
        MomentsBlock {
            status,
            base_height: f64::NAN,
            base: None,
            base_b_xy: f64::NAN,
            measured_b_xy: f64::NAN,
            top: f64::NAN,
            stop: None,
            load: [f64::NAN; 2],
            points: Vec::new(),
            closure: Vec::new(),
            wall_seconds: 0.0,
        }
    }
}

/// Linear interpolation of `v` (on the bin centres `y`) at height `at`, errors the larger of
/// the two neighbours'; `None` outside the bins or next to a bin without data.
fn lerp(y: &[f64], v: &[Estimate], at: f64) -> Option<Estimate> {
    let j = y.windows(2).position(|w| w[0] <= at && at <= w[1])?;
    let f = (at - y[j]) / (y[j + 1] - y[j]);
    let (a, b) = (&v[j], &v[j + 1]);
    let mean = a.mean + f * (b.mean - a.mean);
    mean.is_finite().then(|| Estimate {
        mean,
        stderr: a.stderr.max(b.stderr),
        ..*a
    })
}

fn lerp_plain(y: &[f64], v: &[f64], at: f64) -> f64 {
    match y.windows(2).position(|w| w[0] <= at && at <= w[1]) {
        Some(j) => v[j] + (at - y[j]) / (y[j + 1] - y[j]) * (v[j + 1] - v[j]),
        None => f64::NAN,
    }
}

/// The prediction for a run of slope `angle`, restitution `restitution` and sidewalls
/// `plates` (`[μ_w′, a_w]`, zeros without): the block, and the predicted profile (heights
/// above `y_b`) if there is one. With sidewalls the theory starts from the run's own `b_xy`
/// (the no-load value assumes that the base alone carries the layer).
pub(super) fn beside(
    profile: &HeightProfile,
    angle: f64,
    restitution: f64,
    plates: [f64; 2],
    base_height: f64,
) -> (MomentsBlock, Option<ChuteProfile>) {
    let start = std::time::Instant::now();
    if !base_height.is_finite() {
        return (
            MomentsBlock::without(
                "no prediction: the run has no layer where the solid fraction falls through 0.1"
                    .into(),
            ),
            None,
        );
    }
    let y = &profile.y;
    let at = |v: &[Estimate]| lerp(y, v, base_height).map(|e| e.mean);
    let (Some(t), Some(u), Some(a), Some(mxy)) = (
        at(&profile.temperature),
        at(&profile.velocity_x),
        at(&profile.anisotropy),
        at(&profile.m_xy),
    ) else {
        return (
            MomentsBlock::without(
                "no prediction: the profile has gaps at the boundary height".into(),
            ),
            None,
        );
    };
    let b_yy = (a - 1.0) / (2.0 * (1.0 + a));
    let reach = profile
        .solid_fraction
        .iter()
        .rposition(|e| e.mean > 1e-3)
        .map_or(base_height, |j| y[j]);
    let problem = ChuteProblem {
        dim: 2,
        angle,
        restitution,
        base: Base {
            solid_fraction: 0.1,
            temperature: t,
            velocity: u,
            b_xx: -b_yy,
            b_yy,
            b_xy: (plates != [0.0; 2]).then_some(mxy / t),
        },
        height: (reach - base_height).max(0.0) + 2.0,
        plate_friction: plates[0],
        plate_retardation: plates[1],
    };
    let options = ChuteOptions {
        step: 0.02,
        ..ChuteOptions::default()
    };
    let mut block = MomentsBlock::without(String::new());
    block.base_height = base_height;
    block.base = Some(problem.base);
    block.base_b_xy = problem
        .base
        .b_xy
        .unwrap_or_else(|| problem.zero_load_b_xy());
    block.measured_b_xy = mxy / t;
    block.load[1] = lerp_plain(y, &profile.load, base_height);
    let (solution, failure) = problem.integrate(&options);
    block.status = match &failure {
        None => "solved".into(),
        Some(e) => format!("solved up to the height where {e}"),
    };
    let Some(solution) = solution else {
        block.wall_seconds = start.elapsed().as_secs_f64();
        return (block, None);
    };
    block.top = base_height + solution.top;
    block.stop = solution.stop;
    block.load[0] = solution.normal_integral[0] / angle.cos();
    for dy in HEIGHTS {
        let h = base_height + dy;
        let theory = |v: &[f64]| lerp_plain(&solution.y, v, dy);
        let predicted = [
            theory(&solution.solid_fraction),
            theory(&solution.velocity),
            theory(&solution.temperature),
            theory(&solution.anisotropy),
        ];
        let measured = [
            lerp(y, &profile.solid_fraction, h),
            lerp(y, &profile.velocity_x, h),
            lerp(y, &profile.temperature, h),
            lerp(y, &profile.anisotropy, h),
        ];
        if predicted.iter().all(|v| v.is_finite()) && measured.iter().all(Option::is_some) {
            block.points.push(MomentsPoint {
                y: h,
                predicted,
                measured: measured.map(|m| m.expect("checked above")),
            });
        }
    }
    block.wall_seconds = start.elapsed().as_secs_f64();
    (block, Some(solution))
}

/// The model's source `[xx, yy, xy]` and third moments `[M_yxx, M_yyy]` at every bin of the
/// profile (restitution `e`, unit diameter and mass), from the bin's measured state and the
/// least-squares slopes over it and its neighbours; `NaN` where a neighbour has no data or
/// the state is not realizable.
pub(super) fn closure_model(profile: &HeightProfile, e: f64) -> Vec<[f64; 5]> {
    use crate::theory::moments::{Gradients, Grains, Options, State, closed_form, source_at};
    let bins = profile.y.len();
    let density = |j: usize| profile.kinetic_stress[j][2].mean / profile.m_yy[j].mean;
    let field = |j: usize| -> [f64; 6] {
        [
            density(j),
            profile.velocity_x[j].mean,
            profile.velocity_y[j].mean,
            profile.m_xx[j].mean,
            profile.m_yy[j].mean,
            profile.m_xy[j].mean,
        ]
    };
    // Gradients: the least-squares slope over the bin and two neighbours on each side (the
    // measured moments are noisy bin to bin, and the gradient terms and the closure
    // amplify it), one on each side at the ends of the data.
    let slope = |j: usize, k: usize| -> Option<f64> {
        let reach = [2usize, 1].into_iter().find(|&w| j >= w && j + w < bins)?;
        let (mut sx, mut sy, mut sxx, mut sxy, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in j - reach..=j + reach {
            let v = field(i)[k];
            if !v.is_finite() {
                return None;
            }
            let y = profile.y[i];
            (sx, sy, sxx, sxy, n) = (sx + y, sy + v, sxx + y * y, sxy + y * v, n + 1.0);
        }
        Some((n * sxy - sx * sy) / (n * sxx - sx * sx))
    };
    (0..bins)
        .map(|j| {
            let nan = [f64::NAN; 5];
            let c = field(j);
            let d: Option<Vec<f64>> = (0..6).map(|k| slope(j, k)).collect();
            let Some(d) = d.filter(|_| c.iter().all(|v| v.is_finite())) else {
                return nan;
            };
            let state = State {
                dim: 2,
                density: c[0],
                velocity: [c[1], c[2], 0.0],
                moments: [[c[3], c[5], 0.0], [c[5], c[4], 0.0], [0.0; 3]],
            };
            let mut g = Gradients::default();
            g.density[1] = d[0];
            g.velocity[0][1] = d[1];
            g.velocity[1][1] = d[2];
            g.moments[0][0][1] = d[3];
            g.moments[1][1][1] = d[4];
            g.moments[0][1][1] = d[5];
            g.moments[1][0][1] = d[5];
            let nu = profile.solid_fraction[j].mean;
            let grains = Grains {
                diameter: 1.0,
                mass: 1.0,
                restitution: e,
                g0: crate::theory::chi(nu),
            };
            let options = Options::default();
            let (Ok(chi), Ok(dilute)) = (
                source_at(&state, &g, &grains, &options),
                closed_form(&state, &Grains { g0: 1.0, ..grains }, true),
            ) else {
                return nan;
            };
            let tau = dilute.collision_interval(c[0]);
            [
                chi.second[0][0],
                chi.second[1][1],
                chi.second[0][1],
                -tau * c[4] * d[3],
                -tau * c[4] * d[4],
            ]
        })
        .collect()
}

/// Solid fractions of the upper layer where the closure is shown in the summary.
const CLOSURE_AT: [f64; 5] = [0.3, 0.2, 0.1, 0.05, 0.02];

/// The bins nearest to [`CLOSURE_AT`] above the solid fraction's maximum, with the model.
pub(super) fn closure_points(profile: &HeightProfile, model: &[[f64; 5]]) -> Vec<ClosurePoint> {
    let nu: Vec<f64> = profile.solid_fraction.iter().map(|e| e.mean).collect();
    let Some(top) = nu
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(j, _)| j)
    else {
        return Vec::new();
    };
    let mut out: Vec<ClosurePoint> = Vec::new();
    for target in CLOSURE_AT {
        let Some(j) = (top..nu.len())
            .filter(|&j| model[j][0].is_finite())
            .min_by(|&a, &b| (nu[a] - target).abs().total_cmp(&(nu[b] - target).abs()))
        else {
            continue;
        };
        // Only a bin within a factor 1.5 of the target, and each bin once.
        if !(nu[j] / target < 1.5 && target / nu[j] < 1.5)
            || out.iter().any(|p| p.y == profile.y[j])
        {
            continue;
        }
        let m = model[j];
        out.push(ClosurePoint {
            y: profile.y[j],
            solid_fraction: nu[j],
            source: profile.collisional_source[j],
            source_model: [m[0], m[1], m[2]],
            third_moments: profile.third_moments[j],
            third_moments_model: [m[3], m[4]],
        });
    }
    out
}
