//! The survey pipeline as a library: open and sniff an input once ([`input`]), choose its
//! calibration by the one rule ([`calibration`]), ingest ([`ingest`]), compass
//! ([`compass`]) or integrate a continuous run ([`continuous`]), decide ambiguous branches
//! from the survey around them, check repeated stations, and compute the trajectory.
//! No command line, no terminal: progress goes to a callback and notes come back in the
//! result, for the caller to show.
//!
//! ```no_run
//! use gyrosurvey::survey::{self, Input, Settings};
//! let input = Input::open(std::path::Path::new("data/demo-point.csv"))?;
//! let s = survey::run(input, &Settings::default(), &mut |_| {})?;
//! for (sol, p) in s.compassed.solutions.iter().zip(&s.points) {
//!     println!("{} {:?} {:?}", sol.md_m, sol.azimuth_rad, p.map(|p| p.tvd_m));
//! }
//! # Ok::<(), gyrosurvey::survey::Error>(())
//! ```

pub mod calibration;
pub mod compass;
pub mod continuous;
pub mod error;
pub mod ingest;
pub mod input;
pub mod monte_carlo;
pub mod speed;

pub use compass::Compassed;
pub use input::{Input, Kind};
pub use speed::{Running, SpeedMeter};

use crate::core::compass::{Method, StationSolution};
use crate::core::continuous::ContinuousOptions;
use crate::core::qc::{self, Flag, RepeatOptions, Verdict};
use crate::core::trajectory::{self, SurveyStation, TieIn, TrajectoryPoint};
pub use error::{Error, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// How stations are compassed.
///
/// # Units
/// `tau_s` seconds; angles radians.
#[derive(Debug, Clone, PartialEq)]
pub struct CompassSettings {
    pub method: Method,
    /// Sensor specification (*.sensor.json) for the predicted sigmas and QC tolerances;
    /// None: the built-in one.
    pub sensor: Option<PathBuf>,
    /// Averaging time per position: what a station must hold, and the tau of positions
    /// whose duration is not known. None: the input's `tau_s`, else
    /// [`crate::core::sensor::DEFAULT_TAU_S`].
    pub tau_s: Option<f64>,
    /// Below this inclination a station is vertical: no azimuth, the frame heading instead.
    pub vertical_rad: f64,
    /// QC fails beyond this many predicted sigmas: a finite number > 0 (else refused).
    pub qc_sigmas: f64,
    /// Skip (and count) rows that do not parse instead of stopping.
    pub skip_bad_rows: bool,
}

impl Default for CompassSettings {
    fn default() -> Self {
        CompassSettings {
            method: Method::Lsq,
            sensor: None,
            tau_s: None,
            vertical_rad: 0.3f64.to_radians(),
            qc_sigmas: 3.0,
            skip_bad_rows: false,
        }
    }
}

/// How a continuous run is integrated (docs/CONTINUOUS.md).
///
/// # Units
/// Metres, seconds, radians, rad/s.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// Station spacing along measured depth.
    pub step_m: f64,
    /// Start from this azimuth instead of the start station's (its bias is still used).
    pub initial_azimuth_rad: Option<f64>,
    /// Apply the closure at later point stations.
    pub closure: bool,
    /// Remove the accelerometer x, y biases found at the start station.
    pub station_accel_bias: bool,
    /// Below this inclination the azimuth is held (flag `near_vertical`).
    pub min_inclination_rad: f64,
    /// Drift the start station cannot see, for the predicted sigma (1 sigma).
    pub residual_drift_rps: f64,
    /// Averaging block and integration step.
    pub block_s: f64,
}

impl Default for RunSettings {
    fn default() -> Self {
        let d = ContinuousOptions::default();
        RunSettings {
            step_m: d.step_m,
            initial_azimuth_rad: None,
            closure: false,
            station_accel_bias: true,
            min_inclination_rad: d.min_inclination_rad,
            residual_drift_rps: d.residual_drift_rps,
            block_s: d.block_s,
        }
    }
}

/// Where the site and the calibration come from besides the input.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sources {
    /// Overrides the input's `latitude_deg`, deg.
    pub latitude_deg: Option<f64>,
    /// A calibration file (`--calibration`), applied by [`calibration::choose`]'s rule.
    pub calibration: Option<PathBuf>,
}

