//! Error-model files (`*.model.json`, the ISCWSA / SPE 90408 form of
//! [`crate::core::budget::model`]) and the covariance columns the commands print.
//!
//! A model file is JSON; a syntax or shape error names the file, line and column (as
//! serde_json finds them), and a formula that does not compile names the term, the formula
//! and the character, and the line and column of that character in the file.

use crate::core::budget::ipm::{CompiledModel, Ellipse, ModelError, StationCovariance, Undefined, UndefinedCause};
use crate::core::budget::model::ModelSpec;
use crate::core::budget::probe_model;
use crate::core::earth::{normal_gravity_mps2, Site};
use crate::error::{DataError, Location};
use crate::io::stations_file::{LengthUnit, StationsTable};
use std::path::{Path, PathBuf};

/// Why a model could not be loaded or a well's site found.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A model, sensor or stations file that does not follow its format.
    #[error(transparent)]
    Data(Box<DataError>),
    /// The model file could not be read.
    #[error("cannot read the error-model file {file}")]
    Read {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// What the arguments cannot give: the continuous model without a run, no latitude, a
    /// value out of range, a built-in model that does not compile.
    #[error("{0}")]
    Refused(String),
}

impl From<DataError> for Error {
    fn from(e: DataError) -> Self {
        Error::Data(Box::new(e))
    }
}

/// A model's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Parses a model file's text; `file` names it in errors.
pub fn parse_model(text: &str, file: &str) -> Result<ModelSpec, DataError> {
    serde_json::from_str(text).map_err(|e| {
        DataError::format(
            // serde_json puts an error at the start of a line (an empty file) in column 0.
            Location::cell(file, e.line() as u64, e.column().max(1), ""),
            format!("error-model file: {e}"),
        )
    })
}

/// Reads, parses and compiles the model file at `path` (at most
/// [`crate::io::text::MAX_SMALL_FILE_BYTES`], its byte-order mark skipped).
pub fn read_model(path: &Path) -> Result<CompiledModel> {
    let file = path.display().to_string();
    let text = crate::io::text::read_small(path, "an error-model file").map_err(|e| match e {
        DataError::Io { source, .. } => Error::Read {
            file: file.clone(),
            source,
        },
        other => Error::from(other),
    })?;
    Ok(compile_text(&text, &file)?)
}

/// Parses and compiles a model file's text; `file` names it in errors.
pub fn compile_text(text: &str, file: &str) -> Result<CompiledModel, DataError> {
    let spec = parse_model(text, file)?;
    CompiledModel::compile(&spec, file).map_err(|e| model_error(&e, text, file))
}

/// A compile error as a data error at the line and column of the offending character when
/// the formula can be found in the file's text (after the term's name).
fn model_error(e: &ModelError, text: &str, file: &str) -> DataError {
    let at = e
        .formula
        .as_deref()
        .and_then(|f| {
            let from = e
                .term
                .as_deref()
                .and_then(|t| text.find(&format!("\"{t}\"")))
                .unwrap_or(0);
            let quoted = serde_json::to_string(&f.formula).ok()?;
            let start = from + text.get(from..)?.find(&quoted)? + 1;
            // The formula's character `position` (1-based) within the quoted string (no
            // escapes in practice: a formula has no quotes or backslashes).
            let offset = f
                .formula
                .char_indices()
                .nth(f.position.saturating_sub(1))
                .map_or(f.formula.len(), |(b, _)| b);
            let byte = start + offset;
            let before = text.get(..byte)?;
            let line = before.matches('\n').count() as u64 + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            Some(Location::cell(file, line, column, ""))
        })
        .unwrap_or_else(|| Location::file(file));
    let mut message = String::new();
    if let Some(t) = &e.term {
        message.push_str(&format!("term {t}: "));
    }
    if let Some(f) = &e.formula {
        message.push_str(&format!("{} at character {}: ", f.field, f.position));
    }
    message.push_str(&e.message);
    match &e.formula {
        Some(f) => DataError::value(at, &f.formula, message),
        None => DataError::format(at, message),
    }
}

/// The probe's specification and acquisition for the `probe` model: the sensor file's (or
/// the defaults), the averaging time overridden by `--tau`.
pub fn probe_spec(
    sensor: Option<&Path>,
    tau_s: Option<f64>,
) -> Result<(crate::core::sensor::SensorSpec, crate::core::sensor::Acquisition)> {
    let (spec, mut acq) = match sensor {
        Some(p) => {
            let f = crate::io::sensor_file::read_sensor_file(p)?;
            (f.spec(), f.acquisition())
        }
        None => Default::default(),
    };
    if let Some(t) = tau_s {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::Refused(format!(
                "averaging time {} s: expected a positive number of seconds",
                crate::error::Short(t)
            )));
        }
        acq.tau_s = t;
    }
    Ok((spec, acq))
}

