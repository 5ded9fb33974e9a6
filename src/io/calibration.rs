//! Calibration files (`*.cal.json`, docs/FORMATS.md section 4): the factory constants applied
//! to every sample before any processing, in data-sheet units, converted here to the SI
//! [`Calibration`] of the core. Every key is optional with a neutral default; an
//! unknown key is an error that names it (a typo must not pass silently).
//!
//! ```json
//! {"id": "PRB-0017-2026-11", "date": "2026-11-30", "gyro_bias_dph": 2.5, "gyro_scale": 1.0002,
//!  "gyro_g_sensitivity_dph_per_g": [0.4, -0.2, 0.1], "gyro_misalignment_deg": [0.05, -0.02],
//!  "accel_bias_g": [1e-4, -2e-4, 5e-5], "accel_scale": [1.0001, 0.9998, 1.0],
//!  "accel_misalignment": [[1, 0.001, 0], [-0.001, 1, 0], [0, 0, 1]],
//!  "frame_offset_deg": 0.3}
//! ```
//!
//! Conventions: vectors are `[x, y, z]` of the rotating frame F; `gyro_misalignment_deg`
//! is `[toward_y, toward_z]`, the tilts of the gyro's sensitive axis from x; the
//! misalignment matrix is given row by row and multiplies the bias- and scale-corrected
//! triad (see [`Calibration`] for the order of the corrections).

use crate::core::sensor::Calibration;
use crate::error::{DataError, Location, Short};
use crate::units::{dph_to_rps, g_to_mps2, STANDARD_GRAVITY_MPS2};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use std::path::Path;

/// The file form, in data-sheet units. Absent keys are neutral.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct CalibrationFile {
    /// The calibration's identity and when it was made (`YYYY-MM-DD`), as the report states
    /// them; they change no number.
    #[allow(dead_code)]
    id: Option<String>,
    date: Option<String>,
    gyro_bias_dph: Option<f64>,
    gyro_scale: Option<f64>,
    gyro_g_sensitivity_dph_per_g: Option<[f64; 3]>,
    gyro_misalignment_deg: Option<[f64; 2]>,
    accel_bias_g: Option<[f64; 3]>,
    accel_scale: Option<[f64; 3]>,
    accel_misalignment: Option<[[f64; 3]; 3]>,
    frame_offset_deg: Option<f64>,
}

/// Parses calibration JSON text; `file` names it in errors.
///
/// # Units
/// Reads deg/h, deg/h/g, deg and g; returns SI (rad/s, rad/s per m/s^2, rad, m/s^2).
/// `1 g` is standard gravity (9.80665 m/s^2), the unit the accelerometer columns use.
pub fn parse_calibration(text: &str, file: &str) -> Result<Calibration, DataError> {
    let f: CalibrationFile = serde_json::from_str(text).map_err(|e| {
        DataError::format(
            // serde_json puts an error at the start of a line (an empty file) in column 0.
            Location::cell(file, e.line() as u64, e.column().max(1), ""),
            format!("calibration file: {e}"),
        )
    })?;
    f.validate(file)?;
    Ok(f.to_si())
}

/// Reads a calibration file from disk (see [`parse_calibration`]): at most
/// [`crate::io::text::MAX_SMALL_FILE_BYTES`], its byte-order mark skipped.
pub fn read_calibration(path: &Path) -> Result<Calibration, DataError> {
    let text = crate::io::text::read_small(path, "a calibration file")?;
    parse_calibration(&text, &path.display().to_string())
}

impl CalibrationFile {
    /// Every number within its physical range (docs/LIMITS.md: finite, scale factors within
    /// [0.5, 2]); the misalignment matrix invertible, so the correction cannot zero a
    /// channel.
    fn validate(&self, file: &str) -> Result<(), DataError> {
        if let Some(d) = &self.date {
            if !crate::io::text::is_date(d) {
                return Err(DataError::value(
                    Location::file(file),
                    format!("date = {d:?}"),
                    "must be a date YYYY-MM-DD",
                ));
            }
        }
        let mut values: Vec<(&str, f64)> = Vec::new();
        let mut put = |key: &'static str, xs: &[f64]| values.extend(xs.iter().map(|&x| (key, x)));
        put("gyro_bias_dph", self.gyro_bias_dph.as_slice());
        put("gyro_scale", self.gyro_scale.as_slice());
        put("frame_offset_deg", self.frame_offset_deg.as_slice());
        put(
            "gyro_g_sensitivity_dph_per_g",
            self.gyro_g_sensitivity_dph_per_g.as_ref().map_or(&[], |v| v),
        );
        put(
            "gyro_misalignment_deg",
            self.gyro_misalignment_deg.as_ref().map_or(&[], |v| v),
        );
        put("accel_bias_g", self.accel_bias_g.as_ref().map_or(&[], |v| v));
        put("accel_scale", self.accel_scale.as_ref().map_or(&[], |v| v));
        if let Some(m) = &self.accel_misalignment {
            m.iter().for_each(|row| put("accel_misalignment", row));
        }
        let bad =
            |key: &str, x: f64, why: &str| DataError::value(Location::file(file), format!("{key} = {}", Short(x)), why);
        for (key, x) in values {
            // Every key has a physical range (docs/LIMITS.md): finite, and far from an
            // overflow or a lost digit once converted to SI.
            if let Some(limit) = crate::io::limits::calibration(key) {
                if !limit.contains(x) {
                    return Err(bad(key, x, &limit.refusal()));
                }
            } else if !x.is_finite() {
                return Err(bad(key, x, "must be a finite number"));
            }
        }
        if let Some(m) = self.accel_misalignment {
            let d = matrix(m).determinant();
            if d.abs() < 1e-6 {
                return Err(bad("det(accel_misalignment)", d, "the matrix must be invertible"));
            }
        }
        Ok(())
    }

