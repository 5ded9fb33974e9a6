//! One survey of the Monte Carlo (`budget --monte-carlo`): simulated from the true well,
//! processed by the stages the `survey` command chains (calibration, station finder,
//! compassing or the continuous integration, minimum curvature), and compared with the
//! truth station by station.
//!
//! # In memory or through the log
//! By default a survey's samples never become text: each simulated sample is rounded to
//! the decimals the log writer keeps (`t_s` 4, `depth_m` 3, `frame_deg` 4, `gyro_dph` 4,
//! `a*_g` 7; [`crate::io::log_writer`]) in the log's units and converted back as the
//! reader converts, then calibrated and handed to the station finder and the solver, or to
//! the continuous processor. `--through-log` instead writes each survey's raw log (and the
//! calibration it names) into a temporary folder and runs the file stages of `survey`
//! ([`super::process`]) on it. Both give the same answers bit for bit
//! (`tests/budget_monte_carlo.rs`); the first is what a thousand surveys can afford.
//!
//! # Truth
//! The true well is the stations file: the truth trajectory is its minimum curvature, and
//! each survey's trajectory is the minimum curvature of its own stations at the same
//! depths (the first joined vertically to MD 0 at the origin, as `survey` does). A point
//! survey stops at every true station. A continuous run goes from the first station's
//! depth to the last along a smooth profile through the stations
//! ([`WellProfile`]), with its start compassing at the first; its stations every
//! [`CONTINUOUS_STEP_M`] are interpolated to the true depths (linear in inclination and in
//! azimuth the short way round: over one metre the profile's curvature makes less than
//! 1e-5 deg of difference).

use super::error::{Error, Result};
use super::trajectory_of;
use super::{CompassSettings, Compassed, Input, RunSettings, Settings, Sources};
use crate::core::budget::monte_carlo::StationError;
use crate::core::budget::probe_continuous::RunStart;
use crate::core::compass::{solve_station, CompassOptions, StationSolution};
use crate::core::continuous::{ContinuousOptions, ContinuousProcessor};
use crate::core::earth::Site;
use crate::core::sample::Sample;
use crate::core::sensor::{Acquisition, Calibration, SensorSpec};
use crate::core::simulate::{
    ContinuousPlan, ContinuousSimulator, PointSimulator, PointSurveyPlan, StationPlan, WellProfile, TRAVEL_ACCEL_MPS2,
};
use crate::core::stations::{FinderOptions, StationFinder};
use crate::core::trajectory::{self, SurveyStation, TrajectoryPoint};
use crate::io::meta::Metadata;
use crate::units::{dph_to_rps, mps2_to_g, rps_to_dph, wrap_pi, STANDARD_GRAVITY_MPS2};
use std::path::{Path, PathBuf};

/// Station spacing of a continuous run's output before interpolation to the true
/// depths, m.
pub const CONTINUOUS_STEP_M: f64 = 1.0;

/// A processed station is the true station at its depth when within this, m (the finder
/// averages the depth column, written to the millimetre).
const SAME_DEPTH_M: f64 = 0.05;

/// The metadata block of a simulated log.
pub fn log_metadata(latitude_deg: f64, site: &Site, mode: &str, acq: &Acquisition, seed: u64) -> Metadata {
    let mut meta = Metadata {
        kind: Some("gyrosurvey-log 1".into()),
        ..Default::default()
    };
    meta.set("latitude_deg", latitude_deg.to_string());
    meta.set("gravity_mps2", site.gravity_mps2.to_string());
    meta.set("mode", mode);
    meta.set("sample_rate_hz", acq.sample_rate_hz.to_string());
    meta.set("tau_s", acq.tau_s.to_string());
    meta.set("turn_time_s", acq.turn_time_s.to_string());
    meta.set("probe", "gyrosurvey simulator");
    meta.set("seed", seed.to_string());
    meta
}

