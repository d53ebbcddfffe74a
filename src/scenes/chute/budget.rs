//! What a chute run's observer adds up: dissipation, the work of gravity (exactly), the base's force, collisional stress by height.

use crate::engine::observer::{CollisionRecord, Observer, PlateRecord};
use crate::model::geometry::Vec2;
use crate::model::wall::WallRecord;

/// Energy and momentum budget of a chute of unit-mass disks, plus the collisional stress
/// in height bins while `block` is set.
///
/// Collisions conserve momentum, so the total momentum `P` changes only by gravity
/// (`N g` per unit time), by the impulses of base contacts and, with sidewalls, by the
/// plates' kicks after contacts; between those it grows linearly, and `∫ P dt = Δ Σ r`
/// (unwrapped) is integrated exactly. The work of gravity is then `g · ∫ P dt`, and
/// `K(t) − K(0) = W_g − D` holds to round-off, `D` including what the plates took.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct Budget {
    gravity: Vec2,
    /// Number of disks (= total mass).
    mass: f64,
    /// Total momentum at `t_last`.
    pub(crate) momentum: Vec2,
    t_last: f64,
    /// `∫ P dt` since the start.
    pub(crate) displacement: Vec2,
    /// Energy lost in collisions and at the base since the start.
    pub(crate) dissipated: f64,
    /// Of which at the base.
    pub(crate) dissipated_base: f64,
    /// Momentum given to the disks by the base since the start.
    pub(crate) base_impulse: Vec2,
    /// Momentum given to the disks by the sidewalls since the start.
    pub(crate) plate_impulse: Vec2,
    /// Energy the sidewalls took since the start (part of `dissipated`).
    pub(crate) dissipated_plates: f64,
    /// Bins of the collisional stress: bottom, width, count.
    bin: f64,
    bins: usize,
    /// Current block of the profile window (`None` outside it).
    pub(crate) block: Option<usize>,
    /// Per block, per bin: `Σ r_a J n_b` for `[xx, xy, yy]`, spread along the line of centres
    /// (for base contacts: from the contact point to the disk's centre).
    pub(crate) collisional: Vec<Vec<[f64; 3]>>,
    /// Per block, per bin of the contact point: the disk–disk collisions' changes of the
    /// pair's `v_x², v_y², v_x v_y` (lab frame) and their virials `c_y J_x`, `c_y J_y` (which
    /// turn the lab changes into those of the fluctuations about each disk's own mean
    /// velocity; see [`super::profiles`]).
    #[serde(default)]
    pub(crate) sources: Vec<Vec<[f64; 5]>>,
}

impl Budget {
    pub(crate) fn new(
        gravity: Vec2,
        momentum: Vec2,
        n: usize,
        bin: f64,
        bins: usize,
        blocks: usize,
    ) -> Self {
        Self {
            gravity,
            mass: n as f64,
            momentum,
            t_last: 0.0,
            displacement: [0.0; 2],
            dissipated: 0.0,
            dissipated_base: 0.0,
            base_impulse: [0.0; 2],
            plate_impulse: [0.0; 2],
            dissipated_plates: 0.0,
            bin,
            bins,
            block: None,
            collisional: vec![vec![[0.0; 3]; bins]; blocks],
            sources: vec![vec![[0.0; 5]; bins]; blocks],
        }
    }

    /// Moves the momentum integral on to time `t`.
    pub(crate) fn advance_to(&mut self, t: f64) {
        let dt = t - self.t_last;
        for k in 0..2 {
            let mg = self.mass * self.gravity[k];
            self.displacement[k] += (self.momentum[k] + 0.5 * mg * dt) * dt;
            self.momentum[k] += mg * dt;
        }
        self.t_last = t;
    }

    /// Adds the virial `v` (`[xx, xy, yy]`) of a contact to block `b`'s bins, each bin
    /// taking the share of the segment from height `y0` to `y1` that lies in it.
    pub(super) fn spread(&mut self, b: usize, y0: f64, y1: f64, v: [f64; 3]) {
        let (lo, hi) = (y0.min(y1), y0.max(y1));
        let first = (lo / self.bin).floor().max(0.0) as usize;
        let last = ((hi / self.bin).floor().max(0.0) as usize).min(self.bins.saturating_sub(1));
        for k in first..=last {
            if k >= self.bins {
                break;
            }
            let share = if hi - lo > 1e-12 * self.bin {
                let (a, z) = (k as f64 * self.bin, (k + 1) as f64 * self.bin);
                (hi.min(z) - lo.max(a)).max(0.0) / (hi - lo)
            } else {
                1.0
            };
            let s = &mut self.collisional[b][k];
            for m in 0..3 {
                s[m] += share * v[m];
            }
        }
    }

