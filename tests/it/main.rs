//! The integration tests, one test crate: each module is one file of tests (its own doc says what it checks), and they link the library once.

mod architecture;
mod babic_theory;
mod chute;
#[cfg(feature = "cli")]
mod cluster;
mod collapse;
mod common;
mod cooling;
mod corpus;
mod couette;
mod elastic_gas;
mod f1_likelihood;
mod fit_screen;
mod fuzz;
mod goldhirsch_tan;
mod gravity;
#[cfg(feature = "cli")]
mod interrupt;
mod lees_edwards;
mod manual;
mod measurement;
mod moments;
mod movie;
mod no_panic;
mod npy;
mod plates;
mod probe;
mod reference;
#[cfg(feature = "cli")]
mod resume;
mod rough;
mod rough_scenes;
mod run_fuzz;
mod scene;
#[cfg(feature = "cli")]
mod snippets;
mod stability;
mod stall;
#[cfg(feature = "cli")]
mod sweep;
mod sweep_library;
mod trajectory;
mod walls;