/// Streams `samples` into the CSV log `output` (atomically), as `simulate` writes it.
fn write_log(samples: impl Iterator<Item = Sample>, meta: &Metadata, output: &Path) -> Result<()> {
    use crate::io::log_writer::{LogColumns, LogWriter};
    let name = output.display().to_string();
    let out = crate::io::output::AtomicFile::create(output)?;
    let write = |e| Error::io("cannot write", &name, e);
    let mut writer =
        LogWriter::new(out, meta, LogColumns::all(), crate::io::log_reader::LogFormat::Csv).map_err(write)?;
    for s in samples {
        writer.write(&s).map_err(write)?;
    }
    Ok(writer.into_inner().map_err(write)?.commit()?)
}

/// The survey mode the Monte Carlo simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Point,
    Continuous,
}

impl Mode {
    pub fn from_name(name: &str) -> Option<Mode> {
        match name {
            "point" => Some(Mode::Point),
            "continuous" => Some(Mode::Continuous),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Mode::Point => "point",
            Mode::Continuous => "continuous",
        }
    }
}

/// Everything every survey of one Monte Carlo shares.
#[derive(Debug, Clone)]
pub struct Setup {
    pub mode: Mode,
    /// The true stations (the stations file, SI), and the housing toolface each asks for
    /// (None: drawn from the survey's seed).
    pub stations: Vec<SurveyStation>,
    pub toolfaces: Vec<Option<f64>>,
    /// Minimum curvature of the true stations.
    pub truth: Vec<TrajectoryPoint>,
    /// The latitude as the log's metadata carries it, deg.
    pub latitude_deg: f64,
    pub site: Site,
    pub spec: SensorSpec,
    pub acquisition: Acquisition,
    /// The calibration applied before processing, and where `--through-log` finds it:
    /// the user's file, or the text of the factory calibration of the simulated
    /// g-sensitivity (written beside each log).
    pub calibration: Calibration,
    pub calibration_source: CalibrationSource,
    /// The compassing settings (`--method`, `--sensor`, `--tau` and the defaults of `survey`).
    pub solve: CompassSettings,
    /// Cable speed between point stations, or the running speed of a continuous run, m/s.
    pub speed_mps: f64,
    /// Continuous runs: the gyro bias shift the start station cannot see, rad/s (1 sigma).
    pub run_bias_shift_rps: f64,
}

/// Where the processing's calibration comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum CalibrationSource {
    /// None at all: neutral.
    Neutral,
    /// A file the user named (`--calibration`).
    File(PathBuf),
    /// The factory calibration of the simulated probe, as the text of a `*.cal.json`.
    Text(String),
}

impl Setup {
    /// The calibration a survey of `spec` needs when the user gives none: the systematic
    /// g-sensitivity the simulator applies (what `simulate point --write-calibration`
    /// writes), parsed back from its file text so that both paths use the same numbers.
    pub fn factory_calibration(spec: &SensorSpec) -> Result<(Calibration, CalibrationSource)> {
        let k = spec.gyro_g_sensitivity_rps_per_mps2;
        if k == nalgebra::Vector3::zeros() {
            return Ok((Calibration::default(), CalibrationSource::Neutral));
        }
        let k_dph_per_g = k.map(|x| rps_to_dph(x) * STANDARD_GRAVITY_MPS2);
        let text = serde_json::json!({ "gyro_g_sensitivity_dph_per_g": [k_dph_per_g.x, k_dph_per_g.y, k_dph_per_g.z] })
            .to_string();
        let cal = crate::io::calibration::parse_calibration(&text, "factory calibration")?;
        Ok((cal, CalibrationSource::Text(text)))
    }

    /// The averaging time compassing takes for a log of this simulation: `--tau`,
    /// else the log's `tau_s`, which is the simulation's.
    fn finder_tau_s(&self) -> f64 {
        self.solve.tau_s.unwrap_or(self.acquisition.tau_s)
    }

