//! `gyrosurvey device info|station|stream|emulate`: the probe over a serial line
//! (docs/CLI.md "The device commands"; the protocol in docs/PROTOCOL.md).
//!
//! ```text
//! gyrosurvey device emulate --latitude 60 --inclination-deg 30 --azimuth-deg 120 --time-scale 20
//! gyrosurvey device info    --port /dev/pts/3
//! gyrosurvey device station --port /dev/pts/3 --tau 40 --latitude 60 -o st1.csv
//! gyrosurvey device stream  --port /dev/pts/3 --rate-hz 1000 --duration-s 60 -o run.csv
//! ```
//!
//! The logs are raw logs (docs/FORMATS.md section 1) written as the samples arrive; `ingest`,
//! `compass`, `continuous` and `survey` read them as they are. Exit status 1 when the
//! probe fails (the message names the port), with the log flushed and synced first.

use super::compass::{compass_file, write_solutions, SolveArgs};
use super::{note, Common};
use crate::cmd::Format;
use crate::core::earth::Site;
use crate::core::simulate::WellProfile;
use crate::device::emulator::{Emulator, Faults, Pose, ProbeConfig, ProfileRun};
use crate::device::host::{self, LogRequest, ProbeInfo, Session};
use crate::device::line::{open_port, open_pty};
use crate::device::link::LinkOptions;
use crate::io::output::{render_table, Guard};
use crate::io::stations_file::read_stations;
use anyhow::{Context, Result};
use schemars::JsonSchema;
use serde::Serialize;
use serialport::TTYPort;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Baud rates a serial line may be given.
const BAUD: std::ops::RangeInclusive<i64> = 50..=12_000_000;
/// Depths a flag may give, m: from above the datum (a rig floor) to deeper than any well.
const MD_MIN_M: f64 = -1000.0;
const MD_MAX_M: f64 = 20_000.0;
/// The longest time a device flag may give, s (about 115 days).
const TIME_MAX_S: f64 = 1e7;

#[derive(Debug, clap::Subcommand)]
pub enum Which {
    /// Identify the probe on a port: serial number, firmware, protocol, calibration, state.
    Info(InfoArgs),
    /// Take a five-position point station into a raw log and print its result.
    Station(StationArgs),
    /// Log samples continuously until Ctrl-C or --duration-s.
    Stream(StreamArgs),
    /// A probe emulator on a pseudo-terminal (prints `port: /dev/pts/N` first) or --port.
    Emulate(EmulateArgs),
}

/// The line and the host's patience (every device command that talks to a probe).
#[derive(Debug, Clone, clap::Args)]
pub struct LinkArgs {
    /// The probe's serial device (or the pseudo-terminal of `device emulate`).
    #[arg(long, value_name = "PATH")]
    pub port: String,
    /// Baud rate of the line, 8N1 (a pseudo-terminal ignores it).
    #[arg(long, value_name = "N", default_value_t = 921_600, value_parser = clap::value_parser!(u32).range(BAUD))]
    pub baud: u32,
    /// How long to wait for a reply before sending a command again, s (at most 3600).
    #[arg(long, value_name = "S", default_value_t = 2.0, value_parser = super::values::within(0.01, 3600.0, "s"))]
    pub timeout_s: f64,
    /// How many times a command is sent again (same sequence number) before giving up
    /// (at most 100).
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=100))]
    pub retries: u32,
}

#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    #[command(flatten)]
    pub link: LinkArgs,
    /// Output form.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// What `station` and `stream` share: the line, the log, what the log records.
