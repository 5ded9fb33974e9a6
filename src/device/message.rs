//! The messages of the probe link, protocol version [`PROTOCOL_VERSION`]
//! (docs/PROTOCOL.md section 3 is the normative text; this file implements it).
//!
//! Every payload is a fixed layout, little-endian, without padding: integers `u8`, `u16`,
//! `u32`, `u64`; reals IEEE-754 `f32`; texts 16 bytes of ASCII, padded with 0x00. A payload
//! of the wrong length for its kind is an error, never guessed at.
//!
//! Units on the wire are SI: rad, rad/s, m/s^2, m, degC; times in microseconds of probe
//! time (since the probe's boot). Angles follow docs/METHOD.md section 2: the frame angle is
//! the frame relative to the housing, positive in the sense of the toolface (+90 deg makes
//! the old y axis the new x axis), not wrapped (a frame that turned 0 -> 270 -> 0 reads 0
//! again, not 360).
//!
//! Host -> probe (commands, kinds 0x01..0x7F) and probe -> host (kinds 0x81..0xFF).
//! Every reply (identity, status, ack, nack, rotate-done) carries the sequence number of
//! the command it answers in `cmd_seq`.

/// The protocol version this crate speaks (hello and identity carry it).
pub const PROTOCOL_VERSION: u16 = 1;

/// Length of the text fields (serial number, firmware, calibration id), bytes.
pub const TEXT_LEN: usize = 16;

/// Frame kinds (the first byte of a frame body).
pub mod kind {
    pub const HELLO: u8 = 0x01;
    pub const GET_STATUS: u8 = 0x02;
    pub const ROTATE: u8 = 0x03;
    pub const START_SAMPLING: u8 = 0x04;
    pub const STOP_SAMPLING: u8 = 0x05;
    pub const IDENTITY: u8 = 0x81;
    pub const STATUS: u8 = 0x82;
    pub const ACK: u8 = 0x83;
    pub const NACK: u8 = 0x84;
    pub const ROTATE_DONE: u8 = 0x85;
    pub const SAMPLE: u8 = 0x86;
    pub const EVENT: u8 = 0x87;
}

/// How a rotate command's angle is meant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RotateMode {
    /// To this frame angle (the motor takes the direct way, never wrapping: 270 -> 0 turns -270).
    Absolute = 0,
    /// By this much from the current target angle (not from where the frame stopped, so
    /// stopping errors do not add up).
    Relative = 1,
}

/// The frame motor's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotorState {
    Idle = 0,
    Moving = 1,
    Fault = 2,
}

/// How a rotation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RotateOutcome {
    /// The frame is at rest at the target (within its positioning error).
    Reached = 0,
    /// A later rotate command replaced this one before it was reached.
    Superseded = 1,
    /// The motor stopped short (stalled, fault).
    Fault = 2,
}

/// Why a command was refused (nack `code`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NackCode {
    /// The probe does not know the command's kind.
    UnknownCommand = 1,
    /// The payload has the wrong length for its kind.
    BadLength = 2,
    /// A value is out of range (a rate of 0 or above the maximum, an angle not finite).
    BadArgument = 3,
    /// The host's protocol version is not one the probe speaks.
    UnsupportedVersion = 4,
    /// The sample rate asked for needs more than the line's baud rate carries.
    RateExceedsLink = 5,
    /// The frame motor is in fault: rotations are refused.
    MotorFault = 6,
}

/// Unsolicited reports of the probe (event `code`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventCode {
    /// The probe (re)booted: sequence numbers, probe time and sampling start afresh;
    /// `detail` is the new boot count.
    Boot = 1,
    /// The transmit queue overflowed and frames were dropped; `detail` is how many.
    TxOverflow = 2,
    /// The frame motor faulted; `detail` is the frame angle in microradians (i32 bits).
    MotorFault = 3,
}

/// Bits of the status `errors` field.
pub mod error_bits {
    pub const MOTOR_FAULT: u16 = 1 << 0;
    pub const TX_OVERFLOW: u16 = 1 << 1;
    pub const SENSOR_FAULT: u16 = 1 << 2;
}