    /// The compassing options compassing builds for a log of this simulation.
    fn compass_options(&self) -> CompassOptions {
        CompassOptions {
            method: self.solve.method,
            spec: self.spec.clone(),
            default_tau_s: self.finder_tau_s(),
            vertical_rad: self.solve.vertical_rad,
            gyro_axis: self.calibration.gyro_axis(),
            qc_sigmas: self.solve.qc_sigmas,
        }
    }

    /// The continuous options the continuous stage builds for a log of this simulation.
    fn continuous_options(&self, run: &RunSettings) -> ContinuousOptions {
        ContinuousOptions {
            step_m: run.step_m,
            block_s: run.block_s,
            min_inclination_rad: run.min_inclination_rad,
            initial_azimuth_rad: None,
            station_accel_bias: run.station_accel_bias,
            closure: run.closure,
            residual_drift_rps: run.residual_drift_rps,
            compass: self.compass_options(),
            finder: FinderOptions {
                tau_s: Some(self.finder_tau_s()),
                ..Default::default()
            },
            calibration: self.calibration.clone(),
            ..Default::default()
        }
    }

    fn run_args() -> RunSettings {
        RunSettings {
            step_m: CONTINUOUS_STEP_M,
            ..RunSettings::default()
        }
    }

    /// The point survey of the true stations with this seed.
    pub fn point_plan(&self, seed: u64) -> PointSurveyPlan {
        let stations = self
            .stations
            .iter()
            .zip(&self.toolfaces)
            .map(|(s, tf)| StationPlan {
                md_m: s.md_m,
                inclination_rad: s.inclination_rad,
                azimuth_rad: s.azimuth_rad,
                housing_toolface_rad: *tf,
            })
            .collect();
        PointSurveyPlan {
            spec: self.spec.clone(),
            acquisition: self.acquisition.clone(),
            travel_speed_mps: self.speed_mps,
            seed,
            ..PointSurveyPlan::new(stations, self.site)
        }
    }

    /// The continuous run along the true stations with this seed.
    pub fn continuous_plan(&self, seed: u64) -> Result<ContinuousPlan> {
        let points: Vec<(f64, f64, f64)> = self
            .stations
            .iter()
            .map(|s| (s.md_m, s.inclination_rad, s.azimuth_rad))
            .collect();
        let profile = WellProfile::new(&points)
            .map_err(|e| Error::Refused(format!("the stations as a continuous run's profile: {e}")))?;
        Ok(ContinuousPlan {
            spec: self.spec.clone(),
            acquisition: self.acquisition.clone(),
            speed_mps: self.speed_mps,
            housing_toolface_rad: self.toolfaces.first().copied().flatten(),
            run_bias_shift_rps: self.run_bias_shift_rps,
            seed,
            ..ContinuousPlan::new(profile, self.site)
        })
    }

    /// Where and when the continuous run starts, from the simulator's timeline: the start
    /// station's first position, the winch's start and its ramp to full speed.
    pub fn run_start(&self) -> Result<RunStart> {
        let sim = ContinuousSimulator::new(&self.continuous_plan(0)?);
        let t = sim.truth();
        let ramp_s = 0.5 * self.speed_mps / TRAVEL_ACCEL_MPS2;
        let first = self
            .stations
            .first()
            .ok_or_else(|| Error::Refused("no stations".into()))?;
        Ok(RunStart {
            md_m: first.md_m,
            inclination_rad: first.inclination_rad,
            run_after_s: t.t_run_start_s - t.start_station.position_mid_s(0) + ramp_s,
            unseen_bias_rps: self.run_bias_shift_rps,
        })
    }

    /// Simulates and processes one survey; per true station its error, None where the
    /// survey did not solve it. `through_log`: the folder to write the survey's log in.
    pub fn survey(&self, seed: u64, through_log: Option<&Path>) -> Result<Vec<Option<StationError>>> {
        let answers = match (self.mode, through_log) {
            (Mode::Point, None) => self.point_in_memory(seed),
            (Mode::Continuous, None) => self.continuous_in_memory(seed)?,
            (mode, Some(dir)) => self.through_log(mode, seed, dir)?,
        };
        self.errors(&answers)
    }

