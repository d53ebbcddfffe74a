//! Set-up work split over the machine's cores: contiguous chunks on std threads, results in order.

/// Items below which the work runs on the calling thread (spawning costs more than it saves).
const SERIAL_BELOW: usize = 50_000;

/// `f` applied to consecutive chunks of `items` (one per thread for large inputs, else one
/// chunk on the calling thread), the results in the chunks' order.
pub(crate) fn chunks<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&[T]) -> R + Sync,
) -> Vec<R> {
    if threads < 2 || items.len() < SERIAL_BELOW {
        return vec![f(items)];
    }
    let size = items.len().div_ceil(threads);
    std::thread::scope(|s| {
        let f = &f;
        let parts: Vec<_> = items
            .chunks(size)
            .map(|part| s.spawn(move || f(part)))
            .collect();
        parts
            .into_iter()
            .map(|p| p.join().expect("a set-up thread panicked"))
            .collect()
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn chunks_cover_the_items_in_order() {
        let items: Vec<u64> = (0..200_003).collect();
        let out: Vec<u64> = super::chunks(&items, 3, |part| part.iter().map(|&x| x * x).collect())
            .into_iter()
            .flat_map(|v: Vec<u64>| v)
            .collect();
        assert!(out.iter().enumerate().all(|(i, &y)| y == (i as u64).pow(2)));
        assert_eq!(super::chunks(&items[..3], 3, |part| part.len()), vec![3]);
        assert_eq!(super::chunks(&items, 1, |part| part.len()), vec![200_003]);
    }
}
