//! The raw log a live acquisition writes (docs/FORMATS.md section 1, CSV): written as samples
//! arrive, so that whatever happens to the link or the host the file holds every sample
//! received and still parses.
//!
//! - Rows go through [`LogWriter`] (the same writer as the simulator's) into a buffer that
//!   reaches the file at least once a second ([`DeviceLog::maybe_flush`]) and is synced to
//!   the disk at every frame-position change and at the end ([`DeviceLog::sync`]).
//! - The link counters (`corrupted_frames`, `samples_lost`) are metadata lines of fixed
//!   width, rewritten in place at every flush: the header always holds the count up to the
//!   last flush, and the final count after the end (even of a session that lost its link).
//! - Session events are comment lines after the header (`# device: NAME key=value ...`),
//!   which every reader skips; [`DeviceLog::resume`] reads them back to continue a station
//!   or a stream in the same file.
//!
//! A device log is never written atomically (a half-finished acquisition must be on disk),
//! and an existing file is only ever appended to, with `--resume`.

use super::error::{Error, Result};
use crate::core::sample::Sample;
use crate::error::{DataError, Location};
use crate::io::log_writer::{LogColumns, LogFormat, LogWriter};
use crate::io::meta::{read_metadata, Metadata};
use std::cell::RefCell;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Seek, SeekFrom, Write};
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::{Duration, Instant};

/// The counters kept in the header, in place.
pub const COUNTERS: [&str; 2] = ["corrupted_frames", "samples_lost"];

/// Width of a counter's value in the header: room for any u64 count.
const COUNTER_WIDTH: usize = 20;

/// The longest a received sample waits in memory before it is written to the file.
pub const FLUSH_EVERY: Duration = Duration::from_secs(1);

/// Where the bytes of the log go: a buffer in front of the file.
struct Sink {
    file: File,
    buf: Vec<u8>,
    /// While set, writes are swallowed (the header of a resumed log is already there).
    discard: bool,
    /// The first bytes written, kept to find the counters in the header.
    head: Option<Vec<u8>>,
}

#[derive(Clone)]
struct SinkHandle(Rc<RefCell<Sink>>);

impl Write for SinkHandle {
    fn write(&mut self, data: &[u8]) -> std::io::Result<usize> {
        let mut s = self.0.borrow_mut();
        if !s.discard {
            if let Some(h) = s.head.as_mut() {
                h.extend_from_slice(data);
            }
            s.buf.extend_from_slice(data);
        }
        Ok(data.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        let mut s = self.0.borrow_mut();
        let Sink { file, buf, .. } = &mut *s;
        file.write_all(buf)?;
        buf.clear();
        Ok(())
    }
}

/// What a log's comment lines say about earlier sessions.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ResumeState {
    /// The last session's probe boot count and time offset (log time = probe time + offset).
    pub boot_count: Option<u32>,
    pub time_offset_s: f64,
    /// Sessions so far.
    pub sessions: u32,
    /// Frame positions (1..=5) completed in the station in progress (empty when none is,
    /// or the last one ended).
    pub positions_done: Vec<u8>,
    /// A station was begun and not finished.
    pub station_open: bool,
    /// Stations finished.
    pub stations_done: u32,
    /// Time of the last row, s.
    pub last_t_s: Option<f64>,
}

/// A device log open for appending.
pub struct DeviceLog {
    path: PathBuf,
    sink: Rc<RefCell<Sink>>,
    writer: LogWriter<SinkHandle>,
    metadata: Metadata,
    columns: LogColumns,
    /// (byte offset of the value, value) of each of [`COUNTERS`].
    counters: Vec<(u64, u64)>,
    last_flush: Instant,
    last_t_s: Option<f64>,
    rows: u64,
}

