//! The earth model: rotation rate and normal gravity.

use nalgebra::Vector3;

/// Earth's sidereal rotation rate, rad/s. Source: WGS-84 (NIMA TR8350.2), 7.292115e-5 rad/s
/// = 15.041067 deg/h (docs/METHOD.md section 2).
pub const EARTH_RATE_RPS: f64 = 7.292115e-5;

/// WGS-84 normal gravity on the ellipsoid by the Somigliana formula, m/s^2.
///
/// # Units
/// `latitude_rad` geodetic latitude in radians, north positive, [-pi/2, pi/2].
/// Returns m/s^2 (9.7803 at the equator, 9.8322 at the poles).
///
/// Source: NIMA TR8350.2 (2000), eq. 4-1: g = g_e (1 + k sin^2 phi) / sqrt(1 - e^2 sin^2 phi)
/// with g_e = 9.7803253359, k = 0.00193185265241, e^2 = 0.00669437999013.
///
/// ```
/// use gyrosurvey::core::earth::normal_gravity_mps2;
/// assert!((normal_gravity_mps2(0.0) - 9.7803253359).abs() < 1e-10);
/// assert!((normal_gravity_mps2(60f64.to_radians()) - 9.8191770).abs() < 1e-6);
/// ```
pub fn normal_gravity_mps2(latitude_rad: f64) -> f64 {
    const G_E: f64 = 9.780_325_335_9;
    const K: f64 = 0.001_931_852_652_41;
    const E2: f64 = 0.006_694_379_990_13;
    let s2 = latitude_rad.sin().powi(2);
    G_E * (1.0 + K * s2) / (1.0 - E2 * s2).sqrt()
}

/// The earth-rate vector in the geographic frame G = ENU, rad/s:
/// `Omega * (0, cos phi, sin phi)` (docs/METHOD.md section 2).
pub fn earth_rate_enu_rps(latitude_rad: f64) -> Vector3<f64> {
    Vector3::new(
        0.0,
        EARTH_RATE_RPS * latitude_rad.cos(),
        EARTH_RATE_RPS * latitude_rad.sin(),
    )
}

/// Horizontal earth rate Omega cos(phi), rad/s: the magnitude that a level pair of
/// orthogonal gyro readings must show (the earth-rate check).
pub fn horizontal_earth_rate_rps(latitude_rad: f64) -> f64 {
    EARTH_RATE_RPS * latitude_rad.cos()
}

/// The site of a survey: where the earth rate and gravity come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Geodetic latitude, rad, north positive.
    pub latitude_rad: f64,
    /// Local gravity magnitude, m/s^2 (normal gravity unless the log gives `gravity_mps2`).
    pub gravity_mps2: f64,
}

impl Site {
    /// A site at `latitude_rad` with WGS-84 normal gravity.
    pub fn at_latitude(latitude_rad: f64) -> Self {
        Site {
            latitude_rad,
            gravity_mps2: normal_gravity_mps2(latitude_rad),
        }
    }

    pub fn earth_rate_enu_rps(&self) -> Vector3<f64> {
        earth_rate_enu_rps(self.latitude_rad)
    }

    pub fn horizontal_earth_rate_rps(&self) -> f64 {
        horizontal_earth_rate_rps(self.latitude_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn somigliana_reference_values() {
        // NIMA TR8350.2 table 3.4: equatorial 9.7803253359, polar 9.8321849378 m/s^2.
        assert!((normal_gravity_mps2(0.0) - 9.780_325_335_9).abs() < 1e-10);
        assert!((normal_gravity_mps2(std::f64::consts::FRAC_PI_2) - 9.832_184_937_8).abs() < 1e-9);
        // Increasing from equator to pole, 9.8062 m/s^2 at 45 deg to five digits.
        assert!((normal_gravity_mps2(45f64.to_radians()) - 9.8062).abs() < 5e-5);
        assert!(normal_gravity_mps2(0.5) < normal_gravity_mps2(0.6));
        assert_eq!(normal_gravity_mps2(-0.6), normal_gravity_mps2(0.6));
    }

    #[test]
    fn earth_rate_vector_length() {
        let w = earth_rate_enu_rps(0.7);
        assert!((w.norm() - EARTH_RATE_RPS).abs() < 1e-18);
        assert_eq!(w.x, 0.0);
    }
}
