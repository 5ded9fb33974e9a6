//! `gyrosurvey simulate point`: a synthetic point-mode survey log (docs/FORMATS.md section 1)
//! with its truth file, from a stations file or one station on the command line, a
//! latitude and a sensor model (`*.sensor.json` and flags; flags win). The physics and
//! the timeline are in [`crate::core::simulate`].
//!
//! ```text
//! gyrosurvey simulate point --stations well.stations.csv --latitude 61.2 -o well.csv \
//!     --truth well.truth.csv --rate 5 --tau 40 --seed 1
//! ```

use crate::core::earth::Site;
use crate::core::sample::Sample;
use crate::core::simulate::{
    ContinuousPlan, ContinuousSimulator, ContinuousTruth, PointSimulator, PointSurveyPlan, StationPlan, StationTruth,
    WellProfile,
};
use crate::io::log_writer::{LogColumns, LogFormat, LogWriter};
use crate::io::meta::Metadata;
use crate::io::output::{AtomicFile, Guard};
use crate::io::sensor_file::{read_sensor_file, SensorFile};
use crate::io::stations_file::read_stations;
use crate::units::{rps_to_dph, wrap_360, STANDARD_GRAVITY_MPS2};
use anyhow::{bail, Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Subcommand)]
pub enum Which {
    /// A point-mode survey log: at each station the frame rests at 0, 90, 180, 270, 0 deg.
    Point(PointArgs),
    /// A continuous-mode run: a start station, then the probe running along a well
    /// profile with the frame holding the gyro in the apsidal plane.
    Continuous(ContinuousArgs),
}

/// The highest sample rate whose time stamps stay distinct with `t_s` written to 4
/// decimals.
const MAX_RATE_HZ: f64 = 10_000.0;

/// The most samples one simulated log may have (docs/CLI.md): 5 x 10^7, about 4 GB of CSV,
/// 139 hours at 100 Hz. A plan beyond it (`--tau 1e9`) is refused before anything is written.
pub const MAX_SAMPLES: u64 = 50_000_000;

/// Refuses (a usage error) a plan of `count` samples beyond [`MAX_SAMPLES`]; `why` names
/// the flags that made it so long.
fn check_size(mode: &str, count: u64, rate_hz: f64, why: &str) -> Result<()> {
    if count <= MAX_SAMPLES {
        return Ok(());
    }
    Err(super::values::usage(format!(
        "simulate {mode}: the plan has {count} samples ({:.1e} s at --rate {rate_hz} Hz; {why}): \
         at most {MAX_SAMPLES} samples are written",
        count as f64 / rate_hz
    )))
}

/// The guard of `simulate`'s outputs (the log, `--truth`, and `extra`) against `inputs`.
fn guard(log: &LogArgs, inputs: &[(Option<&Path>, &str)], extra: Option<(&Path, &str)>) -> Result<()> {
    let mut g = Guard::new();
    g.output(&log.output, "the -o log of this command")
        .maybe_output(log.truth.as_ref(), "the --truth output of this command")
        .maybe_input(log.sensor.as_ref(), super::SENSOR_FILE);
    if let Some((p, role)) = extra {
        g.output(p, role);
    }
    for (p, role) in inputs {
        g.maybe_input(*p, *role);
    }
    Ok(g.check()?)
}

#[derive(Debug, clap::Args)]
pub struct PointArgs {
    /// Stations to survey (*.stations.csv: md_m or md_ft, inclination_deg, azimuth_deg,
    /// optional toolface_deg = housing toolface; blank or absent: drawn from the seed).
    #[arg(long, value_name = "FILE", required_unless_present = "md", conflicts_with = "md")]
    pub stations: Option<PathBuf>,
    /// One station instead of a file: its measured depth, m.
    #[arg(long, value_name = "M", requires_all = ["inclination_deg", "azimuth_deg"], allow_hyphen_values = true, value_parser = super::values::within(-1000.0, 20_000.0, "m"))]
    pub md: Option<f64>,
    /// The one station's inclination, deg [0, 180].
    #[arg(long, value_name = "I", requires = "md", value_parser = super::values::within(0.0, 180.0, "deg"))]
    pub inclination_deg: Option<f64>,
    /// The one station's azimuth, deg clockwise from north.
    #[arg(long, value_name = "A", requires = "md", allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
    pub azimuth_deg: Option<f64>,
    /// The one station's housing toolface, deg (default: drawn from the seed).
    #[arg(long, value_name = "T", requires = "md", allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
    pub toolface_deg: Option<f64>,
    /// Cable speed between stations, m/s.
    #[arg(long, value_name = "MPS", default_value_t = 1.0, value_parser = super::values::above(0.0, 10.0, "m/s"))]
    pub speed: f64,
    /// Write the factory calibration matching the simulated g-sensitivity (*.cal.json);
    /// the log's `calibration` metadata names it.
    #[arg(long, value_name = "FILE", value_parser = super::values::file_output)]
    pub write_calibration: Option<PathBuf>,
    #[command(flatten)]
    pub log: LogArgs,
}