    fn point_in_memory(&self, seed: u64) -> Vec<StationSolution> {
        let sim = PointSimulator::new(&self.point_plan(seed));
        let mut finder = StationFinder::new(FinderOptions {
            tau_s: Some(self.finder_tau_s()),
            ..Default::default()
        });
        let active = Some(&self.calibration).filter(|c| !c.is_neutral());
        let mut found = Vec::new();
        let mut logged = AsLogged::default();
        for mut s in sim {
            logged.apply(&mut s);
            if let Some(c) = active {
                c.apply(&mut s);
            }
            found.extend(finder.push(&s));
        }
        found.extend(finder.finish());
        let opts = self.compass_options();
        found.iter().map(|st| solve_station(st, &self.site, &opts)).collect()
    }

    fn continuous_in_memory(&self, seed: u64) -> Result<Vec<StationSolution>> {
        let mut sim = ContinuousSimulator::new(&self.continuous_plan(seed)?);
        let mut proc = ContinuousProcessor::new(self.site, self.continuous_options(&Self::run_args()));
        let mut logged = AsLogged::default();
        for mut s in sim.by_ref() {
            logged.apply(&mut s);
            proc.push(&s);
        }
        let res = proc.finish().map_err(|source| Error::Continuous {
            file: "the simulated run".into(),
            source,
        })?;
        Ok(res
            .stations
            .iter()
            .enumerate()
            .map(|(i, s)| StationSolution {
                inclination_rad: Some(s.inclination_rad),
                azimuth_rad: Some(s.azimuth_rad),
                ..StationSolution::empty(i + 1, s.md_m, self.solve.method, &self.site)
            })
            .collect())
    }

    /// Writes the survey's log (and calibration) into `dir` and runs `survey`'s file stages.
    fn through_log(&self, mode: Mode, seed: u64, dir: &Path) -> Result<Vec<StationSolution>> {
        let folder = TempFolder::create(dir, seed)?;
        let log = folder.path.join("survey.csv");
        let mut meta = log_metadata(self.latitude_deg, &self.site, mode.name(), &self.acquisition, seed);
        let calibration = match &self.calibration_source {
            CalibrationSource::Neutral => None,
            CalibrationSource::File(p) => Some(p.clone()),
            CalibrationSource::Text(text) => {
                let p = folder.path.join("probe.cal.json");
                std::fs::write(&p, text).map_err(|e| Error::io("cannot write", p.display(), e))?;
                meta.set("calibration", "probe.cal.json");
                None
            }
        };
        let settings = Settings {
            compass: self.solve.clone(),
            run: Self::run_args(),
            sources: Sources {
                latitude_deg: None,
                calibration,
            },
            ..Settings::default()
        };
        match mode {
            Mode::Point => write_log(PointSimulator::new(&self.point_plan(seed)), &meta, &log)?,
            Mode::Continuous => write_log(ContinuousSimulator::new(&self.continuous_plan(seed)?), &meta, &log)?,
        }
        let compassed: Compassed = super::process(Input::open(&log)?, &settings, &mut |_| {})?;
        Ok(compassed.solutions)
    }

    /// The survey's answers at the true depths, its trajectory, and the errors.
    fn errors(&self, answers: &[StationSolution]) -> Result<Vec<Option<StationError>>> {
        let at_truth: Vec<StationSolution> = self
            .stations
            .iter()
            .enumerate()
            .map(|(i, st)| match self.mode {
                Mode::Point => nearest(answers, st.md_m)
                    .cloned()
                    .map(|s| StationSolution { station: i + 1, ..s })
                    .unwrap_or_else(|| StationSolution::empty(i + 1, st.md_m, self.solve.method, &self.site)),
                Mode::Continuous => interpolated(answers, i + 1, st.md_m, &self.site),
            })
            .collect();
        let compassed = Compassed {
            file: "monte carlo survey".into(),
            metadata: Metadata::default(),
            site: self.site,
            method: self.solve.method,
            solutions: at_truth,
            drift_closures: Vec::new(),
            records: None,
            rejected_rows: 0,
            facts: Default::default(),
        };
        let points = trajectory_of(&compassed, None, 0.0)?;
        Ok(compassed
            .solutions
            .iter()
            .zip(&points)
            .zip(self.stations.iter().zip(&self.truth))
            .map(|((sol, p), (st, t))| {
                let (inc, p) = (sol.inclination_rad?, p.as_ref()?);
                Some(StationError {
                    azimuth_rad: sol.azimuth_rad.map(|a| wrap_pi(a - st.azimuth_rad)),
                    inclination_rad: inc - st.inclination_rad,
                    north_m: p.north_m - t.north_m,
                    east_m: p.east_m - t.east_m,
                    tvd_m: p.tvd_m - t.tvd_m,
                })
            })
            .collect())
    }
}