/// Everything a survey of one input is computed with.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Settings {
    pub compass: CompassSettings,
    /// Continuous logs (`mode = continuous`).
    pub run: RunSettings,
    pub sources: Sources,
    /// A known point of the well; None: vertical from MD 0 at the origin.
    pub tie_in: Option<TieIn>,
    /// Decides an ambiguous branch where no gyro-decided station lies around it, rad.
    pub azimuth_hint_rad: Option<f64>,
    /// Azimuth of the vertical section, rad; None: the closure direction at TD.
    pub vs_azimuth_rad: Option<f64>,
    pub repeat: RepeatOptions,
}

/// How far a reading has got.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    pub what: &'static str,
    pub done_bytes: u64,
    /// None where the input's length is not known (standard input).
    pub total_bytes: Option<u64>,
    pub finished: bool,
}

impl Progress {
    fn bytes(what: &'static str, done_bytes: u64, total_bytes: Option<u64>) -> Self {
        Progress {
            what,
            done_bytes,
            total_bytes,
            finished: false,
        }
    }

    fn done(what: &'static str) -> Self {
        Progress {
            what,
            done_bytes: 0,
            total_bytes: None,
            finished: true,
        }
    }
}

/// Where the averaging time came from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum TauSource {
    Given,
    Metadata,
    #[default]
    Default,
}

impl TauSource {
    /// For people.
    pub fn sentence(self) -> &'static str {
        match self {
            TauSource::Given => "--tau",
            TauSource::Metadata => "the log's tau_s metadata",
            TauSource::Default => "the default: no --tau, no tau_s in the log",
        }
    }
}

/// The averaging time compassing assumed where a position's length was not known, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tau {
    pub s: f64,
    pub source: TauSource,
}

impl Default for Tau {
    fn default() -> Self {
        Tau {
            s: crate::core::sensor::DEFAULT_TAU_S,
            source: TauSource::Default,
        }
    }
}

/// What reading an input found besides the answers: what the report states, computed in
/// the one pass.
#[derive(Debug, Clone)]
pub struct LogFacts {
    /// First and last sample time, s (raw logs).
    pub time_span_s: Option<(f64, f64)>,
    /// From the time stamps, Hz (raw logs with two samples or more).
    pub sample_rate_hz: Option<f64>,
    /// Every averaged position's length, s.
    pub windows_s: Vec<f64>,
    pub tau: Tau,
    /// The calibration applied, and why.
    pub calibration: calibration::Applied,
    /// A continuous run's speed (None: point mode, or the depth never moved).
    pub running: Option<Running>,
    /// A continuous run: the mid-time of its start station's first position, s.
    pub start_first_position_s: Option<f64>,
    /// A continuous run's point stations, solved as point stations (their own checks).
    pub point_checks: Vec<StationSolution>,
    /// What the caller should tell the user.
    pub notes: Vec<String>,
    /// The input's identity (size, CRC-32), from the one reading.
    pub identity: Option<input::Identity>,
}

impl Default for LogFacts {
    fn default() -> Self {
        LogFacts {
            time_span_s: None,
            sample_rate_hz: None,
            windows_s: Vec::new(),
            tau: Tau::default(),
            calibration: calibration::Applied::none(),
            running: None,
            start_first_position_s: None,
            point_checks: Vec::new(),
            notes: Vec::new(),
            identity: None,
        }
    }
}

/// Compasses `input`, or integrates it where it is a continuous log: the one dispatch.
pub fn process(input: Input, settings: &Settings, progress: &mut dyn FnMut(Progress)) -> Result<Compassed> {
    match input.kind {
        Kind::Log { continuous: true } => {
            continuous::continuous(input, &settings.run, &settings.compass, &settings.sources, progress)
        }
        _ => compass::compass(input, &settings.compass, &settings.sources, progress),
    }
}

/// One input's survey: its compassing (or run), the trajectory through its solved
/// stations, and the pairs of stations repeated at one depth.
#[derive(Debug, Clone)]
pub struct Survey {
    pub compassed: Compassed,
    /// The input took the continuous path.
    pub continuous: bool,
    /// Per solution, its trajectory point (None for unsolved stations, left out of the path).
    pub points: Vec<Option<TrajectoryPoint>>,
    /// The vertical section's azimuth, rad: [`Settings::vs_azimuth_rad`], else the closure
    /// direction at the deepest solved station.
    pub vs_azimuth_rad: f64,
    /// Where it came from: `given` or `closure at TD`.
    pub vs_azimuth_source: &'static str,
    /// The pairs of stations repeated at one depth and whether they agree.
    pub repeats: Vec<RepeatRow>,
}

