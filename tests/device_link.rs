//! The probe link end to end over a real pseudo-terminal: the library emulator serves on
//! the master side in a thread, the host opens the slave path with the real `serialport`
//! stack, exactly as `device station` and `device stream` do (issue #6 item 4).
//!
//! Probe time runs faster than the wall clock (`time_scale`) so that stations of tau 40 s
//! and a 60 s stream at 1 kHz take seconds; every byte still goes through the pty. Nothing
//! here asserts on wall-clock durations: timeouts are hang guards.

mod common;

use gyrosurvey::core::earth::Site;
use gyrosurvey::device::emulator::{Emulator, EmulatorStats, Faults, Pose, ProbeConfig};
use gyrosurvey::device::host::{connect, LogRequest, Session};
use gyrosurvey::device::line::{open_port, open_pty, Line};
use gyrosurvey::device::link::{Link, LinkError, LinkOptions};
use gyrosurvey::device::message::{Message, RotateMode};
use gyrosurvey::io::log_reader::{open_log, ReadOptions};
use gyrosurvey::io::meta::Metadata;
use serialport::TTYPort;
use std::collections::BTreeSet;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

const LATITUDE_DEG: f64 = 60.0;
const AZIMUTH_DEG: f64 = 120.0;

fn probe(seed: u64) -> ProbeConfig {
    let mut c = ProbeConfig::new(
        Site::at_latitude(LATITUDE_DEG.to_radians()),
        Pose {
            md_m: 250.0,
            inclination_rad: 30f64.to_radians(),
            azimuth_rad: AZIMUTH_DEG.to_radians(),
            housing_toolface_rad: 20f64.to_radians(),
        },
    );
    c.seed = seed;
    c
}

/// The library emulator serving on a fresh pseudo-terminal in a thread.
struct Running {
    port: String,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<EmulatorStats>>,
}

impl Running {
    fn start(cfg: ProbeConfig, faults: Faults, time_scale: f64) -> Running {
        let (master, port) = open_pty().unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::spawn(move || {
            let mut emu = Emulator::new(cfg, faults, time_scale);
            emu.record_samples(true);
            let mut master = Some(master);
            let mut connect = || master.take().ok_or_else(|| std::io::Error::other("one line only"));
            emu.serve(&mut connect, &flag).unwrap();
            emu.stats().clone()
        });
        Running {
            port,
            stop,
            thread: Some(thread),
        }
    }

