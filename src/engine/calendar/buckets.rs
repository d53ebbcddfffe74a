//! A calendar queue (Paul, J. Comput. Phys. 221, 615 (2007)): pending times in buckets of
//! equal width, only the current bucket kept in order; O(1) per update on average.

use super::Calendar;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// End of a bucket's list.
const END: u32 = u32::MAX;

/// Pending times per bucket aimed at when the width is chosen.
const PER_BUCKET: f64 = 2.0;

/// One pushed time; stale once its slot's time has changed (lazy deletion).
#[derive(Clone, Copy, Debug)]
struct Entry {
    time: f64,
    slot: u32,
    /// Next entry of the same bucket.
    next: u32,
}

/// Times in buckets of width `w` from `base`: bucket `k` holds `[base + k w, base + (k+1) w)`.
/// The current bucket's times sit in a small heap ordered by `(time, slot)`, later ones in
/// unsorted lists (pushed at the front in O(1)), times beyond the last bucket in an overflow
/// list revisited once per sweep. Rescheduling a slot pushes a new entry and leaves the old
/// one to be dropped when its bucket comes up. The width is re-chosen from the pending times
/// whenever the clock is shifted (the engine does so every ~20 events per particle), for about
/// two pending times per bucket; since the bucket index is a monotone function of time, the
/// order is exact whatever the width: the same sequence as [`super::TournamentTree`].
#[derive(Clone, Debug)]
pub struct CalendarQueue {
    /// Each slot's pending time (`∞`: none).
    times: Vec<f64>,
    /// Entries, and the free ones (a stack through `next`).
    pool: Vec<Entry>,
    free: u32,
    /// Entries in the bucket lists (stale ones included).
    listed: usize,
    /// First entry of each bucket.
    heads: Vec<u32>,
    /// The current bucket's entries, earliest first.
    current: BinaryHeap<Reverse<(u64, u32)>>,
    /// Entries beyond the last bucket.
    overflow: Vec<(f64, u32)>,
    base: f64,
    inv_width: f64,
    /// Index of the current bucket.
    at: usize,
    /// Times changed in bulk (start, [`Calendar::shift`]): rebuild before the next query.
    dirty: bool,
}

/// Orders finite times as integers (`-0.0` counts as `+0.0`, as it does for `<`).
#[inline(always)]
fn key(time: f64) -> u64 {
    let bits = (time + 0.0).to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | 1 << 63
    }
}

impl CalendarQueue {
    #[inline(always)]
    fn bucket(&self, time: f64) -> f64 {
        ((time - self.base) * self.inv_width).floor()
    }

    #[inline]
    fn push(&mut self, slot: u32, time: f64) {
        let k = self.bucket(time);
        if k <= self.at as f64 {
            self.current.push(Reverse((key(time), slot)));
        } else if k < self.heads.len() as f64 {
            let k = k as usize;
            let entry = Entry {
                time,
                slot,
                next: self.heads[k],
            };
            let e = if self.free == END {
                self.pool.push(entry);
                (self.pool.len() - 1) as u32
            } else {
                let e = self.free;
                self.free = self.pool[e as usize].next;
                self.pool[e as usize] = entry;
                e
            };
            self.heads[k] = e;
            self.listed += 1;
        } else {
            self.overflow.push((time, slot));
        }
        if self.listed + self.overflow.len() + self.current.len() > 4 * self.times.len() + 1024 {
            // Mostly stale entries (a burst of rescheduling): re-bucket, which also bounds
            // the memory held.
            self.dirty = true;
        }
    }

    /// Moves bucket `at` into the heap, dropping stale entries.
    fn load(&mut self) {
        let mut e = std::mem::replace(&mut self.heads[self.at], END);
        while e != END {
            let Entry { time, slot, next } = self.pool[e as usize];
            if self.times[slot as usize] == time {
                self.current.push(Reverse((key(time), slot)));
            }
            self.pool[e as usize].next = self.free;
            self.free = e;
            self.listed -= 1;
            e = next;
        }
    }

