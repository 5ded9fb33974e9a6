//! The QC flags a station can carry: every check the program makes, by name.
//!
//! A station's [`crate::core::compass::StationSolution::qc`] lists the checks it failed
//! (and, for continuous runs, the row markers); names are what the output prints
//! (docs/CLI.md, "QC names"). This module imports nothing, so every other module of
//! `core` may use it.

use std::fmt;

/// One QC check (or row marker), in the order continuous runs sort their flags by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Flag {
    /// The measured horizontal earth rate is further than k sigmas from `Omega cos phi`,
    /// or the check cannot be computed.
    EarthRate,
    /// The measured |g| is further than k sigmas from the expected gravity.
    Gravity,
    /// The gyro cannot tell the azimuth from its other branch.
    Ambiguous,
    /// A predicted sigma is not finite.
    Unbounded,
    /// The closed form's azimuth differs from least squares' beyond k sigmas.
    Nonlinear,
    /// Least squares' residuals fail the chi-square test.
    Misfit,
    /// A frame position never came to rest.
    MissingPosition,
    /// A frame position rested for less than the averaging time.
    ShortPosition,
    /// A frame position left out more than 1 % of its samples as outliers.
    Outliers,
    /// The station has no answer.
    Unsolved,
    /// The station disagrees with its repeat at one depth.
    Repeatability,
    /// Continuous: the azimuth was held near the vertical.
    NearVertical,
    /// Continuous: the frame was off the apsidal plane while moving.
    FrameOffApsidal,
    /// Continuous: the depth went back.
    DepthReversal,
    /// Continuous: too long without samples.
    Gap,
    /// Continuous: the station's azimuth was corrected by the closure (a row marker).
    Closure,
    /// Continuous: the row is a point station's own answer (a row marker).
    PointStation,
}

impl Flag {
    /// Every flag, in [`Ord`] order.
    pub const ALL: [Flag; 17] = [
        Flag::EarthRate,
        Flag::Gravity,
        Flag::Ambiguous,
        Flag::Unbounded,
        Flag::Nonlinear,
        Flag::Misfit,
        Flag::MissingPosition,
        Flag::ShortPosition,
        Flag::Outliers,
        Flag::Unsolved,
        Flag::Repeatability,
        Flag::NearVertical,
        Flag::FrameOffApsidal,
        Flag::DepthReversal,
        Flag::Gap,
        Flag::Closure,
        Flag::PointStation,
    ];

    /// The name the output prints.
    pub fn name(self) -> &'static str {
        match self {
            Flag::EarthRate => "earth_rate",
            Flag::Gravity => "gravity",
            Flag::Ambiguous => "ambiguous",
            Flag::Unbounded => "unbounded",
            Flag::Nonlinear => "nonlinear",
            Flag::Misfit => "misfit",
            Flag::MissingPosition => "missing_position",
            Flag::ShortPosition => "short_position",
            Flag::Outliers => "outliers",
            Flag::Unsolved => "unsolved",
            Flag::Repeatability => "repeatability",
            Flag::NearVertical => "near_vertical",
            Flag::FrameOffApsidal => "frame_off_apsidal",
            Flag::DepthReversal => "depth_reversal",
            Flag::Gap => "gap",
            Flag::Closure => "closure",
            Flag::PointStation => "point_station",
        }
    }

    /// The flag of a name ([`Flag::name`]); `None` for any other text.
    pub fn from_name(name: &str) -> Option<Flag> {
        Flag::ALL.into_iter().find(|f| f.name() == name)
    }

    /// True for the flags that mark a row rather than fail a check (`point_station`: the
    /// row is a point station; `closure`: the row was corrected by the closure). The QC
    /// summary does not count these as failures.
    pub fn is_marker(self) -> bool {
        matches!(self, Flag::PointStation | Flag::Closure)
    }

    /// True for the flags that are failed checks (every flag but the row markers).
    pub fn is_failure(self) -> bool {
        !self.is_marker()
    }
}

impl fmt::Display for Flag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A flag equals its name.
impl PartialEq<str> for Flag {
    fn eq(&self, other: &str) -> bool {
        self.name() == other
    }
}

impl PartialEq<&str> for Flag {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

impl serde::Serialize for Flag {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// The names of `flags` joined by `sep`, in order.
pub fn join(flags: &[Flag], sep: &str) -> String {
    flags.iter().map(|f| f.name()).collect::<Vec<_>>().join(sep)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_distinct() {
        for f in Flag::ALL {
            assert_eq!(Flag::from_name(f.name()), Some(f));
        }
        let mut names: Vec<&str> = Flag::ALL.iter().map(|f| f.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Flag::ALL.len());
        assert_eq!(Flag::from_name("pass"), None);
        let mut sorted = Flag::ALL;
        sorted.sort();
        assert_eq!(sorted, Flag::ALL);
    }

    #[test]
    fn only_point_station_and_closure_are_markers() {
        let markers: Vec<Flag> = Flag::ALL.into_iter().filter(|f| f.is_marker()).collect();
        assert_eq!(markers, [Flag::Closure, Flag::PointStation]);
    }

    #[test]
    fn flags_serialize_to_their_names() {
        assert_eq!(
            serde_json::to_string(&vec![Flag::EarthRate, Flag::Gap]).unwrap(),
            r#"["earth_rate","gap"]"#
        );
        assert_eq!(join(&[Flag::Misfit, Flag::Unsolved], ";"), "misfit;unsolved");
    }
}