impl DeviceLog {
    /// Creates a new log at `path` (refused if anything is there: a log is never replaced).
    /// The counters are added to `meta` at 0.
    pub fn create(path: &Path, mut meta: Metadata, columns: LogColumns) -> Result<DeviceLog> {
        if LogFormat::from_path(path) == Some(LogFormat::JsonLines) {
            return Err(Error::NotCsv {
                file: path.display().to_string(),
            });
        }
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|source| {
                let file = path.display().to_string();
                if path.exists() {
                    Error::Exists { file, source }
                } else {
                    Error::io("cannot create", file, source)
                }
            })?;
        for c in COUNTERS {
            meta.set(c, format!("{:<COUNTER_WIDTH$}", 0));
        }
        let mut log = DeviceLog::assemble(path, file, meta, columns, None, None)?;
        log.sync()?;
        Ok(log)
    }

    /// Opens an existing device log to append to it: its header, counters and the events
    /// of its earlier sessions. A last line cut short (the host died while writing it) is
    /// removed.
    pub fn resume(path: &Path) -> Result<(DeviceLog, ResumeState)> {
        let name = path.display().to_string();
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|source| Error::Resume {
                file: name.clone(),
                source,
            })?;
        // Separate opens (not clones: those share one file position) for the two passes.
        let reopen = || File::open(path).map_err(|e| Error::io("cannot read", &name, e));
        let mut r = BufReader::new(reopen()?);
        let (meta, meta_lines) = read_metadata(&mut r, &name)?;
        let mut offset = 0u64;
        let mut line = Vec::new();
        let mut counters = vec![None; COUNTERS.len()];
        // The metadata lines again, for the counters' offsets.
        let mut head = BufReader::new(reopen()?);
        for _ in 0..meta_lines {
            line.clear();
            head.read_until(b'\n', &mut line).map_err(Error::Read)?;
            for (i, c) in COUNTERS.iter().enumerate() {
                if let Some(at) = counter_offset(&line, c) {
                    let value = String::from_utf8_lossy(&line[at as usize..]).trim().parse::<u64>();
                    counters[i] = Some((offset + at, value.unwrap_or(0)));
                }
            }
            offset += line.len() as u64;
        }
        let counters: Vec<(u64, u64)> = counters
            .into_iter()
            .zip(COUNTERS)
            .map(|(c, n)| {
                c.ok_or_else(|| {
                    DataError::format(
                        Location::file(&name),
                        format!("no `{n}` line in its header: not a device log"),
                    )
                })
            })
            .collect::<std::result::Result<_, _>>()?;
        line.clear();
        let mut line_no = meta_lines + 1;
        crate::io::text::read_line(&mut r, &mut line, &name, line_no)?;
        let header = String::from_utf8_lossy(&line).trim().to_string();
        let columns = columns_of(&header).ok_or_else(|| {
            DataError::format(
                Location::file(&name),
                format!(
                    "header `{}` is not one a device log has (t_s, depth_m, frame_deg, gyro_dph, ax_g, ay_g, \
                     az_g, temp_c)",
                    crate::error::excerpt(&header, crate::error::LIST_CHARS)
                ),
            )
        })?;
        let mut good_end = offset + line.len() as u64;
        let mut state = ResumeState::default();
        let mut last_t_s = None;
        loop {
            line.clear();
            line_no += 1;
            let n = crate::io::text::read_line(&mut r, &mut line, &name, line_no)?;
            if n == 0 || line.last() != Some(&b'\n') {
                break;
            }
            good_end += n as u64;
            let text = String::from_utf8_lossy(&line);
            let text = text.trim();
            if let Some(ev) = text.strip_prefix("# device:") {
                state.apply(ev);
            } else if !text.starts_with('#') && !text.is_empty() {
                last_t_s = text
                    .split(',')
                    .next()
                    .and_then(|t| crate::io::number::parse_f64(t.trim()))
                    .or(last_t_s);
            }
        }
        state.last_t_s = last_t_s;
        file.set_len(good_end)
            .map_err(|e| Error::io("cannot cut the unfinished last line of", &name, e))?;
        let mut file = file;
        file.seek(SeekFrom::End(0)).map_err(Error::Read)?;
        let log = DeviceLog::assemble(path, file, meta, columns, Some(counters), last_t_s)?;
        Ok((log, state))
    }

    /// The log on `file` (positioned at its end): a new one, whose header the writer
    /// writes and where the counters are then found (`counters` None), or a resumed one,
    /// whose header is already there (the writer's goes nowhere) with its counters.
    fn assemble(
        path: &Path,
        file: File,
        meta: Metadata,
        columns: LogColumns,
        counters: Option<Vec<(u64, u64)>>,
        last_t_s: Option<f64>,
    ) -> Result<DeviceLog> {
        let resumed = counters.is_some();
        let sink = Rc::new(RefCell::new(Sink {
            file,
            buf: Vec::with_capacity(1 << 16),
            discard: resumed,
            head: (!resumed).then(Vec::new),
        }));
        let writer = LogWriter::new(SinkHandle(sink.clone()), &meta, columns, LogFormat::Csv)
            .map_err(|e| Error::io("cannot write", path.display(), e))?;
        let head = {
            let mut s = sink.borrow_mut();
            s.discard = false;
            s.head.take().unwrap_or_default()
        };
        let counters = match counters {
            Some(c) => c,
            None => COUNTERS
                .iter()
                .map(|c| Ok((counter_offset(&head, c).ok_or(Error::NoCounter(c))?, 0)))
                .collect::<Result<Vec<_>>>()?,
        };
        Ok(DeviceLog {
            path: path.to_path_buf(),
            sink,
            writer,
            metadata: meta,
            columns,
            counters,
            last_flush: Instant::now(),
            last_t_s,
            rows: 0,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn metadata(&self) -> &Metadata {
        &self.metadata
    }

    pub fn columns(&self) -> LogColumns {
        self.columns
    }

    /// Time of the last row written (or found when resuming), s.
    pub fn last_t_s(&self) -> Option<f64> {
        self.last_t_s
    }

    /// Rows written in this session.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Appends one sample. A sample whose time does not come after the last row's is not
    /// written (false): a log's time only increases.
    pub fn write(&mut self, s: &Sample) -> Result<bool> {
        // The CSV keeps 4 decimals of t_s: compare what is written.
        let written_t = (s.t_s * 1e4).round() / 1e4;
        if self.last_t_s.is_some_and(|last| written_t <= last) {
            return Ok(false);
        }
        self.writer
            .write(s)
            .map_err(|e| Error::io("cannot write", self.path.display(), e))?;
        self.last_t_s = Some(written_t);
        self.rows += 1;
        self.maybe_flush()?;
        Ok(true)
    }

    /// Adds to a counter of [`COUNTERS`] (written at the next flush).
    pub fn add(&mut self, counter: &str, n: u64) {
        if let Some(i) = COUNTERS.iter().position(|c| *c == counter) {
            self.counters[i].1 += n;
        }
    }

    /// Sets a counter of [`COUNTERS`].
    pub fn set(&mut self, counter: &str, n: u64) {
        if let Some(i) = COUNTERS.iter().position(|c| *c == counter) {
            self.counters[i].1 = n;
        }
    }

    pub fn counter(&self, counter: &str) -> u64 {
        COUNTERS
            .iter()
            .position(|c| *c == counter)
            .map_or(0, |i| self.counters[i].1)
    }

    /// Writes a session event: `# device: NAME k=v ...` (values must not hold spaces).
    pub fn event(&mut self, name: &str, fields: &[(&str, String)]) -> Result<()> {
        let mut line = format!("# device: {name}");
        for (k, v) in fields {
            line.push_str(&format!(" {k}={}", v.replace(char::is_whitespace, "_")));
        }
        line.push('\n');
        self.sink.borrow_mut().buf.extend_from_slice(line.as_bytes());
        Ok(())
    }

    /// Writes the buffer to the file (and the counters in place) if the last time was a
    /// second ago or more.
    pub fn maybe_flush(&mut self) -> Result<()> {
        if self.last_flush.elapsed() >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes the buffer and the counters to the file (not synced).
    pub fn flush(&mut self) -> Result<()> {
        let name = self.path.display().to_string();
        self.writer.flush().map_err(|e| Error::io("cannot write", &name, e))?;
        let s = self.sink.borrow();
        for &(at, value) in &self.counters {
            let text = format!("{value:<COUNTER_WIDTH$}");
            s.file
                .write_all_at(text.as_bytes(), at)
                .map_err(|e| Error::io("cannot update the counters of", &name, e))?;
        }
        drop(s);
        self.last_flush = Instant::now();
        Ok(())
    }

    /// Flushes and syncs the file to the disk.
    pub fn sync(&mut self) -> Result<()> {
        self.flush()?;
        self.sink
            .borrow()
            .file
            .sync_data()
            .map_err(|e| Error::io("cannot sync", self.path.display(), e))
    }
}

impl ResumeState {
    /// Takes one event line (after `# device:`) into account.
    fn apply(&mut self, event: &str) {
        let mut words = event.split_whitespace();
        let Some(name) = words.next() else { return };
        let field = |key: &str| {
            event
                .split_whitespace()
                .skip(1)
                .find_map(|w| w.strip_prefix(key).and_then(|v| v.strip_prefix('=')))
                .map(str::to_string)
        };
        match name {
            "session" => {
                self.sessions += 1;
                self.boot_count = field("boot").and_then(|v| v.parse().ok());
                self.time_offset_s = field("time_offset_s")
                    .and_then(|v| crate::io::number::parse_f64(&v))
                    .unwrap_or(0.0);
            }
            "reboot" => {
                self.boot_count = field("boot").and_then(|v| v.parse().ok());
                self.time_offset_s = field("time_offset_s")
                    .and_then(|v| crate::io::number::parse_f64(&v))
                    .unwrap_or(0.0);
            }
            "station_start" => {
                self.station_open = true;
                self.positions_done.clear();
            }
            "position_done" => {
                if let Some(p) = field("position").and_then(|v| v.parse().ok()) {
                    self.positions_done.push(p);
                }
            }
            "station_done" => {
                self.station_open = false;
                self.positions_done.clear();
                self.stations_done += 1;
            }
            _ => {}
        }
    }
}

/// The offset of `key`'s value in a `# key = value` line that starts `text` or follows a
/// line feed in it.
fn counter_offset(text: &[u8], key: &str) -> Option<u64> {
    let prefix = format!("# {key} = ");
    let p = prefix.as_bytes();
    let mut start = 0;
    while start < text.len() {
        let end = memchr::memchr(b'\n', &text[start..]).map_or(text.len(), |i| start + i);
        if text[start..end].starts_with(p) {
            return Some((start + p.len()) as u64);
        }
        start = end + 1;
    }
    None
}

/// The optional columns of a device log's header (exactly as [`LogColumns::names`] writes it).
fn columns_of(header: &str) -> Option<LogColumns> {
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    (0..8u8)
        .map(|b| LogColumns {
            depth: b & 1 != 0,
            frame: b & 2 != 0,
            temp: b & 4 != 0,
        })
        .find(|c| c.names() == names)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::log_reader::{open_log, ReadOptions};
    use nalgebra::Vector3;

    fn sample(t_s: f64) -> Sample {
        Sample {
            t_s,
            depth_m: Some(100.0),
            frame_rad: Some(0.0),
            gyro_rps: 1e-5,
            accel_mps2: Vector3::new(0.1, 0.2, 9.8),
            temp_c: Some(20.0),
        }
    }

    fn meta() -> Metadata {
        let mut m = Metadata {
            kind: Some("gyrosurvey-log 1".into()),
            ..Default::default()
        };
        m.set("latitude_deg", "60");
        m
    }

    fn read_all(path: &Path) -> (Metadata, Vec<f64>) {
        let mut r = open_log(path, ReadOptions::default()).unwrap();
        let meta = r.header().metadata.clone();
        let mut t = Vec::new();
        while let Some(s) = r.next_sample().unwrap() {
            t.push(s.t_s);
        }
        (meta, t)
    }

    #[test]
    fn counters_are_rewritten_in_place_and_the_log_reads() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        let mut log = DeviceLog::create(&p, meta(), LogColumns::all()).unwrap();
        for i in 0..10 {
            assert!(log.write(&sample(i as f64 * 0.01)).unwrap());
        }
        // Not after the last row: refused, not an error.
        assert!(!log.write(&sample(0.05)).unwrap());
        log.add("corrupted_frames", 12_345);
        log.event("position_done", &[("position", "1".into()), ("t_s", "0.09".into())])
            .unwrap();
        log.sync().unwrap();
        let (m, t) = read_all(&p);
        assert_eq!(m.get("corrupted_frames"), Some("12345"));
        assert_eq!(m.get("samples_lost"), Some("0"));
        assert_eq!(t.len(), 10);
        // A second log of the same name is refused.
        assert!(DeviceLog::create(&p, meta(), LogColumns::all()).is_err());
        drop(log);
        // Resume: a half-written last line is cut, the counters and events come back.
        let mut f = OpenOptions::new().append(true).open(&p).unwrap();
        f.write_all(b"0.1000,100.0,0.0,2.0").unwrap();
        drop(f);
        let (mut log, state) = DeviceLog::resume(&p).unwrap();
        assert_eq!(state.positions_done, vec![1]);
        assert_eq!(state.last_t_s, Some(0.09));
        assert_eq!(log.counter("corrupted_frames"), 12_345);
        log.add("corrupted_frames", 1);
        assert!(!log.write(&sample(0.09)).unwrap());
        assert!(log.write(&sample(0.2)).unwrap());
        log.sync().unwrap();
        let (m, t) = read_all(&p);
        assert_eq!(m.get("corrupted_frames"), Some("12346"));
        assert_eq!(t.len(), 11);
        assert_eq!(*t.last().unwrap(), 0.2);
    }

    #[test]
    fn a_log_that_is_not_a_device_log_is_not_resumed() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("b.csv");
        std::fs::write(&p, "# latitude_deg = 1\nt_s,gyro_dph,ax_g,ay_g,az_g\n0,1,0,0,1\n").unwrap();
        let e = DeviceLog::resume(&p).err().unwrap().to_string();
        assert!(e.contains("corrupted_frames"), "{e}");
        assert!(DeviceLog::create(&dir.path().join("c.jsonl"), meta(), LogColumns::all()).is_err());
    }

    #[test]
    fn events_are_read_back() {
        let mut s = ResumeState::default();
        for e in [
            " session port=/dev/pts/3 baud=921600 boot=4 time_offset_s=0",
            " station_start station=1",
            " position_done position=1",
            " position_done position=2",
            " reboot boot=5 time_offset_s=120.5",
        ] {
            s.apply(e);
        }
        assert_eq!((s.sessions, s.boot_count, s.time_offset_s), (1, Some(5), 120.5));
        assert_eq!((s.station_open, s.positions_done.clone()), (true, vec![1, 2]));
        s.apply(" station_done station=1");
        assert!(!s.station_open && s.positions_done.is_empty());
        assert_eq!(s.stations_done, 1);
    }
}