#[derive(Debug, Clone, clap::Args)]
pub struct AcquireArgs {
    #[command(flatten)]
    pub link: LinkArgs,
    /// The raw log to write (CSV). Never replaced: an existing file needs --resume.
    #[arg(short = 'o', long = "output", value_name = "LOG", value_parser = super::values::file_output)]
    pub output: PathBuf,
    /// Continue the station or stream of LOG after a lost link or a stop.
    #[arg(long)]
    pub resume: bool,
    /// Sample rate, Hz.
    #[arg(long, value_name = "R", default_value_t = 100, value_parser = clap::value_parser!(u16).range(1..=10_000))]
    pub rate_hz: u16,
    /// Latitude, deg (north positive): recorded in the log as `latitude_deg`.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = super::values::within(-90.0, 90.0, "deg"))]
    pub latitude: Option<f64>,
    /// The cable depth, m, for every sample (instead of the probe's depth input).
    #[arg(long, value_name = "M", allow_hyphen_values = true, value_parser = super::values::within(MD_MIN_M, MD_MAX_M, "m"))]
    pub depth_m: Option<f64>,
    /// No progress notes on stderr.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Debug, clap::Args)]
pub struct StationArgs {
    #[command(flatten)]
    pub acquire: AcquireArgs,
    /// Rest beyond --tau at every position, s, 1 to 600: the station finder drops the first
    /// and the last half second of each rest.
    #[arg(long, value_name = "S", default_value_t = 2.0, value_parser = super::values::within(1.0, 600.0, "s"))]
    pub margin_s: f64,
    /// The result's form (on stdout).
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// A calibration file for the result (*.cal.json).
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
    /// How the result is computed (--tau is required: the averaging time per position).
    #[command(flatten)]
    pub solve: SolveArgs,
}

#[derive(Debug, clap::Args)]
pub struct StreamArgs {
    #[command(flatten)]
    pub acquire: AcquireArgs,
    /// Stop after this much time of samples, s (else at Ctrl-C).
    #[arg(long, value_name = "S", value_parser = super::values::above(0.0, TIME_MAX_S, "s"))]
    pub duration_s: Option<f64>,
    /// Begin with a five-position station of this averaging time (the start station of a
    /// continuous run), then turn the gyro into the apsidal plane and stream.
    #[arg(long, value_name = "S", value_parser = super::values::above(0.0, 3600.0, "s"))]
    pub tau: Option<f64>,
    /// Rest beyond --tau at every position of the start station, s.
    #[arg(long, value_name = "S", default_value_t = 2.0, value_parser = super::values::within(1.0, 600.0, "s"))]
    pub margin_s: f64,
}

#[derive(Debug, clap::Args)]
pub struct EmulateArgs {
    /// Serve on this serial device instead of a new pseudo-terminal.
    #[arg(long, value_name = "PATH")]
    pub port: Option<String>,
    /// Latitude of the site, deg.
    #[arg(long, value_name = "DEG", default_value_t = 60.0, allow_hyphen_values = true, value_parser = super::values::within(-90.0, 90.0, "deg"))]
    pub latitude: f64,
    /// Azimuth of the hole, deg clockwise from north.
    #[arg(long, value_name = "A", default_value_t = 0.0, allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
    pub azimuth_deg: f64,
    /// Inclination of the hole, deg from the vertical.
    #[arg(long, value_name = "I", default_value_t = 0.0, value_parser = super::values::within(0.0, 180.0, "deg"))]
    pub inclination_deg: f64,
    /// Toolface of the housing (the frame's toolface at frame angle 0), deg.
    #[arg(long, value_name = "T", default_value_t = 0.0, allow_hyphen_values = true, value_parser = super::values::within(-360.0, 360.0, "deg"))]
    pub toolface_deg: f64,
    /// Measured depth of the probe, m.
    #[arg(long, value_name = "M", default_value_t = 100.0, allow_hyphen_values = true, value_parser = super::values::within(MD_MIN_M, MD_MAX_M, "m"))]
    pub md_m: f64,
    /// Follow this well profile (*.stations.csv) for continuous runs.
    #[arg(long, value_name = "FILE", requires = "speed_mps")]
    pub profile: Option<PathBuf>,
    /// Winch speed along the profile, m/s.
    #[arg(long, value_name = "V", requires = "profile", value_parser = super::values::above(0.0, 10.0, "m/s"))]
    pub speed_mps: Option<f64>,
    /// The winch starts at this probe time, s (the start station is taken before).
    #[arg(long, value_name = "S", default_value_t = 300.0, value_parser = super::values::within(0.0, TIME_MAX_S, "s"))]
    pub run_at_s: f64,
    /// Sensor specification (*.sensor.json): errors and the frame's turn time.
    #[arg(long, value_name = "FILE")]
    pub sensor: Option<PathBuf>,
    /// Seed of every random draw.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub seed: u64,
    /// Bit error rate on the line (both directions).
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = super::values::within(0.0, 1.0, ""))]
    pub ber: f64,
    /// Probability that a byte is lost.
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = super::values::within(0.0, 1.0, ""))]
    pub drop: f64,
    /// Probability that a byte is doubled.
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = super::values::within(0.0, 1.0, ""))]
    pub dup: f64,
    /// The probe hangs (reads and sends nothing) at this probe time, s...
    #[arg(long, value_name = "S", value_parser = super::values::within(0.0, TIME_MAX_S, "s"))]
    pub stall_after_s: Option<f64>,
    /// ...for this long (default: for ever).
    #[arg(long, value_name = "S", value_parser = super::values::within(0.0, TIME_MAX_S, "s"))]
    pub stall_for_s: Option<f64>,
    /// The line goes dead at this probe time, s (the port closes)...
    #[arg(long, value_name = "S", value_parser = super::values::within(0.0, TIME_MAX_S, "s"))]
    pub disconnect_after_s: Option<f64>,
    /// ...and a new one opens this much probe time later (announced as `port: ...` again).
    #[arg(long, value_name = "S", default_value_t = 5.0, value_parser = super::values::within(0.0, TIME_MAX_S, "s"))]
    pub reconnect_after_s: f64,
    /// The probe reboots at this probe time, s.
    #[arg(long, value_name = "S", value_parser = super::values::within(0.0, TIME_MAX_S, "s"))]
    pub reboot_after_s: Option<f64>,
    /// The probe's clock freezes at this probe time, s, while samples keep coming (a
    /// firmware fault, for testing the host).
    #[arg(long, value_name = "S", value_parser = super::values::within(0.0, TIME_MAX_S, "s"))]
    pub freeze_clock_after_s: Option<f64>,
    /// The frame motor never finishes a rotation: its status says moving for ever.
    #[arg(long)]
    pub motor_stuck: bool,
    /// Sample indices jump by about 2^32 at this probe time, s.
    #[arg(long, value_name = "S", value_parser = super::values::within(0.0, TIME_MAX_S, "s"))]
    pub index_jump_after_s: Option<f64>,
    /// The stop-sampling ack claims 2^32 - 1 samples were sent.
    #[arg(long)]
    pub lying_stop_ack: bool,
    /// Probe seconds per wall second (a station of tau 40 s in a few seconds), 0.001 to 1000.
    #[arg(long, value_name = "K", default_value_t = 1.0, value_parser = super::values::within(1e-3, 1e3, ""))]
    pub time_scale: f64,
    /// The line's baud rate: sample rates it cannot carry are refused.
    #[arg(long, value_name = "N", default_value_t = 921_600, value_parser = clap::value_parser!(u32).range(BAUD))]
    pub baud: u32,
    /// The probe's serial number.
    #[arg(long, value_name = "TEXT", default_value = "EMU-0001")]
    pub serial: String,
    /// The probe's calibration id.
    #[arg(long, value_name = "TEXT", default_value = "CAL-EMU-NEUTRAL")]
    pub calibration_id: String,
    /// No statistics on stderr at the end.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(w: Which) -> Result<()> {
    match w {
        Which::Info(a) => run_info(a),
        Which::Station(a) => run_station(a),
        Which::Stream(a) => run_stream(a),
        Which::Emulate(a) => run_emulate(a),
    }
}

