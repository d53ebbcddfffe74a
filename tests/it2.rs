//! The integration tests' second crate (see `tests/it/main.rs`): the modules of `tests/it/`
//! from `movie` to `walls`, and `cluster` (it uses `resume`'s helpers), compiled beside the
//! first crate.

#[cfg(feature = "cli")]
#[path = "it/cluster.rs"]
mod cluster;
// The helpers both crates share; each uses a part of them.
#[allow(dead_code)]
#[path = "it/common/mod.rs"]
mod common;
#[path = "it/movie.rs"]
mod movie;
#[path = "it/no_panic.rs"]
mod no_panic;
#[path = "it/npy.rs"]
mod npy;
#[path = "it/plates.rs"]
mod plates;
#[path = "it/probe.rs"]
mod probe;
#[path = "it/reference.rs"]
mod reference;
#[cfg(feature = "cli")]
#[path = "it/resume.rs"]
mod resume;
#[path = "it/rough.rs"]
mod rough;
#[path = "it/rough_scenes.rs"]
mod rough_scenes;
#[path = "it/run_fuzz.rs"]
mod run_fuzz;
#[path = "it/scene.rs"]
mod scene;
#[cfg(feature = "cli")]
#[path = "it/snippets.rs"]
mod snippets;
#[path = "it/stability.rs"]
mod stability;
#[path = "it/stall.rs"]
mod stall;
#[cfg(feature = "cli")]
#[path = "it/sweep.rs"]
mod sweep;
#[path = "it/sweep_library.rs"]
mod sweep_library;
#[path = "it/trajectory.rs"]
mod trajectory;
#[path = "it/walls.rs"]
mod walls;
