//! This probe's error model in the ISCWSA / SPE 90408 form ([`super::model::ModelSpec`]):
//! point mode, one single-axis gyro on a carousel frame read at five positions, solved by
//! least squares (`--method lsq`, the default), with magnitudes from a sensor specification.
//!
//! The derivation is in docs/BUDGET.md; in short:
//!
//! - **What the carousel cancels.** Turning the frame through 0, 90, 180, 270 and back to 0
//!   deg and averaging the accelerometers over the four directions removes the x and y
//!   accelerometer biases, the anisotropic half of the x/y scale errors, every tilt element
//!   of the triad's misalignment, and (the gyro's constant reading being fitted as bias) the
//!   gyro axis' tilt toward z and the z g-sensitivity. Least squares fits the bias and a
//!   linear drift and reads the frame angles from the frame-angle sensor: bias, drift and
//!   frame stopping errors leave nothing. None of these has a term.
//! - **What is left** acts through three channels: an inclination error `dtheta`, a
//!   toolface error `dpsi` of the accelerometers relative to the gyro, and a false rate
//!   vector in the cross-section (gyro noise, g-sensitivity). Least squares fits the heading
//!   with the horizontal earth rate's magnitude known; its normal equations in the frame of
//!   position 1, after the bias and drift are projected out, have the information matrix
//!   `W` with eigenvalues `l1 > l2` (2.80 and 1.60 for equally spaced positions). Then
//!   (`e0 = (cA, sA ctheta)`, `R^2 = 1 - sA^2 stheta^2`, `wz/h = tan(phi) ctheta - stheta cA`):
//!   - gyro noise `s` per position: `sigma_A^2 = s^2 / (h^2 R^2 sqrt(l1 l2))` averaged over
//!     toolface, `h = Omega cos(phi)`: the `GRN` term, Random, `s_eff = s (l1 l2)^(-1/4)`;
//!   - a false rate `f0`: `dA = -(e0 . f0) / (h R^2) + c (e0 x f0) / (h R^2) g(beta)`;
//!   - `dtheta`: `dA = sA ctheta (wz/h) / R^2 dtheta + c cA (wz/h) / R^2 g(beta) dtheta`;
//!   - `dpsi`: `dA = (tan(phi) stheta cA + ctheta) / R^2 dpsi + c sA stheta (wz/h) / R^2 g(beta) dpsi`,
//!
//!   with `g(beta)` a zero-mean function of the toolface of RMS 1 and
//!   `c = sqrt((l1 + l2) / (2 sqrt(l1 l2)) - 1)` (`tf_spread`, 0.19).
//! - **The honest mode.** The housing toolface is random at every station, so an error that
//!   is constant over the survey (a bias, a misalignment) moves the azimuth by its
//!   toolface-mean part at every station alike (Systematic) plus a part that changes sign
//!   with the toolface and is independent between stations (Random). Each such source is two
//!   terms: `NAME` (Systematic, the mean weights) and `NAME-TF` (Random, the toolface part).
//! - **Depth**: the wireline terms DRE, DSR, DSC, DST with the SPE 90408 magnitudes
//!   ([`DEPTH_TERMS`]; a simulation with exact depths drops them: [`without_depth_terms`]).
//!
//! Weighting formulas use the model-file language (`Inc`, `AzT`, `Latitude` in rad,
//! `EarthRate` in deg/hr for the gyro terms, `Gfield` in m/s2, `MD`, `TVD`, and the
//! `parameters` by name).

use super::model::{ModelSpec, Propagation, TermSpec};
use crate::core::budget::station::position_times_s;
use crate::core::sensor::{Acquisition, SensorSpec};
use crate::units::{rps_to_dph, STANDARD_GRAVITY_MPS2};
use std::collections::BTreeMap;

/// The wireline depth terms of SPE 90408 (the same in every example model): they describe
/// the cable, not the probe. A simulation with exact depths drops them.
pub const DEPTH_TERMS: [&str; 4] = ["DRE", "DSR", "DSC", "DST"];

/// The weighting in the frame-position pattern of the five readings (x and y of the gyro axis
/// at 0, 90, 180, 270, 0 deg) left after least squares projects out the bias and the linear
/// drift at the positions' times: its two eigenvalues, larger first (dimensionless, per
/// reading of unit variance).
pub fn lsq_information(acq: &Acquisition) -> (f64, f64) {
    let (rp, rq) = lsq_pattern(acq);
    let (a, b, c) = (dot5(&rp, &rp), dot5(&rq, &rq), dot5(&rp, &rq));
    let mid = 0.5 * (a + b);
    let half = (0.25 * (a - b).powi(2) + c * c).sqrt();
    (mid + half, mid - half)
}

/// The x and y of the gyro axis at the five positions (0, 90, 180, 270, 0 deg).
const AXIS_X: [f64; 5] = [1.0, 0.0, -1.0, 0.0, 1.0];
const AXIS_Y: [f64; 5] = [0.0, 1.0, 0.0, -1.0, 0.0];

/// The weights of the five positions in the accelerometers' mean (the four directions
/// equally: `core::compass`'s `gravity_in_f1`).
const ACCEL_WEIGHTS: [f64; 5] = [0.125, 0.25, 0.25, 0.25, 0.125];

