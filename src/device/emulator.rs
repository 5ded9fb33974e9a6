//! The probe emulator: the probe side of the protocol (docs/PROTOCOL.md), with a frame
//! motor that turns at a finite rate, sensors with the errors of a [`SensorSpec`], and
//! fault injection on the line.
//!
//! Two layers:
//!
//! - [`Probe`]: the firmware's state machine, pure. Commands in (as frames, at a probe
//!   time), replies, samples and events out (as [`Message`]s, in time order).
//! - [`Emulator`]: the I/O loop around it on a [`Line`]: the probe's clock (wall time times
//!   `time_scale`: a 5-position station of 40 s per position can run in seconds, its bytes
//!   still flowing through the line), fault injection, disconnects and reconnects.
//!
//! # The sensors (docs/METHOD.md sections 2-3)
//!
//! The probe model's ([`crate::core::probe`]), the one the simulators use. The probe sits
//! at a [`Pose`] (or runs along a [`ProfileRun`]). With the frame at angle f the frame
//! toolface is `psi = housing_toolface + f` and `M = f_from_g(A, theta, psi)`:
//!
//! - gyro (frame x axis): `(1 + s_g) a . omega + bias + drift t + k . n + GM + white`,
//!   `omega` the earth rate `M Omega_enu` plus the kinematic rates of eq. 16 (A' and
//!   theta' while the probe runs, the frame motor's rate while it turns; the latter is
//!   about z and reaches the gyro only through its axis's tilt toward z). The constant
//!   errors (the axis `a`'s misalignment, the scale factor `s_g`, `k` the specification's
//!   g-sensitivity plus a drawn residual) are drawn once per probe. Per boot, `bias =
//!   gyro_bias + N(0, 0.1 |gyro_bias|)` (turn-on to turn-on repeatability) and `drift ~
//!   N(0, gyro_drift)`, t the probe time; GM is the Gauss-Markov bias instability, stepped
//!   over the time since the last sample (samples need not be evenly spaced); the white
//!   noise has per-sample sigma `arw sqrt(rate)`.
//! - accelerometers: `n = M (0, 0, g)` less the probe's acceleration along the hole (on
//!   z), read as `(1 + s) (I + E) n + b + white`, `E`, `s`, `b` drawn once per probe,
//!   white of per-sample sigma `accel_noise sqrt(rate)`. The run's path curvature
//!   (centripetal acceleration) is left out, as in the point simulator's travel.
//! - frame: a rotation follows a raised cosine (zero rate at both ends) taking
//!   `turn_time_s` per 90 degrees, and stops `N(0, frame_position_error)` off its target;
//!   the frame-angle sensor reads where it stopped.
//! - temperature: the probe model's; depth: the pose's or the run's measured depth.
//!
//! Randomness comes from ChaCha8 streams of `seed`: the probe's constant errors from
//! stream 0 (the g-sensitivity residual, the accelerometer biases, their scale factors)
//! and stream `u64::MAX - 3` (the misalignments, then the gyro's scale factor; a
//! stream of their own, so that a probe without them draws everything else as before),
//! each boot's bias, drift and stop errors from stream `2 boot`, its noise from
//! `2 boot + 1`.

use super::frame::{encode_frame, wire_len, Decoder, RawFrame};
use super::line::Line;
use super::message::{
    error_bits, kind, sample_flags, Event, EventCode, Identity, Message, MessageError, MotorState, NackCode,
    ProbeSample, RotateMode, RotateOutcome, Status, PROTOCOL_VERSION,
};
use crate::core::earth::Site;
use crate::core::probe::{
    axial_signals, draw_alignment, draw_turn_on_bias, normal, temperature_c, turn_duration_s, white_noise_sigmas,
    Attitude, AttitudeRates, GaussMarkov, RaisedCosineTurn, SensorErrors, SensorModel, TravelProfile,
    BIAS_INSTABILITY_CORRELATION_S, TRAVEL_ACCEL_MPS2,
};
use crate::core::sensor::SensorSpec;
use crate::core::simulate::WellProfile;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI};
use std::io::{self, ErrorKind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Where the probe sits.
///
/// # Units
/// `md_m` metres; `inclination_rad` [0, pi]; `azimuth_rad` clockwise from north;
/// `housing_toolface_rad` the toolface of the frame at frame angle 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub md_m: f64,
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
    pub housing_toolface_rad: f64,
}

/// A run along a well profile: the probe rests at the profile's first depth until probe
/// time `start_s`, then the winch takes it to the last depth (accelerating and braking at
/// [`TRAVEL_ACCEL_MPS2`], cruising at `speed_mps`), where it rests again. The housing does
/// not twist.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileRun {
    pub profile: WellProfile,
    pub speed_mps: f64,
    pub start_s: f64,
}

/// What the emulated probe is and where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeConfig {
    pub site: Site,
    /// The pose when there is no run (with a run: its inclination and azimuth come from the
    /// profile, the housing toolface from here).
    pub pose: Pose,
    pub run: Option<ProfileRun>,
    pub spec: SensorSpec,
    /// Time of a 90-degree turn of the frame, s.
    pub turn_time_s: f64,
    pub seed: u64,
    pub serial: String,
    pub firmware: String,
    pub calibration_id: String,
    /// The highest sample rate accepted, Hz.
    pub max_rate_hz: u16,
    /// The line's baud rate: a sample rate whose frames need more than 90 % of it is refused.
    pub baud: u32,
    /// The boot count of the first boot.
    pub boot_count: u32,
}

impl ProbeConfig {
    /// A probe with the default sensor ([`SensorSpec::default`]), 5 s per quarter turn,
    /// 921600 baud, up to 2000 Hz, seed 0.
    pub fn new(site: Site, pose: Pose) -> Self {
        ProbeConfig {
            site,
            pose,
            run: None,
            spec: SensorSpec::default(),
            turn_time_s: 5.0,
            seed: 0,
            serial: "EMU-0001".into(),
            firmware: concat!("emu ", env!("CARGO_PKG_VERSION")).into(),
            calibration_id: "CAL-EMU-NEUTRAL".into(),
            max_rate_hz: 2000,
            baud: 921_600,
            boot_count: 1,
        }
    }

    /// Checks every number the emulator works with; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        let p = &self.pose;
        let finite = [
            ("md_m", p.md_m),
            ("azimuth_rad", p.azimuth_rad),
            ("housing_toolface_rad", p.housing_toolface_rad),
        ];
        if let Some((name, v)) = finite.iter().find(|(_, v)| !v.is_finite()) {
            return Err(format!("{name} = {v}: must be finite"));
        }
        if !(0.0..=PI).contains(&p.inclination_rad) {
            return Err(format!("inclination_rad = {}: must be in [0, pi]", p.inclination_rad));
        }
        if !(-FRAC_PI_2..=FRAC_PI_2).contains(&self.site.latitude_rad) {
            return Err(format!(
                "latitude_rad = {}: must be in [-pi/2, pi/2]",
                self.site.latitude_rad
            ));
        }
        if !(self.turn_time_s.is_finite() && self.turn_time_s > 0.0) {
            return Err(format!("turn_time_s = {}: must be > 0", self.turn_time_s));
        }
        if let Some(r) = &self.run {
            if !(r.speed_mps.is_finite() && r.speed_mps > 0.0 && r.start_s.is_finite() && r.start_s >= 0.0) {
                return Err(format!(
                    "run speed {} m/s, start {} s: the speed must be > 0, the start >= 0",
                    r.speed_mps, r.start_s
                ));
            }
        }
        if self.max_rate_hz == 0 || self.baud == 0 {
            return Err("max_rate_hz and baud must be > 0".into());
        }
        Ok(())
    }
}