/// Bits of a sample's `flags`.
pub mod sample_flags {
    /// The frame was turning when the sample was taken.
    pub const MOVING: u8 = 1 << 0;
}

/// The probe's answer to hello.
#[derive(Debug, Clone, PartialEq)]
pub struct Identity {
    pub cmd_seq: u16,
    pub protocol_version: u16,
    /// Boots since manufacture; a change means the probe rebooted.
    pub boot_count: u32,
    /// Highest sample rate the probe can acquire, Hz.
    pub max_rate_hz: u16,
    pub serial: String,
    pub firmware: String,
    /// Identifies the calibration constants loaded in the probe.
    pub calibration_id: String,
}

/// The probe's state, the answer to get-status.
///
/// # Units
/// `frame_rad`, `target_rad` frame angle relative to the housing (module doc);
/// `depth_m` the depth input, NaN when the probe has none.
#[derive(Debug, Clone, PartialEq)]
pub struct Status {
    pub cmd_seq: u16,
    pub probe_time_us: u64,
    pub boot_count: u32,
    pub frame_rad: f32,
    pub target_rad: f32,
    pub motor: MotorState,
    /// Sample rate while sampling, Hz; 0 when not sampling.
    pub sampling_hz: u16,
    pub temp_c: f32,
    pub depth_m: f32,
    /// [`error_bits`].
    pub errors: u16,
    /// Frames the probe received that were not good frames (its decoder's count).
    pub rx_bad_frames: u32,
}

/// One sample of the sensors.
///
/// # Units
/// `gyro_rps` the gyro's rate along the frame's x axis, rad/s; `accel_mps2` specific force
/// along the frame's x, y, z (z up-hole), m/s^2; `frame_rad` as in [`Status`]; `depth_m`
/// NaN when the probe has no depth input.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeSample {
    /// Index within the sampling run: 0 for the first sample after start-sampling, then +1
    /// per sample (a gap is a lost sample).
    pub index: u32,
    pub probe_time_us: u64,
    pub gyro_rps: f32,
    pub accel_mps2: [f32; 3],
    pub frame_rad: f32,
    pub temp_c: f32,
    pub depth_m: f32,
    /// [`sample_flags`].
    pub flags: u8,
}

/// An unsolicited report.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub probe_time_us: u64,
    /// [`EventCode`] as a number (unknown codes are kept, not refused).
    pub code: u16,
    pub detail: u32,
}

/// Every message of the protocol.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    /// Host: who are you? Carries the host's protocol version.
    Hello {
        protocol_version: u16,
    },
    GetStatus,
    /// Host: turn the frame; acked at once, [`Message::RotateDone`] when it ends.
    Rotate {
        mode: RotateMode,
        angle_rad: f32,
    },
    /// Host: sample at `rate_hz`; the sample index restarts at 0 unless already sampling at
    /// that rate.
    StartSampling {
        rate_hz: u16,
    },
    /// Host: stop sampling; the ack comes after the last sample frame and its `value` is
    /// the number of samples of the run.
    StopSampling,
    Identity(Identity),
    Status(Status),
    /// The command `cmd_seq` of kind `cmd_kind` was accepted; `value` depends on the
    /// command (start-sampling: the rate; stop-sampling: samples in the run; else 0).
    Ack {
        cmd_seq: u16,
        cmd_kind: u8,
        value: u32,
    },
    Nack {
        cmd_seq: u16,
        cmd_kind: u8,
        code: u8,
    },
    /// The rotation ordered by `cmd_seq` ended at probe time `probe_time_us`.
    RotateDone {
        cmd_seq: u16,
        probe_time_us: u64,
        frame_rad: f32,
        outcome: RotateOutcome,
    },
    Sample(ProbeSample),
    Event(Event),
}

/// A payload that is not the message its kind says.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MessageError {
    #[error("unknown message kind 0x{0:02X}")]
    UnknownKind(u8),
    #[error("message kind 0x{kind:02X}: payload of {got} bytes, expected {want}")]
    BadLength { kind: u8, got: usize, want: usize },
    #[error("message kind 0x{kind:02X}: field `{field}` has the invalid value {value}")]
    BadValue { kind: u8, field: &'static str, value: u64 },
}

