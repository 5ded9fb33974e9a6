//! The conventions a survey listing is printed in, shared by every command that prints
//! depths, coordinates or azimuths (docs/CLI.md "Listing conventions"):
//!
//! - the length unit (`--length-unit m|ft`, default the input's): `md_ft`, `north_ft`, ...,
//!   rates per 100 ft; inside, lengths are metres;
//! - the north reference (`--north true|grid`, [`super::north`]): inside, azimuths are true
//!   north; a grid azimuth is the true one less the convergence, grid north/east offsets the
//!   true ones turned by minus the convergence;
//! - the depth datum (`--datum-elevation-m`, `--depth-reference`): `tvdss = tvd - elevation`.
//!
//! [`Edge`] converts a value from the inside to the listing's convention; [`csv_metadata`]
//! states the convention in a CSV's `# key = value` block, so the next command reads it.

use super::north::North;
pub use crate::core::trajectory::Datum;
use crate::io::meta::Metadata;
use crate::io::stations_file::LengthUnit;
use anyhow::Result;

/// `--length-unit m|ft`: the unit of every length a command prints (keys and columns
/// `md_ft`, `north_ft`, ..., a dogleg severity per 100 ft), and the unit `--tie-in` is read
/// in; default: the input's unit (a stations file's `md_m` or `md_ft`; metres for a log).
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct LengthArgs {
    /// Lengths in the output and in --tie-in: m or ft (default: the input's unit).
    #[arg(long, value_enum, value_name = "m|ft")]
    pub length_unit: Option<LengthUnitArg>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LengthUnitArg {
    M,
    Ft,
}

impl LengthArgs {
    /// The unit chosen, else the input's.
    pub fn or_input(self, input: LengthUnit) -> LengthUnit {
        match self.length_unit {
            Some(LengthUnitArg::M) => LengthUnit::Metre,
            Some(LengthUnitArg::Ft) => LengthUnit::Foot,
            None => input,
        }
    }
}

/// The depth datum's options.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct DatumArgs {
    /// The depth reference's elevation above mean sea level, m (else the input's
    /// `datum_elevation_m`): adds TVDSS = TVD - elevation.
    #[arg(long, value_name = "M", allow_hyphen_values = true, value_parser = super::values::metadata_range("datum_elevation_m"))]
    pub datum_elevation_m: Option<f64>,
    /// What the depths are measured from (RKB, DF, GL ...; else the input's `depth_reference`).
    #[arg(long, value_name = "NAME")]
    pub depth_reference: Option<String>,
}

impl DatumArgs {
    /// The datum from the options, else from the input's metadata; None where no elevation
    /// is known (a listing then has no TVDSS).
    pub fn resolve(&self, metadata: &Metadata, file: &str) -> Result<Option<Datum>> {
        let elevation = match self.datum_elevation_m {
            Some(e) => Some(e),
            None => metadata.get_f64("datum_elevation_m", file)?,
        };
        Ok(elevation.map(|elevation_m| Datum {
            reference: self
                .depth_reference
                .clone()
                .or_else(|| metadata.get("depth_reference").map(|v| v.trim().to_string())),
            elevation_m,
        }))
    }
}

/// A listing's convention: converts lengths, rates and azimuths from the inside (metres,
/// radians, true north) to what is printed.
#[derive(Debug, Clone, Copy)]
pub struct Edge<'a> {
    pub unit: LengthUnit,
    pub north: &'a North,
}

impl Edge<'_> {
    /// A length in the listing's unit.
    pub fn length(&self, metres: f64) -> f64 {
        metres / self.unit.metres()
    }

    /// A rate of turn (rad/m) in deg per the unit's course (30 m or 100 ft).
    pub fn per_course(&self, rad_per_m: f64) -> f64 {
        rad_per_m.to_degrees() * self.unit.dls_course_m()
    }

    /// A true azimuth (rad) in the listing's north, deg in [0, 360).
    pub fn azimuth_deg(&self, true_rad: f64) -> f64 {
        self.north.reference.azimuth_deg(true_rad)
    }

    /// True north and east offsets (m) in the listing's north and unit.
    pub fn north_east(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        let (n, e) = self.north.reference.north_east(north_m, east_m);
        (self.length(n), self.length(e))
    }

    /// A key or column with the unit's suffix: `md` gives `md_m` or `md_ft`.
    pub fn key(&self, stem: &str) -> String {
        format!("{stem}_{}", self.unit.suffix())
    }

    /// A rate's key: `dls_deg` gives `dls_deg_30m` or `dls_deg_100ft`.
    pub fn rate_key(&self, stem: &str) -> String {
        format!("{stem}_{}", self.unit.course_suffix())
    }

    /// The north reference and the convergence, in the words a table's header states them.
    pub fn north_text(&self) -> String {
        self.north.describe()
    }
}

