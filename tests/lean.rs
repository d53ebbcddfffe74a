//! The tests of what the lean library (`default-features = false`) does differently, as a
//! test crate of their own, so that the lean build compiles only these (CI lints them): figures skipped
//! with a note (`no_panic`), the Goldhirsch–Tan bootstrap without a thread pool
//! (`goldhirsch_tan`), sweeps one task after another (`sweep_library`). The full suite, `it`,
//! runs them too. Run with `cargo test --release --no-default-features --test lean`.

#[path = "it/goldhirsch_tan.rs"]
mod goldhirsch_tan;
#[path = "it/no_panic.rs"]
mod no_panic;
#[path = "it/sweep_library.rs"]
mod sweep_library;
