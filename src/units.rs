//! Unit conversions at the edges. Inside the crate everything is SI (radians, rad/s,
//! m/s^2, metres, seconds); files and people speak degrees, deg/h and g.

/// Standard gravity, the value of "1 g" used by the accelerometer files (`_g` columns).
/// Source: CGPM 1901, exact.
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;

/// One international foot in metres (exact, 1959 agreement).
pub const FOOT_M: f64 = 0.3048;

/// deg/h -> rad/s.
pub const RPS_PER_DPH: f64 = std::f64::consts::PI / 180.0 / 3600.0;

#[inline]
pub fn dph_to_rps(x_dph: f64) -> f64 {
    x_dph * RPS_PER_DPH
}

#[inline]
pub fn rps_to_dph(x_rps: f64) -> f64 {
    x_rps / RPS_PER_DPH
}

#[inline]
pub fn g_to_mps2(x_g: f64) -> f64 {
    x_g * STANDARD_GRAVITY_MPS2
}

#[inline]
pub fn mps2_to_g(x_mps2: f64) -> f64 {
    x_mps2 / STANDARD_GRAVITY_MPS2
}

/// deg/sqrt(h) (angle random walk as gyro data sheets give it) -> rad/sqrt(s).
#[inline]
pub fn dprh_to_rprs(x_dprh: f64) -> f64 {
    x_dprh.to_radians() / 60.0
}

/// rad/sqrt(s) -> deg/sqrt(h).
#[inline]
pub fn rprs_to_dprh(x_rprs: f64) -> f64 {
    x_rprs.to_degrees() * 60.0
}

/// Wraps an angle in radians to [0, 2 pi) (the azimuth and heading range).
#[inline]
pub fn wrap_2pi(a_rad: f64) -> f64 {
    let t = a_rad.rem_euclid(std::f64::consts::TAU);
    // rem_euclid can return exactly TAU for tiny negative inputs.
    if t >= std::f64::consts::TAU {
        0.0
    } else {
        t
    }
}

/// Wraps an angle in radians to [-pi, pi) (differences of angles).
#[inline]
pub fn wrap_pi(a_rad: f64) -> f64 {
    let t = (a_rad + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU);
    t - std::f64::consts::PI
}

/// Wraps an angle in degrees to [0, 360).
#[inline]
pub fn wrap_360(a_deg: f64) -> f64 {
    wrap_2pi(a_deg.to_radians()).to_degrees() % 360.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn earth_rate_in_dph() {
        // 7.292115e-5 rad/s is 15.041067 deg/h (docs/METHOD.md section 2).
        assert!((rps_to_dph(7.292115e-5) - 15.041067).abs() < 1e-5);
    }

    #[test]
    fn arw_round_trip() {
        assert!((rprs_to_dph_roundtrip(0.01) - 0.01).abs() < 1e-15);
    }

    fn rprs_to_dph_roundtrip(x: f64) -> f64 {
        rprs_to_dprh(dprh_to_rprs(x))
    }

    #[test]
    fn wraps() {
        assert_eq!(wrap_2pi(-1e-300), 0.0);
        assert!((wrap_pi(3.0 * std::f64::consts::PI) + std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_360(-90.0) - 270.0).abs() < 1e-12);
        assert!(wrap_360(-1e-14) < 360.0);
    }
}