/// The minimum curvature of the true stations (the truth trajectory).
pub fn truth_trajectory(stations: &[SurveyStation]) -> Result<Vec<TrajectoryPoint>> {
    trajectory::compute(stations, trajectory::Method::MinimumCurvature, None, 0.0)
        .map_err(|e| Error::Refused(format!("the true stations: trajectory: {e}")))
}

/// The processed station at `md_m`, if one is within [`SAME_DEPTH_M`].
fn nearest(answers: &[StationSolution], md_m: f64) -> Option<&StationSolution> {
    answers
        .iter()
        .filter(|s| (s.md_m - md_m).abs() <= SAME_DEPTH_M)
        .min_by(|a, b| (a.md_m - md_m).abs().total_cmp(&(b.md_m - md_m).abs()))
}

/// A continuous run's answer at `md_m`, from the two rows around it (module doc); unsolved
/// when the run does not reach it.
fn interpolated(rows: &[StationSolution], station: usize, md_m: f64, site: &Site) -> StationSolution {
    let method = rows.first().map(|r| r.method).unwrap_or_default();
    let mut out = StationSolution::empty(station, md_m, method, site);
    let solved: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((r.md_m, r.inclination_rad?, r.azimuth_rad?)))
        .collect();
    let k = solved.partition_point(|r| r.0 < md_m);
    let pick = match (k.checked_sub(1).and_then(|j| solved.get(j)), solved.get(k)) {
        (_, Some(b)) if (b.0 - md_m).abs() <= SAME_DEPTH_M => Some((b.1, b.2)),
        (Some(a), _) if (a.0 - md_m).abs() <= SAME_DEPTH_M => Some((a.1, a.2)),
        (Some(a), Some(b)) if b.0 > a.0 => {
            let u = (md_m - a.0) / (b.0 - a.0);
            Some((a.1 + u * (b.1 - a.1), a.2 + u * wrap_pi(b.2 - a.2)))
        }
        _ => None,
    };
    if let Some((inc, az)) = pick {
        out.inclination_rad = Some(inc);
        out.azimuth_rad = Some(crate::units::wrap_2pi(az));
    }
    out
}

/// Rounds samples to what the log writer keeps and converts them back as the reader does
/// (module doc), so that the in-memory path sees the numbers a log would give. Depth and
/// frame angle repeat while the probe rests: their last rounding is kept.
#[derive(Debug, Clone, Default)]
pub struct AsLogged {
    depth: Option<(f64, f64)>,
    frame: Option<(f64, f64)>,
}

impl AsLogged {
    pub fn apply(&mut self, s: &mut Sample) {
        s.t_s = fixed(s.t_s, 4);
        s.depth_m = s.depth_m.map(|d| memo(&mut self.depth, d, |d| fixed(d, 3)));
        s.frame_rad = s
            .frame_rad
            .map(|f| memo(&mut self.frame, f, |f| fixed(f.to_degrees(), 4).to_radians()));
        s.gyro_rps = dph_to_rps(fixed(rps_to_dph(s.gyro_rps), 4));
        s.accel_mps2 = s.accel_mps2.map(|a| fixed(mps2_to_g(a), 7) * STANDARD_GRAVITY_MPS2);
        s.temp_c = s.temp_c.map(|t| fixed(t, 2));
    }
}

