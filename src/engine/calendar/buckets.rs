//! A calendar queue (Paul, J. Comput. Phys. 221, 615 (2007)): pending times in buckets of
//! equal width, only the current bucket kept in order; O(1) per update on average.

use super::slots::Calendar;
use crate::engine::pages;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// No chunk.
const NOT: u32 = u32::MAX;

/// Slots a chunk holds.
const CHUNK: usize = 15;

/// Pending times per bucket aimed at when the width is chosen.
const PER_BUCKET: f64 = 8.0;

/// Slots per bucket: with [`PER_BUCKET`], a sweep of the buckets spans 4 times a slot's mean
/// wait near the front, so that few times go to the overflow, and a bucket's live and stale
/// entries mostly fit its one chunk.
const SLOTS_PER_BUCKET: usize = 2;

/// Buckets ahead of the current one whose slots a bucket load starts bringing into cache
/// (with prefetching on).
const LEAD: usize = 2;

/// Up to [`CHUNK`] slots queued in one bucket, one cache line, and the chunk of the bucket's
/// earlier slots (or [`NOT`]). A bucket's newest chunk holds as many as its fill says, the
/// earlier ones are full.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Chunk {
    next: u32,
    slots: [u32; CHUNK],
}

impl Chunk {
    const EMPTY: Self = Self {
        next: NOT,
        slots: [0; CHUNK],
    };
}

/// Times in buckets of width `w` from `base`: bucket `k` holds `[base + k w, base + (k+1) w)`.
/// Queuing a slot appends it to its bucket's newest chunk (one cache line) and leaves any
/// earlier entry of the slot where it was: an entry counts only if the slot's time still
/// belongs where the entry is, which a bucket load and the current bucket's heap check. So a
/// reschedule touches the slot's time and one bucket, not the neighbours of a linked list.
/// The current bucket's slots sit in a small heap ordered by `(time, slot)`, times beyond
/// the last bucket in an overflow list revisited once per sweep. The width is re-chosen from
/// the pending times whenever the clock is shifted (the engine does so every ~20 events per
/// particle), for about 8 pending times per bucket near the front; since the
/// bucket index is a monotone function of time, the order is exact whatever the width: the
/// same sequence as [`super::TournamentTree`]. Stale entries are bounded: when they outnumber
/// twice the slots, everything is re-bucketed.
///
/// At most [`CalendarQueue::MAX_SLOTS`] slots.
#[derive(Clone, Debug)]
pub struct CalendarQueue {
    /// Each slot's pending time (`∞`: none).
    times: Vec<f64>,
    /// Slots with a finite time.
    pending: usize,
    /// Bucket `k`'s newest chunk at index `k`, then the chunks of earlier slots and spares.
    chunks: Vec<Chunk>,
    /// Number of buckets.
    buckets: usize,
    /// Slots in each bucket's newest chunk: a compact array of its own, so that appending to
    /// a chunk only stores into its line (a store that misses does not stall the way a load
    /// does).
    fill: Vec<u8>,
    /// First spare chunk (spares chained by `next`).
    spare: u32,
    /// Entries in the buckets' chunks (stale ones included).
    listed: usize,
    /// The current bucket's slots, earliest first (stale entries included).
    current: BinaryHeap<Reverse<(u64, u32)>>,
    /// Slots beyond the last bucket (stale entries included).
    overflow: Vec<u32>,
    base: f64,
    inv_width: f64,
    /// Index of the current bucket.
    at: usize,
    /// Times changed in bulk (start, [`Calendar::shift`]) or too many stale entries:
    /// rebuild before the next query.
    dirty: bool,
    /// Whether a bucket load requests the next buckets' chunks and times.
    prefetch: bool,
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
    /// The most slots a queue holds (slots are `u32`, and the largest value marks no chunk).
    pub const MAX_SLOTS: usize = NOT as usize;

