//! The host's acquisitions over the link (docs/PROTOCOL.md section 5): identify the probe,
//! take a five-position point station, stream samples, each into a [`DeviceLog`] as the
//! samples arrive, and continue an interrupted one (`--resume`).
//!
//! Time in the log is probe time plus an offset (0 unless the probe rebooted: then the
//! offset keeps the log's time increasing, with a 1 s gap). Holds and turns are timed by
//! the samples' probe time, not the host's clock, so an emulator running faster than real
//! time (or a slow host) changes nothing in the log.
//!
//! Nothing waits without a bound: while the probe should be sending, a silence of one
//! timeout makes the host ask for its status (with retries), and no answer is an error
//! naming the port. On any error the log is flushed and synced first.

pub use super::error::Stopped;
use super::error::{Error, Result};
use super::line::open_port;
use super::link::{Link, LinkError, LinkOptions};
use super::log::{DeviceLog, ResumeState};
use super::message::{
    EventCode, Identity, Message, MotorState, ProbeSample, RotateMode, RotateOutcome, Status, PROTOCOL_VERSION,
};
use crate::core::sample::Sample;
use crate::core::simulate::NOMINAL_FRAME_RAD;
use crate::io::log_writer::LogColumns;
use crate::io::meta::Metadata;
use crate::units::wrap_pi;
use nalgebra::Vector3;
use serialport::TTYPort;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How long one turn of a waiting loop reads before looking at the clock and the stop flag.
const POLL: Duration = Duration::from_millis(50);

/// A frame closer than this to its target is there (the positioning error is hundredths
/// of a degree), rad.
const AT_TARGET_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// Counts of one sampling run as the host saw it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RunCounts {
    /// Samples received and written.
    pub received: u64,
    /// Sample indices that never arrived.
    pub lost: u64,
    /// Samples received but not written: a value not finite, or time not after the last row.
    pub refused: u64,
}

/// One connection to a probe: the link, who the probe is, and (for acquisitions) the log.
pub struct Session<L: super::line::Line> {
    pub link: Link<L>,
    pub identity: Identity,
    pub baud: u32,
    log: Option<DeviceLog>,
    /// Log time = probe time + this, s.
    time_offset_s: f64,
    depth_override_m: Option<f64>,
    /// The index the next sample should have (None: take the next one as it comes).
    expect_index: Option<u32>,
    /// Probe time of the last sample of this boot, us.
    last_probe_us: Option<u64>,
    last_depth_m: Option<f64>,
    last_temp_c: Option<f64>,
    /// Recent specific force (exponential mean of the samples, about 20 of them), m/s^2.
    last_accel: Option<Vector3<f64>>,
    counts: RunCounts,
    /// Counters of the log when this session began (a resumed log goes on counting).
    base_corrupted: u64,
    base_lost: u64,
    /// Rotation reports received: (command sequence, probe time us, frame angle, outcome).
    done: Vec<(u16, u64, f32, RotateOutcome)>,
    /// A boot event: the probe's new boot count.
    rebooted: Option<u32>,
    last_status_at: Instant,
    /// The last probe time any sample or status reported, us, and the wall instant it
    /// last changed: a probe whose clock does not move makes no progress.
    seen_probe_us: Option<u64>,
    progress_at: Instant,
    /// The rate sampling runs at (None: not sampling), and the probe time of the run's
    /// first sample: what bounds a count the probe reports.
    rate_hz: Option<u16>,
    run_t0_us: Option<u64>,
}

/// A probe whose clock has not moved for this many of the link's timeouts (and at least
/// [`STALL_MIN`]) while the host waits on it stops the acquisition (docs/PROTOCOL.md).
const STALL_TIMEOUTS: u32 = 10;
const STALL_MIN: Duration = Duration::from_secs(10);

/// A rotation not finished after this much probe time fails: a frame turns 270 deg in
/// seconds (docs/PROTOCOL.md), us.
const ROTATION_LIMIT_US: u64 = 300_000_000;