/// The payload length of each kind (all are fixed).
pub fn payload_len(kind: u8) -> Option<usize> {
    Some(match kind {
        kind::HELLO => 2,
        kind::GET_STATUS | kind::STOP_SAMPLING => 0,
        kind::ROTATE => 5,
        kind::START_SAMPLING => 2,
        kind::IDENTITY => 10 + 3 * TEXT_LEN,
        kind::STATUS => 39,
        kind::ACK => 7,
        kind::NACK => 4,
        kind::ROTATE_DONE => 15,
        kind::SAMPLE => 41,
        kind::EVENT => 14,
        _ => return None,
    })
}

impl Message {
    /// The frame kind of this message.
    pub fn kind(&self) -> u8 {
        match self {
            Message::Hello { .. } => kind::HELLO,
            Message::GetStatus => kind::GET_STATUS,
            Message::Rotate { .. } => kind::ROTATE,
            Message::StartSampling { .. } => kind::START_SAMPLING,
            Message::StopSampling => kind::STOP_SAMPLING,
            Message::Identity(_) => kind::IDENTITY,
            Message::Status(_) => kind::STATUS,
            Message::Ack { .. } => kind::ACK,
            Message::Nack { .. } => kind::NACK,
            Message::RotateDone { .. } => kind::ROTATE_DONE,
            Message::Sample(_) => kind::SAMPLE,
            Message::Event(_) => kind::EVENT,
        }
    }

    /// The sequence number of the command a reply answers (None for commands, samples
    /// and events).
    pub fn reply_to(&self) -> Option<u16> {
        match self {
            Message::Identity(m) => Some(m.cmd_seq),
            Message::Status(m) => Some(m.cmd_seq),
            Message::Ack { cmd_seq, .. } | Message::Nack { cmd_seq, .. } | Message::RotateDone { cmd_seq, .. } => {
                Some(*cmd_seq)
            }
            _ => None,
        }
    }

    /// Appends the payload (the layout of docs/PROTOCOL.md section 3) to `out`.
    pub fn encode_payload(&self, out: &mut Vec<u8>) {
        let mut w = Put(out);
        match self {
            Message::Hello { protocol_version } => w.u16(*protocol_version),
            Message::GetStatus | Message::StopSampling => {}
            Message::Rotate { mode, angle_rad } => {
                w.u8(*mode as u8);
                w.f32(*angle_rad);
            }
            Message::StartSampling { rate_hz } => w.u16(*rate_hz),
            Message::Identity(m) => {
                w.u16(m.cmd_seq);
                w.u16(m.protocol_version);
                w.u32(m.boot_count);
                w.u16(m.max_rate_hz);
                w.text(&m.serial);
                w.text(&m.firmware);
                w.text(&m.calibration_id);
            }
            Message::Status(m) => {
                w.u16(m.cmd_seq);
                w.u64(m.probe_time_us);
                w.u32(m.boot_count);
                w.f32(m.frame_rad);
                w.f32(m.target_rad);
                w.u8(m.motor as u8);
                w.u16(m.sampling_hz);
                w.f32(m.temp_c);
                w.f32(m.depth_m);
                w.u16(m.errors);
                w.u32(m.rx_bad_frames);
            }
            Message::Ack {
                cmd_seq,
                cmd_kind,
                value,
            } => {
                w.u16(*cmd_seq);
                w.u8(*cmd_kind);
                w.u32(*value);
            }
            Message::Nack {
                cmd_seq,
                cmd_kind,
                code,
            } => {
                w.u16(*cmd_seq);
                w.u8(*cmd_kind);
                w.u8(*code);
            }
            Message::RotateDone {
                cmd_seq,
                probe_time_us,
                frame_rad,
                outcome,
            } => {
                w.u16(*cmd_seq);
                w.u64(*probe_time_us);
                w.f32(*frame_rad);
                w.u8(*outcome as u8);
            }
            Message::Sample(s) => {
                w.u32(s.index);
                w.u64(s.probe_time_us);
                w.f32(s.gyro_rps);
                for a in s.accel_mps2 {
                    w.f32(a);
                }
                w.f32(s.frame_rad);
                w.f32(s.temp_c);
                w.f32(s.depth_m);
                w.u8(s.flags);
            }
            Message::Event(e) => {
                w.u64(e.probe_time_us);
                w.u16(e.code);
                w.u32(e.detail);
            }
        }
    }

