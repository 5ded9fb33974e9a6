//! Point compassing of one input: a raw log through [`super::ingest`], or a position
//! summary (docs/FORMATS.md section 2) calibrated by the one rule
//! ([`super::calibration`]); each station solved by [`crate::core::compass::solve_station`].

use super::calibration::{self, Applied};
use super::error::{Error, Result};
use super::ingest::{ingest, IngestOptions};
use super::input::{Input, Kind};
use super::{CompassSettings, LogFacts, Progress, Sources, Tau};
use crate::core::compass::{solve_station, CompassOptions, Method, StationSolution};
use crate::core::earth::{normal_gravity_mps2, Site};
use crate::core::sample::{Sample, StationPositions};
use crate::core::sensor::{Calibration, SensorSpec};
use crate::core::stations::FinderOptions;
use crate::io::meta::Metadata;

/// One input's compassing (or continuous run, in the same shape): where, how, the
/// stations' answers, and the facts of the reading.
#[derive(Debug, Clone)]
pub struct Compassed {
    pub file: String,
    pub metadata: Metadata,
    pub site: Site,
    pub method: Method,
    pub solutions: Vec<StationSolution>,
    /// Raw-log facts when the input was a log (records, rejected rows).
    pub records: Option<u64>,
    pub rejected_rows: u64,
    /// A continuous run's drift closures at its later point stations (empty otherwise).
    pub drift_closures: Vec<crate::core::continuous::Closure>,
    /// What the reading found besides the answers (for the report and the notes).
    pub facts: LogFacts,
}

/// A compassing input read, calibrated and split into stations, before solving.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub file: String,
    pub metadata: Metadata,
    pub stations: Vec<StationPositions>,
    pub records: Option<u64>,
    pub rejected_rows: u64,
    /// The calibration applied (given or named by the input's metadata), and why.
    pub applied: Applied,
    /// Raw logs: the time span, s, and the sample rate, Hz.
    pub time_span_s: Option<(f64, f64)>,
    pub sample_rate_hz: Option<f64>,
    /// The input's identity, from the one reading.
    pub identity: super::input::Identity,
}

impl Loaded {
    /// The calibration applied, if any.
    pub fn calibration(&self) -> Option<&Calibration> {
        self.applied.calibration.as_ref()
    }
}

/// The first half of [`compass`]: reads `input` (a raw log through ingest, or a position
/// summary, calibrated unless it says `calibrated = yes`) into stations.
pub fn load_stations(
    input: Input,
    settings: &CompassSettings,
    sources: &Sources,
    progress: &mut dyn FnMut(Progress),
) -> Result<Loaded> {
    let file = input.name.clone();
    match input.kind {
        Kind::PositionSummary => {
            let path = input.path.clone();
            let (reader, identity) = input.into_reader();
            let (metadata, mut stations) = crate::io::positions::read_positions(reader, &file)?;
            let applied = calibration::choose(&file, path.as_deref(), &metadata, sources.calibration.as_deref())?;
            if let Some(c) = &applied.calibration {
                calibrate_positions(&mut stations, c);
            }
            Ok(Loaded {
                file,
                metadata,
                stations,
                records: None,
                rejected_rows: 0,
                applied,
                time_span_s: None,
                sample_rate_hz: None,
                identity,
            })
        }
        Kind::Log { .. } => {
            let opts = IngestOptions {
                calibration: sources.calibration.clone(),
                skip_bad_rows: settings.skip_bad_rows,
                finder: FinderOptions {
                    tau_s: settings.tau_s,
                    ..FinderOptions::default()
                },
            };
            let ing = ingest(input, &opts, progress)?;
            Ok(Loaded {
                time_span_s: Some((ing.t_first_s, ing.t_last_s)),
                sample_rate_hz: Some(ing.sample_rate_hz).filter(|&hz| hz > 0.0),
                file,
                metadata: ing.metadata,
                stations: ing.stations,
                records: Some(ing.records),
                rejected_rows: ing.rejected_rows,
                applied: ing.applied,
                identity: ing.identity,
            })
        }
    }
}

/// The sensor specification of `settings` (its file, or the built-in one).
pub fn sensor_spec(settings: &CompassSettings) -> Result<SensorSpec> {
    Ok(match &settings.sensor {
        Some(p) => crate::io::sensor_file::read_sensor_file(p)?.spec(),
        None => SensorSpec::default(),
    })
}

