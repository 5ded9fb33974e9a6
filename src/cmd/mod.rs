//! The command line: one file per subcommand (its arguments, help and `run`), and the
//! options they share (docs/CLI.md).

pub mod allan;
pub mod budget;
pub mod compare;
pub mod compass;
pub mod completions;
pub mod continuous;
pub mod device;
pub mod ingest;
pub mod listing;
pub mod man;
pub mod north;
pub mod schema;
pub mod signal;
pub mod simulate;
pub mod survey;
pub mod trajectory;
pub mod values;

pub use listing::LengthArgs;

use crate::io::output::Guard;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(name = "gyrosurvey", version, about = "Survey processor for a single-axis MEMS gyro-inclinometer", long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The whole chain: ingest, compass, trajectory, QC.
    Survey(survey::Args),
    /// Validate a raw log, apply calibration, find point stations.
    Ingest(ingest::Args),
    /// Point compassing from a raw log or a *.positions.csv.
    Compass(compass::Args),
    /// Continuous-mode azimuth integration to stations.
    Continuous(continuous::Args),
    /// Coordinates (north, east, TVD) from measured depth, inclination, azimuth.
    Trajectory(trajectory::Args),
    /// Two surveys of one hole at common depths: differences, tolerances, verdict.
    Compare(compare::Args),
    /// Allan deviation and noise terms of one column.
    Allan(allan::Args),
    /// Error budget: per station and along the well; Monte Carlo.
    Budget(budget::Args),
    /// The probe over a serial line: info, station, stream, emulate.
    #[command(subcommand)]
    Device(device::Which),
    /// Synthetic probe logs with known truth.
    #[command(subcommand)]
    Simulate(simulate::Which),
    /// The completion script of a shell (bash, zsh, fish, powershell, elvish), on stdout.
    Completions(completions::Args),
    /// The manual page (roff), on stdout: `gyrosurvey man | man -l -`.
    Man(man::Args),
    /// The JSON Schema of a command's `--format json` output, on stdout (no name: the list).
    Schema(schema::Args),
}

/// The output form every computing command offers (docs/CLI.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// Aligned columns for people.
    #[default]
    Table,
    /// Comma-separated, one header line, unit-suffixed column names.
    Csv,
    /// One JSON document, unit-suffixed keys.
    Json,
}

/// Options every computing command takes (docs/CLI.md). `F` is what `--format` takes: [`Format`],
/// or a command's own superset of it that has `table` too (`trajectory` adds `las` and
/// `witsml`), so that every other command refuses those values as a usage error.
#[derive(Debug, Clone, clap::Args)]
pub struct Common<F = Format>
where
    F: clap::ValueEnum + Clone + Send + Sync + 'static,
{
    /// Output form: table for people, the others for programs.
    #[arg(long, value_enum, default_value = "table")]
    pub format: F,
    /// Write there (atomically) instead of stdout (`-`: stdout).
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Latitude in degrees (north positive); overrides the log's `latitude_deg`.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = values::within(-90.0, 90.0, "deg"))]
    pub latitude: Option<f64>,
    /// A calibration file (*.cal.json, docs/FORMATS.md section 4).
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
    /// No progress bars or notes on stderr.
    #[arg(short, long)]
    pub quiet: bool,
}

impl<F> Common<F>
where
    F: clap::ValueEnum + Clone + Send + Sync + 'static,
{
    /// Where the site and the calibration come from besides the input.
    pub fn sources(&self) -> crate::survey::Sources {
        crate::survey::Sources {
            latitude_deg: self.latitude,
            calibration: self.calibration.clone(),
        }
    }
}

impl<F> Common<F>
where
    F: clap::ValueEnum + Clone + Send + Sync + 'static,
{
    /// The guard of the command's outputs ([`Guard`]) with what these options name: `-o`
    /// and `--calibration` (an input even where the command ignores it).
    pub fn guard(&self) -> Guard {
        let mut g = Guard::new();
        g.maybe_output(self.output.as_ref(), "the -o output of this command")
            .maybe_input(self.calibration.as_ref(), "the --calibration file of this command");
        g
    }
}