/// The state of the probe as `device info` shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeInfo {
    pub identity: Identity,
    pub status: Status,
}

impl<L: super::line::Line> Session<L> {
    /// Says hello on `link`: the probe must answer with an identity of this protocol version.
    pub fn open(mut link: Link<L>, baud: u32) -> Result<Self> {
        let identity = match link.request(
            &Message::Hello {
                protocol_version: PROTOCOL_VERSION,
            },
            "hello",
        )? {
            Message::Identity(i) => i,
            other => return Err(link.unexpected("hello", &other).into()),
        };
        if identity.protocol_version != PROTOCOL_VERSION {
            return Err(Error::Version {
                port: link.port().to_string(),
                probe: identity.protocol_version,
                ours: PROTOCOL_VERSION,
            });
        }
        Ok(Session {
            link,
            identity,
            baud,
            log: None,
            time_offset_s: 0.0,
            depth_override_m: None,
            expect_index: None,
            last_probe_us: None,
            last_depth_m: None,
            last_temp_c: None,
            last_accel: None,
            counts: RunCounts::default(),
            base_corrupted: 0,
            base_lost: 0,
            done: Vec::new(),
            rebooted: None,
            last_status_at: Instant::now(),
            seen_probe_us: None,
            progress_at: Instant::now(),
            rate_hz: None,
            run_t0_us: None,
        })
    }

    pub fn port(&self) -> &str {
        self.link.port()
    }

    /// The probe's status.
    pub fn status(&mut self) -> std::result::Result<Status, LinkError> {
        self.last_status_at = Instant::now();
        match self.link.request(&Message::GetStatus, "get-status")? {
            Message::Status(s) => {
                if s.boot_count != self.identity.boot_count && self.rebooted.is_none() {
                    self.rebooted = Some(s.boot_count);
                }
                self.saw_probe_time(s.probe_time_us);
                Ok(s)
            }
            other => Err(self.link.unexpected("get-status", &other)),
        }
    }

    /// Notes a probe time the probe reported: progress when it differs from the last.
    fn saw_probe_time(&mut self, t_us: u64) {
        if self.seen_probe_us != Some(t_us) {
            self.seen_probe_us = Some(t_us);
            self.progress_at = Instant::now();
        }
    }

    /// How long the probe's clock may stand still while the host waits on it.
    fn stall_limit(&self) -> Duration {
        (self.link.options().timeout * STALL_TIMEOUTS).max(STALL_MIN)
    }

    /// Fails when the probe's clock has not moved for [`Self::stall_limit`] of wall time
    /// (samples may still be arriving: a frozen clock).
    fn check_progress(&self) -> Result<()> {
        let still = self.progress_at.elapsed();
        if still >= self.stall_limit() {
            return Err(Stopped::ClockStalled {
                port: self.port().to_string(),
                wall_s: still.as_secs_f64(),
                refused: self.counts.refused,
            }
            .into());
        }
        Ok(())
    }

    /// The most samples a run at the current rate can have taken between probe times
    /// `from_us` and `to_us` (one more for rounding); None when not known.
    fn samples_between(&self, from_us: Option<u64>, to_us: u64) -> Option<u64> {
        let rate = self.rate_hz?;
        let dt_s = to_us.saturating_sub(from_us?) as f64 * 1e-6;
        Some((dt_s * f64::from(rate)).round() as u64 + 1)
    }

    /// Identity and status.
    pub fn info(&mut self) -> Result<ProbeInfo> {
        let status = self.status()?;
        Ok(ProbeInfo {
            identity: self.identity.clone(),
            status,
        })
    }

    pub fn counts(&self) -> RunCounts {
        self.counts
    }

    pub fn log(&self) -> Option<&DeviceLog> {
        self.log.as_ref()
    }

