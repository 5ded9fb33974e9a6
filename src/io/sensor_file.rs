//! Sensor specification files (`*.sensor.json`): the error magnitudes of a probe in the
//! units of a data sheet, and optionally its acquisition timing. Every key optional
//! (defaults: [`SensorSpec::default`], [`Acquisition::default`]); unknown keys are an
//! error so that a typo cannot pass silently.
//!
//! ```json
//! {"gyro_bias_dph": 3.0, "gyro_drift_dph_per_h": 1.0, "gyro_arw_dprh": 0.01,
//!  "gyro_bias_instability_dph": 0.02, "gyro_g_sensitivity_dph_per_g": [0.5, -0.3, 0.2],
//!  "gyro_g_sensitivity_residual_dph_per_g": 0.0,
//!  "accel_bias_g": 1e-4, "accel_scale": 1e-4, "accel_noise_g_rhz": 2e-5,
//!  "frame_position_error_deg": 0.05, "gyro_misalignment_deg": 0.02, "accel_misalignment_deg": 0.02,
//!  "tau_s": 40, "turn_time_s": 5, "sample_rate_hz": 100}
//! ```
//!
//! The misalignments are the residuals after calibration, 1 sigma: the gyro axis' tilt toward
//! y and toward z (each), and each off-diagonal element of the accelerometer triad's matrix.
//! `gyro_scale` is the gyro's residual scale-factor error (1 sigma, a fraction: 0.01 is
//! 1 %), `frame_angle_reading_error_deg` the frame-angle sensor's reading error of each
//! stop (1 sigma); both default to 0.

use crate::core::sensor::{Acquisition, SensorSpec};
use crate::error::{DataError, Location};
use crate::units::*;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The file form, in data-sheet units. All fields optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorFile {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_bias_dph: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_drift_dph_per_h: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_arw_dprh: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_bias_instability_dph: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_g_sensitivity_dph_per_g: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_g_sensitivity_residual_dph_per_g: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_bias_g: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_scale: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_noise_g_rhz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_position_error_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_misalignment_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_misalignment_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_scale: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_angle_reading_error_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tau_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_time_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_rate_hz: Option<f64>,
}

