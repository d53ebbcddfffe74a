//! A calendar queue (Paul, J. Comput. Phys. 221, 615 (2007)): pending times in buckets of
//! equal width, only the current bucket kept in order; O(1) per update on average.

use super::slots::Calendar;
use crate::engine::pages;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// End of a bucket's list; in `prev`, the first of its bucket.
const END: u32 = u32::MAX;
/// `prev` of a slot in the current bucket's heap.
const IN_CURRENT: u32 = u32::MAX - 1;
/// `prev` of a slot in the overflow list.
const IN_OVERFLOW: u32 = u32::MAX - 2;
/// `prev` of a slot with nothing pending (or while the calendar is being rebuilt).
const UNQUEUED: u32 = u32::MAX - 3;

/// Pending times per bucket aimed at when the width is chosen.
const PER_BUCKET: f64 = 2.0;

/// Buckets ahead of the current one whose lists a bucket load starts bringing into cache
/// (with prefetching on).
const LEAD: usize = 2;

/// One slot: its pending time and its place — in a bucket's doubly linked list (`prev` the
/// slot before it or [`END`], `next` the slot after it or [`END`]), in the current heap, in
/// the overflow, or nowhere.
#[derive(Clone, Copy, Debug)]
struct Node {
    time: f64,
    prev: u32,
    next: u32,
}

/// Times in buckets of width `w` from `base`: bucket `k` holds `[base + k w, base + (k+1) w)`.
/// Each slot has one node, which holds its time and its links, so a slot is in exactly one
/// bucket's list and rescheduling it unlinks it (no stale entries, no pool). The current
/// bucket's slots sit in a small heap ordered by `(time, slot)` (entries there are checked
/// against their node: a slot moved out leaves a stale heap entry), times beyond the last
/// bucket in an overflow list revisited once per sweep. The width is re-chosen from the
/// pending times whenever the clock is shifted (the engine does so every ~20 events per
/// particle), for about two pending times per bucket; since the bucket index is a monotone
/// function of time, the order is exact whatever the width: the same sequence as
/// [`super::TournamentTree`].
///
/// At most [`CalendarQueue::MAX_SLOTS`] slots (the largest `u32` values mark a node's place).
#[derive(Clone, Debug)]
pub struct CalendarQueue {
    /// Each slot's pending time (`∞`: none) and links.
    nodes: Vec<Node>,
    /// Slots in the bucket lists.
    listed: usize,
    /// First slot of each bucket.
    heads: Vec<u32>,
    /// The current bucket's slots, earliest first (stale entries included).
    current: BinaryHeap<Reverse<(u64, u32)>>,
    /// Slots beyond the last bucket (stale entries included).
    overflow: Vec<u32>,
    base: f64,
    inv_width: f64,
    /// Index of the current bucket.
    at: usize,
    /// Times changed in bulk (start, [`Calendar::shift`]): rebuild before the next query.
    dirty: bool,
    /// Whether a bucket load requests the nodes of the next buckets' lists.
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
    /// The most slots a queue holds: the four largest `u32` values mark a node's place.
    pub const MAX_SLOTS: usize = UNQUEUED as usize;

    /// `time`'s position in buckets from `base` (its bucket is the integer part).
    #[inline(always)]
    fn position(&self, time: f64) -> f64 {
        (time - self.base) * self.inv_width
    }

    /// Queues `slot` (unqueued, finite time) where its time belongs. The bucket is ⌊x⌋;
    /// comparing x itself decides the same (⌊x⌋ ≤ at ⟺ x < at + 1, ⌊x⌋ < len ⟺ x < len).
    #[inline]
    fn push(&mut self, slot: u32) {
        let time = self.nodes[slot as usize].time;
        let x = self.position(time);
        if x < (self.at + 1) as f64 {
            self.nodes[slot as usize].prev = IN_CURRENT;
            self.current.push(Reverse((key(time), slot)));
        } else if x < self.heads.len() as f64 {
            let k = x as usize;
            let head = self.heads[k];
            if head != END {
                self.nodes[head as usize].prev = slot;
            }
            let node = &mut self.nodes[slot as usize];
            (node.prev, node.next) = (END, head);
            self.heads[k] = slot;
            self.listed += 1;
        } else {
            self.nodes[slot as usize].prev = IN_OVERFLOW;
            self.overflow.push(slot);
        }
        if self.overflow.len() + self.current.len() > 2 * self.nodes.len() + 1024 {
            // Mostly stale entries (a burst of rescheduling): re-bucket, which also bounds
            // the memory held.
            self.dirty = true;
        }
    }

