//! Screening velocities before an f1 fit: a scale that one value cannot move, outliers beyond it counted and dropped or refused, velocities on a lattice detected.
//!
//! Measured velocities (particle tracking, PIV, other codes' dumps) carry stray vectors and
//! the pixel grid's quantization, which our own runs never produce. Both estimators assume a
//! continuous distribution with Gaussian-like tails; the screen says when the data are not
//! that, with the numbers, instead of letting a fit shift silently.
//!
//! - **Robust scale**: `σ̂ = 1.4826 × median |c_k − median c_k|` over both components (the
//!   standard deviation of a Gaussian component; a share of outliers below one half cannot
//!   move it far).
//! - **Outliers**: velocities whose distance from the componentwise median exceeds
//!   [`OUTLIER_SCALES`] `σ̂` (a Gaussian component reaches it with probability `e^{−50}`). By
//!   default ([`Outliers::Auto`]) up to [`AUTO_DROP_SHARE`] of the data are dropped with a
//!   warning and more are refused, naming the count; `drop`, `keep` and `refuse` choose.
//! - **Lattice**: when fewer than half of the components within `3σ̂` of the median are
//!   distinct, the velocities sit on a grid of step `q` (the median gap between neighbouring
//!   values). Binning adds `q²/12` to each component's variance (Sheppard), a relative bias of
//!   `q²/(12σ̂²)` in the temperature; the fit goes on when that is below
//!   [`LATTICE_TOLERANCE`] of the temperature's statistical error `1/√M`, and is refused
//!   otherwise, naming the step.

use crate::error::{Error, Result};
use crate::model::geometry::Vec2;
use serde::Serialize;

/// Outliers lie beyond this many robust standard deviations from the median.
pub const OUTLIER_SCALES: f64 = 10.0;

/// [`Outliers::Auto`] drops at most this share of the velocities (and refuses more).
pub const AUTO_DROP_SHARE: f64 = 1e-3;

/// A lattice is tolerated while its bias on the temperature is below this share of the
/// temperature's statistical error.
pub const LATTICE_TOLERANCE: f64 = 0.05;

/// What to do with outliers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outliers {
    /// Drop up to [`AUTO_DROP_SHARE`] of the velocities (with a warning), refuse more.
    #[default]
    Auto,
    /// Refuse any.
    Refuse,
    /// Drop them all.
    Drop,
    /// Keep them (the fit sees every velocity).
    Keep,
}

impl std::str::FromStr for Outliers {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "auto" => Ok(Outliers::Auto),
            "refuse" => Ok(Outliers::Refuse),
            "drop" => Ok(Outliers::Drop),
            "keep" => Ok(Outliers::Keep),
            _ => Err(format!("outliers `{s}`: use auto, refuse, drop or keep")),
        }
    }
}

/// A lattice the velocities sit on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Lattice {
    /// The grid step `q` (input units; the larger of the two components').
    pub step: f64,
    /// Distinct component values within `3σ̂` of the median, against the components there.
    pub distinct: [usize; 2],
    /// `q²/(12σ̂²)`: the binning's relative bias on the temperature.
    pub bias: f64,
    /// Whether the bias is small enough for a continuum fit (below [`LATTICE_TOLERANCE`] of
    /// `1/√M`).
    pub tolerated: bool,
}

/// What the screen found and did (`fit.json`'s `screening`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Screening {
    /// Velocities given.
    pub velocities: usize,
    /// Velocities the fits used.
    pub used: usize,
    /// The robust standard deviation of a component, `σ̂` (input units).
    pub robust_sigma: f64,
    /// Distance from the median beyond which a velocity is an outlier.
    pub threshold: f64,
    /// Velocities beyond it.
    pub outliers: usize,
    /// The largest distance from the median among them (0 if none).
    pub largest: f64,
    /// Their indices in the input (the first 20).
    pub outlier_indices: Vec<usize>,
    /// `"none"`, `"dropped"` or `"kept"`.
    pub action: &'static str,
    /// The lattice, if the velocities sit on one.
    pub lattice: Option<Lattice>,
}

/// The median of `v` (reordered; `NaN` when empty).
fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let k = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(k, f64::total_cmp);
    *m
}

/// The robust scale and centre: per component the median, and `σ̂` pooled over both.
pub fn robust(c: &[Vec2]) -> ([f64; 2], f64) {
    let centre: [f64; 2] =
        std::array::from_fn(|k| median(&mut c.iter().map(|v| v[k]).collect::<Vec<f64>>()));
    let mut dev: Vec<f64> = c
        .iter()
        .flat_map(|v| [(v[0] - centre[0]).abs(), (v[1] - centre[1]).abs()])
        .collect();
    (centre, 1.482_602_218_505_602 * median(&mut dev))
}

/// The step of the lattice the values `x` sit on, and how many of them are distinct, if
/// fewer than half are; `x` is reordered.
fn lattice(x: &mut [f64]) -> Option<(f64, usize)> {
    if x.len() < 100 {
        return None;
    }
    x.sort_unstable_by(f64::total_cmp);
    let mut distinct: Vec<f64> = x.to_vec();
    distinct.dedup();
    if 2 * distinct.len() >= x.len() || distinct.len() < 2 {
        return None;
    }
    let mut gaps: Vec<f64> = distinct.windows(2).map(|w| w[1] - w[0]).collect();
    Some((median(&mut gaps), distinct.len()))
}

