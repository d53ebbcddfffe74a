//! Free flights under a uniform acceleration: when a parabola leaves an interval, and its first contact with a fixed disk.
//!
//! Under gravity a disk's path is `r(τ) = r₀ + v τ + ½ a τ²`. Two disks accelerate alike, so
//! their relative motion stays straight and pair predictions need no more than the linear
//! [`crate::model::geometry::contact_time`]; only motion against fixed things curves: crossings of cell
//! edges and flat walls (quadratics, solved here in closed form without cancellation) and
//! contacts with fixed bumps (quartics, whose first root is isolated through the roots of the
//! derivatives and refined by safeguarded Newton steps: a root is found whenever the
//! polynomial changes sign, however close two roots are).

use crate::model::geometry::{Vec2, dot};

/// Time `τ ≥ 0` at which a coordinate that starts `dist` short of a boundary and moves towards
/// it at `v` with acceleration `a` (both counted towards the boundary) first reaches it
/// going outwards; `+∞` if it never does. A coordinate already past the boundary (`dist ≤ 0`)
/// that does not come back inside reaches it at once (`0`).
#[inline]
pub fn reach_time(dist: f64, v: f64, a: f64) -> f64 {
    let disc = v * v + 2.0 * a * dist;
    if dist <= 0.0 && (v > 0.0 || disc < 0.0) {
        return 0.0;
    }
    if disc < 0.0 {
        return f64::INFINITY;
    }
    let s = disc.sqrt();
    let t = if v > 0.0 {
        // 2d/(v + s) is the same root as (s − v)/a without the cancellation.
        2.0 * dist / (v + s)
    } else if a > 0.0 {
        (s - v) / a
    } else {
        f64::INFINITY
    };
    t.max(0.0)
}

/// First time `τ ≥ 0` at which a coordinate at `x` in `[0, len]` moving at `v` with
/// acceleration `a` leaves the interval, and whether by the upper end. An end that is
/// `open` (`[lower, upper]`) is never left by.
#[inline]
pub fn exit_time(x: f64, v: f64, a: f64, len: f64, open: [bool; 2]) -> (f64, bool) {
    let up = if open[1] {
        f64::INFINITY
    } else {
        reach_time(len - x, v, a)
    };
    let down = if open[0] {
        f64::INFINITY
    } else {
        reach_time(x, -v, -a)
    };
    if up <= down {
        (up, true)
    } else {
        (down, false)
    }
}

/// Position and velocity after `τ` along `r₀ + v τ + ½ a τ²`.
#[inline(always)]
pub fn fly(r: Vec2, v: Vec2, a: Vec2, tau: f64) -> (Vec2, Vec2) {
    (
        [
            r[0] + (v[0] + 0.5 * a[0] * tau) * tau,
            r[1] + (v[1] + 0.5 * a[1] * tau) * tau,
        ],
        [v[0] + a[0] * tau, v[1] + a[1] * tau],
    )
}

/// Whether a disk at relative position `r`, velocity `u`, acceleration `a` surely stays
/// farther than `reach` from a fixed disk over `[0, horizon]`: a cheap test before
/// [`first_contact`]'s quartic. Two sufficient conditions: the distance can shrink at most by
/// `|u| τ + ½ |a| τ²` (for far disks); and `|r(τ)|² − reach² = c₀ + c₁τ + c₂τ² + c₃τ³ + c₄τ⁴`
/// is at least `c₀ + c₁τ + min(c₂, 0) τ² − |c₃| τ³` (as `c₄ ≥ 0`), which is concave in `τ` and
/// so positive on the interval if it is at both ends (for disks close to the bump but moving
/// off it, or not for long enough to reach it).
#[inline]
pub fn out_of_reach(r: Vec2, u: Vec2, a: Vec2, reach: f64, horizon: f64) -> bool {
    if !horizon.is_finite() {
        return false;
    }
    let dist = dot(r, r).sqrt();
    let (su, sa) = (dot(u, u).sqrt(), dot(a, a).sqrt());
    if dist - reach > (su + 0.5 * sa * horizon) * horizon {
        return true;
    }
    let c0 = dot(r, r) - reach * reach;
    let (c1, c2, c3) = (2.0 * dot(r, u), dot(u, u) + dot(r, a), dot(u, a).abs());
    let h = horizon;
    let bound = c0 + h * (c1 + h * (c2.min(0.0) - h * c3));
    // A margin far above the round-off of either side.
    let scale = reach * reach + c0.abs() + h * (c1.abs() + h * (c2.abs() + h * c3));
    c0 > 0.0 && bound > 1e-12 * scale
}