/// The whole survey of `input` (see the module doc).
pub fn run(input: Input, settings: &Settings, progress: &mut dyn FnMut(Progress)) -> Result<Survey> {
    let continuous = input.kind == (Kind::Log { continuous: true });
    let mut compassed = process(input, settings, progress)?;
    // Where the gyro did not decide a station's branch, the survey around it may.
    crate::core::compass::decide_branches(
        &mut compassed.solutions,
        settings.azimuth_hint_rad,
        settings.compass.qc_sigmas,
    );
    let repeats = check_repeatability(&mut compassed, &settings.repeat);
    let mut points = trajectory_of(&compassed, settings.tie_in.as_ref(), 0.0)?;
    let (vs_azimuth_rad, vs_azimuth_source) = match settings.vs_azimuth_rad {
        Some(a) => (a, "given"),
        None => (
            points
                .iter()
                .rev()
                .flatten()
                .next()
                .map_or(0.0, |td| trajectory::closure(td).1),
            "closure at TD",
        ),
    };
    for p in points.iter_mut().flatten() {
        trajectory::set_vertical_section(std::slice::from_mut(p), vs_azimuth_rad);
    }
    Ok(Survey {
        compassed,
        continuous,
        points,
        vs_azimuth_rad,
        vs_azimuth_source,
        repeats,
    })
}

/// The trajectory through the solved stations; vertical stations get their azimuth from
/// [`trajectory::fill_missing_azimuths`]. Without a tie-in the hole is vertical from MD 0
/// to the first station (the rule of [`trajectory::compute`]).
pub fn trajectory_of(
    c: &Compassed,
    tie_in: Option<&TieIn>,
    vs_azimuth_rad: f64,
) -> Result<Vec<Option<TrajectoryPoint>>> {
    let solved: Vec<(usize, f64, Option<f64>)> = c
        .solutions
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.inclination_rad.map(|inc| (i, inc, s.azimuth_rad)))
        .collect();
    let mut out = vec![None; c.solutions.len()];
    if solved.is_empty() {
        return Ok(out);
    }
    let azimuths = trajectory::fill_missing_azimuths(&solved.iter().map(|s| s.2).collect::<Vec<_>>());
    let stations: Vec<SurveyStation> = solved
        .iter()
        .zip(&azimuths)
        .map(|(&(i, inc, _), &az)| SurveyStation {
            md_m: c.solutions[i].md_m,
            inclination_rad: inc,
            azimuth_rad: az,
        })
        .collect();
    let pts = trajectory::compute(&stations, trajectory::Method::MinimumCurvature, tie_in, vs_azimuth_rad)
        .map_err(|e| Error::Refused(format!("{}: trajectory: {e}", c.file)))?;
    for (&(i, _, _), p) in solved.iter().zip(pts) {
        out[i] = Some(p);
    }
    Ok(out)
}

/// QC counts of one survey.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct QcSummary {
    pub stations: usize,
    pub solved: usize,
    pub vertical: usize,
    /// Stations failing each check, by check name ([`Flag::name`], in name order).
    pub failed: BTreeMap<String, usize>,
    /// Stations that pass every check.
    pub passed: usize,
    pub max_sigma_azimuth_deg: Option<f64>,
}

/// The QC counts of `c`.
pub fn qc_summary(c: &Compassed) -> QcSummary {
    // Row markers of continuous runs (`point_station`, `closure`) are not failures.
    let fails = |q: &Flag| q.is_failure();
    let mut failed = BTreeMap::new();
    for s in &c.solutions {
        for q in s.qc.iter().filter(|q| fails(q)) {
            *failed.entry(q.name().to_string()).or_insert(0) += 1;
        }
    }
    QcSummary {
        stations: c.solutions.len(),
        solved: c.solutions.iter().filter(|s| s.inclination_rad.is_some()).count(),
        vertical: c
            .solutions
            .iter()
            .filter(|s| s.inclination_rad.is_some() && s.azimuth_rad.is_none())
            .count(),
        failed,
        passed: c.solutions.iter().filter(|s| !s.qc.iter().any(fails)).count(),
        max_sigma_azimuth_deg: c
            .solutions
            .iter()
            .filter_map(|s| s.sigma_azimuth_rad)
            .map(f64::to_degrees)
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x)))),
    }
}

