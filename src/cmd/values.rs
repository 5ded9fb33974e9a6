//! The command line's value parsers, one place for each rule: a number that must be
//! finite, positive, a gravity within its physical range, a level strictly between 0 and 1, or within a stated
//! range ([`within`], [`above`]: every numeric flag has one, docs/CLI.md "Numeric
//! arguments"). Each refuses with the value as typed; clap turns the refusal into a usage
//! error (exit 2) naming the flag. Shared value parsers of structured arguments
//! (`--tie-in`) are in the parent module.

/// The value as typed, cut to a short excerpt for a refusal.
fn typed(s: &str) -> String {
    crate::error::excerpt(s, 40)
}

/// A finite number.
pub fn finite(s: &str) -> Result<f64, String> {
    match crate::io::number::parse_f64(s) {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(format!("`{}` is not a finite number", typed(s))),
    }
}

/// A finite number > 0.
pub fn positive(s: &str) -> Result<f64, String> {
    finite(s).and_then(|x| {
        if x > 0.0 {
            Ok(x)
        } else {
            Err(format!("`{}` must be > 0", typed(s)))
        }
    })
}

/// A local gravity, m/s^2, within its physical range (docs/LIMITS.md: [9.7, 9.9]).
pub fn gravity_mps2(s: &str) -> Result<f64, String> {
    let x = finite(s)?;
    match crate::io::limits::metadata("gravity_mps2") {
        Some(l) if !l.contains(x) => Err(format!("`{s}` is not a gravity within {}", l.range_text())),
        _ => Ok(x),
    }
}

/// A finite number within the physical range of metadata key `key` (docs/LIMITS.md,
/// [`crate::io::limits::METADATA`]): the flag that gives the same quantity on the command
/// line takes the same range.
pub fn metadata_range(key: &'static str) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync {
    move |s: &str| {
        let x = finite(s)?;
        match crate::io::limits::metadata(key) {
            Some(l) if !l.contains(x) => Err(format!("`{}` must be within {}", typed(s), l.range_text())),
            _ => Ok(x),
        }
    }
}

/// A level (a probability) strictly between 0 and 1.
pub fn level(s: &str) -> Result<f64, String> {
    finite(s).and_then(|x| {
        if x > 0.0 && x < 1.0 {
            Ok(x)
        } else {
            Err(format!("`{}` is not a level between 0 and 1", typed(s)))
        }
    })
}

/// A finite number in `[lo, hi]` (`unit` is written after the range in the refusal).
pub fn within(lo: f64, hi: f64, unit: &'static str) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync {
    move |s: &str| {
        finite(s).and_then(|x| {
            if (lo..=hi).contains(&x) {
                Ok(x)
            } else {
                Err(format!("`{}` must be within [{lo}, {hi}]{}{unit}", typed(s), sep(unit)))
            }
        })
    }
}

/// A finite number in `(lo, hi]`: above `lo` (typically 0, for a time, a rate, a speed)
/// and at most `hi`.
pub fn above(lo: f64, hi: f64, unit: &'static str) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync {
    move |s: &str| {
        finite(s).and_then(|x| {
            if x > lo && x <= hi {
                Ok(x)
            } else {
                Err(format!(
                    "`{}` must be > {lo} and at most {hi}{}{unit}",
                    typed(s),
                    sep(unit)
                ))
            }
        })
    }
}

fn sep(unit: &str) -> &'static str {
    if unit.is_empty() {
        ""
    } else {
        " "
    }
}

/// An output that must be a file (a plot, whose format is its extension; a report, a log or
/// a file another output names): `-`, standard output, is refused. Only `-o` (and
/// `budget --write-model`, the only output of its form) may be `-` (docs/CLI.md "Standard
/// streams and compressed input").
pub fn file_output(s: &str) -> Result<std::path::PathBuf, String> {
    if s == crate::io::text::STDIN {
        return Err("standard output (`-`) is not taken here: this output must be a file".into());
    }
    Ok(std::path::PathBuf::from(s))
}

/// A usage error found after parsing (a value out of range only the command can judge):
/// `main` prints it as clap prints its own and exits 2.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// A usage error with `msg`, as an error to return.
pub fn usage(msg: impl Into<String>) -> anyhow::Error {
    UsageError(msg.into()).into()
}

/// A calendar date `YYYY-MM-DD` ([`crate::io::text::is_date`]), as given.
pub fn date(s: &str) -> Result<String, String> {
    if crate::io::text::is_date(s) {
        Ok(s.to_string())
    } else {
        Err(format!("`{s}` is not a date YYYY-MM-DD"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_checked_on_the_calendar() {
        assert_eq!(date("2024-02-29").unwrap(), "2024-02-29");
        for bad in [
            "2023-02-29",
            "2024-13-01",
            "2024-1-01",
            "24-01-01",
            "2024-04-31",
            "2024-01-00",
            "x",
            "2024-01-01T",
        ] {
            assert!(date(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn each_rule_refuses_what_it_must() {
        assert_eq!(finite(" 2.5 "), Ok(2.5));
        assert!(finite("inf").is_err() && finite("nan").is_err() && finite("x").is_err());
        assert!(positive("0").is_err());
        assert_eq!(positive("1e3"), Ok(1000.0));
        assert!(level("1").is_err() && level("0").is_err());
        assert_eq!(level("0.95"), Ok(0.95));
        let t = within(-90.0, 90.0, "deg");
        assert_eq!(t("-90"), Ok(-90.0));
        assert_eq!(t("95").unwrap_err(), "`95` must be within [-90, 90] deg");
        assert!(t("nan").is_err());
        let a = above(0.0, 3600.0, "s");
        assert!(a("0").is_err() && a("1e20").is_err() && a("inf").is_err());
        assert_eq!(a("3600"), Ok(3600.0));
        assert_eq!(gravity_mps2("9.81"), Ok(9.81));
        assert!(gravity_mps2("0").is_err() && gravity_mps2("1e308").is_err() && gravity_mps2("-9.8").is_err());
        assert!(file_output("-").unwrap_err().contains("must be a file"));
        assert_eq!(file_output("a.svg"), Ok("a.svg".into()));
    }
}