use super::values::usage;

fn link_options(l: &LinkArgs) -> Result<LinkOptions> {
    Ok(LinkOptions {
        timeout: Duration::from_secs_f64(l.timeout_s),
        retries: l.retries,
    })
}

/// Opens the port and says hello.
fn connect(l: &LinkArgs) -> Result<Session<TTYPort>> {
    Ok(host::connect(&l.port, l.baud, link_options(l)?)?)
}

/// A flag that Ctrl-C (and SIGTERM) set: the process's one handler (`cmd::signal`).
fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    Ok(super::signal::stop_flag())
}

fn run_info(a: InfoArgs) -> Result<()> {
    let mut s = connect(&a.link)?;
    let info = s.info()?;
    let doc = DeviceInfoDoc::new(&info, &a.link, s.link.corrupted_frames(), s.link.stats().retries);
    let mut out = std::io::stdout().lock();
    match a.format {
        Format::Json => crate::io::json::write(&mut out, &doc)?,
        Format::Csv => {
            let rows = doc.rows()?;
            let mut w = csv::Writer::from_writer(out);
            w.write_record(rows.iter().map(|(k, _)| k))?;
            w.write_record(rows.iter().map(|(_, v)| v))?;
            w.flush()?;
        }
        Format::Table => {
            let cells: Vec<Vec<String>> = doc.rows()?.into_iter().map(|(k, v)| vec![k, v]).collect();
            write!(out, "{}", render_table(&["key", "value"], &cells))?;
        }
    }
    Ok(())
}

