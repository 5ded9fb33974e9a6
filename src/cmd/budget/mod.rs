//! `gyrosurvey budget`: error budgets (docs/CLI.md).
//!
//! One command, four questions, chosen by the options:
//!
//! | form | answers |
//! |---|---|
//! | `budget --stations FILE --model MODEL.json` | position covariance along the well (ISCWSA / SPE 90408), ellipses, sigma TVD |
//! | `budget --stations FILE` or `budget LOG` (with `--sensor`/`--allan`) | per-station azimuth and inclination sigmas of this probe, split by error source |
//! | `budget --sweep` | those sigmas against inclination, azimuth and latitude |
//! | `budget --monte-carlo N --stations FILE` | N simulated surveys through the real pipeline against truth, beside the analytic covariance |
//!
//! `--write-model FILE` writes this probe's error model (derived from `--sensor`) in the
//! model-file form, for `--model` and `trajectory --budget`.

mod covariance;
mod monte_carlo;
mod plot;
mod station;
mod units;

pub use covariance::CovarianceDoc;
pub use monte_carlo::MonteCarloDoc;
pub use station::{StationDoc, SweepDoc};

use crate::io::output::Guard;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A raw log (docs/FORMATS.md section 1): the per-station budget of its point stations.
    #[arg(value_name = "LOG")]
    pub log: Option<PathBuf>,
    /// A stations file (*.stations.csv): the well the budget is computed along.
    #[arg(long, value_name = "FILE")]
    pub stations: Option<PathBuf>,
    /// An error model (*.model.json, the SPE 90408 form), or `probe` for this probe's
    /// point-mode model derived from `--sensor` (a continuous run's model depends on the run:
    /// give a file written for it, such as data/models/probe-continuous.model.json).
    #[arg(long, value_name = "MODEL")]
    pub model: Option<String>,
    /// A sensor specification (*.sensor.json); default: the built-in MEMS specification.
    #[arg(long, value_name = "FILE")]
    pub sensor: Option<PathBuf>,
    /// An `allan --format json` result of the gyro: its deviation at tau replaces the
    /// sensor file's gyro noise.
    #[arg(long, value_name = "FILE")]
    pub allan: Option<PathBuf>,
    /// Averaging time per frame position, s (default: the sensor file's, else 40).
    #[arg(long, value_name = "S", value_parser = super::values::above(0.0, 3600.0, "s"))]
    pub tau: Option<f64>,
    /// Compassing method whose sigmas are budgeted: paper, closed or lsq.
    #[arg(long, default_value = "lsq")]
    pub method: String,
    /// Sigma against inclination, azimuth and latitude instead of a well.
    #[arg(long)]
    pub sweep: bool,
    /// Simulate N surveys of the well and process each through the real pipeline.
    #[arg(long, value_name = "N", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1_000_000))]
    pub monte_carlo: Option<usize>,
    /// Survey mode the Monte Carlo simulates (and `probe` models describe): point or continuous.
    #[arg(long, default_value = "point")]
    pub mode: String,
    /// Seed of the Monte Carlo (results are deterministic for a seed).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Monte Carlo: write each survey's raw log and read it back (slower; the default keeps
    /// the samples in memory, rounded as the log would round them: the same answers).
    #[arg(long)]
    pub through_log: bool,
    /// Monte Carlo: cable speed between point stations, or the running speed of a
    /// continuous run, m/s.
    #[arg(long, value_name = "MPS", default_value_t = 1.0, value_parser = super::values::above(0.0, 10.0, "m/s"))]
    pub speed: f64,
    /// Monte Carlo, continuous mode: a gyro bias shift at the run's start that the start
    /// station cannot see, deg/h (1 sigma; `simulate continuous --run-bias-shift-dph`).
    #[arg(long, value_name = "DPH", default_value_t = 0.0, value_parser = super::values::within(0.0, 1e4, "deg/h"))]
    pub run_bias_shift_dph: f64,
    /// Probability content of the printed ellipses (e.g. 0.95); default: 1-sigma axes.
    #[arg(long, value_name = "P", value_parser = super::values::level)]
    pub confidence: Option<f64>,
    /// Write this probe's error model (from `--sensor`, `--mode`) to FILE and stop.
    #[arg(long, value_name = "FILE")]
    pub write_model: Option<PathBuf>,
    /// `--sweep`: the base point's inclination, deg (default 30).
    #[arg(long, value_name = "DEG", value_parser = super::values::within(0.0, 180.0, "deg"))]
    pub inclination_deg: Option<f64>,
    /// `--sweep`: the base point's azimuth, deg (default 45).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
    pub azimuth_deg: Option<f64>,
    /// `--sweep`: the frame toolface, deg (default: unknown, the RMS over toolface).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
    pub toolface_deg: Option<f64>,
    /// Also draw the sigmas against measured depth to FILE (.svg or .png).
    #[arg(long, value_name = "FILE", value_parser = super::values::file_output)]
    pub plot: Option<PathBuf>,
    /// `--length-unit m|ft`: every length printed (depths, sigmas, ellipse axes,
    /// covariances in the unit squared); default: the stations file's unit (metres for a
    /// log).
    #[command(flatten)]
    pub length: super::LengthArgs,
    #[command(flatten)]
    pub common: super::Common,
}

