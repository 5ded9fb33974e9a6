//! The fuzz harnesses (docs/FUZZING.md): one function per parser, shared by the libFuzzer
//! targets under `fuzz/` and the byte-level proptest smoke of `tests/fuzz_smoke.rs`, so the
//! two cannot drift apart.
//!
//! Each harness feeds arbitrary bytes to a reader exactly as the commands do and then checks
//! what the reader promises in its documentation, not only that it did not panic:
//!
//! - every error names the input file, a line that exists (at most one past the last) and a
//!   1-based column no further right than the longest line allows, and its message is
//!   short whatever the input (a bounded excerpt, never the input itself);
//! - every accepted value is finite, in SI, within the range its doc comment gives;
//! - feeding the same bytes in small reads (a slow pipe, a serial port) gives the same
//!   answer as one buffer, and so does the input behind a byte-order mark through its
//!   opener; for the raw log the lenient mode (`skip_bad_rows`) agrees with the strict one
//!   up to the first bad row;
//! - an accepted header names no column twice, accepted metadata no key twice, and the
//!   positions of an accepted station have increasing times;
//! - the frame decoder's counters add up to the pieces of the stream, every frame it yields
//!   carries a CRC that checks, and every message decoded from one re-encodes to itself.
//!
//! A broken promise is a panic (`assert!`): that is how a fuzzer learns of it. Nothing
//! here is used by the commands; the module is public only for the fuzz crate and the
//! tests.

use crate::core::budget::expr::{Expr, Operand, N_SLOTS};
use crate::core::budget::ipm;
use crate::core::earth::Site;
use crate::core::sample::{Sample, StationPositions, StationProblem};
use crate::core::trajectory::SurveyStation;
use crate::device::frame::{encode_frame, Decoder, DecoderStats, CRC16, MAX_PAYLOAD};
use crate::device::message::{payload_len, Message};
use crate::error::DataError;
use crate::io::calibration::parse_calibration;
use crate::io::error_model::compile_text;
use crate::io::log_reader::{LogFormat, LogHeader, LogReader, ReadOptions};
use crate::io::positions::read_positions;
use crate::io::sensor_file::SensorFile;
use crate::io::stations_file::read_stations;
use std::f64::consts::{PI, TAU};
use std::io::{BufRead, BufReader, Read};

/// The file name the harnesses give every input (errors must carry it).
pub const FILE: &str = "fuzz-input";

/// The shape of the input that error locations are checked against.
struct Shape {
    /// Lines as an editor counts them: line feeds, plus an unterminated last line.
    lines: u64,
    /// Bytes of the longest line.
    longest: usize,
}

impl Shape {
    fn of(data: &[u8]) -> Shape {
        let mut lines = 0u64;
        let mut longest = 0usize;
        let mut rest = data;
        while !rest.is_empty() {
            let n = memchr::memchr(b'\n', rest).map_or(rest.len(), |i| i + 1);
            longest = longest.max(n);
            lines += 1;
            rest = &rest[n..];
        }
        Shape { lines, longest }
    }
}

/// An error must name the input, a line of it (or the one after the last, where a
/// missing line was expected) and a 1-based column within the longest line.
fn check_error(e: &DataError, shape: &Shape) {
    let at = e.location();
    assert_eq!(at.file, FILE, "error does not name the input: {e}");
    if let Some(line) = at.line {
        assert!(
            (1..=shape.lines + 1).contains(&line),
            "error names line {line} of an input of {} lines: {e}",
            shape.lines
        );
    }
    if let Some((column, _)) = &at.column {
        assert!(
            (1..=shape.longest + 1).contains(column),
            "error names column {column}, the longest line has {} bytes: {e}",
            shape.longest
        );
    }
    // The message itself must render (it goes to the terminal), and stay short.
    let text = e.to_string();
    assert!(
        text.chars().count() <= MAX_ERROR_CHARS,
        "an error of {} characters: {}...",
        text.chars().count(),
        crate::error::excerpt(&text, 200)
    );
}