/// The averaging time compassing assumes where a position's length is not known: the
/// caller's, else the input's `tau_s` metadata, else [`crate::core::sensor::DEFAULT_TAU_S`].
pub fn tau_of(settings: &CompassSettings, metadata: &Metadata, file: &str) -> Result<Tau> {
    Ok(match (settings.tau_s, metadata.get_f64("tau_s", file)?) {
        (Some(t), _) => Tau {
            s: t,
            source: super::TauSource::Given,
        },
        (None, Some(t)) => Tau {
            s: t,
            source: super::TauSource::Metadata,
        },
        (None, None) => Tau {
            s: crate::core::sensor::DEFAULT_TAU_S,
            source: super::TauSource::Default,
        },
    })
}

/// Reads `input` (log or position summary), finds and solves its stations.
pub fn compass(
    input: Input,
    settings: &CompassSettings,
    sources: &Sources,
    progress: &mut dyn FnMut(Progress),
) -> Result<Compassed> {
    // k sigmas of a check: NaN or infinity would pass everything, 0 or less fail it all.
    if !(settings.qc_sigmas.is_finite() && settings.qc_sigmas > 0.0) {
        return Err(Error::Refused(format!(
            "--qc-sigmas {}: must be a finite number > 0",
            settings.qc_sigmas
        )));
    }
    let loaded = load_stations(input, settings, sources, progress)?;
    let site = site_of(&loaded.metadata, sources.latitude_deg, &loaded.file)?;
    let tau = tau_of(settings, &loaded.metadata, &loaded.file)?;
    let opts = CompassOptions {
        method: settings.method,
        spec: sensor_spec(settings)?,
        default_tau_s: tau.s,
        vertical_rad: settings.vertical_rad,
        gyro_axis: loaded
            .calibration()
            .map(Calibration::gyro_axis)
            .unwrap_or_else(nalgebra::Vector3::x),
        qc_sigmas: settings.qc_sigmas,
    };
    let solutions = loaded
        .stations
        .iter()
        .map(|st| solve_station(st, &site, &opts))
        .collect();
    let windows_s = loaded
        .stations
        .iter()
        .flat_map(|st| &st.positions)
        .filter_map(|p| p.duration_s)
        .collect();
    Ok(Compassed {
        facts: LogFacts {
            time_span_s: loaded.time_span_s,
            sample_rate_hz: loaded.sample_rate_hz,
            windows_s,
            tau,
            calibration: loaded.applied,
            identity: Some(loaded.identity),
            ..LogFacts::default()
        },
        file: loaded.file,
        metadata: loaded.metadata,
        site,
        method: settings.method,
        solutions,
        drift_closures: Vec::new(),
        records: loaded.records,
        rejected_rows: loaded.rejected_rows,
    })
}

/// The site of a survey: latitude from the caller (`--latitude`) or the file's
/// `latitude_deg`, gravity from `gravity_mps2` or WGS-84 normal gravity.
pub fn site_of(meta: &Metadata, latitude_deg: Option<f64>, file: &str) -> Result<Site> {
    let lat = match latitude_deg.or(meta.latitude_deg(file)?) {
        Some(l) if (-90.0..=90.0).contains(&l) => l,
        Some(l) => return Err(Error::Refused(format!("{file}: latitude {l} deg is outside [-90, 90]"))),
        None => {
            return Err(Error::Refused(format!(
                "{file}: no latitude: the file has no `latitude_deg` and --latitude was not given"
            )))
        }
    };
    let lat_rad = lat.to_radians();
    let g = meta
        .get_f64("gravity_mps2", file)?
        .unwrap_or_else(|| normal_gravity_mps2(lat_rad));
    Ok(Site {
        latitude_rad: lat_rad,
        gravity_mps2: g,
    })
}

/// Applies a calibration to averaged positions (the corrections are linear, so the
/// calibrated average is the average of calibrated samples).
fn calibrate_positions(stations: &mut [StationPositions], cal: &Calibration) {
    for st in stations {
        for p in &mut st.positions {
            let mut s = Sample {
                t_s: p.t_s,
                depth_m: None,
                frame_rad: p.frame_rad,
                gyro_rps: p.gyro_rps,
                accel_mps2: p.accel_mps2,
                temp_c: None,
            };
            cal.apply(&mut s);
            p.gyro_rps = s.gyro_rps;
            p.accel_mps2 = s.accel_mps2;
            p.frame_rad = s.frame_rad;
        }
    }
}
