//! The per-position averaging time (docs/METHOD.md sections 6 and 7): each of the P frame
//! positions averages the gyro over tau, the error of that average is the Allan
//! deviation at tau, and the station (P positions and P - 1 turns) must fit a time
//! budget. Eq. (4)'s differences turn the reading error into the sigmas of wx1 and wx2
//! and eq. (5) into the azimuth sigma; the tau that minimises it within the budget wins.

use crate::core::compass::sigma::{sigma_azimuth_eq5, sigma_wx_eq4};

/// The recommended averaging time and what it buys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recommendation {
    /// Averaging time per position, s.
    pub tau_s: f64,
    /// The longest tau the budget allows, `(budget - (P-1) turn) / P`, s.
    pub tau_max_s: f64,
    /// Error of one position's averaged reading (the deviation at tau), rad/s.
    pub sigma_reading_rps: f64,
    /// Predicted azimuth sigma of a point station at that tau (A = 0, toolface 45 deg:
    /// the toolface mean of eq. 5), rad.
    pub sigma_azimuth_rad: f64,
}

/// Chooses tau among the curve's points `(tau_s, dev_rps)` that fit the budget.
///
/// # Units
/// tau and times in s, deviations in rad/s, latitude in rad; None when no point fits the
/// budget or the latitude makes the earth rate's horizontal part vanish.
pub fn recommend(
    curve: &[(f64, f64)],
    budget_s: f64,
    positions: u32,
    turn_time_s: f64,
    latitude_rad: f64,
) -> Option<Recommendation> {
    let p = f64::from(positions.max(1));
    let tau_max_s = (budget_s - (p - 1.0) * turn_time_s) / p;
    let sigma_a = |dev: f64| {
        let (s1, s2) = sigma_wx_eq4(dev);
        sigma_azimuth_eq5(0.0, std::f64::consts::FRAC_PI_4, latitude_rad, s1, s2)
    };
    curve
        .iter()
        .filter(|(tau, dev)| *tau <= tau_max_s * (1.0 + 1e-9) && dev.is_finite())
        .map(|&(tau, dev)| (tau, dev, sigma_a(dev)))
        .filter(|(_, _, s)| s.is_finite())
        .min_by(|a, b| a.2.total_cmp(&b.2))
        .map(|(tau_s, dev, s)| Recommendation {
            tau_s,
            tau_max_s,
            sigma_reading_rps: dev,
            sigma_azimuth_rad: s,
        })
}