/// `device info --format json` (docs/schema/device-info.schema.json): the facts about the
/// probe, in the order the table and the CSV give them.
#[derive(Debug, Serialize, JsonSchema)]
pub struct DeviceInfoDoc {
    /// The serial device, as given.
    pub port: String,
    /// The line's baud rate.
    pub baud: u32,
    pub serial: String,
    pub firmware: String,
    pub protocol_version: u16,
    /// The calibration constants loaded in the probe.
    pub calibration_id: String,
    /// Boots since manufacture.
    pub boot_count: u32,
    /// Highest sample rate the probe can acquire, Hz.
    pub max_rate_hz: u16,
    /// The probe's clock, s.
    pub probe_time_s: f64,
    /// Frame angle and the motor's target, deg; null where the probe's value is not finite.
    pub frame_deg: Option<f64>,
    pub target_deg: Option<f64>,
    /// `idle`, `moving` or `fault`.
    pub motor: String,
    /// Sample rate while sampling, Hz; 0 when not sampling.
    pub sampling_hz: u16,
    /// Temperature, degrees Celsius; null where not finite.
    pub temp_c: Option<f64>,
    /// Depth the probe was told, m; null where not finite.
    pub depth_m: Option<f64>,
    /// The probe's error bits (docs/PROTOCOL.md).
    pub errors: u16,
    /// Frames the probe received that were not good frames.
    pub probe_rx_bad_frames: u32,
    /// Frames this host received that were not good frames.
    pub corrupted_frames: u64,
    /// Commands this host sent again.
    pub retries: u64,
}

impl DeviceInfoDoc {
    fn new(i: &ProbeInfo, l: &LinkArgs, corrupted: u64, retries: u64) -> DeviceInfoDoc {
        let (id, st) = (&i.identity, &i.status);
        let num = |x: f32| Some(f64::from(x)).filter(|x| x.is_finite());
        DeviceInfoDoc {
            port: l.port.clone(),
            baud: l.baud,
            serial: id.serial.clone(),
            firmware: id.firmware.clone(),
            protocol_version: id.protocol_version,
            calibration_id: id.calibration_id.clone(),
            boot_count: id.boot_count,
            max_rate_hz: id.max_rate_hz,
            probe_time_s: st.probe_time_us as f64 * 1e-6,
            frame_deg: num(st.frame_rad.to_degrees()),
            target_deg: num(st.target_rad.to_degrees()),
            motor: format!("{:?}", st.motor).to_lowercase(),
            sampling_hz: st.sampling_hz,
            temp_c: num(st.temp_c),
            depth_m: num(st.depth_m),
            errors: st.errors,
            probe_rx_bad_frames: st.rx_bad_frames,
            corrupted_frames: corrupted,
            retries,
        }
    }

    /// The keys and values as text, in the document's order (the table's and the CSV's
    /// rows: the one list of keys is the struct's); a string without quotes, null empty.
    fn rows(&self) -> Result<Vec<(String, String)>> {
        Ok(crate::io::json::JsonObject::of(self)?
            .0
            .into_iter()
            .map(|(k, v)| {
                let v = match v {
                    serde_json::Value::String(s) => s,
                    serde_json::Value::Null => String::new(),
                    other => other.to_string(),
                };
                (k, v)
            })
            .collect())
    }
}

/// Checks what `station` and `stream` are given before any work.
fn check_acquire(a: &AcquireArgs) -> Result<()> {
    if !crate::device::emulator::link_carries(a.rate_hz, a.link.baud) {
        return Err(usage(format!(
            "--rate-hz {}: the sample frames need more than 90 % of {} baud",
            a.rate_hz, a.link.baud
        )));
    }
    Ok(())
}

