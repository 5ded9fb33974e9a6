//! This probe's error model in continuous mode (docs/METHOD.md section 5, paper eqs. 18-20), in
//! the SPE 90408 model-file form ([`super::model::ModelSpec`]), with magnitudes from a
//! sensor specification: what is left of each error after the
//! [`crate::core::continuous::ContinuousProcessor`] has taken the start station's bias,
//! drift and accelerometer x/y biases out of the run (docs/CONTINUOUS.md,
//! docs/MONTE_CARLO.md).
//!
//! # The run
//! A point station at `run_start_md` (the start station) gives the initial azimuth A0, the
//! gyro bias at its first position and its drift, and the accelerometers' x and y biases
//! (the mean over the carousel's four directions). From there the frame holds the gyro in
//! the apsidal plane (`psi = 90 deg`) and the azimuth is integrated in time,
//! `A' = [theta' cpsi + Omega sphi stheta spsi - Omega cphi (sA cpsi - cA ctheta spsi) - wx] / (stheta spsi)`.
//! A rate error `r` on the gyro makes `dA' = -r / stheta` (eq. 18), and an azimuth error
//! already made feeds back through the earth-rate term,
//! `d(dA)' = -lambda dA`, `lambda = Omega cphi sA ctheta / stheta`: the integration is a
//! weak gyrocompass, which shrinks an error where sA > 0 and grows it where sA < 0 (7 % over
//! a 900 m run at 10-37 deg and 61 N). Every azimuth term therefore runs as
//! `W_k = W_{k-1} DECAY_k + (its own increment)`, `DECAY = exp(-lambda dt)` over the course,
//! with the SPE 90408 running integral in hours `dt = dMD / GXYRunningSpeed`.
//!
//! # The terms
//! - **Alignment** (`NAME-I`): every azimuth term of the point model
//!   ([`super::probe_model::point_model`]) at the start station, carried and decayed: the
//!   start compassing's error, systematic over the run.
//! - **Residual bias and drift** (`GXY-B`, `GXY-DR`): least squares estimates the bias and
//!   the linear drift from the five positions, with errors `e_b`, `e_d` (correlated; their
//!   covariance is the design's, from [`super::station::position_times_s`] and the gyro
//!   sigma at tau, averaged over the start toolface). Referred to the time `t_c` where they
//!   are uncorrelated, the rate error in the run is `e_c + e_d (t - t_c)`: `GXY-B` has the
//!   weight `int dt / stheta` (hours), `GXY-DR` `int (t - t_c) dt / stheta` (hours squared
//!   over one hour: its value is the rate error `e_d` makes in one hour, deg/hr).
//! - **Unseen bias shift** (`GXY-GD`): a bias step at the run's start the station cannot
//!   see (the paper's constant drift; `RunStart::unseen_bias_rps`), as `GXY-B`.
//! - **Random walk** (`GXY-GRW`): the angle random walk and the bias instability (a
//!   Gauss-Markov rate of correlation time [`BIAS_INSTABILITY_CORRELATION_S`] integrates like
//!   a random walk of `sqrt(2 tau_c) sigma`), `sqrt(sum dt / stheta^2)` (SPE 90408's
//!   GXY-GRW, systematic as the ISCWSA convention has it).
//! - **Gyro scale factor** (`GSF-I`): the start station's share as every alignment term,
//!   plus what the same scale error `s` makes of the rate the gyro reads in the run,
//!   `dA' = -s wx / stheta` with `wx / stheta = Omega sphi + Omega cphi cA ctheta / stheta - A'`
//!   (one term: the two shares are fully correlated).
//! - **g-sensitivity and gyro misalignment in the run** (`GGS-X-C`, `GGS-Z-C`, `GMIS-Y-C`):
//!   the rate errors `k . n` (less what the start station absorbed) and `a_y wy`
//!   (`wy = -theta' + Omega cphi sA` in the apsidal plane).
//! - **Inclination in the run**: the accelerometers read `(g stheta, 0, g ctheta)` at
//!   `psi = 90 deg`, so `dtheta = (ctheta dn_x - stheta dn_z) / g`: z bias (`AZ-B-C`), the x
//!   and z scale errors (`AX-SF-C`, `AZ-SF-C`; at the start station the carousel's half of x
//!   and y, `AY-SF-C`), the x/y bias estimate spoiled by the start station's frame stopping
//!   errors (the carousel mean takes nominal angles: `FRM-AX-C`, and its y part through the
//!   toolface `dpsi = -dn_y / (g stheta)`, `dA' = (theta' - Omega cphi sA) dpsi / stheta`:
//!   `FRM-AY-C`), the triad's misalignment left after the carousel mean (`AMIS-*-C`) and
//!   the accelerometer noise over the smoothing window (`ARN-C`, random; `ARN-S` at the
//!   start station).
//!
//! Left out (small, or beyond the form): the toolface error's share of the accelerometer
//! noise (a random walk of 1e-4 deg), the gyro's tilt toward z (it reads `(Omega sphi - A')
//! ctheta`, less the start's), the correlation of the start station's errors with the run's
//! terms that share their source (the z bias, the frame errors: independent terms here), and
//! the processor's own integration error (0.005 deg over 900 m with a perfect sensor).
//!
//! # Where the run is
//! Formulas see the well only through the stations: `run_start_md` marks the start station
//! (stations at or above it read the point compassing, every increment is counted from
//! it, `MD` clamped at it); `run_start_inc` (rad) its inclination; `run_lead_h` the time
//! from `t_c` to the winch starting. A station at or above the start seeds the alignment
//! terms with its own weight; the running integrals start at zero there.