fn dot5(a: &[f64; 5], b: &[f64; 5]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The gyro axis' x and y at the five positions after regression on the bias and the
/// linear drift at the positions' times (what least squares keeps of them).
fn lsq_pattern(acq: &Acquisition) -> ([f64; 5], [f64; 5]) {
    let t = position_times_s(acq);
    let n = t.len() as f64;
    let tm = t.iter().sum::<f64>() / n;
    let stt: f64 = t.iter().map(|x| (x - tm).powi(2)).sum();
    let resid = |y: &[f64; 5]| -> [f64; 5] {
        let ym = y.iter().sum::<f64>() / n;
        let slope = if stt > 0.0 {
            y.iter().zip(&t).map(|(yi, ti)| (yi - ym) * (ti - tm)).sum::<f64>() / stt
        } else {
            0.0
        };
        std::array::from_fn(|k| y[k] - ym - slope * (t[k] - tm))
    };
    (resid(&AXIS_X), resid(&AXIS_Y))
}

/// The frame-angle reading error's weighting in the five-position pattern (docs/BUDGET.md
/// section 5): `(F0, Fc, Fs)` with `F(gamma) = F0 + Fc cos(2 gamma) + Fs sin(2 gamma)` the
/// toolface mean of `|g - w sum(g)|^2`, where `g_k = (j . r_k) (v . s_k) / (j' W j)` is
/// reading `k`'s effect on the heading per unit error (`j`: the unit direction in which a
/// heading change moves the cross-section earth rate, `v` the unit rate turned a right
/// angle, `gamma` the angle from `j` to `v`, `r_k` the regressed axis, `s_k` the axis,
/// `w` the accelerometer weights). A reading error common to all five stops is a toolface
/// and moves nothing, hence `g - w sum(g)`. The mean is over 720 toolfaces: the integrand
/// is a smooth periodic function, so the sum is exact to rounding.
pub fn frame_reading_moments(acq: &Acquisition) -> (f64, f64, f64) {
    const N: usize = 720;
    let (rp, rq) = lsq_pattern(acq);
    let (a, b, c) = (dot5(&rp, &rp), dot5(&rq, &rq), dot5(&rp, &rq));
    let f = |gamma: f64| {
        let mut sum = 0.0;
        for i in 0..N {
            let psi = std::f64::consts::TAU * i as f64 / N as f64;
            let (j0, j1) = (psi.cos(), psi.sin());
            let (v0, v1) = ((psi + gamma).cos(), (psi + gamma).sin());
            let den = a * j0 * j0 + 2.0 * c * j0 * j1 + b * j1 * j1;
            let g: [f64; 5] =
                std::array::from_fn(|k| (rp[k] * j0 + rq[k] * j1) * (AXIS_X[k] * v0 + AXIS_Y[k] * v1) / den);
            let total: f64 = g.iter().sum();
            sum += (0..5).map(|k| (g[k] - ACCEL_WEIGHTS[k] * total).powi(2)).sum::<f64>();
        }
        sum / N as f64
    };
    let (f0, f90, f45) = (f(0.0), f(std::f64::consts::FRAC_PI_2), f(std::f64::consts::FRAC_PI_4));
    let mean = 0.5 * (f0 + f90);
    (mean, 0.5 * (f0 - f90), f45 - mean)
}

/// `c` of the module doc: the RMS of the toolface-varying part of a least-squares
/// sensitivity relative to its cross-product term.
pub fn tf_spread(acq: &Acquisition) -> f64 {
    let (l1, l2) = lsq_information(acq);
    ((l1 + l2) / (2.0 * (l1 * l2).sqrt()) - 1.0).max(0.0).sqrt()
}

/// The sigma of one earth-rate component that least squares effectively estimates from
/// five readings of sigma `s`: `s (l1 l2)^(-1/4)` (0.687 s for equal spacing; eq. (4)'s
/// closed form gives `s sqrt(3/8)` and `s sqrt(5/8)`).
pub fn lsq_wx_sigma(s: f64, acq: &Acquisition) -> f64 {
    let (l1, l2) = lsq_information(acq);
    s * (l1 * l2).powf(-0.25)
}

// Pieces of the weighting formulas (module doc).
const R2: &str = "(1 - Sin(AzT) ^ 2 * Sin(Inc) ^ 2)";
const WZ: &str = "(Tan(Latitude) * Cos(Inc) - Sin(Inc) * Cos(AzT))";
const H: &str = "(EarthRate * Cos(Latitude))";
/// `|w_cs|^2 / Omega^2`: the earth rate's part across the probe axis, squared, relative to
/// the whole (NED, the axis `(stheta cA, stheta sA, ctheta)`, the rate `Omega (cphi, 0, -sphi)`).
const WCS2: &str = "(1 - (Sin(Inc) * Cos(AzT) * Cos(Latitude) - Cos(Inc) * Sin(Latitude)) ^ 2)";
/// `J . w / (h Omega)` up to sign: `J` the change of the cross-section earth rate with the
/// azimuth (magnitude `h R`), `w` the cross-section rate; `S^2 + K^2 = |w_cs|^2 R^2 / Omega^2`.
const S: &str = "(Sin(Inc) * Sin(AzT) * (Sin(Inc) * Cos(AzT) * Cos(Latitude) - Cos(Inc) * Sin(Latitude)))";
/// `J x w / (h Omega)` (along the probe axis) up to sign.
const K: &str = "(Cos(Latitude) * Cos(Inc) + Sin(Latitude) * Sin(Inc) * Cos(AzT))";

/// Toolface-mean sensitivity of the azimuth to `dtheta`.
fn theta_mean() -> String {
    format!("Sin(AzT) * Cos(Inc) * {WZ} / {R2}")
}

/// RMS of the toolface-varying sensitivity of the azimuth to `dtheta`.
fn theta_tf() -> String {
    format!("tf_spread * Cos(AzT) * {WZ} / {R2}")
}

/// Toolface-mean sensitivity of the azimuth to `dpsi`.
fn psi_mean() -> String {
    format!("(Tan(Latitude) * Sin(Inc) * Cos(AzT) + Cos(Inc)) / {R2}")
}

/// RMS of the toolface-varying sensitivity of the azimuth to `dpsi`.
fn psi_tf() -> String {
    format!("tf_spread * Sin(AzT) * Sin(Inc) * {WZ} / {R2}")
}

/// An azimuth-and-inclination term, no depth effect.
fn angles(name: &str, value: f64, units: &str, mode: Propagation, inc: &str, azi: &str) -> TermSpec {
    TermSpec::new(name, value, units, mode, "0", inc, azi)
}

/// This probe in point mode, least squares, in the SPE 90408 model-file form, magnitudes
/// from `spec` at the averaging time `acq.tau_s` (module doc; docs/BUDGET.md).
///
/// # Units
/// Term values in the units they name: `deg/hr` (gyro; the g-sensitivity terms per g),
/// `m/s2` (accelerometer bias and noise), `-` (scale), `deg` (misalignment), `m`, `1/m`.
pub fn point_model(spec: &SensorSpec, acq: &Acquisition) -> ModelSpec {
    use Propagation::{Random, Systematic};
    let (l1, l2) = lsq_information(acq);
    let frd = frame_reading_moments(acq);
    let s_dph = rps_to_dph(spec.gyro_position_sigma_rps(acq.tau_s));
    // The accelerometers of the five positions are averaged with weights 1/2, 1, 1, 1, 1/2
    // (the four directions count equally): each axis' noise becomes sqrt(3.5)/4 of one
    // position's.
    let accel_noise = spec.accel_position_sigma_mps2(acq.tau_s) * (3.5f64).sqrt() / 4.0;
    let mis_deg = |x: f64| x.to_degrees();
    // The rate error of a g-sensitivity k (rad/s per m/s^2) at 1 g, deg/hr.
    let gs_dph = rps_to_dph(spec.gyro_g_sensitivity_residual_rps_per_mps2) * STANDARD_GRAVITY_MPS2;
    let g_ratio = format!("Gfield / {STANDARD_GRAVITY_MPS2}");
    let (tm, ttf, pm, ptf) = (theta_mean(), theta_tf(), psi_mean(), psi_tf());
    let terms = vec![
        angles(
            "GRN",
            lsq_wx_sigma(s_dph, acq),
            "deg/hr",
            Random,
            "0",
            &format!("1 / ({H} * Sqr{R2})"),
        ),
        angles(
            "AZ-B",
            spec.accel_bias_mps2,
            "m/s2",
            Systematic,
            "-Sin(Inc) / Gfield",
            &format!("-Sin(Inc) * {tm} / Gfield"),
        ),
        angles(
            "AZ-B-TF",
            spec.accel_bias_mps2,
            "m/s2",
            Random,
            "0",
            &format!("Sin(Inc) * {ttf} / Gfield"),
        ),
        angles(
            "AXYZ-SF",
            spec.accel_scale,
            "-",
            Systematic,
            "Sqr(1.5) * Sin(Inc) * Cos(Inc)",
            &format!("Sqr(1.5) * Sin(Inc) * Cos(Inc) * {tm}"),
        ),
        angles(
            "AXYZ-SF-TF",
            spec.accel_scale,
            "-",
            Random,
            "0",
            &format!("Sqr(1.5) * Sin(Inc) * Cos(Inc) * {ttf}"),
        ),
        angles(
            "ARN-I",
            accel_noise,
            "m/s2",
            Random,
            "1 / Gfield",
            &format!("{tm} / Gfield"),
        ),
        angles("ARN-I-TF", accel_noise, "m/s2", Random, "0", &format!("{ttf} / Gfield")),
        // dpsi = dn / (g sin(theta)): at the vertical the limit of `wA l` is a tilt of dn / g
        // across the azimuth (the psi sensitivity is 1 there).
        TermSpec {
            north_singularity: Some("-Sin(AzT) / Gfield".into()),
            east_singularity: Some("Cos(AzT) / Gfield".into()),
            ..angles(
                "ARN-T",
                accel_noise,
                "m/s2",
                Random,
                "0",
                &format!("Sqr(({pm}) ^ 2 + ({ptf}) ^ 2) / (Gfield * Sin(Inc))"),
            )
        },
        // A gyro scale error e reads e times the true cross-section rate: the false rate
        // f0 = e w, with e0 . w = h sA stheta (wz/h) and e0 x w = h (tan(phi) stheta cA +
        // ctheta) (module doc's false-rate channel).
        angles(
            "GSF",
            spec.gyro_scale,
            "-",
            Systematic,
            "0",
            &format!("-Sin(AzT) * Sin(Inc) * {WZ} / {R2}"),
        ),
        angles(
            "GSF-TF",
            spec.gyro_scale,
            "-",
            Random,
            "0",
            &format!("tf_spread * {pm}"),
        ),
        angles(
            "GMIS-Y",
            mis_deg(spec.gyro_misalignment_rad),
            "deg",
            Systematic,
            "0",
            &format!("-{pm}"),
        ),
        angles(
            "GMIS-Y-TF",
            mis_deg(spec.gyro_misalignment_rad),
            "deg",
            Random,
            "0",
            &ptf,
        ),
        angles(
            "AMIS-Z",
            mis_deg(spec.accel_misalignment_rad),
            "deg",
            Systematic,
            "0",
            &format!("-Sqr(0.5) * {pm}"),
        ),
        angles(
            "AMIS-Z-TF",
            mis_deg(spec.accel_misalignment_rad),
            "deg",
            Random,
            "0",
            &format!("Sqr(0.5) * {ptf}"),
        ),
        angles(
            "GGS-X",
            gs_dph,
            "deg/hr",
            Systematic,
            "0",
            &format!("-{g_ratio} * Sin(Inc) * Sin(AzT) * Cos(Inc) / ({H} * {R2})"),
        ),
        angles(
            "GGS-X-TF",
            gs_dph,
            "deg/hr",
            Random,
            "0",
            &format!("tf_spread * {g_ratio} * Sin(Inc) * Cos(AzT) / ({H} * {R2})"),
        ),
        angles(
            "GGS-Y",
            gs_dph,
            "deg/hr",
            Systematic,
            "0",
            &format!("-{g_ratio} * Sin(Inc) * Cos(AzT) / ({H} * {R2})"),
        ),
        angles(
            "GGS-Y-TF",
            gs_dph,
            "deg/hr",
            Random,
            "0",
            &format!("tf_spread * {g_ratio} * Sin(Inc) * Sin(AzT) * Cos(Inc) / ({H} * {R2})"),
        ),
        // The frame-angle sensor's reading error of each stop, independent per position
        // (docs/BUDGET.md section 5): it acts through the gyro as a false rate of `e` times
        // the cross-section earth rate at right angles to the gyro axis, less its
        // accelerometer-weighted mean (a common error is a toolface), with the weights of
        // [`frame_reading_moments`].
        angles(
            "FRD",
            mis_deg(spec.frame_angle_reading_error_rad),
            "deg",
            Random,
            "0",
            &format!(
                "Sqr(frd_mean * {WCS2} * {R2} + frd_cos * ({K} ^ 2 - {S} ^ 2) + 2 * frd_sin * {S} * {K}) / (Cos(Latitude) * {R2})"
            ),
        ),
        TermSpec::new("DRE", 0.5, "m", Random, "1", "0", "0"),
        TermSpec::new("DSR", 0.5, "m", Systematic, "1", "0", "0"),
        TermSpec::new("DSC", 0.001, "-", Propagation::Well, "MD", "0", "0"),
        TermSpec::new("DST", 5.0e-7, "1/m", Propagation::Global, "TVD * MD", "0", "0"),
    ];
    let mut metadata = BTreeMap::new();
    let mut meta = |k: &str, v: serde_json::Value| metadata.insert(k.to_string(), v);
    meta("short_name", "GYROSURVEY-POINT-LSQ".into());
    meta(
        "long_name",
        "Single-axis carousel gyro, five positions, least squares (gyrosurvey point mode)".into(),
    );
    meta(
        "source",
        "gyrosurvey core::budget::probe_model::point_model from the sensor specification (docs/BUDGET.md)".into(),
    );
    meta("tool_type", "Gyroscopic".into());
    meta("method", "lsq".into());
    meta("depth_terms", serde_json::json!(DEPTH_TERMS));
    meta(
        "notes",
        serde_json::json!([
            "NAME-TF terms: the toolface-varying part of an error constant over the survey (random housing toolface at every station): Random",
            "no terms: x/y accelerometer bias, triad tilt misalignment, gyro tilt toward z, z g-sensitivity (cancelled by the carousel); gyro bias and linear drift (fitted); frame stopping error (read by the frame-angle sensor)",
            "FRD: the frame-angle sensor's reading error of each stop (frd_* parameters: its weighting in the five-position pattern)",
            "GRN value: the per-position gyro sigma at tau times (l1 l2)^(-1/4), the least-squares information of the five positions",
            "GGS values: the residual g-sensitivity's rate error at 1 g",
        ]),
    );
    let parameters = BTreeMap::from([
        ("inc_min".to_string(), 0.0),
        ("inc_max".to_string(), 180.0),
        ("tf_spread".to_string(), tf_spread(acq)),
        ("lsq_information_major".to_string(), l1),
        ("lsq_information_minor".to_string(), l2),
        ("tau_s".to_string(), acq.tau_s),
        ("frd_mean".to_string(), frd.0),
        ("frd_cos".to_string(), frd.1),
        ("frd_sin".to_string(), frd.2),
    ]);
    ModelSpec {
        metadata,
        parameters,
        terms,
    }
}

/// `model` without its depth terms ([`DEPTH_TERMS`]).
pub fn without_depth_terms(model: &ModelSpec) -> ModelSpec {
    ModelSpec {
        terms: model
            .terms
            .iter()
            .filter(|t| !DEPTH_TERMS.contains(&t.name.as_str()))
            .cloned()
            .collect(),
        ..model.clone()
    }
}

#[cfg(test)]
mod tests {
    //! The model's weighting formulas against the least-squares solver itself: every
    //! physical error is applied to the readings of an error-free station at 72 toolfaces,
    //! the station re-solved, and the toolface mean and the RMS about it of the changes
    //! compared with the Systematic and the `-TF` (Random) terms.
    use super::*;
    use crate::core::budget::expr::{Expr, Operand, N_SLOTS};
    use crate::core::budget::station::nominal_positions;
    use crate::core::compass::{estimate, CompassOptions};
    use crate::core::earth::{Site, EARTH_RATE_RPS};
    use crate::core::frames::r3;
    use crate::core::sample::PositionMean;
    use crate::units::wrap_pi;
    use nalgebra::Vector3;
    use std::f64::consts::TAU;

    const N_TF: usize = 72;

    /// Applies one physical error of size `e` to a station's readings (`omega_f1`: the
    /// earth rate in the frame of position 1).
    type Perturb<'a> = dyn Fn(&mut [PositionMean], f64, &Vector3<f64>) + 'a;

    /// A term's formula at (inc, az, lat), with `EarthRate` in rad/s: a gyro term's weight
    /// is then per rad/s.
    fn eval(model: &ModelSpec, formula: &str, inc: f64, az: f64, site: &Site) -> f64 {
        let mut resolve = |name: &str| -> Option<Operand> {
            let v = match name {
                "Inc" => inc,
                "AzT" => az,
                "Latitude" => site.latitude_rad,
                "EarthRate" => EARTH_RATE_RPS,
                "Gfield" => site.gravity_mps2,
                other => *model.parameters.get(other)?,
            };
            Some(Operand::Const(v))
        };
        let e = Expr::compile(formula, &mut resolve).unwrap_or_else(|e| panic!("{formula}: {e:?}"));
        e.eval(&[0.0; N_SLOTS])
    }

    fn term<'a>(model: &'a ModelSpec, name: &str) -> &'a TermSpec {
        model.terms.iter().find(|t| t.name == name).unwrap()
    }

    /// (dA, dInc) of the lsq answer when `perturb` with size `e` is applied, by central
    /// differences, at every toolface.
    fn changes(inc: f64, az: f64, site: &Site, e: f64, perturb: &Perturb<'_>) -> Vec<(f64, f64)> {
        let acq = Acquisition::default();
        let opts = CompassOptions::default();
        (0..N_TF)
            .map(|j| {
                let tf = TAU * j as f64 / N_TF as f64;
                let base = nominal_positions(az, inc, tf, site, &acq);
                let omega_f1 = crate::core::frames::f_from_g(az, inc, tf) * site.earth_rate_enu_rps();
                let solve = |sign: f64| {
                    let mut ps = base.clone();
                    perturb(&mut ps, sign * e, &omega_f1);
                    let est = estimate(&ps, site, &opts).unwrap();
                    (est.azimuth_rad, est.inclination_rad)
                };
                let (p, m) = (solve(1.0), solve(-1.0));
                (wrap_pi(p.0 - m.0) / (2.0 * e), (p.1 - m.1) / (2.0 * e))
            })
            .collect()
    }

    /// Toolface mean and RMS about the mean.
    fn mean_rms(x: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
        let n = x.clone().count() as f64;
        let m = x.clone().sum::<f64>() / n;
        (m, (x.map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt())
    }

    /// The grid of attitudes and latitudes the formulas are checked on.
    fn grid() -> Vec<(f64, f64, Site)> {
        let mut g = Vec::new();
        for lat in [0.0, 35.0, 61.2, 78.0] {
            for inc in [3.0, 20.0, 45.0, 70.0, 88.0] {
                for az in [10.0, 75.0, 140.0, 200.0, 300.0] {
                    g.push((
                        f64::to_radians(inc),
                        f64::to_radians(az),
                        Site::at_latitude(f64::to_radians(lat)),
                    ));
                }
            }
        }
        g
    }

    fn close(what: &str, got: f64, want: f64, scale: f64) {
        assert!(
            (got - want).abs() <= 1e-4 * scale + 1e-12,
            "{what}: model {want:.6e}, solver {got:.6e} (scale {scale:.3e})"
        );
    }

    /// Checks a Systematic/`-TF` pair against the solver's changes per unit error
    /// (`unit`: the model value's size in the solver's units, e.g. 1 rad for `deg`).
    fn check_pair(model: &ModelSpec, name: &str, factor: f64, e: f64, perturb: &Perturb<'_>) {
        let sys = term(model, name);
        let tf = term(model, &format!("{name}-TF"));
        assert_eq!(sys.propagation_mode, Propagation::Systematic);
        assert_eq!(tf.propagation_mode, Propagation::Random);
        for (inc, az, site) in grid() {
            let d = changes(inc, az, &site, e, perturb);
            let (ma, ra) = mean_rms(d.iter().map(|x| x.0 / factor));
            let (mi, ri) = mean_rms(d.iter().map(|x| x.1 / factor));
            let at = format!(
                "{name} inc {:.0} az {:.0} lat {:.0}",
                inc.to_degrees(),
                az.to_degrees(),
                site.latitude_rad.to_degrees()
            );
            let scale = ma.abs().max(ra).max(mi.abs()) + 1e-300;
            close(
                &format!("{at} azimuth mean"),
                ma,
                eval(model, &sys.azimuth_formula, inc, az, &site),
                scale,
            );
            close(
                &format!("{at} inclination mean"),
                mi,
                eval(model, &sys.inclination_formula, inc, az, &site),
                scale,
            );
            close(
                &format!("{at} azimuth toolface part"),
                ra,
                eval(model, &tf.azimuth_formula, inc, az, &site).abs(),
                scale,
            );
            assert!(
                ri <= 1e-6 * scale,
                "{at}: the inclination does not depend on the toolface ({ri})"
            );
        }
    }

    fn model() -> ModelSpec {
        point_model(&SensorSpec::default(), &Acquisition::default())
    }

    #[test]
    fn z_accelerometer_bias_terms_match_the_solver() {
        check_pair(&model(), "AZ-B", 1.0, 1e-4, &|ps, e, _| {
            ps.iter_mut().for_each(|p| p.accel_mps2.z += e)
        });
    }

    #[test]
    fn scale_terms_match_the_solver_axis_by_axis() {
        // The term is S = (sx + sy)/2 - sz of sigma sqrt(1.5) sigma_s: sz enters with
        // -1/sqrt(1.5) of it, sx and sy with 1/(2 sqrt(1.5)) each.
        let m = model();
        let k = 1.5f64.sqrt();
        check_pair(&m, "AXYZ-SF", -1.0 / k, 1e-4, &|ps, e, _| {
            ps.iter_mut().for_each(|p| p.accel_mps2.z *= 1.0 + e)
        });
        for axis in 0..2 {
            check_pair(&m, "AXYZ-SF", 0.5 / k, 1e-4, &|ps, e, _| {
                ps.iter_mut().for_each(|p| p.accel_mps2[axis] *= 1.0 + e)
            });
        }
    }

    #[test]
    fn misalignment_terms_match_the_solver() {
        let m = model();
        // The gyro axis tilted toward y by e reads e times the rate about y.
        check_pair(&m, "GMIS-Y", 1.0, 1e-5, &|ps, e, w| {
            for (k, p) in ps.iter_mut().enumerate() {
                p.gyro_rps += e * (r3(NOMINAL[k]) * w).y;
            }
        });
        // Element (1, 0) and (0, 1) of the triad's E: w = (E_yx - E_xy)/2 has sigma
        // sigma_E / sqrt(2), so each element is +-1/sqrt(2) of the term.
        let h = 0.5f64.sqrt();
        check_pair(&m, "AMIS-Z", h, 1e-5, &|ps, e, _| {
            ps.iter_mut().for_each(|p| p.accel_mps2.y += e * p.accel_mps2.x)
        });
        check_pair(&m, "AMIS-Z", -h, 1e-5, &|ps, e, _| {
            ps.iter_mut().for_each(|p| p.accel_mps2.x += e * p.accel_mps2.y)
        });
    }

    #[test]
    fn gyro_scale_terms_match_the_solver() {
        // A scale error e reads e times the earth rate the gyro sees at each position.
        check_pair(&model(), "GSF", 1.0, 1e-5, &|ps, e, w| {
            for (k, p) in ps.iter_mut().enumerate() {
                p.gyro_rps += e * (r3(NOMINAL[k]) * w).x;
            }
        });
    }

    #[test]
    fn g_sensitivity_terms_match_the_solver() {
        let m = model();
        // Per unit of the value (deg/hr at 1 g, here rad/s at standard gravity).
        let unit = 1.0 / STANDARD_GRAVITY_MPS2;
        for (name, axis) in [("GGS-X", 0), ("GGS-Y", 1)] {
            check_pair(&m, name, 1.0, 1e-9, &|ps, e, _| {
                ps.iter_mut().for_each(|p| p.gyro_rps += e * unit * p.accel_mps2[axis])
            });
        }
    }

    const NOMINAL: [f64; 5] = crate::core::compass::NOMINAL_RAD;

    /// The toolface-mean variances and the inclination-azimuth covariance of a set of
    /// independent unit perturbations.
    fn random_moments(inc: f64, az: f64, site: &Site, e: f64, parts: &[&Perturb<'_>]) -> (f64, f64, f64) {
        let (mut aa, mut ii, mut ai) = (0.0, 0.0, 0.0);
        for part in parts {
            for (da, di) in changes(inc, az, site, e, part) {
                aa += da * da / N_TF as f64;
                ii += di * di / N_TF as f64;
                ai += da * di / N_TF as f64;
            }
        }
        (aa, ii, ai)
    }

    #[test]
    fn gyro_noise_term_is_the_least_squares_weighting() {
        let m = model();
        let s = SensorSpec::default().gyro_position_sigma_rps(40.0);
        let grn = term(&m, "GRN");
        assert_eq!(grn.propagation_mode, Propagation::Random);
        let parts: Vec<Box<Perturb<'static>>> = (0..5)
            .map(|k| Box::new(move |ps: &mut [PositionMean], e, _: &Vector3<f64>| ps[k].gyro_rps += e) as Box<_>)
            .collect();
        let refs: Vec<&Perturb<'_>> = parts.iter().map(|b| b.as_ref()).collect();
        for (inc, az, site) in grid() {
            let (aa, ii, _) = random_moments(inc, az, &site, 1e-8, &refs);
            // GRN's value is in deg/hr: its weight per rad/s of the effective sigma.
            let w = eval(&m, &grn.azimuth_formula, inc, az, &site) * lsq_wx_sigma(s, &Acquisition::default());
            let at = format!(
                "inc {:.0} az {:.0} lat {:.0}",
                inc.to_degrees(),
                az.to_degrees(),
                site.latitude_rad.to_degrees()
            );
            close(&at, (aa * s * s).sqrt(), w, w);
            assert!(ii.sqrt() < 1e-6 * aa.sqrt(), "{at}: gyro noise moves the inclination");
        }
    }

    #[test]
    fn accelerometer_noise_terms_match_the_solver() {
        let m = model();
        let (ti, ttf, tt) = (term(&m, "ARN-I"), term(&m, "ARN-I-TF"), term(&m, "ARN-T"));
        let mut parts: Vec<Box<Perturb<'static>>> = Vec::new();
        for k in 0..5 {
            for axis in 0..3 {
                parts.push(Box::new(move |ps: &mut [PositionMean], e, _: &Vector3<f64>| {
                    ps[k].accel_mps2[axis] += e
                }));
            }
        }
        let refs: Vec<&Perturb<'_>> = parts.iter().map(|b| b.as_ref()).collect();
        // Per position sigma 1: the terms' value is sqrt(3.5)/4 of it.
        let v = 3.5f64.sqrt() / 4.0;
        for (inc, az, site) in grid() {
            let (aa, ii, ai) = random_moments(inc, az, &site, 1e-4, &refs);
            let f = |t: &TermSpec, azi: bool| {
                v * eval(
                    &m,
                    if azi {
                        &t.azimuth_formula
                    } else {
                        &t.inclination_formula
                    },
                    inc,
                    az,
                    &site,
                )
            };
            let want_aa = f(ti, true).powi(2) + f(ttf, true).powi(2) + f(tt, true).powi(2);
            let want_ii = f(ti, false).powi(2) + f(ttf, false).powi(2) + f(tt, false).powi(2);
            let want_ai = f(ti, true) * f(ti, false);
            let at = format!(
                "inc {:.0} az {:.0} lat {:.0}",
                inc.to_degrees(),
                az.to_degrees(),
                site.latitude_rad.to_degrees()
            );
            close(&format!("{at} var(A)"), aa, want_aa, want_aa);
            close(&format!("{at} var(I)"), ii, want_ii, want_ii);
            close(&format!("{at} cov(A, I)"), ai, want_ai, (want_aa * want_ii).sqrt());
        }
    }

    #[test]
    fn what_the_carousel_and_least_squares_cancel_has_no_effect() {
        let cancelled: Vec<(&str, Box<Perturb<'static>>)> = vec![
            (
                "x accelerometer bias",
                Box::new(|ps: &mut [PositionMean], e, _: &Vector3<f64>| {
                    ps.iter_mut().for_each(|p| p.accel_mps2.x += e)
                }),
            ),
            (
                "y accelerometer bias",
                Box::new(|ps: &mut [PositionMean], e, _: &Vector3<f64>| {
                    ps.iter_mut().for_each(|p| p.accel_mps2.y += e)
                }),
            ),
            (
                "x-y scale difference",
                Box::new(|ps: &mut [PositionMean], e, _: &Vector3<f64>| {
                    ps.iter_mut().for_each(|p| {
                        p.accel_mps2.x *= 1.0 + e;
                        p.accel_mps2.y *= 1.0 - e;
                    })
                }),
            ),
            (
                "triad tilt (x, z)",
                Box::new(|ps: &mut [PositionMean], e, _: &Vector3<f64>| {
                    ps.iter_mut().for_each(|p| p.accel_mps2.x += e * p.accel_mps2.z)
                }),
            ),
            (
                "triad tilt (z, y)",
                Box::new(|ps: &mut [PositionMean], e, _: &Vector3<f64>| {
                    ps.iter_mut().for_each(|p| p.accel_mps2.z += e * p.accel_mps2.y)
                }),
            ),
            (
                "symmetric (x, y)",
                Box::new(|ps: &mut [PositionMean], e, _: &Vector3<f64>| {
                    ps.iter_mut().for_each(|p| {
                        let (x, y) = (p.accel_mps2.x, p.accel_mps2.y);
                        p.accel_mps2.x += e * y;
                        p.accel_mps2.y += e * x;
                    })
                }),
            ),
            (
                "gyro tilt toward z",
                Box::new(|ps: &mut [PositionMean], e, w: &Vector3<f64>| {
                    ps.iter_mut().for_each(|p| p.gyro_rps += e * w.z)
                }),
            ),
            (
                "z g-sensitivity",
                Box::new(|ps: &mut [PositionMean], e, _: &Vector3<f64>| {
                    ps.iter_mut().for_each(|p| p.gyro_rps += e * 1e-6 * p.accel_mps2.z)
                }),
            ),
            (
                "gyro bias and drift",
                Box::new(|ps: &mut [PositionMean], e, _: &Vector3<f64>| {
                    ps.iter_mut()
                        .for_each(|p| p.gyro_rps += e * 1e-5 * (1.0 + p.t_s / 100.0))
                }),
            ),
            (
                "frame stop read by the sensor",
                Box::new(|ps: &mut [PositionMean], e, w: &Vector3<f64>| {
                    let (k, d) = (2, NOMINAL[2]);
                    let wk = r3(d) * w;
                    ps[k].gyro_rps += (r3(e) * wk - wk).x;
                    ps[k].accel_mps2 = r3(e) * ps[k].accel_mps2;
                    ps[k].frame_rad = Some(d + e);
                }),
            ),
        ];
        for (what, f) in &cancelled {
            for (inc, az, site) in grid() {
                for (da, di) in changes(inc, az, &site, 1e-4, f.as_ref()) {
                    assert!(
                        da.abs() < 1e-7 && di.abs() < 1e-7,
                        "{what}: dA {da:e}, dI {di:e} at inc {inc}, az {az}"
                    );
                }
            }
        }
    }

    #[test]
    fn frame_reading_term_matches_the_solver() {
        let m = model();
        let frd = term(&m, "FRD");
        assert_eq!(frd.propagation_mode, Propagation::Random);
        assert_eq!(frd.inclination_formula, "0");
        let parts: Vec<Box<Perturb<'static>>> = (0..5)
            .map(|k| {
                Box::new(move |ps: &mut [PositionMean], e, _: &Vector3<f64>| ps[k].frame_rad = Some(NOMINAL[k] + e))
                    as Box<_>
            })
            .collect();
        let refs: Vec<&Perturb<'_>> = parts.iter().map(|b| b.as_ref()).collect();
        for (inc, az, site) in grid() {
            let (aa, ii, _) = random_moments(inc, az, &site, 1e-6, &refs);
            let w = eval(&m, &frd.azimuth_formula, inc, az, &site);
            let at = format!(
                "inc {:.0} az {:.0} lat {:.0}",
                inc.to_degrees(),
                az.to_degrees(),
                site.latitude_rad.to_degrees()
            );
            close(&at, aa.sqrt(), w, w);
            assert!(
                ii.sqrt() < 1e-6 * aa.sqrt().max(1e-3),
                "{at}: the reading error moves the inclination"
            );
        }
    }

    #[test]
    fn depth_terms_are_marked_and_can_be_dropped() {
        let m = model();
        for name in DEPTH_TERMS {
            assert_eq!(term(&m, name).azimuth_formula, "0");
        }
        let d = without_depth_terms(&m);
        assert_eq!(d.terms.len(), m.terms.len() - 4);
        assert!(d.terms.iter().all(|t| t.depth_formula == "0"));
    }

    #[test]
    fn the_model_compiles_for_the_covariance_engine() {
        let m = model();
        let compiled = crate::core::budget::ipm::CompiledModel::compile(&m, "probe").unwrap();
        assert_eq!(compiled.len(), m.terms.len());
    }

    #[test]
    fn information_of_equally_spaced_positions() {
        // Without the turn times the five positions are equally spaced: W = diag(2.8, 1.6).
        let acq = Acquisition {
            turn_time_s: 0.0,
            ..Acquisition::default()
        };
        let (l1, l2) = lsq_information(&acq);
        assert!((l1 - 2.8).abs() < 1e-12 && (l2 - 1.6).abs() < 1e-12, "{l1} {l2}");
        // c^2 = (l1 + l2) / (2 sqrt(l1 l2)) - 1, checked against the mean of g(beta)^2.
        let n = 100_000;
        let q = l1 - l2;
        let ms: f64 = (0..n)
            .map(|i| {
                let b = TAU * i as f64 / n as f64;
                let (sb, cb) = b.sin_cos();
                (q * sb * cb / (l1 * cb * cb + l2 * sb * sb)).powi(2)
            })
            .sum::<f64>()
            / n as f64;
        assert!((ms.sqrt() - tf_spread(&acq)).abs() < 1e-9);
    }
}
