//! The device layer's typed errors: the link's ([`LinkError`]), an acquisition that
//! stopped ([`Stopped`]), and the device log's (a file that cannot be written or read, one
//! that is not a device log). The command line prints the chain: `context: cause`.

use super::link::LinkError;
use crate::error::DataError;

/// Why an acquisition ended early without a link failure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Stopped {
    #[error("interrupted: the probe's sampling was stopped and the log synced")]
    Interrupted,
    #[error(
        "the probe on {port} rebooted (boot {from} -> {to}) during the station: its gyro bias changed, so the \
         station cannot go on; the log keeps every sample received (--resume starts the station again in it)"
    )]
    Rebooted { port: String, from: u32, to: u32 },
    #[error("the probe on {port} stopped sampling by itself")]
    NotSampling { port: String },
    #[error("the frame did not reach {target_deg:.1} deg: {why}")]
    Rotation { target_deg: f64, why: String },
    #[error(
        "the probe on {port} made no progress: its clock has not moved for {wall_s:.0} s of wall time \
         ({refused} samples refused as not after the last); the log keeps every sample received"
    )]
    ClockStalled { port: String, wall_s: f64, refused: u64 },
}

/// Why talking to a probe or keeping its log failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The link failed: the port, the line, a probe that did not answer or refused.
    #[error(transparent)]
    Link(#[from] LinkError),
    /// The acquisition stopped without a link failure (interrupted, the probe rebooted
    /// during a station or stopped sampling, the frame did not reach its target).
    #[error(transparent)]
    Stopped(#[from] Stopped),
    /// The probe speaks another protocol version than this program.
    #[error("the probe on {port} speaks protocol version {probe}, this program {ours}")]
    Version { port: String, probe: u16, ours: u16 },
    /// No sample has come from the probe on `port` to find its toolface from.
    #[error("no sample from the probe on {port} to find its toolface")]
    NoSample { port: String },
    /// A log to resume that does not follow the device log's format (its metadata, no
    /// counter lines, a header a device log does not have).
    #[error(transparent)]
    Data(Box<DataError>),
    /// A device log named for another format than CSV.
    #[error("{file}: a device log is CSV (name it *.csv)")]
    NotCsv { file: String },
    /// A new log's path is taken: a log is never replaced.
    #[error("{file} exists: a log is never replaced (give --resume to continue it, or another name)")]
    Exists {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The log to resume cannot be opened for appending.
    #[error("cannot open {file} to resume it")]
    Resume {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The log `file` could not be created, read, written, updated or synced (`what`:
    /// "cannot create", "cannot read", "cannot write", "cannot sync", ...).
    #[error("{what} {file}")]
    Io {
        what: &'static str,
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// Reading or seeking in the log to resume failed (the message is the system's).
    #[error(transparent)]
    Read(std::io::Error),
    /// The header just written does not hold one of the counters (`0`).
    #[error("{0} not in the header")]
    NoCounter(&'static str),
}

impl From<DataError> for Error {
    fn from(e: DataError) -> Self {
        Error::Data(Box::new(e))
    }
}

impl Error {
    pub(crate) fn io(what: &'static str, file: impl std::fmt::Display, source: std::io::Error) -> Self {
        Error::Io {
            what,
            file: file.to_string(),
            source,
        }
    }

    /// The message and its causes, `context: cause` (as the command line prints them).
    pub fn message_chain(&self) -> String {
        let mut text = self.to_string();
        let mut cause = std::error::Error::source(self);
        while let Some(c) = cause {
            text.push_str(": ");
            text.push_str(&c.to_string());
            cause = c.source();
        }
        text
    }
}

/// A device operation's result.
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Location;

    #[test]
    fn the_chain_is_the_message_then_each_cause() {
        let e = Error::io("cannot sync", "a.csv", std::io::Error::other("disk gone"));
        assert_eq!(e.to_string(), "cannot sync a.csv");
        assert_eq!(e.message_chain(), "cannot sync a.csv: disk gone");
        let e = Error::from(DataError::format(Location::file("b.csv"), "no `samples_lost` line"));
        assert_eq!(e.message_chain(), "b.csv: no `samples_lost` line");
    }
}