    fn finish(mut self) -> EmulatorStats {
        self.stop.store(true, Ordering::SeqCst);
        self.thread.take().unwrap().join().unwrap()
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}

fn opts(timeout_s: f64, retries: u32) -> LinkOptions {
    LinkOptions {
        timeout: Duration::from_secs_f64(timeout_s),
        retries,
    }
}

/// Never set: the tests are not interrupted.
static STOP: AtomicBool = AtomicBool::new(false);

/// A host session on the emulator's line with a new log `name` (in a temporary folder
/// kept as long as the first value lives); the frame position to begin with.
fn host(
    emu: &Running,
    name: &str,
    mode: &str,
    rate_hz: u16,
    tau_s: Option<f64>,
    opts: LinkOptions,
) -> (tempfile::TempDir, PathBuf, u8, Session<TTYPort>) {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join(name);
    let mut s = connect(&emu.port, 921_600, opts).unwrap();
    let req = LogRequest {
        path: &log,
        resume: false,
        mode,
        rate_hz,
        latitude_deg: Some(LATITUDE_DEG),
        tau_s,
    };
    let first = s.begin_log(&req, &mut quiet()).unwrap();
    (dir, log, first, s)
}

/// Every row's time, in units of 0.1 ms (the log's resolution), and the metadata.
fn log_times(path: &Path) -> (Metadata, Vec<u64>) {
    let mut r = open_log(path, ReadOptions::default()).unwrap();
    let meta = r.header().metadata.clone();
    let mut t = Vec::new();
    while let Some(s) = r.next_sample().unwrap() {
        t.push((s.t_s * 1e4).round() as u64);
    }
    (meta, t)
}

fn counter(meta: &Metadata, key: &str) -> u64 {
    meta.get(key).unwrap().parse().unwrap()
}

/// The station's answer from the real binary: (azimuth error, its predicted sigma), deg.
fn compass_error(log: &Path) -> (f64, f64) {
    let doc = common::json(&["compass", log.to_str().unwrap(), "--format", "json"]);
    let st = &doc["stations"];
    assert_eq!(st.as_array().unwrap().len(), 1, "{doc}");
    assert_eq!(st[0]["qc"].as_array().unwrap().len(), 0, "{doc}");
    let azi = st[0]["azimuth_deg"].as_f64().unwrap();
    let err = (azi - AZIMUTH_DEG + 540.0) % 360.0 - 180.0;
    (err, st[0]["sigma_azimuth_deg"].as_f64().unwrap())
}

fn quiet() -> impl FnMut(String) {
    |_m: String| {}
}

#[test]
fn with_bit_errors_every_intact_sample_is_logged_and_every_corrupted_frame_counted() {
    let faults = Faults {
        bit_error_rate: 1e-4,
        ..Faults::default()
    };
    let emu = Running::start(probe(3), faults, 25.0);
    let (_dir, log, first, mut s) = host(&emu, "ber.csv", "point", 100, Some(40.0), opts(0.5, 8));
    s.take_station(first, 42.0, 100, &STOP, &mut quiet()).unwrap();
    s.stop_sampling().unwrap();
    let corrupted = s.link.corrupted_frames();
    let retries = s.link.stats().retries;
    s.finish_log().unwrap();
    drop(s);
    let stats = emu.finish();
    let (meta, times) = log_times(&log);
    // Every sample frame that left the probe undamaged is in the log, and nothing else.
    let logged: BTreeSet<u64> = times.iter().copied().collect();
    // The log keeps 4 decimals of t_s: 0.1 ms, rounded.
    let intact: BTreeSet<u64> = stats.intact_sample_times_us.iter().map(|t| (t + 50) / 100).collect();
    assert_eq!(logged.len(), times.len(), "a time twice");
    let missing = intact.difference(&logged).count();
    let extra = logged.difference(&intact).count();
    assert_eq!(
        (missing, extra),
        (0, 0),
        "intact samples not logged, logged samples not sent intact"
    );
    assert_eq!(times.len() as u64, stats.samples_sent - stats.samples_damaged);
    // Each damaged sample is a lost index, and the header says so.
    assert!(stats.samples_damaged > 100, "{stats:?}");
    assert_eq!(counter(&meta, "samples_lost"), stats.samples_damaged);
    // Damaged frames are counted as corrupted pieces of the stream (a damaged delimiter
    // makes one piece of two frames, a zero made by a flip two of one).
    assert_eq!(counter(&meta, "corrupted_frames"), corrupted);
    let damaged = stats.frames_damaged as f64;
    assert!(
        corrupted as f64 > 0.5 * damaged && (corrupted as f64) < 1.5 * damaged,
        "{corrupted} vs {stats:?}"
    );
    // Commands hit too, and were sent again (the probe answers a repeat from its cache).
    eprintln!(
        "{} of {} sample frames damaged, {corrupted} corrupted pieces counted, {retries} retries ({} repeats at the probe)",
        stats.samples_damaged, stats.samples_sent, stats.repeated_commands
    );
    let (err, sigma) = compass_error(&log);
    eprintln!("azimuth error {err:.3} deg, predicted sigma {sigma:.3} deg");
    assert!(err.abs() < 3.0 * sigma, "azimuth error {err} deg, sigma {sigma}");
}

#[test]
fn an_error_free_probe_gives_the_true_attitude_through_the_link() {
    let mut cfg = probe(1);
    cfg.spec = gyrosurvey::core::simulate::perfect_sensor();
    let emu = Running::start(cfg, Faults::default(), 40.0);
    let (_dir, log, first, mut s) = host(&emu, "exact.csv", "point", 100, Some(40.0), opts(2.0, 3));
    s.take_station(first, 42.0, 100, &STOP, &mut quiet()).unwrap();
    s.stop_sampling().unwrap();
    s.finish_log().unwrap();
    drop(s);
    emu.finish();
    // Only the f32 samples and the log's decimals stand between the truth and the answer.
    let doc = common::json(&["compass", log.to_str().unwrap(), "--format", "json"]);
    let st = &doc["stations"][0];
    let (err, _) = compass_error(&log);
    assert!(err.abs() < 0.005, "azimuth error {err} deg");
    assert!((st["inclination_deg"].as_f64().unwrap() - 30.0).abs() < 1e-4, "{st}");
    assert!((st["toolface_deg"].as_f64().unwrap() - 20.0).abs() < 1e-4, "{st}");
    assert!(st["bias_dph"].as_f64().unwrap().abs() < 1e-3, "{st}");
}

#[test]
fn a_sustained_1_khz_stream_at_921600_baud_loses_nothing() {
    let emu = Running::start(probe(5), Faults::default(), 10.0);
    let (_dir, log, _, mut s) = host(&emu, "fast.csv", "continuous", 1000, None, opts(2.0, 3));
    s.start_sampling(1000).unwrap();
    s.stream(1000, Some(60.0), &STOP, &mut quiet()).unwrap();
    s.stop_sampling().unwrap();
    s.finish_log().unwrap();
    drop(s);
    let stats = emu.finish();
    let (meta, times) = log_times(&log);
    assert_eq!(stats.samples_overflowed, 0);
    assert_eq!(times.len() as u64, stats.samples_sent);
    assert!(times.len() >= 60_000, "{}", times.len());
    assert_eq!(counter(&meta, "samples_lost"), 0);
    assert_eq!(counter(&meta, "corrupted_frames"), 0);
    // One sample every millisecond, none missing.
    assert!(times.windows(2).all(|w| w[1] - w[0] == 10), "a gap in the samples");
}

#[test]
fn a_stalled_probe_makes_the_host_retry_then_fail_naming_the_port() {
    let faults = Faults {
        stall_after_s: Some(60.0),
        ..Faults::default()
    };
    let emu = Running::start(probe(7), faults, 20.0);
    let (_dir, log, _, mut s) = host(&emu, "stall.csv", "point", 100, Some(40.0), opts(1.0, 2));
    let e = s.take_station(0, 42.0, 100, &STOP, &mut quiet()).unwrap_err();
    let e = s.wind_down(e);
    let gyrosurvey::device::Error::Link(link) = &e else {
        panic!("not a link error: {e}")
    };
    assert!(matches!(link, LinkError::NoAnswer { tries: 3, .. }), "{link}");
    let text = e.message_chain();
    assert!(text.contains(&emu.port) && text.contains("did not answer"), "{text}");
    assert!(s.link.stats().retries >= 2);
    drop(s);
    emu.finish();
    // The log holds what came before the stall, and parses.
    let (_, times) = log_times(&log);
    assert!(times.len() > 1000, "{}", times.len());
}

#[test]
fn a_probe_that_stalls_for_a_while_is_waited_for() {
    let faults = Faults {
        stall_after_s: Some(60.0),
        stall_for_s: Some(40.0),
        ..Faults::default()
    };
    let emu = Running::start(probe(8), faults, 20.0);
    // 2 s (wall) of stall against 9 tries of 0.4 s.
    let (_dir, log, _, mut s) = host(&emu, "pause.csv", "point", 100, Some(40.0), opts(0.4, 8));
    s.take_station(0, 42.0, 100, &STOP, &mut quiet()).unwrap();
    s.stop_sampling().unwrap();
    assert!(s.link.stats().retries >= 1);
    s.finish_log().unwrap();
    drop(s);
    let stats = emu.finish();
    let (meta, times) = log_times(&log);
    // The samples the hung probe never took are lost, and counted as such.
    let lost = counter(&meta, "samples_lost");
    assert!(lost >= 3000, "{lost}");
    assert_eq!(times.len() as u64, stats.samples_sent);
    let out = common::bin().args(["ingest", log.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("1 2 3 4 5"));
}

#[test]
fn a_reboot_mid_stream_restarts_sampling_and_the_log_goes_on() {
    let faults = Faults {
        reboot_after_s: Some(20.0),
        ..Faults::default()
    };
    let emu = Running::start(probe(9), faults, 20.0);
    let (_dir, log, _, mut s) = host(&emu, "reboot.csv", "continuous", 100, None, opts(0.5, 3));
    let boot = s.identity.boot_count;
    s.start_sampling(100).unwrap();
    s.stream(100, Some(40.0), &STOP, &mut quiet()).unwrap();
    s.stop_sampling().unwrap();
    assert_eq!(s.identity.boot_count, boot + 1);
    s.finish_log().unwrap();
    drop(s);
    let stats = emu.finish();
    assert_eq!(stats.reboots, 1);
    // The reader checks that time increases; the gap is where the probe rebooted.
    let (_, times) = log_times(&log);
    let gaps: Vec<u64> = times.windows(2).map(|w| w[1] - w[0]).filter(|&d| d != 100).collect();
    assert_eq!(gaps.len(), 1, "{gaps:?}");
    // 40 s of log time less the gap (1 s, and the time the probe took to come back).
    assert!(times.len() >= 3500, "{}", times.len());
    assert!(std::fs::read_to_string(&log)
        .unwrap()
        .contains("# device: reboot boot="));
}

/// A line that loses the first `n` bytes it reads: the reply to the first command.
struct LoseFirst {
    port: TTYPort,
    n: usize,
}

impl Read for LoseFirst {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        loop {
            let k = self.port.read(buf)?;
            let skip = self.n.min(k);
            self.n -= skip;
            if skip < k {
                buf.copy_within(skip..k, 0);
                return Ok(k - skip);
            }
        }
    }
}

impl Write for LoseFirst {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.port.write(b)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.port.flush()
    }
}