/// The random stream of the probe's alignment errors (see the module doc).
const ALIGNMENT_STREAM: u64 = u64::MAX - 3;

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// The sensors of one probe: the probe model with the probe's constant errors, and the
/// turn-on bias, drift and noise state of its current boot.
#[derive(Debug, Clone)]
struct Sensors {
    model: SensorModel,
    bias_rps: f64,
    drift_rps_per_s: f64,
    gm: GaussMarkov,
    gm_t_us: u64,
    /// Stop errors of the frame motor (drawn per rotation).
    stops: ChaCha8Rng,
    noise: ChaCha8Rng,
}

impl Sensors {
    fn new(cfg: &ProbeConfig, boot_count: u32) -> Self {
        let s = &cfg.spec;
        let mut params = rng(cfg.seed, 0);
        let mut draw3 = |sigma: f64| Vector3::from_fn(|_, _| sigma * normal(&mut params));
        let residual = draw3(s.gyro_g_sensitivity_residual_rps_per_mps2);
        let accel_bias = draw3(s.accel_bias_mps2);
        let accel_scale = draw3(s.accel_scale);
        let (gyro_misalignment_rad, accel_misalignment, gyro_scale) =
            draw_alignment(s, &mut rng(cfg.seed, ALIGNMENT_STREAM));
        let model = SensorModel::new(SensorErrors {
            gyro_g_sensitivity_rps_per_mps2: s.gyro_g_sensitivity_rps_per_mps2 + residual,
            accel_bias_mps2: accel_bias,
            accel_scale,
            gyro_misalignment_rad,
            accel_misalignment,
            gyro_scale,
        });
        let mut boot = rng(cfg.seed, 2 * boot_count as u64);
        let (bias_rps, drift_rps_per_s) = draw_turn_on_bias(s, &mut boot);
        let mut noise = rng(cfg.seed, 2 * boot_count as u64 + 1);
        let gm = GaussMarkov::start(s.gyro_bias_instability_rps, BIAS_INSTABILITY_CORRELATION_S, &mut noise);
        Sensors {
            model,
            bias_rps,
            drift_rps_per_s,
            gm,
            gm_t_us: 0,
            stops: boot,
            noise,
        }
    }

    /// One reading of the gyro (rad/s) and the accelerometers (m/s^2) at `t_us` from the
    /// true angular rate and specific force in F. Draws, in this order: the bias
    /// instability's step, the gyro's white noise, the three accelerometers' white noises.
    fn read(
        &mut self,
        spec: &SensorSpec,
        rate_hz: f64,
        t_us: u64,
        omega_f_rps: Vector3<f64>,
        n_true: Vector3<f64>,
    ) -> (f64, Vector3<f64>) {
        // Exact discretisation of the Gauss-Markov process over the time since its last
        // update (samples need not be evenly spaced: sampling stops and starts).
        let dt = t_us.saturating_sub(self.gm_t_us) as f64 * 1e-6;
        let phi = self.gm.decay_over(dt);
        self.gm.advance(phi, &mut self.noise);
        self.gm_t_us = t_us;
        let t_s = t_us as f64 * 1e-6;
        let (gyro_sigma, accel_sigma) = white_noise_sigmas(spec, rate_hz);
        let white = gyro_sigma * normal(&mut self.noise);
        let bias = self.bias_rps + self.drift_rps_per_s * t_s;
        let gyro = self.model.gyro_rps(&omega_f_rps, &n_true, bias) + self.gm.value + white;
        let noise = Vector3::from_fn(|_, _| accel_sigma * normal(&mut self.noise));
        let accel = self.model.accel_mps2(&n_true) + noise;
        (gyro, accel)
    }
}

/// The frame motor: one raised-cosine move at a time.
#[derive(Debug, Clone, PartialEq)]
struct Motor {
    from_rad: f64,
    to_rad: f64,
    t0_us: u64,
    dur_us: u64,
    /// The commanded angle (without the stopping error): relative moves add to it.
    target_rad: f64,
    /// The rotate command in progress whose completion is not reported yet.
    cmd_seq: Option<u16>,
}

impl Motor {
    fn at_rest(angle_rad: f64) -> Self {
        Motor {
            from_rad: angle_rad,
            to_rad: angle_rad,
            t0_us: 0,
            dur_us: 0,
            target_rad: angle_rad,
            cmd_seq: None,
        }
    }

    fn turn(&self) -> RaisedCosineTurn {
        RaisedCosineTurn {
            delta_rad: self.to_rad - self.from_rad,
            duration_s: self.dur_us as f64 * 1e-6,
        }
    }

    /// The fraction of the move's time gone at `t_us`, None outside the move.
    fn fraction(&self, t_us: u64) -> Option<f64> {
        if t_us >= self.t0_us + self.dur_us || self.dur_us == 0 {
            return None;
        }
        Some(t_us.saturating_sub(self.t0_us) as f64 / self.dur_us as f64)
    }

    fn angle(&self, t_us: u64) -> f64 {
        match self.fraction(t_us) {
            Some(u) => self.from_rad + self.turn().angle_rad(u),
            None => self.to_rad,
        }
    }

    /// The frame's rate at `t_us`, rad/s (0 at rest).
    fn rate_rps(&self, t_us: u64) -> f64 {
        self.fraction(t_us).map_or(0.0, |u| self.turn().rate_rps(u))
    }

    fn moving(&self, t_us: u64) -> bool {
        t_us < self.t0_us + self.dur_us
    }

    fn done_at_us(&self) -> Option<u64> {
        self.cmd_seq.map(|_| self.t0_us + self.dur_us)
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Sampling {
    rate_hz: u16,
    t0_us: u64,
    next: u32,
}

impl Sampling {
    fn time_of(&self, index: u32) -> u64 {
        self.t0_us + (index as u64 * 1_000_000 + self.rate_hz as u64 / 2) / self.rate_hz as u64
    }
}

/// The last command executed and every reply it produced (sent again, not re-executed,
/// when the same command comes again: the host's retry after a lost reply).
#[derive(Debug, Clone)]
struct LastCommand {
    seq: u16,
    kind: u8,
    payload: Vec<u8>,
    replies: Vec<Message>,
}

/// Faults of the probe's firmware, for testing the host against a probe that lies: all
/// off by default; times are probe time of the current boot, µs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Quirks {
    /// From this probe time on, every sample and status reports this time (a frozen
    /// clock) while samples keep coming.
    pub clock_frozen_after_us: Option<u64>,
    /// The motor never finishes a rotation: its status says moving for ever.
    pub motor_stuck: bool,
    /// From this probe time on, sample indices jump by 2^32 - 2^20 (a counter gone wrong).
    pub index_jump_after_us: Option<u64>,
    /// The stop-sampling ack claims 2^32 - 1 samples were sent.
    pub lying_stop_ack: bool,
}

impl Quirks {
    fn reported_us(&self, t_us: u64) -> u64 {
        self.clock_frozen_after_us.map_or(t_us, |f| t_us.min(f))
    }
}

/// The probe's firmware: the protocol's state machine and the sensor model. Pure: the
/// caller gives the probe time of each call (non-decreasing within a boot).
#[derive(Debug, Clone)]
pub struct Probe {
    cfg: ProbeConfig,
    boot_count: u32,
    tx_seq: u16,
    sensors: Sensors,
    motor: Motor,
    sampling: Option<Sampling>,
    last: Option<LastCommand>,
    errors: u16,
    /// Firmware faults to play (the emulator sets them from its [`Faults`]).
    pub quirks: Quirks,
    /// Bad frames received, as the serving loop's decoder counted them.
    pub rx_bad_frames: u32,
    /// Commands executed and commands answered from the cache (retries).
    pub commands: u64,
    pub repeated_commands: u64,
}

impl Probe {
    /// A probe just booted (frame at angle 0). Call [`Probe::boot_report`] for its boot event.
    pub fn new(cfg: ProbeConfig) -> Self {
        let boot_count = cfg.boot_count;
        Probe {
            sensors: Sensors::new(&cfg, boot_count),
            cfg,
            boot_count,
            tx_seq: 0,
            motor: Motor::at_rest(0.0),
            sampling: None,
            last: None,
            errors: 0,
            quirks: Quirks::default(),
            rx_bad_frames: 0,
            commands: 0,
            repeated_commands: 0,
        }
    }