impl SensorFile {
    /// Parses the JSON text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<SensorFile, DataError> {
        let f: SensorFile = serde_json::from_str(text).map_err(|e| {
            DataError::format(
                // serde_json puts an error at the start of a line (an empty file) in column 0.
                Location::cell(file, e.line() as u64, e.column().max(1), ""),
                format!("sensor file: {e}"),
            )
        })?;
        f.validate(file)?;
        Ok(f)
    }

    /// Every value within its physical range (docs/LIMITS.md,
    /// [`crate::io::limits::SENSOR`]): finite, the magnitudes >= 0 and far below an
    /// overflow, the times and the rate > 0.
    fn validate(&self, file: &str) -> Result<(), DataError> {
        let mut values: Vec<(&str, f64)> = Vec::new();
        let mut put = |key: &'static str, x: Option<f64>| values.extend(x.map(|x| (key, x)));
        put("gyro_bias_dph", self.gyro_bias_dph);
        put("gyro_drift_dph_per_h", self.gyro_drift_dph_per_h);
        put("gyro_arw_dprh", self.gyro_arw_dprh);
        put("gyro_bias_instability_dph", self.gyro_bias_instability_dph);
        for x in self.gyro_g_sensitivity_dph_per_g.iter().flatten() {
            put("gyro_g_sensitivity_dph_per_g", Some(*x));
        }
        put(
            "gyro_g_sensitivity_residual_dph_per_g",
            self.gyro_g_sensitivity_residual_dph_per_g,
        );
        put("accel_bias_g", self.accel_bias_g);
        put("accel_scale", self.accel_scale);
        put("accel_noise_g_rhz", self.accel_noise_g_rhz);
        put("frame_position_error_deg", self.frame_position_error_deg);
        put("gyro_misalignment_deg", self.gyro_misalignment_deg);
        put("accel_misalignment_deg", self.accel_misalignment_deg);
        put("gyro_scale", self.gyro_scale);
        put("frame_angle_reading_error_deg", self.frame_angle_reading_error_deg);
        put("tau_s", self.tau_s);
        put("turn_time_s", self.turn_time_s);
        put("sample_rate_hz", self.sample_rate_hz);
        for (key, x) in values {
            let ok = crate::io::limits::sensor(key).map_or(x.is_finite(), |l| l.contains(x));
            if !ok {
                let why = crate::io::limits::sensor(key).map_or_else(|| "must be finite".to_string(), |l| l.refusal());
                return Err(DataError::value(
                    Location::file(file),
                    format!("{key} = {}", crate::error::Short(x)),
                    why,
                ));
            }
        }
        Ok(())
    }

    /// The specification in SI, defaults filled in.
    pub fn spec(&self) -> SensorSpec {
        let d = SensorSpec::default();
        SensorSpec {
            gyro_bias_rps: self.gyro_bias_dph.map(dph_to_rps).unwrap_or(d.gyro_bias_rps),
            gyro_drift_rps_per_s: self
                .gyro_drift_dph_per_h
                .map(|x| dph_to_rps(x) / 3600.0)
                .unwrap_or(d.gyro_drift_rps_per_s),
            gyro_arw_rprs: self.gyro_arw_dprh.map(dprh_to_rprs).unwrap_or(d.gyro_arw_rprs),
            gyro_bias_instability_rps: self
                .gyro_bias_instability_dph
                .map(dph_to_rps)
                .unwrap_or(d.gyro_bias_instability_rps),
            gyro_g_sensitivity_rps_per_mps2: self
                .gyro_g_sensitivity_dph_per_g
                .map(|v| Vector3::from(v).map(|x| dph_to_rps(x) / STANDARD_GRAVITY_MPS2))
                .unwrap_or(d.gyro_g_sensitivity_rps_per_mps2),
            gyro_g_sensitivity_residual_rps_per_mps2: self
                .gyro_g_sensitivity_residual_dph_per_g
                .map(|x| dph_to_rps(x) / STANDARD_GRAVITY_MPS2)
                .unwrap_or(d.gyro_g_sensitivity_residual_rps_per_mps2),
            accel_bias_mps2: self.accel_bias_g.map(g_to_mps2).unwrap_or(d.accel_bias_mps2),
            accel_scale: self.accel_scale.unwrap_or(d.accel_scale),
            accel_noise_mps2_rhz: self.accel_noise_g_rhz.map(g_to_mps2).unwrap_or(d.accel_noise_mps2_rhz),
            frame_position_error_rad: self
                .frame_position_error_deg
                .map(f64::to_radians)
                .unwrap_or(d.frame_position_error_rad),
            gyro_misalignment_rad: self
                .gyro_misalignment_deg
                .map(f64::to_radians)
                .unwrap_or(d.gyro_misalignment_rad),
            accel_misalignment_rad: self
                .accel_misalignment_deg
                .map(f64::to_radians)
                .unwrap_or(d.accel_misalignment_rad),
            gyro_scale: self.gyro_scale.unwrap_or(d.gyro_scale),
            frame_angle_reading_error_rad: self
                .frame_angle_reading_error_deg
                .map(f64::to_radians)
                .unwrap_or(d.frame_angle_reading_error_rad),
        }
    }

    /// The acquisition timing, defaults filled in.
    pub fn acquisition(&self) -> Acquisition {
        let d = Acquisition::default();
        Acquisition {
            tau_s: self.tau_s.unwrap_or(d.tau_s),
            turn_time_s: self.turn_time_s.unwrap_or(d.turn_time_s),
            sample_rate_hz: self.sample_rate_hz.unwrap_or(d.sample_rate_hz),
        }
    }

    /// The file form of a specification (for writing a truth file's header or a report).
    pub fn from_spec(s: &SensorSpec, a: &Acquisition) -> SensorFile {
        let g = s
            .gyro_g_sensitivity_rps_per_mps2
            .map(|x| rps_to_dph(x) * STANDARD_GRAVITY_MPS2);
        SensorFile {
            gyro_bias_dph: Some(rps_to_dph(s.gyro_bias_rps)),
            gyro_drift_dph_per_h: Some(rps_to_dph(s.gyro_drift_rps_per_s) * 3600.0),
            gyro_arw_dprh: Some(rprs_to_dprh(s.gyro_arw_rprs)),
            gyro_bias_instability_dph: Some(rps_to_dph(s.gyro_bias_instability_rps)),
            gyro_g_sensitivity_dph_per_g: Some([g.x, g.y, g.z]),
            gyro_g_sensitivity_residual_dph_per_g: Some(
                rps_to_dph(s.gyro_g_sensitivity_residual_rps_per_mps2) * STANDARD_GRAVITY_MPS2,
            ),
            accel_bias_g: Some(mps2_to_g(s.accel_bias_mps2)),
            accel_scale: Some(s.accel_scale),
            accel_noise_g_rhz: Some(mps2_to_g(s.accel_noise_mps2_rhz)),
            frame_position_error_deg: Some(s.frame_position_error_rad.to_degrees()),
            gyro_misalignment_deg: Some(s.gyro_misalignment_rad.to_degrees()),
            accel_misalignment_deg: Some(s.accel_misalignment_rad.to_degrees()),
            gyro_scale: Some(s.gyro_scale),
            frame_angle_reading_error_deg: Some(s.frame_angle_reading_error_rad.to_degrees()),
            tau_s: Some(a.tau_s),
            turn_time_s: Some(a.turn_time_s),
            sample_rate_hz: Some(a.sample_rate_hz),
        }
    }
}

