//! The survey report (`gyrosurvey survey LOG... --report FILE.html`): one
//! self-contained HTML page that states what an operator's survey program asks a report to
//! state, with its plots inline as SVG. No script, no style sheet, font or image from
//! elsewhere: the page carries a Content-Security-Policy that forbids every fetch.
//!
//! The command gathers the facts ([`LogReport`], one per log: the compassing, the
//! trajectory, the covariances, and what files and settings they came from); this module
//! only presents them. Where each item comes from is in docs/REPORT.md.
//!
//! - [`facts`]: file identities (size, CRC-32, time), the date, the running speed of a
//!   continuous run from the log.
//! - [`model`]: this probe's error model for the ellipses and the covariance of every station.
//! - `sections`: one function per item of the report; `plots`: the four plots; `html`: the
//!   page's building blocks.
//!
//! Every section has an id, `log<N>-<item>` for the N-th log (from 1), that the table of
//! contents links to and the tests look for: see [`ITEMS`].

pub mod error;
pub mod facts;
pub mod gather;
mod html;
pub mod model;
mod plots;
mod sections;

pub use crate::survey::Running;
pub use facts::FileId;

use crate::core::budget::ipm::StationCovariance;
use crate::core::budget::model::ModelSpec;
use crate::core::compass::{Method, StationSolution};
use crate::core::earth::Site;
use crate::core::north::North;
use crate::core::qc::{Flag, RepeatOptions};
use crate::core::sensor::Acquisition;
use crate::core::trajectory::{Datum, TieIn, TrajectoryPoint};
use crate::io::meta::Metadata;
use crate::survey::{QcSummary, RepeatRow};
pub use error::{Error, Result};

/// The items of a log's part of the report, by section id suffix, with their headings, in
/// page order: how the survey was made, the plots and the QC, then the listings. Each
/// log's part has every one (an item that does not apply says so).
pub const ITEMS: [(&str, &str); 17] = [
    ("identification", "Well and run identification"),
    ("probe", "Probe and calibration"),
    ("mode", "Survey mode and processing"),
    ("latitude", "Latitude, earth rate and gravity"),
    ("north-reference", "North reference"),
    ("depth-reference", "Depth reference, datum and tie-on"),
    ("running-speed", "Running speed"),
    ("averaging-time", "Averaging time"),
    ("plot-plan", "Plan view"),
    ("plot-section", "Vertical section"),
    ("plot-inclination-azimuth", "Inclination and azimuth against depth"),
    ("plot-earth-rate", "Earth-rate check against depth"),
    ("qc", "QC summary"),
    ("repeatability", "Repeatability"),
    ("stations", "Station listing"),
    ("trajectory", "Trajectory listing"),
    ("ellipses", "Error ellipses"),
];

/// How the survey was run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Five-position stations at rest (docs/METHOD.md sections 3-4).
    Point,
    /// The probe running with the gyro in the apsidal plane (docs/METHOD.md section 5).
    Continuous,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Point => "point",
            Mode::Continuous => "continuous",
        }
    }
}

/// A file of settings the survey used, and its contents as written (key, value).
#[derive(Debug, Clone, PartialEq)]
pub struct SettingsFile {
    pub file: FileId,
    /// How it was chosen (`--calibration`, the log's `calibration` metadata, ...).
    pub source: String,
    pub values: Vec<(String, String)>,
}

/// The sensor specification behind the predicted sigmas, the QC tolerances and the error
/// model: a file, or the built-in default; its values in data-sheet units either way.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    pub file: Option<FileId>,
    pub values: Vec<(String, String)>,
}

/// The averaging time of the point stations.
///
/// # Units
/// Seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Averaging {
    /// What the stations had to hold (positions shorter are flagged `short_position`).
    pub nominal_tau_s: f64,
    /// Where `nominal_tau_s` came from.
    pub source: String,
    /// Every position's measured averaging window (empty where the input does not say).
    pub windows_s: Vec<f64>,
}

/// The position covariances behind the ellipses, or why there are none.
#[derive(Debug, Clone)]
pub enum Ellipses {
    Computed {
        model: ModelSpec,
        /// The timing the model was derived at (the stations' median window as `tau_s`).
        acquisition: Acquisition,
        /// Per station (as `LogReport::solutions`), None for stations off the path.
        covariances: Vec<Option<StationCovariance>>,
    },
    Unavailable(String),
}

/// A log's listing conventions, as the command resolved them from its options and the
/// log's metadata: the north reference, the depth reference and the datum.
#[derive(Debug, Clone)]
pub struct Conventions {
    pub north: North,
    pub depth_reference: Option<String>,
    pub datum: Option<Datum>,
}

