//! Typed errors of the library. Every data error says where (file, line, column) and
//! what (the value, what was expected); the binary adds context with `anyhow`.

use std::fmt;

/// Where in an input a problem was found. Lines are 1-based as editors count them;
/// columns are 1-based with the header's name when there is one.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Location {
    pub file: String,
    pub line: Option<u64>,
    pub column: Option<(usize, String)>,
}

impl Location {
    pub fn file(file: impl Into<String>) -> Self {
        Location {
            file: file.into(),
            line: None,
            column: None,
        }
    }

    pub fn line(file: impl Into<String>, line: u64) -> Self {
        Location {
            file: file.into(),
            line: Some(line),
            column: None,
        }
    }

    pub fn cell(file: impl Into<String>, line: u64, column: usize, name: impl Into<String>) -> Self {
        Location {
            file: file.into(),
            line: Some(line),
            column: Some((column, name.into())),
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if let Some((c, name)) = &self.column {
            write!(f, ":{c}")?;
            if !name.is_empty() {
                write!(f, " (column `{name}`)")?;
            }
        }
        Ok(())
    }
}

/// A problem with input data: a file that does not follow its format.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// A value that is there but wrong (does not parse, NaN, out of range, time backwards).
    #[error("{at}: {message}: `{value}`")]
    Value {
        at: Location,
        value: String,
        message: String,
    },
    /// Something wrong that is not one value (a missing column, an empty file).
    #[error("{at}: {message}")]
    Format { at: Location, message: String },
    /// The file could not be read at all.
    #[error("{at}: {source}")]
    Io {
        at: Location,
        #[source]
        source: std::io::Error,
    },
}

impl DataError {
    pub fn value(at: Location, value: impl Into<String>, message: impl Into<String>) -> Self {
        let mut value: String = value.into();
        // Binary garbage must not flood the terminal: show a bounded, escaped excerpt.
        if value.chars().count() > 40 {
            value = value.chars().take(40).collect::<String>() + "...";
        }
        DataError::Value {
            at,
            value: value.escape_debug().to_string(),
            message: message.into(),
        }
    }

    pub fn format(at: Location, message: impl Into<String>) -> Self {
        DataError::Format {
            at,
            message: message.into(),
        }
    }

    pub fn io(at: Location, source: std::io::Error) -> Self {
        DataError::Io { at, source }
    }

    pub fn location(&self) -> &Location {
        match self {
            DataError::Value { at, .. } | DataError::Format { at, .. } | DataError::Io { at, .. } => at,
        }
    }
}