use super::model::{ModelSpec, Propagation, TermSpec};
use super::probe_model::{point_model, DEPTH_TERMS};
use super::station::position_times_s;
use crate::core::continuous::ContinuousOptions;
use crate::core::sensor::{Acquisition, SensorSpec};
use crate::core::simulate::BIAS_INSTABILITY_CORRELATION_S;
use crate::units::{rprs_to_dprh, rps_to_dph, STANDARD_GRAVITY_MPS2};
use nalgebra::{Matrix3, Vector3};
use std::collections::BTreeMap;

/// Where and when a continuous run starts.
///
/// # Units
/// `md_m` metres; `inclination_rad` from the vertical; `run_after_s` seconds from the mid-time
/// of the start station's first position to the moment the run is at full speed at
/// `md_m` (the winch's lead and half its ramp); `unseen_bias_rps` rad/s, 1 sigma.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunStart {
    pub md_m: f64,
    pub inclination_rad: f64,
    pub run_after_s: f64,
    pub unseen_bias_rps: f64,
}

impl RunStart {
    /// A run from a start station at `md_m` whose positions follow `acq`
    /// ([`position_times_s`]), the winch starting `lead_s` after the last position's rest
    /// (plus half a second for a 1 m/s run's 0.5 m/s^2 ramp, the simulator's), no unseen bias.
    pub fn after_station(md_m: f64, inclination_rad: f64, acq: &Acquisition, lead_s: f64) -> Self {
        let t = position_times_s(acq);
        RunStart {
            md_m,
            inclination_rad,
            run_after_s: t[4] - t[0] + 0.5 * acq.tau_s + lead_s + 1.0,
            unseen_bias_rps: 0.0,
        }
    }
}

