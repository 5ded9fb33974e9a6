//! Writing results: the output forms (table, CSV, JSON), atomic files, and the rule
//! that an output never replaces an input.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file system refused (`what`: "cannot create", "cannot write", ...; `path` the
    /// file as given or the rename's two names).
    #[error("{what} {path}")]
    Io {
        what: &'static str,
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// The output would replace something it must not (`path` as given, `why` which input).
    #[error("refusing to write {path}: {why}")]
    Refused { path: String, why: String },
}

impl Error {
    fn io(what: &'static str, path: impl std::fmt::Display, source: std::io::Error) -> Self {
        Error::Io {
            what,
            path: path.to_string(),
            source,
        }
    }
}

/// An output's result.
pub type Result<T> = std::result::Result<T, Error>;

/// A file written under a temporary name beside its destination and renamed into place
/// by [`AtomicFile::commit`]; dropped without commit, it removes the temporary and the
/// destination is untouched (docs/FORMATS.md section 5). A destination that exists and is not
/// a regular file (`/dev/null`, a FIFO, a terminal) is written in place instead: renaming
/// over it would replace the device with a file.
pub struct AtomicFile {
    /// The temporary name; None when writing in place to a non-regular destination.
    tmp: Option<PathBuf>,
    dest: PathBuf,
    out: Option<BufWriter<File>>,
}

impl AtomicFile {
    pub fn create(dest: &Path) -> Result<Self> {
        if std::fs::metadata(dest).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(dest)
                .map_err(|e| Error::io("cannot open", dest.display(), e))?;
            return Ok(AtomicFile {
                tmp: None,
                dest: dest.to_path_buf(),
                out: Some(BufWriter::with_capacity(1 << 16, f)),
            });
        }
        let dir = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = dest.file_name().ok_or_else(|| Error::Refused {
            path: dest.display().to_string(),
            why: "not a file name".to_string(),
        })?;
        let tmp = dir.join(format!(".{}.tmp{}", name.to_string_lossy(), std::process::id()));
        let f = File::create(&tmp).map_err(|e| Error::io("cannot create", tmp.display(), e))?;
        Ok(AtomicFile {
            tmp: Some(tmp),
            dest: dest.to_path_buf(),
            out: Some(BufWriter::with_capacity(1 << 16, f)),
        })
    }

    /// Flushes, syncs and renames into place (a non-regular destination: flushes only).
    pub fn commit(mut self) -> Result<()> {
        let out = self.out.take().expect("committed once");
        let shown = self.tmp.as_deref().unwrap_or(&self.dest).display().to_string();
        let f = out
            .into_inner()
            .map_err(|e| Error::io("cannot write", &shown, e.into_error()))?;
        let Some(tmp) = self.tmp.take() else {
            return Ok(());
        };
        f.sync_all().map_err(|e| Error::io("cannot sync", &shown, e))?;
        std::fs::rename(&tmp, &self.dest).map_err(|e| {
            Error::io(
                "cannot rename",
                format!("{} to {}", tmp.display(), self.dest.display()),
                e,
            )
        })?;
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out.as_mut().expect("not committed").write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.as_mut().expect("not committed").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            if let Some(tmp) = &self.tmp {
                let _ = std::fs::remove_file(tmp);
            }
        }
    }
}

/// Refuses an output path that names one of the inputs (an input is never overwritten).
pub fn ensure_not_input(output: &Path, inputs: &[&Path]) -> Result<()> {
    let out = std::fs::canonicalize(output).ok();
    for input in inputs {
        let same = match (&out, std::fs::canonicalize(input).ok()) {
            (Some(a), Some(b)) => *a == b,
            _ => output == *input,
        };
        if same {
            return Err(Error::Refused {
                path: output.display().to_string(),
                why: "it is an input of this command".to_string(),
            });
        }
    }
    Ok(())
}

