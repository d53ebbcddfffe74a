//! Analysis of simulation output: the single-particle velocity distribution f1 (its form,
//! the maximum-likelihood and Goldhirsch–Tan estimators), power spectra of trajectories.

pub mod f1_form;
pub mod f1_likelihood;
pub mod f1_report;
pub mod goldhirsch_tan;
pub mod least_squares;
pub(crate) mod quadrature;
pub mod screen;
pub mod spectrum;
pub mod velocities;