/// Screens `c`: the velocities to fit and what was found. Errors name the outliers or the
/// lattice that make a fit unsafe, and what to do about them.
pub fn screen(c: &[Vec2], outliers: Outliers) -> Result<(Vec<Vec2>, Screening)> {
    let (centre, sigma) = robust(c);
    if !(sigma > 0.0 && sigma.is_finite()) {
        return Err(Error::Input(format!(
            "degenerate velocities: more than half of the {} components equal their median \
             ({:?}); no distribution can be fitted",
            2 * c.len(),
            centre
        )));
    }
    let threshold = OUTLIER_SCALES * sigma;
    // Distance in units of σ̂ first: no square of a huge component overflows.
    let distance = |v: &Vec2| ((v[0] - centre[0]) / sigma).hypot((v[1] - centre[1]) / sigma);
    let far: Vec<usize> = (0..c.len())
        // Beyond the threshold, or not a number.
        .filter(|&i| {
            !matches!(
                distance(&c[i]).partial_cmp(&OUTLIER_SCALES),
                Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
            )
        })
        .collect();
    let largest = far
        .iter()
        .map(|&i| distance(&c[i]) * sigma)
        .fold(0.0, f64::max);
    let share = far.len() as f64 / c.len() as f64;
    let drop = match outliers {
        _ if far.is_empty() => false,
        Outliers::Keep => false,
        Outliers::Drop => true,
        Outliers::Auto if share <= AUTO_DROP_SHARE => true,
        Outliers::Auto | Outliers::Refuse => {
            let shown: Vec<usize> = far.iter().copied().take(10).collect();
            return Err(Error::Input(format!(
                "{} of {} velocities ({:.2}%) lie more than {OUTLIER_SCALES} robust standard \
                 deviations (σ̂ = {sigma:.4e}) from the median, the farthest at {largest:.3e} \
                 (indices {shown:?}{}): stray vectors, or a tail no Gaussian-like f1 has. \
                 Drop them (--outliers drop, Python outliers=\"drop\") or keep them \
                 (--outliers keep){}",
                far.len(),
                c.len(),
                100.0 * share,
                if far.len() > 10 { ", …" } else { "" },
                if outliers == Outliers::Auto {
                    format!(
                        "; by default at most {}% are dropped",
                        100.0 * AUTO_DROP_SHARE
                    )
                } else {
                    String::new()
                }
            )));
        }
    };
    let used: Vec<Vec2> = if drop {
        let mut skip = far.iter().peekable();
        c.iter()
            .enumerate()
            .filter(|(i, _)| {
                if skip.peek() == Some(&i) {
                    skip.next();
                    false
                } else {
                    true
                }
            })
            .map(|(_, v)| *v)
            .collect()
    } else {
        c.to_vec()
    };
    // The lattice, from the components within 3σ̂ of the median.
    let mut found: Option<Lattice> = None;
    for k in 0..2 {
        let mut x: Vec<f64> = used
            .iter()
            .map(|v| v[k])
            .filter(|x| (x - centre[k]).abs() < 3.0 * sigma)
            .collect();
        if let Some((step, distinct)) = lattice(&mut x) {
            let bias = step * step / (12.0 * sigma * sigma);
            let l = found.get_or_insert(Lattice {
                step,
                distinct: [0, 0],
                bias,
                tolerated: true,
            });
            if step > l.step {
                (l.step, l.bias) = (step, bias);
            }
            l.distinct[k] = distinct;
        }
    }
    if let Some(l) = &mut found {
        let error = 1.0 / (used.len() as f64).sqrt();
        l.tolerated = l.bias <= LATTICE_TOLERANCE * error;
        if !l.tolerated {
            return Err(Error::Input(format!(
                "the velocities sit on a lattice of step {:.4e} ({} and {} distinct values of \
                 the x and y components within 3σ̂ of the median, σ̂ = {sigma:.4e}): binning \
                 biases the temperature by q²/(12σ̂²) = {:.2e}, more than {LATTICE_TOLERANCE} of \
                 its statistical error {error:.1e}, and both fits assume a continuum: velocities \
                 measured more finely are needed (a step below {:.2e}; more velocities on the \
                 same grid shrink the error, not the bias)",
                l.step,
                l.distinct[0],
                l.distinct[1],
                l.bias,
                sigma * (12.0 * LATTICE_TOLERANCE * error).sqrt()
            )));
        }
    }
    let screening = Screening {
        velocities: c.len(),
        used: used.len(),
        robust_sigma: sigma,
        threshold,
        outliers: far.len(),
        largest,
        outlier_indices: far.iter().copied().take(20).collect(),
        action: match (far.is_empty(), drop) {
            (true, _) => "none",
            (false, true) => "dropped",
            (false, false) => "kept",
        },
        lattice: found,
    };
    Ok((used, screening))
}