/// Refuses a log that is one of the command's inputs or a folder, before the probe is
/// touched (the one output rule, [`Guard`]).
fn guard_log(a: &AcquireArgs, calibration: Option<&Path>, sensor: Option<&Path>) -> Result<()> {
    Ok(Guard::new()
        .output(&a.output, "the -o log of this command")
        .maybe_input(calibration, "the --calibration file of this command")
        .maybe_input(sensor, "the --sensor file of this command")
        .check()?)
}

/// Opens the probe and the log of an acquisition; the frame position to go on with.
fn begin(
    a: &AcquireArgs,
    mode: &str,
    tau_s: Option<f64>,
    note: &mut dyn FnMut(String),
) -> Result<(Session<TTYPort>, u8)> {
    let mut s = connect(&a.link)?;
    s.set_depth(a.depth_m);
    let id = &s.identity;
    note(format!(
        "probe {} (firmware {}, protocol {}, calibration {}, boot {}) on {}",
        id.serial, id.firmware, id.protocol_version, id.calibration_id, id.boot_count, a.link.port
    ));
    let req = LogRequest {
        path: &a.output,
        resume: a.resume,
        mode,
        rate_hz: a.rate_hz,
        latitude_deg: a.latitude,
        tau_s,
    };
    let first = s.begin_log(&req, note)?;
    Ok((s, first))
}

fn run_station(a: StationArgs) -> Result<()> {
    check_acquire(&a.acquire)?;
    let Some(tau) = a.solve.tau else {
        return Err(usage("device station needs --tau S (the averaging time per position)"));
    };
    guard_log(&a.acquire, a.calibration.as_deref(), a.solve.sensor.as_deref())?;
    let quiet = a.acquire.quiet;
    let stop = interrupt_flag()?;
    let mut say = |m: String| note(quiet, m);
    let (mut s, first) = begin(&a.acquire, "point", Some(tau), &mut say)?;
    let r = s.take_station(first, tau + a.margin_s, a.acquire.rate_hz, &stop, &mut say);
    if let Err(e) = r {
        let e = s.wind_down(e);
        note(quiet, s.summary());
        return Err(anyhow::Error::new(e).context(format!("station into {} stopped", a.acquire.output.display())));
    }
    s.stop_sampling()?;
    s.sync()?;
    note(quiet, s.summary());
    let log = s.finish_log()?;
    let has_latitude =
        a.acquire.latitude.is_some() || log.as_ref().is_some_and(|l| l.metadata().get("latitude_deg").is_some());
    if !has_latitude {
        note(
            quiet,
            format!(
                "no latitude: compass the station with `gyrosurvey compass {} --latitude DEG`",
                a.acquire.output.display()
            ),
        );
        return Ok(());
    }
    let common = Common {
        format: a.format,
        output: None,
        latitude: a.acquire.latitude,
        calibration: a.calibration.clone(),
        quiet: true,
    };
    let result = compass_file(&a.acquire.output, &a.solve, &common)?;
    let mut out = std::io::stdout().lock();
    // The station as the probe sees it: metres, true north (the gyro's).
    let north = super::north::North::true_north();
    let edge = super::listing::Edge {
        unit: crate::io::stations_file::LengthUnit::Metre,
        north: &north,
    };
    write_solutions(&mut out, a.format, &result, &edge)?;
    Ok(())
}

