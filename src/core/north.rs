//! North references: true north, which a gyro finds, and grid north, the y axis of a map
//! projection; the grid convergence between them.
//!
//! # Conventions
//! The grid convergence `gamma` is the bearing of grid north measured clockwise from true
//! north: positive where grid north lies east of true north (in the northern hemisphere,
//! east of the zone's central meridian). A grid azimuth is the true azimuth less the
//! convergence: `A_grid = A_true - gamma`. Local north and east offsets in the grid frame
//! are the true ones turned by `-gamma` about the vertical; they are not multiplied by the
//! projection's scale factor (the listing's offsets are lengths along the hole, as every
//! survey listing gives them).
//!
//! The UTM convergence comes from `geo3d`'s transverse Mercator (Krüger's series to eighth
//! order, Karney 2011, ported from GeographicLib; WGS-84, k0 = 0.9996), accurate to far
//! below a survey's resolution.

/// The north the azimuths of an output are referred to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NorthReference {
    /// True (geographic) north: the gyro's own.
    True,
    /// Grid north, `convergence_rad` east of true north (module doc).
    Grid { convergence_rad: f64 },
}

impl NorthReference {
    /// The angle subtracted from a true azimuth: 0 for true north, the convergence for grid.
    pub fn offset_rad(self) -> f64 {
        match self {
            NorthReference::True => 0.0,
            NorthReference::Grid { convergence_rad } => convergence_rad,
        }
    }

    /// A true azimuth (rad) in this north, deg in [0, 360).
    pub fn azimuth_deg(self, true_rad: f64) -> f64 {
        crate::units::wrap_360((true_rad - self.offset_rad()).to_degrees())
    }

    /// True north and east offsets in this north: turned by minus the convergence about
    /// the vertical (module doc), in the unit they come in.
    pub fn north_east(self, north: f64, east: f64) -> (f64, f64) {
        match self {
            NorthReference::True => (north, east),
            NorthReference::Grid { convergence_rad: c } => {
                let (s, k) = c.sin_cos();
                (north * k + east * s, east * k - north * s)
            }
        }
    }

    /// `true` or `grid`, as outputs name it.
    pub fn name(self) -> &'static str {
        match self {
            NorthReference::True => "true",
            NorthReference::Grid { .. } => "grid",
        }
    }
}

/// The resolved north reference and how the convergence was found.
#[derive(Debug, Clone, PartialEq)]
pub struct North {
    pub reference: NorthReference,
    /// The grid convergence, rad, where one is known (also under true north, stated).
    pub convergence_rad: Option<f64>,
    /// Where it came from (`--grid-convergence-deg`, `UTM zone 31 at 60.0 N, 3.5 E`, ...).
    pub source: Option<String>,
}

impl North {
    /// The north reference and the convergence in words: `true north`, `true north (grid
    /// convergence 1.2345 deg)`, `grid north (convergence 1.2345 deg, SOURCE)`.
    pub fn describe(&self) -> String {
        match (self.reference, self.convergence_rad) {
            (NorthReference::True, None) => "true north".into(),
            (NorthReference::True, Some(c)) => format!("true north (grid convergence {:.4} deg)", c.to_degrees()),
            (NorthReference::Grid { convergence_rad }, _) => format!(
                "grid north (convergence {:.4} deg, {})",
                convergence_rad.to_degrees(),
                self.source.as_deref().unwrap_or("")
            ),
        }
    }

    /// True north with no convergence known (a listing that offers no `--north`).
    pub fn true_north() -> North {
        North {
            reference: NorthReference::True,
            convergence_rad: None,
            source: None,
        }
    }
}

/// The UTM grid convergence at a site in UTM zone `zone` (1 to 60, central meridian
/// `6 zone - 183` deg), WGS-84.
///
/// # Units
/// Degrees in (latitude north positive, longitude east positive), radians out (module doc's
/// sign). None for a zone outside 1..=60, a latitude beyond the UTM band (80 S to 84 N), a
/// non-finite value, or a site more than 3.5 zone widths (21 deg of longitude) from the
/// zone's central meridian, where the projection is not used.
pub fn utm_convergence_rad(latitude_deg: f64, longitude_deg: f64, zone: u8) -> Option<f64> {
    if !(1..=60).contains(&zone) || !latitude_deg.is_finite() || !longitude_deg.is_finite() {
        return None;
    }
    if !(-80.0..=84.0).contains(&latitude_deg) {
        return None;
    }
    let cm = 6.0 * f64::from(zone) - 183.0;
    let dlon = crate::units::wrap_pi((longitude_deg - cm).to_radians()).to_degrees();
    if dlon.abs() > 21.0 {
        return None;
    }
    let p = geo3d::TransverseMercator::UTM.forward(cm, geo3d::Geodetic::new(latitude_deg, longitude_deg, 0.0));
    p.convergence_deg.is_finite().then(|| p.convergence_deg.to_radians())
}

