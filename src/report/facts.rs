//! The facts a report states that no computation of the survey keeps: which file exactly
//! (its size, CRC-32 and modification time) and when the report was made.

use std::time::{SystemTime, UNIX_EPOCH};

pub use crate::survey::input::{utc_string, FileId};

/// The time now as `YYYY-MM-DD HH:MM:SS UTC`.
pub fn now_utc() -> String {
    utc_string(SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_string_of_known_instants() {
        assert_eq!(utc_string(0), "1970-01-01 00:00:00 UTC");
        // 2000-02-29 12:34:56 UTC (a leap day of a century leap year).
        assert_eq!(utc_string(951_827_696), "2000-02-29 12:34:56 UTC");
        // 2024-12-31 23:59:59 UTC.
        assert_eq!(utc_string(1_735_689_599), "2024-12-31 23:59:59 UTC");
    }
}
