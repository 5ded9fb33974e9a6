//! Predicted sigmas of a station's answer (METHOD.md section 6).
//!
//! `propagate` linearises the method itself: every error source of the sensor
//! specification perturbs the station's inputs the way the physical error would (a gyro
//! reading, an accelerometer axis, a frame stop), the station is solved again with the
//! same formula, and the changes, scaled by each source's sigma, add in quadrature. This
//! gives each method its own honest sigma, with no formula to keep in step with the
//! solver. The paper's analytic forms (eqs. 8, 9 and the gyro-only sigmas) are
//! [`sigma_azimuth_eq5`] and [`sigma_azimuth_eq7`]; the tests check the two against each other.

use super::{closed, lsq, CompassOptions, Estimate, Formula, Method};
use crate::core::earth::{Site, EARTH_RATE_RPS};
use crate::core::frames::r3;
use crate::core::sample::PositionMean;
use crate::units::wrap_pi;

/// 1-sigma predictions for one station, SI.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sigmas {
    pub azimuth_rad: f64,
    pub inclination_rad: f64,
    pub heading_rad: f64,
    pub earth_rate_rps: f64,
    pub gravity_mps2: f64,
}

/// The outputs whose sensitivities are propagated.
fn outputs(e: &Estimate) -> [f64; 5] {
    [
        e.azimuth_rad,
        e.inclination_rad,
        e.heading_rad,
        e.earth_rate_rps,
        e.gravity_mps2,
    ]
}

/// Re-solves with the nominal answer's method and formula (no re-selection: a
/// perturbation must not switch formulas).
fn resolve(positions: &[PositionMean], site: &Site, opts: &CompassOptions, formula: Formula) -> Option<Estimate> {
    match opts.method {
        Method::Lsq => lsq::solve(positions, site, opts).ok(),
        Method::Paper => closed::solve(positions, site, opts, closed::Variant::Paper, Some(formula)).ok(),
        Method::Closed => closed::solve(positions, site, opts, closed::Variant::Corrected, Some(formula)).ok(),
    }
}

/// Averaging time of a position: its logged duration, else the options' default.
fn tau_of(p: &PositionMean, opts: &CompassOptions) -> f64 {
    p.duration_s.filter(|d| *d > 0.0).unwrap_or(opts.default_tau_s)
}

/// Propagates the specification's errors through the solver (see the module doc).
///
/// Sources: per position, the gyro's averaged noise (`SensorSpec::gyro_position_sigma_rps`
/// at the position's tau), the accelerometers' averaged noise on each axis, and the frame's
/// stopping error (the frame-angle sensor reads the true stop, so a method that uses it
/// is immune); per station, the accelerometers' bias and scale on each axis and the
/// residual g-sensitivity of the gyro. The gyro's constant bias and linear drift are
/// estimated by every method and do not enter (the paper's doubled correction makes its
/// wx2 carry `dw1 tau`, which enters through the drift term below).
pub(crate) fn propagate(positions: &[PositionMean], site: &Site, opts: &CompassOptions, nominal: &Estimate) -> Sigmas {
    let spec = &opts.spec;
    let mut var = [0.0f64; 5];
    let omega_f1 = nominal.g_from_f1.transpose() * site.earth_rate_enu_rps();
    let rel = super::relative_frame_angles(positions);
    let mut add = |perturb: &dyn Fn(&mut [PositionMean], f64), sigma: f64| {
        if sigma.is_nan() || sigma <= 0.0 {
            return;
        }
        let mut plus = positions.to_vec();
        perturb(&mut plus, sigma);
        let mut minus = positions.to_vec();
        perturb(&mut minus, -sigma);
        let (Some(ep), Some(em)) = (
            resolve(&plus, site, opts, nominal.formula),
            resolve(&minus, site, opts, nominal.formula),
        ) else {
            // One sigma of this source takes the formula out of its domain: unbounded.
            var = [f64::INFINITY; 5];
            return;
        };
        let (op, om) = (outputs(&ep), outputs(&em));
        for i in 0..5 {
            let mut d = op[i] - om[i];
            if i == 0 || i == 2 {
                d = wrap_pi(d);
            }
            // Central difference over +-sigma: the change one sigma of this source makes.
            var[i] += (d / 2.0).powi(2);
        }
    };

    for k in 0..positions.len() {
        let tau = tau_of(&positions[k], opts);
        add(
            &|ps: &mut [PositionMean], e| ps[k].gyro_rps += e,
            spec.gyro_position_sigma_rps(tau),
        );
        for axis in 0..3 {
            add(
                &|ps: &mut [PositionMean], e| ps[k].accel_mps2[axis] += e,
                spec.accel_position_sigma_mps2(tau),
            );
        }
        // The frame stops `e` past where it was meant to: the sensors see the attitude
        // turned by e about z, and the frame-angle sensor (if any) reads it.
        let d = rel[k];
        let axis = opts.gyro_axis;
        add(
            &|ps: &mut [PositionMean], e| {
                let omega_k = r3(d) * omega_f1;
                ps[k].gyro_rps += axis.dot(&(r3(e) * omega_k - omega_k));
                ps[k].accel_mps2 = r3(e) * ps[k].accel_mps2;
                if let Some(f) = ps[k].frame_rad.as_mut() {
                    *f += e;
                }
            },
            spec.frame_position_error_rad,
        );
    }
    for axis in 0..3 {
        add(
            &|ps: &mut [PositionMean], e| ps.iter_mut().for_each(|p| p.accel_mps2[axis] += e),
            spec.accel_bias_mps2,
        );
        add(
            &|ps: &mut [PositionMean], e| ps.iter_mut().for_each(|p| p.accel_mps2[axis] *= 1.0 + e),
            spec.accel_scale,
        );
        add(
            &|ps: &mut [PositionMean], e| ps.iter_mut().for_each(|p| p.gyro_rps += e * p.accel_mps2[axis]),
            spec.gyro_g_sensitivity_residual_rps_per_mps2,
        );
    }
    // A linear drift is removed exactly by the corrected forms and least squares; the
    // paper's form leaves `dw1 tau` in wx2 (section 9 item 2). Its size is set by the
    // specification's drift rate.
    if opts.method == Method::Paper {
        let t: Vec<f64> = positions.iter().map(|p| p.t_s).collect();
        add(
            &|ps: &mut [PositionMean], e| ps.iter_mut().zip(&t).for_each(|(p, tk)| p.gyro_rps += e * (tk - t[0])),
            spec.gyro_drift_rps_per_s,
        );
    }
    Sigmas {
        azimuth_rad: var[0].sqrt(),
        inclination_rad: var[1].sqrt(),
        heading_rad: var[2].sqrt(),
        earth_rate_rps: var[3].sqrt(),
        gravity_mps2: var[4].sqrt(),
    }
}