/// Writes `body` to `path` atomically, or to stdout when `path` is None. `body` gets the
/// writer and streams into it; its error type `E` is the caller's.
pub fn emit<E>(
    path: Option<&Path>,
    body: impl FnOnce(&mut dyn Write) -> std::result::Result<(), E>,
) -> std::result::Result<(), E>
where
    E: From<Error> + From<std::io::Error>,
{
    match path {
        Some(p) => {
            let mut f = AtomicFile::create(p)?;
            body(&mut f)?;
            Ok(f.commit()?)
        }
        None => {
            let stdout = std::io::stdout();
            let mut lock = BufWriter::with_capacity(1 << 16, stdout.lock());
            body(&mut lock)?;
            lock.flush()?;
            Ok(())
        }
    }
}

/// Renders rows as aligned columns under a header (the `table` form). Numbers are right-
/// aligned, text left-aligned.
pub fn render_table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut widths: Vec<usize> = headers.iter().map(|h| h.len()).collect();
    for r in rows {
        for (i, c) in r.iter().enumerate() {
            if i < widths.len() {
                widths[i] = widths[i].max(c.chars().count());
            }
        }
    }
    let mut s = String::new();
    let line = |s: &mut String, cells: &mut dyn Iterator<Item = &str>| {
        let mut first = true;
        for (i, c) in cells.enumerate() {
            if !first {
                s.push_str("  ");
            }
            first = false;
            let w = widths.get(i).copied().unwrap_or(0);
            let numeric = c.parse::<f64>().is_ok() || c == "-";
            if numeric {
                s.push_str(&format!("{c:>w$}"));
            } else {
                s.push_str(&format!("{c:<w$}"));
            }
        }
        while s.ends_with(' ') {
            s.pop();
        }
        s.push('\n');
    };
    line(&mut s, &mut headers.iter().copied());
    let total: usize = widths.iter().sum::<usize>() + 2 * widths.len().saturating_sub(1);
    s.push_str(&"-".repeat(total));
    s.push('\n');
    for r in rows {
        line(&mut s, &mut r.iter().map(|c| c.as_str()));
    }
    s
}

/// Formats an optional number with `digits` decimals, `-` where absent (tables), empty
/// (CSV) is the caller's choice.
pub fn fmt_opt(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.is_finite() => crate::io::number::fixed(v, digits),
        _ => "-".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `-o /dev/null` must write to the device, not rename a file over it.
    #[cfg(unix)]
    #[test]
    fn a_device_destination_is_written_in_place() {
        use std::os::unix::fs::FileTypeExt;
        let dev = Path::new("/dev/null");
        if !std::fs::metadata(dev).is_ok_and(|m| m.file_type().is_char_device()) {
            return;
        }
        let mut f = AtomicFile::create(dev).unwrap();
        f.write_all(b"discarded\n").unwrap();
        f.commit().unwrap();
        assert!(std::fs::metadata(dev).unwrap().file_type().is_char_device());
    }

    #[test]
    fn atomic_file_leaves_nothing_on_failure() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out.csv");
        std::fs::write(&dest, "old").unwrap();
        {
            let mut f = AtomicFile::create(&dest).unwrap();
            f.write_all(b"half").unwrap();
            // dropped without commit
        }
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let mut f = AtomicFile::create(&dest).unwrap();
        f.write_all(b"new").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "new");
    }

    #[test]
    fn refuses_to_overwrite_input() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("in.csv");
        std::fs::write(&p, "x").unwrap();
        assert!(ensure_not_input(&p, &[&p]).is_err());
        assert!(ensure_not_input(&dir.path().join("other.csv"), &[&p]).is_ok());
    }

    #[test]
    fn table_aligns() {
        let t = render_table(
            &["md_m", "name"],
            &[vec!["1.0".into(), "a".into()], vec!["100.0".into(), "bb".into()]],
        );
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[2], "  1.0  a");
        assert_eq!(lines[3], "100.0  bb");
    }
}