    pub fn config(&self) -> &ProbeConfig {
        &self.cfg
    }

    pub fn boot_count(&self) -> u32 {
        self.boot_count
    }

    /// The boot event (probe time 0) that a probe sends first after every boot.
    pub fn boot_report(&self) -> Message {
        Message::Event(Event {
            probe_time_us: 0,
            code: EventCode::Boot as u16,
            detail: self.boot_count,
        })
    }

    /// Power cycle at probe time `t_us` of the old boot: the frame stays where it is (the
    /// motor stops), sampling stops, sequence numbers and probe time start again at 0,
    /// the command cache is lost, and the gyro has a new turn-on bias.
    pub fn reboot(&mut self, t_us: u64) {
        let angle = self.motor.angle(t_us);
        self.boot_count += 1;
        self.tx_seq = 0;
        self.sensors = Sensors::new(&self.cfg, self.boot_count);
        self.motor = Motor::at_rest(angle);
        self.sampling = None;
        self.last = None;
        self.errors = 0;
    }

    /// Frames `msg` with the probe's next sequence number and appends it to `out`.
    pub fn encode(&mut self, msg: &Message, out: &mut Vec<u8>) {
        let mut payload = Vec::with_capacity(64);
        msg.encode_payload(&mut payload);
        encode_frame(msg.kind(), self.tx_seq, &payload, out);
        self.tx_seq = self.tx_seq.wrapping_add(1);
    }