fn run_stream(a: StreamArgs) -> Result<()> {
    check_acquire(&a.acquire)?;
    guard_log(&a.acquire, None, None)?;
    let quiet = a.acquire.quiet;
    let stop = interrupt_flag()?;
    let mut say = |m: String| note(quiet, m);
    let (mut s, first) = begin(&a.acquire, "continuous", a.tau, &mut say)?;
    let rate = a.acquire.rate_hz;
    let r = (|| -> crate::device::Result<()> {
        if let (Some(tau), false) = (a.tau, a.acquire.resume && first == 0) {
            s.take_station(first, tau + a.margin_s, rate, &stop, &mut say)?;
            let hold = s.apsidal_frame_angle(&stop)?;
            say(format!(
                "start station done; frame to {:.2} deg (gyro in the apsidal plane)",
                hold.to_degrees()
            ));
            s.rotate_to(hold, &stop)?;
            s.event("stream_start", &[])?;
        } else {
            s.event("stream_start", &[])?;
            s.start_sampling(rate)?;
        }
        s.stream(rate, a.duration_s, &stop, &mut say)?;
        s.stop_sampling()?;
        let why = if stop.load(Ordering::Relaxed) {
            "interrupted"
        } else {
            "duration"
        };
        s.event("stream_stop", &[("reason", why.into())])?;
        s.sync()
    })();
    if let Err(e) = r {
        let e = s.wind_down(e);
        note(quiet, s.summary());
        return Err(anyhow::Error::new(e).context(format!("stream into {} stopped", a.acquire.output.display())));
    }
    println!("{}", s.summary());
    s.finish_log()?;
    Ok(())
}

/// The profile of `--profile` (a stations file: md, inclination, azimuth).
fn read_profile(path: &Path) -> Result<WellProfile> {
    let name = path.display().to_string();
    let f = crate::io::text::open(path).with_context(|| format!("cannot open {name}"))?;
    let rows = read_stations(f, &name)?.rows;
    let points: Vec<(f64, f64, f64)> = rows
        .iter()
        .map(|r| (r.md_m, r.inclination_rad, r.azimuth_rad))
        .collect();
    WellProfile::new(&points).with_context(|| format!("{name}: not a usable profile"))
}

fn run_emulate(a: EmulateArgs) -> Result<()> {
    let mut cfg = ProbeConfig::new(
        Site::at_latitude(a.latitude.to_radians()),
        Pose {
            md_m: a.md_m,
            inclination_rad: a.inclination_deg.to_radians(),
            azimuth_rad: a.azimuth_deg.to_radians(),
            housing_toolface_rad: a.toolface_deg.to_radians(),
        },
    );
    if let Some(p) = &a.sensor {
        let f = crate::io::sensor_file::read_sensor_file(p)?;
        cfg.spec = f.spec();
        cfg.turn_time_s = f.acquisition().turn_time_s;
    }
    if let (Some(p), Some(v)) = (&a.profile, a.speed_mps) {
        cfg.run = Some(ProfileRun {
            profile: read_profile(p)?,
            speed_mps: v,
            start_s: a.run_at_s,
        });
    }
    cfg.seed = a.seed;
    cfg.baud = a.baud;
    cfg.serial = a.serial.clone();
    cfg.calibration_id = a.calibration_id.clone();
    if let Err(e) = cfg.validate() {
        return Err(usage(format!("the emulated probe: {e}")));
    }
    let faults = Faults {
        bit_error_rate: a.ber,
        drop_rate: a.drop,
        dup_rate: a.dup,
        stall_after_s: a.stall_after_s,
        stall_for_s: a.stall_for_s,
        disconnect_after_s: a.disconnect_after_s,
        reconnect_after_s: a.reconnect_after_s,
        reboot_after_s: a.reboot_after_s,
        freeze_clock_after_s: a.freeze_clock_after_s,
        motor_stuck: a.motor_stuck,
        index_jump_after_s: a.index_jump_after_s,
        lying_stop_ack: a.lying_stop_ack,
    };
    if let Err(e) = faults.validate() {
        return Err(usage(format!("faults: {e}")));
    }
    let stop = interrupt_flag()?;
    let mut emu = Emulator::new(cfg, faults, a.time_scale);
    let (fixed, baud) = (a.port.clone(), a.baud);
    let mut connect = || -> std::io::Result<TTYPort> {
        let (port, path) = match &fixed {
            Some(p) => (open_port(p, baud)?, p.clone()),
            None => open_pty()?,
        };
        // The first line of stdout (and one more after every reconnect): the path to open.
        let mut out = std::io::stdout().lock();
        writeln!(out, "port: {path}")?;
        out.flush()?;
        Ok(port)
    };
    emu.serve(&mut connect, &stop).context("the emulator's line failed")?;
    if !a.quiet {
        eprintln!("emulator: stopped: {}", serde_json::to_string(emu.stats())?);
    }
    Ok(())
}