/// The `# key = value` block a listing's CSV opens with: the input's metadata, then what
/// the listing was made with, so that the next command reads it without repeating options:
/// `latitude_deg` (where known), `length_unit`, `north_reference` and
/// `grid_convergence_deg` (where known), `datum_elevation_m` and `depth_reference` (where
/// known), and `rounded` (what the CSV rounds, where it does).
pub fn csv_metadata(
    input: &Metadata,
    latitude_deg: Option<f64>,
    edge: &Edge,
    datum: Option<&Datum>,
    rounded: Option<&str>,
) -> Metadata {
    let mut set: Vec<(&str, String)> = Vec::new();
    if let Some(l) = latitude_deg {
        set.push(("latitude_deg", crate::io::number::plain(l)));
    }
    set.push(("length_unit", edge.unit.suffix().into()));
    set.push(("north_reference", edge.north.reference.name().into()));
    if let Some(c) = edge.north.convergence_rad {
        set.push(("grid_convergence_deg", crate::io::number::plain(c.to_degrees())));
    }
    if let Some(d) = datum {
        set.push(("datum_elevation_m", crate::io::number::plain(d.elevation_m)));
        if let Some(r) = &d.reference {
            set.push(("depth_reference", r.clone()));
        }
    }
    if let Some(r) = rounded {
        set.push(("rounded", r.into()));
    }
    input.for_output(&set)
}

/// A latitude in degrees as given, from its radians: the shortest decimal (to 1e-12 deg)
/// whose radians are these, so a latitude of 61.2 deg prints `61.2`, not the
/// `61.20000000000001` that degrees to radians and back gives.
pub fn latitude_deg(latitude_rad: f64) -> f64 {
    let deg = latitude_rad.to_degrees();
    (0..=12)
        .map(|d| crate::io::number::round_fixed(deg, d))
        .find(|r| r.to_radians() == latitude_rad)
        .unwrap_or(deg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::north::NorthReference;

    fn grid(c_deg: f64) -> North {
        North {
            reference: NorthReference::Grid {
                convergence_rad: c_deg.to_radians(),
            },
            convergence_rad: Some(c_deg.to_radians()),
            source: None,
        }
    }

    #[test]
    fn grid_offsets_are_the_true_ones_turned_by_the_convergence() {
        let north = grid(2.0);
        let edge = Edge {
            unit: LengthUnit::Foot,
            north: &north,
        };
        // A course 100 m long on true azimuth 50 deg lies on grid azimuth 48 deg.
        let a = 50f64.to_radians();
        let (n, e) = edge.north_east(100.0 * a.cos(), 100.0 * a.sin());
        let g = 48f64.to_radians();
        let ft = 100.0 / crate::units::FOOT_M;
        assert!(
            (n - ft * g.cos()).abs() < 1e-9 && (e - ft * g.sin()).abs() < 1e-9,
            "{n} {e}"
        );
        assert!((edge.azimuth_deg(a) - 48.0).abs() < 1e-12);
        assert!((edge.azimuth_deg(1f64.to_radians()) - 359.0).abs() < 1e-12);
        assert_eq!(
            (edge.key("md"), edge.rate_key("dls_deg")),
            ("md_ft".into(), "dls_deg_100ft".into())
        );
    }

    #[test]
    fn a_latitude_prints_as_given() {
        for l in [61.2, -33.8688, 0.0, 90.0, 12.345678901234] {
            assert_eq!(latitude_deg(f64::to_radians(l)), l);
        }
    }
}