/// The start station's bias and drift estimate errors, decorrelated: `(sigma_c, sigma_d,
/// t_c)` with `e_b + e_d (t - t1) = e_c + e_d (t - t_c)`, `e_c` and `e_d` uncorrelated.
///
/// Least squares fits `w_k = u sin(psi_k + a) + b + d (t_k - t1)` to the five positions
/// (the heading's change `u`, the earth-rate magnitude known), each reading of sigma
/// `sigma_rps`; the (b, d) block of its covariance is averaged over the start toolface `a`.
///
/// # Units
/// rad/s, rad/s per s, s from the first position's mid-time.
pub fn bias_drift_errors(sigma_rps: f64, acq: &Acquisition) -> (f64, f64, f64) {
    let t = position_times_s(acq);
    let frame = [0.0, 90.0, 180.0, 270.0, 0.0f64].map(f64::to_radians);
    let steps = 72;
    let mut c = nalgebra::Matrix2::zeros();
    for j in 0..steps {
        let a = std::f64::consts::TAU * j as f64 / steps as f64;
        let mut ata = Matrix3::zeros();
        for k in 0..5 {
            let row = Vector3::new((frame[k] + a).sin(), 1.0, t[k] - t[0]);
            ata += row * row.transpose();
        }
        if let Some(inv) = ata.try_inverse() {
            c += inv.fixed_view::<2, 2>(1, 1);
        }
    }
    let c = c * (sigma_rps * sigma_rps / steps as f64);
    let (cbb, cbd, cdd) = (c[(0, 0)], c[(0, 1)], c[(1, 1)]);
    if cdd <= 0.0 {
        return (cbb.max(0.0).sqrt(), 0.0, 0.0);
    }
    let tc = -cbd / cdd;
    ((cbb - cbd * cbd / cdd).max(0.0).sqrt(), cdd.sqrt(), tc)
}

/// The pieces every formula shares (module doc).
struct Pieces {
    /// 1 at a station that reads the point compassing (at or above the start, or the first
    /// station below the tie-on), else 0.
    pre: String,
    /// Hours of running over the course (its part below the start).
    dt: String,
    imid: String,
    decay: String,
    /// The run's share of the course, `dMD_run / dMD`.
    share: String,
    /// Hours from `t_c` to the course's middle.
    t_mid: String,
}

impl Pieces {
    fn new() -> Self {
        // exp(-1e6 x) is exactly 0 beyond 0.75 mm: `at` is MD <= run_start_md, `first` the
        // first station below the tie-on (MDPrev = 0).
        let at = "Exp(-500000 * (MD - run_start_md + Abs(MD - run_start_md)))";
        let first = "Exp(-1000000 * MDPrev)";
        let pre = format!("({at} + {first} - {at} * {first})");
        // max(MD, R) - max(MDPrev, R): the depth run over the course.
        let dmd = "(MD - MDPrev + Abs(MD - run_start_md) - Abs(MDPrev - run_start_md)) / 2";
        let dt = format!("(({dmd}) / GXYRunningSpeed)");
        let imid = "((Inc + IncPrev) / 2)".to_string();
        let decay = format!(
            "Exp(-EarthRate * Cos(Latitude) * (Sin(AzT) + Sin(AzTPrev)) / 2 * Cos({imid}) / Sin({imid}) * {dt})"
        );
        let share = format!("(({dmd}) / (MD - MDPrev + 0.000000001))");
        let t_mid = "(run_lead_h + (MD + MDPrev - 2 * run_start_md + Abs(MD - run_start_md) + Abs(MDPrev - run_start_md)) / (4 * GXYRunningSpeed))".to_string();
        Pieces {
            pre,
            dt,
            imid,
            decay,
            share,
            t_mid,
        }
    }

    /// A running azimuth integral: decayed previous value plus `increment`.
    fn run(&self, increment: &str) -> String {
        format!("XY_Gyro_Drift * {} + {increment}", self.decay)
    }

    /// The azimuth error a unit gyro scale error adds over the course (rad): in the
    /// apsidal plane `wx / stheta = Omega sphi + Omega cphi cA ctheta / stheta - A'`, and a
    /// scale error `s` makes `dA' = -s wx / stheta`. The course's turn is taken as
    /// `Asin(Sin(AzT - AzTPrev))` (courses turn by far less than 90 deg).
    fn scale_increment(&self) -> String {
        format!(
            "-(EarthRate * Sin(Latitude) * {dt} + EarthRate * Cos(Latitude) * (Cos(AzT) + Cos(AzTPrev)) / 2 * Cos({i}) / Sin({i}) * {dt} - Asin(Sin(AzT - AzTPrev)) * {share})",
            dt = self.dt,
            i = self.imid,
            share = self.share
        )
    }