    /// Reads a message from a frame's kind and payload.
    pub fn decode(kind: u8, payload: &[u8]) -> Result<Message, MessageError> {
        let want = payload_len(kind).ok_or(MessageError::UnknownKind(kind))?;
        if payload.len() != want {
            return Err(MessageError::BadLength {
                kind,
                got: payload.len(),
                want,
            });
        }
        let mut r = Get { b: payload, at: 0 };
        let bad = |field: &'static str, value: u8| MessageError::BadValue {
            kind,
            field,
            value: value as u64,
        };
        Ok(match kind {
            kind::HELLO => Message::Hello {
                protocol_version: r.u16(),
            },
            kind::GET_STATUS => Message::GetStatus,
            kind::STOP_SAMPLING => Message::StopSampling,
            kind::ROTATE => {
                let m = r.u8();
                let mode = match m {
                    0 => RotateMode::Absolute,
                    1 => RotateMode::Relative,
                    _ => return Err(bad("mode", m)),
                };
                Message::Rotate {
                    mode,
                    angle_rad: r.f32(),
                }
            }
            kind::START_SAMPLING => Message::StartSampling { rate_hz: r.u16() },
            kind::IDENTITY => Message::Identity(Identity {
                cmd_seq: r.u16(),
                protocol_version: r.u16(),
                boot_count: r.u32(),
                max_rate_hz: r.u16(),
                serial: r.text(),
                firmware: r.text(),
                calibration_id: r.text(),
            }),
            kind::STATUS => {
                let (cmd_seq, probe_time_us, boot_count) = (r.u16(), r.u64(), r.u32());
                let (frame_rad, target_rad) = (r.f32(), r.f32());
                let m = r.u8();
                let motor = match m {
                    0 => MotorState::Idle,
                    1 => MotorState::Moving,
                    2 => MotorState::Fault,
                    _ => return Err(bad("motor", m)),
                };
                Message::Status(Status {
                    cmd_seq,
                    probe_time_us,
                    boot_count,
                    frame_rad,
                    target_rad,
                    motor,
                    sampling_hz: r.u16(),
                    temp_c: r.f32(),
                    depth_m: r.f32(),
                    errors: r.u16(),
                    rx_bad_frames: r.u32(),
                })
            }
            kind::ACK => Message::Ack {
                cmd_seq: r.u16(),
                cmd_kind: r.u8(),
                value: r.u32(),
            },
            kind::NACK => Message::Nack {
                cmd_seq: r.u16(),
                cmd_kind: r.u8(),
                code: r.u8(),
            },
            kind::ROTATE_DONE => {
                let (cmd_seq, probe_time_us, frame_rad) = (r.u16(), r.u64(), r.f32());
                let o = r.u8();
                let outcome = match o {
                    0 => RotateOutcome::Reached,
                    1 => RotateOutcome::Superseded,
                    2 => RotateOutcome::Fault,
                    _ => return Err(bad("outcome", o)),
                };
                Message::RotateDone {
                    cmd_seq,
                    probe_time_us,
                    frame_rad,
                    outcome,
                }
            }
            kind::SAMPLE => Message::Sample(ProbeSample {
                index: r.u32(),
                probe_time_us: r.u64(),
                gyro_rps: r.f32(),
                accel_mps2: [r.f32(), r.f32(), r.f32()],
                frame_rad: r.f32(),
                temp_c: r.f32(),
                depth_m: r.f32(),
                flags: r.u8(),
            }),
            kind::EVENT => Message::Event(Event {
                probe_time_us: r.u64(),
                code: r.u16(),
                detail: r.u32(),
            }),
            other => return Err(MessageError::UnknownKind(other)),
        })
    }
}