    /// `time`'s position in buckets from `base` (its bucket is the integer part).
    #[inline(always)]
    fn position(&self, time: f64) -> f64 {
        (time - self.base) * self.inv_width
    }

    /// Entries held, live and stale (in the heap, the buckets and the overflow).
    fn entries(&self) -> usize {
        self.listed + self.overflow.len() + self.current.len()
    }

    /// Queues `slot` (finite time) where its time belongs. The bucket is ⌊x⌋; comparing x
    /// itself decides the same (⌊x⌋ ≤ at ⟺ x < at + 1, ⌊x⌋ < len ⟺ x < len).
    #[inline]
    fn push(&mut self, slot: u32) {
        let time = self.times[slot as usize];
        let x = self.position(time);
        if x < (self.at + 1) as f64 {
            self.current.push(Reverse((key(time), slot)));
        } else if x < self.buckets as f64 {
            self.append(x as usize, slot);
        } else {
            self.overflow.push(slot);
        }
    }

    /// Appends `slot` to bucket `k`, starting a new newest chunk when the present one is full.
    #[inline]
    fn append(&mut self, k: usize, slot: u32) {
        let mut len = self.fill[k] as usize;
        if len == CHUNK {
            let older = self.spare_chunk();
            self.chunks[older as usize] = self.chunks[k];
            self.chunks[k].next = older;
            len = 0;
        }
        self.chunks[k].slots[len] = slot;
        self.fill[k] = (len + 1) as u8;
        self.listed += 1;
    }

    /// A chunk not in use (a spare, or a new one).
    fn spare_chunk(&mut self) -> u32 {
        if self.spare == NOT {
            if self.chunks.len() == self.chunks.capacity() {
                // Grown on huge pages too (a plain `push` would move them onto small ones).
                let mut grown = pages::with_capacity(2 * self.chunks.len().max(16));
                grown.extend_from_slice(&self.chunks);
                self.chunks = grown;
            }
            self.chunks.push(Chunk::EMPTY);
            (self.chunks.len() - 1) as u32
        } else {
            let c = self.spare;
            self.spare = self.chunks[c as usize].next;
            c
        }
    }

    /// Moves bucket `at`'s live slots into the heap and frees its older chunks.
    fn load(&mut self) {
        if self.prefetch {
            self.prefetch_ahead();
        }
        let k = self.at;
        let (lo, hi) = (k as f64, (k + 1) as f64);
        let mut c = k as u32;
        let mut len = self.fill[k] as usize;
        loop {
            let chunk = self.chunks[c as usize];
            for &s in &chunk.slots[..len] {
                let time = self.times[s as usize];
                let x = self.position(time);
                if x >= lo && x < hi {
                    self.current.push(Reverse((key(time), s)));
                }
            }
            self.listed -= len;
            len = CHUNK;
            if c as usize != k {
                self.chunks[c as usize].next = self.spare;
                self.spare = c;
            }
            if chunk.next == NOT {
                break;
            }
            c = chunk.next;
        }
        self.chunks[k].next = NOT;
        self.fill[k] = 0;
    }

    /// Requests the chunk of the bucket [`LEAD`] loads ahead, and the times of the next
    /// bucket's newest chunk (requested one load before, arrived by now): a load then finds
    /// its slots' times in cache, and the heap's checks find them too.
    fn prefetch_ahead(&self) {
        use crate::engine::prefetch::prefetch;
        if let Some(ahead) = self.chunks[..self.buckets].get(self.at + LEAD) {
            prefetch(ahead);
        }
        if let Some(next) = self.chunks[..self.buckets].get(self.at + 1) {
            for &s in &next.slots[..self.fill[self.at + 1] as usize] {
                prefetch(&self.times[s as usize]);
            }
        }
    }