    /// The earliest probe time at which [`Probe::advance`] has something to emit.
    pub fn next_due_us(&self) -> Option<u64> {
        let sample = self.sampling.as_ref().map(|s| s.time_of(s.next));
        match (sample, self.motor.done_at_us()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Emits, in time order, every sample and rotation report due at or before `t_us`.
    pub fn advance(&mut self, t_us: u64, out: &mut Vec<Message>) {
        loop {
            let sample_at = self.sampling.as_ref().map(|s| s.time_of(s.next));
            let done_at = self.motor.done_at_us();
            let sample_first = match (sample_at, done_at) {
                (Some(ts), Some(d)) => ts < d,
                (Some(_), None) => true,
                _ => false,
            };
            match (sample_at, done_at) {
                (Some(ts), _) if ts <= t_us && sample_first => {
                    let m = self.sample(ts);
                    out.push(m);
                }
                (_, Some(d)) if d <= t_us => self.finish_rotation(d, RotateOutcome::Reached, out),
                _ => return,
            }
        }
    }

    /// Skips the samples due before `t_us` without taking them (the firmware was hung):
    /// their indices are never sent, so the host sees them as lost.
    pub fn skip_until(&mut self, t_us: u64) {
        if let Some(s) = self.sampling.as_mut() {
            while s.time_of(s.next) < t_us {
                s.next += 1;
            }
        }
    }

    /// Handles one received frame at probe time `t_us`: emits what is due before it, then
    /// its replies.
    pub fn handle(&mut self, t_us: u64, frame: RawFrame<'_>, out: &mut Vec<Message>) {
        self.advance(t_us, out);
        if let Some(last) = &self.last {
            if last.seq == frame.seq && last.kind == frame.kind && last.payload == frame.payload {
                self.repeated_commands += 1;
                out.extend(last.replies.iter().cloned());
                return;
            }
        }
        self.commands += 1;
        let nack = |code: NackCode| Message::Nack {
            cmd_seq: frame.seq,
            cmd_kind: frame.kind,
            code: code as u8,
        };
        let replies = match Message::decode(frame.kind, frame.payload) {
            Err(MessageError::UnknownKind(_)) => vec![nack(NackCode::UnknownCommand)],
            Err(MessageError::BadLength { .. }) => vec![nack(NackCode::BadLength)],
            Err(MessageError::BadValue { .. }) => vec![nack(NackCode::BadArgument)],
            Ok(m) => self.execute(t_us, frame.seq, m),
        };
        out.extend(replies.iter().cloned());
        self.last = Some(LastCommand {
            seq: frame.seq,
            kind: frame.kind,
            payload: frame.payload.to_vec(),
            replies,
        });
    }

    fn execute(&mut self, t_us: u64, seq: u16, m: Message) -> Vec<Message> {
        let kind = m.kind();
        let ack = |value: u32| Message::Ack {
            cmd_seq: seq,
            cmd_kind: kind,
            value,
        };
        let nack = |code: NackCode| Message::Nack {
            cmd_seq: seq,
            cmd_kind: kind,
            code: code as u8,
        };
        match m {
            Message::Hello { protocol_version } if protocol_version != PROTOCOL_VERSION => {
                vec![nack(NackCode::UnsupportedVersion)]
            }
            Message::Hello { .. } => vec![Message::Identity(Identity {
                cmd_seq: seq,
                protocol_version: PROTOCOL_VERSION,
                boot_count: self.boot_count,
                max_rate_hz: self.cfg.max_rate_hz,
                serial: self.cfg.serial.clone(),
                firmware: self.cfg.firmware.clone(),
                calibration_id: self.cfg.calibration_id.clone(),
            })],
            Message::GetStatus => vec![Message::Status(self.status(seq, t_us))],
            Message::Rotate { angle_rad, .. } if !angle_rad.is_finite() => vec![nack(NackCode::BadArgument)],
            Message::Rotate { .. } if self.errors & error_bits::MOTOR_FAULT != 0 => vec![nack(NackCode::MotorFault)],
            Message::Rotate { mode, angle_rad } => {
                let mut out = Vec::new();
                if self.motor.cmd_seq.is_some() {
                    self.finish_rotation(t_us, RotateOutcome::Superseded, &mut out);
                }
                let target = match mode {
                    RotateMode::Absolute => angle_rad as f64,
                    RotateMode::Relative => self.motor.target_rad + angle_rad as f64,
                };
                let from = self.motor.angle(t_us);
                let stop = target + self.cfg.spec.frame_position_error_rad * normal(&mut self.sensors.stops);
                let dur_s = turn_duration_s(stop - from, self.cfg.turn_time_s);
                // A stuck motor creeps: its move takes a million times as long.
                let stuck = if self.quirks.motor_stuck { 1e6 } else { 1.0 };
                self.motor = Motor {
                    from_rad: from,
                    to_rad: stop,
                    t0_us: t_us,
                    dur_us: (dur_s * stuck * 1e6).round() as u64,
                    target_rad: target,
                    cmd_seq: Some(seq),
                };
                out.push(ack(0));
                // A rotation to where the frame already is ends at once.
                if self.motor.dur_us == 0 {
                    self.finish_rotation(t_us, RotateOutcome::Reached, &mut out);
                }
                out
            }
            Message::StartSampling { rate_hz } if rate_hz == 0 || rate_hz > self.cfg.max_rate_hz => {
                vec![nack(NackCode::BadArgument)]
            }
            Message::StartSampling { rate_hz } if !link_carries(rate_hz, self.cfg.baud) => {
                vec![nack(NackCode::RateExceedsLink)]
            }
            Message::StartSampling { rate_hz } => {
                if self.sampling.as_ref().map(|s| s.rate_hz) != Some(rate_hz) {
                    self.sampling = Some(Sampling {
                        rate_hz,
                        t0_us: t_us,
                        next: 0,
                    });
                }
                vec![ack(rate_hz as u32)]
            }
            Message::StopSampling => {
                let n = self.sampling.take().map_or(0, |s| s.next);
                vec![ack(if self.quirks.lying_stop_ack { u32::MAX } else { n })]
            }
            // A probe-to-host message sent to the probe.
            _ => vec![nack(NackCode::UnknownCommand)],
        }
    }

    /// Reports the rotation in progress as ended at `t_us`.
    fn finish_rotation(&mut self, t_us: u64, outcome: RotateOutcome, out: &mut Vec<Message>) {
        let Some(cmd_seq) = self.motor.cmd_seq.take() else {
            return;
        };
        if outcome == RotateOutcome::Superseded {
            // The frame stops following the old move where it is now.
            let here = self.motor.angle(t_us);
            self.motor.from_rad = here;
            self.motor.to_rad = here;
            self.motor.dur_us = 0;
        }
        let m = Message::RotateDone {
            cmd_seq,
            probe_time_us: t_us,
            frame_rad: self.motor.angle(t_us) as f32,
            outcome,
        };
        if let Some(last) = self
            .last
            .as_mut()
            .filter(|l| l.seq == cmd_seq && l.kind == kind::ROTATE)
        {
            last.replies.push(m.clone());
        }
        out.push(m);
    }

    fn status(&self, seq: u16, t_us: u64) -> Status {
        let pose = self.pose_at(t_us);
        Status {
            cmd_seq: seq,
            probe_time_us: self.quirks.reported_us(t_us),
            boot_count: self.boot_count,
            frame_rad: self.motor.angle(t_us) as f32,
            target_rad: self.motor.target_rad as f32,
            motor: if self.errors & error_bits::MOTOR_FAULT != 0 {
                MotorState::Fault
            } else if self.motor.moving(t_us) {
                MotorState::Moving
            } else {
                MotorState::Idle
            },
            sampling_hz: self.sampling.as_ref().map_or(0, |s| s.rate_hz),
            temp_c: temperature_c(pose.md_m) as f32,
            depth_m: pose.md_m as f32,
            errors: self.errors,
            rx_bad_frames: self.rx_bad_frames,
        }
    }

    /// Marks the transmit queue as having overflowed (the serving loop dropped frames).
    pub fn note_tx_overflow(&mut self) {
        self.errors |= error_bits::TX_OVERFLOW;
    }

    /// The pose and its rates at `t_us`: (pose, inclination rate rad/s, azimuth rate rad/s,
    /// acceleration along the hole m/s^2).
    fn kinematics(&self, t_us: u64) -> (Pose, f64, f64, f64) {
        let Some(run) = &self.cfg.run else {
            return (self.cfg.pose, 0.0, 0.0, 0.0);
        };
        let (lo, hi) = run.profile.md_range_m();
        let tau = t_us as f64 * 1e-6 - run.start_s;
        let (d, v, a) = TravelProfile::new(hi - lo, run.speed_mps, TRAVEL_ACCEL_MPS2).at_or_rest(tau);
        let md = lo + d;
        let p = run.profile.at(md);
        let pose = Pose {
            md_m: md,
            inclination_rad: p.inclination_rad,
            azimuth_rad: p.azimuth_rad,
            housing_toolface_rad: self.cfg.pose.housing_toolface_rad,
        };
        (pose, p.inclination_per_m * v, p.azimuth_per_m * v, a)
    }

    fn pose_at(&self, t_us: u64) -> Pose {
        self.kinematics(t_us).0
    }

    /// The pose, the frame angle (rad) and the sensors' readings (gyro rad/s, accelerometers
    /// m/s^2) at `t_us`, sampling at `rate_hz`: the probe model's true signals at the
    /// probe's attitude and rates, read through its sensors.
    fn reading(&mut self, t_us: u64, rate_hz: f64) -> (Pose, f64, f64, Vector3<f64>) {
        let (pose, inc_rate, azi_rate, md_accel) = self.kinematics(t_us);
        let frame = self.motor.angle(t_us);
        let attitude = Attitude {
            azimuth_rad: pose.azimuth_rad,
            inclination_rad: pose.inclination_rad,
            toolface_rad: pose.housing_toolface_rad + frame,
        };
        let rates = AttitudeRates {
            azimuth_rps: azi_rate,
            inclination_rps: inc_rate,
            toolface_rps: self.motor.rate_rps(t_us),
        };
        // Down-hole is -z in F: an acceleration into the hole lowers the specific force on z.
        let (omega, n) = axial_signals(&self.cfg.site, &attitude, &rates, md_accel);
        let (gyro, accel) = self.sensors.read(&self.cfg.spec, rate_hz, t_us, omega, n);
        (pose, frame, gyro, accel)
    }

    /// The sample taken at `t_us`: the next of the run (index 0 and the rate's noise when
    /// not sampling, which [`Probe::advance`] never asks for).
    fn sample(&mut self, t_us: u64) -> Message {
        let (index, rate_hz) = match self.sampling.as_mut() {
            Some(s) => {
                s.next += 1;
                (s.next - 1, s.rate_hz as f64)
            }
            None => (0, 1.0),
        };
        let (pose, frame, gyro, accel) = self.reading(t_us, rate_hz);
        let index = match self.quirks.index_jump_after_us {
            Some(at) if t_us >= at => index.wrapping_add(u32::MAX - (1 << 20) + 1),
            _ => index,
        };
        Message::Sample(ProbeSample {
            index,
            probe_time_us: self.quirks.reported_us(t_us),
            gyro_rps: gyro as f32,
            accel_mps2: [accel.x as f32, accel.y as f32, accel.z as f32],
            frame_rad: frame as f32,
            temp_c: temperature_c(pose.md_m) as f32,
            depth_m: pose.md_m as f32,
            flags: if self.motor.moving(t_us) {
                sample_flags::MOVING
            } else {
                0
            },
        })
    }
}

/// True when sample frames at `rate_hz` take at most 90 % of a line at `baud` (8N1: 10
/// bits a byte).
pub fn link_carries(rate_hz: u16, baud: u32) -> bool {
    let bytes_per_s = rate_hz as f64 * wire_len(super::message::payload_len(kind::SAMPLE).unwrap_or(0)) as f64;
    bytes_per_s <= 0.9 * baud as f64 / 10.0
}

/// Faults to inject (all off by default). Probabilities apply to both directions of the
/// line; times are probe seconds since the first boot.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Faults {
    /// Probability that a bit is flipped.
    pub bit_error_rate: f64,
    /// Probability that a byte is lost.
    pub drop_rate: f64,
    /// Probability that a byte arrives twice.
    pub dup_rate: f64,
    /// The probe stops reading and sending at this time...
    pub stall_after_s: Option<f64>,
    /// ...for this long (forever when None). Samples due meanwhile are never taken.
    pub stall_for_s: Option<f64>,
    /// The line goes dead at this time (the port closes: a hang-up on the other end)...
    pub disconnect_after_s: Option<f64>,
    /// ...and is reopened this long after (a new pseudo-terminal, announced again).
    pub reconnect_after_s: f64,
    /// The probe reboots at this time.
    pub reboot_after_s: Option<f64>,
    /// The firmware's faults ([`Quirks`]): a clock that freezes at this time...
    pub freeze_clock_after_s: Option<f64>,
    /// ...a motor that never finishes a rotation...
    pub motor_stuck: bool,
    /// ...sample indices that jump at this time...
    pub index_jump_after_s: Option<f64>,
    /// ...and a stop-sampling ack that claims 2^32 - 1 samples.
    pub lying_stop_ack: bool,
}

impl Faults {
    pub fn validate(&self) -> Result<(), String> {
        for (name, p) in [
            ("bit error rate", self.bit_error_rate),
            ("drop rate", self.drop_rate),
            ("dup rate", self.dup_rate),
        ] {
            if !(0.0..1.0).contains(&p) {
                return Err(format!("{name} {p}: must be in [0, 1)"));
            }
        }
        let times = [
            ("stall after", self.stall_after_s),
            ("stall for", self.stall_for_s),
            ("disconnect after", self.disconnect_after_s),
            ("reconnect after", Some(self.reconnect_after_s)),
            ("reboot after", self.reboot_after_s),
            ("freeze clock after", self.freeze_clock_after_s),
            ("index jump after", self.index_jump_after_s),
        ];
        for (name, t) in times {
            if let Some(t) = t.filter(|t| !(t.is_finite() && *t >= 0.0)) {
                return Err(format!("{name} {t} s: must be a finite number >= 0"));
            }
        }
        Ok(())
    }
}

/// Bit flips, lost and doubled bytes at given rates: the gaps between events are drawn
/// from geometric distributions, so a clean byte costs a few comparisons.
#[derive(Debug, Clone)]
struct Injector {
    ber: f64,
    drop: f64,
    dup: f64,
    rng: ChaCha8Rng,
    /// Bits before the next flip, bytes before the next drop and the next doubling.
    flip_in: u64,
    drop_in: u64,
    dup_in: u64,
}

/// What injection did to one frame's bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Damage {
    /// A byte of the body changed, was lost or doubled.
    body: bool,
    /// The delimiter was flipped or lost (the frame runs into the next one).
    delimiter: bool,
}

impl Injector {
    fn new(ber: f64, drop: f64, dup: f64, mut rng: ChaCha8Rng) -> Self {
        let flip_in = geometric(&mut rng, ber);
        let drop_in = geometric(&mut rng, drop);
        let dup_in = geometric(&mut rng, dup);
        Injector {
            ber,
            drop,
            dup,
            rng,
            flip_in,
            drop_in,
            dup_in,
        }
    }

