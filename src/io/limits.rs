//! The physical ranges the readers accept (docs/LIMITS.md, which gives the reason for
//! each). A number outside its range is not data the physics can use: a gyro rate of
//! 1e200 deg/h, a gravity of 0, a scale factor of 1e300. The readers refuse it with an
//! error naming the key or the cell and the range, before any arithmetic can turn it into
//! an infinity or a silently lost digit.
//!
//! The ranges are wide on purpose: they are far beyond any probe's full scale or any
//! plausible calibration, so that they never refuse a real survey, and narrow enough that
//! no accepted value overflows or loses the resolution the processing needs (an angle of
//! 1e15 deg has no fraction of a degree left in an f64).

use crate::units::{RPS_PER_DPH, STANDARD_GRAVITY_MPS2};

/// An accepted range `[lo, hi]` (or `(lo, hi]` when `lo_open`) of one input, in its own
/// unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// The key or column it applies to, as the file spells it.
    pub name: &'static str,
    pub lo: f64,
    /// The lower bound itself is refused (a quantity that must be > lo).
    pub lo_open: bool,
    pub hi: f64,
    /// The unit of the bounds, as the docs write it (`deg/h`, `m/s^2`, `-`).
    pub unit: &'static str,
}

impl Limit {
    /// `[lo, hi]`.
    pub const fn closed(name: &'static str, lo: f64, hi: f64, unit: &'static str) -> Limit {
        Limit {
            name,
            lo,
            lo_open: false,
            hi,
            unit,
        }
    }

    /// `(lo, hi]`: a quantity that must be > lo.
    pub const fn above(name: &'static str, lo: f64, hi: f64, unit: &'static str) -> Limit {
        Limit {
            name,
            lo,
            lo_open: true,
            hi,
            unit,
        }
    }

    /// `[-m, m]`.
    pub const fn magnitude(name: &'static str, m: f64, unit: &'static str) -> Limit {
        Limit::closed(name, -m, m, unit)
    }

    /// Whether `x` is a finite number within the range.
    pub fn contains(&self, x: f64) -> bool {
        x.is_finite() && (if self.lo_open { x > self.lo } else { x >= self.lo }) && x <= self.hi
    }

    /// The range as the docs write it: `[9.7, 9.9] m/s^2`, `(0, 3600] s`.
    pub fn range_text(&self) -> String {
        let unit = if self.unit == "-" {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!(
            "{}{}, {}]{unit}",
            if self.lo_open { "(" } else { "[" },
            self.lo,
            self.hi
        )
    }

    /// Why a value is refused: `` `key` must be a finite number within [lo, hi] unit ``.
    pub fn refusal(&self) -> String {
        format!(
            "out of range: `{}` must be a finite number within {} (docs/LIMITS.md)",
            self.name,
            self.range_text()
        )
    }

    /// `Ok(x)` when within the range, else the refusal.
    pub fn check(&self, x: f64) -> Result<f64, String> {
        if self.contains(x) {
            Ok(x)
        } else {
            Err(self.refusal())
        }
    }
}

/// Sample values of a raw log and a position summary, SI (rad/s, m/s^2, rad, s, m, deg C).
/// The readers compare the SI value; the messages give the range in the column's units.
pub mod sample {
    use super::*;

