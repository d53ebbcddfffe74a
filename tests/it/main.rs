//! The integration tests, in two test crates that compile side by side (one crate took 44–54 s
//! to compile alone, on one core, after the library): this one, `it`, holds the modules from
//! `architecture` to `moments`; `tests/it2.rs` holds the rest (and `cluster`, which uses
//! `resume`'s helpers), from the same folder. Each
//! module is one file of tests (its own doc says what it checks).

mod architecture;
mod babic_theory;
mod chute;
mod collapse;
// The helpers both crates share; each uses a part of them.
#[allow(dead_code)]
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
