//! `gyrosurvey continuous LOG`: continuous-mode azimuth integration to stations every
//! `--step-m` of depth (METHOD.md section 5; the algorithm is in
//! [`crate::core::continuous`]). The log is streamed (memory does not grow with it); the
//! output has the shape of `compass` (CLI.md), so its CSV feeds `trajectory`. Degenerate
//! sections are named in `qc` (`near_vertical`, `frame_off_apsidal`, `depth_reversal`,
//! `gap`, `closure`), never written as NaN; point stations' own rows carry `point_station`.
//!
//! ```text
//! gyrosurvey continuous run.csv --step-m 10 --format csv -o run.stations.csv
//! ```

use super::compass::{site_of, write_solutions, Compassed, SolveArgs};
use super::Common;
use crate::core::compass::{CompassOptions, StationSolution};
use crate::core::continuous::{ContinuousOptions, ContinuousProcessor, ContinuousResult, ContinuousStation};
use crate::core::earth::Site;
use crate::core::stations::FinderOptions;
use crate::io::calibration::read_calibration;
use crate::io::log_reader::{open_log, ReadOptions};
use crate::io::output::{emit, ensure_not_input};
use crate::units::{dph_to_rps, rps_to_dph, wrap_360};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A raw continuous-mode log (*.csv, *.jsonl): a point station, then the run.
    pub log: PathBuf,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub solve: SolveArgs,
    #[command(flatten)]
    pub common: Common,
}

/// The options of continuous processing (`continuous`; `survey` uses their defaults).
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Station spacing along measured depth, m.
    #[arg(long, value_name = "M", default_value_t = 10.0)]
    pub step_m: f64,
    /// Start from this azimuth, deg, instead of the start station's (its bias is still used).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub initial_azimuth: Option<f64>,
    /// Use a point station ending the run to estimate the gyro's drift over the run from
    /// the azimuth mismatch and redistribute it.
    #[arg(long)]
    pub closure: bool,
    /// Do not remove the accelerometer x, y biases found at the start station (the paper's
    /// processing).
    #[arg(long)]
    pub no_station_accel_bias: bool,
    /// Below this inclination the azimuth is held (flag `near_vertical`), deg.
    #[arg(long, value_name = "DEG", default_value_t = 3.0)]
    pub min_inclination_deg: f64,
    /// Drift the start station cannot see, for the predicted sigma, deg/h (1 sigma).
    #[arg(long, value_name = "DPH", default_value_t = 0.1 / 3.0)]
    pub residual_drift_dph: f64,
    /// Averaging block and integration step, s.
    #[arg(long, value_name = "S", default_value_t = 0.1)]
    pub block_s: f64,
}

impl Default for RunArgs {
    fn default() -> Self {
        let d = ContinuousOptions::default();
        RunArgs {
            step_m: d.step_m,
            initial_azimuth: None,
            closure: false,
            no_station_accel_bias: false,
            min_inclination_deg: d.min_inclination_rad.to_degrees(),
            residual_drift_dph: rps_to_dph(d.residual_drift_rps),
            block_s: d.block_s,
        }
    }
}

pub fn run(args: Args) -> Result<()> {
    if let Some(out) = &args.common.output {
        ensure_not_input(out, &[&args.log])?;
    }
    let c = continuous_file(&args.log, &args.run, &args.solve, &args.common)?;
    emit(args.common.output.as_deref(), |w| {
        write_solutions(w, args.common.format, &c)
    })
}

/// True when the log's metadata says `mode = continuous`.
pub fn is_continuous_log(path: &Path) -> bool {
    let Ok(f) = std::fs::File::open(path) else {
        return false;
    };
    let mut r = std::io::BufReader::new(f);
    crate::io::meta::read_metadata(&mut r, &path.display().to_string()).is_ok_and(|(m, _)| {
        m.get("mode")
            .is_some_and(|v| v.trim().eq_ignore_ascii_case("continuous"))
    })
}