/// `simulate continuous`: a continuous run (see [`ContinuousPlan`] for the model).
#[derive(Debug, clap::Args)]
pub struct ContinuousArgs {
    /// The well profile (*.stations.csv: md_m or md_ft, inclination_deg, azimuth_deg), at
    /// least two points; interpolated smoothly.
    #[arg(long, value_name = "FILE")]
    pub profile: PathBuf,
    /// Running speed, m/s.
    #[arg(long, value_name = "MPS", default_value_t = 1.0, value_parser = super::values::above(0.0, 10.0, "m/s"))]
    pub speed: f64,
    /// Run out of the hole (from the profile's last depth to its first) instead of in.
    #[arg(long)]
    pub out_of_hole: bool,
    /// End the run with a five-position point station too (for --closure).
    #[arg(long)]
    pub end_station: bool,
    /// Stop for a five-position point station at these depths in the middle of the run, m
    /// (comma-separated; strictly inside the profile's depth range).
    #[arg(long, value_name = "MD[,MD...]", value_delimiter = ',', value_parser = super::values::within(-1000.0, 20_000.0, "m"))]
    pub station_at: Vec<f64>,
    /// Housing twist rate while running, deg/s (at the running speed).
    #[arg(long, value_name = "DPS", default_value_t = 3.6, allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg/s"))]
    pub twist_rate_dps: f64,
    /// Random part of the twist rate (Gauss-Markov, 30 s), deg/s 1 sigma.
    #[arg(long, value_name = "DPS", default_value_t = 1.0, value_parser = super::values::within(0.0, 360.0, "deg/s"))]
    pub twist_noise_dps: f64,
    /// Frame control law gain, 1/s.
    #[arg(long, value_name = "K", default_value_t = 5.0, value_parser = super::values::above(0.0, 1000.0, "1/s"))]
    pub frame_gain: f64,
    /// The frame motor's rate limit, deg/s.
    #[arg(long, value_name = "DPS", default_value_t = 60.0, value_parser = super::values::above(0.0, 3600.0, "deg/s"))]
    pub motor_max_dps: f64,
    /// Gyro bias shift of the run that the start station cannot see, deg/h 1 sigma.
    #[arg(long, value_name = "DPH", default_value_t = 0.0, value_parser = super::values::within(0.0, 1e4, "deg/h"))]
    pub run_bias_shift_dph: f64,
    /// The housing toolface at the start, deg (default: drawn from the seed).
    #[arg(long, value_name = "T", allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
    pub toolface_deg: Option<f64>,
    #[command(flatten)]
    pub log: LogArgs,
}