/// The longest error text: the location (the file, numbers, a column name's escaped
/// excerpt), a message and a value's escaped excerpt (`crate::error`'s bounds).
const MAX_ERROR_CHARS: usize = 200 + crate::error::MESSAGE_CHARS + 2 * 10 * (crate::error::VALUE_CHARS + 3);

/// No metadata key twice (free comments, kept as `note`, may repeat).
fn check_metadata(m: &crate::io::meta::Metadata) {
    let keys: Vec<&str> = m
        .entries
        .iter()
        .map(|(k, _)| k.as_str())
        .filter(|k| *k != crate::io::meta::NOTE)
        .collect();
    assert_eq!(
        crate::io::text::first_duplicate(&keys),
        None,
        "a metadata key twice: {keys:?}"
    );
}

/// The same bytes as a reader that hands out a few bytes at a time (sizes taken from the
/// data), like a pipe or a serial port: buffer boundaries fall everywhere.
struct Trickle<'a> {
    data: &'a [u8],
    at: usize,
    step: usize,
}

impl Read for Trickle<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let size = 1 + self
            .data
            .get(self.step % self.data.len().max(1))
            .map_or(0, |b| *b as usize % 13);
        self.step += 1;
        let n = size.min(buf.len()).min(self.data.len() - self.at);
        buf[..n].copy_from_slice(&self.data[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

fn trickle(data: &[u8]) -> BufReader<Trickle<'_>> {
    BufReader::with_capacity(7, Trickle { data, at: 0, step: 0 })
}

/// Reads `data` from one buffer and through small reads, which must give the same result,
/// and checks the error's location; the accepted value, if any.
fn read_both_ways<T: std::fmt::Debug>(
    data: &[u8],
    read: impl Fn(&mut dyn BufRead) -> Result<T, DataError>,
) -> Option<T> {
    let whole = read(&mut &data[..]);
    let slow = read(&mut trickle(data));
    assert_eq!(
        format!("{whole:?}"),
        format!("{slow:?}"),
        "reading in small pieces changed the result"
    );
    // Behind a byte-order mark, through the opener's skip: the same.
    let marked = [&crate::io::text::BOM[..], data].concat();
    let mut r = &marked[..];
    crate::io::text::skip_bom(&mut r).unwrap();
    assert_eq!(
        format!("{whole:?}"),
        format!("{:?}", read(&mut r)),
        "a byte-order mark changed the result"
    );
    match whole {
        Ok(v) => Some(v),
        Err(e) => {
            check_error(&e, &Shape::of(data));
            None
        }
    }
}

fn all_finite(xs: &[f64]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

/// What one pass of a raw-log reader produced.
#[derive(Debug, PartialEq)]
struct LogOutcome {
    header: Option<LogHeader>,
    samples: Vec<Sample>,
    marks: Vec<String>,
    extras: Vec<Vec<String>>,
    error: Option<String>,
    rows_skipped: u64,
    skipped: Vec<String>,
}

fn read_log<R: BufRead>(reader: R, format: LogFormat, opts: ReadOptions, shape: &Shape) -> LogOutcome {
    let mut out = LogOutcome {
        header: None,
        samples: Vec::new(),
        marks: Vec::new(),
        extras: Vec::new(),
        error: None,
        rows_skipped: 0,
        skipped: Vec::new(),
    };
    let mut r = match LogReader::new(reader, FILE, format, opts) {
        Ok(r) => r,
        Err(e) => {
            check_error(&e, shape);
            out.error = Some(e.to_string());
            return out;
        }
    };
    let h = r.header().clone();
    assert!(!h.columns.is_empty(), "a header without columns");
    assert_eq!(
        crate::io::text::first_duplicate(&h.columns),
        None,
        "a column twice: {:?}",
        h.columns
    );
    check_metadata(&h.metadata);
    assert!(
        (1..=shape.lines).contains(&h.header_line),
        "header line {} of {}",
        h.header_line,
        shape.lines
    );
    let mut last_t = f64::NEG_INFINITY;
    loop {
        match r.next_sample() {
            Ok(Some(s)) => {
                let optional = [s.depth_m, s.frame_rad, s.temp_c];
                assert!(
                    all_finite(&[s.t_s, s.gyro_rps, s.accel_mps2.x, s.accel_mps2.y, s.accel_mps2.z])
                        && all_finite(&optional.iter().flatten().copied().collect::<Vec<_>>()),
                    "an accepted sample is not finite: {s:?}"
                );
                assert!(s.t_s > last_t, "time does not increase: {} after {last_t}", s.t_s);
                last_t = s.t_s;
                assert!(s.depth_m.is_none() || h.has_depth, "a depth without a depth column");
                assert!(s.frame_rad.is_none() || h.has_frame, "a frame angle without its column");
                assert!(s.temp_c.is_none() || h.has_temp, "a temperature without its column");
                assert!(r.mark().is_empty() || h.has_mark, "a mark without a mark column");
                assert_eq!(r.extra_values().len(), h.extra_columns.len());
                out.samples.push(s);
                out.marks.push(r.mark().to_string());
                out.extras.push(r.extra_values().to_vec());
                assert_eq!(r.rows_read(), out.samples.len() as u64);
            }
            Ok(None) => break,
            Err(e) => {
                check_error(&e, shape);
                out.error = Some(e.to_string());
                break;
            }
        }
    }
    assert!(
        r.rows_skipped() == 0 || opts.skip_bad_rows,
        "rows skipped in strict mode"
    );
    assert_eq!(r.skipped().len() as u64, r.rows_skipped().min(10));
    r.skipped().iter().for_each(|e| check_error(e, shape));
    // Reading past the end (or past an error) stays there and does not panic.
    let _ = r.next_sample();
    out.rows_skipped = r.rows_skipped();
    out.skipped = r.skipped().iter().map(|e| e.to_string()).collect();
    out.header = Some(h);
    out
}

/// Raw logs (`io::log_reader`) in the given form: strict from one buffer, strict through
/// small reads (must be identical), and lenient (`skip_bad_rows`, must agree with the
/// strict read up to its first error and stop only where the strict read stops too).
pub fn raw_log(data: &[u8], format: LogFormat) {
    let shape = Shape::of(data);
    let _ = LogFormat::sniff(data);
    let strict = ReadOptions { skip_bad_rows: false };
    let whole = read_log(data, format, strict, &shape);
    let slow = read_log(trickle(data), format, strict, &shape);
    assert_eq!(whole, slow, "reading in small pieces changed the result");
    // Behind a byte-order mark, opened as a survey input: the same.
    let marked = [&crate::io::text::BOM[..], data].concat();
    let input = crate::survey::Input::from_reader(FILE, None, None, std::io::Cursor::new(marked))
        .expect("an in-memory input opens");
    let (reader, _) = input.into_reader();
    assert_eq!(
        whole,
        read_log(reader, format, strict, &shape),
        "a byte-order mark changed the result"
    );
    let lenient = read_log(data, format, ReadOptions { skip_bad_rows: true }, &shape);
    assert_eq!(whole.header, lenient.header, "the header depends on skip_bad_rows");
    assert!(
        lenient.samples.len() >= whole.samples.len() && lenient.samples[..whole.samples.len()] == whole.samples[..],
        "skip_bad_rows changed the rows before the first bad one"
    );
    if whole.error.is_none() {
        assert_eq!(whole, lenient, "a clean log reads differently with skip_bad_rows");
    }
}

/// Raw logs in CSV ([`raw_log`]).
pub fn log_csv(data: &[u8]) {
    raw_log(data, LogFormat::Csv);
}

/// Raw logs in JSON Lines ([`raw_log`]).
pub fn log_jsonl(data: &[u8]) {
    raw_log(data, LogFormat::JsonLines);
}

/// Position summaries (`io::positions::read_positions`).
pub fn positions(data: &[u8]) {
    let Some((meta, stations)) = read_both_ways(data, |r| read_positions(r, FILE)) else {
        return;
    };
    check_metadata(&meta);
    assert!(!stations.is_empty(), "accepted without a station");
    for (i, st) in stations.iter().enumerate() {
        check_station(st);
        assert!(
            stations[..i].iter().all(|s| s.station != st.station),
            "station {} twice",
            st.station
        );
    }
}

fn check_station(st: &StationPositions) {
    assert!(
        st.station >= 1 && st.md_m.is_finite(),
        "station {} at {}",
        st.station,
        st.md_m
    );
    assert!(!st.positions.is_empty(), "station {} without positions", st.station);
    let mut last = 0u8;
    let mut last_t = f64::NEG_INFINITY;
    for p in &st.positions {
        assert!(
            p.position > last && p.position <= 5,
            "position {} after {last}",
            p.position
        );
        last = p.position;
        assert!(p.t_s > last_t, "t_s {} after {last_t} in one station", p.t_s);
        last_t = p.t_s;
        let a = p.accel_mps2;
        assert!(
            all_finite(&[p.t_s, p.gyro_rps, a.x, a.y, a.z]) && p.frame_rad.map_or(true, f64::is_finite),
            "an accepted position is not finite: {p:?}"
        );
        assert!(p.samples.map_or(true, |n| n >= 1), "samples {:?}", p.samples);
        assert!(
            p.duration_s.map_or(true, |d| d.is_finite() && d >= 0.0),
            "duration {:?}",
            p.duration_s
        );
    }
    let missing: Vec<StationProblem> = (1..=5u8)
        .filter(|n| st.positions.iter().all(|p| p.position != *n))
        .map(|position| StationProblem::MissingPosition { position })
        .collect();
    assert_eq!(st.problems, missing, "the problems do not list the missing positions");
}

/// Stations files (`io::stations_file::read_stations`).
pub fn stations(data: &[u8]) {
    let Some(table) = read_both_ways(data, |r| read_stations(r, FILE)) else {
        return;
    };
    assert!(!table.rows.is_empty(), "accepted without a station");
    check_metadata(&table.metadata);
    assert_eq!(
        crate::io::text::first_duplicate(&table.extra_names),
        None,
        "a column twice: {:?}",
        table.extra_names
    );
    let mut last_md = f64::NEG_INFINITY;
    for r in &table.rows {
        assert!(
            r.md_m.is_finite() && r.md_m >= last_md,
            "depth {} after {last_md}",
            r.md_m
        );
        last_md = r.md_m;
        assert!(
            (0.0..=PI).contains(&r.inclination_rad),
            "inclination {}",
            r.inclination_rad
        );
        assert!((0.0..TAU).contains(&r.azimuth_rad), "azimuth {}", r.azimuth_rad);
        assert!(
            r.toolface_rad.map_or(true, f64::is_finite),
            "toolface {:?}",
            r.toolface_rad
        );
        assert_eq!(r.extra.len(), table.extra_names.len());
    }
}

/// Calibration files (`io::calibration::parse_calibration`; the file is read as UTF-8
/// text, so other bytes never reach the parser).
pub fn calibration(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let shape = Shape::of(data);
    let c = match parse_calibration(text, FILE) {
        Ok(c) => c,
        Err(e) => return check_error(&e, &shape),
    };
    let m = c.accel_misalignment;
    assert!(
        c.gyro_bias_rps.is_finite()
            && c.frame_offset_rad.is_finite()
            && c.gyro_misalignment_rad.0.is_finite()
            && c.gyro_misalignment_rad.1.is_finite()
            && all_finite(c.gyro_g_sensitivity_rps_per_mps2.as_slice())
            && all_finite(c.accel_bias_mps2.as_slice())
            && all_finite(m.as_slice()),
        "an accepted calibration is not finite in SI: {c:?}"
    );
    assert!(
        c.gyro_scale > 0.0 && c.gyro_scale.is_finite() && c.accel_scale.iter().all(|s| *s > 0.0 && s.is_finite()),
        "a scale factor that is not a positive number: {c:?}"
    );
    assert!(m.determinant() != 0.0, "a singular misalignment matrix: {m}");
}

/// Sensor specification files (`io::sensor_file::SensorFile::parse`, UTF-8 text).
pub fn sensor_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let shape = Shape::of(data);
    let f = match SensorFile::parse(text, FILE) {
        Ok(f) => f,
        Err(e) => return check_error(&e, &shape),
    };
    let s = f.spec();
    let signed = [s.gyro_bias_rps, s.gyro_drift_rps_per_s];
    let magnitudes = [
        s.gyro_arw_rprs,
        s.gyro_bias_instability_rps,
        s.gyro_g_sensitivity_residual_rps_per_mps2,
        s.accel_bias_mps2,
        s.accel_scale,
        s.accel_noise_mps2_rhz,
        s.frame_position_error_rad,
        s.gyro_misalignment_rad,
        s.accel_misalignment_rad,
    ];
    assert!(
        all_finite(&signed) && all_finite(s.gyro_g_sensitivity_rps_per_mps2.as_slice()) && all_finite(&magnitudes),
        "an accepted sensor file is not finite in SI: {s:?}"
    );
    assert!(
        magnitudes.iter().all(|x| *x >= 0.0),
        "a negative error magnitude: {s:?}"
    );
    let a = f.acquisition();
    assert!(
        a.tau_s > 0.0 && a.sample_rate_hz > 0.0 && a.turn_time_s >= 0.0 && all_finite(&[a.tau_s, a.sample_rate_hz]),
        "an accepted acquisition that is not positive and finite: {a:?}"
    );
}

/// Error-model files (`io::error_model::compile_text`, which compiles every formula with
/// `core::budget::expr`), then the covariance of a short well under an accepted model
/// (any value, no panic). The same text is also compiled as one formula ([`formula`]), so
/// the formula parser is reached directly too, not only through valid JSON.
pub fn error_model(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    formula(text);
    let shape = Shape::of(data);
    let model = match compile_text(text, FILE) {
        Ok(m) => m,
        Err(e) => return check_error(&e, &shape),
    };
    assert_eq!(model.term_names().count(), model.len());
    let well: Vec<SurveyStation> = [
        (0.0, 0.0, 0.0),
        (300.0, 2.0, 40.0),
        (600.0, 30.0, 45.0),
        (900.0, 89.0, 50.0),
    ]
    .iter()
    .map(|&(md_m, i, a): &(f64, f64, f64)| SurveyStation {
        md_m,
        inclination_rad: i.to_radians(),
        azimuth_rad: a.to_radians(),
    })
    .collect();
    let _ = ipm::covariance(&well, &model, &Site::at_latitude(60f64.to_radians()));
}

/// One formula of the model language (`core::budget::expr::Expr::compile`): names resolve
/// to a slot, a constant or nothing by their first letter; a compiled formula evaluates
/// without panicking, a constant one to its constant, and an error points into the formula.
pub fn formula(text: &str) {
    let mut resolve = |name: &str| -> Option<Operand> {
        let c = name.bytes().next().unwrap_or(b'_');
        match c % 4 {
            0 => Some(Operand::Slot(name.len() % N_SLOTS)),
            1 => Some(Operand::Const(name.len() as f64 * 0.25)),
            2 => Some(Operand::Slot(N_SLOTS + name.len())),
            _ => None,
        }
    };
    match Expr::compile(text, &mut resolve) {
        Ok(e) => {
            let slots: [f64; N_SLOTS] = std::array::from_fn(|i| i as f64 * 0.37 - 2.0);
            let v = e.eval(&slots);
            if let Some(c) = e.constant() {
                assert!(
                    v.to_bits() == c.to_bits() || (v.is_nan() && c.is_nan()),
                    "constant {c} evaluates to {v}"
                );
            }
            // Constant folding leaves a formula that reads no slot as one constant.
            assert!(
                (0..N_SLOTS).any(|i| e.reads(i)) || e.constant().is_some(),
                "a formula without variables did not fold to a constant"
            );
        }
        Err(err) => {
            let chars = text.chars().count();
            assert!(
                (1..=chars + 1).contains(&err.position),
                "error at character {} of a {chars}-character formula: {}",
                err.position,
                err.message
            );
        }
    }
}

/// The serial frame decoder (`device::frame::Decoder`) and the message layouts
/// (`device::message`). The first two bytes choose where the stream is cut and the size
/// of the later pushes; the rest is the stream. The input's first byte and the bytes after
/// it are also decoded as a message kind and payload directly (a fuzzer cannot forge CRCs).
pub fn frame_decoder(data: &[u8]) {
    if let Some((&kind, payload)) = data.split_first() {
        message(kind, payload);
    }
    let (cut, step, stream) = match data {
        [a, b, rest @ ..] => (*a as usize * 3 % (rest.len() + 1), 1 + *b as usize, rest),
        _ => (0, 1, data),
    };
    type Owned = (u8, u16, Vec<u8>, u16);
    let mut frames: Vec<Owned> = Vec::new();
    let mut d = Decoder::new();
    let mut take = |f: crate::device::frame::RawFrame<'_>| frames.push((f.kind, f.seq, f.payload.to_vec(), f.crc));
    d.push(&stream[..cut], &mut take);
    for chunk in stream[cut..].chunks(step) {
        d.push(chunk, &mut take);
    }
    let stats = d.stats();
    let mut whole_frames: Vec<Owned> = Vec::new();
    let mut whole = Decoder::new();
    whole.push(stream, |f| {
        whole_frames.push((f.kind, f.seq, f.payload.to_vec(), f.crc))
    });
    assert_eq!(frames, whole_frames, "cutting the stream changed the frames");
    assert_eq!(stats, whole.stats(), "cutting the stream changed the counters");
    check_stats(&stats, stream, frames.len());
    for (kind, seq, payload, crc) in &frames {
        assert!(payload.len() <= MAX_PAYLOAD, "a payload of {} bytes", payload.len());
        let mut body = vec![*kind];
        body.extend_from_slice(&seq.to_le_bytes());
        body.extend_from_slice(payload);
        assert_eq!(CRC16.checksum(&body), *crc, "a frame whose CRC does not check");
        // The frame re-encoded decodes to itself.
        let mut wire = Vec::new();
        encode_frame(*kind, *seq, payload, &mut wire);
        let mut again = Vec::new();
        Decoder::new().push(&wire, |f| again.push((f.kind, f.seq, f.payload.to_vec(), f.crc)));
        assert_eq!(
            again,
            [(*kind, *seq, payload.clone(), *crc)],
            "a frame does not re-encode"
        );
        message(*kind, payload);
    }
}

/// The decoder's counters against the stream itself: every byte counted; every non-empty
/// piece before a delimiter counted once (a frame or one reason); the piece after the last
/// delimiter only once it has grown too long.
fn check_stats(stats: &DecoderStats, stream: &[u8], frames: usize) {
    assert_eq!(stats.bytes, stream.len() as u64, "bytes pushed");
    assert_eq!(stats.frames, frames as u64, "frames counted and frames returned");
    let max_piece = crate::device::cobs::max_encoded_len(crate::device::frame::MAX_BODY);
    let mut pieces: Vec<&[u8]> = stream.split(|b| *b == 0).collect();
    let tail = pieces.pop().unwrap_or(&[]);
    let expected = pieces.iter().filter(|p| !p.is_empty()).count() as u64 + u64::from(tail.len() > max_piece);
    assert_eq!(
        stats.frames + stats.corrupted(),
        expected,
        "frames and drops do not add up to the pieces of the stream: {stats:?}"
    );
}

/// One message payload: a decoded message has the kind and length it was read from, and
/// re-encodes to the same bytes (texts: the bytes up to the first zero, printable ASCII;
/// the decoder keeps nothing else).
fn message(kind: u8, payload: &[u8]) {
    let Ok(m) = Message::decode(kind, payload) else { return };
    assert_eq!(m.kind(), kind, "decoded as another kind: {m:?}");
    let mut out = Vec::new();
    m.encode_payload(&mut out);
    assert_eq!(
        Some(out.len()),
        payload_len(kind),
        "re-encoded to another length: {m:?}"
    );
    if !matches!(m, Message::Identity(_)) {
        assert_eq!(out, payload, "re-encoded to other bytes: {m:?}");
    }
    let mut again = Vec::new();
    let m2 = Message::decode(kind, &out);
    assert!(m2.is_ok(), "a re-encoded message does not decode: {m:?}");
    if let Ok(m2) = m2 {
        m2.encode_payload(&mut again);
    }
    assert_eq!(again, out, "re-encoding is not stable: {m:?}");
}

/// The column names the `column` harness asks for, chosen by the input's first byte.
const COLUMN_NAMES: [&str; 4] = ["gyro_dph", "rate", "ax_g", "x"];

/// A column of a CSV or JSON Lines log (`io::column`, what `allan` reads). The first byte
/// chooses the form (bit 0) and the column asked for (bits 1-2); the rest is the file. The
/// block reader must agree with its line-at-a-time reference, small reads and a byte-order
/// mark change nothing, and an accepted column has one value a row, each finite or NaN (a
/// gap), and a `t_s` (when there is one) finite and strictly increasing.
pub fn column(data: &[u8]) {
    use crate::io::column::{read_column, read_column_jsonl, read_column_lines};
    let Some((&choice, file)) = data.split_first() else {
        return;
    };
    let name = COLUMN_NAMES[usize::from(choice >> 1) % COLUMN_NAMES.len()];
    let jsonl = choice & 1 == 1;
    let read = |r: &mut dyn BufRead| {
        if jsonl {
            read_column_jsonl(r, FILE, name)
        } else {
            read_column(r, FILE, name)
        }
    };
    let got = read_both_ways(file, read);
    if !jsonl {
        let reference = read_column_lines(&mut &file[..], FILE, name);
        assert_eq!(
            format!("{:?}", got.as_ref().ok_or(())),
            format!("{:?}", reference.as_ref().map_err(|_| ())),
            "the block reader and the line reader disagree"
        );
    }
    let Some(c) = got else {
        return;
    };
    assert_eq!(c.name, name);
    check_metadata(&c.metadata);
    assert!(
        c.values.iter().all(|x| x.is_finite() || x.is_nan()),
        "an infinite value accepted"
    );
    if let Some(t) = &c.t_s {
        assert_eq!(t.len(), c.values.len(), "one t_s a row");
        assert!(all_finite(t), "t_s not finite");
        assert!(t.windows(2).all(|w| w[0] < w[1]), "t_s not strictly increasing");
    }
}

/// The one number parser under every numeric flag and every cell (`io::number`), and its
/// writers. The input is the text. [`crate::io::number::parse_bytes`] must give exactly
/// what `str::parse::<f64>` gives after trimming ASCII blanks (bit for bit: its fast path
/// is claimed exact), the finite rule must follow from it, and an accepted finite value
/// must survive every writer: the shortest text and the short form of error messages read
/// back to it; `write_fixed` writes what `format!("{x:.N}")` writes (without a negative
/// zero), and `round_fixed` and `round_half_away_fixed` are what their written texts read
/// back to.
pub fn number(data: &[u8]) {
    use crate::io::number::{
        fixed, parse_bytes, parse_f64, parse_finite_bytes, plain, round_fixed, round_half_away_fixed, scan_decimal,
        write_fixed_half_away,
    };
    let same = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(x), Some(y)) => x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
        (None, None) => true,
        _ => false,
    };
    let std_parse = |raw: &[u8]| {
        std::str::from_utf8(raw.trim_ascii())
            .ok()
            .and_then(|t| t.parse::<f64>().ok())
    };
    let got = parse_bytes(data);
    assert!(
        same(got, std_parse(data)),
        "parse_bytes {got:?} differs from str::parse"
    );
    match (parse_finite_bytes(data), got) {
        (Ok(x), Some(y)) => assert!(x.to_bits() == y.to_bits() && x.is_finite()),
        (Err(crate::io::number::NumberError::NotFinite), Some(y)) => assert!(!y.is_finite()),
        (Err(crate::io::number::NumberError::NotANumber), None) => {}
        (r, g) => panic!("parse_finite_bytes {r:?} against parse_bytes {g:?}"),
    }
    if let Some((x, end)) = scan_decimal(data, 0) {
        assert!(end <= data.len() && x.is_finite());
        assert!(same(Some(x), std_parse(&data[..end])), "scan_decimal {x} is not exact");
    }
    let Some(x) = got.filter(|x| x.is_finite()) else {
        return;
    };
    let back = |t: &str| parse_f64(t).unwrap_or_else(|| panic!("`{t}` written for {x:e} does not read back"));
    assert!(back(&plain(x)) == x, "plain({x:e}) does not read back");
    let short = crate::error::Short(x).to_string();
    assert!(
        short.len() <= 24,
        "a short number of {} characters: {short}",
        short.len()
    );
    assert!(
        back(&short).to_bits() == x.to_bits(),
        "Short({x:e}) = {short} does not read back"
    );
    for d in 0..=9 {
        let written = fixed(x, d);
        let mut wanted = format!("{x:.d$}");
        if wanted.starts_with('-') && wanted[1..].bytes().all(|b| b == b'0' || b == b'.') {
            wanted.remove(0);
        }
        assert_eq!(written, wanted, "fixed({x:e}, {d})");
        assert!(round_fixed(x, d) == back(&written), "round_fixed({x:e}, {d})");
        let mut half = Vec::new();
        write_fixed_half_away(&mut half, x, d);
        let half = String::from_utf8(half).expect("ASCII");
        assert!(
            !half.starts_with("-0") || half[1..].bytes().any(|b| (b'1'..=b'9').contains(&b)),
            "{half}"
        );
        assert!(
            round_half_away_fixed(x, d) == back(&half),
            "round_half_away_fixed({x:e}, {d}) against {half}"
        );
    }
}

/// The byte-level fuzz targets by name, for the smoke test and `fuzz/run.sh`'s listing.
pub const TARGETS: [&str; 10] = [
    "log_csv",
    "log_jsonl",
    "positions",
    "stations",
    "calibration",
    "sensor_file",
    "error_model",
    "frame_decoder",
    "column",
    "number",
];

/// Runs the harness of target `name` on `data` (false for an unknown name).
pub fn run(name: &str, data: &[u8]) -> bool {
    match name {
        "log_csv" => log_csv(data),
        "log_jsonl" => log_jsonl(data),
        "positions" => positions(data),
        "stations" => stations(data),
        "calibration" => calibration(data),
        "sensor_file" => sensor_file(data),
        "error_model" => error_model(data),
        "frame_decoder" => frame_decoder(data),
        "column" => column(data),
        "number" => number(data),
        _ => return false,
    }
    true
}
