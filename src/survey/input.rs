//! One input, opened once: a file or standard input (`-`), its kind sniffed from the first
//! bytes of the one open handle, which the reader then goes on with (nothing is read
//! twice, so a pipe works as well as a file). A UTF-8 byte-order mark at its start is
//! skipped here, for every kind and form, so that no reader has to.

use super::error::{Error, Result};
use crate::io::log_reader::LogFormat;
use crate::io::meta::Metadata;
use std::io::{BufRead, BufReader, Cursor, Read};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::UNIX_EPOCH;

/// How much of an input is looked at to tell its kind, bytes (the buffer the readers go on
/// with: the metadata block of every bundled file is far shorter).
const SNIFF_BYTES: usize = 1 << 16;

/// What an input holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A raw probe log (docs/FORMATS.md section 1); `continuous`: its metadata says
    /// `mode = continuous`.
    Log { continuous: bool },
    /// A position summary (`*.positions.csv`, docs/FORMATS.md section 2): its first line
    /// says `# gyrosurvey-positions`, or its header has `station` and `position` columns.
    PositionSummary,
}

/// An open input, its kind decided, positioned at its first byte.
pub struct Input {
    /// The name errors and outputs use: the path as given, or `-`.
    pub name: String,
    /// The file, when the input is one (None for standard input): paths the input's
    /// metadata names are relative to its folder.
    pub path: Option<PathBuf>,
    pub kind: Kind,
    /// The log form (CSV or JSON Lines), by the file's extension, else by the first bytes.
    pub format: LogFormat,
    /// The metadata block as far as the first bytes hold it (the reader reads it whole).
    pub metadata: Metadata,
    /// Bytes in all, where known (a file), for progress.
    pub size: Option<u64>,
    /// The file's modification time, `YYYY-MM-DD HH:MM:SS UTC`, where it has one.
    modified_utc: Option<String>,
    tally: Arc<Mutex<Tally>>,
    reader: Box<dyn BufRead + Send>,
}

impl std::fmt::Debug for Input {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Input")
            .field("name", &self.name)
            .field("kind", &self.kind)
            .field("format", &self.format)
            .finish_non_exhaustive()
    }
}

impl Input {
    /// Opens `path` (`-`: standard input) and sniffs its kind.
    pub fn open(path: &Path) -> Result<Input> {
        let name = path.display().to_string();
        let (raw, meta) = crate::io::text::open_raw(path).map_err(|e| Error::open(&name, e))?;
        let size = meta.as_ref().map(|m| m.len());
        let file = (!crate::io::text::is_stdin(path)).then_some(path);
        let mut input = Input::from_reader(&name, file, size, raw)?;
        input.modified_utc = meta
            .and_then(|m| m.modified().ok())
            .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
            .map(|d| utc_string(d.as_secs()));
        Ok(input)
    }