/// What both simulations take: site, output, sensor model, station timing, seed.
#[derive(Debug, clap::Args)]
pub struct LogArgs {
    /// Latitude of the site, deg (north positive).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = super::values::within(-90.0, 90.0, "deg"))]
    pub latitude: f64,
    /// Local gravity, m/s^2, within [9.7, 9.9] (default: WGS-84 normal gravity at the latitude).
    #[arg(long, value_name = "MPS2", value_parser = super::values::gravity_mps2)]
    pub gravity_mps2: Option<f64>,
    /// The raw log to write (atomically).
    #[arg(short = 'o', long = "output", value_name = "LOG")]
    pub output: PathBuf,
    /// Also write the truth (CSV: per station in point mode; the hole every metre and the
    /// drawn errors in continuous mode).
    #[arg(long, value_name = "FILE", value_parser = super::values::file_output)]
    pub truth: Option<PathBuf>,
    /// Sensor model (*.sensor.json, data-sheet units); the flags below override it.
    #[arg(long, value_name = "FILE")]
    pub sensor: Option<PathBuf>,
    /// The sensor model's flags (boxed: they are many, and the command enum stays small).
    #[command(flatten)]
    pub sensor_flags: Box<SensorFlags>,
    /// Rest at a station before the first position, s.
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = super::values::within(0.0, 3600.0, "s"))]
    pub settle: f64,
    /// Rest beyond tau at every position, s (room for a station finder's settling time).
    #[arg(long, value_name = "S", default_value_t = 2.0, value_parser = super::values::within(0.0, 600.0, "s"))]
    pub rest_margin: f64,
    /// Seed of the random errors: the same seed gives the same log, byte for byte.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Write JSON Lines instead of CSV (also when the output ends in .jsonl or .ndjson).
    #[arg(long)]
    pub jsonl: bool,
    /// No progress bar or notes on stderr.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Flags that override the sensor file (`*.sensor.json` keys in data-sheet units).
#[derive(Debug, clap::Args)]
pub struct SensorFlags {
    /// Gyro bias, deg/h (survey-constant; each station adds a 10 % turn-on variation).
    #[arg(long, value_name = "X", allow_hyphen_values = true, value_parser = super::values::within(-1e4, 1e4, "deg/h"))]
    pub gyro_bias_dph: Option<f64>,
    /// Gyro linear drift within a station, deg/h per hour (1 sigma).
    #[arg(long, value_name = "X", value_parser = super::values::within(0.0, 1e4, "deg/h/h"))]
    pub gyro_drift_dph_per_h: Option<f64>,
    /// Gyro angle random walk, deg/sqrt(h).
    #[arg(long, value_name = "X", value_parser = super::values::within(0.0, 100.0, "deg/sqrt(h)"))]
    pub gyro_arw_dprh: Option<f64>,
    /// Gyro bias instability (Gauss-Markov sigma, 100 s correlation), deg/h.
    #[arg(long, value_name = "X", value_parser = super::values::within(0.0, 1e4, "deg/h"))]
    pub gyro_bias_instability_dph: Option<f64>,
    /// Gyro g-sensitive drift along x, y, z, deg/h per g (systematic; see
    /// --write-calibration).
    #[arg(long, value_name = "X,Y,Z", value_delimiter = ',', allow_hyphen_values = true, value_parser = super::values::within(-1e4, 1e4, "deg/h/g"))]
    pub gyro_g_sensitivity_dph_per_g: Option<Vec<f64>>,
    /// Accelerometer bias per axis, g (1 sigma).
    #[arg(long, value_name = "X", value_parser = super::values::within(0.0, 1.0, "g"))]
    pub accel_bias_g: Option<f64>,
    /// Accelerometer scale-factor error per axis (1 sigma).
    #[arg(long, value_name = "X", value_parser = super::values::within(0.0, 0.5, ""))]
    pub accel_scale: Option<f64>,
    /// Accelerometer white noise, g/sqrt(Hz).
    #[arg(long, value_name = "X", value_parser = super::values::within(0.0, 1.0, "g/sqrt(Hz)"))]
    pub accel_noise_g_rhz: Option<f64>,
    /// Frame positioning error of each stop, deg (1 sigma).
    #[arg(long, value_name = "X", value_parser = super::values::within(0.0, 10.0, "deg"))]
    pub frame_error_deg: Option<f64>,
    /// Averaging time per frame position, s.
    #[arg(long, value_name = "S", value_parser = super::values::above(0.0, 3600.0, "s"))]
    pub tau: Option<f64>,
    /// Time of a 90-degree frame turn, s.
    #[arg(long, value_name = "S", value_parser = super::values::within(0.0, 600.0, "s"))]
    pub turn_time: Option<f64>,
    /// Sample rate, Hz (at most 10000: t_s is written to 4 decimals).
    #[arg(long, value_name = "HZ", value_parser = super::values::above(0.0, 10_000.0, "Hz"))]
    pub rate: Option<f64>,
}