    fn is_clean(&self) -> bool {
        self.ber == 0.0 && self.drop == 0.0 && self.dup == 0.0
    }

    /// Passes `bytes` through the faults into `out`; the damage to the body (all but the
    /// last byte) and to the last byte (the delimiter of a frame).
    fn apply(&mut self, bytes: &[u8], out: &mut Vec<u8>) -> Damage {
        if self.is_clean() {
            out.extend_from_slice(bytes);
            return Damage::default();
        }
        let mut damage = Damage::default();
        let last = bytes.len().saturating_sub(1);
        for (i, &b) in bytes.iter().enumerate() {
            let mut b = b;
            let mut flipped = false;
            if self.flip_in >= 8 {
                self.flip_in -= 8;
            } else {
                while self.flip_in < 8 {
                    b ^= 1 << self.flip_in;
                    flipped = true;
                    self.flip_in = self
                        .flip_in
                        .saturating_add(1)
                        .saturating_add(geometric(&mut self.rng, self.ber));
                }
                self.flip_in -= 8;
            }
            let dropped = self.drop_in == 0;
            self.drop_in = if dropped {
                geometric(&mut self.rng, self.drop)
            } else {
                self.drop_in - 1
            };
            let doubled = !dropped && self.dup_in == 0;
            if self.dup_in == 0 {
                self.dup_in = geometric(&mut self.rng, self.dup);
            } else {
                self.dup_in -= 1;
            }
            if i == last {
                damage.delimiter |= flipped || dropped;
            } else {
                damage.body |= flipped || dropped || doubled;
            }
            if !dropped {
                out.push(b);
                if doubled {
                    out.push(b);
                }
            }
        }
        damage
    }
}

/// Failures before the first success of trials of probability `p` (u64::MAX when p = 0).
fn geometric(rng: &mut ChaCha8Rng, p: f64) -> u64 {
    if p <= 0.0 {
        return u64::MAX;
    }
    let u: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
    let g = (u.ln() / (1.0 - p).ln()).floor();
    if g >= u64::MAX as f64 {
        u64::MAX
    } else {
        g as u64
    }
}

/// What the emulator did, for tests and the end-of-run report.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct EmulatorStats {
    /// Frames handed to the line and, of them, those that cannot arrive whole (a body byte
    /// changed, or their own or the previous frame's delimiter damaged).
    pub frames_sent: u64,
    pub frames_damaged: u64,
    pub samples_sent: u64,
    pub samples_damaged: u64,
    /// Sample frames dropped because the host did not read (the transmit queue was full).
    pub samples_overflowed: u64,
    /// Frames produced while no host was connected (lost with the line).
    pub frames_unconnected: u64,
    pub commands: u64,
    pub repeated_commands: u64,
    pub rx_bad_frames: u64,
    pub connects: u64,
    pub reboots: u64,
    /// Probe times of the sample frames that left undamaged (when recording is on).
    #[serde(skip)]
    pub intact_sample_times_us: Vec<u64>,
}

/// Largest transmit queue, bytes: beyond it the probe drops sample frames (a host that
/// does not read loses data, as on a real UART).
const TX_QUEUE_MAX: usize = 4 << 20;

/// Longest wait for input in one turn of the loop.
const MAX_WAIT: Duration = Duration::from_millis(2);

/// The probe's clock: probe time is wall time since boot times the scale.
#[derive(Debug, Clone, Copy)]
struct Clock {
    scale: f64,
    boot: Instant,
}

impl Clock {
    fn now_us(&self) -> u64 {
        (self.boot.elapsed().as_secs_f64() * self.scale * 1e6) as u64
    }

    /// Wall time until probe time `t_us`.
    fn wall_until(&self, t_us: u64) -> Duration {
        let now = self.now_us();
        Duration::from_secs_f64(t_us.saturating_sub(now) as f64 * 1e-6 / self.scale)
    }
}

/// The emulator: a [`Probe`] served on a line, with its clock and the faults.
pub struct Emulator {
    probe: Probe,
    faults: Faults,
    clock: Clock,
    /// Probe time of the first boot's clock at the current boot (faults count from it).
    boot_offset_us: u64,
    tx: Injector,
    rx: Injector,
    decoder: Decoder,
    record_samples: bool,
    stats: EmulatorStats,
}

