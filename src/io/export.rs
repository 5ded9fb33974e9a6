//! What the industry exports ([`crate::io::las`], [`crate::io::witsml`]) are written from: a
//! computed trajectory in the stations file's length unit, with the well's identification
//! and how the trajectory was computed (docs/EXPORTS.md).

use crate::core::trajectory::Method;
use crate::io::meta::Metadata;
use crate::io::stations_file::LengthUnit;

/// Who and where a well is: the identification the LAS `~Well` section and the WITSML
/// trajectory header carry. Every item is optional; a writer leaves out (or blanks) what is
/// not known.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WellInfo {
    pub company: Option<String>,
    pub well: Option<String>,
    pub wellbore: Option<String>,
    pub field: Option<String>,
    pub location: Option<String>,
    pub province: Option<String>,
    pub country: Option<String>,
    pub service_company: Option<String>,
    pub date: Option<String>,
    pub uwi: Option<String>,
    pub api: Option<String>,
}

impl WellInfo {
    /// The metadata keys a stations file names the items with (`# well = ...`), in the
    /// order of the fields.
    pub const KEYS: [&'static str; 11] = [
        "company",
        "well",
        "wellbore",
        "field",
        "location",
        "province",
        "country",
        "service_company",
        "date",
        "uwi",
        "api",
    ];

    /// Every item beside its metadata key.
    fn items_mut(&mut self) -> [(&'static str, &mut Option<String>); 11] {
        let [k0, k1, k2, k3, k4, k5, k6, k7, k8, k9, k10] = Self::KEYS;
        [
            (k0, &mut self.company),
            (k1, &mut self.well),
            (k2, &mut self.wellbore),
            (k3, &mut self.field),
            (k4, &mut self.location),
            (k5, &mut self.province),
            (k6, &mut self.country),
            (k7, &mut self.service_company),
            (k8, &mut self.date),
            (k9, &mut self.uwi),
            (k10, &mut self.api),
        ]
    }

    /// The items a file's metadata gives (blank values count as absent).
    pub fn from_metadata(meta: &Metadata) -> WellInfo {
        let mut info = WellInfo::default();
        for (key, item) in info.items_mut() {
            *item = meta.get(key).map(str::trim).filter(|v| !v.is_empty()).map(String::from);
        }
        info
    }

    /// `self` with every item `over` gives replacing its own (the command line over the file).
    pub fn overridden_by(mut self, mut over: WellInfo) -> WellInfo {
        for ((_, mine), (_, theirs)) in self.items_mut().into_iter().zip(over.items_mut()) {
            if let Some(v) = theirs.take().filter(|v| !v.trim().is_empty()) {
                *mine = Some(v);
            }
        }
        self
    }
}

/// One station of an export, in the export's length unit.
///
/// # Units
/// `md`, `north`, `east`, `tvd`, `vsec`: the export's [`LengthUnit`]; inclination and
/// azimuth in degrees (azimuth clockwise from true north, [0, 360)); `dls` in deg/30 m for
/// metres, deg/100 ft for feet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportStation {
    pub md: f64,
    pub inclination_deg: f64,
    pub azimuth_deg: f64,
    pub north: f64,
    pub east: f64,
    pub tvd: f64,
    pub dls: f64,
    pub vsec: f64,
    /// `--budget`: sigma TVD, lateral, high side, ellipse semi-major and semi-minor (the
    /// length unit, 1 sigma) and the major axis's azimuth (deg, [0, 180)), in the order of
    /// [`crate::io::error_model::sigma_names`].
    pub sigma: Option<[f64; 6]>,
}

/// The point the trajectory starts from.
///
/// # Units
/// The export's length unit; TVD positive down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TieInPoint {
    pub md: f64,
    pub north: f64,
    pub east: f64,
    pub tvd: f64,
    /// False for the implied tie-on without `--tie-in`: vertical from MD 0 at the origin.
    pub given: bool,
    /// A full tie-on's inclination and azimuth, deg; None: a given tie-in takes the first
    /// station's direction.
    pub direction_deg: Option<(f64, f64)>,
}