/// Runs `gyrosurvey simulate ...`.
pub fn run(w: Which) -> Result<()> {
    match w {
        Which::Point(a) => run_point(a),
        Which::Continuous(a) => run_continuous(a),
    }
}

fn run_point(a: PointArgs) -> Result<()> {
    // Validate everything the user gave before doing any work.
    if !(-90.0..=90.0).contains(&a.log.latitude) {
        bail!("--latitude {}: must be within [-90, 90] deg", a.log.latitude);
    }
    guard(
        &a.log,
        &[(a.stations.as_deref(), "the --stations file of this command")],
        a.write_calibration
            .as_deref()
            .map(|p| (p, "the --write-calibration output of this command")),
    )?;
    let plan = build_plan(&a)?;
    if plan.acquisition.sample_rate_hz > MAX_RATE_HZ {
        bail!(
            "sample rate {} Hz: at most {MAX_RATE_HZ} Hz (t_s is written to 4 decimals)",
            plan.acquisition.sample_rate_hz
        );
    }
    plan.validate()?;
    let sim = PointSimulator::new(&plan);
    check_size(
        "point",
        sim.sample_count(),
        plan.acquisition.sample_rate_hz,
        &format!(
            "{} station{} of 5 positions of --tau {} s, with --settle, --rest-margin, --turn-time and the travel at --speed",
            plan.stations.len(),
            if plan.stations.len() == 1 { "" } else { "s" },
            plan.acquisition.tau_s
        ),
    )?;

    // All outputs are written under temporary names and renamed only when all succeeded.
    let truth_file = match &a.log.truth {
        Some(p) => {
            let mut f = AtomicFile::create(p)?;
            write_truth(&mut f, &plan, a.log.latitude, sim.truth())
                .with_context(|| format!("cannot write {}", p.display()))?;
            Some(f)
        }
        None => None,
    };
    let cal_file = match &a.write_calibration {
        Some(p) => {
            let mut f = AtomicFile::create(p)?;
            write_calibration(&mut f, &plan).with_context(|| format!("cannot write {}", p.display()))?;
            Some(f)
        }
        None => None,
    };
    let mut meta =
        crate::survey::monte_carlo::log_metadata(a.log.latitude, &plan.site, "point", &plan.acquisition, plan.seed);
    if let Some(p) = &a.write_calibration {
        meta.set("calibration", relative_to_log(p, &a.log.output)?);
    }
    let count = sim.sample_count();
    let stations = sim.truth().len();
    let duration_s = sim.duration_s();
    let log_name = write_log(sim, count, &meta, &a.log.output, a.log.jsonl, a.log.quiet)?;
    for f in [truth_file, cal_file].into_iter().flatten() {
        f.commit()?;
    }
    super::note(
        a.log.quiet,
        format!("{log_name}: {count} samples, {stations} stations, {duration_s:.1} s"),
    );
    Ok(())
}

