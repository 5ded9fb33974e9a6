//! The gathering side of the report: everything it states about one log, from what the
//! survey computed in its one reading of the log ([`crate::survey::Survey`]: the answers,
//! the log's identity, its averaging windows, a continuous run's speed and its point
//! stations' own checks, the calibration applied and why), the settings it ran with, the
//! sensor and calibration files as written, and the error model's covariances.

use super::{model, Averaging, Conventions, Ellipses, FileId, LogReport, Mode, Sensor, SettingsFile};
use super::{Error, Result};
use crate::core::budget::model::ModelSpec;
use crate::core::budget::probe_continuous::RunStart;
use crate::core::budget::probe_model::point_model;
use crate::core::compass::StationSolution;
use crate::core::sensor::{Acquisition, SensorSpec};
use crate::io::sensor_file::{read_sensor_file, SensorFile};
use crate::survey::calibration::Applied;
use crate::survey::{qc_summary, Running, Settings, Survey};
use std::path::Path;

/// Everything the report states about one surveyed log, from what the survey computed
/// with `settings`, in the listing `conventions` the command resolved.
pub fn log_report(survey: &Survey, settings: &Settings, conventions: Conventions) -> Result<LogReport> {
    let c = &survey.compassed;
    let facts = &c.facts;
    let file = c.file.as_str();
    let mode = if survey.continuous {
        Mode::Continuous
    } else {
        Mode::Point
    };
    let (spec, mut acq, sensor) = sensor(settings.compass.sensor.as_deref())?;
    let (calibration, calibration_note) = calibration(&facts.calibration)?;
    // The model's timing: the windows the stations really held, the log's turn time and
    // sample rate where it states them.
    acq.tau_s = median(&facts.windows_s).unwrap_or(facts.tau.s);
    if let Some(t) = c.metadata.get_f64("turn_time_s", file)? {
        acq.turn_time_s = t;
    }
    if let Some(hz) = facts.sample_rate_hz {
        acq.sample_rate_hz = hz;
    }
    let point_checks: &[StationSolution] = match mode {
        Mode::Point => &[],
        Mode::Continuous => &facts.point_checks,
    };
    let model = match mode {
        Mode::Point => Ok(point_model(&spec, &acq)),
        Mode::Continuous => continuous_model(
            &spec,
            &acq,
            facts.running.as_ref(),
            point_checks,
            facts.start_first_position_s,
            settings,
        ),
    };
    let ellipses = match model {
        Ok(m) => match model::covariances(&survey.points, settings.tie_in.as_ref(), &m, &c.site) {
            Ok(covariances) => Ellipses::Computed {
                model: m,
                acquisition: acq.clone(),
                covariances,
            },
            Err(e) => Ellipses::Unavailable(format!("the covariance could not be computed: {e:#}")),
        },
        Err(why) => Ellipses::Unavailable(why),
    };
    let log = facts
        .identity
        .as_ref()
        .map(|id| id.file_id())
        .ok_or_else(|| Error::Incomplete(format!("{file}: the input's identity was not kept")))?;
    Ok(LogReport {
        log,
        metadata: c.metadata.clone(),
        mode,
        method: c.method,
        site: c.site,
        latitude_source: match settings.sources.latitude_deg {
            Some(_) => "--latitude".into(),
            None => "the log's latitude_deg metadata".into(),
        },
        gravity_source: match c.metadata.get("gravity_mps2") {
            Some(_) => "the log's gravity_mps2 metadata".into(),
            None => "WGS-84 normal gravity (Somigliana) at the latitude".into(),
        },
        records: c.records,
        rejected_rows: c.rejected_rows,
        time_span_s: facts.time_span_s,
        sample_rate_hz: facts.sample_rate_hz,
        sensor,
        calibration,
        calibration_note,
        qc_sigmas: settings.compass.qc_sigmas,
        settings: settings_list(settings, mode),
        tie_in: settings.tie_in,
        north: conventions.north,
        depth_reference: conventions.depth_reference,
        datum: conventions.datum,
        vs_azimuth_rad: survey.vs_azimuth_rad,
        running: facts.running,
        averaging: Averaging {
            nominal_tau_s: facts.tau.s,
            source: facts.tau.source.sentence().into(),
            windows_s: facts.windows_s.clone(),
        },
        solutions: c.solutions.clone(),
        points: survey.points.clone(),
        ellipses,
        qc_summary: qc_summary(c),
        repeat_options: settings.repeat,
        repeats: survey.repeats.clone(),
        point_checks: point_checks.to_vec(),
    })
}

fn median(xs: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied()
}