/// Runs `budget` in the form its options choose (see the module table), and `--plot`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(path) = &args.plot {
        plot::check(&args, path)?;
    }
    let mut guard = guard(&args);
    guard.check()?;
    match args.plot.clone() {
        Some(path) => {
            let mut answer = None;
            run_form(&args, &mut guard, Some(&mut answer))?;
            let doc = answer.ok_or_else(|| anyhow::anyhow!("--plot: this form keeps no answer to draw"))?;
            plot::draw(&args, &doc, &path)
        }
        None => run_form(&args, &mut guard, None),
    }
}

/// The guard of every form's outputs (`-o`, `--plot`, `--write-model`) against every file
/// the options name, whichever form uses it.
fn guard(args: &Args) -> Guard {
    let model = args
        .model
        .as_deref()
        .filter(|m| !matches!(*m, "probe" | "probe-continuous"));
    let mut g = args.common.guard();
    g.maybe_output(args.plot.as_ref(), "the --plot output of this command")
        .maybe_output(args.write_model.as_ref(), "the --write-model output of this command")
        .maybe_input(args.log.as_ref(), "the log of this command")
        .maybe_input(args.stations.as_ref(), "the --stations file of this command")
        .maybe_input(args.sensor.as_ref(), super::SENSOR_FILE)
        .maybe_input(args.allan.as_ref(), "the --allan file of this command")
        .maybe_input(model, "the --model file of this command");
    g
}

/// Where a form leaves its JSON answer (the document `--format json` prints) for `--plot`:
/// the plot shows exactly the numbers the command computed, once.
pub(crate) type Answer<'a> = Option<&'a mut Option<serde_json::Value>>;

/// Writes a form's JSON answer into `answer`, when asked for one.
pub(crate) fn keep_answer(
    answer: Answer,
    write: impl FnOnce(&mut dyn std::io::Write) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    if let Some(slot) = answer {
        let mut buf = Vec::new();
        write(&mut buf)?;
        *slot = Some(serde_json::from_slice(&buf)?);
    }
    Ok(())
}

/// Runs the form the options choose; `guard` has been checked, and the per-station form of a
/// raw log checks it again with the calibration the log's metadata names.
fn run_form(args: &Args, guard: &mut Guard, answer: Answer) -> anyhow::Result<()> {
    if args.monte_carlo.is_some() {
        monte_carlo::run(args)
    } else if args.sweep {
        station::run_sweep(args)
    } else if args.write_model.is_some() {
        station::run_write_model(args)
    } else if args.model.is_some() {
        covariance::run(args, answer)
    } else {
        station::run(args, guard, answer)
    }
}
