//! Error budgets: what a survey's numbers are worth.
//!
//! - [`model`]: the error-model file form of the ISCWSA / SPE 90408 framework (terms with
//!   magnitudes, propagation modes and weighting formulas), as data.
//! - [`expr`]: the weighting formulas (`Sin(AzT) / (EarthRate * Cos(Latitude))`) parsed
//!   once and evaluated per station.
//! - [`ipm`]: the propagation of every term along the well into north/east/vertical
//!   covariances, ellipses and sigmas (SPE 67616 / SPE 90408).
//! - [`station`]: the per-station azimuth and inclination sigmas of this probe split by
//!   error source (docs/METHOD.md section 6), and the sweeps over inclination, azimuth, latitude.
//! - [`probe_model`]: the error model of this probe (single-axis carousel gyro, five
//!   positions; point and continuous) derived from a sensor specification.
//! - [`monte_carlo`]: the statistics of simulated surveys against truth (bands, spreads).

pub mod expr;
pub mod ipm;
pub mod model;
pub mod monte_carlo;
pub mod probe_continuous;
pub mod probe_model;
pub mod station;