/// Earliest `τ` in `[0, horizon]` at which `|r + u τ + ½ a τ²|` falls to `reach` while
/// decreasing (a disk at relative position `r`, velocity `u`, acceleration `a` touching a fixed
/// disk), or `None`. A pair already touching and approaching touches at `0`.
pub fn first_contact(r: Vec2, u: Vec2, a: Vec2, reach: f64, horizon: f64) -> Option<f64> {
    if horizon.is_nan() || horizon <= 0.0 || out_of_reach(r, u, a, reach, horizon) {
        return None;
    }
    // f(τ) = |r(τ)|² − reach², a quartic: c0 + c1 τ + … + c4 τ⁴.
    let c = Poly::new([
        dot(r, r) - reach * reach,
        2.0 * dot(r, u),
        dot(u, u) + dot(r, a),
        dot(u, a),
        0.25 * dot(a, a),
    ]);
    let f = |t: f64| {
        let p = [
            r[0] + (u[0] + 0.5 * a[0] * t) * t,
            r[1] + (u[1] + 0.5 * a[1] * t) * t,
        ];
        dot(p, p) - reach * reach
    };
    if c.c[0] <= 0.0 && c.c[1] < 0.0 {
        return Some(0.0);
    }
    if c.c[4] == 0.0 {
        // No acceleration: the straight-line formula.
        return crate::model::geometry::contact_time(r, u, reach).filter(|&t| t <= horizon);
    }
    // Every root lies below Cauchy's bound 1 + max |c_k| / c₄.
    let cauchy = 1.0 + c.c[..4].iter().map(|x| x.abs()).fold(0.0, f64::max) / c.c[4];
    let hi = horizon.min(cauchy);
    let mut cuts = [0.0; 5];
    let n = roots_in(c.derivative(), 0.0, hi, &mut cuts);
    let mut lo = 0.0;
    for b in cuts[..n].iter().copied().chain([hi]) {
        if b > lo {
            let (fa, fb) = (f(lo), f(b));
            if fa > 0.0 && fb <= 0.0 {
                return Some(refine(c, &f, lo, b, true));
            }
        }
        lo = b;
    }
    None
}

/// A polynomial of degree ≤ 4: its coefficients, low to high, and their number (no heap:
/// this runs for every bump a falling disk may reach).
#[derive(Clone, Copy)]
struct Poly {
    c: [f64; 5],
    len: usize,
}

impl Poly {
    fn new(c: [f64; 5]) -> Self {
        Poly { c, len: 5 }
    }

    /// p′.
    fn derivative(self) -> Self {
        let mut c = [0.0; 5];
        for k in 1..self.len {
            c[k - 1] = k as f64 * self.c[k];
        }
        Poly {
            c,
            len: self.len.saturating_sub(1),
        }
    }

    fn at(&self, t: f64) -> f64 {
        self.c[..self.len]
            .iter()
            .rev()
            .fold(0.0, |acc, &x| acc * t + x)
    }
}