impl Emulator {
    /// `time_scale` probe seconds pass per wall second (> 0).
    pub fn new(cfg: ProbeConfig, faults: Faults, time_scale: f64) -> Self {
        let seed = cfg.seed;
        let (ber, drop, dup) = (faults.bit_error_rate, faults.drop_rate, faults.dup_rate);
        let us = |s: f64| (s * 1e6) as u64;
        let mut probe = Probe::new(cfg);
        probe.quirks = Quirks {
            clock_frozen_after_us: faults.freeze_clock_after_s.map(us),
            motor_stuck: faults.motor_stuck,
            index_jump_after_us: faults.index_jump_after_s.map(us),
            lying_stop_ack: faults.lying_stop_ack,
        };
        Emulator {
            probe,
            faults,
            clock: Clock {
                scale: time_scale,
                boot: Instant::now(),
            },
            boot_offset_us: 0,
            tx: Injector::new(ber, drop, dup, rng(seed, u64::MAX - 1)),
            rx: Injector::new(ber, drop, dup, rng(seed, u64::MAX - 2)),
            decoder: Decoder::new(),
            record_samples: false,
            stats: EmulatorStats::default(),
        }
    }

    /// Keep the probe time of every sample frame that leaves undamaged (for tests).
    pub fn record_samples(&mut self, on: bool) {
        self.record_samples = on;
    }

    pub fn stats(&self) -> &EmulatorStats {
        &self.stats
    }

    pub fn probe(&self) -> &Probe {
        &self.probe
    }

    /// Serves until `stop` is set: `connect` opens the line (again after a disconnect).
    /// Errors only when the line cannot be opened or fails in a way that is not a hang-up.
    pub fn serve<L: Line>(&mut self, connect: &mut dyn FnMut() -> io::Result<L>, stop: &AtomicBool) -> io::Result<()> {
        let us = |s: f64| (s * 1e6) as u64;
        let mut line = Some(connect()?);
        self.stats.connects += 1;
        self.clock.boot = Instant::now();
        let mut txq: Vec<u8> = Vec::new();
        let mut sent = 0usize;
        let mut prev_delimiter_damaged = false;
        let mut out = Vec::new();
        let boot = self.probe.boot_report();
        self.queue(&[boot], &mut txq, &mut prev_delimiter_damaged, true);
        let mut reconnect_at_us: Option<u64> = None;
        let mut disconnect_at = self.faults.disconnect_after_s.map(us);
        let mut reboot_at = self.faults.reboot_after_s.map(us);
        let stall = self.faults.stall_after_s.map(|a| {
            (
                us(a),
                self.faults
                    .stall_for_s
                    .map_or(u64::MAX, |d| us(a).saturating_add(us(d))),
            )
        });
        let mut was_stalled = false;
        let mut buf = vec![0u8; 1 << 16];
        let mut frames = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            let now = self.boot_offset_us + self.clock.now_us();
            if let Some(at) = reboot_at.filter(|&at| now >= at) {
                reboot_at = None;
                self.probe.reboot(at - self.boot_offset_us);
                self.stats.reboots += 1;
                self.boot_offset_us = at;
                self.clock.boot = Instant::now();
                txq.drain(..sent);
                sent = 0;
                let boot = self.probe.boot_report();
                self.queue(&[boot], &mut txq, &mut prev_delimiter_damaged, true);
            }
            if disconnect_at.is_some_and(|at| now >= at) {
                disconnect_at = None;
                line = None;
                reconnect_at_us = Some(now + us(self.faults.reconnect_after_s));
            }
            if line.is_none() && reconnect_at_us.is_some_and(|at| now >= at) {
                reconnect_at_us = None;
                line = Some(connect()?);
                self.stats.connects += 1;
                self.decoder = Decoder::new();
                txq.clear();
                sent = 0;
                prev_delimiter_damaged = false;
            }
            let Some(l) = line.as_mut() else {
                // No line: the probe runs on, what it sends is lost.
                let t = self.clock.now_us();
                out.clear();
                self.probe.advance(t, &mut out);
                self.stats.frames_unconnected += out.len() as u64;
                std::thread::sleep(MAX_WAIT);
                continue;
            };
            let stalled = stall.is_some_and(|(a, b)| now >= a && now < b);
            if stalled {
                // A hung firmware: nothing is read (the input is lost) and nothing sent.
                was_stalled = true;
                l.set_wait(MAX_WAIT);
                match l.read(&mut buf) {
                    Ok(_) => {}
                    Err(e) if is_hangup(&e) => std::thread::sleep(MAX_WAIT),
                    Err(e) if is_transient(&e) => {}
                    Err(e) => return Err(e),
                }
                continue;
            }
            if was_stalled {
                was_stalled = false;
                self.probe.skip_until(self.clock.now_us());
            }
            // Wait for input no longer than until the next thing the probe must send.
            let wait = match (sent < txq.len(), self.probe.next_due_us()) {
                (true, _) => Duration::ZERO,
                (false, Some(t)) => self.clock.wall_until(t).min(MAX_WAIT),
                (false, None) => MAX_WAIT,
            };
            l.set_wait(wait);
            let mut hung_up = false;
            match l.read(&mut buf) {
                Ok(0) => hung_up = true,
                Ok(n) => {
                    let mut bytes = Vec::with_capacity(n);
                    self.rx.apply(&buf[..n], &mut bytes);
                    frames.clear();
                    self.decoder
                        .push(&bytes, |f| frames.push((f.kind, f.seq, f.payload.to_vec())));
                    self.probe.rx_bad_frames = self.decoder.stats().corrupted().min(u32::MAX as u64) as u32;
                    out.clear();
                    let t = self.clock.now_us();
                    for (kind, seq, payload) in &frames {
                        let f = RawFrame {
                            kind: *kind,
                            seq: *seq,
                            payload,
                            crc: 0,
                        };
                        self.probe.handle(t, f, &mut out);
                    }
                    let msgs = std::mem::take(&mut out);
                    self.queue(&msgs, &mut txq, &mut prev_delimiter_damaged, true);
                    out = msgs;
                }
                Err(e) if is_hangup(&e) => hung_up = true,
                Err(e) if is_transient(&e) => {}
                Err(e) => return Err(e),
            }
            out.clear();
            self.probe.advance(self.clock.now_us(), &mut out);
            let msgs = std::mem::take(&mut out);
            let room = txq.len() - sent < TX_QUEUE_MAX;
            self.queue(&msgs, &mut txq, &mut prev_delimiter_damaged, room);
            out = msgs;
            if hung_up {
                // Nobody on the other end: what was queued is lost.
                self.stats.frames_unconnected += out.len() as u64;
                txq.clear();
                sent = 0;
                std::thread::sleep(MAX_WAIT);
                continue;
            }
            l.set_wait(MAX_WAIT);
            while sent < txq.len() {
                match l.write(&txq[sent..]) {
                    Ok(n) => sent += n,
                    Err(e) if is_hangup(&e) => {
                        txq.clear();
                        sent = 0;
                    }
                    Err(e) if is_transient(&e) => break,
                    Err(e) => return Err(e),
                }
            }
            if sent == txq.len() {
                txq.clear();
                sent = 0;
            } else if sent > (1 << 20) {
                txq.drain(..sent);
                sent = 0;
            }
        }
        self.stats.commands = self.probe.commands;
        self.stats.repeated_commands = self.probe.repeated_commands;
        self.stats.rx_bad_frames = self.decoder.stats().corrupted();
        Ok(())
    }

    /// Frames `msgs` through the transmit faults onto `txq`, keeping the statistics. When
    /// there is no `room`, sample frames are dropped (replies and events still go).
    fn queue(&mut self, msgs: &[Message], txq: &mut Vec<u8>, prev_delimiter_damaged: &mut bool, room: bool) {
        let mut frame = Vec::with_capacity(64);
        for m in msgs {
            let is_sample = matches!(m, Message::Sample(_));
            if is_sample && !room {
                self.stats.samples_overflowed += 1;
                self.probe.note_tx_overflow();
                continue;
            }
            frame.clear();
            self.probe.encode(m, &mut frame);
            let d = self.tx.apply(&frame, txq);
            let damaged = d.body || d.delimiter || *prev_delimiter_damaged;
            *prev_delimiter_damaged = d.delimiter;
            self.stats.frames_sent += 1;
            self.stats.frames_damaged += damaged as u64;
            if let Message::Sample(s) = m {
                self.stats.samples_sent += 1;
                self.stats.samples_damaged += damaged as u64;
                if self.record_samples && !damaged {
                    self.stats.intact_sample_times_us.push(s.probe_time_us);
                }
            }
        }
    }
}