/// Adds to `guard` the calibration that the metadata of `file` named, if that is where
/// `applied` came from: an input found only by reading the log, checked before any output
/// is created.
pub fn guard_metadata_calibration(guard: &mut Guard, applied: &crate::survey::calibration::Applied, file: &str) {
    guard.maybe_input(
        applied.named_by_metadata(),
        format!("the calibration that the metadata of {file} names (an input of this command)"),
    );
}

/// The role of `--sensor` in a [`Guard`].
pub const SENSOR_FILE: &str = "the --sensor file of this command";

/// A progress callback that draws a bar on stderr (hidden when stderr is not a terminal,
/// or `quiet`), and the notes of a result printed the same way.
pub fn progress(quiet: bool) -> impl FnMut(crate::survey::Progress) {
    let mut bar: Option<indicatif::ProgressBar> = None;
    move |p: crate::survey::Progress| {
        if p.finished {
            if let Some(b) = bar.take() {
                b.finish_and_clear();
            }
            return;
        }
        let b = bar.get_or_insert_with(|| progress_bar(p.total_bytes.unwrap_or(0), quiet, p.what));
        b.set_position(p.done_bytes);
    }
}

/// `--tie-in` as given, in the length unit of the command's input (`MD,N,E,TVD`, or the
/// full tie-on `MD,INC,AZI,TVD,N,E` with the hole's direction there, angles in degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TieInArg {
    pub md: f64,
    pub north: f64,
    pub east: f64,
    pub tvd: f64,
    /// Inclination and azimuth, deg (the six-number form).
    pub direction_deg: Option<(f64, f64)>,
}

impl TieInArg {
    /// The tie-in in metres and radians, the numbers read in `unit`.
    pub fn in_unit(self, unit: crate::io::stations_file::LengthUnit) -> crate::core::trajectory::TieIn {
        let k = unit.metres();
        crate::core::trajectory::TieIn {
            md_m: self.md * k,
            north_m: self.north * k,
            east_m: self.east * k,
            tvd_m: self.tvd * k,
            direction_rad: self.direction_deg.map(|(i, a)| (i.to_radians(), a.to_radians())),
        }
    }
}

/// Parses `--tie-in`: four numbers `MD,N,E,TVD` or six `MD,INC,AZI,TVD,N,E` (the order of a
/// survey listing's tie-on line), finite, the inclination within [0, 180] deg and the
/// azimuth within [-360, 360] deg.
pub fn parse_tie_in(s: &str) -> Result<TieInArg, String> {
    let v = s.split(',').map(values::finite).collect::<Result<Vec<f64>, String>>()?;
    match v[..] {
        [md, north, east, tvd] => Ok(TieInArg {
            md,
            north,
            east,
            tvd,
            direction_deg: None,
        }),
        [md, inc, azi, tvd, north, east] => {
            if !(0.0..=180.0).contains(&inc) {
                return Err(format!("the inclination `{inc}` must be within [0, 180] deg"));
            }
            if !(-360.0..=360.0).contains(&azi) {
                return Err(format!("the azimuth `{azi}` must be within [-360, 360] deg"));
            }
            Ok(TieInArg {
                md,
                north,
                east,
                tvd,
                direction_deg: Some((inc, azi)),
            })
        }
        _ => Err(format!(
            "expected four numbers MD,N,E,TVD or six MD,INC,AZI,TVD,N,E, got {}",
            v.len()
        )),
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Survey(a) => survey::run(a),
        Command::Ingest(a) => ingest::run(a),
        Command::Compass(a) => compass::run(a),
        Command::Continuous(a) => continuous::run(a),
        Command::Trajectory(a) => trajectory::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Allan(a) => allan::run(a),
        Command::Budget(a) => budget::run(a),
        Command::Device(w) => device::run(w),
        Command::Simulate(w) => simulate::run(w),
        Command::Completions(a) => completions::run(a),
        Command::Man(a) => man::run(a),
        Command::Schema(a) => schema::run(a),
    }
}

/// A progress bar on stderr, hidden when stderr is not a terminal or `quiet` is set.
pub fn progress_bar(len: u64, quiet: bool, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(len);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {bytes}/{total_bytes} ({bytes_per_sec}, {eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

/// Prints a note on stderr unless quiet.
pub fn note(quiet: bool, msg: impl std::fmt::Display) {
    if !quiet {
        eprintln!("note: {msg}");
    }
}