fn run_continuous(a: ContinuousArgs) -> Result<()> {
    if !(-90.0..=90.0).contains(&a.log.latitude) {
        bail!("--latitude {}: must be within [-90, 90] deg", a.log.latitude);
    }
    guard(
        &a.log,
        &[(Some(a.profile.as_path()), "the --profile file of this command")],
        None,
    )?;
    let name = a.profile.display().to_string();
    let f = crate::io::text::open(&a.profile).with_context(|| format!("cannot open {name}"))?;
    let table = read_stations(f, &name)?;
    let points: Vec<(f64, f64, f64)> = table
        .rows
        .iter()
        .map(|r| (r.md_m, r.inclination_rad, r.azimuth_rad))
        .collect();
    let profile = WellProfile::new(&points).with_context(|| format!("{name}: not a usable profile"))?;
    let sensor = sensor_of(a.log.sensor.as_deref(), &a.log.sensor_flags)?;
    let mut site = Site::at_latitude(a.log.latitude.to_radians());
    if let Some(g) = a.log.gravity_mps2 {
        site.gravity_mps2 = g;
    }
    let plan = ContinuousPlan {
        spec: sensor.spec(),
        acquisition: sensor.acquisition(),
        speed_mps: a.speed,
        into_hole: !a.out_of_hole,
        settle_s: a.log.settle,
        rest_margin_s: a.log.rest_margin,
        end_station: a.end_station,
        mid_stations_m: a.station_at.clone(),
        housing_toolface_rad: a.toolface_deg.map(f64::to_radians),
        twist_rate_rps: a.twist_rate_dps.to_radians(),
        twist_noise_rps: a.twist_noise_dps.to_radians(),
        frame_gain_per_s: a.frame_gain,
        motor_max_rps: a.motor_max_dps.to_radians(),
        run_bias_shift_rps: crate::units::dph_to_rps(a.run_bias_shift_dph),
        seed: a.log.seed,
        ..ContinuousPlan::new(profile, site)
    };
    if plan.acquisition.sample_rate_hz > MAX_RATE_HZ {
        bail!(
            "sample rate {} Hz: at most {MAX_RATE_HZ} Hz (t_s is written to 4 decimals)",
            plan.acquisition.sample_rate_hz
        );
    }
    plan.validate()?;
    let sim = ContinuousSimulator::new(&plan);
    check_size(
        "continuous",
        sim.sample_count(),
        plan.acquisition.sample_rate_hz,
        &format!(
            "the --profile's {:.1} m at --speed {} m/s, and stations of 5 positions of --tau {} s",
            plan.profile.md_range_m().1 - plan.profile.md_range_m().0,
            plan.speed_mps,
            plan.acquisition.tau_s
        ),
    )?;
    let meta = crate::survey::monte_carlo::log_metadata(
        a.log.latitude,
        &plan.site,
        "continuous",
        &plan.acquisition,
        plan.seed,
    );
    let count = sim.sample_count();
    // The end station's truth is complete only once the stream has passed it.
    let mut run = sim.clone();
    let log_name = write_log(run.by_ref(), count, &meta, &a.log.output, a.log.jsonl, a.log.quiet)?;
    if let Some(p) = &a.log.truth {
        let mut f = AtomicFile::create(p)?;
        write_continuous_truth(&mut f, &plan, a.log.latitude, run.truth())
            .with_context(|| format!("cannot write {}", p.display()))?;
        f.commit()?;
    }
    super::note(
        a.log.quiet,
        format!(
            "{log_name}: {count} samples, run {:.1} s from md {:.2} to {:.2} m",
            run.truth().t_run_end_s - run.truth().t_run_start_s,
            run.truth().md_start_m,
            run.truth().md_end_m
        ),
    );
    Ok(())
}

/// The continuous truth: metadata with the drawn run errors, then the hole every metre
/// (`md_m,inclination_deg,azimuth_deg`, a stations file `trajectory` reads).
fn write_continuous_truth(
    w: &mut dyn Write,
    plan: &ContinuousPlan,
    latitude_deg: f64,
    t: &ContinuousTruth,
) -> Result<()> {
    writeln!(w, "# gyrosurvey-truth 1")?;
    writeln!(w, "# latitude_deg = {latitude_deg}")?;
    writeln!(w, "# gravity_mps2 = {}", plan.site.gravity_mps2)?;
    writeln!(w, "# seed = {}", plan.seed)?;
    writeln!(w, "# mode = continuous")?;
    writeln!(
        w,
        "# start_gyro_bias_dph = {}",
        rps_to_dph(t.start_station.gyro_bias_rps)
    )?;
    writeln!(w, "# run_bias_shift_dph = {}", rps_to_dph(t.run_bias_shift_rps))?;
    if !t.mid_stations.is_empty() {
        let mds: Vec<String> = t.mid_stations.iter().map(|m| m.md_m.to_string()).collect();
        writeln!(w, "# mid_stations_md_m = {}", mds.join(","))?;
    }
    writeln!(w, "# t_run_start_s = {}", t.t_run_start_s)?;
    writeln!(w, "# t_run_end_s = {}", t.t_run_end_s)?;
    writeln!(w, "md_m,inclination_deg,azimuth_deg")?;
    let (lo, hi) = plan.profile.md_range_m();
    let mut md = lo;
    while md <= hi + 1e-9 {
        let p = plan.profile.at(md);
        writeln!(
            w,
            "{md:.3},{:.6},{:.6}",
            p.inclination_rad.to_degrees(),
            wrap_360(p.azimuth_rad.to_degrees())
        )?;
        md = if md < hi && md + 1.0 > hi { hi } else { md + 1.0 };
    }
    Ok(())
}

