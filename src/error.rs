//! Typed errors of the library. Every data error says where (file, line, column) and
//! what (the value, what was expected); the binary adds context with `anyhow`.
//!
//! A message never carries more than a short excerpt of the input: a value at most
//! [`VALUE_CHARS`] characters, a column name likewise, a list of names (a header) at most
//! [`LIST_CHARS`], a whole message at most [`MESSAGE_CHARS`]; numbers are printed by
//! [`Short`] (`1e308`, not 309 digits).

use std::fmt;

/// The most characters of an input's value an error quotes.
pub const VALUE_CHARS: usize = 40;
/// The most characters of a list of names (a header's columns) an error quotes.
pub const LIST_CHARS: usize = 200;
/// The most characters of a message (a parser's own text, which may echo its input).
pub const MESSAGE_CHARS: usize = 1000;

/// `text` cut to `max` characters, `...` marking the cut.
pub fn excerpt(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        Some((cut, _)) => format!("{}...", &text[..cut]),
        None => text.to_string(),
    }
}

/// Names joined by `, `, cut to [`LIST_CHARS`] characters with the count of them all when
/// they are longer (`a, b, c, ... (100000 columns)`).
pub fn list_excerpt(names: &[String]) -> String {
    let mut out = String::new();
    for (i, n) in names.iter().enumerate() {
        let sep = if i == 0 { "" } else { ", " };
        if out.chars().count() + sep.len() + n.chars().count() > LIST_CHARS {
            return format!("{out}{sep}... ({} columns)", names.len());
        }
        out.push_str(sep);
        out.push_str(n);
    }
    out
}

/// A number as messages print it: the shortest text that reads back to it (`0.03`,
/// `-12.5`), in exponent form when it is huge or tiny (`1e308`, `2.5e-9`): at most 24
/// characters whatever the value. Non-finite values print as `NaN`, `inf`, `-inf`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        if x == 0.0 || !x.is_finite() || (1e-5..1e16).contains(&a) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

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
                write!(f, " (column `{}`)", excerpt(name, VALUE_CHARS).escape_debug())?;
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
        // Binary garbage must not flood the terminal: show a bounded, escaped excerpt.
        let value = excerpt(&value.into(), VALUE_CHARS);
        DataError::Value {
            at,
            value: value.escape_debug().to_string(),
            message: excerpt(&message.into(), MESSAGE_CHARS),
        }
    }

    pub fn format(at: Location, message: impl Into<String>) -> Self {
        DataError::Format {
            at,
            message: excerpt(&message.into(), MESSAGE_CHARS),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_short() {
        assert_eq!(Short(1e308).to_string(), "1e308");
        assert_eq!(Short(-1.5e-300).to_string(), "-1.5e-300");
        assert_eq!(Short(0.03).to_string(), "0.03");
        assert_eq!(Short(61.2).to_string(), "61.2");
        assert_eq!(Short(1.0).to_string(), "1");
        assert_eq!(Short(0.0).to_string(), "0");
        assert_eq!(Short(1e15).to_string(), "1000000000000000");
        assert_eq!(Short(1e16).to_string(), "1e16");
        assert_eq!(Short(f64::NAN).to_string(), "NaN");
        let worst = Short(-f64::MIN_POSITIVE * 1.2345678901234567).to_string();
        assert!(worst.len() <= 24, "{worst}");
        assert!(Short(-1.2345678901234567e-5).to_string().len() <= 24);
    }

    #[test]
    fn messages_quote_excerpts() {
        assert_eq!(excerpt("abcdef", 3), "abc...");
        assert_eq!(excerpt("abc", 3), "abc");
        let names: Vec<String> = (0..100_000).map(|i| format!("c{i}")).collect();
        let l = list_excerpt(&names);
        assert!(l.starts_with("c0, c1, ") && l.ends_with("... (100000 columns)"), "{l}");
        assert!(l.chars().count() < LIST_CHARS + 30, "{l}");
        assert_eq!(list_excerpt(&names[..3]), "c0, c1, c2");
        let long = "x".repeat(1 << 20);
        let e = DataError::value(Location::cell("f", 1, 2, &long), &long, long.clone());
        assert!(
            e.to_string().len() < MESSAGE_CHARS + 2 * VALUE_CHARS + 40,
            "{}",
            e.to_string().len()
        );
    }
}