    /// Takes `slot` out of wherever it is queued (heap and overflow entries go stale).
    #[inline]
    fn unlink(&mut self, slot: u32) {
        let Node { time, prev, next } = self.nodes[slot as usize];
        match prev {
            IN_CURRENT | IN_OVERFLOW | UNQUEUED => {}
            _ => {
                if prev == END {
                    // First of its bucket, which its time gives (base and width are those
                    // it was queued with: both change only when everything is re-queued).
                    let k = self.position(time) as usize;
                    self.heads[k] = next;
                } else {
                    self.nodes[prev as usize].next = next;
                }
                if next != END {
                    self.nodes[next as usize].prev = prev;
                }
                self.listed -= 1;
            }
        }
        self.nodes[slot as usize].prev = UNQUEUED;
    }

    /// Moves bucket `at`'s slots into the heap.
    fn load(&mut self) {
        if self.prefetch {
            self.prefetch_ahead();
        }
        let mut s = std::mem::replace(&mut self.heads[self.at], END);
        while s != END {
            let node = &mut self.nodes[s as usize];
            node.prev = IN_CURRENT;
            let next = node.next;
            self.current.push(Reverse((key(node.time), s)));
            self.listed -= 1;
            s = next;
        }
    }

    /// Requests the nodes of the next [`LEAD`] buckets' lists, a step at a time: a list is a
    /// chain of nodes each found from the one before, so walking it when its bucket comes up
    /// waits for one miss after another. A bucket's first node is requested [`LEAD`] loads
    /// ahead, its second (named by the first, arrived by then) one load later.
    fn prefetch_ahead(&self) {
        use crate::engine::prefetch::prefetch;
        for k in self.at + 1..=self.at + LEAD {
            if let Some(&first) = self.heads.get(k)
                && first != END
            {
                let second = self.nodes[first as usize].next;
                if second != END {
                    prefetch(&self.nodes[second as usize]);
                }
            }
            if let Some(&first) = self.heads.get(k + 1)
                && first != END
            {
                prefetch(&self.nodes[first as usize]);
            }
        }
    }

    /// Starts a new sweep at the earliest of the overflow's times (everything pending is
    /// there now), so that no sweep passes empty.
    fn wrap(&mut self) {
        let mut overflow = std::mem::take(&mut self.overflow);
        // Stale entries and repeats out: a slot still in the overflow is taken once.
        overflow.retain(|&s| {
            let node = &mut self.nodes[s as usize];
            let live = node.prev == IN_OVERFLOW;
            node.prev = UNQUEUED;
            live
        });
        self.base = overflow
            .iter()
            .map(|&s| self.nodes[s as usize].time)
            .fold(f64::INFINITY, f64::min);
        if !self.base.is_finite() {
            self.base = 0.0;
        }
        self.at = 0;
        for slot in overflow {
            self.push(slot);
        }
    }

    /// Re-buckets every pending time with a width chosen from their spread.
    fn rebuild(&mut self) {
        self.listed = 0;
        self.current.clear();
        self.overflow.clear();
        let mut finite: Vec<f64> = self
            .nodes
            .iter()
            .map(|n| n.time)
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
        let buckets = self.nodes.len().max(16);
        if self.heads.capacity() < buckets {
            self.heads = pages::with_capacity(buckets);
        }
        self.heads.clear();
        self.heads.resize(buckets, END);
        self.base = if earliest.is_finite() { earliest } else { 0.0 };
        self.inv_width = 1.0 / width;
        self.at = 0;
        for node in &mut self.nodes {
            node.prev = UNQUEUED;
        }
        self.dirty = false;
        for slot in 0..self.nodes.len() {
            if self.nodes[slot].time.is_finite() {
                self.push(slot as u32);
            }
        }
    }
}

impl Calendar for CalendarQueue {
    fn with_slots(len: usize) -> Self {
        Self {
            nodes: pages::filled(
                len,
                Node {
                    time: f64::INFINITY,
                    prev: UNQUEUED,
                    next: END,
                },
            ),
            listed: 0,
            heads: Vec::new(),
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
        if self.nodes[slot].time == time {
            return;
        }
        if self.dirty {
            self.nodes[slot].time = time;
            return;
        }
        self.unlink(slot as u32);
        self.nodes[slot].time = time;
        if time.is_finite() {
            self.push(slot as u32);
        }
    }

    fn first(&mut self) -> (usize, f64) {
        if self.dirty {
            self.rebuild();
        }
        loop {
            while let Some(&Reverse((k, slot))) = self.current.peek() {
                let node = self.nodes[slot as usize];
                if node.prev == IN_CURRENT && key(node.time) == k {
                    return (slot as usize, node.time);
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
        self.nodes[slot].time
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
        for node in &mut self.nodes {
            node.time -= dt;
        }
        self.dirty = true;
    }

    fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.nodes.capacity() * size_of::<Node>()
            + self.heads.capacity() * 4
            + self.current.capacity() * 16
            + self.overflow.capacity() * 4
    }
}

impl Default for CalendarQueue {
    fn default() -> Self {
        Self::with_slots(0)
    }
}