/// Streams `samples` into `output` (atomically) as CSV or JSON Lines, with a progress
/// bar; returns the log's name for messages.
pub(crate) fn write_log(
    samples: impl Iterator<Item = Sample>,
    count: u64,
    meta: &Metadata,
    output: &Path,
    jsonl: bool,
    quiet: bool,
) -> Result<String> {
    let jsonl = jsonl || LogFormat::from_path(output) == Some(LogFormat::JsonLines);
    let format = if jsonl { LogFormat::JsonLines } else { LogFormat::Csv };
    let out = AtomicFile::create(output)?;
    let log_name = output.display().to_string();
    let mut writer =
        LogWriter::new(out, meta, LogColumns::all(), format).with_context(|| format!("cannot write {log_name}"))?;
    let pb = super::progress_bar(count, quiet, "simulate");
    if let Ok(style) = indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} samples ({eta})") {
        pb.set_style(style.progress_chars("=> "));
    }
    for (i, s) in samples.enumerate() {
        writer.write(&s).with_context(|| format!("cannot write {log_name}"))?;
        if i % 8192 == 0 {
            pb.set_position(i as u64);
        }
    }
    pb.finish_and_clear();
    writer
        .into_inner()
        .with_context(|| format!("cannot write {log_name}"))?
        .commit()?;
    Ok(log_name)
}

/// The sensor model: the file (data-sheet units) or the defaults, then the flags.
fn sensor_of(sensor: Option<&Path>, f: &SensorFlags) -> Result<SensorFile> {
    let mut sensor = match sensor {
        Some(p) => read_sensor_file(p)?,
        None => SensorFile::default(),
    };

    let overrides = [
        (&mut sensor.gyro_bias_dph, f.gyro_bias_dph),
        (&mut sensor.gyro_drift_dph_per_h, f.gyro_drift_dph_per_h),
        (&mut sensor.gyro_arw_dprh, f.gyro_arw_dprh),
        (&mut sensor.gyro_bias_instability_dph, f.gyro_bias_instability_dph),
        (&mut sensor.accel_bias_g, f.accel_bias_g),
        (&mut sensor.accel_scale, f.accel_scale),
        (&mut sensor.accel_noise_g_rhz, f.accel_noise_g_rhz),
        (&mut sensor.frame_position_error_deg, f.frame_error_deg),
        (&mut sensor.tau_s, f.tau),
        (&mut sensor.turn_time_s, f.turn_time),
        (&mut sensor.sample_rate_hz, f.rate),
    ];
    for (field, flag) in overrides {
        if flag.is_some() {
            *field = flag;
        }
    }
    if let Some(k) = &f.gyro_g_sensitivity_dph_per_g {
        let [x, y, z] = k[..] else {
            bail!(
                "--gyro-g-sensitivity-dph-per-g: give three numbers X,Y,Z, not {}",
                k.len()
            );
        };
        sensor.gyro_g_sensitivity_dph_per_g = Some([x, y, z]);
    }
    Ok(sensor)
}