    /// Takes the log back (synced).
    pub fn finish_log(&mut self) -> Result<Option<DeviceLog>> {
        self.update_counters();
        if let Some(l) = self.log.as_mut() {
            l.sync()?;
        }
        Ok(self.log.take())
    }

    /// The metadata a new log of this probe starts with (docs/FORMATS.md section 1 keys plus the
    /// probe's identity and the line).
    pub fn log_metadata(&self, mode: &str, rate_hz: u16) -> Metadata {
        let mut m = Metadata {
            kind: Some("gyrosurvey-log 1".into()),
            ..Default::default()
        };
        let id = &self.identity;
        m.set("mode", mode);
        m.set("sample_rate_hz", rate_hz.to_string());
        m.set("probe", &id.serial);
        m.set("firmware", &id.firmware);
        m.set("protocol_version", id.protocol_version.to_string());
        m.set("calibration_id", &id.calibration_id);
        m.set("boot_count", id.boot_count.to_string());
        m.set("port", self.port());
        m.set("baud", self.baud.to_string());
        m.set("acquired_by", concat!("gyrosurvey ", env!("CARGO_PKG_VERSION")));
        m
    }

    /// The columns a log of this probe has: depth when the probe reports one (or the host
    /// gives it), always the frame angle and the temperature.
    pub fn log_columns(&self, status: &Status) -> LogColumns {
        LogColumns {
            depth: self.depth_override_m.is_some() || status.depth_m.is_finite(),
            frame: true,
            temp: true,
        }
    }

    /// Every sample's depth is this (the winch's counter read by the crew) instead of the
    /// probe's depth input.
    pub fn set_depth(&mut self, depth_m: Option<f64>) {
        self.depth_override_m = depth_m;
    }

    /// Writes into a new log from now on (and records the session in it).
    pub fn start_log(&mut self, log: DeviceLog) -> Result<()> {
        self.log = Some(log);
        self.time_offset_s = 0.0;
        self.session_event(1)
    }

    /// Goes on writing into a resumed log: the time offset is kept if the probe did not
    /// reboot since, else chosen to go on after the log's last row. Returns true when the
    /// probe is the same boot as in the log's last session.
    pub fn resume_log(&mut self, log: DeviceLog, state: &ResumeState) -> Result<bool> {
        let same_boot = state.boot_count == Some(self.identity.boot_count);
        self.base_corrupted = log.counter("corrupted_frames");
        self.base_lost = log.counter("samples_lost");
        let last_t_s = log.last_t_s();
        self.log = Some(log);
        self.time_offset_s = if same_boot {
            state.time_offset_s
        } else {
            let now_s = self.status()?.probe_time_us as f64 * 1e-6;
            last_t_s.map_or(0.0, |t| t + 1.0 - now_s)
        };
        self.rebooted = None;
        self.session_event(state.sessions + 1)?;
        Ok(same_boot)
    }

    fn session_event(&mut self, n: u32) -> Result<()> {
        let fields = [
            ("n", n.to_string()),
            ("port", self.port().to_string()),
            ("baud", self.baud.to_string()),
            ("boot", self.identity.boot_count.to_string()),
            ("time_offset_s", self.time_offset_s.to_string()),
        ];
        if let Some(l) = self.log.as_mut() {
            l.event("session", &fields)?;
            l.sync()?;
        }
        Ok(())
    }

    /// Writes a session event into the log (if any).
    pub fn event(&mut self, name: &str, fields: &[(&str, String)]) -> Result<()> {
        match self.log.as_mut() {
            Some(l) => l.event(name, fields),
            None => Ok(()),
        }
    }

    /// Flushes and syncs the log with the counters up to now.
    pub fn sync(&mut self) -> Result<()> {
        self.update_counters();
        match self.log.as_mut() {
            Some(l) => l.sync(),
            None => Ok(()),
        }
    }