    /// Starts a new sweep at the earliest of the overflow's times (everything pending is
    /// there now), so that no sweep passes empty.
    fn wrap(&mut self) {
        let mut overflow = std::mem::take(&mut self.overflow);
        overflow.retain(|&(time, slot)| self.times[slot as usize] == time);
        self.base = overflow.iter().map(|e| e.0).fold(f64::INFINITY, f64::min);
        if !self.base.is_finite() {
            self.base = 0.0;
        }
        self.at = 0;
        for (time, slot) in overflow {
            self.push(slot, time);
        }
    }

    /// Re-buckets every pending time with a width chosen from their spread.
    fn rebuild(&mut self) {
        self.pool.clear();
        self.free = END;
        self.listed = 0;
        self.current.clear();
        self.overflow.clear();
        let mut finite: Vec<f64> = self
            .times
            .iter()
            .copied()
            .filter(|t| t.is_finite())
            .collect();
        let earliest = finite.iter().copied().fold(f64::INFINITY, f64::min);
        // The pending times just after the earliest arrive at the event rate: the k-th
        // smallest gap, k ≈ n/8, gives it without being swayed by a few far-off times.
        let k = finite.len() / 8;
        let width = if finite.len() < 16 {
            let latest = finite.iter().copied().fold(earliest, f64::max);
            (latest - earliest) / finite.len() as f64
        } else {
            let (_, kth, _) = finite.select_nth_unstable_by(k, f64::total_cmp);
            PER_BUCKET * (*kth - earliest) / k as f64
        };
        let width = if width.is_finite() && width > 0.0 {
            width
        } else {
            1.0
        };
        finite.clear();
        self.heads.clear();
        self.heads.resize(self.times.len().max(16), END);
        self.base = if earliest.is_finite() { earliest } else { 0.0 };
        self.inv_width = 1.0 / width;
        self.at = 0;
        for slot in 0..self.times.len() {
            let time = self.times[slot];
            if time.is_finite() {
                self.push(slot as u32, time);
            }
        }
        self.dirty = false;
    }
}

impl Calendar for CalendarQueue {
    fn with_slots(len: usize) -> Self {
        Self {
            times: vec![f64::INFINITY; len],
            pool: Vec::new(),
            free: END,
            listed: 0,
            heads: Vec::new(),
            current: BinaryHeap::new(),
            overflow: Vec::new(),
            base: 0.0,
            inv_width: 1.0,
            at: 0,
            dirty: true,
        }
    }

    #[inline]
    fn set(&mut self, slot: usize, time: f64) {
        if self.times[slot] == time {
            return;
        }
        self.times[slot] = time;
        if !self.dirty && time.is_finite() {
            self.push(slot as u32, time);
        }
    }

    fn first(&mut self) -> (usize, f64) {
        if self.dirty {
            self.rebuild();
        }
        loop {
            while let Some(&Reverse((k, slot))) = self.current.peek() {
                let time = self.times[slot as usize];
                if time.is_finite() && key(time) == k {
                    return (slot as usize, time);
                }
                self.current.pop();
            }
            if self.listed == 0 {
                if self.overflow.is_empty() {
                    return (0, f64::INFINITY);
                }
                // Nothing left in this sweep: straight to the next.
                self.at = self.heads.len() - 1;
            }
            self.at += 1;
            if self.at == self.heads.len() {
                self.wrap();
            }
            self.load();
        }
    }

    fn get(&self, slot: usize) -> f64 {
        self.times[slot]
    }

    /// The earlier of the current bucket's heap's two runners-up.
    #[inline]
    fn upcoming(&self) -> Option<usize> {
        let heap = self.current.as_slice();
        let second = match heap.len() {
            0 | 1 => return None,
            2 => heap[1],
            _ => heap[1].max(heap[2]),
        };
        Some(second.0.1 as usize)
    }

    fn shift(&mut self, dt: f64) {
        for t in &mut self.times {
            *t -= dt;
        }
        self.dirty = true;
    }

    fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.times.capacity() * 8
            + self.pool.capacity() * size_of::<Entry>()
            + self.heads.capacity() * 4
            + self.current.capacity() * 12
            + self.overflow.capacity() * 16
    }
}

impl Default for CalendarQueue {
    fn default() -> Self {
        Self::with_slots(0)
    }
}
