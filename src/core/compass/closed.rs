//! The closed forms of docs/METHOD.md section 4: eq. (4) for the earth-rate components,
//! eqs. (5)-(7) for the azimuth, eq. (13) for the heading of a vertical station.
//!
//! Both the paper's printed eq. (4) (twice the linear-drift correction in wx2, the form
//! its table was computed with, section 9 item 2) and the corrected one are here: they
//! differ in one factor.

use super::readings::mirror;
use super::{angles_of, gravity_in_f1, mean_gravity, sigma, CompassOptions, Estimate, Formula, NOMINAL_RAD};
use crate::core::earth::{Site, EARTH_RATE_RPS};
use crate::core::frames::{f_from_g, g_from_body_small_tilt, inclination_toolface};
use crate::core::sample::PositionMean;
use crate::units::wrap_2pi;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Variant {
    /// `wx2 = (w90 - w270)/2 + (w180 - w01 + 2 wx1)`, as the paper computed its table.
    Paper,
    /// `wx2 = (w90 - w270)/2 + (w180 - w01 + 2 wx1)/2`, what the model (3) implies.
    Corrected,
}

/// The earth-rate components and drift terms of eq. (4) from the five readings
/// `w = [w01, w90, w180, w270, w02]` (any rate unit). Returns `(wx1, wx2, dw1_tau)`,
/// `dw1_tau` the drift over one position step as the model (3) implies.
pub(crate) fn eq4(w: &[f64; 5], variant: Variant) -> (f64, f64, f64) {
    let wx1 = ((w[0] + w[4]) / 2.0 - w[2]) / 2.0;
    // w180 - w01 + 2 wx1 = 2 dw1 tau under the model (3).
    let two_dw1_tau = w[2] - w[0] + 2.0 * wx1;
    let correction = match variant {
        Variant::Paper => two_dw1_tau,
        Variant::Corrected => two_dw1_tau / 2.0,
    };
    ((wx1), (w[1] - w[3]) / 2.0 + correction, two_dw1_tau / 2.0)
}