/// The plan from the arguments: stations, site, sensor file then flags.
fn build_plan(a: &PointArgs) -> Result<PointSurveyPlan> {
    let stations = match (&a.stations, a.md) {
        (Some(path), _) => {
            let name = path.display().to_string();
            let f = crate::io::text::open(path).with_context(|| format!("cannot open {name}"))?;
            let table = read_stations(f, &name)?;
            table
                .rows
                .iter()
                .map(|r| StationPlan {
                    md_m: r.md_m,
                    inclination_rad: r.inclination_rad,
                    azimuth_rad: r.azimuth_rad,
                    housing_toolface_rad: r.toolface_rad,
                })
                .collect()
        }
        (None, Some(md_m)) => {
            let inclination_deg = a.inclination_deg.unwrap_or(0.0);
            if !(0.0..=180.0).contains(&inclination_deg) {
                bail!("--inclination-deg {inclination_deg}: must be within [0, 180]");
            }
            vec![StationPlan {
                md_m,
                inclination_rad: inclination_deg.to_radians(),
                azimuth_rad: a.azimuth_deg.unwrap_or(0.0).to_radians(),
                housing_toolface_rad: a.toolface_deg.map(f64::to_radians),
            }]
        }
        (None, None) => bail!("give --stations FILE or --md M --inclination-deg I --azimuth-deg A"),
    };
    let sensor = sensor_of(a.log.sensor.as_deref(), &a.log.sensor_flags)?;
    let latitude_rad = a.log.latitude.to_radians();
    let mut site = Site::at_latitude(latitude_rad);
    if let Some(g) = a.log.gravity_mps2 {
        site.gravity_mps2 = g;
    }
    Ok(PointSurveyPlan {
        spec: sensor.spec(),
        acquisition: sensor.acquisition(),
        travel_speed_mps: a.speed,
        settle_s: a.log.settle,
        rest_margin_s: a.log.rest_margin,
        seed: a.log.seed,
        ..PointSurveyPlan::new(stations, site)
    })
}

/// The truth file: one row per station (see the module doc of `core::simulate::point` for what
/// each value means).
fn write_truth(w: &mut dyn Write, plan: &PointSurveyPlan, latitude_deg: f64, truth: &[StationTruth]) -> Result<()> {
    writeln!(w, "# gyrosurvey-truth 1")?;
    writeln!(w, "# latitude_deg = {latitude_deg}")?;
    writeln!(w, "# gravity_mps2 = {}", plan.site.gravity_mps2)?;
    writeln!(w, "# seed = {}", plan.seed)?;
    writeln!(
        w,
        "station,md_m,inclination_deg,azimuth_deg,toolface_deg,heading_deg,gyro_bias_dph,gyro_drift_dph_per_h,\
         frame1_deg,frame2_deg,frame3_deg,frame4_deg,frame5_deg,t_start_s,t_end_s,housing_toolface_deg"
    )?;
    for t in truth {
        write!(
            w,
            "{},{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            t.station,
            t.md_m,
            t.inclination_rad.to_degrees(),
            wrap_360(t.azimuth_rad.to_degrees()),
            wrap_360(t.toolface_rad.to_degrees()),
            wrap_360(t.heading_rad.to_degrees()),
            rps_to_dph(t.gyro_bias_rps),
            rps_to_dph(t.gyro_drift_rps_per_s) * 3600.0,
        )?;
        for f in t.frame_angles_rad {
            write!(w, ",{:.6}", f.to_degrees())?;
        }
        writeln!(
            w,
            ",{:.4},{:.4},{:.6}",
            t.t_start_s,
            t.t_end_s,
            wrap_360(t.housing_toolface_rad.to_degrees())
        )?;
    }
    Ok(())
}

/// The factory calibration of the simulated probe (docs/FORMATS.md section 4): the
/// systematic g-sensitivity, which the processor must remove (docs/METHOD.md section 3). The
/// drawn residual is not in it: that is what calibration cannot know.
fn write_calibration(w: &mut dyn Write, plan: &PointSurveyPlan) -> Result<()> {
    let k = plan
        .spec
        .gyro_g_sensitivity_rps_per_mps2
        .map(|x| rps_to_dph(x) * STANDARD_GRAVITY_MPS2);
    let doc = serde_json::json!({ "gyro_g_sensitivity_dph_per_g": [k.x, k.y, k.z] });
    serde_json::to_writer_pretty(&mut *w, &doc)?;
    writeln!(w)?;
    Ok(())
}

/// The calibration file as the log's metadata names it: relative to the log's directory
/// when both are in the same one, else absolute.
fn relative_to_log(cal: &Path, log: &Path) -> Result<String> {
    let dir = |p: &Path| -> Result<PathBuf> {
        let parent = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        std::fs::canonicalize(parent).with_context(|| format!("cannot find directory {}", parent.display()))
    };
    let name = cal
        .file_name()
        .with_context(|| format!("{}: not a file name", cal.display()))?;
    let cal_dir = dir(cal)?;
    Ok(if cal_dir == dir(log)? {
        name.to_string_lossy().into_owned()
    } else {
        cal_dir.join(name).display().to_string()
    })
}