impl Line for LoseFirst {
    fn set_wait(&mut self, wait: Duration) {
        self.port.set_wait(wait)
    }
    fn discard_input(&mut self) {
        self.port.discard_input()
    }
}

#[test]
fn a_relative_turn_whose_ack_is_lost_turns_once() {
    let emu = Running::start(probe(11), Faults::default(), 20.0);
    let port = open_port(&emu.port, 921_600).unwrap();
    let link = Link::new(LoseFirst { port, n: 0 }, &emu.port, opts(1.0, 3));
    let mut s = Session::open(link, 921_600).unwrap();
    let turn = Message::Rotate {
        mode: RotateMode::Relative,
        angle_rad: std::f32::consts::FRAC_PI_2,
    };
    // The ack frame of the turn (14 bytes on the wire) is lost on the way back.
    s.link.line_mut().n = 14;
    s.link.command(&turn, "rotate").unwrap();
    let retries = s.link.stats().retries;
    assert!(retries >= 1);
    let st = s.status().unwrap();
    assert!((st.target_rad - std::f32::consts::FRAC_PI_2).abs() < 1e-6, "{st:?}");
    drop(s);
    let stats = emu.finish();
    // Every try after the first was answered from the probe's cache, not executed.
    assert_eq!(stats.repeated_commands, retries);
}
