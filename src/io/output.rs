//! Writing results: the output forms (table, CSV, JSON), atomic files, the rule that an
//! output never replaces an input or another output ([`Guard`]), and the temporaries a
//! signal handler removes ([`exit_removing_temporaries`]).
//!
//! One temporary rule for every file the crate writes: [`AtomicFile`] creates its temporary
//! beside the destination, exclusively (`O_EXCL`, never through a link planted there), under
//! an unpredictable name (`.gyrosurvey-XXXXXXXXXXXX.tmp`, short whatever the destination's
//! name), syncs it, renames it into place and syncs the folder. Every temporary alive is in a
//! process-wide list: an error path drops it (and the file with it), and a program's signal
//! handler calls [`exit_removing_temporaries`], which removes them all before the process
//! exits.
//!
//! The path `-` is standard output: [`AtomicFile`] and [`emit`] write it there, without a
//! temporary; [`Guard`] lets only one of a command's outputs be `-` and only one of its
//! inputs (standard input), and refuses more as [`Error::Streams`] (a usage error).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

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
    /// The output would replace something it must not (`path` as given, `why` which input
    /// or output, or what else is there).
    #[error("refusing to write {path}: {why}")]
    Refused { path: String, why: String },
    /// Two of a command's inputs are standard input, or two of its outputs standard output
    /// (`-`): a usage error, not a data error.
    #[error("{0}")]
    Streams(String),
}

impl Error {
    fn io(what: &'static str, path: impl std::fmt::Display, source: std::io::Error) -> Self {
        Error::Io {
            what,
            path: path.to_string(),
            source,
        }
    }

    fn refused(path: &Path, why: impl Into<String>) -> Self {
        Error::Refused {
            path: path.display().to_string(),
            why: why.into(),
        }
    }
}

/// An output's result.
pub type Result<T> = std::result::Result<T, Error>;

/// What the process-wide list of temporaries holds: a file, or a folder removed with
/// everything in it.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Live {
    File(PathBuf),
    Dir(PathBuf),
}