/// One repeat pair of a survey in edge units: for `survey`'s QC and its report.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct RepeatRow {
    /// The two stations' numbers (`StationSolution::station`) and depths.
    pub station_1: usize,
    pub station_2: usize,
    pub md_1_m: f64,
    pub md_2_m: f64,
    /// Second minus first, and the tolerance (k combined sigmas; null: no sigma).
    pub d_inclination_deg: f64,
    pub inclination_tol_deg: Option<f64>,
    /// Null where either station is vertical (no azimuth).
    pub d_azimuth_deg: Option<f64>,
    pub azimuth_tol_deg: Option<f64>,
    /// [`Verdict::Pass`] or [`Verdict::Fail`] (printed `pass`, `fail`).
    #[schemars(with = "String")]
    pub verdict: Verdict,
}

/// Pairs the stations of `c` repeated at one depth, marks both stations of a failed pair
/// (QC `repeatability`), and returns the pairs in edge units.
pub fn check_repeatability(c: &mut Compassed, opts: &RepeatOptions) -> Vec<RepeatRow> {
    let pairs = qc::repeatability(&c.solutions, opts);
    qc::mark_repeatability(&mut c.solutions, &pairs);
    let deg = |x: Option<f64>| x.map(f64::to_degrees);
    pairs
        .iter()
        .map(|p| {
            let (s1, s2) = (&c.solutions[p.first], &c.solutions[p.second]);
            RepeatRow {
                station_1: s1.station,
                station_2: s2.station,
                md_1_m: s1.md_m,
                md_2_m: s2.md_m,
                d_inclination_deg: p.d_inclination_rad.to_degrees(),
                inclination_tol_deg: deg(p.inclination_tol_rad),
                d_azimuth_deg: deg(p.d_azimuth_rad),
                azimuth_tol_deg: deg(p.azimuth_tol_rad),
                verdict: p.verdict(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::earth::Site;

    #[test]
    fn check_repeatability_marks_both_stations_of_a_failed_pair() {
        let site = Site::at_latitude(1.0);
        let station = |n: usize, md_m: f64, inc_deg: f64, azi_deg: f64| StationSolution {
            inclination_rad: Some(inc_deg.to_radians()),
            azimuth_rad: Some(azi_deg.to_radians()),
            sigma_inclination_rad: Some(0.01f64.to_radians()),
            sigma_azimuth_rad: Some(0.2f64.to_radians()),
            ..StationSolution::empty(n, md_m, Method::Lsq, &site)
        };
        let mut c = Compassed {
            file: "run.csv".into(),
            metadata: Default::default(),
            site,
            method: Method::Lsq,
            // 3 combined sigmas: 0.042 deg of inclination, 0.85 deg of azimuth.
            solutions: vec![
                station(1, 500.0, 20.0, 100.0),
                station(2, 600.0, 25.0, 110.0),
                station(3, 600.2, 25.01, 111.0), // azimuth 1.0 deg off: fails
                station(4, 500.3, 20.03, 100.5), // within both
            ],
            drift_closures: Vec::new(),
            records: None,
            rejected_rows: 0,
            facts: LogFacts::default(),
        };
        let rows = check_repeatability(&mut c, &RepeatOptions::default());
        assert_eq!(rows.len(), 2);
        assert_eq!(
            (rows[0].station_1, rows[0].station_2, rows[0].verdict),
            (1, 4, Verdict::Pass)
        );
        assert_eq!(
            (rows[1].station_1, rows[1].station_2, rows[1].verdict),
            (2, 3, Verdict::Fail)
        );
        assert!((rows[1].d_azimuth_deg.unwrap() - 1.0).abs() < 1e-9);
        assert!((rows[1].azimuth_tol_deg.unwrap() - 3.0 * 0.2 * 2f64.sqrt()).abs() < 1e-9);
        let marked: Vec<&[Flag]> = c.solutions.iter().map(|s| s.qc.as_slice()).collect();
        assert_eq!(
            marked,
            [&[][..], &[Flag::Repeatability][..], &[Flag::Repeatability][..], &[][..]]
        );
    }
}
