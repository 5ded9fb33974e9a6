//! The report's typed errors.

use crate::core::budget::ipm::IpmError;
use crate::error::DataError;

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading a file the report states (the log's identity, a calibration file).
    #[error(transparent)]
    Survey(#[from] crate::survey::Error),
    /// A sensor file that does not follow its format.
    #[error(transparent)]
    Data(Box<DataError>),
    /// The error model could not be compiled or propagated along the well.
    #[error("{0}")]
    Model(String),
    /// The covariance propagation refused the well or the site.
    #[error(transparent)]
    Propagation(#[from] IpmError),
    /// A plot could not be drawn.
    #[error("{0}")]
    Draw(String),
    /// A settings file's values could not be listed.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The survey did not keep what the report states (`0` says what).
    #[error("{0}")]
    Incomplete(String),
}

impl From<DataError> for Error {
    fn from(e: DataError) -> Self {
        Error::Data(Box::new(e))
    }
}

/// A report's result.
pub type Result<T> = std::result::Result<T, Error>;
