//! Pair kinematics of hard disks: contact-time prediction and the collision rule.

/// 2-vector of `f64`, the crate's plain position/velocity type.
pub type Vec2 = [f64; 2];

/// Dot product of two 2-vectors.
#[inline(always)]
pub fn dot(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Time until two disks touch, or `None` if they never do on straight paths.
///
/// `r = r_j − r_i` and `v = v_j − v_i` are taken at a common time; `sigma` is the contact
/// distance. The root is taken in the cancellation-free form `(|r|² − σ²)/(−b + √disc)`.
/// An overlapping pair (from round-off) that approaches collides at once (`Some(0.0)`);
/// an overlapping pair that recedes is left alone (`None`).
#[inline(always)]
pub fn contact_time(r: Vec2, v: Vec2, sigma: f64) -> Option<f64> {
    let b = dot(r, v);
    if b >= 0.0 {
        return None;
    }
    let gap = dot(r, r) - sigma * sigma;
    if gap <= 0.0 {
        return Some(0.0);
    }
    let disc = b * b - dot(v, v) * gap;
    if disc < 0.0 {
        return None;
    }
    Some(gap / (disc.sqrt() - b))
}

/// [`contact_time`] as a number, `f64::INFINITY` for never, bit for bit the same time.
///
/// Computed without branching on the pair (every case is evaluated, then selected): in a
/// neighbourhood scan whether a pair approaches is a coin toss for the branch predictor.
/// System I in one process against the branching form: 1.06× at N = 2×10³, ~1.03× at
/// 2×10⁵ (`examples/throughput`, 2026-12-17).
#[inline(always)]
pub fn contact_time_or_never(r: Vec2, v: Vec2, sigma: f64) -> f64 {
    let b = dot(r, v);
    let gap = dot(r, r) - sigma * sigma;
    let disc = b * b - dot(v, v) * gap;
    // A negative `disc` gives NaN here, replaced below: the same number in every case.
    let t = gap / (disc.sqrt() - b);
    let t = if gap <= 0.0 { 0.0 } else { t };
    if b >= 0.0 || disc < 0.0 {
        f64::INFINITY
    } else {
        t
    }
}

/// Outcome of one binary collision, as seen by observers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impulse {
    /// Unit normal from disk `i` to disk `j` at contact.
    pub normal: Vec2,
    /// Normal approach speed `g_n = (v_i − v_j)·k` before the collision (positive).
    pub normal_speed: f64,
    /// Magnitude of the impulse `J = (1+e) μ g_n` transferred along `normal` (from i to j).
    pub magnitude: f64,
    /// Restitution actually applied.
    pub restitution: f64,
    /// Rough disks: the tangential impulse `P` on `i` along `t = ẑ × normal` (`−P t` on
    /// `j`; see [`crate::model::spin`]); 0 for smooth disks.
    pub tangential: f64,
    /// Rough disks: the energy the tangential part of the collision dissipated
    /// (`½ (1 − β²) g_t²/D_t`); 0 for smooth disks.
    pub tangential_loss: f64,
}