/// Everything the report states about one log.
#[derive(Debug, Clone)]
pub struct LogReport {
    pub log: FileId,
    pub metadata: Metadata,
    pub mode: Mode,
    pub method: Method,
    pub site: Site,
    /// Where the latitude and the expected gravity came from.
    pub latitude_source: String,
    pub gravity_source: String,
    pub records: Option<u64>,
    pub rejected_rows: u64,
    /// First and last time stamp of the log, s.
    pub time_span_s: Option<(f64, f64)>,
    /// From the time stamps, Hz.
    pub sample_rate_hz: Option<f64>,
    pub sensor: Sensor,
    pub calibration: Option<SettingsFile>,
    /// What the report says about the calibration (applied from where, or why none).
    pub calibration_note: String,
    /// The QC multiple: a per-station check fails beyond this many predicted sigmas.
    pub qc_sigmas: f64,
    /// Processing settings by name (method, vertical threshold, continuous options).
    pub settings: Vec<(String, String)>,
    pub tie_in: Option<TieIn>,
    /// The north the report's azimuths and north/east offsets refer to (`survey --north`).
    pub north: North,
    /// What the depths are measured from (RKB, DF, GL ...), where stated.
    pub depth_reference: Option<String>,
    /// The depth reference's elevation above mean sea level, where known (TVDSS).
    pub datum: Option<Datum>,
    /// Azimuth of the vertical section, rad, true north.
    pub vs_azimuth_rad: f64,
    /// Continuous mode: how fast the probe ran.
    pub running: Option<Running>,
    pub averaging: Averaging,
    pub solutions: Vec<StationSolution>,
    /// Per solution, its trajectory point (None: unsolved, off the path).
    pub points: Vec<Option<TrajectoryPoint>>,
    pub ellipses: Ellipses,
    /// The survey's QC counts (as `survey` prints them).
    pub qc_summary: QcSummary,
    pub repeat_options: RepeatOptions,
    pub repeats: Vec<RepeatRow>,
    /// Continuous mode: the run's point stations compassed on their own (their earth-rate
    /// and gravity checks); empty in point mode, where the stations are these.
    pub point_checks: Vec<StationSolution>,
}

impl LogReport {
    /// A true azimuth (rad) in the report's north, deg in [0, 360).
    pub fn azimuth_deg(&self, true_rad: f64) -> f64 {
        self.north.reference.azimuth_deg(true_rad)
    }

    /// True north and east offsets (m) in the report's north.
    pub fn north_east(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        self.north.reference.north_east(north_m, east_m)
    }

    /// Per station its covariance (empty when the model is unavailable).
    pub fn covariances(&self) -> &[Option<StationCovariance>] {
        match &self.ellipses {
            Ellipses::Computed { covariances, .. } => covariances,
            Ellipses::Unavailable(_) => &[],
        }
    }

    /// The error model's name as the report gives it.
    pub fn model_name(&self) -> String {
        match &self.ellipses {
            Ellipses::Computed { model, .. } => {
                let short = model.metadata.get("short_name").and_then(|v| v.as_str()).unwrap_or("");
                format!("this probe's {} error model {short}", self.mode.name())
            }
            Ellipses::Unavailable(_) => "no error model".into(),
        }
    }
}

/// The stations whose earth-rate and gravity checks the report shows: the survey's own in
/// point mode, the run's point stations in continuous mode.
pub fn checks(r: &LogReport) -> &[StationSolution] {
    match r.mode {
        Mode::Point => &r.solutions,
        Mode::Continuous => &r.point_checks,
    }
}

/// A station's failed checks (the row markers of continuous runs are not failures).
pub fn failed_checks(s: &StationSolution) -> impl Iterator<Item = Flag> + '_ {
    s.qc.iter().copied().filter(|q| q.is_failure())
}

/// One line of the sign-off block: who, and when they signed (blank lines where not given,
/// to sign on paper).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Signature {
    pub name: Option<String>,
    /// As given (`YYYY-MM-DD`).
    pub date: Option<String>,
}

/// The report's approval block: prepared, checked and approved.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SignOff {
    pub prepared: Signature,
    pub checked: Signature,
    pub approved: Signature,
}

/// The whole report.
#[derive(Debug, Clone)]
pub struct Report {
    /// When it was made, `YYYY-MM-DD HH:MM:SS UTC`.
    pub generated_utc: String,
    /// The command that made it: the program's name and its arguments as typed (never
    /// the path of the binary).
    pub command_line: String,
    pub sign_off: SignOff,
    pub logs: Vec<LogReport>,
}

/// The report as one HTML document.
pub fn render(report: &Report) -> Result<String> {
    sections::page(report)
}

/// The section id of `item` (an [`ITEMS`] suffix) for the `n`-th log (from 1).
pub fn item_id(n: usize, item: &str) -> String {
    format!("log{n}-{item}")
}
