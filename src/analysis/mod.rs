//! Analysis of simulation output: the Goldhirsch–Tan fit of the velocity distribution.

pub mod goldhirsch_tan;
pub mod least_squares;