/// Solves a station by the closed forms. `force` fixes the azimuth formula (used by the
/// sigma propagation, which must re-solve with the formula of the nominal answer);
/// without it the variant's own rule chooses.
pub(crate) fn solve(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    variant: Variant,
    force: Option<Formula>,
) -> Result<Estimate, String> {
    if positions.len() != 5 || positions.iter().enumerate().any(|(i, p)| p.position as usize != i + 1) {
        return Err(format!(
            "the closed forms need all five positions in order; this station has {} (use --method lsq)",
            positions.len()
        ));
    }
    let w = [
        positions[0].gyro_rps,
        positions[1].gyro_rps,
        positions[2].gyro_rps,
        positions[3].gyro_rps,
        positions[4].gyro_rps,
    ];
    let (wx1, wx2, dw1_tau) = eq4(&w, variant);
    // The closed forms assume the nominal 90-degree steps (that is what they are).
    let n = gravity_in_f1(positions, &NOMINAL_RAD);
    let g = n.norm();
    if g.is_nan() || g <= 0.0 {
        return Err("no gravity measured (accelerometers read zero)".into());
    }
    let (theta, psi) = inclination_toolface(&n);
    let (sphi, cphi) = site.latitude_rad.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let h = EARTH_RATE_RPS * cphi;
    // num = Omega cphi sA (eq. 5), den = Omega cphi ctheta cA (eq. 6 times its denominator).
    let num = -wx1 * cp + wx2 * sp;
    let den = wx1 * sp + wx2 * cp - EARTH_RATE_RPS * sphi * st;
    let a7 = wrap_2pi((num * ct.abs()).atan2(den * ct.signum()));
    // Eq. (5) has no solution when noise pushes |sin A| past 1 (A near +-90 deg, where
    // its sigma is unbounded): None, and the formula cannot be used there.
    let a5 = {
        let sa = num / h;
        let ca_sign = if den * ct >= 0.0 { 1.0 } else { -1.0 };
        // Rounding alone may take an exact +-1 a few ulps past it.
        (sa.abs() <= 1.0 + 1e-12).then(|| {
            let sa = sa.clamp(-1.0, 1.0);
            wrap_2pi(sa.atan2(ca_sign * (1.0 - sa * sa).sqrt()))
        })
    };
    // Eq. (13), small tilts: the vertical earth rate leaks into x and y through the tilt.
    let heading = wrap_2pi((wx1 * g - n.x * EARTH_RATE_RPS * sphi).atan2(wx2 * g - n.y * EARTH_RATE_RPS * sphi));

    let mut note = None;
    let formula = match force {
        Some(f) => f,
        None if theta < opts.vertical_rad => Formula::Eq13,
        None => match variant {
            // The paper's rule: (5) when |tan A| < 1/cos(theta); where (5) has no solution
            // (|sin A| > 1) the paper's other formula, (7), and the note says so.
            Variant::Paper => {
                if a7.tan().abs() * ct.abs() >= 1.0 {
                    Formula::Eq7
                } else if a5.is_some() {
                    Formula::Eq5
                } else {
                    note = Some(
                        "the paper's rule picks eq. (5), which has no solution here (|sin A| > 1): eq. (7) used instead"
                            .to_string(),
                    );
                    Formula::Eq7
                }
            }
            // The smaller predicted sigma (docs/METHOD.md section 9 item 4), where eq. (7) is
            // defined: atan2 needs a vector above the noise. Toward the horizontal both its
            // arguments, `num |ctheta|` and `den` (Omega cphi ctheta cA), sink into the gyro
            // noise, and atan2 then pins the azimuth at 0 or 180 deg with a perturbation
            // sensitivity of about zero, a small sigma for a wrong answer; eq. (5) keeps
            // sin A there.
            Variant::Corrected => {
                let (s1, s2) = sigma::sigma_wx_eq4(sigma::largest_position_sigma_rps(positions, opts));
                let eq7_defined = (num * ct.abs()).hypot(den) > opts.qc_sigmas * s1.hypot(s2);
                if !eq7_defined && a5.is_some() {
                    Formula::Eq5
                } else {
                    let sigma_of = |f: Formula| -> Result<f64, String> {
                        let e = solve(positions, site, opts, variant, Some(f))?;
                        let resolve = |p: &[PositionMean]| solve(p, site, opts, variant, Some(f)).ok();
                        Ok(sigma::propagate(positions, site, opts, &e, &resolve).azimuth_rad)
                    };
                    let s7 = sigma_of(Formula::Eq7)?;
                    let s5 = sigma_of(Formula::Eq5).unwrap_or(f64::INFINITY);
                    if s5 < s7 {
                        Formula::Eq5
                    } else {
                        Formula::Eq7
                    }
                }
            }
        },
    };
    let g_from_f1 = match formula {
        Formula::Eq13 => {
            // Tilts from the accelerometers at the heading found (docs/METHOD.md section 4).
            let (sh, ch) = heading.sin_cos();
            let mu = ((n.x * sh + n.y * ch) / g).clamp(-1.0, 1.0).asin();
            let nu = ((-n.x * ch + n.y * sh) / (g * mu.cos())).clamp(-1.0, 1.0).asin();
            g_from_body_small_tilt(mu, nu, heading)
        }
        Formula::Eq5 => match a5 {
            Some(a5) => f_from_g(a5, theta, psi).transpose(),
            None => return Err("eq. (5) has no solution here: |sin A| > 1 (azimuth near +-90 deg)".into()),
        },
        _ => f_from_g(a7, theta, psi).transpose(),
    };
    // The attitude gives back the formula's azimuth (or, for eq. 13, the heading) exactly.
    let (inclination, azimuth, heading) = angles_of(&g_from_f1);
    let dt = positions[4].t_s - positions[0].t_s;
    let alternative = match formula {
        Formula::Eq13 => g_from_f1,
        _ => mirror(inclination, azimuth, wrap_2pi(psi)),
    };
    Ok(Estimate {
        g_from_f1,
        inclination_rad: inclination,
        azimuth_rad: azimuth,
        heading_rad: heading,
        toolface_rad: wrap_2pi(psi),
        wx1_rps: wx1,
        wx2_rps: wx2,
        // Model (3): w01 = wx1 + dw0 + dw1 tau, so the bias at position 1 is w01 - wx1.
        bias_rps: w[0] - wx1,
        drift_rps_per_s: if dt > 0.0 { 4.0 * dw1_tau / dt } else { 0.0 },
        earth_rate_rps: horizontal_rate(num, den, ct),
        gravity_mps2: mean_gravity(positions),
        formula,
        alternative,
        note,
        profile_sigma_rad: f64::NAN,
    })
}

/// The measured horizontal earth rate `Omega cphi`: the magnitude of (5) and (6) together,
/// `hypot(Omega cphi sA, Omega cphi cA)`. Dividing (6) by cos(theta) makes it ill-conditioned
/// toward the horizontal, where one gyro in the cross-section cannot see the horizontal
/// rate along the hole; the propagated sigma grows accordingly.
fn horizontal_rate(num: f64, den: f64, ct: f64) -> f64 {
    let ct = if ct.abs() < 1e-9 { 1e-9f64.copysign(ct) } else { ct };
    num.hypot(den / ct)
}
