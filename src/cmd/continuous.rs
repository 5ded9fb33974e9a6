//! `gyrosurvey continuous LOG`: continuous-mode azimuth integration to stations every
//! `--step-m` of depth (docs/METHOD.md section 5; the algorithm is in
//! [`crate::core::continuous`]). The log is streamed (memory does not grow with it); the
//! output has the shape of `compass` (docs/CLI.md), so its CSV feeds `trajectory`. Degenerate
//! sections are named in `qc` (`near_vertical`, `frame_off_apsidal`, `depth_reversal`,
//! `gap`, `closure`), never written as NaN; point stations' own rows carry `point_station`.
//!
//! ```text
//! gyrosurvey continuous run.csv --step-m 10 --format csv -o run.stations.csv
//! ```

use super::compass::{write_solutions, Compassed, SolveArgs};
use super::Common;
use crate::core::continuous::ContinuousOptions;
use crate::io::output::emit;
use crate::survey::{Input, RunSettings};
use crate::units::{dph_to_rps, rps_to_dph};
use anyhow::Result;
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
    pub length: super::LengthArgs,
    #[command(flatten)]
    pub north: super::north::NorthArgs,
    #[command(flatten)]
    pub common: Common,
}

/// The options of continuous processing (`continuous`; `survey` uses their defaults).
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Station spacing along measured depth, m.
    #[arg(long, value_name = "M", default_value_t = 10.0, value_parser = super::values::above(0.0, 1000.0, "m"))]
    pub step_m: f64,
    /// Start from this azimuth, deg, instead of the start station's (its bias is still used).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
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
    #[arg(long, value_name = "DEG", default_value_t = 3.0, value_parser = super::values::within(0.0, 90.0, "deg"))]
    pub min_inclination_deg: f64,
    /// Drift the start station cannot see, for the predicted sigma, deg/h (1 sigma).
    #[arg(long, value_name = "DPH", default_value_t = 0.1 / 3.0, value_parser = super::values::within(0.0, 1000.0, "deg/h"))]
    pub residual_drift_dph: f64,
    /// Averaging block and integration step, s.
    #[arg(long, value_name = "S", default_value_t = 0.1, value_parser = super::values::above(0.0, 60.0, "s"))]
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
    let mut guard = args.common.guard();
    guard
        .input(&args.log, "the log of this command")
        .maybe_input(args.solve.sensor.as_ref(), super::SENSOR_FILE)
        .check()?;
    let c = continuous_file(&args.log, &args.run, &args.solve, &args.common)?;
    super::guard_metadata_calibration(&mut guard, &c.facts.calibration, &c.file);
    guard.check()?;
    let north = args.north.resolve(
        &c.metadata,
        &c.file,
        Some(super::listing::latitude_deg(c.site.latitude_rad)),
    )?;
    let edge = super::listing::Edge {
        unit: args.length.or_input(crate::io::stations_file::LengthUnit::Metre),
        north: &north,
    };
    emit(args.common.output.as_deref(), |w| {
        write_solutions(w, args.common.format, &c, &edge)
    })
}

impl RunArgs {
    /// The library's run settings.
    pub fn settings(&self) -> RunSettings {
        RunSettings {
            step_m: self.step_m,
            initial_azimuth_rad: self.initial_azimuth.map(f64::to_radians),
            closure: self.closure,
            station_accel_bias: !self.no_station_accel_bias,
            min_inclination_rad: self.min_inclination_deg.to_radians(),
            residual_drift_rps: dph_to_rps(self.residual_drift_dph),
            block_s: self.block_s,
        }
    }
}

/// [`crate::survey::continuous::continuous`] of the file at `path` (`-`: standard input),
/// with a progress bar; its notes printed unless quiet.
pub fn continuous_file(path: &Path, run: &RunArgs, solve: &SolveArgs, common: &Common) -> Result<Compassed> {
    let input = Input::open(path)?;
    let c = crate::survey::continuous::continuous(
        input,
        &run.settings(),
        &solve.settings(),
        &common.sources(),
        &mut super::progress(common.quiet),
    )?;
    for n in &c.facts.notes {
        super::note(common.quiet, n);
    }
    Ok(c)
}