/// Reads a sensor file from disk: at most [`crate::io::text::MAX_SMALL_FILE_BYTES`], its
/// byte-order mark skipped.
pub fn read_sensor_file(path: &std::path::Path) -> Result<SensorFile, DataError> {
    let text = crate::io::text::read_small(path, "a sensor file")?;
    SensorFile::parse(&text, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_key_is_an_error() {
        let e = SensorFile::parse(r#"{"gyro_bais_dph": 3}"#, "s.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.json") && e.contains("gyro_bais_dph"), "{e}");
    }

    #[test]
    fn round_trip_through_file_form() {
        let s = SensorSpec::default();
        let a = Acquisition::default();
        let f = SensorFile::from_spec(&s, &a);
        let back = SensorFile::parse(&serde_json::to_string(&f).unwrap(), "x").unwrap();
        let s2 = back.spec();
        assert!((s2.gyro_arw_rprs - s.gyro_arw_rprs).abs() < 1e-18);
        assert!((s2.gyro_drift_rps_per_s - s.gyro_drift_rps_per_s).abs() < 1e-20);
        assert_eq!(back.acquisition(), a);
    }

    #[test]
    fn negative_noise_rejected() {
        assert!(SensorFile::parse(r#"{"gyro_arw_dprh": -1}"#, "s.json").is_err());
    }

    #[test]
    fn values_beyond_their_physical_range_name_the_key() {
        for (text, key) in [
            (r#"{"gyro_bias_dph": 1e308}"#, "gyro_bias_dph"),
            (
                r#"{"gyro_g_sensitivity_dph_per_g": [0, 1e300, -1e300]}"#,
                "gyro_g_sensitivity_dph_per_g",
            ),
            (r#"{"tau_s": 0}"#, "tau_s"),
            (r#"{"sample_rate_hz": 1e9}"#, "sample_rate_hz"),
            (r#"{"gyro_scale": 2}"#, "gyro_scale"),
        ] {
            let e = SensorFile::parse(text, "s.json").unwrap_err().to_string();
            assert!(e.contains(key) && e.contains("out of range"), "{text}: {e}");
        }
    }
}