/// A computed trajectory ready to export.
#[derive(Debug, Clone, Copy)]
pub struct TrajectoryExport<'a> {
    pub well: &'a WellInfo,
    /// `true` or `grid`: the north the azimuths and offsets refer to.
    pub north_reference: &'static str,
    /// # Units
    /// Degrees, the bearing of grid north clockwise from true north, where known.
    pub grid_convergence_deg: Option<f64>,
    pub unit: LengthUnit,
    pub method: Method,
    /// # Units
    /// Degrees clockwise from north.
    pub vs_azimuth_deg: f64,
    pub tie_in: TieInPoint,
    /// # Units
    /// Degrees, north positive; None where neither the command line nor the file gives it.
    pub latitude_deg: Option<f64>,
    /// The error model of the sigma columns (`--budget`), by name.
    pub error_model: Option<&'a str>,
    /// The stations file the trajectory was computed from (as named on the command line).
    pub source: &'a str,
    pub stations: &'a [ExportStation],
}

impl TrajectoryExport<'_> {
    /// Whether the stations carry the `--budget` sigma columns (all of them or none).
    pub fn has_sigma(&self) -> bool {
        self.stations.first().is_some_and(|s| s.sigma.is_some())
    }

    /// The well's name: the given one, else the stations file's stem (WITSML requires one).
    pub fn well_name(&self) -> String {
        self.well.well.clone().unwrap_or_else(|| self.source_stem())
    }

    /// The stations file's name without its directory and `.csv`: `demo-point.stations`.
    pub fn source_stem(&self) -> String {
        let name = std::path::Path::new(self.source)
            .file_name()
            .map_or_else(|| self.source.to_string(), |n| n.to_string_lossy().into_owned());
        name.strip_suffix(".csv").unwrap_or(&name).to_string()
    }
}

/// The calculation method as the industry names it (WITSML's `TrajStnCalcAlgorithm`, also
/// the LAS `~Parameter` `METH` value).
pub fn method_label(method: Method) -> &'static str {
    match method {
        Method::MinimumCurvature => "minimum curvature",
        Method::BalancedTangential => "balanced tangential",
        Method::RadiusOfCurvature => "radius of curvature",
    }
}

/// The dogleg severity's course length as exports spell it: `30m`, or `100ft`.
pub fn dls_course(unit: LengthUnit) -> &'static str {
    match unit {
        LengthUnit::Metre => "30m",
        LengthUnit::Foot => "100ft",
    }
}

/// `x` with `decimals` places, `-0.000` written as `0.000`; None when not finite.
pub fn fixed(x: f64, decimals: usize) -> Option<String> {
    x.is_finite().then(|| crate::io::number::fixed(x, decimals))
}

/// Decimals of the exported numbers: those of the CSV output (0.1 mm or 0.0001 ft for
/// lengths, 1e-6 deg for angles, 1e-4 of the DLS unit), so that an export reads back to
/// the CSV's values.
pub const LENGTH_DECIMALS: usize = 4;
pub const ANGLE_DECIMALS: usize = 6;
pub const DLS_DECIMALS: usize = 4;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_line_overrides_the_file() {
        let meta = Metadata {
            kind: None,
            entries: vec![
                ("well".into(), "A-1".into()),
                ("field".into(), "  ".into()),
                ("uwi".into(), "100/01".into()),
            ],
        };
        let file = WellInfo::from_metadata(&meta);
        assert_eq!(file.well.as_deref(), Some("A-1"));
        assert_eq!(file.field, None);
        let over = WellInfo {
            well: Some("A-2".into()),
            company: Some("ACME".into()),
            ..WellInfo::default()
        };
        let both = file.overridden_by(over);
        assert_eq!(both.well.as_deref(), Some("A-2"));
        assert_eq!(both.company.as_deref(), Some("ACME"));
        assert_eq!(both.uwi.as_deref(), Some("100/01"));
    }

    #[test]
    fn fixed_numbers_have_no_negative_zero() {
        assert_eq!(fixed(-0.00001, 4).as_deref(), Some("0.0000"));
        assert_eq!(fixed(-1.25, 1).as_deref(), Some("-1.2"));
        assert_eq!(fixed(12.0, 2).as_deref(), Some("12.00"));
        assert_eq!(fixed(f64::NAN, 2), None);
    }
}