    /// An input from any reader (`path`: the file it is, if any; `size`: its bytes, where
    /// known), decompressed if it is gzip ([`crate::io::text::decode`]; its identity is
    /// still the bytes as given, its size for progress then unknown).
    pub fn from_reader<R: Read + Send + 'static>(
        name: &str,
        path: Option<&Path>,
        size: Option<u64>,
        raw: R,
    ) -> Result<Input> {
        let tally = Arc::new(Mutex::new(Tally::default()));
        let raw = Tallied {
            inner: raw,
            tally: Arc::clone(&tally),
        };
        let (mut raw, gzip) = crate::io::text::decode(raw).map_err(|e| Error::read(name, e))?;
        // Progress counts the bytes the reader takes: a gzip file's are not its length.
        let size = size.filter(|_| !gzip);
        // The first bytes, read once and put back in front of the rest.
        let mut prefix = Vec::with_capacity(SNIFF_BYTES);
        (&mut raw)
            .take(SNIFF_BYTES as u64)
            .read_to_end(&mut prefix)
            .map_err(|e| Error::read(name, e))?;
        // A byte-order mark is skipped here, once, for every kind and form: no reader sees it
        // (the identity still counts its bytes: they are the file's).
        prefix.drain(..crate::io::text::bom_len(&prefix));
        let (kind, metadata) = sniff(&prefix, name);
        let format = path
            .and_then(LogFormat::from_path)
            .unwrap_or_else(|| LogFormat::sniff(&prefix));
        let reader = BufReader::with_capacity(SNIFF_BYTES, Cursor::new(prefix).chain(raw));
        Ok(Input {
            name: name.to_string(),
            path: path.map(Path::to_path_buf),
            kind,
            format,
            metadata,
            size,
            modified_utc: None,
            tally,
            reader: Box::new(reader),
        })
    }

    /// The input's first bytes (as many as were read to tell its kind, at most 64 KiB;
    /// fewer only for a shorter input), without consuming them: for a caller that tells
    /// kinds of its own apart (`compare`'s stations tables and JSON documents) before it
    /// reads the input once.
    pub fn first_bytes(&mut self) -> Result<&[u8]> {
        let name = &self.name;
        self.reader.fill_buf().map_err(|e| Error::read(name, e))
    }

    /// The reader, positioned at the input's first byte, and what identifies the input
    /// once the reader has read it to the end ([`Identity::file_id`]).
    pub fn into_reader(self) -> (Box<dyn BufRead + Send>, Identity) {
        let id = Identity {
            path: self.name,
            modified_utc: self.modified_utc,
            tally: self.tally,
        };
        (self.reader, id)
    }

    /// The input as a raw log: its reader (docs/FORMATS.md section 1), its name, its folder's
    /// file (for the paths its metadata names), its length and its identity.
    pub fn into_log(self, opts: crate::io::log_reader::ReadOptions) -> Result<OpenLog> {
        let (file, path, size) = (self.name.clone(), self.path.clone(), self.size);
        let format = self.format;
        let (raw, identity) = self.into_reader();
        let reader = crate::io::log_reader::LogReader::new(raw, &file, format, opts)?;
        Ok(OpenLog {
            reader,
            file,
            path,
            size,
            identity,
        })
    }

    /// A path named in the input's metadata: relative to the input's folder (standard
    /// input: to the working directory).
    pub fn sibling(&self, rel: &str) -> PathBuf {
        sibling(self.path.as_deref(), rel)
    }
}

/// A raw log opened from an [`Input`] ([`Input::into_log`]).
pub struct OpenLog {
    pub reader: crate::io::log_reader::LogReader<Box<dyn BufRead + Send>>,
    pub file: String,
    pub path: Option<PathBuf>,
    pub size: Option<u64>,
    pub identity: Identity,
}

/// A path named in the metadata of the file at `path`: relative to its folder (None, as for
/// standard input: to the working directory); an absolute one as it is.
pub fn sibling(path: Option<&Path>, rel: &str) -> PathBuf {
    let p = Path::new(rel);
    match path {
        Some(path) if !p.is_absolute() => path.parent().unwrap_or(Path::new(".")).join(p),
        _ => p.to_path_buf(),
    }
}

/// The kind and the metadata (as far as `prefix` holds it) of an input from its first bytes.
fn sniff(prefix: &[u8], name: &str) -> (Kind, Metadata) {
    let text = String::from_utf8_lossy(prefix);
    let mut kind = None;
    for line in text.lines().map(str::trim) {
        if line.starts_with("# gyrosurvey-positions") {
            kind = Some(Kind::PositionSummary);
            break;
        }
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = line.split(',').map(|c| c.trim().trim_matches('"')).collect();
        if cols.contains(&"station") && cols.contains(&"position") {
            kind = Some(Kind::PositionSummary);
        }
        break;
    }
    // A metadata block that does not parse is the reader's to report, where it has the line.
    let metadata = crate::io::meta::read_metadata(&mut &prefix[..], name)
        .map(|(m, _)| m)
        .unwrap_or_default();
    let kind = kind.unwrap_or(Kind::Log {
        continuous: metadata
            .get("mode")
            .is_some_and(|v| v.trim().eq_ignore_ascii_case("continuous")),
    });
    (kind, metadata)
}

/// A file as the report names it: the path given, its size, the CRC-32 (ISO-HDLC, the
/// zip/PNG one) of its bytes (as
/// 8 hex digits: the same bytes give the same id on any machine) and its modification time.
#[derive(Debug, Clone, PartialEq)]
pub struct FileId {
    pub path: String,
    pub bytes: u64,
    pub crc32: String,
    /// `YYYY-MM-DD HH:MM:SS UTC`, where the file system gives one.
    pub modified_utc: Option<String>,
}