/// Eq. (5)'s azimuth sigma from gyro errors alone (METHOD.md section 6):
/// `sigma_A^2 = (cpsi^2 s1^2 + spsi^2 s2^2) / (Omega cphi cA)^2`, with `s1`, `s2` the
/// sigmas of wx1 and wx2 (equal in the paper: then `sigma_dw^2 / (Omega^2 cphi^2 cA^2)`).
///
/// # Units
/// Angles in rad, sigmas in rad/s; returns rad.
pub fn sigma_azimuth_eq5(azimuth_rad: f64, toolface_rad: f64, latitude_rad: f64, s1_rps: f64, s2_rps: f64) -> f64 {
    let (sp, cp) = toolface_rad.sin_cos();
    ((cp * s1_rps).powi(2) + (sp * s2_rps).powi(2)).sqrt()
        / (EARTH_RATE_RPS * latitude_rad.cos() * azimuth_rad.cos()).abs()
}

/// Eq. (9)'s gyro part, the azimuth sigma of eq. (7):
/// `dA = -dwx1 (cA ct cpsi + sA spsi)/(Omega cphi ct) + dwx2 (cA ct spsi - sA cpsi)/(Omega cphi ct)`;
/// with equal sigmas `sigma_dw^2 (sA^2 + cA^2 ct^2) / (Omega^2 cphi^2 ct^2)`.
///
/// # Units
/// Angles in rad, sigmas in rad/s; returns rad.
pub fn sigma_azimuth_eq7(
    azimuth_rad: f64,
    inclination_rad: f64,
    toolface_rad: f64,
    latitude_rad: f64,
    s1_rps: f64,
    s2_rps: f64,
) -> f64 {
    let (sa, ca) = azimuth_rad.sin_cos();
    let ct = inclination_rad.cos();
    let (sp, cp) = toolface_rad.sin_cos();
    let k = EARTH_RATE_RPS * latitude_rad.cos() * ct;
    let c1 = (ca * ct * cp + sa * sp) / k;
    let c2 = (ca * ct * sp - sa * cp) / k;
    ((c1 * s1_rps).powi(2) + (c2 * s2_rps).powi(2)).sqrt()
}

/// The sigmas of wx1 and wx2 from eq. (4) with independent readings of sigma `s`:
/// `wx1 = ((w01 + w02)/2 - w180)/2` gives `s sqrt(3/8)`; the corrected
/// `wx2 = (w90 - w270)/2 + (w02 - w01)/4` gives `s sqrt(5/8)`.
pub fn sigma_wx_eq4(s: f64) -> (f64, f64) {
    (s * (3.0f64 / 8.0).sqrt(), s * (5.0f64 / 8.0).sqrt())
}