/// The standard UTM zone of a site (the 6-degree zone of its longitude, without the Norway
/// and Svalbard exceptions, which a site names by `utm_zone` if it uses them).
pub fn utm_zone_of(longitude_deg: f64) -> Option<u8> {
    if !longitude_deg.is_finite() {
        return None;
    }
    let lon = crate::units::wrap_pi(longitude_deg.to_radians()).to_degrees();
    let z = ((lon + 180.0) / 6.0).floor() as i64 + 1;
    u8::try_from(z.clamp(1, 60)).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values computed independently with pyproj 3 (PROJ's `utm` with `ellps=WGS84`,
    /// `get_factors(lon, lat).meridian_convergence`, deg; pyproj 3.7.2, PROJ 9.5.1): the
    /// site (latitude, longitude), its zone, gamma. They span both hemispheres, both sides of
    /// a central meridian, the UTM band's edges and a site one zone off its own.
    #[rustfmt::skip]
    const PYPROJ: [(f64, f64, u8, f64); 12] = [
    (60.00, 3.50, 31, 0.43301546377872635),
    (61.20, 7.00, 32, -1.7527793308992659),
    (61.20, 1.00, 31, -1.752779330894302),
    (-33.87, 151.21, 56, 0.9978126130586359),
    (29.76, -95.37, 15, -1.1769058071458374),
    (57.15, -2.09, 30, 0.7645041609686533),
    (70.30, -148.40, 6, -1.3180886366755125),
    (0.50, 2.00, 31, -0.008727439616517094),
    (-45.00, 169.50, 59, 1.0607825686167136),
    (84.00, -176.00, 1, 0.9945229988969585),
    (-80.00, 178.00, 60, -0.9848107699441591),
    (26.00, 49.50, 39, -0.6576800924908593),
    ];

    #[test]
    fn utm_convergence_matches_an_independent_projection() {
        for (lat, lon, zone, want_deg) in PYPROJ {
            let got = utm_convergence_rad(lat, lon, zone).unwrap().to_degrees();
            assert!(
                (got - want_deg).abs() < 1e-9,
                "lat {lat} lon {lon} zone {zone}: {got} vs {want_deg}"
            );
        }
        // The sign: east of the central meridian in the north, grid north lies east of true
        // north (positive); about (lon - cm) sin(lat) near the meridian.
        let g = utm_convergence_rad(45.0, 10.0, 32).unwrap().to_degrees();
        assert!(g > 0.0 && (g - 1.0 * 45f64.to_radians().sin()).abs() < 0.01, "{g}");
        assert_eq!(utm_convergence_rad(45.0, 9.0, 32), Some(0.0));
        // Outside the projection's use: none.
        assert_eq!(utm_convergence_rad(85.0, 9.0, 32), None);
        assert_eq!(utm_convergence_rad(45.0, 40.0, 32), None);
        assert_eq!(utm_convergence_rad(45.0, 9.0, 0), None);
        assert_eq!(utm_convergence_rad(45.0, 9.0, 61), None);
    }

    #[test]
    fn the_zone_of_a_longitude() {
        assert_eq!(utm_zone_of(3.5), Some(31));
        assert_eq!(utm_zone_of(-180.0), Some(1));
        assert_eq!(utm_zone_of(179.99), Some(60));
        assert_eq!(utm_zone_of(-95.37), Some(15));
        assert_eq!(utm_zone_of(f64::NAN), None);
    }

    #[test]
    fn grid_azimuth_is_true_less_the_convergence() {
        let grid = NorthReference::Grid { convergence_rad: 0.02 };
        assert_eq!(grid.offset_rad(), 0.02);
        assert_eq!(NorthReference::True.offset_rad(), 0.0);
        assert_eq!((grid.name(), NorthReference::True.name()), ("grid", "true"));
    }
}