    /// |gyro rate|: 1e4 deg/s (3.6e7 deg/h), five times the largest MEMS full scale
    /// (+-2000 deg/s); the earth rate is 15 deg/h.
    pub const GYRO_MAX_RPS: f64 = 1e4 * 3600.0 * RPS_PER_DPH;
    pub const GYRO_REFUSAL: &str =
        "out of range: a gyro rate must be a finite number within +-1e4 deg/s (3.6e7 deg/h, 174.5 rad/s; docs/LIMITS.md)";
    /// |specific force| per axis: 1000 g, far beyond any accelerometer's full scale
    /// (+-2 to +-200 g) and any shock a probe survives in one piece.
    pub const ACCEL_MAX_MPS2: f64 = 1000.0 * STANDARD_GRAVITY_MPS2;
    pub const ACCEL_REFUSAL: &str =
        "out of range: a specific force must be a finite number within +-1000 g (9806.65 m/s^2) per axis (docs/LIMITS.md)";
    /// |frame angle|: 1e7 deg (27 778 turns; not wrapped, a slip ring may turn on), where an
    /// f64 still resolves 2e-9 deg.
    pub const FRAME_MAX_RAD: f64 = 1e7 * std::f64::consts::PI / 180.0;
    pub const FRAME_REFUSAL: &str =
        "out of range: a frame angle must be a finite number within +-1e7 deg (docs/LIMITS.md)";
    /// Sensor temperature, deg C: the limits of any electronics downhole or on a bench.
    pub const TEMP_MIN_C: f64 = -60.0;
    pub const TEMP_MAX_C: f64 = 250.0;
    pub const TEMP_REFUSAL: &str =
        "out of range: a temperature must be a finite number within [-60, 250] deg C (docs/LIMITS.md)";
    /// |probe time|: 1e10 s (317 years: an epoch time in seconds fits), where an f64 still
    /// resolves 2e-6 s.
    pub const TIME_MAX_S: f64 = 1e10;
    pub const TIME_REFUSAL: &str = "out of range: a time must be a finite number within +-1e10 s (docs/LIMITS.md)";
    /// |measured depth|: 1e5 m (100 km; the longest wells are about 15 km).
    pub const DEPTH_MAX_M: f64 = 1e5;
    pub const DEPTH_REFUSAL: &str =
        "out of range: a depth must be a finite number within +-1e5 m (328 084 ft; docs/LIMITS.md)";
    /// A position's averaging window, s: [0, 1e6] (11.6 days).
    pub const DURATION: Limit = Limit::closed("duration_s", 0.0, 1e6, "s");
}

/// The numeric metadata keys (docs/FORMATS.md section 1) and their ranges.
pub const METADATA: [Limit; 9] = [
    Limit::closed("latitude_deg", -90.0, 90.0, "deg"),
    // Normal gravity spans 9.780 (equator) to 9.832 m/s^2 (poles); altitude, depth and
    // anomalies move it by less than 0.05. 0, a negative value or 1 (g for m/s^2) is a
    // mistake.
    Limit::closed("gravity_mps2", 9.7, 9.9, "m/s^2"),
    Limit::above("tau_s", 0.0, 3600.0, "s"),
    Limit::closed("turn_time_s", 0.0, 3600.0, "s"),
    Limit::above("sample_rate_hz", 0.0, 1e5, "Hz"),
    // The depth reference's elevation above mean sea level: from the deepest sea floor
    // (-11 km) to the highest ground (+9 km).
    Limit::closed("datum_elevation_m", -11000.0, 9000.0, "m"),
    Limit::closed("longitude_deg", -180.0, 180.0, "deg"),
    Limit::closed("utm_zone", 1.0, 60.0, "-"),
    // A transverse Mercator zone is used within a few degrees of its central meridian,
    // where the convergence stays within a few degrees; 45 leaves room for any grid.
    Limit::closed("grid_convergence_deg", -45.0, 45.0, "deg"),
];

/// The range of a numeric metadata key, if it has one.
pub fn metadata(key: &str) -> Option<&'static Limit> {
    find(&METADATA, key)
}

/// The limit named `key` in `table`.
fn find(table: &'static [Limit], key: &str) -> Option<&'static Limit> {
    table.iter().find(|l| l.name == key)
}

/// Calibration keys (docs/FORMATS.md section 4), in the file's units; each element of a
/// vector or matrix key.
pub const CALIBRATION: [Limit; 8] = [
    // A turn-on bias of a consumer MEMS gyro is a few deg/s (about 1e4 deg/h).
    Limit::magnitude("gyro_bias_dph", 1e5, "deg/h"),
    // A scale factor corrects a few per cent; outside [0.5, 2] it is a unit or sign mistake.
    Limit::closed("gyro_scale", 0.5, 2.0, "-"),
    Limit::magnitude("gyro_g_sensitivity_dph_per_g", 1e4, "deg/h per g"),
    Limit::magnitude("gyro_misalignment_deg", 10.0, "deg"),
    Limit::magnitude("accel_bias_g", 1.0, "g"),
    Limit::closed("accel_scale", 0.5, 2.0, "-"),
    // Near the identity; +-2 admits axis swaps and sign changes.
    Limit::magnitude("accel_misalignment", 2.0, "-"),
    // An offset of more than a turn is the same offset less the turns.
    Limit::magnitude("frame_offset_deg", 360.0, "deg"),
];

/// The range of a calibration key.
pub fn calibration(key: &str) -> Option<&'static Limit> {
    find(&CALIBRATION, key)
}