/// Real roots of the polynomial `c` (low to high) in `[lo, hi]`, ascending, into `out`; their
/// number. Each root is isolated between consecutive roots of the derivative, where the
/// polynomial is monotone, so none is missed where the polynomial changes sign.
fn roots_in(mut c: Poly, lo: f64, hi: f64, out: &mut [f64; 5]) -> usize {
    while c.len > 0 && c.c[c.len - 1] == 0.0 {
        c.len -= 1;
    }
    if c.len <= 1 {
        return 0;
    }
    if c.len == 2 {
        let t = -c.c[0] / c.c[1];
        if t > lo && t < hi {
            out[0] = t;
            return 1;
        }
        return 0;
    }
    let mut cuts = [0.0; 5];
    let m = roots_in(c.derivative(), lo, hi, &mut cuts);
    let p = |t: f64| c.at(t);
    let mut n = 0;
    let mut a = lo;
    for b in cuts[..m].iter().copied().chain([hi]) {
        if b > a {
            let (pa, pb) = (p(a), p(b));
            if (pa < 0.0 && pb >= 0.0) || (pa > 0.0 && pb <= 0.0) {
                let t = refine(c, &p, a, b, pa > 0.0);
                if t > lo && t < hi && (n == 0 || t > out[n - 1]) {
                    out[n] = t;
                    n += 1;
                }
            }
        }
        a = b;
    }
    n
}