    fn to_si(&self) -> Calibration {
        let d = Calibration::default();
        let per_g = |x: f64| dph_to_rps(x) / STANDARD_GRAVITY_MPS2;
        Calibration {
            gyro_bias_rps: self.gyro_bias_dph.map_or(d.gyro_bias_rps, dph_to_rps),
            gyro_scale: self.gyro_scale.unwrap_or(d.gyro_scale),
            gyro_g_sensitivity_rps_per_mps2: self
                .gyro_g_sensitivity_dph_per_g
                .map_or(d.gyro_g_sensitivity_rps_per_mps2, |v| Vector3::from(v).map(per_g)),
            gyro_misalignment_rad: self
                .gyro_misalignment_deg
                .map_or(d.gyro_misalignment_rad, |[y, z]| (y.to_radians(), z.to_radians())),
            accel_bias_mps2: self
                .accel_bias_g
                .map_or(d.accel_bias_mps2, |v| Vector3::from(v).map(g_to_mps2)),
            accel_scale: self.accel_scale.map_or(d.accel_scale, Vector3::from),
            accel_misalignment: self.accel_misalignment.map_or(d.accel_misalignment, matrix),
            frame_offset_rad: self.frame_offset_deg.map_or(d.frame_offset_rad, f64::to_radians),
        }
    }
}

/// Row-major nested arrays to a matrix.
fn matrix(m: [[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| m[r][c])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::rps_to_dph;

    #[test]
    fn empty_object_is_neutral() {
        assert!(parse_calibration("{}", "c.json").unwrap().is_neutral());
    }

    #[test]
    fn converts_to_si() {
        let text = r#"{"gyro_bias_dph": 2.5, "gyro_scale": 1.001, "gyro_g_sensitivity_dph_per_g": [1, -2, 3],
            "gyro_misalignment_deg": [0.5, -0.25], "accel_bias_g": [1e-3, 0, -1e-3], "accel_scale": [1.01, 1, 0.99],
            "accel_misalignment": [[1, 0.01, 0], [-0.01, 1, 0], [0, 0, 1]], "frame_offset_deg": 90}"#;
        let c = parse_calibration(text, "c.json").unwrap();
        assert!((rps_to_dph(c.gyro_bias_rps) - 2.5).abs() < 1e-12);
        assert_eq!(c.gyro_scale, 1.001);
        // 1 deg/h per g is 1 deg/h for 9.80665 m/s^2.
        let k = c.gyro_g_sensitivity_rps_per_mps2 * STANDARD_GRAVITY_MPS2;
        assert!((rps_to_dph(k.y) + 2.0).abs() < 1e-12);
        assert!((c.gyro_misalignment_rad.1.to_degrees() + 0.25).abs() < 1e-12);
        assert!((c.accel_bias_mps2.x - 1e-3 * STANDARD_GRAVITY_MPS2).abs() < 1e-15);
        assert_eq!(c.accel_scale.z, 0.99);
        // Row-major: the second row's first element.
        assert_eq!(c.accel_misalignment[(1, 0)], -0.01);
        assert!((c.frame_offset_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn unknown_key_is_named() {
        let e = parse_calibration("{\n  \"gyro_bias_dph\": 1,\n  \"gyro_bais_dph\": 3\n}", "c.cal.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("c.cal.json:3:") && e.contains("gyro_bais_dph"), "{e}");
    }

    #[test]
    fn bad_values_are_rejected() {
        for (text, what) in [
            (r#"{"accel_scale": [1, 0, 1]}"#, "accel_scale"),
            (
                r#"{"accel_misalignment": [[1, 0, 0], [1, 0, 0], [0, 0, 1]]}"#,
                "accel_misalignment",
            ),
            (r#"{"accel_bias_g": [1, 2]}"#, "c.json:1:"),
            (r#"{"gyro_bias_dph": "3"}"#, "c.json:1:"),
        ] {
            let e = parse_calibration(text, "c.json").unwrap_err().to_string();
            assert!(e.contains(what), "{text}: {e}");
        }
    }
}