    fn update_counters(&mut self) {
        let corrupted = self.base_corrupted + self.link.corrupted_frames();
        let lost = self.base_lost + self.counts.lost;
        if let Some(l) = self.log.as_mut() {
            l.set("corrupted_frames", corrupted);
            l.set("samples_lost", lost);
        }
    }

    /// Starts sampling at `rate_hz` afresh (stop first, so that the run's index starts at 0).
    pub fn start_sampling(&mut self, rate_hz: u16) -> Result<()> {
        self.stop_sampling()?;
        self.link
            .command(&Message::StartSampling { rate_hz }, "start-sampling")?;
        self.expect_index = Some(0);
        self.rate_hz = Some(rate_hz);
        self.run_t0_us = None;
        Ok(())
    }

    /// Stops sampling; takes in every sample sent before the stop and counts the run's
    /// samples that never came (the ack tells how many the probe sent).
    pub fn stop_sampling(&mut self) -> Result<()> {
        let (_, sent) = self.link.command(&Message::StopSampling, "stop-sampling")?;
        self.take_inbox()?;
        if let Some(next) = self.expect_index.take() {
            let claimed = u64::from(sent.saturating_sub(next));
            // The probe cannot have sent more than the run's time allows (and a second's
            // worth in flight at the stop): a larger claim is a fault, logged, and nothing
            // is counted from it (what it says is not known to be true).
            let bound = self
                .seen_probe_us
                .and_then(|t| self.samples_between(self.run_t0_us, t + 1_000_000))
                .map(|most| most.saturating_sub(u64::from(next)));
            let counted = match bound {
                Some(b) if claimed > b => {
                    self.event(
                        "implausible_stop_ack",
                        &[("claimed_sent", sent.to_string()), ("received_up_to", next.to_string())],
                    )?;
                    0
                }
                _ => claimed,
            };
            self.counts.lost += counted;
        }
        self.rate_hz = None;
        self.update_counters();
        Ok(())
    }

    /// Reads for up to `wait` and takes in what came.
    pub fn pump(&mut self, wait: Duration) -> Result<()> {
        self.link.poll(wait)?;
        self.take_inbox()?;
        self.update_counters();
        if let Some(l) = self.log.as_mut() {
            l.maybe_flush()?;
        }
        Ok(())
    }