impl NackCode {
    /// The code of a nack's number (None for a code this version does not define).
    pub fn from_u8(c: u8) -> Option<NackCode> {
        use NackCode::*;
        [
            UnknownCommand,
            BadLength,
            BadArgument,
            UnsupportedVersion,
            RateExceedsLink,
            MotorFault,
        ]
        .into_iter()
        .find(|n| *n as u8 == c)
    }

    /// What the code means, for error messages.
    pub fn describe(c: u8) -> String {
        match NackCode::from_u8(c) {
            Some(NackCode::UnknownCommand) => "unknown command".into(),
            Some(NackCode::BadLength) => "wrong payload length".into(),
            Some(NackCode::BadArgument) => "a value out of range".into(),
            Some(NackCode::UnsupportedVersion) => "protocol version not supported".into(),
            Some(NackCode::RateExceedsLink) => "the sample rate needs more than the line's baud rate".into(),
            Some(NackCode::MotorFault) => "the frame motor is in fault".into(),
            None => format!("error code {c}"),
        }
    }
}

/// Little-endian writer over a payload buffer.
struct Put<'a>(&'a mut Vec<u8>);

impl Put<'_> {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// ASCII (any other character becomes `?`), cut or padded with zeros to [`TEXT_LEN`] bytes.
    fn text(&mut self, s: &str) {
        let mut field = [0u8; TEXT_LEN];
        let ascii = s
            .chars()
            .map(|c| if c.is_ascii() && c != '\0' { c as u8 } else { b'?' });
        for (slot, b) in field.iter_mut().zip(ascii) {
            *slot = b;
        }
        self.0.extend_from_slice(&field);
    }
}

/// Little-endian reader over a payload whose length was checked against its layout.
struct Get<'a> {
    b: &'a [u8],
    at: usize,
}