/// The specification the compassing used (`--sensor` or the default), its timing, and
/// what the report shows of it (data-sheet units; the timing is the averaging item's).
fn sensor(path: Option<&Path>) -> Result<(SensorSpec, Acquisition, Sensor)> {
    let (spec, acq, file) = match path {
        Some(p) => {
            let f = read_sensor_file(p)?;
            (f.spec(), f.acquisition(), Some(FileId::of(p)?))
        }
        None => (SensorSpec::default(), Acquisition::default(), None),
    };
    let values = match serde_json::to_value(SensorFile::from_spec(&spec, &acq))? {
        serde_json::Value::Object(m) => m
            .into_iter()
            .filter(|(k, _)| !matches!(k.as_str(), "tau_s" | "turn_time_s" | "sample_rate_hz"))
            .map(|(k, v)| (k, short(&v)))
            .collect(),
        _ => Vec::new(),
    };
    Ok((spec, acq, Sensor { file, values }))
}

/// A JSON value for people: numbers to 6 significant digits (the unit conversions leave
/// `9.999999999999999e-5` where the file said `1e-4`), arrays element by element.
fn short(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Number(n) => match n.as_f64() {
            Some(x) => format!("{x:.5e}").parse::<f64>().unwrap_or(x).to_string(),
            None => n.to_string(),
        },
        serde_json::Value::Array(a) => format!("[{}]", a.iter().map(short).collect::<Vec<_>>().join(", ")),
        other => other.to_string(),
    }
}

/// The calibration the survey applied (the one rule's answer), its file as written, and
/// the report's sentence about it.
fn calibration(applied: &Applied) -> Result<(Option<SettingsFile>, String)> {
    let Some(path) = &applied.file else {
        return Ok((None, applied.sentence().into()));
    };
    let name = path.display().to_string();
    let text = crate::io::text::read_small(path, "a calibration file").map_err(|e| match e {
        crate::error::DataError::Io { source, .. } => crate::survey::Error::Io {
            what: "cannot read",
            file: name,
            source,
        },
        other => other.into(),
    })?;
    let values = match serde_json::from_str::<serde_json::Value>(&text) {
        Ok(serde_json::Value::Object(m)) => m.into_iter().map(|(k, v)| (k, short(&v))).collect(),
        _ => vec![("(file)".into(), text)],
    };
    Ok((
        Some(SettingsFile {
            file: FileId::of(path)?,
            source: applied.sentence().into(),
            values,
        }),
        String::new(),
    ))
}

/// This probe's continuous-mode model from the run's start station (its depth,
/// inclination and first position's time) and the measured running speed; why not, where
/// the log lacks either.
fn continuous_model(
    spec: &SensorSpec,
    acq: &Acquisition,
    running: Option<&Running>,
    point_checks: &[StationSolution],
    first_position_s: Option<f64>,
    settings: &Settings,
) -> std::result::Result<ModelSpec, String> {
    let run = running.ok_or("the log shows no run (the depth never moves), so no running speed")?;
    let start = point_checks
        .iter()
        .find(|s| s.inclination_rad.is_some())
        .ok_or("the log has no solved start station")?;
    let first_position_s = first_position_s.ok_or("the start station has no positions")?;
    let start = RunStart {
        md_m: start.md_m,
        inclination_rad: start.inclination_rad.unwrap_or(0.0),
        run_after_s: (run.start_t_s - first_position_s).max(0.0),
        // The drift the start station cannot see: what `continuous` assumes for its sigmas.
        unseen_bias_rps: settings.run.residual_drift_rps,
    };
    Ok(model::continuous(spec, acq, run.mean_mps, &start))
}

/// The processing settings the report lists.
fn settings_list(settings: &Settings, mode: Mode) -> Vec<(String, String)> {
    let s = &settings.compass;
    // Degrees as given (the radians inside round-trip to the last bit or so).
    let deg = |rad: f64| (rad.to_degrees() * 1e9).round() / 1e9;
    let method = match s.method.name() {
        "lsq" => "lsq: least squares over the five positions at their measured frame angles and times",
        "closed" => "closed: the corrected closed form (eqs. 4-7, 13)",
        _ => "paper: the paper's printed formulas",
    };
    let mut v = vec![
        ("Compassing method".to_string(), method.to_string()),
        (
            "Vertical threshold".into(),
            format!(
                "{} deg: below it a station has no azimuth, the frame heading instead",
                deg(s.vertical_rad)
            ),
        ),
        ("QC multiple".into(), format!("{} predicted sigmas", s.qc_sigmas)),
    ];
    if mode == Mode::Continuous {
        let r = &settings.run;
        v.extend([
            ("Station spacing".to_string(), format!("{} m", r.step_m)),
            ("Integration step".into(), format!("{} s", r.block_s)),
            (
                "Azimuth held below".into(),
                format!(
                    "{:.2} deg of inclination (flag near_vertical)",
                    r.min_inclination_rad.to_degrees()
                ),
            ),
            (
                "Unseen drift assumed".into(),
                format!(
                    "{:.4} deg/h (1 sigma) in the predicted sigmas",
                    crate::units::rps_to_dph(r.residual_drift_rps)
                ),
            ),
            (
                "Closure".into(),
                if r.closure {
                    "applied at the run's later point stations".into()
                } else {
                    "not applied (survey runs continuous logs with the continuous command's defaults)".into()
                },
            ),
        ]);
    }
    v
}
