//! What every budget output shares: rows whose length keys carry the output's unit
//! (`md_m` or `md_ft`, `cov_nn_m2` or `cov_nn_ft2`), the metadata block a budget CSV opens
//! with, and numbers for CSV and tables without a negative zero.

use crate::io::meta::Metadata;
use crate::io::stations_file::LengthUnit;

/// Defines a JSON row whose length keys depend on the output's unit: `$m` (keys in metres)
/// and `$ft` (keys in feet) have the same fields under the same Rust names, each written
/// under its unit's key (`field as "md_m" | "md_ft"`; a field without `as` has one key, its
/// name); `$name`, the row in either unit (untagged: its schema admits both key sets). A
/// row is built as a `$m` with its values already in the output's unit, and
/// `$name::new(unit, row)` gives it the unit's keys.
macro_rules! unit_row {
    (
        $(#[$meta:meta])*
        pub enum $name:ident { $m:ident, $ft:ident }
        {
            $(
                $(#[$fmeta:meta])*
                $field:ident $(as $km:literal | $kft:literal)? : $ty:ty
            ),* $(,)?
        }
    ) => {
        /// The row with its length keys in metres (`md_m`, ...); as built, its values are
        /// in the output's unit (the enum's `new` gives them their unit's keys).
        #[derive(Debug, Clone, serde::Serialize, schemars::JsonSchema)]
        pub struct $m {
            $(
                $(#[$fmeta])*
                $(#[serde(rename = $km)])?
                pub $field: $ty,
            )*
        }

        /// The row with its length keys in feet (`md_ft`, ...).
        #[derive(Debug, Clone, serde::Serialize, schemars::JsonSchema)]
        pub struct $ft {
            $(
                $(#[$fmeta])*
                $(#[serde(rename = $kft)])?
                pub $field: $ty,
            )*
        }

        $(#[$meta])*
        #[derive(Debug, Clone, serde::Serialize, schemars::JsonSchema)]
        #[serde(untagged)]
        pub enum $name {
            /// Lengths in metres, keys `_m` (`_m2`).
            Metres($m),
            /// Lengths in feet, keys `_ft` (`_ft2`).
            Feet($ft),
        }

        impl $name {
            /// `row` (values in `unit`) under `unit`'s keys.
            pub fn new(unit: $crate::io::stations_file::LengthUnit, row: $m) -> Self {
                match unit {
                    $crate::io::stations_file::LengthUnit::Metre => $name::Metres(row),
                    $crate::io::stations_file::LengthUnit::Foot => $name::Feet($ft {
                        $($field: row.$field,)*
                    }),
                }
            }
        }
    };
}
pub(crate) use unit_row;

/// The block a budget CSV opens with ([`crate::cmd::listing::csv_metadata`]): the input's
/// metadata, then `latitude_deg` (the latitude used), `length_unit`, `north_reference =
/// true` (a budget is in true north: the error models take true azimuths) and `rounded`
/// (what the CSV rounds, where it does).
pub fn csv_metadata(input: &Metadata, latitude_deg: f64, unit: LengthUnit, rounded: Option<&str>) -> Metadata {
    let north = crate::cmd::north::North::true_north();
    let edge = crate::cmd::listing::Edge { unit, north: &north };
    crate::cmd::listing::csv_metadata(input, Some(latitude_deg), &edge, None, rounded)
}

/// A CSV cell of a number in full precision (the shortest text that reads back to it, a
/// zero of either sign `0`); empty where absent or not finite.
pub fn csv_cell(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => crate::io::number::plain(v),
        _ => String::new(),
    }
}

/// `x` where finite (JSON: a value that is not a number is `null`).
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    unit_row! {
        /// A test row.
        pub enum Row { RowM, RowFt } {
            md as "md_m" | "md_ft": f64,
            inclination_deg: Option<f64>,
        }
    }

    #[test]
    fn a_row_takes_its_units_keys() {
        let r = RowM {
            md: 10.0,
            inclination_deg: None,
        };
        let m = serde_json::to_string(&Row::new(LengthUnit::Metre, r.clone())).unwrap();
        let ft = serde_json::to_string(&Row::new(LengthUnit::Foot, r)).unwrap();
        assert_eq!(m, r#"{"md_m":10.0,"inclination_deg":null}"#);
        assert_eq!(ft, r#"{"md_ft":10.0,"inclination_deg":null}"#);
    }

    #[test]
    fn csv_cells_and_metadata() {
        assert_eq!(csv_cell(Some(-0.0)), "0");
        assert_eq!(csv_cell(Some(f64::NAN)), "");
        assert_eq!(csv_cell(None), "");
        assert_eq!(csv_cell(Some(0.1 + 0.2)), "0.30000000000000004");
        let mut input = Metadata {
            kind: Some("gyrosurvey-stations 1".into()),
            ..Metadata::default()
        };
        input.set("well", "w");
        input.set("latitude_deg", "10");
        let m = csv_metadata(&input, 61.2, LengthUnit::Foot, Some("x"));
        assert_eq!(m.kind, None);
        assert_eq!(m.get("well"), Some("w"));
        assert_eq!(m.get("latitude_deg"), Some("61.2"));
        assert_eq!(m.get("length_unit"), Some("ft"));
        assert_eq!(m.get("rounded"), Some("x"));
        assert_eq!(m.get("north_reference"), Some("true"));
    }
}