    /// Starts a new sweep at the earliest of the overflow's times (everything pending is
    /// there now), so that no sweep passes empty.
    fn wrap(&mut self) {
        let mut overflow = std::mem::take(&mut self.overflow);
        // In slot order (the times are then read along their array), each slot once, and
        // only those whose time is still beyond the sweep (the others are queued elsewhere).
        overflow.sort_unstable();
        overflow.dedup();
        let end = self.buckets as f64;
        overflow.retain(|&s| {
            let time = self.times[s as usize];
            time.is_finite() && self.position(time) >= end
        });
        self.base = overflow
            .iter()
            .map(|&s| self.times[s as usize])
            .fold(f64::INFINITY, f64::min);
        if !self.base.is_finite() {
            self.base = 0.0;
        }
        self.at = 0;
        for &slot in &overflow {
            self.push(slot);
        }
        overflow.clear();
        if self.overflow.is_empty() {
            // Keep the larger allocation.
            self.overflow = overflow;
        }
    }

    /// Re-buckets every pending time with a width chosen from their spread.
    fn rebuild(&mut self) {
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
        drop(finite);
        self.buckets = (self.times.len() / SLOTS_PER_BUCKET).max(16);
        if self.chunks.capacity() < self.buckets {
            self.chunks = pages::with_capacity(self.buckets + self.buckets / 4);
        }
        self.chunks.clear();
        self.chunks.resize(self.buckets, Chunk::EMPTY);
        self.fill.clear();
        self.fill.resize(self.buckets, 0);
        self.spare = NOT;
        self.base = if earliest.is_finite() { earliest } else { 0.0 };
        self.inv_width = 1.0 / width;
        self.at = 0;
        self.dirty = false;
        for slot in 0..self.times.len() {
            if self.times[slot].is_finite() {
                self.push(slot as u32);
            }
        }
    }
}

impl Calendar for CalendarQueue {
    fn with_slots(len: usize) -> Self {
        Self {
            times: pages::filled(len, f64::INFINITY),
            pending: 0,
            chunks: Vec::new(),
            buckets: 0,
            fill: Vec::new(),
            spare: NOT,
            listed: 0,
            current: BinaryHeap::new(),
            overflow: Vec::new(),
            base: 0.0,
            inv_width: 1.0,
            at: 0,
            dirty: true,
            prefetch: false,
        }
    }

    #[inline]
    fn set(&mut self, slot: usize, time: f64) {
        let old = self.times[slot];
        if old == time {
            return;
        }
        self.times[slot] = time;
        self.pending = self.pending + usize::from(time.is_finite()) - usize::from(old.is_finite());
        if self.dirty || !time.is_finite() {
            return;
        }
        self.push(slot as u32);
        if self.entries() > 3 * self.times.len() + 1024 {
            // Mostly stale entries (a burst of rescheduling): re-bucket, which also bounds
            // the memory held.
            self.dirty = true;
        }
    }

    fn first(&mut self) -> (usize, f64) {
        if self.dirty {
            self.rebuild();
        }
        loop {
            while let Some(&Reverse((k, slot))) = self.current.peek() {
                let time = self.times[slot as usize];
                if key(time) == k {
                    return (slot as usize, time);
                }
                self.current.pop();
            }
            if self.pending == 0 {
                return (0, f64::INFINITY);
            }
            if self.listed == 0 {
                // Nothing left in this sweep: straight to the next.
                self.at = self.buckets - 1;
            }
            self.at += 1;
            if self.at == self.buckets {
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

    fn set_prefetch(&mut self, on: bool) {
        self.prefetch = on;
    }

    fn shift(&mut self, dt: f64) {
        for time in &mut self.times {
            *time -= dt;
        }
        self.dirty = true;
    }

    fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.times.capacity() * 8
            + self.chunks.capacity() * size_of::<Chunk>()
            + self.fill.capacity()
            + self.current.capacity() * 16
            + self.overflow.capacity() * 4
    }
}

impl Default for CalendarQueue {
    fn default() -> Self {
        Self::with_slots(0)
    }
}
