//! Analysis of simulation output: the Goldhirsch–Tan fit of the velocity distribution,
//! power spectra of trajectories.

pub mod goldhirsch_tan;
pub mod least_squares;
pub mod spectrum;