/// Sensor-specification keys (docs/FORMATS.md section 6), in the file's units; each
/// element of a vector key.
pub const SENSOR: [Limit; 17] = [
    Limit::magnitude("gyro_bias_dph", 1e5, "deg/h"),
    Limit::magnitude("gyro_drift_dph_per_h", 1e5, "deg/h per hour"),
    Limit::closed("gyro_arw_dprh", 0.0, 100.0, "deg/sqrt(h)"),
    Limit::closed("gyro_bias_instability_dph", 0.0, 1e4, "deg/h"),
    Limit::magnitude("gyro_g_sensitivity_dph_per_g", 1e4, "deg/h per g"),
    Limit::closed("gyro_g_sensitivity_residual_dph_per_g", 0.0, 1e4, "deg/h per g"),
    Limit::closed("accel_bias_g", 0.0, 1.0, "g"),
    Limit::closed("accel_scale", 0.0, 0.5, "-"),
    Limit::closed("accel_noise_g_rhz", 0.0, 1.0, "g/sqrt(Hz)"),
    // The station finder tells positions 10 deg apart from a multiple of 90 deg.
    Limit::closed("frame_position_error_deg", 0.0, 10.0, "deg"),
    Limit::closed("gyro_misalignment_deg", 0.0, 10.0, "deg"),
    Limit::closed("accel_misalignment_deg", 0.0, 10.0, "deg"),
    Limit::closed("gyro_scale", 0.0, 0.5, "-"),
    Limit::closed("frame_angle_reading_error_deg", 0.0, 10.0, "deg"),
    Limit::above("tau_s", 0.0, 3600.0, "s"),
    Limit::closed("turn_time_s", 0.0, 3600.0, "s"),
    Limit::above("sample_rate_hz", 0.0, 1e5, "Hz"),
];

/// The range of a sensor-specification key.
pub fn sensor(key: &str) -> Option<&'static Limit> {
    find(&SENSOR, key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_refuse_what_they_must() {
        let g = metadata("gravity_mps2").unwrap();
        assert!(g.contains(9.81) && !g.contains(0.0) && !g.contains(-9.8) && !g.contains(1e308));
        assert!(!g.contains(f64::NAN) && !g.contains(f64::INFINITY));
        let tau = metadata("tau_s").unwrap();
        assert!(!tau.contains(0.0) && !tau.contains(-1.0) && tau.contains(40.0));
        assert_eq!(tau.range_text(), "(0, 3600] s");
        assert!(g.refusal().contains("`gravity_mps2`") && g.refusal().contains("[9.7, 9.9] m/s^2"));
        assert_eq!(calibration("gyro_scale").unwrap().range_text(), "[0.5, 2]");
        assert!(!calibration("frame_offset_deg").unwrap().contains(1e15));
        for l in METADATA.iter().chain(&CALIBRATION).chain(&SENSOR) {
            assert!(l.lo < l.hi && l.lo.is_finite() && l.hi.is_finite(), "{l:?}");
        }
    }

    #[test]
    fn sample_limits_are_far_beyond_a_probe_and_far_below_overflow() {
        use sample::*;
        // 2000 deg/s, a MEMS gyro's largest full scale, passes; the limit squared is finite.
        assert!(2000f64.to_radians() < GYRO_MAX_RPS && (GYRO_MAX_RPS * GYRO_MAX_RPS).is_finite());
        const { assert!(200.0 * STANDARD_GRAVITY_MPS2 < ACCEL_MAX_MPS2) };
        assert!((GYRO_MAX_RPS.to_degrees() - 1e4).abs() < 1e-9);
    }
}