/// The temporaries alive in this process. Held while one is created, renamed into place or
/// removed, and by [`exit_removing_temporaries`] until the process ends: a signal never
/// falls between the creation of a temporary and its listing, nor lets a rename happen after
/// the temporaries were removed.
static LIVE: Mutex<Vec<Live>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<Live>> {
    // A panic elsewhere while the list was held leaves it as consistent as it was.
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

fn forget(list: &mut Vec<Live>, item: &Live) {
    if let Some(i) = list.iter().position(|l| l == item) {
        list.swap_remove(i);
    }
}

/// Removes every temporary this process has alive (the files [`AtomicFile`] is writing and
/// the folders [`TempDir`] holds) and exits with `code`. For a program's signal handler
/// (SIGINT, SIGTERM): no other thread renames a temporary into place or creates one after
/// this was called.
pub fn exit_removing_temporaries(code: i32) -> ! {
    let list = live();
    for item in list.iter() {
        match item {
            Live::File(p) => {
                let _ = std::fs::remove_file(p);
            }
            Live::Dir(p) => {
                let _ = std::fs::remove_dir_all(p);
            }
        }
    }
    // The list stays locked: the process ends with it.
    std::process::exit(code)
}

/// True when `path` is a temporary alive now (for tests).
#[cfg(test)]
fn is_live(path: &Path) -> bool {
    live()
        .iter()
        .any(|l| matches!(l, Live::File(p) | Live::Dir(p) if p == path))
}

/// The folder a destination's temporary is made in: the destination's own (a rename does
/// not cross file systems).
fn folder_of(dest: &Path) -> PathBuf {
    match dest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The builder of every temporary: hidden, 12 random characters, `.tmp` at the end (26
/// characters in all, so a destination name of up to 255 works); a file readable as a
/// plain `File::create` would make it (0666 less the umask), since it becomes the output.
fn builder() -> tempfile::Builder<'static, 'static> {
    let mut b = tempfile::Builder::new();
    b.prefix(".gyrosurvey-").suffix(".tmp").rand_bytes(12);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(0o666));
    }
    b
}

/// Syncs the folder `dir` (the rename's entry); where a folder cannot be opened (not unix),
/// nothing.
fn sync_folder(dir: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

/// The temporary of an [`AtomicFile`]: its path (removed when dropped) and its place in the
/// list of temporaries.
struct Temporary {
    path: Option<tempfile::TempPath>,
    listed: Live,
}

impl Drop for Temporary {
    fn drop(&mut self) {
        let mut list = live();
        drop(self.path.take());
        forget(&mut list, &self.listed);
    }
}

/// A file written under a temporary name beside its destination and renamed into place
/// by [`AtomicFile::commit`]; dropped without commit, or failing at the commit (a full disk,
/// a rename refused), it removes the temporary and the destination is untouched
/// (docs/FORMATS.md section 5). A destination that exists and is not a regular file
/// (`/dev/null`, a FIFO, a terminal) is written in place instead: renaming over it would
/// replace the device with a file. A destination that is a folder is refused.
pub struct AtomicFile {
    /// None when writing in place to a non-regular destination or to standard output.
    tmp: Option<Temporary>,
    dest: PathBuf,
    out: Option<Sink>,
}

/// Where an [`AtomicFile`] writes: its temporary (or a device), or standard output (`-`).
enum Sink {
    File(BufWriter<File>),
    Stdout(BufWriter<std::io::Stdout>),
}

impl Sink {
    fn writer(&mut self) -> &mut dyn Write {
        match self {
            Sink::File(w) => w,
            Sink::Stdout(w) => w,
        }
    }
}

impl AtomicFile {
    /// A new output at `dest` (`-`: standard output, written as it comes).
    pub fn create(dest: &Path) -> Result<Self> {
        if crate::io::text::is_stdin(dest) {
            return Ok(AtomicFile {
                tmp: None,
                dest: dest.to_path_buf(),
                out: Some(Sink::Stdout(BufWriter::with_capacity(1 << 16, std::io::stdout()))),
            });
        }
        match std::fs::metadata(dest) {
            Ok(m) if m.is_dir() => return Err(Error::refused(dest, "it is a folder")),
            Ok(m) if !m.is_file() => {
                let f = std::fs::OpenOptions::new()
                    .write(true)
                    .open(dest)
                    .map_err(|e| Error::io("cannot open", dest.display(), e))?;
                return Ok(AtomicFile {
                    tmp: None,
                    dest: dest.to_path_buf(),
                    out: Some(Sink::File(BufWriter::with_capacity(1 << 16, f))),
                });
            }
            _ => {}
        }
        if dest.file_name().is_none() {
            return Err(Error::refused(dest, "not a file name"));
        }
        let dir = folder_of(dest);
        let mut list = live();
        let (file, path) = builder()
            .tempfile_in(&dir)
            .map_err(|e| Error::io("cannot create a temporary file in", dir.display(), e))?
            .into_parts();
        let listed = Live::File(path.to_path_buf());
        list.push(listed.clone());
        drop(list);
        Ok(AtomicFile {
            tmp: Some(Temporary {
                path: Some(path),
                listed,
            }),
            dest: dest.to_path_buf(),
            out: Some(Sink::File(BufWriter::with_capacity(1 << 16, file))),
        })
    }

    /// Flushes, syncs and renames into place, then syncs the folder (a non-regular
    /// destination: flushes only). On any error the temporary is removed.
    pub fn commit(mut self) -> Result<()> {
        let out = self.out.take().expect("committed once");
        let shown = self.dest.display().to_string();
        let f = match out {
            Sink::File(f) => f,
            Sink::Stdout(mut w) => return w.flush().map_err(|e| Error::io("cannot write", &shown, e)),
        };
        let f = f
            .into_inner()
            .map_err(|e| Error::io("cannot write", &shown, e.into_error()))?;
        let Some(mut tmp) = self.tmp.take() else {
            return Ok(());
        };
        f.sync_all().map_err(|e| Error::io("cannot sync", &shown, e))?;
        drop(f);
        {
            let mut list = live();
            let path = tmp.path.take().expect("a temporary until renamed");
            if let Err(e) = path.persist(&self.dest) {
                // Removed by the Temporary's drop, the list still held.
                tmp.path = Some(e.path);
                drop(list);
                return Err(Error::io("cannot rename into", &shown, e.error));
            }
            forget(&mut list, &tmp.listed);
        }
        sync_folder(&folder_of(&self.dest)).map_err(|e| Error::io("cannot sync the folder of", &shown, e))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out.as_mut().expect("not committed").writer().write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.as_mut().expect("not committed").writer().flush()
    }
}

/// A folder of temporaries (the Monte Carlo's `--through-log` logs): created exclusively
/// with an unpredictable name, listed for [`exit_removing_temporaries`], removed with
/// everything in it when dropped.
pub struct TempDir {
    dir: Option<tempfile::TempDir>,
    listed: Live,
}

impl TempDir {
    /// A new folder under the system's temporary folder, its name starting `prefix`.
    pub fn new(prefix: &str) -> Result<Self> {
        let mut list = live();
        let dir = tempfile::Builder::new()
            .prefix(prefix)
            .rand_bytes(12)
            .tempdir()
            .map_err(|e| Error::io("cannot create a temporary folder in", std::env::temp_dir().display(), e))?;
        let listed = Live::Dir(dir.path().to_path_buf());
        list.push(listed.clone());
        Ok(TempDir { dir: Some(dir), listed })
    }

    pub fn path(&self) -> &Path {
        match &self.listed {
            Live::Dir(p) | Live::File(p) => p,
        }
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let mut list = live();
        drop(self.dir.take());
        forget(&mut list, &self.listed);
    }
}

/// What a path is, for [`Guard`]: a regular file by its identity (device and inode, so a
/// symlink, a hard link or `./x` is the same file), a path that names nothing yet by its
/// normalized spelling, or what an output does not replace.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Identity {
    #[cfg(unix)]
    File {
        dev: u64,
        ino: u64,
    },
    /// Not there yet (or, off unix, a file by its canonical path).
    Path(PathBuf),
    /// There and not a regular file: a device, a FIFO, a terminal (written in place).
    Special,
    Folder,
}

impl Identity {
    fn of(path: &Path) -> Identity {
        match std::fs::metadata(path) {
            Ok(m) if m.is_dir() => Identity::Folder,
            Ok(m) if m.is_file() => {
                #[cfg(unix)]
                {
                    use std::os::unix::fs::MetadataExt;
                    Identity::File {
                        dev: m.dev(),
                        ino: m.ino(),
                    }
                }
                #[cfg(not(unix))]
                {
                    Identity::Path(std::fs::canonicalize(path).unwrap_or_else(|_| normalized(path)))
                }
            }
            Ok(_) => Identity::Special,
            Err(_) => Identity::Path(normalized(path)),
        }
    }

    /// A file an output could replace (not a device, not a folder).
    fn replaceable(&self) -> bool {
        !matches!(self, Identity::Special | Identity::Folder)
    }
}

/// `path` absolute, its folder as the file system resolves it (symlinks, `..`) where the
/// folder exists, its name as written; else `.` and `..` taken out by spelling.
fn normalized(path: &Path) -> PathBuf {
    let abs = match std::env::current_dir() {
        Ok(cwd) if path.is_relative() => cwd.join(path),
        _ => path.to_path_buf(),
    };
    if let (Some(dir), Some(name)) = (abs.parent(), abs.file_name()) {
        if let Ok(dir) = std::fs::canonicalize(dir) {
            return dir.join(name);
        }
    }
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// The one rule of every command's outputs: none replaces one of the command's inputs, nor
/// another of its outputs, nor a folder. A command names each input and each output with its
/// role ("the --sensor file of this command", "the --plot output of this command"), and
/// [`Guard::check`]s before it creates any output (again once it knows an input it found on
/// the way, such as the calibration a log's metadata names). Files that exist compare by
/// identity (device and inode: a symlink, a hard link or `./x` does not slip through), paths
/// that name nothing yet by their normalized spelling (`out.csv` and `./out.csv`). An output
/// that is a device or a FIFO (`/dev/null`) is written in place and replaces nothing: it is
/// never refused, however often it is named.
#[derive(Debug, Default, Clone)]
pub struct Guard {
    inputs: Vec<(PathBuf, String)>,
    outputs: Vec<(PathBuf, String)>,
    /// The roles of the inputs that are standard input, and of the outputs that are
    /// standard output (`-`).
    stdin: Vec<String>,
    stdout: Vec<String>,
}

impl Guard {
    pub fn new() -> Self {
        Guard::default()
    }

    /// An input (`-`, standard input, is no file: only counted, one at most).
    pub fn input(&mut self, path: impl AsRef<Path>, role: impl Into<String>) -> &mut Self {
        let path = path.as_ref();
        if crate::io::text::is_stdin(path) {
            self.stdin.push(role.into());
        } else {
            self.inputs.push((path.to_path_buf(), role.into()));
        }
        self
    }

    /// An input, if given.
    pub fn maybe_input(&mut self, path: Option<impl AsRef<Path>>, role: impl Into<String>) -> &mut Self {
        if let Some(p) = path {
            self.input(p, role);
        }
        self
    }

    /// An output (`-`, standard output, is no file: only counted, one at most).
    pub fn output(&mut self, path: impl AsRef<Path>, role: impl Into<String>) -> &mut Self {
        let path = path.as_ref();
        if crate::io::text::is_stdin(path) {
            self.stdout.push(role.into());
        } else {
            self.outputs.push((path.to_path_buf(), role.into()));
        }
        self
    }

    /// An output, if asked for.
    pub fn maybe_output(&mut self, path: Option<impl AsRef<Path>>, role: impl Into<String>) -> &mut Self {
        if let Some(p) = path {
            self.output(p, role);
        }
        self
    }

    /// Refuses two inputs that are standard input or two outputs that are standard output
    /// ([`Error::Streams`]), then the first output that is an input, another output or a
    /// folder, saying which (`refusing to write X: it is the --sensor file of this command`).
    pub fn check(&self) -> Result<()> {
        for (roles, stream) in [(&self.stdin, "standard input"), (&self.stdout, "standard output")] {
            if let [first, second, ..] = &roles[..] {
                return Err(Error::Streams(format!(
                    "`-` ({stream}) is given twice: as {first} and as {second}; only one may be `-`"
                )));
            }
        }
        let inputs: Vec<Identity> = self.inputs.iter().map(|(p, _)| Identity::of(p)).collect();
        let outputs: Vec<Identity> = self.outputs.iter().map(|(p, _)| Identity::of(p)).collect();
        for (i, ((path, _), id)) in self.outputs.iter().zip(&outputs).enumerate() {
            match id {
                Identity::Folder => return Err(Error::refused(path, "it is a folder")),
                Identity::Special => continue,
                _ => {}
            }
            if let Some(k) = inputs.iter().position(|x| x == id) {
                return Err(Error::refused(path, format!("it is {}", self.inputs[k].1)));
            }
            let other = outputs
                .iter()
                .enumerate()
                .position(|(j, x)| j != i && x.replaceable() && x == id);
            if let Some(j) = other {
                return Err(Error::refused(path, format!("it is also {}", self.outputs[j].1)));
            }
        }
        Ok(())
    }
}

/// Writes `body` to `path` atomically, or to stdout when `path` is None or `-`. `body` gets
/// the writer and streams into it; its error type `E` is the caller's.
pub fn emit<E>(
    path: Option<&Path>,
    body: impl FnOnce(&mut dyn Write) -> std::result::Result<(), E>,
) -> std::result::Result<(), E>
where
    E: From<Error> + From<std::io::Error>,
{
    match path.filter(|p| !crate::io::text::is_stdin(p)) {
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

    /// The files in `dir` (names).
    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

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
            assert_eq!(names(dir.path()).len(), 2, "the temporary is beside the destination");
            // dropped without commit
        }
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "old");
        assert_eq!(names(dir.path()), ["out.csv"]);
        let mut f = AtomicFile::create(&dest).unwrap();
        f.write_all(b"new").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "new");
        assert_eq!(names(dir.path()), ["out.csv"]);
    }

    /// A rename refused at the commit (the destination became a folder meanwhile) removes
    /// the temporary and takes it off the list.
    #[test]
    fn a_failed_rename_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out");
        let mut f = AtomicFile::create(&dest).unwrap();
        f.write_all(b"x").unwrap();
        std::fs::create_dir_all(dest.join("inside")).unwrap();
        let e = f.commit().unwrap_err();
        assert!(e.to_string().starts_with("cannot rename into"), "{e}");
        assert_eq!(names(dir.path()), ["out"]);
        assert!(matches!(
            AtomicFile::create(&dest),
            Err(Error::Refused { ref why, .. }) if why == "it is a folder"
        ));
        assert_eq!(names(dir.path()), ["out"]);
    }

    /// The temporary is made exclusively under a random name: two at once differ, and both
    /// leave the list when done.
    #[test]
    fn temporaries_are_unpredictable_and_listed() {
        let dir = tempfile::tempdir().unwrap();
        let a = AtomicFile::create(&dir.path().join("a")).unwrap();
        let b = AtomicFile::create(&dir.path().join("a")).unwrap();
        let tmp = names(dir.path());
        assert_eq!(tmp.len(), 2);
        assert_ne!(tmp[0], tmp[1]);
        assert!(tmp
            .iter()
            .all(|n| n.starts_with(".gyrosurvey-") && n.ends_with(".tmp") && n.len() == 28));
        assert!(tmp.iter().all(|n| is_live(&dir.path().join(n))));
        a.commit().unwrap();
        drop(b);
        assert_eq!(names(dir.path()), ["a"]);
        assert!(tmp.iter().all(|n| !is_live(&dir.path().join(n))));
    }

    #[test]
    fn a_temporary_folder_goes_with_its_contents() {
        let t = TempDir::new("gyrosurvey-test-").unwrap();
        let p = t.path().to_path_buf();
        assert!(is_live(&p));
        std::fs::write(p.join("x"), "x").unwrap();
        drop(t);
        assert!(!p.exists());
    }

    #[test]
    fn refuses_to_overwrite_input() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("in.csv");
        std::fs::write(&p, "x").unwrap();
        let e = Guard::new()
            .input(&p, "the log of this command")
            .output(&p, "-o")
            .check()
            .unwrap_err();
        assert!(e.to_string().ends_with(": it is the log of this command"), "{e}");
        Guard::new()
            .input(&p, "the log")
            .output(dir.path().join("other.csv"), "-o")
            .check()
            .unwrap();
    }

    /// A symlink, a hard link or another spelling of an input is the input.
    #[cfg(unix)]
    #[test]
    fn an_input_is_known_by_its_identity() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.json");
        std::fs::write(&p, "{}").unwrap();
        let link = dir.path().join("link.json");
        std::os::unix::fs::symlink(&p, &link).unwrap();
        let hard = dir.path().join("hard.json");
        std::fs::hard_link(&p, &hard).unwrap();
        let dotted = dir.path().join(".").join("sub").join("..").join("s.json");
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        for out in [&link, &hard, &dotted] {
            let e = Guard::new()
                .input(&p, "the --sensor file of this command")
                .output(out, "the -o output of this command")
                .check()
                .unwrap_err();
            assert!(
                e.to_string().contains("it is the --sensor file"),
                "{}: {e}",
                out.display()
            );
        }
    }

    /// Two outputs are one when they name one file, existing or not; devices never clash.
    #[test]
    fn two_outputs_are_one_file() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("out.csv");
        let b = dir.path().join(".").join("out.csv");
        let e = Guard::new()
            .output(&a, "the -o output of this command")
            .output(&b, "the --plot output of this command")
            .check()
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "refusing to write {}: it is also the --plot output of this command",
                a.display()
            )
        );
        std::fs::write(&a, "x").unwrap();
        assert!(Guard::new().output(&a, "-o").output(&b, "--plot").check().is_err());
        Guard::new()
            .output(&a, "-o")
            .output(dir.path().join("b"), "--plot")
            .check()
            .unwrap();
        #[cfg(unix)]
        Guard::new()
            .output("/dev/null", "-o")
            .output("/dev/null", "--plot")
            .check()
            .unwrap();
        let e = Guard::new().output(dir.path(), "-o").check().unwrap_err();
        assert!(e.to_string().ends_with(": it is a folder"), "{e}");
        // Standard input is no file; one of each stream is fine, two are not.
        Guard::new().input("-", "the log").output("-", "-o").check().unwrap();
        let e = Guard::new()
            .input("-", "the log")
            .input("-", "the sensor")
            .check()
            .unwrap_err();
        assert!(matches!(e, Error::Streams(_)), "{e}");
        assert_eq!(
            e.to_string(),
            "`-` (standard input) is given twice: as the log and as the sensor; only one may be `-`"
        );
        let e = Guard::new()
            .output("-", "-o")
            .output("-", "--write-model")
            .check()
            .unwrap_err();
        assert!(e.to_string().starts_with("`-` (standard output) is given twice"), "{e}");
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