impl Get<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut a = [0u8; N];
        a.copy_from_slice(&self.b[self.at..self.at + N]);
        self.at += N;
        a
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
    /// Up to the first zero; bytes that are not printable ASCII become `?`.
    fn text(&mut self) -> String {
        let field: [u8; TEXT_LEN] = self.take();
        field
            .iter()
            .take_while(|&&b| b != 0)
            .map(|&b| {
                if b.is_ascii_graphic() || b == b' ' {
                    b as char
                } else {
                    '?'
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::device::frame::{encode_frame, Decoder, MAX_PAYLOAD};

    pub(crate) fn one_of_each() -> Vec<Message> {
        vec![
            Message::Hello {
                protocol_version: PROTOCOL_VERSION,
            },
            Message::GetStatus,
            Message::Rotate {
                mode: RotateMode::Absolute,
                angle_rad: 4.712389,
            },
            Message::Rotate {
                mode: RotateMode::Relative,
                angle_rad: -1.5707964,
            },
            Message::StartSampling { rate_hz: 1000 },
            Message::StopSampling,
            Message::Identity(Identity {
                cmd_seq: 65535,
                protocol_version: 1,
                boot_count: 17,
                max_rate_hz: 2000,
                serial: "VRG-42 s/n 0017".into(),
                firmware: "emu 0.1.0".into(),
                calibration_id: "CAL-2024-0117".into(),
            }),
            Message::Status(Status {
                cmd_seq: 9,
                probe_time_us: u64::MAX - 1,
                boot_count: 3,
                frame_rad: -4.712389,
                target_rad: 0.0,
                motor: MotorState::Moving,
                sampling_hz: 100,
                temp_c: 31.25,
                depth_m: f32::NAN,
                errors: error_bits::MOTOR_FAULT | error_bits::SENSOR_FAULT,
                rx_bad_frames: 12,
            }),
            Message::Ack {
                cmd_seq: 4,
                cmd_kind: kind::STOP_SAMPLING,
                value: 123_456,
            },
            Message::Nack {
                cmd_seq: 5,
                cmd_kind: kind::START_SAMPLING,
                code: NackCode::RateExceedsLink as u8,
            },
            Message::RotateDone {
                cmd_seq: 6,
                probe_time_us: 12_345_678,
                frame_rad: 1.5716,
                outcome: RotateOutcome::Fault,
            },
            Message::Sample(ProbeSample {
                index: u32::MAX,
                probe_time_us: 3_600_000_000,
                gyro_rps: 3.6e-5,
                accel_mps2: [0.0012, -9.806, 0.5],
                frame_rad: 3.25,
                temp_c: -12.5,
                depth_m: 2499.75,
                flags: sample_flags::MOVING,
            }),
            Message::Event(Event {
                probe_time_us: 0,
                code: EventCode::Boot as u16,
                detail: 4,
            }),
        ]
    }

    /// Equality that takes NaN as equal to NaN (the depth of a probe without one).
    fn same(a: &Message, b: &Message) -> bool {
        format!("{a:?}") == format!("{b:?}")
    }

    #[test]
    fn every_message_round_trips_through_a_frame() {
        let all = one_of_each();
        let mut kinds: Vec<u8> = all.iter().map(Message::kind).collect();
        kinds.dedup();
        assert_eq!(kinds.len(), 12, "one of each kind");
        let mut wire = Vec::new();
        for (i, m) in all.iter().enumerate() {
            let mut p = Vec::new();
            m.encode_payload(&mut p);
            assert_eq!(Some(p.len()), payload_len(m.kind()), "{m:?}");
            assert!(p.len() <= MAX_PAYLOAD);
            encode_frame(m.kind(), i as u16, &p, &mut wire);
        }
        let mut back = Vec::new();
        Decoder::new().push(&wire, |f| {
            back.push((f.seq, Message::decode(f.kind, f.payload).unwrap()))
        });
        assert_eq!(back.len(), all.len());
        for (i, (seq, m)) in back.iter().enumerate() {
            assert_eq!(*seq as usize, i);
            assert!(same(m, &all[i]), "{m:?} != {:?}", all[i]);
        }
    }

    #[test]
    fn wrong_lengths_kinds_and_values_are_errors() {
        assert_eq!(Message::decode(0x42, &[]), Err(MessageError::UnknownKind(0x42)));
        assert_eq!(
            Message::decode(kind::ACK, &[0; 6]),
            Err(MessageError::BadLength {
                kind: kind::ACK,
                got: 6,
                want: 7
            })
        );
        let e = Message::decode(kind::ROTATE, &[7, 0, 0, 0, 0]).unwrap_err();
        assert!(e.to_string().contains("mode"), "{e}");
        let mut p = Vec::new();
        Message::RotateDone {
            cmd_seq: 1,
            probe_time_us: 2,
            frame_rad: 0.0,
            outcome: RotateOutcome::Reached,
        }
        .encode_payload(&mut p);
        *p.last_mut().unwrap() = 9;
        assert!(Message::decode(kind::ROTATE_DONE, &p).is_err());
    }

    #[test]
    fn texts_are_cut_padded_and_ascii() {
        let id = |s: &str| {
            let m = Message::Identity(Identity {
                cmd_seq: 0,
                protocol_version: 1,
                boot_count: 0,
                max_rate_hz: 0,
                serial: s.into(),
                firmware: String::new(),
                calibration_id: String::new(),
            });
            let mut p = Vec::new();
            m.encode_payload(&mut p);
            match Message::decode(kind::IDENTITY, &p).unwrap() {
                Message::Identity(i) => (i.serial, i.firmware),
                _ => unreachable!(),
            }
        };
        assert_eq!(
            id("a serial number far too long"),
            ("a serial number ".into(), String::new())
        );
        assert_eq!(id("s/n 5 µ"), ("s/n 5 ?".into(), String::new()));
    }

    #[test]
    fn every_reply_names_its_command() {
        for m in one_of_each() {
            let is_reply = matches!(
                m.kind(),
                kind::IDENTITY | kind::STATUS | kind::ACK | kind::NACK | kind::ROTATE_DONE
            );
            assert_eq!(m.reply_to().is_some(), is_reply, "{m:?}");
        }
        assert_eq!(NackCode::from_u8(5), Some(NackCode::RateExceedsLink));
        assert!(NackCode::describe(200).contains("200"));
    }
}