/// The model a `--model` / `--budget` argument names: a file, or this probe's point-mode
/// model (`probe`) from the sensor file `sensor` (default: the built-in specification) at
/// the averaging time `tau_s` (default: the sensor file's). `probe-continuous` is refused:
/// that model depends on the run (start station, speed), not on the sensor alone. Returns the model and the files it was read from
/// (inputs an output must not replace).
pub fn load_model(arg: &str, sensor: Option<&Path>, tau_s: Option<f64>) -> Result<(CompiledModel, Vec<PathBuf>)> {
    match arg {
        "probe" => {
            let (spec, acq) = probe_spec(sensor, tau_s)?;
            let model = CompiledModel::compile(&probe_model::point_model(&spec, &acq), "probe")
                .map_err(|e| Error::Refused(e.to_string()))?;
            Ok((model, sensor.map(Path::to_path_buf).into_iter().collect()))
        }
        "probe-continuous" => Err(Error::Refused(
            "probe-continuous: this probe's continuous-mode model depends on the run (its start \
             station and speed), so it is not derived here; use a model file written for the run \
             (e.g. data/models/probe-continuous.model.json) or `probe` (point mode)"
                .into(),
        )),
        path => {
            let p = Path::new(path);
            Ok((read_model(p)?, vec![p.to_path_buf()]))
        }
    }
}

/// The latitude of a well: `latitude_deg` (the command line's) first, then the stations
/// file's `latitude_deg` metadata; an error naming the file without either.
pub fn well_latitude(table: &StationsTable, file: &str, latitude_deg: Option<f64>) -> Result<f64> {
    let latitude_deg = match latitude_deg {
        Some(l) => l,
        None => match table.metadata.latitude_deg(file)? {
            Some(l) => l,
            None => {
                return Err(Error::Refused(format!(
                    "{file}: no latitude: the gyro terms need one; give --latitude DEG or a \
                     `# latitude_deg = ...` line in the file"
                )))
            }
        },
    };
    if !(-90.0..=90.0).contains(&latitude_deg) {
        return Err(Error::Refused(format!(
            "latitude {latitude_deg} deg: expected a value within [-90, 90]"
        )));
    }
    Ok(latitude_deg)
}

/// The site of a well at `latitude_deg`: WGS-84 normal gravity unless the model gives its
/// own (`gfield_mps2`).
pub fn site(latitude_deg: f64, model: &CompiledModel) -> Site {
    let latitude_rad = latitude_deg.to_radians();
    Site {
        latitude_rad,
        gravity_mps2: model.gfield_mps2().unwrap_or_else(|| normal_gravity_mps2(latitude_rad)),
    }
}

/// Whether a finite covariance at measured depth `md_m` cannot be a linear error
/// propagation's: a variance larger than the hole is long squared (a weighting singular
/// there, such as `1 / cos I` at 90 deg). A covariance that is not finite is undefined
/// ([`crate::core::budget::ipm::Covariances::undefined`]), not implausible.
pub fn implausible(cov_nev_m2: &nalgebra::Matrix3<f64>, md_m: f64) -> bool {
    let bound = md_m.abs().max(1.0).powi(2);
    cov_nev_m2.iter().all(|x| x.is_finite()) && cov_nev_m2.trace() > bound
}

/// The first station whose covariance is [`implausible`].
pub fn first_implausible(stations: &[StationCovariance]) -> Option<usize> {
    stations.iter().position(|c| implausible(&c.cov_nev_m2, c.md_m))
}

/// Why a covariance is undefined, with depths in `unit`: the term, and its formula that is
/// not a finite number (where) or its magnitude that overflows.
pub fn undefined_reason(u: &Undefined, unit: LengthUnit) -> String {
    match &u.cause {
        UndefinedCause::Formula { field, md_m, value } => format!(
            "term {}: its {field} is {value} at MD {} {}, not a finite number (1/0, Ln(0), Sqrt(-1), 10^400 ...)",
            u.term,
            md_m / unit.metres(),
            unit.suffix()
        ),
        UndefinedCause::Overflow { value, units } => format!(
            "term {}: its covariance overflows: the value {} {units} is an error too large to square",
            u.term,
            crate::error::Short(*value)
        ),
    }
}