impl FileId {
    /// Reads `path` once (streaming) for its size and CRC-32; standard input (`-`), which
    /// cannot be read again, by the bytes [`crate::io::text::read_small`] kept of it.
    pub fn of(path: &Path) -> Result<FileId> {
        let name = path.display().to_string();
        if crate::io::text::is_stdin(path) {
            let bytes = crate::io::text::stdin_small().ok_or_else(|| {
                Error::read(
                    &name,
                    std::io::Error::other("standard input was not read whole: it cannot be read again"),
                )
            })?;
            return Ok(FileId {
                path: name,
                bytes: bytes.len() as u64,
                crc32: format!("{:08x}", crc32fast::hash(&bytes)),
                modified_utc: None,
            });
        }
        let mut f = std::fs::File::open(path).map_err(|e| Error::open(&name, e))?;
        let mut digest = crc32fast::Hasher::new();
        let mut buf = vec![0u8; 1 << 16];
        let mut bytes = 0u64;
        loop {
            let n = f.read(&mut buf).map_err(|e| Error::read(&name, e))?;
            if n == 0 {
                break;
            }
            digest.update(&buf[..n]);
            bytes += n as u64;
        }
        let modified_utc = f
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
            .map(|d| utc_string(d.as_secs()));
        Ok(FileId {
            path: name,
            bytes,
            crc32: format!("{:08x}", digest.finalize()),
            modified_utc,
        })
    }
}

/// Seconds since 1970-01-01 00:00:00 UTC as `YYYY-MM-DD HH:MM:SS UTC` (proleptic
/// Gregorian calendar; H. Hinnant's `civil_from_days`).
pub fn utc_string(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// An input's identity, filled in as its reader reads.
#[derive(Clone)]
pub struct Identity {
    path: String,
    modified_utc: Option<String>,
    tally: Arc<Mutex<Tally>>,
}

impl std::fmt::Debug for Identity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.file_id())
    }
}

impl Identity {
    /// The bytes read so far as a [`FileId`] (the whole input once it has been read to the end).
    pub fn file_id(&self) -> FileId {
        let (bytes, crc) = match self.tally.lock() {
            Ok(t) => (t.bytes, t.digest.clone().finalize()),
            Err(_) => (0, 0),
        };
        FileId {
            path: self.path.clone(),
            bytes,
            crc32: format!("{crc:08x}"),
            modified_utc: self.modified_utc.clone(),
        }
    }
}

/// Counts and digests the bytes an input hands out, as they pass: the input's identity
/// without reading it a second time.
#[derive(Default)]
struct Tally {
    bytes: u64,
    digest: crc32fast::Hasher,
}

/// A reader that feeds a shared [`Tally`].
struct Tallied<R> {
    inner: R,
    tally: Arc<Mutex<Tally>>,
}

impl<R: Read> Read for Tallied<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if let Ok(mut t) = self.tally.lock() {
            t.bytes += n as u64;
            t.digest.update(&buf[..n]);
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kind_of(text: &str) -> Kind {
        Input::from_reader("t", None, None, Cursor::new(text.as_bytes().to_vec()))
            .unwrap()
            .kind
    }

    #[test]
    fn the_kind_comes_from_the_first_bytes() {
        assert_eq!(
            kind_of("# gyrosurvey-positions 1\nstation,position\n"),
            Kind::PositionSummary
        );
        assert_eq!(kind_of("# a = b\nstation,position,t_s\n"), Kind::PositionSummary);
        assert_eq!(
            kind_of("# mode = continuous\nt_s,gyro_dph\n"),
            Kind::Log { continuous: true }
        );
        assert_eq!(kind_of("t_s,gyro_dph\n0,1\n"), Kind::Log { continuous: false });
        assert_eq!(kind_of(""), Kind::Log { continuous: false });
        assert_eq!(
            kind_of("\u{feff}# gyrosurvey-positions 1\nstation,position\n"),
            Kind::PositionSummary
        );
        assert_eq!(
            kind_of("\u{feff}# mode = continuous\nt_s,gyro_dph\n"),
            Kind::Log { continuous: true }
        );
    }

    #[test]
    fn the_reader_goes_on_from_the_first_byte() {
        // Longer than the sniffed prefix: nothing lost at the seam.
        let text: String = (0..20_000).map(|i| format!("{i}\n")).collect();
        let input = Input::from_reader("t", None, None, Cursor::new(text.clone().into_bytes())).unwrap();
        let mut back = String::new();
        let (mut r, id) = input.into_reader();
        r.read_to_string(&mut back).unwrap();
        assert_eq!(back, text);
        // Its identity is the file's, from the one reading.
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        std::fs::write(&p, &text).unwrap();
        assert_eq!(id.file_id().crc32, FileId::of(&p).unwrap().crc32);
        assert_eq!(id.file_id().bytes, text.len() as u64);
    }
}