/// The other end is gone (a pseudo-terminal without its slave, a device unplugged).
fn is_hangup(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::BrokenPipe | ErrorKind::NotConnected | ErrorKind::UnexpectedEof
    )
}

/// Nothing to read or no room to write within the wait, or a signal: try again.
fn is_transient(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::frames::f_from_g;
    use crate::core::simulate::perfect_sensor;

    fn cfg() -> ProbeConfig {
        ProbeConfig::new(
            Site::at_latitude(60f64.to_radians()),
            Pose {
                md_m: 250.0,
                inclination_rad: 30f64.to_radians(),
                azimuth_rad: 120f64.to_radians(),
                housing_toolface_rad: 0.4,
            },
        )
    }

    /// Sends `m` as a host frame with sequence `seq` to the probe at `t_us`.
    fn send(p: &mut Probe, t_us: u64, seq: u16, m: &Message) -> Vec<Message> {
        let mut payload = Vec::new();
        m.encode_payload(&mut payload);
        let mut out = Vec::new();
        p.handle(
            t_us,
            RawFrame {
                kind: m.kind(),
                seq,
                payload: &payload,
                crc: 0,
            },
            &mut out,
        );
        out
    }

    fn samples(msgs: &[Message]) -> Vec<&ProbeSample> {
        msgs.iter()
            .filter_map(|m| match m {
                Message::Sample(s) => Some(s),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn a_retried_relative_rotation_turns_once() {
        let mut p = Probe::new(cfg());
        let turn = Message::Rotate {
            mode: RotateMode::Relative,
            angle_rad: FRAC_PI_2 as f32,
        };
        let first = send(&mut p, 0, 7, &turn);
        assert!(matches!(first[0], Message::Ack { cmd_seq: 7, .. }), "{first:?}");
        // The ack was lost; the host sends the same frame again.
        let again = send(&mut p, 1_000, 7, &turn);
        assert_eq!(again, first);
        let mut out = Vec::new();
        p.advance(60_000_000, &mut out);
        let done: Vec<_> = out.iter().filter(|m| matches!(m, Message::RotateDone { .. })).collect();
        assert_eq!(done.len(), 1);
        // 90 degrees take turn_time_s; the frame stops within its positioning error.
        match done[0] {
            Message::RotateDone {
                probe_time_us,
                frame_rad,
                outcome,
                ..
            } => {
                assert_eq!(*outcome, RotateOutcome::Reached);
                assert!((*probe_time_us as f64 * 1e-6 - 5.0).abs() < 0.05, "{probe_time_us}");
                assert!((*frame_rad as f64 - FRAC_PI_2).abs() < 5.0 * p.cfg.spec.frame_position_error_rad);
            }
            _ => unreachable!(),
        }
        // Asked again after the end, the cached replies include the completion.
        let late = send(&mut p, 61_000_000, 7, &turn);
        assert_eq!(late.len(), 2);
        assert!(matches!(late[1], Message::RotateDone { cmd_seq: 7, .. }));
        // A new sequence number is a new command: relative to the target, not the stop.
        send(&mut p, 62_000_000, 8, &turn);
        assert!((p.motor.target_rad - PI).abs() < 1e-6);
        assert_eq!((p.commands, p.repeated_commands), (2, 2));
    }

    #[test]
    fn samples_come_at_the_rate_with_indices_and_stop_counts_them() {
        let mut p = Probe::new(cfg());
        let a = send(&mut p, 1_000_000, 1, &Message::StartSampling { rate_hz: 100 });
        assert_eq!(
            a,
            vec![Message::Ack {
                cmd_seq: 1,
                cmd_kind: kind::START_SAMPLING,
                value: 100
            }]
        );
        let mut out = Vec::new();
        p.advance(1_995_000, &mut out);
        let s = samples(&out);
        assert_eq!(s.len(), 100);
        for (i, x) in s.iter().enumerate() {
            assert_eq!(x.index, i as u32);
            assert_eq!(x.probe_time_us, 1_000_000 + 10_000 * i as u64);
        }
        // Starting again at the same rate changes nothing (idempotent).
        send(&mut p, 1_995_000, 2, &Message::StartSampling { rate_hz: 100 });
        let stop = send(&mut p, 2_500_000, 3, &Message::StopSampling);
        assert_eq!(samples(&stop).len(), 51);
        assert!(matches!(stop.last(), Some(Message::Ack { value: 151, .. })));
        // Rates the probe or the line cannot do are refused.
        let too_fast = send(&mut p, 3_000_000, 4, &Message::StartSampling { rate_hz: 5000 });
        assert!(matches!(too_fast[0], Message::Nack { code: 3, .. }));
        p.cfg.baud = 115_200;
        let r = send(&mut p, 3_000_000, 5, &Message::StartSampling { rate_hz: 1000 });
        assert!(matches!(r[0], Message::Nack { code: 5, .. }), "{r:?}");
        assert!(link_carries(200, 115_200) && !link_carries(250, 115_200));
        assert!(link_carries(1000, 921_600));
    }

    #[test]
    fn a_perfect_probe_reads_earth_rate_and_gravity() {
        let mut c = cfg();
        c.spec = perfect_sensor();
        let site = c.site;
        let pose = c.pose;
        let mut p = Probe::new(c);
        send(&mut p, 0, 1, &Message::StartSampling { rate_hz: 10 });
        let mut out = Vec::new();
        p.advance(1_000_000, &mut out);
        let s = samples(&out)[0];
        let m = f_from_g(pose.azimuth_rad, pose.inclination_rad, pose.housing_toolface_rad);
        let w = (m * site.earth_rate_enu_rps()).x;
        assert!((s.gyro_rps as f64 - w).abs() < 1e-10, "{} vs {w}", s.gyro_rps);
        let n = m.column(2) * site.gravity_mps2;
        for k in 0..3 {
            assert!((s.accel_mps2[k] as f64 - n[k]).abs() < 1e-5);
        }
        let (theta, _) = crate::core::frames::inclination_toolface(&n);
        assert!((theta - pose.inclination_rad).abs() < 1e-12);
    }

    #[test]
    fn a_reboot_restarts_sequence_time_and_sampling() {
        let mut p = Probe::new(cfg());
        send(&mut p, 0, 1, &Message::StartSampling { rate_hz: 10 });
        let mut frame = Vec::new();
        p.encode(&Message::GetStatus, &mut frame);
        assert_eq!(p.tx_seq, 1);
        let before = p.boot_count();
        p.reboot(5_000_000);
        assert_eq!((p.tx_seq, p.boot_count()), (0, before + 1));
        assert!(p.next_due_us().is_none());
        assert_eq!(
            p.boot_report(),
            Message::Event(Event {
                probe_time_us: 0,
                code: EventCode::Boot as u16,
                detail: before + 1
            })
        );
        // The cache is gone: the same frame is a new command after a reboot.
        send(&mut p, 0, 1, &Message::StartSampling { rate_hz: 10 });
        assert_eq!(p.repeated_commands, 0);
    }

    #[test]
    fn bad_commands_are_refused_with_their_code() {
        let mut p = Probe::new(cfg());
        let mut out = Vec::new();
        p.handle(
            0,
            RawFrame {
                kind: 0x33,
                seq: 9,
                payload: &[],
                crc: 0,
            },
            &mut out,
        );
        assert!(matches!(
            out[0],
            Message::Nack {
                cmd_seq: 9,
                code: 1,
                ..
            }
        ));
        let r = send(&mut p, 0, 10, &Message::Hello { protocol_version: 99 });
        assert!(matches!(r[0], Message::Nack { code: 4, .. }));
        let r = send(
            &mut p,
            0,
            11,
            &Message::Rotate {
                mode: RotateMode::Absolute,
                angle_rad: f32::NAN,
            },
        );
        assert!(matches!(r[0], Message::Nack { code: 3, .. }));
    }

    #[test]
    fn the_injector_damages_at_the_rate_asked() {
        let mut inj = Injector::new(1e-3, 0.0, 0.0, rng(1, 5));
        let clean = vec![0x5Au8; 100_000];
        let mut out = Vec::new();
        inj.apply(&clean, &mut out);
        let flips: u32 = clean.iter().zip(&out).map(|(a, b)| (a ^ b).count_ones()).sum();
        // 800 000 bits at 1e-3: 800 expected, sigma 28.
        assert!((650..950).contains(&flips), "{flips}");
        let mut inj = Injector::new(0.0, 0.01, 0.01, rng(2, 5));
        let mut out = Vec::new();
        inj.apply(&clean, &mut out);
        let delta = out.len() as i64 - clean.len() as i64;
        assert!(delta.abs() < 500, "{delta}");
        assert!(out.len() != clean.len());
    }

    #[test]
    fn the_emulator_and_the_point_simulator_read_the_same_probe_model() {
        use crate::core::sample::Sample;
        use crate::core::sensor::Acquisition;
        use crate::core::simulate::{PointSimulator, PointSurveyPlan, StationPlan};
        use crate::units::dph_to_rps;
        // One station: the simulator's five positions and the turns between them, with
        // every constant error and a turn-on bias but no noise, no stop error and no
        // frame-reading error, so that each sample is its expected value.
        let site = Site::at_latitude(61.2f64.to_radians());
        let spec = SensorSpec {
            gyro_bias_rps: dph_to_rps(3.0),
            gyro_g_sensitivity_rps_per_mps2: Vector3::new(1e-7, -2e-7, 3e-7),
            gyro_g_sensitivity_residual_rps_per_mps2: 2e-8,
            accel_bias_mps2: 1e-3,
            accel_scale: 1e-3,
            gyro_misalignment_rad: 0.3f64.to_radians(),
            accel_misalignment_rad: 0.3f64.to_radians(),
            gyro_scale: 1e-3,
            ..perfect_sensor()
        };
        let station = StationPlan {
            md_m: 250.0,
            inclination_rad: 35f64.to_radians(),
            azimuth_rad: 250f64.to_radians(),
            housing_toolface_rad: Some(20f64.to_radians()),
        };
        let plan = PointSurveyPlan {
            spec: spec.clone(),
            acquisition: Acquisition {
                tau_s: 4.0,
                turn_time_s: 2.0,
                sample_rate_hz: 10.0,
            },
            settle_s: 2.0,
            rest_margin_s: 1.0,
            seed: 5,
            ..PointSurveyPlan::new(vec![station], site)
        };
        let sim = PointSimulator::new(&plan);
        let errors = sim.errors().clone();
        let truth = sim.truth()[0].clone();
        let samples: Vec<Sample> = sim.collect();
        let (toward_y, toward_z) = errors.gyro_misalignment_rad;
        assert!(
            toward_y != 0.0 && toward_z.abs() > 1e-3 && errors.gyro_scale != 0.0,
            "{errors:?}"
        );

        // The emulated probe at the same attitude with the simulator's errors and turn-on bias.
        let mut cfg = ProbeConfig::new(
            site,
            Pose {
                md_m: truth.md_m,
                inclination_rad: truth.inclination_rad,
                azimuth_rad: truth.azimuth_rad,
                housing_toolface_rad: truth.housing_toolface_rad,
            },
        );
        cfg.spec = spec;
        cfg.turn_time_s = plan.acquisition.turn_time_s;
        let mut probe = Probe::new(cfg);
        probe.sensors.model = SensorModel::new(errors);
        probe.sensors.bias_rps = truth.gyro_bias_rps;
        probe.sensors.drift_rps_per_s = truth.gyro_drift_rps_per_s;

        // The frame where the simulator has it: at rest at each position, turning between.
        let (w, f) = (truth.position_windows_s, truth.frame_angles_rad);
        let us = |t_s: f64| (t_s * 1e6).round() as u64;
        let (mut gyro_rel, mut accel_rel, mut frame_abs, mut turning) = (0.0f64, 0.0f64, 0.0f64, 0);
        let mut largest_turn_rps = 0.0f64;
        for s in &samples {
            let t_us = us(s.t_s);
            probe.motor = match (0..4).find(|&k| s.t_s >= w[k].1 && s.t_s < w[k + 1].0) {
                Some(k) => {
                    turning += 1;
                    Motor {
                        from_rad: f[k],
                        to_rad: f[k + 1],
                        t0_us: us(w[k].1),
                        dur_us: us(w[k + 1].0) - us(w[k].1),
                        target_rad: f[k + 1],
                        cmd_seq: None,
                    }
                }
                None => Motor::at_rest(f[(0..5).rev().find(|&k| s.t_s >= w[k].0).unwrap_or(0)]),
            };
            let (pose, frame, gyro, accel) = probe.reading(t_us, plan.acquisition.sample_rate_hz);
            assert_eq!(Some(pose.md_m), s.depth_m);
            assert_eq!(Some(temperature_c(pose.md_m)), s.temp_c);
            frame_abs = frame_abs.max((frame - s.frame_rad.unwrap_or(f64::NAN)).abs());
            gyro_rel = gyro_rel.max((gyro - s.gyro_rps).abs() / s.gyro_rps.abs());
            accel_rel = accel_rel.max((accel - s.accel_mps2).norm() / s.accel_mps2.norm());
            if probe.motor.moving(t_us) {
                largest_turn_rps = largest_turn_rps.max(probe.motor.rate_rps(t_us).abs());
            }
        }
        // 4 turns of 2, 2, 2 and 6 s at 10 Hz; the frame's rate peaks at pi^2/8 rad/s in
        // each, and shows in the gyro through its axis's tilt toward z.
        assert_eq!(turning, 120);
        assert!((largest_turn_rps - PI * PI / 8.0).abs() < 1e-9, "{largest_turn_rps}");
        assert!(frame_abs < 1e-12, "frame {frame_abs}");
        assert!(gyro_rel < 1e-12, "gyro {gyro_rel}");
        assert!(accel_rel < 1e-12, "accelerometers {accel_rel}");
        eprintln!("same probe model: {} samples ({turning} turning), largest relative differences gyro {gyro_rel:.1e}, accelerometers {accel_rel:.1e}, frame {frame_abs:.1e} rad", samples.len());
    }
}