/// Processes one continuous log into the compass shape: one [`StationSolution`] per
/// depth station (no earth-rate terms; `qc` carries the flags).
pub fn continuous_file(path: &Path, run: &RunArgs, solve: &SolveArgs, common: &Common) -> Result<Compassed> {
    for (what, v, min) in [("--step-m", run.step_m, 0.0), ("--block-s", run.block_s, 0.0)] {
        if !(v.is_finite() && v > min) {
            bail!("{what} {v}: must be a finite number > 0");
        }
    }
    let file = path.display().to_string();
    let mut reader = open_log(
        path,
        ReadOptions {
            skip_bad_rows: solve.skip_bad_rows,
        },
    )?;
    let metadata = reader.header().metadata.clone();
    let site = site_of(&metadata, common.latitude, &file)?;
    let calibration = match (&common.calibration, metadata.get("calibration")) {
        (Some(p), _) => read_calibration(p)?,
        (None, Some(rel)) => read_calibration(&super::compass::sibling(path, rel))
            .with_context(|| format!("{file}: the calibration its metadata names"))?,
        _ => Default::default(),
    };
    let spec = match &solve.sensor {
        Some(p) => crate::io::sensor_file::read_sensor_file(p)?.spec(),
        None => Default::default(),
    };
    let tau_s = match solve.tau {
        Some(t) => Some(t),
        None => metadata.get_f64("tau_s", &file)?,
    };
    let opts = ContinuousOptions {
        step_m: run.step_m,
        block_s: run.block_s,
        min_inclination_rad: run.min_inclination_deg.to_radians(),
        initial_azimuth_rad: run.initial_azimuth.map(f64::to_radians),
        station_accel_bias: !run.no_station_accel_bias,
        closure: run.closure,
        residual_drift_rps: dph_to_rps(run.residual_drift_dph),
        compass: CompassOptions {
            method: solve.method,
            spec,
            default_tau_s: tau_s.unwrap_or(40.0),
            vertical_rad: solve.vertical_deg.to_radians(),
            gyro_axis: calibration.gyro_axis(),
            qc_sigmas: solve.qc_sigmas,
        },
        finder: FinderOptions {
            tau_s,
            ..Default::default()
        },
        calibration,
        ..Default::default()
    };
    let mut proc = ContinuousProcessor::new(site, opts);
    let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    let bar = super::progress_bar(size, common.quiet, "continuous");
    while let Some(s) = reader.next_sample()? {
        proc.push(&s);
        if reader.rows_read() % (1 << 16) == 0 {
            bar.set_position(reader.bytes_read());
        }
    }
    bar.finish_and_clear();
    let res = proc
        .finish()
        .with_context(|| format!("{file}: continuous processing"))?;
    notes(&file, &res, common.quiet);
    Ok(Compassed {
        file,
        metadata,
        site,
        method: solve.method,
        solutions: res
            .stations
            .iter()
            .enumerate()
            .map(|(i, s)| solution(i + 1, s, &site, solve))
            .collect(),
        drift_closures: res.closures.clone(),
        records: Some(reader.rows_read()),
        rejected_rows: reader.rows_skipped(),
    })
}

/// The start station and the closures, on stderr.
fn notes(file: &str, res: &ContinuousResult, quiet: bool) {
    if let Some(s) = res.point_stations.first() {
        super::note(
            quiet,
            format!(
                "{file}: start station at md {:.2} m: azimuth {} deg, bias {} deg/h; {} point stations in all",
                s.md_m,
                s.azimuth_rad
                    .map_or("-".into(), |a| format!("{:.3}", wrap_360(a.to_degrees()))),
                s.bias_rps.map_or("-".into(), |b| format!("{:.3}", rps_to_dph(b))),
                res.point_stations.len()
            ),
        );
    }
    for c in &res.closures {
        super::note(
            quiet,
            format!(
                "{file}: closure at md {:.2} m: mismatch {:.4} deg, drift {:.4} deg/h redistributed",
                c.md_m,
                c.mismatch_rad.to_degrees(),
                rps_to_dph(c.drift_rps)
            ),
        );
    }
}

/// A depth station in the compass shape.
fn solution(station: usize, s: &ContinuousStation, site: &Site, solve: &SolveArgs) -> StationSolution {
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
            .map(|f| f.name().to_string())
            .chain((!s.sigma_azimuth_rad.is_finite()).then(|| "unbounded".to_string()))
            .collect(),
        ..StationSolution::empty(station, s.md_m, solve.method, site)
    }
}
