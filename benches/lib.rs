//! Nothing here: the benchmarks are `kernels.rs` (`cargo bench -p granular-edmd-benches`).
