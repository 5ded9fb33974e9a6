//! A continuous-mode log integrated to depth stations (docs/METHOD.md section 5; the
//! algorithm is [`crate::core::continuous`]), in the shape of a compassing: one
//! [`StationSolution`] per depth station (no earth-rate terms; `qc` carries the flags).
//! The log is read once, as a stream; the same pass measures the running speed and the
//! time span the report states.

use super::calibration;
use super::compass::{sensor_spec, site_of, tau_of, Compassed};
use super::error::{Error, Result};
use super::input::{Input, OpenLog};
use super::{CompassSettings, LogFacts, Progress, RunSettings, Sources, SpeedMeter};
use crate::core::compass::{CompassOptions, StationSolution};
use crate::core::continuous::{ContinuousOptions, ContinuousProcessor, ContinuousResult, ContinuousStation};
use crate::core::earth::Site;
use crate::core::qc::Flag;
use crate::core::stations::FinderOptions;
use crate::io::log_reader::ReadOptions;
use crate::units::{rps_to_dph, wrap_360};

/// Processes the continuous log `input`.
pub fn continuous(
    input: Input,
    run: &RunSettings,
    settings: &CompassSettings,
    sources: &Sources,
    progress: &mut dyn FnMut(Progress),
) -> Result<Compassed> {
    for (what, v) in [
        ("--step-m", run.step_m),
        ("--block-s", run.block_s),
        ("--qc-sigmas", settings.qc_sigmas),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::Refused(format!(
                "{what} {}: must be a finite number > 0",
                crate::error::Short(v)
            )));
        }
    }
    let OpenLog {
        mut reader,
        file,
        path,
        size,
        identity,
    } = input.into_log(ReadOptions {
        skip_bad_rows: settings.skip_bad_rows,
    })?;
    let metadata = reader.header().metadata.clone();
    let site = site_of(&metadata, sources.latitude_deg, &file)?;
    let applied = calibration::choose(&file, path.as_deref(), &metadata, sources.calibration.as_deref())?;
    let tau = tau_of(settings, &metadata, &file)?;
    let tau_s = settings.tau_s.or(metadata.get_f64("tau_s", &file)?);
    let opts = ContinuousOptions {
        step_m: run.step_m,
        block_s: run.block_s,
        min_inclination_rad: run.min_inclination_rad,
        initial_azimuth_rad: run.initial_azimuth_rad,
        station_accel_bias: run.station_accel_bias,
        closure: run.closure,
        residual_drift_rps: run.residual_drift_rps,
        compass: CompassOptions {
            method: settings.method,
            spec: sensor_spec(settings)?,
            default_tau_s: tau.s,
            vertical_rad: settings.vertical_rad,
            gyro_axis: applied
                .calibration
                .as_ref()
                .map_or_else(nalgebra::Vector3::x, |c| c.gyro_axis()),
            qc_sigmas: settings.qc_sigmas,
        },
        finder: FinderOptions {
            tau_s,
            ..Default::default()
        },
        calibration: applied.calibration.clone().unwrap_or_default(),
        ..Default::default()
    };
    let mut proc = ContinuousProcessor::new(site, opts);
    let mut meter = SpeedMeter::default();
    let (mut t_first_s, mut t_last_s) = (f64::NAN, f64::NAN);
    while let Some(s) = reader.next_sample()? {
        if t_first_s.is_nan() {
            t_first_s = s.t_s;
        }
        t_last_s = s.t_s;
        if let Some(d) = s.depth_m {
            meter.push(s.t_s, d);
        }
        proc.push(&s);
        if reader.rows_read() % (1 << 16) == 0 {
            progress(Progress::bytes("continuous", reader.bytes_read(), size));
        }
    }
    progress(Progress::done("continuous"));
    let res = proc.finish().map_err(|source| Error::Continuous {
        file: file.clone(),
        source,
    })?;
    let records = reader.rows_read();
    let span = t_last_s - t_first_s;
    let facts = LogFacts {
        time_span_s: Some((t_first_s, t_last_s)),
        sample_rate_hz: (records > 1 && span > 0.0).then(|| (records - 1) as f64 / span),
        windows_s: res
            .point_positions
            .iter()
            .flat_map(|st| &st.positions)
            .filter_map(|p| p.duration_s)
            .collect(),
        tau,
        calibration: applied,
        running: meter.finish(),
        start_first_position_s: res
            .point_positions
            .first()
            .and_then(|st| st.positions.first())
            .map(|p| p.t_s),
        point_checks: res.point_stations.clone(),
        notes: notes(&file, &res),
        identity: Some(identity),
    };
    Ok(Compassed {
        solutions: res
            .stations
            .iter()
            .enumerate()
            .map(|(i, s)| solution(i + 1, s, &site, settings))
            .collect(),
        drift_closures: res.closures.clone(),
        records: Some(records),
        rejected_rows: reader.rows_skipped(),
        file,
        metadata,
        site,
        method: settings.method,
        facts,
    })
}

/// The start station and the closures, for the caller to print.
fn notes(file: &str, res: &ContinuousResult) -> Vec<String> {
    let mut v = Vec::new();
    if let Some(s) = res.point_stations.first() {
        v.push(format!(
            "{file}: start station at md {:.2} m: azimuth {} deg, bias {} deg/h; {} point stations in all",
            s.md_m,
            s.azimuth_rad
                .map_or("-".into(), |a| format!("{:.3}", wrap_360(a.to_degrees()))),
            s.bias_rps.map_or("-".into(), |b| format!("{:.3}", rps_to_dph(b))),
            res.point_stations.len()
        ));
    }
    for c in &res.closures {
        v.push(format!(
            "{file}: closure at md {:.2} m: mismatch {:.4} deg, drift {:.4} deg/h redistributed",
            c.md_m,
            c.mismatch_rad.to_degrees(),
            rps_to_dph(c.drift_rps)
        ));
    }
    v
}

/// A depth station in the compass shape.
fn solution(station: usize, s: &ContinuousStation, site: &Site, settings: &CompassSettings) -> StationSolution {
    StationSolution {
        inclination_rad: Some(s.inclination_rad),
        azimuth_rad: Some(s.azimuth_rad),
        toolface_rad: Some(s.toolface_rad),
        // An azimuth held through a near-vertical section has no bound: no sigma, and QC
        // `unbounded` (never `inf`).
        sigma_azimuth_rad: s.sigma_azimuth_rad.is_finite().then_some(s.sigma_azimuth_rad),
        sigma_inclination_rad: Some(s.sigma_inclination_rad),
        qc: s
            .flags
            .iter()
            .copied()
            .chain((!s.sigma_azimuth_rad.is_finite()).then_some(Flag::Unbounded))
            .collect(),
        ..StationSolution::empty(station, s.md_m, settings.method, site)
    }
}
