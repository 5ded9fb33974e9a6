//! `--north true|grid` and where the grid convergence comes from (docs/CLI.md "North
//! reference"): `--grid-convergence-deg`, else the UTM convergence at the site
//! (`--longitude-deg` or metadata `longitude_deg`, `--utm-zone` or metadata `utm_zone`, else
//! the longitude's standard zone; the latitude as the command takes it), else metadata
//! `grid_convergence_deg`.

pub use crate::core::north::North;
use crate::core::north::{utm_convergence_rad, utm_zone_of, NorthReference};
use crate::io::meta::Metadata;
use anyhow::Result;

/// The north reference's options, shared by the commands that list azimuths.
#[derive(Debug, Clone, clap::Args)]
pub struct NorthArgs {
    /// The north the output's azimuths and north/east offsets refer to.
    #[arg(long, value_enum, default_value_t = NorthArg::True)]
    pub north: NorthArg,
    /// Grid convergence, deg: the bearing of grid north clockwise from true north (positive
    /// where grid north lies east of true north).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = super::values::metadata_range("grid_convergence_deg"))]
    pub grid_convergence_deg: Option<f64>,
    /// The site's longitude, deg east (for the UTM convergence; else metadata `longitude_deg`).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true, value_parser = super::values::metadata_range("longitude_deg"))]
    pub longitude_deg: Option<f64>,
    /// The UTM zone of the grid, 1 to 60 (else metadata `utm_zone`, else the longitude's).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=60))]
    pub utm_zone: Option<u8>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum NorthArg {
    True,
    Grid,
}

impl NorthArgs {
    /// The north reference for an input with `metadata` (named `file` in errors) at
    /// `latitude_deg` (where the command knows it).
    ///
    /// # Errors
    /// `--north grid` with no way to find the convergence (a usage error: exit 2); a
    /// metadata value out of its range.
    pub fn resolve(&self, metadata: &Metadata, file: &str, latitude_deg: Option<f64>) -> Result<North> {
        let found = self.convergence(metadata, file, latitude_deg)?;
        let (convergence_rad, source) = match found {
            Some((c, s)) => (Some(c), Some(s)),
            None => (None, None),
        };
        let reference = match (self.north, convergence_rad) {
            (NorthArg::True, _) => NorthReference::True,
            (NorthArg::Grid, Some(c)) => NorthReference::Grid { convergence_rad: c },
            (NorthArg::Grid, None) => {
                return Err(super::values::usage(format!(
                    "--north grid: no grid convergence for {file}: give --grid-convergence-deg, or the site's \
                     longitude (--longitude-deg or metadata longitude_deg) with its latitude for the UTM \
                     convergence (--utm-zone or metadata utm_zone, else the longitude's zone)"
                )))
            }
        };
        Ok(North {
            reference,
            convergence_rad,
            source,
        })
    }

    fn convergence(&self, metadata: &Metadata, file: &str, latitude_deg: Option<f64>) -> Result<Option<(f64, String)>> {
        if let Some(g) = self.grid_convergence_deg {
            return Ok(Some((g.to_radians(), "--grid-convergence-deg".into())));
        }
        let longitude = match self.longitude_deg {
            Some(l) => Some(l),
            None => metadata.get_f64("longitude_deg", file)?,
        };
        if let (Some(lon), Some(lat)) = (longitude, latitude_deg) {
            let zone = match self.utm_zone {
                Some(z) => Some(z),
                None => match metadata.get_f64("utm_zone", file)? {
                    Some(z) if z.fract() == 0.0 => Some(z as u8),
                    Some(z) => anyhow::bail!("{file}: metadata utm_zone = {z} is not a whole zone number (1 to 60)"),
                    None => utm_zone_of(lon),
                },
            };
            if let Some(z) = zone {
                return match utm_convergence_rad(lat, lon, z) {
                    Some(c) => Ok(Some((
                        c,
                        format!("UTM zone {z} (WGS-84) at latitude {lat} deg, longitude {lon} deg"),
                    ))),
                    None => anyhow::bail!(
                        "{file}: no UTM convergence for latitude {lat} deg, longitude {lon} deg in zone {z} \
                         (beyond the UTM band, 80 S to 84 N, or more than 21 deg from the zone's central meridian)"
                    ),
                };
            }
        }
        Ok(metadata
            .get_f64("grid_convergence_deg", file)?
            .map(|g| (g.to_radians(), "the input's grid_convergence_deg".into())))
    }
}
