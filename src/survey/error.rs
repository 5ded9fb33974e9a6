//! The survey's typed errors: what went wrong and where, for the caller to show (the
//! command line prints the chain: `context: cause`).

use crate::core::continuous::ContinuousError;
use crate::error::DataError;

/// Why a survey could not be made.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file that does not follow its format (file, line, column, value).
    #[error(transparent)]
    Data(Box<DataError>),
    /// An input that could not be opened or read (`what`: "cannot open", "cannot read").
    #[error("{what} {file}")]
    Io {
        what: &'static str,
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// What the input and the settings cannot give together: no latitude, a calibration
    /// applied twice, a setting out of range, a trajectory that cannot be computed.
    #[error("{0}")]
    Refused(String),
    /// A file the input names (its calibration) that is bad: `context` says which.
    #[error("{context}")]
    Named {
        context: String,
        #[source]
        source: Box<DataError>,
    },
    /// An output (a simulated log) could not be written.
    #[error(transparent)]
    Output(#[from] crate::io::output::Error),
    /// The continuous processing of `file` failed.
    #[error("{file}: continuous processing")]
    Continuous {
        file: String,
        #[source]
        source: ContinuousError,
    },
}

impl From<DataError> for Error {
    fn from(e: DataError) -> Self {
        Error::Data(Box::new(e))
    }
}

impl Error {
    pub(crate) fn open(file: &str, source: std::io::Error) -> Self {
        Error::Io {
            what: "cannot open",
            file: file.to_string(),
            source,
        }
    }

    pub(crate) fn io(what: &'static str, file: impl std::fmt::Display, source: std::io::Error) -> Self {
        Error::Io {
            what,
            file: file.to_string(),
            source,
        }
    }

    pub(crate) fn read(file: &str, source: std::io::Error) -> Self {
        Error::Io {
            what: "cannot read",
            file: file.to_string(),
            source,
        }
    }
}

/// A survey's result.
pub type Result<T> = std::result::Result<T, Error>;