    /// The rate error's share of the apsidal-plane kinematics over the course,
    /// `(dtheta - Omega cphi sA dt)` (rad), for the toolface and y-axis terms.
    fn wy(&self) -> String {
        format!(
            "((Inc - IncPrev) * {} - EarthRate * Cos(Latitude) * (Sin(AzT) + Sin(AzTPrev)) / 2 * {})",
            self.share, self.dt
        )
    }
}

/// An angles-only term (no depth effect).
fn term(name: &str, value: f64, units: &str, mode: Propagation, inc: &str, azi: &str) -> TermSpec {
    TermSpec::new(name, value, units, mode, "0", inc, azi)
}

/// This probe in continuous mode (module doc), from `spec` at the averaging time
/// `acq.tau_s`, running at `speed_mps` from `start`.
///
/// # Units
/// Term values in the units they name (`deg/hr`, `deg/sqr(hr)`, `m/s2`, `-`, `deg`);
/// parameters `run_start_md` m, `run_start_inc` rad, `run_lead_h` h, `gxy_running_speed`
/// m/h.
pub fn continuous_model(spec: &SensorSpec, acq: &Acquisition, speed_mps: f64, start: &RunStart) -> ModelSpec {
    use Propagation::{Random, Systematic};
    let point = point_model(spec, acq);
    let p = Pieces::new();
    let mut terms = Vec::new();
    // The start compassing's azimuth error, carried and decayed.
    for t in point.terms.iter().filter(|t| !DEPTH_TERMS.contains(&t.name.as_str())) {
        if t.azimuth_formula.trim() == "0" {
            continue;
        }
        let mut azi = format!(
            "(1 - {pre}) * XY_Gyro_Drift * {decay} + {pre} * ({f})",
            pre = p.pre,
            decay = p.decay,
            f = t.azimuth_formula
        );
        if t.name == "GSF" {
            // The same scale error goes on reading the run's rate (module doc).
            azi = format!("{azi} + {}", p.scale_increment());
        }
        terms.push(term(&format!("{}-I", t.name), t.value, &t.units, Systematic, "0", &azi));
    }
    let s_pos = spec.gyro_position_sigma_rps(acq.tau_s);
    let (sigma_c, sigma_d, t_c) = bias_drift_errors(s_pos, acq);
    let per_sin = |x: &str| format!("{x} / Sin({})", p.imid);
    let gravity_ratio = format!("Gfield / {STANDARD_GRAVITY_MPS2}");
    let gs_dph = rps_to_dph(spec.gyro_g_sensitivity_residual_rps_per_mps2) * STANDARD_GRAVITY_MPS2;
    // The bias instability as the simulator makes it: Gauss-Markov, 2 tau_c sigma^2 per s.
    let walk = spec
        .gyro_arw_rprs
        .hypot(spec.gyro_bias_instability_rps * (2.0 * BIAS_INSTABILITY_CORRELATION_S).sqrt());
    terms.extend([
        term(
            "GXY-B",
            rps_to_dph(sigma_c),
            "deg/hr",
            Systematic,
            "0",
            &p.run(&per_sin(&p.dt)),
        ),
        term(
            "GXY-DR",
            rps_to_dph(sigma_d) * 3600.0,
            "deg/hr",
            Systematic,
            "0",
            &p.run(&per_sin(&format!("{} * {}", p.dt, p.t_mid))),
        ),
        term(
            "GXY-GD",
            rps_to_dph(start.unseen_bias_rps),
            "deg/hr",
            Systematic,
            "0",
            &p.run(&per_sin(&p.dt)),
        ),
        term(
            "GXY-GRW",
            rprs_to_dprh(walk),
            "deg/sqr(hr)",
            Systematic,
            "0",
            &format!(
                "Sqr(XY_Gyro_Random_Walk ^ 2 * {d} ^ 2 + {dt} / Sin({i}) ^ 2)",
                d = p.decay,
                dt = p.dt,
                i = p.imid
            ),
        ),
        term(
            "GGS-X-C",
            gs_dph,
            "deg/hr",
            Systematic,
            "0",
            &p.run(&format!("{gravity_ratio} * {}", p.dt)),
        ),
        term(
            "GGS-Z-C",
            gs_dph,
            "deg/hr",
            Systematic,
            "0",
            &p.run(&per_sin(&format!(
                "{gravity_ratio} * (Cos({}) - Cos(run_start_inc)) * {}",
                p.imid, p.dt
            ))),
        ),
        term(
            "GMIS-Y-C",
            spec.gyro_misalignment_rad.to_degrees(),
            "deg",
            Systematic,
            "0",
            &p.run(&per_sin(&p.wy())),
        ),
    ]);
    // The inclination in the run (module doc).
    let run_only = format!("(1 - {})", p.pre);
    let frame_leak = "Sin(run_start_inc) * Sqr(1.75) / 4";
    let window_s = {
        let o = ContinuousOptions::default();
        o.block_s * (2 * o.smooth_half_blocks + 1) as f64
    };
    let start_noise = point.terms.iter().find(|t| t.name == "ARN-I").map_or(0.0, |t| t.value);
    let amis = spec.accel_misalignment_rad.to_degrees();
    let toolface = |dn: &str| p.run(&format!("({dn}) * {} / Sin({}) ^ 2", p.wy(), p.imid));
    terms.extend([
        term(
            "AZ-B-C",
            spec.accel_bias_mps2,
            "m/s2",
            Systematic,
            "-Sin(Inc) / Gfield",
            "0",
        ),
        term(
            "AX-SF-C",
            spec.accel_scale,
            "-",
            Systematic,
            &format!("Sin(Inc) * Cos(Inc) * (1 - 0.5 * {})", p.pre),
            "0",
        ),
        term(
            "AY-SF-C",
            spec.accel_scale,
            "-",
            Systematic,
            &format!("0.5 * {} * Sin(Inc) * Cos(Inc)", p.pre),
            "0",
        ),
        term(
            "AZ-SF-C",
            spec.accel_scale,
            "-",
            Systematic,
            "-Sin(Inc) * Cos(Inc)",
            "0",
        ),
        term(
            "FRM-AX-C",
            spec.frame_position_error_rad.to_degrees(),
            "deg",
            Systematic,
            &format!("{run_only} * Cos(Inc) * {frame_leak}"),
            "0",
        ),
        term(
            "FRM-AY-C",
            spec.frame_position_error_rad.to_degrees(),
            "deg",
            Systematic,
            "0",
            &toolface(frame_leak),
        ),
        term(
            "AMIS-XZ-C",
            amis,
            "deg",
            Systematic,
            &format!("{run_only} * Cos(Inc) * (Cos(Inc) - Cos(run_start_inc))"),
            "0",
        ),
        term(
            "AMIS-ZX-C",
            amis,
            "deg",
            Systematic,
            &format!("-{run_only} * Sin(Inc) ^ 2"),
            "0",
        ),
        term(
            "AMIS-YX-C",
            amis,
            "deg",
            Systematic,
            "0",
            &toolface(&format!("Sin({})", p.imid)),
        ),
        term(
            "AMIS-YZ-C",
            amis,
            "deg",
            Systematic,
            "0",
            &toolface(&format!("Cos({}) - Cos(run_start_inc)", p.imid)),
        ),
        term(
            "ARN-C",
            spec.accel_noise_mps2_rhz / window_s.sqrt(),
            "m/s2",
            Random,
            &format!("{run_only} / Gfield"),
            "0",
        ),
        term(
            "ARN-S",
            start_noise,
            "m/s2",
            Random,
            &format!("{} / Gfield", p.pre),
            "0",
        ),
    ]);

    let mut parameters = point.parameters.clone();
    parameters.extend([
        ("gxy_running_speed".to_string(), speed_mps * 3600.0),
        ("run_start_md".to_string(), start.md_m),
        ("run_start_inc".to_string(), start.inclination_rad),
        ("run_lead_h".to_string(), (start.run_after_s - t_c) / 3600.0),
        ("bias_drift_decorrelated_s".to_string(), t_c),
    ]);
    let mut metadata = BTreeMap::new();
    let mut meta = |k: &str, v: serde_json::Value| metadata.insert(k.to_string(), v);
    meta("short_name", "GYROSURVEY-CONTINUOUS".into());
    meta(
        "long_name",
        "Single-axis carousel gyro, continuous mode from a five-position start station (gyrosurvey)".into(),
    );
    meta(
        "source",
        "gyrosurvey core::budget::probe_continuous::continuous_model from the sensor specification (docs/MONTE_CARLO.md)"
            .into(),
    );
    meta("tool_type", "Gyroscopic".into());
    meta(
        "notes",
        serde_json::json!([
            "NAME-I: the point model's azimuth terms at the start station (run_start_md), carried along the run and decayed by the earth-rate feedback of the integration",
            "GXY-DR value: the rate error the start station's drift estimate error makes in one hour (deg/hr per hour times 1 h)",
            "run_start_md, run_start_inc, run_lead_h describe where and when the run starts: edit them for another well",
            "no depth terms: add the wireline terms (DRE, DSR, DSC, DST) of the point model for a real cable",
        ]),
    );
    ModelSpec {
        metadata,
        parameters,
        terms,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::budget::ipm::{covariance, CompiledModel, StationCovariance};
    use crate::core::budget::probe_model::without_depth_terms;
    use crate::core::budget::station::nominal_positions;
    use crate::core::compass::{estimate, CompassOptions};
    use crate::core::earth::{Site, EARTH_RATE_RPS};
    use crate::core::simulate::perfect_sensor;
    use crate::core::trajectory::SurveyStation;

    const SITE: Site = Site {
        latitude_rad: 1.0,
        gravity_mps2: 9.81,
    };

    fn straight(first_md_m: f64, step_m: f64, n: usize, inc_deg: f64, az_deg: f64) -> Vec<SurveyStation> {
        (0..n)
            .map(|k| SurveyStation {
                md_m: first_md_m + step_m * k as f64,
                inclination_rad: inc_deg.to_radians(),
                azimuth_rad: az_deg.to_radians(),
            })
            .collect()
    }

    fn cov(model: &ModelSpec, stations: &[SurveyStation]) -> Vec<StationCovariance> {
        let m = CompiledModel::compile(model, "test").unwrap();
        covariance(stations, &m, &SITE).unwrap()
    }

    fn only(model: &ModelSpec, name: &str) -> ModelSpec {
        ModelSpec {
            terms: model.terms.iter().filter(|t| t.name == name).cloned().collect(),
            ..model.clone()
        }
    }

    #[test]
    fn bias_and_drift_errors_are_the_solvers() {
        // The (bias, drift) covariance of the design against the least-squares solver
        // itself: each position's reading nudged, the station re-solved, the sensitivities
        // squared and averaged over the start toolface.
        let acq = Acquisition::default();
        let s = 1e-6;
        let opts = CompassOptions {
            spec: perfect_sensor(),
            ..Default::default()
        };
        let site = Site::at_latitude(0.9);
        let mut c = nalgebra::Matrix2::zeros();
        let n = 36;
        for j in 0..n {
            let tf = std::f64::consts::TAU * j as f64 / n as f64;
            let base = nominal_positions(1.0, 0.5, tf, &site, &acq);
            let e0 = estimate(&base, &site, &opts).unwrap();
            for k in 0..5 {
                let mut p = base.clone();
                p[k].gyro_rps += s;
                let e = estimate(&p, &site, &opts).unwrap();
                let g = nalgebra::Vector2::new(
                    (e.bias_rps - e0.bias_rps) / s,
                    (e.drift_rps_per_s - e0.drift_rps_per_s) / s,
                );
                c += g * g.transpose() / n as f64;
            }
        }
        let tc = -c[(0, 1)] / c[(1, 1)];
        let sigma_c = (c[(0, 0)] - c[(0, 1)].powi(2) / c[(1, 1)]).sqrt();
        let (mine_c, mine_d, mine_tc) = bias_drift_errors(1.0, &acq);
        assert!((mine_c / sigma_c - 1.0).abs() < 0.02, "{mine_c} {sigma_c}");
        assert!(
            (mine_d / c[(1, 1)].sqrt() - 1.0).abs() < 0.02,
            "{mine_d} {}",
            c[(1, 1)].sqrt()
        );
        assert!((mine_tc - tc).abs() < 2.0, "{mine_tc} {tc}");
        // The uncorrelated reference time is near the middle of the station.
        let t = position_times_s(&acq);
        assert!((mine_tc - 0.5 * (t[4] - t[0])).abs() < 0.1 * t[4]);
    }

    #[test]
    fn at_the_start_station_it_is_the_point_model() {
        // The start station is a point station: before the run has moved, the continuous
        // model is the point model (less the depth terms). A source that moves both angles
        // (z bias, scale, accelerometer noise) is one term there but two independent ones
        // here (the carried azimuth, the run's inclination): the variances and the
        // horizontal covariance are the same, the vertical cross terms are not.
        let spec = SensorSpec {
            gyro_g_sensitivity_residual_rps_per_mps2: 1e-7,
            gyro_misalignment_rad: 1e-3,
            accel_misalignment_rad: 1e-3,
            ..SensorSpec::default()
        };
        let acq = Acquisition::default();
        let first = straight(250.0, 30.0, 1, 20.0, 130.0);
        let start = RunStart::after_station(250.0, 20f64.to_radians(), &acq, 5.0);
        let c = cov(&continuous_model(&spec, &acq, 1.0, &start), &first);
        let p = cov(&without_depth_terms(&point_model(&spec, &acq)), &first);
        let (a, b) = (c[0].cov_nev_m2, p[0].cov_nev_m2);
        for (i, j) in [(0, 0), (1, 1), (2, 2), (0, 1)] {
            assert!((a[(i, j)] / b[(i, j)] - 1.0).abs() < 1e-3, "{i}{j}: {a} {b}");
        }
    }

    #[test]
    fn the_alignment_decays_by_the_earth_rate_feedback() {
        // GRN-I alone along a straight hole at 30 deg: the start station's azimuth error
        // carried with the factor exp(-Omega cphi sA ctheta / stheta t); heading east
        // (sA = 1) it shrinks, west it grows, north it stays. Lateral sigma at the last
        // station by hand with ipm's courses (the first one doubled, the last one half).
        let acq = Acquisition::default();
        let (v, step, n, inc) = (1.0, 30.0, 40, 30f64.to_radians());
        for (az_deg, sa) in [(90.0, 1.0), (270.0, -1.0), (0.0, 0.0)] {
            let well = straight(300.0, step, n, inc.to_degrees(), az_deg);
            let start = RunStart::after_station(300.0, inc, &acq, 5.0);
            let model = continuous_model(&SensorSpec::default(), &acq, v, &start);
            let grn = only(&model, "GRN-I");
            let c = cov(&grn, &well);
            let point = only(&point_model(&SensorSpec::default(), &acq), "GRN");
            // One station hanging the (doubled) first course: 300 m swung by sigma_A0.
            let sigma_a0 = cov(&point, &well[..1])[0].sigma_lateral_m() / (300.0 * inc.sin());
            let lambda = EARTH_RATE_RPS * SITE.latitude_rad.cos() * sa * inc.cos() / inc.sin();
            let phi = |k: usize| (-lambda * step * k as f64 / v).exp();
            let mut sum = phi(0) * (300.0 + 0.5 * step);
            for k in 1..n - 1 {
                sum += phi(k) * step;
            }
            sum += phi(n - 1) * 0.5 * step;
            let want = sigma_a0 * inc.sin() * sum;
            let got = c[n - 1].sigma_lateral_m();
            assert!((got / want - 1.0).abs() < 1e-6, "az {az_deg}: {got} {want}");
        }
    }

    /// The lateral sigma at the last of `n` stations `step` m apart on a straight hole at
    /// `inc` when the azimuth error grows from zero at the first at `az_rate` rad/s, the
    /// probe running at `v` m/s: by hand with ipm's courses (the last one half), m.
    fn ramp_lateral_m(az_rate: f64, step: f64, n: usize, v: f64, inc: f64) -> f64 {
        let weight = |k: usize| az_rate * step * k as f64 / v;
        let mut sum: f64 = (1..n - 1).map(|k| weight(k) * step).sum();
        sum += weight(n - 1) * 0.5 * step;
        inc.sin() * sum
    }

    #[test]
    fn a_residual_bias_integrates_over_the_run_time() {
        // GXY-B alone, heading north (no feedback): the azimuth error at MD is
        // e_c (MD - start) / (v stheta), a ramp from zero at the start station.
        let acq = Acquisition::default();
        let (v, step, n, inc) = (0.5, 20.0, 30, 40f64.to_radians());
        let well = straight(100.0, step, n, inc.to_degrees(), 0.0);
        let start = RunStart::after_station(100.0, inc, &acq, 5.0);
        let model = continuous_model(&SensorSpec::default(), &acq, v, &start);
        let b = only(&model, "GXY-B");
        let rate = b.terms[0].value.to_radians() / 3600.0;
        let c = cov(&b, &well);
        assert!(c[0].sigma_lateral_m() < 1e-12, "nothing at the start station");
        let want = ramp_lateral_m(rate / inc.sin(), step, n, v, inc);
        let got = c[n - 1].sigma_lateral_m();
        assert!((got / want - 1.0).abs() < 1e-6, "{got} {want}");
    }

    #[test]
    fn a_scale_error_reads_the_earth_rate_of_the_run() {
        // GSF-I alone, heading north on a straight hole (no feedback, no turn, nothing at
        // the start station, whose GSF weight has sA = 0): the gyro reads
        // wx = Omega sphi stheta + Omega cphi ctheta, so the azimuth error at MD is
        // -s (Omega sphi + Omega cphi ctheta / stheta) (MD - start) / v.
        let acq = Acquisition::default();
        let spec = SensorSpec {
            gyro_scale: 0.01,
            ..SensorSpec::default()
        };
        let (v, step, n, inc) = (0.8, 25.0, 30, 35f64.to_radians());
        let well = straight(200.0, step, n, inc.to_degrees(), 0.0);
        let start = RunStart::after_station(200.0, inc, &acq, 5.0);
        let gsf = only(&continuous_model(&spec, &acq, v, &start), "GSF-I");
        assert_eq!(gsf.terms.len(), 1);
        let c = cov(&gsf, &well);
        assert!(c[0].sigma_lateral_m() < 1e-12, "nothing at the start station");
        let (sphi, cphi) = SITE.latitude_rad.sin_cos();
        let rate = 0.01 * EARTH_RATE_RPS * (sphi + cphi * inc.cos() / inc.sin());
        let want = ramp_lateral_m(rate, step, n, v, inc);
        let got = c[n - 1].sigma_lateral_m();
        assert!((got / want - 1.0).abs() < 1e-6, "{got} {want}");
    }

    #[test]
    fn the_bundled_model_file_is_the_default_specification() {
        // data/models/probe-continuous.model.json: the default sensor at 1 m/s, the run
        // starting at MD 0 at 5 deg as the documented Monte Carlo's well
        // (data/vystrinskoye-30.stations.csv). GYROSURVEY_WRITE_MODELS=1 rewrites it.
        let acq = Acquisition::default();
        let start = RunStart::after_station(0.0, 5f64.to_radians(), &acq, 5.0);
        let model = continuous_model(&SensorSpec::default(), &acq, 1.0, &start);
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/models/probe-continuous.model.json");
        if std::env::var_os("GYROSURVEY_WRITE_MODELS").is_some() {
            std::fs::write(path, serde_json::to_string_pretty(&model).unwrap() + "\n").unwrap();
        }
        // Compared as text: serde_json's default float parser may miss the last bit.
        let text = serde_json::to_string_pretty(&model).unwrap() + "\n";
        assert_eq!(std::fs::read_to_string(path).unwrap(), text);
        let back: ModelSpec = serde_json::from_str(&text).unwrap();
        assert!(CompiledModel::compile(&back, path).is_ok());
    }
}