    fn take_inbox(&mut self) -> Result<()> {
        while let Some(m) = self.link.next_message() {
            match m {
                Message::Sample(s) => self.take_sample(&s)?,
                Message::RotateDone {
                    cmd_seq,
                    probe_time_us,
                    frame_rad,
                    outcome,
                } => self.done.push((cmd_seq, probe_time_us, frame_rad, outcome)),
                // The boot this session knows (a probe announces each boot once) is no news.
                Message::Event(e) if e.code == EventCode::Boot as u16 && e.detail == self.identity.boot_count => {}
                Message::Event(e) if e.code == EventCode::Boot as u16 => self.rebooted = Some(e.detail),
                Message::Event(e) => {
                    let t = (e.probe_time_us as f64 * 1e-6 + self.time_offset_s).to_string();
                    self.event(
                        "probe_event",
                        &[
                            ("code", e.code.to_string()),
                            ("detail", e.detail.to_string()),
                            ("t_s", t),
                        ],
                    )?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn take_sample(&mut self, s: &ProbeSample) -> Result<()> {
        if let Some(e) = self.expect_index {
            if s.index < e {
                // From before the run (a stale frame): not this run's.
                return Ok(());
            }
            let gap = u64::from(s.index - e);
            // An index gap larger than the time since the last sample (or, for a run's
            // first sample, since the probe time last reported) allows is a jump of the
            // probe's counter, not lost samples: logged, and the samples missing by the
            // time between them counted instead.
            let since = self.last_probe_us.or(self.seen_probe_us);
            let counted = match self.samples_between(since, s.probe_time_us) {
                Some(most) if gap > most => {
                    self.event(
                        "sample_index_jump",
                        &[("expected", e.to_string()), ("index", s.index.to_string())],
                    )?;
                    if self.last_probe_us.is_some() {
                        most.saturating_sub(2)
                    } else {
                        0
                    }
                }
                _ => gap,
            };
            self.counts.lost += counted;
        }
        self.expect_index = Some(s.index.saturating_add(1));
        self.last_probe_us = Some(s.probe_time_us);
        self.run_t0_us.get_or_insert(s.probe_time_us);
        self.saw_probe_time(s.probe_time_us);
        let finite = |x: f32| Some(x as f64).filter(|v| v.is_finite());
        let depth = self.depth_override_m.or(finite(s.depth_m)).or(self.last_depth_m);
        let temp = finite(s.temp_c).or(self.last_temp_c);
        self.last_depth_m = depth;
        self.last_temp_c = temp;
        let n = Vector3::new(s.accel_mps2[0] as f64, s.accel_mps2[1] as f64, s.accel_mps2[2] as f64);
        if n.iter().all(|v| v.is_finite()) {
            self.last_accel = Some(self.last_accel.map_or(n, |m| m + (n - m) * 0.05));
        }
        let Some(log) = self.log.as_mut() else {
            self.counts.received += 1;
            return Ok(());
        };
        let cols = log.columns();
        let values = [
            s.gyro_rps,
            s.accel_mps2[0],
            s.accel_mps2[1],
            s.accel_mps2[2],
            s.frame_rad,
        ];
        let complete = (!cols.depth || depth.is_some()) && (!cols.temp || temp.is_some());
        if !complete || values.iter().any(|v| !v.is_finite()) {
            self.counts.refused += 1;
            return Ok(());
        }
        let sample = Sample {
            t_s: s.probe_time_us as f64 * 1e-6 + self.time_offset_s,
            depth_m: depth,
            frame_rad: Some(s.frame_rad as f64),
            gyro_rps: s.gyro_rps as f64,
            accel_mps2: Vector3::new(s.accel_mps2[0] as f64, s.accel_mps2[1] as f64, s.accel_mps2[2] as f64),
            temp_c: temp,
        };
        if log.write(&sample)? {
            self.counts.received += 1;
        } else {
            self.counts.refused += 1;
        }
        Ok(())
    }

    /// Checks on a probe that has been silent for a timeout or has not been asked for a
    /// while: it must answer (else the link error), not have rebooted (`rebooted` is set),
    /// and be sampling when `sampling` says it should.
    fn check_alive(&mut self, sampling: bool) -> Result<Status> {
        let st = self.status()?;
        if sampling && st.sampling_hz == 0 && self.rebooted.is_none() {
            return Err(Stopped::NotSampling {
                port: self.port().to_string(),
            }
            .into());
        }
        Ok(st)
    }

    fn due_for_status(&self) -> bool {
        let t = self.link.options().timeout;
        self.link.silent_for() >= t || self.last_status_at.elapsed() >= t
    }

    /// Turns the frame to `angle_rad` (absolute) and waits for it to get there. Returns
    /// the probe time it stopped and its angle.
    pub fn rotate_to(&mut self, angle_rad: f64, stop: &AtomicBool) -> Result<(u64, f64)> {
        let cmd = Message::Rotate {
            mode: RotateMode::Absolute,
            angle_rad: angle_rad as f32,
        };
        let (seq, _) = self.link.command(&cmd, "rotate")?;
        self.last_status_at = Instant::now();
        self.progress_at = Instant::now();
        let began_us = self.seen_probe_us;
        let fail = |why: String| Stopped::Rotation {
            target_deg: angle_rad.to_degrees(),
            why,
        };
        loop {
            self.pump(POLL)?;
            self.check_interrupt_and_reboot(stop)?;
            self.check_progress()?;
            if let (Some(b), Some(t)) = (began_us, self.seen_probe_us) {
                if t.saturating_sub(b) > ROTATION_LIMIT_US {
                    return Err(fail(format!(
                        "not finished after {} s of probe time (the motor still reports moving)",
                        ROTATION_LIMIT_US / 1_000_000
                    ))
                    .into());
                }
            }
            if let Some(&(_, t, f, outcome)) = self.done.iter().find(|d| d.0 == seq) {
                self.done.retain(|d| d.0 != seq);
                return match outcome {
                    RotateOutcome::Reached => Ok((t, f as f64)),
                    RotateOutcome::Superseded => Err(fail("another rotation replaced it".into()).into()),
                    RotateOutcome::Fault => Err(fail(format!("the motor stopped at {:.2} deg", f.to_degrees())).into()),
                };
            }
            if self.due_for_status() {
                // The completion report may have been lost: the status tells as much.
                let st = self.check_alive(false)?;
                self.check_interrupt_and_reboot(stop)?;
                if st.motor == MotorState::Fault {
                    return Err(fail("the motor is in fault".into()).into());
                }
                let there = wrap_pi(st.frame_rad as f64 - angle_rad).abs() < AT_TARGET_RAD;
                if st.motor == MotorState::Idle && there && (st.target_rad as f64 - angle_rad).abs() < 1e-4 {
                    return Ok((st.probe_time_us, st.frame_rad as f64));
                }
            }
        }
    }

    /// Takes in samples until one at or after probe time `t_end_us` has arrived.
    pub fn hold_until(&mut self, t_end_us: u64, stop: &AtomicBool) -> Result<()> {
        self.progress_at = Instant::now();
        loop {
            self.pump(POLL)?;
            self.check_interrupt_and_reboot(stop)?;
            self.check_progress()?;
            if self.last_probe_us.is_some_and(|t| t >= t_end_us) {
                return Ok(());
            }
            if self.link.silent_for() >= self.link.options().timeout {
                self.check_alive(true)?;
                self.check_interrupt_and_reboot(stop)?;
            }
        }
    }

    fn check_interrupt_and_reboot(&mut self, stop: &AtomicBool) -> Result<()> {
        if let Some(to) = self.rebooted {
            return Err(Stopped::Rebooted {
                port: self.port().to_string(),
                from: self.identity.boot_count,
                to,
            }
            .into());
        }
        if stop.load(Ordering::Relaxed) {
            return Err(Stopped::Interrupted.into());
        }
        Ok(())
    }

    /// The five-position point station (docs/FORMATS.md section 1: the frame at rest at 0, 90,
    /// 180, 270, then back to 0 deg by turning -270), each position held `hold_s` of probe
    /// time after the frame stopped, from position `first` (1-based; > 1 to continue a
    /// station). The log is synced at every position change. `note` gets one line per
    /// position begun and ended.
    pub fn station(&mut self, hold_s: f64, first: u8, stop: &AtomicBool, note: &mut dyn FnMut(String)) -> Result<()> {
        let hold_us = (hold_s * 1e6).round() as u64;
        for (k, &angle) in NOMINAL_FRAME_RAD
            .iter()
            .enumerate()
            .skip(first.saturating_sub(1) as usize)
        {
            let position = k as u8 + 1;
            note(format!(
                "position {position}/5: turning the frame to {:.0} deg",
                angle.to_degrees()
            ));
            let before = self.counts.received;
            let (t_stop, frame) = self.rotate_to(angle, stop)?;
            self.hold_until(t_stop + hold_us, stop)?;
            let t_s = self.last_probe_us.unwrap_or(t_stop) as f64 * 1e-6 + self.time_offset_s;
            self.event(
                "position_done",
                &[("position", position.to_string()), ("t_s", format!("{t_s:.4}"))],
            )?;
            self.sync()?;
            note(format!(
                "position {position}/5: held {hold_s:.1} s at {:.3} deg, {} samples, {} lost so far",
                frame.to_degrees(),
                self.counts.received - before,
                self.base_lost + self.counts.lost
            ));
        }
        Ok(())
    }

    /// Streams until `stop` is set or, with `duration_s`, until that much log time has
    /// passed since the stream began. A reboot of the probe is taken in stride: the probe
    /// is identified again, sampling restarted, and the log's time goes on after a 1 s gap.
    pub fn stream(
        &mut self,
        rate_hz: u16,
        duration_s: Option<f64>,
        stop: &AtomicBool,
        note: &mut dyn FnMut(String),
    ) -> Result<()> {
        let log_t = |s: &Self| s.last_probe_us.map(|t| t as f64 * 1e-6 + s.time_offset_s);
        let mut t_begin: Option<f64> = None;
        let mut last_note = Instant::now();
        self.progress_at = Instant::now();
        loop {
            self.pump(POLL)?;
            if let Some(to) = self.rebooted.take() {
                self.after_reboot(to, rate_hz, note)?;
                self.progress_at = Instant::now();
                continue;
            }
            if stop.load(Ordering::Relaxed) {
                break;
            }
            self.check_progress()?;
            if let Some(t) = log_t(self) {
                let t0 = *t_begin.get_or_insert(t);
                if duration_s.is_some_and(|d| t - t0 >= d) {
                    break;
                }
                if last_note.elapsed() >= Duration::from_secs(5) {
                    last_note = Instant::now();
                    note(format!(
                        "streaming: {:.1} s, {} samples, {} lost, {} corrupted frames",
                        t - t0,
                        self.counts.received,
                        self.base_lost + self.counts.lost,
                        self.base_corrupted + self.link.corrupted_frames()
                    ));
                }
            }
            if self.link.silent_for() >= self.link.options().timeout {
                self.check_alive(true)?;
            }
        }
        Ok(())
    }

    /// The probe rebooted mid-stream: identify it again, move the log's time on, restart
    /// sampling.
    fn after_reboot(&mut self, to: u32, rate_hz: u16, note: &mut dyn FnMut(String)) -> Result<()> {
        let from = self.identity.boot_count;
        if let Message::Identity(i) = self.link.request(
            &Message::Hello {
                protocol_version: PROTOCOL_VERSION,
            },
            "hello",
        )? {
            self.identity = i;
        }
        self.identity.boot_count = self.identity.boot_count.max(to);
        let now_s = self.status()?.probe_time_us as f64 * 1e-6;
        self.rebooted = None;
        let last = self.log.as_ref().and_then(DeviceLog::last_t_s);
        self.time_offset_s = last.map_or(self.time_offset_s, |t| t + 1.0 - now_s);
        self.last_probe_us = None;
        // The samples the probe took before its reboot and did not send are lost, but how
        // many cannot be known: the run's count died with it.
        self.expect_index = None;
        self.event(
            "reboot",
            &[
                ("boot", self.identity.boot_count.to_string()),
                ("time_offset_s", self.time_offset_s.to_string()),
            ],
        )?;
        note(format!(
            "the probe rebooted (boot {from} -> {}): sampling restarted, the log goes on",
            self.identity.boot_count
        ));
        self.start_sampling(rate_hz)?;
        self.sync()
    }

    /// The frame angle that puts the gyro axis in the apsidal plane on the high side
    /// (toolface 90 deg, docs/METHOD.md section 5) from the accelerometers of the last samples.
    ///
    /// # Units
    /// Returns the frame angle relative to the housing, rad: `frame + wrap(90 deg - psi)`,
    /// `psi = atan2(ax, ay)` the toolface the frame has now.
    pub fn apsidal_frame_angle(&mut self, stop: &AtomicBool) -> Result<f64> {
        let st = self.check_alive(true)?;
        self.check_interrupt_and_reboot(stop)?;
        let n = self.last_accel.ok_or_else(|| Error::NoSample {
            port: self.port().to_string(),
        })?;
        let psi = n.x.atan2(n.y);
        Ok(st.frame_rad as f64 + wrap_pi(std::f64::consts::FRAC_PI_2 - psi))
    }
}

/// How an acquisition's log begins.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRequest<'a> {
    pub path: &'a Path,
    /// Append to the log at `path` (after a lost link or a stop) instead of creating it.
    pub resume: bool,
    /// The log's `mode`: `point` or `continuous`.
    pub mode: &'a str,
    pub rate_hz: u16,
    pub latitude_deg: Option<f64>,
    pub tau_s: Option<f64>,
}

/// Opens `port` at `baud` and says hello.
pub fn connect(port: &str, baud: u32, opts: LinkOptions) -> Result<Session<TTYPort>> {
    let line = open_port(port, baud).map_err(|e| LinkError::Open {
        port: port.to_string(),
        detail: e.to_string(),
    })?;
    Session::open(Link::new(line, port, opts), baud)
}

impl<L: super::line::Line> Session<L> {
    /// Opens the log of an acquisition: a new one (its metadata from the probe's identity,
    /// the line and `req`), or the one to resume. Returns the frame position to go on
    /// with: 1..=5 for a station in progress in a resumed log, 0 for none.
    pub fn begin_log(&mut self, req: &LogRequest<'_>, note: &mut dyn FnMut(String)) -> Result<u8> {
        if req.resume {
            let (log, state) = DeviceLog::resume(req.path)?;
            let same_boot = self.resume_log(log, &state)?;
            note(format!(
                "resuming {}: session {}, {} positions of the station done{}",
                req.path.display(),
                state.sessions + 1,
                state.positions_done.len(),
                if same_boot {
                    ""
                } else {
                    " (the probe rebooted since: a station in progress starts again)"
                }
            ));
            let next = state.positions_done.iter().max().map_or(1, |p| p + 1);
            return Ok(if state.station_open && same_boot && next <= 5 {
                next
            } else {
                0
            });
        }
        let status = self.status()?;
        let mut meta = self.log_metadata(req.mode, req.rate_hz);
        if let Some(l) = req.latitude_deg {
            meta.set("latitude_deg", l.to_string());
        }
        if let Some(t) = req.tau_s {
            meta.set("tau_s", t.to_string());
        }
        let columns = self.log_columns(&status);
        let log = DeviceLog::create(req.path, meta, columns)?;
        self.start_log(log)?;
        Ok(0)
    }

    /// A station into the log from position `first` (0: a new station, with its
    /// `station_start` event), sampling at `rate_hz`, each position held `hold_s`.
    pub fn take_station(
        &mut self,
        first: u8,
        hold_s: f64,
        rate_hz: u16,
        stop: &AtomicBool,
        note: &mut dyn FnMut(String),
    ) -> Result<()> {
        let first = if first == 0 {
            self.event("station_start", &[])?;
            1
        } else {
            first
        };
        self.start_sampling(rate_hz)?;
        self.station(hold_s, first, stop, note)?;
        self.event("station_done", &[])?;
        self.sync()
    }

    /// Ends a failed acquisition: stops the probe's sampling when the link still works,
    /// notes the end in the log and syncs it; gives the error back.
    pub fn wind_down(&mut self, e: Error) -> Error {
        if !matches!(e, Error::Link(_)) {
            let _ = self.stop_sampling();
        }
        let reason: String = e.message_chain().chars().take(200).collect();
        let _ = self.event("ended", &[("reason", reason)]);
        let _ = self.sync();
        e
    }

    /// One line on what this session received and what the log counts.
    pub fn summary(&self) -> String {
        let c = self.counts();
        let counter = |name| self.log().map_or(0, |l| l.counter(name));
        format!(
            "{}: {} samples this session ({} refused), samples_lost = {}, corrupted_frames = {}, {} retries",
            self.log()
                .map_or_else(|| "no log".to_string(), |l| l.path().display().to_string()),
            c.received,
            c.refused,
            counter("samples_lost"),
            counter("corrupted_frames"),
            self.link.stats().retries
        )
    }
}