/// The command's error for an undefined covariance from station `k` (MD `md_m`) on:
/// where, why, and how the output shows it.
pub fn undefined_error(u: &Undefined, md_m: f64, count: usize, unit: LengthUnit) -> String {
    format!(
        "the covariance is undefined from MD {} {} on ({count} station{}): {}; its sigmas and \
         ellipses are printed empty (CSV), null (JSON), `undefined` (table)",
        md_m / unit.metres(),
        unit.suffix(),
        if count == 1 { "" } else { "s" },
        undefined_reason(u, unit)
    )
}

/// The names of the covariance columns in `unit` (`_m`/`_ft`, `_m2`/`_ft2`), in the order of
/// [`covariance_values`]: the six NEV covariances, then [`sigma_names`].
pub fn covariance_names(unit: LengthUnit) -> Vec<String> {
    let u = unit.suffix();
    ["nn", "ne", "nv", "ee", "ev", "vv"]
        .iter()
        .map(|c| format!("cov_{c}_{u}2"))
        .chain(sigma_names(unit))
        .collect()
}

/// The names of the sigma and ellipse columns in `unit`, in the order of [`sigma_values`].
pub fn sigma_names(unit: LengthUnit) -> Vec<String> {
    let u = unit.suffix();
    vec![
        format!("sigma_tvd_{u}"),
        format!("sigma_lateral_{u}"),
        format!("sigma_highside_{u}"),
        format!("ellipse_major_{u}"),
        format!("ellipse_minor_{u}"),
        "ellipse_azimuth_deg".to_string(),
    ]
}

/// The six NEV covariances and the sigma columns of `c` in `unit`, ellipse axes times
/// `scale` (1 sigma: 1); all NaN where the covariance is undefined.
///
/// # Units
/// `unit` and its square; the ellipse azimuth in degrees, [0, 180).
pub fn covariance_values(c: &StationCovariance, unit: LengthUnit, scale: f64) -> Vec<f64> {
    // An undefined covariance (an element not finite) has no element to print: all NaN.
    let k2 = if c.is_defined() {
        1.0 / (unit.metres() * unit.metres())
    } else {
        f64::NAN
    };
    let m = &c.cov_nev_m2;
    [m[(0, 0)], m[(0, 1)], m[(0, 2)], m[(1, 1)], m[(1, 2)], m[(2, 2)]]
        .iter()
        .map(|v| v * k2)
        .chain(sigma_values(c, unit, scale))
        .collect()
}

/// Sigma TVD, lateral and high side, and the ellipse (major, minor, azimuth of the major
/// axis) of `c` in `unit`, axes times `scale`.
///
/// # Units
/// `unit`; the ellipse azimuth in degrees, [0, 180).
pub fn sigma_values(c: &StationCovariance, unit: LengthUnit, scale: f64) -> [f64; 6] {
    let k = 1.0 / unit.metres();
    let e: Ellipse = c.ellipse(scale);
    [
        c.sigma_tvd_m() * k,
        c.sigma_lateral_m() * k,
        c.sigma_highside_m() * k,
        e.semi_major_m * k,
        e.semi_minor_m * k,
        e.azimuth_major_rad.to_degrees(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shared_examples_parse_and_compile() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/spe90408");
        for n in [1, 3, 5, 6] {
            let m = read_model(&dir.join(format!("example_{n}.json"))).unwrap();
            assert!(m.len() >= 20, "example {n}: {} terms", m.len());
        }
    }

    #[test]
    fn syntax_errors_name_line_and_column() {
        let text = "{\n  \"terms\": [\n    {\"name\": \"A\",,}\n  ]\n}\n";
        let e = parse_model(text, "bad.json").unwrap_err();
        let at = e.location();
        assert_eq!((at.file.as_str(), at.line), ("bad.json", Some(3)));
        assert!(at.column.is_some());
    }

    #[test]
    fn formula_errors_point_into_the_file() {
        let text = r#"{"terms": [
  {"name": "GB1", "value": 0.1, "units": "deg/hr", "propagation_mode": "Systematic",
   "depth_formula": "0", "inclination_formula": "0", "azimuth_formula": "Sin(AzT) / Cos(Incl)"}
]}"#;
        let e = compile_text(text, "m.json").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("term GB1"), "{msg}");
        assert!(msg.contains("azimuth_formula at character 16"), "{msg}");
        assert!(msg.contains("Incl"), "{msg}");
        // Line 3; the formula's 16th character is where "Incl" starts in the file.
        let at = e.location();
        assert_eq!(at.line, Some(3));
        let line3 = text.lines().nth(2).unwrap();
        let col = at.column.as_ref().unwrap().0;
        assert_eq!(&line3[col - 1..col + 3], "Incl");
    }
}