/// `f(x)`, or the last answer when `x` is the last input (bit for bit).
#[inline]
fn memo(last: &mut Option<(f64, f64)>, x: f64, f: impl Fn(f64) -> f64) -> f64 {
    match *last {
        Some((i, o)) if i.to_bits() == x.to_bits() => o,
        _ => {
            let o = f(x);
            *last = Some((x, o));
            o
        }
    }
}

/// `x` as the log writer writes it with `decimals` places, read back.
fn fixed(x: f64, decimals: usize) -> f64 {
    crate::io::number::round_half_away_fixed(x, decimals)
}

/// A folder for one survey's files, removed when dropped (also on an error).
struct TempFolder {
    path: PathBuf,
}

impl TempFolder {
    fn create(dir: &Path, seed: u64) -> Result<Self> {
        let path = dir.join(format!("survey-{seed:016x}"));
        std::fs::create_dir_all(&path).map_err(|e| Error::io("cannot create", path.display(), e))?;
        Ok(TempFolder { path })
    }
}

impl Drop for TempFolder {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::log_reader::{LogFormat, LogReader, ReadOptions};
    use crate::io::log_writer::{LogColumns, LogWriter};
    use nalgebra::Vector3;

    #[test]
    fn in_memory_rounding_is_the_logs() {
        let mut meta = Metadata::default();
        meta.set("latitude_deg", "60");
        let samples: Vec<Sample> = (0..2000)
            .map(|i| {
                let x = i as f64 * 0.7390851332151607;
                // Depth and frame angle hold for a few samples, as at rest.
                let held = (i / 5) as f64 * 0.7390851332151607;
                Sample {
                    t_s: i as f64 * 0.1 + 1e-7 * x.sin(),
                    depth_m: Some(100.0 + 37.1234567 * held.cos()),
                    frame_rad: Some(3.0 * held.sin()),
                    gyro_rps: dph_to_rps(15.0 * (1.3 * x).sin()),
                    accel_mps2: Vector3::new(x.sin(), (2.0 * x).cos(), 9.8 * (0.3 * x).cos()),
                    temp_c: Some(20.0 + x.sin()),
                }
            })
            .collect();
        let mut w = LogWriter::new(Vec::new(), &meta, LogColumns::all(), LogFormat::Csv).unwrap();
        for s in &samples {
            w.write(s).unwrap();
        }
        let text = w.into_inner().unwrap();
        let mut r = LogReader::new(&text[..], "mem", LogFormat::Csv, ReadOptions::default()).unwrap();
        let mut logged = AsLogged::default();
        for s in &samples {
            let mut mine = *s;
            logged.apply(&mut mine);
            assert_eq!(r.next_sample().unwrap(), Some(mine));
        }
        assert_eq!(r.next_sample().unwrap(), None);
    }

    #[test]
    fn continuous_rows_interpolate_to_the_true_depth() {
        let site = Site::at_latitude(1.0);
        let row = |md: f64, inc: f64, az: f64| StationSolution {
            inclination_rad: Some(inc),
            azimuth_rad: Some(az),
            ..StationSolution::empty(1, md, Default::default(), &site)
        };
        // Azimuth across north: 359 deg to 1 deg goes the short way.
        let rows = [row(10.0, 0.2, 359f64.to_radians()), row(11.0, 0.3, 1f64.to_radians())];
        let s = interpolated(&rows, 4, 10.25, &site);
        assert!((s.inclination_rad.unwrap() - 0.225).abs() < 1e-12);
        assert!((s.azimuth_rad.unwrap().to_degrees() - 359.5).abs() < 1e-9);
        assert_eq!(s.station, 4);
        let exact = interpolated(&rows, 1, 11.0, &site);
        assert_eq!(exact.inclination_rad, Some(0.3));
        assert!(interpolated(&rows, 1, 12.0, &site).inclination_rad.is_none());
    }
}