/// The root of `f` in `[a, b]` where it changes sign (from positive if `falling`), by Newton
/// steps on the polynomial `c` kept inside the bracket, bisection when they leave it. Returns
/// the last point on the starting side (for contacts: just before touching).
fn refine(c: Poly, f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64, falling: bool) -> f64 {
    let dc = c.derivative();
    let before = |t: f64| if falling { f(t) > 0.0 } else { f(t) < 0.0 };
    let mut t = 0.5 * (a + b);
    for _ in 0..200 {
        if before(t) {
            a = t;
        } else {
            b = t;
        }
        let tol = 4.0 * f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        if b - a <= tol {
            break;
        }
        let d = dc.at(t);
        let step = c.at(t) / d;
        let newton = t - step;
        if d != 0.0 && newton > a && newton < b {
            if step.abs() <= tol {
                // Converged: the nearest point before the root, stepping back from it (the
                // sign is round-off within a few ulps of the root).
                let mut delta = tol;
                while newton - delta > a {
                    if before(newton - delta) {
                        a = newton - delta;
                        break;
                    }
                    delta *= 2.0;
                }
                break;
            }
            t = newton;
        } else {
            t = 0.5 * (a + b);
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Earliest touching time by stepping (for checks): the first step at which the distance
    /// is at most `reach`, located to `dt`.
    fn stepped(r: Vec2, u: Vec2, a: Vec2, reach: f64, horizon: f64, dt: f64) -> Option<f64> {
        let mut t = 0.0;
        while t <= horizon {
            let (p, _) = fly(r, u, a, t);
            if dot(p, p).sqrt() <= reach {
                return Some(t);
            }
            t += dt;
        }
        None
    }

    #[test]
    fn reach_times_solve_the_quadratic() {
        // Falling 1 from rest at g = 2: t = 1.
        assert!((reach_time(1.0, 0.0, 2.0) - 1.0).abs() < 1e-15);
        // Thrown away, comes back: v = −1, a = 1, dist 0 → t = 2 (past the start again).
        assert!((reach_time(0.0, -1.0, 1.0) - 2.0).abs() < 1e-15);
        // Thrown towards it against gravity, short: never.
        assert_eq!(reach_time(1.0, 1.0, -0.6), f64::INFINITY);
        // Linear, and tiny accelerations keep the linear answer.
        assert_eq!(reach_time(3.0, 1.5, 0.0), 2.0);
        assert!((reach_time(3.0, 1.5, 1e-300) - 2.0).abs() < 1e-15);
        // Already past and leaving: now.
        assert_eq!(reach_time(-1e-12, 1.0, 0.0), 0.0);
        let (t, up) = exit_time(0.5, 0.1, -1.0, 1.0, [false, false]);
        assert!(!up && t > 0.0);
        let (p, _) = fly([0.5, 0.0], [0.1, 0.0], [-1.0, 0.0], t);
        assert!(p[0].abs() < 1e-15);
        assert_eq!(
            exit_time(0.5, 1.0, 0.0, 1.0, [false, true]).0,
            f64::INFINITY
        );
    }

    #[test]
    fn first_contacts_match_stepping_and_never_miss_a_grazing_one() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..4000 {
            let r = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
            let u = [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)];
            let a = [rng.random_range(-1.0..1.0), rng.random_range(-3.0..0.0)];
            let reach = 1.0;
            if dot(r, r) <= 1.0 {
                continue;
            }
            let horizon = 4.0;
            let dt = 1e-4;
            let got = first_contact(r, u, a, reach, horizon);
            let want = stepped(r, u, a, reach, horizon, dt);
            // The cheap test never rules out a contact that comes within its horizon.
            if let Some(t) = got.or(want) {
                assert!(
                    !out_of_reach(r, u, a, reach, t),
                    "ruled out a contact at {t}"
                );
            }
            // A contact the stepping does not see must be a graze shallower than its resolution.
            let graze = |t: f64| {
                let mut deepest = f64::INFINITY;
                let mut s = (t - dt).max(0.0);
                while s < t + dt {
                    let (p, _) = fly(r, u, a, s);
                    deepest = deepest.min(dot(p, p).sqrt());
                    s += dt * 1e-3;
                }
                deepest > reach - 1e-6
            };
            match (got, want) {
                (Some(t), Some(s)) => {
                    hits += 1;
                    assert!(t <= s + 1e-12, "{t} after stepped {s}");
                    assert!(t > s - dt - 1e-12 || graze(t), "{t} vs stepped {s}");
                    let (p, v) = fly(r, u, a, t);
                    assert!(
                        (dot(p, p).sqrt() - reach).abs() < 1e-9,
                        "t {t} s {s} dist {} r {r:?} u {u:?} a {a:?}",
                        dot(p, p).sqrt()
                    );
                    assert!(dot(p, v) <= 1e-9, "approaching at contact");
                }
                (None, None) => misses += 1,
                (Some(t), None) => assert!(graze(t), "missed by stepping: {t}"),
                (None, Some(s)) => panic!("contact at {s} missed (r {r:?} u {u:?} a {a:?})"),
            }
        }
        assert!(hits > 500 && misses > 500, "{hits} hits, {misses} misses");
        // A graze: a disk thrown up under a bump and falling back onto it.
        let t = first_contact([0.0, 2.0], [0.0, 1.0], [0.0, -0.5], 1.0, 100.0).unwrap();
        assert!(t > 0.0);
        let (p, _) = fly([0.0, 2.0], [0.0, 1.0], [0.0, -0.5], t);
        assert!((dot(p, p).sqrt() - 1.0).abs() < 1e-12);
        // Touching and leaving: not a contact now; touching and approaching: now.
        assert_eq!(
            first_contact([0.0, 1.0], [0.0, 1.0], [0.0, 0.0], 1.0, 10.0),
            None
        );
        assert_eq!(
            first_contact([0.0, 1.0], [0.0, -1.0], [0.0, 0.0], 1.0, 10.0),
            Some(0.0)
        );
        // Leaving a bump it almost touches, gravity pulling it back after ~0.2: no contact
        // within 0.05 (the concave bound says so; the distance bound cannot), one within 0.3.
        let (r, u, a) = ([0.0, 1.0 + 1e-6], [0.0, 0.1], [0.0, -1.0]);
        assert!(out_of_reach(r, u, a, 1.0, 0.05));
        assert!(!out_of_reach(r, u, a, 1.0, 0.3));
        assert!(first_contact(r, u, a, 1.0, 0.3).is_some());
        // Leaving with a tiny speed under gravity pulling back: a hop of 2v/g.
        let t = first_contact([0.0, 1.0], [0.0, 1e-6], [0.0, -1.0], 1.0, 10.0).unwrap();
        assert!((t - 2e-6).abs() < 1e-9, "{t}");
    }
}