/// Applies the smooth-disk collision rule in place.
///
/// `r = r_j − r_i` at contact (any length; only its direction is used). Returns `None`,
/// changing nothing, when the pair is not approaching along `r`.
#[inline]
pub fn collide(
    r: Vec2,
    vi: &mut Vec2,
    vj: &mut Vec2,
    inv_mass_i: f64,
    inv_mass_j: f64,
    restitution: impl FnOnce(f64) -> f64,
) -> Option<Impulse> {
    let inv_len = 1.0 / dot(r, r).sqrt();
    let k = [r[0] * inv_len, r[1] * inv_len];
    let gn = (vi[0] - vj[0]) * k[0] + (vi[1] - vj[1]) * k[1];
    if gn <= 0.0 || !inv_len.is_finite() {
        return None;
    }
    let e = restitution(gn);
    let magnitude = (1.0 + e) * gn / (inv_mass_i + inv_mass_j);
    let (di, dj) = (magnitude * inv_mass_i, magnitude * inv_mass_j);
    vi[0] -= di * k[0];
    vi[1] -= di * k[1];
    vj[0] += dj * k[0];
    vj[1] += dj * k[1];
    Some(Impulse {
        normal: k,
        normal_speed: gn,
        magnitude,
        restitution: e,
        tangential: 0.0,
        tangential_loss: 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn rng() -> rand_pcg::Pcg64 {
        rand_pcg::Pcg64::seed_from_u64(7)
    }

    /// The branch-free form gives the same bits as the branching one: random pairs near
    /// and far, approaching and receding, overlapping (round-off), grazing (`disc` = 0) and
    /// at rest relative to each other.
    #[test]
    fn branch_free_contact_time_is_the_same_number() {
        let mut rng = rng();
        let same = |r: Vec2, v: Vec2, sigma: f64| {
            let want = contact_time(r, v, sigma).unwrap_or(f64::INFINITY);
            let got = contact_time_or_never(r, v, sigma);
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "r={r:?} v={v:?} sigma={sigma}"
            );
        };
        for _ in 0..100_000 {
            let scale = 10f64.powi(rng.random_range(-3..3));
            let r = [
                rng.random_range(-3.0..3.0) * scale,
                rng.random_range(-3.0..3.0),
            ];
            let v = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0) * scale,
            ];
            same(r, v, rng.random_range(0.5..2.0));
        }
        // Overlapping and approaching / receding; touching; grazing; no relative motion.
        same([0.5, 0.0], [-1.0, 0.0], 1.0);
        same([0.5, 0.0], [1.0, 0.0], 1.0);
        same([1.0, 0.0], [-1.0, 0.0], 1.0);
        same([2.0, 1.0], [-1.0, 0.0], 1.0);
        same([2.0, 0.0], [0.0, 0.0], 1.0);
        same([2.0, 0.0], [0.0, 1.0], 1.0);
        // Non-finite input gives the same NaN or infinity as well.
        same([f64::NAN, 0.0], [-1.0, 0.0], 1.0);
        same([1e200, 1e200], [-1e200, -1e200], 1.0);
    }

    #[test]
    fn collision_conserves_momentum_and_loses_the_predicted_energy() {
        let mut rng = rng();
        for _ in 0..10_000 {
            let (mi, mj) = (rng.random_range(0.1..10.0), rng.random_range(0.1..10.0));
            let e: f64 = rng.random_range(0.0..=1.0);
            let mut vi = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            let mut vj = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            let r = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            let (vi0, vj0) = (vi, vj);
            let Some(imp) = collide(r, &mut vi, &mut vj, 1.0 / mi, 1.0 / mj, |_| e) else {
                continue;
            };
            let mu = mi * mj / (mi + mj);
            let scale = mi * (vi0[0].abs() + vi0[1].abs()) + mj * (vj0[0].abs() + vj0[1].abs());
            for a in 0..2 {
                let p0 = mi * vi0[a] + mj * vj0[a];
                let p1 = mi * vi[a] + mj * vj[a];
                assert!((p1 - p0).abs() <= 8.0 * f64::EPSILON * scale);
            }
            let ke = |v: Vec2, m: f64| 0.5 * m * dot(v, v);
            let lost = ke(vi0, mi) + ke(vj0, mj) - ke(vi, mi) - ke(vj, mj);
            let expected = 0.5 * mu * (1.0 - e * e) * imp.normal_speed.powi(2);
            let energy = ke(vi0, mi) + ke(vj0, mj);
            assert!((lost - expected).abs() <= 64.0 * f64::EPSILON * energy);
            // Normal relative velocity is reversed and scaled by e.
            let gn_after = dot([vi[0] - vj[0], vi[1] - vj[1]], imp.normal);
            assert!((gn_after + e * imp.normal_speed).abs() <= 1e-12 * (1.0 + imp.normal_speed));
        }
    }

    /// Brute-force contact time by stepping and bisection (independent of the closed form).
    fn stepped_contact(r: Vec2, v: Vec2, sigma: f64, horizon: f64) -> Option<f64> {
        let dist2 = |t: f64| {
            let d = [r[0] + v[0] * t, r[1] + v[1] * t];
            dot(d, d) - sigma * sigma
        };
        if dist2(0.0) <= 0.0 {
            return (dot(r, v) < 0.0).then_some(0.0);
        }
        let steps = 100_000;
        let dt = horizon / steps as f64;
        let mut t0 = 0.0;
        for s in 1..=steps {
            let t1 = s as f64 * dt;
            if dist2(t1) <= 0.0 {
                let (mut lo, mut hi) = (t0, t1);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if dist2(mid) <= 0.0 {
                        hi = mid
                    } else {
                        lo = mid
                    }
                }
                return Some(hi);
            }
            t0 = t1;
        }
        None
    }

    #[test]
    fn prediction_matches_time_stepping_on_random_pairs() {
        let mut rng = rng();
        let mut hits = 0;
        for _ in 0..2_000 {
            let r = [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)];
            let v = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            let horizon = 20.0;
            let exact = contact_time(r, v, 1.0).filter(|&t| t <= horizon);
            let stepped = stepped_contact(r, v, 1.0, horizon);
            match (exact, stepped) {
                (Some(a), Some(b)) => {
                    hits += 1;
                    assert!((a - b).abs() <= 1e-9 * (1.0 + a), "{a} vs {b}");
                }
                (None, None) => {}
                // A pair whose closest approach is within the stepping resolution of contact.
                (a, b) => {
                    let b0 = dot(r, v);
                    let miss = dot(r, r) - b0 * b0 / dot(v, v) - 1.0;
                    assert!(miss.abs() < 1e-6, "{a:?} vs {b:?} (miss {miss})");
                }
            }
        }
        assert!(hits > 200, "too few colliding pairs sampled: {hits}");
    }

    #[test]
    fn grazing_pairs_are_resolved() {
        // Impact parameter b = sigma(1 ∓ 1e-9): one just hits, the other just misses.
        for (offset, hits) in [(1.0 - 1e-9, true), (1.0 + 1e-9, false)] {
            let r = [10.0, offset];
            let v = [-1.0, 0.0];
            let t = contact_time(r, v, 1.0);
            assert_eq!(t.is_some(), hits, "offset {offset}");
            if let Some(t) = t {
                let expected = 10.0 - (1.0f64 - offset * offset).sqrt();
                assert!((t - expected).abs() < 1e-7);
                let stepped = stepped_contact(r, v, 1.0, 20.0).unwrap();
                assert!((t - stepped).abs() < 1e-3);
            }
        }
        // Exact tangency: a touch at the closest approach is reported at that time.
        let t = contact_time([10.0, 1.0], [-1.0, 0.0], 1.0).unwrap_or(10.0);
        assert!((t - 10.0).abs() < 1e-6);
    }

    #[test]
    fn overlapping_pairs_collide_now_only_when_approaching() {
        let r = [0.999_999_999_999, 0.0];
        assert_eq!(contact_time(r, [-1.0, 0.0], 1.0), Some(0.0));
        assert_eq!(contact_time(r, [1.0, 0.0], 1.0), None);
        assert_eq!(contact_time(r, [0.0, 1.0], 1.0), None);
        assert_eq!(stepped_contact(r, [-1.0, 0.0], 1.0, 1.0), Some(0.0));
    }
}
