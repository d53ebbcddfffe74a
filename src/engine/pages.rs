//! The engine's large arrays: on transparent huge pages where offered, and reordered in place.
//!
//! Each event reads a few cache lines at random places of arrays of tens or hundreds of
//! megabytes; with 4 KiB pages nearly every such read also misses the TLB and walks the page
//! tables. On Linux the engine advises the kernel (`madvise(MADV_HUGEPAGE)`) to back its large
//! arrays with 2 MiB pages, before they are first written, where the advice takes effect at
//! once. The system's switch decides: `/sys/kernel/mm/transparent_hugepage/enabled` set to
//! `madvise` (the usual default) or `always` honours it, `never` ignores it. Elsewhere the
//! arrays are plain vectors. Re-sorting particles by cell permutes the arrays in place, so
//! they keep their pages (a temporary copy of one array at a time is all it holds beside).

/// A vector of `len` copies of `value`, on huge pages if large.
pub(crate) fn filled<T: Clone>(len: usize, value: T) -> Vec<T> {
    let mut v = with_capacity(len);
    v.resize(len, value);
    v
}

/// The items of `items` in a vector, on huge pages if large.
pub(crate) fn collected<T>(items: impl ExactSizeIterator<Item = T>) -> Vec<T> {
    let mut v = with_capacity(items.len());
    v.extend(items);
    v
}

/// Moves `items` into a vector of their own on huge pages if large (for arrays made
/// elsewhere, such as those read from a checkpoint).
pub(crate) fn renew<T>(items: &mut Vec<T>) {
    *items = collected(std::mem::take(items).into_iter());
}

/// An empty vector with room for `len` items whose memory, if large, the kernel is asked to
/// back with huge pages (it is not written yet, so the advice applies from the first write).
pub(crate) fn with_capacity<T>(len: usize) -> Vec<T> {
    let v = Vec::<T>::with_capacity(len);
    advise(v.as_ptr().cast(), v.capacity() * std::mem::size_of::<T>());
    v
}

/// Reorders `items` in place so that item `k` is the one that was at `order[k]` (`order` a
/// permutation of the indices): gathered into a temporary copy, then copied back, so the
/// reads follow `order` and the writes run straight along (following the permutation's
/// cycles instead would chase one cache miss after another).
pub(crate) fn permute<T: Copy>(items: &mut [T], order: &[u32]) {
    let gathered: Vec<T> = order.iter().map(|&o| items[o as usize]).collect();
    items.copy_from_slice(&gathered);
}

/// Advises huge pages for the 2 MiB-aligned part of `bytes` bytes at `start` (part of one
/// allocation, so the advice touches no other memory; arrays under 2 MiB have none).
#[cfg(target_os = "linux")]
fn advise(start: *const u8, bytes: usize) {
    const HUGE: usize = 2 << 20;
    let first = (start as usize).next_multiple_of(HUGE);
    let end = (start as usize + bytes) / HUGE * HUGE;
    if end > first {
        // SAFETY: `first..end` lies inside one live allocation of ours; the advice changes
        // only how the kernel backs those pages, never their contents. An error (a kernel
        // without transparent huge pages) leaves them as they were: nothing to handle.
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
        }
    }
}

/// No advice outside Linux.
#[cfg(not(target_os = "linux"))]
fn advise(_start: *const u8, _bytes: usize) {}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::seq::SliceRandom;

    #[test]
    fn permuting_in_place_gathers_what_order_names() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for len in [0, 1, 2, 7, 1000] {
            let mut order: Vec<u32> = (0..len as u32).collect();
            order.shuffle(&mut rng);
            let before: Vec<u64> = (0..len as u64).map(|x| x * x + 1).collect();
            let mut items = before.clone();
            permute(&mut items, &order);
            let gathered: Vec<u64> = order.iter().map(|&o| before[o as usize]).collect();
            assert_eq!(items, gathered);
        }
    }

    #[test]
    fn large_and_small_vectors_hold_what_was_asked() {
        for len in [0, 1, 1000, 3 << 20] {
            let v = filled(len, 7u32);
            assert_eq!(v.len(), len);
            assert!(v.iter().all(|&x| x == 7));
            let w = collected((0..len).map(|x| 3 * x as u64));
            assert_eq!(w.len(), len);
            assert!(w.iter().enumerate().all(|(i, &x)| x == 3 * i as u64));
            let mut moved = w.clone();
            renew(&mut moved);
            assert_eq!(moved, w);
        }
    }
}