    /// The plates' kicks after a contact at `time`: momentum `p` given, energy `loss` taken.
    #[inline]
    fn plates(&mut self, time: f64, p: Vec2, loss: f64) {
        if loss == 0.0 && p == [0.0; 2] {
            return;
        }
        self.advance_to(time);
        for (k, p) in p.into_iter().enumerate() {
            self.momentum[k] += p;
            self.plate_impulse[k] += p;
        }
        self.dissipated += loss;
        self.dissipated_plates += loss;
    }

    /// Work done by gravity since the start.
    pub(crate) fn gravity_work(&self) -> f64 {
        self.gravity[0] * self.displacement[0] + self.gravity[1] * self.displacement[1]
    }
}

impl Observer for Budget {
    #[inline]
    fn collision(&mut self, r: &CollisionRecord) {
        let imp = &r.impulse;
        // Unit masses: reduced mass ½, energy lost ½ μ (1 − e²) g_n².
        let e = imp.restitution;
        self.dissipated +=
            0.25 * (1.0 - e * e) * imp.normal_speed * imp.normal_speed + imp.tangential_loss;
        let [pi, pj] = r.plates;
        self.plates(r.time, [pi[0] + pj[0], pi[1] + pj[1]], r.plate_loss);
        if let Some(b) = self.block {
            // Irving–Kirkwood: the collision's virial, (r_j − r_i) ⊗ J_j, spread along the
            // line of centres.
            // J_j = J k − P t (rough disks), t = ẑ × k; the middle entry is r_y J_x, the flux
            // of momentum along the chute across the height.
            let (c, n, p) = (r.contact, imp.normal, imp.tangential);
            let j = [
                imp.magnitude * n[0] + p * n[1],
                imp.magnitude * n[1] - p * n[0],
            ];
            let v = [c[0] * j[0], c[1] * j[0], c[1] * j[1]];
            let y0 = r.position_i[1];
            self.spread(b, y0, y0 + c[1], v);
            // The pair's change of v v: v_j' = v_j + J, v_i' = v_i − J (unit masses).
            let yc = y0 + 0.5 * c[1];
            let k = (yc / self.bin).floor();
            if k >= 0.0 && (k as usize) < self.bins {
                let [vi, vj] = r.velocities_before;
                let g = [vj[0] - vi[0], vj[1] - vi[1]];
                let s = &mut self.sources[b][k as usize];
                s[0] += 2.0 * g[0] * j[0] + 2.0 * j[0] * j[0];
                s[1] += 2.0 * g[1] * j[1] + 2.0 * j[1] * j[1];
                s[2] += g[0] * j[1] + g[1] * j[0] + 2.0 * j[0] * j[1];
                s[3] += c[1] * j[0];
                s[4] += c[1] * j[1];
            }
        }
    }

    #[inline]
    fn wall(&mut self, r: &WallRecord) {
        self.advance_to(r.time);
        for k in 0..2 {
            self.momentum[k] += r.impulse[k];
            self.base_impulse[k] += r.impulse[k];
        }
        self.dissipated += r.energy_lost;
        self.dissipated_base += r.energy_lost;
        self.plates(r.time, r.plate, r.plate_loss);
        if let Some(b) = self.block {
            // The base's push on the disk as a collision with a partner at the contact point:
            // (r_disk − r_contact) ⊗ J_disk along the line from the contact to the centre (the
            // rest of the line lies inside the bump, outside the flow).
            let (c, j) = (r.to_contact, r.impulse);
            let v = [-c[0] * j[0], -c[1] * j[0], -c[1] * j[1]];
            let y0 = r.position[1];
            self.spread(b, y0, y0 + c[1], v);
        }
    }

    #[inline]
    fn plate(&mut self, r: &PlateRecord) {
        self.plates(r.time, r.impulse, r.energy_lost);
    }
}
