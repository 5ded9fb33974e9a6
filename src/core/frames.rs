//! Frames and attitude matrices (docs/METHOD.md sections 2 and 4).
//!
//! Geographic frame G = ENU (east, north, up). Sensor frame F: the rotating frame's
//! axes, z along the probe axis pointing up-hole, the gyro's sensitive axis along x.
//! Matrices are named destination-from-source: `f_from_g` takes G components to F.

use nalgebra::{Matrix3, Vector3};

/// Passive rotation about the third axis: `R3(a) = [[c, s, 0], [-s, c, 0], [0, 0, 1]]`.
pub fn r3(a_rad: f64) -> Matrix3<f64> {
    let (s, c) = a_rad.sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Passive rotation about the first axis: `R1(a) = [[1, 0, 0], [0, c, s], [0, -s, c]]`.
pub fn r1(a_rad: f64) -> Matrix3<f64> {
    let (s, c) = a_rad.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c)
}

/// The sensor-frame matrix `M(A, theta, psi) = R3(psi) R1(theta) R3(-A)` of docs/METHOD.md
/// section 2: takes G (ENU) components to F components.
///
/// # Units
/// `azimuth_rad` A of the down-hole direction, clockwise from north; `inclination_rad`
/// theta from the vertical (0 = vertical, pi/2 horizontal); `toolface_rad` psi, the
/// frame's angle about z, psi = 0 puts +y on the high side. Radians, any range.
///
/// ```
/// use gyrosurvey::core::frames::f_from_g;
/// use nalgebra::Vector3;
/// // A hole inclined 30 deg toward east: gravity (up in ENU) seen by a frame with +y on
/// // the high side has no x component and makes 30 deg with the probe axis z.
/// let n = f_from_g(90f64.to_radians(), 30f64.to_radians(), 0.0) * Vector3::new(0.0, 0.0, 1.0);
/// assert!(n.x.abs() < 1e-15);
/// assert!((n.y - 0.5).abs() < 1e-15 && (n.z - 3f64.sqrt() / 2.0).abs() < 1e-15);
/// ```
pub fn f_from_g(azimuth_rad: f64, inclination_rad: f64, toolface_rad: f64) -> Matrix3<f64> {
    r3(toolface_rad) * r1(inclination_rad) * r3(-azimuth_rad)
}

/// Inclination and toolface from a specific-force measurement in F (paper eq. 1):
/// `n = g (s theta s psi, s theta c psi, c theta)`, so `theta = atan2(sqrt(nx^2 + ny^2), nz)`,
/// `psi = atan2(nx, ny)`.
///
/// # Units
/// Any unit for `n` (only directions matter). Returns `(theta, psi)` in radians,
/// theta in [0, pi], psi in (-pi, pi] (meaningless when theta is 0).
pub fn inclination_toolface(n: &Vector3<f64>) -> (f64, f64) {
    let theta = n.x.hypot(n.y).atan2(n.z);
    let psi = n.x.atan2(n.y);
    (theta, psi)
}

/// The near-vertical attitude matrix `C = R1(mu) R2(nu) R3(Phi)` in active form
/// (docs/METHOD.md section 4, eqs. 10-13): takes body (F) components to G (ENU) components.
/// Rows E, N, U; columns x, y, z.
///
/// # Units
/// `mu_rad`, `nu_rad` small tilts about the G east and the (tilted) north axes;
/// `heading_rad` Phi, the frame heading: with mu = nu = 0 the frame's x axis points
/// `(cos Phi, sin Phi, 0)` in ENU, so a level gyro on x reads `Omega cos(phi) sin(Phi)`.
pub fn g_from_body_small_tilt(mu_rad: f64, nu_rad: f64, heading_rad: f64) -> Matrix3<f64> {
    let (smu, cmu) = mu_rad.sin_cos();
    let (snu, cnu) = nu_rad.sin_cos();
    let (sp, cp) = heading_rad.sin_cos();
    Matrix3::new(
        cnu * cp,
        -cnu * sp,
        snu,
        cmu * sp + smu * snu * cp,
        cmu * cp - smu * snu * sp,
        -cnu * smu,
        smu * sp - cmu * snu * cp,
        smu * cp + cmu * snu * sp,
        cnu * cmu,
    )
}

/// The frame heading Phi of an attitude `g_from_f` (F -> ENU), as defined by
/// [`g_from_body_small_tilt`]: `Phi = atan2(-C[E][y], C[E][x])`. Exact for any tilt that
/// keeps the probe axis off the horizontal; returns radians in [0, 2 pi).
pub fn heading_of(g_from_f: &Matrix3<f64>) -> f64 {
    crate::units::wrap_2pi((-g_from_f[(0, 1)]).atan2(g_from_f[(0, 0)]))
}

/// The active rotation about z by `a_rad`: takes components in a frame turned by `a`
/// about z to components in the unturned frame. With the frame angle f of a carousel,
/// a vector with components `v_k` in the frame at angle f has components
/// `rz_active(f) * v_k` in the housing frame; `rz_active(pi/2) * x = y`, matching
/// `wx(psi + 90) = wy(psi)`.
pub fn rz_active(a_rad: f64) -> Matrix3<f64> {
    r3(-a_rad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::earth::earth_rate_enu_rps;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn assert_rotation(m: &Matrix3<f64>) {
        let e = m * m.transpose() - Matrix3::identity();
        assert!(e.abs().max() < 1e-12, "not orthonormal: {m}");
        assert!((m.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn m_matches_written_out_form() {
        // docs/METHOD.md section 2, rows x, y, z; columns E, N, U.
        let (a, t, p) = (0.3_f64, 0.7_f64, -1.1_f64);
        let (sa, ca) = a.sin_cos();
        let (st, ct) = t.sin_cos();
        let (sp, cp) = p.sin_cos();
        let want = Matrix3::new(
            ca * cp + sa * ct * sp,
            -sa * cp + ca * ct * sp,
            st * sp,
            -ca * sp + sa * ct * cp,
            sa * sp + ca * ct * cp,
            st * cp,
            -sa * st,
            -ca * st,
            ct,
        );
        assert!((f_from_g(a, t, p) - want).abs().max() < 1e-15);
    }

    #[test]
    fn earth_rate_components_match_eq1() {
        // docs/METHOD.md section 2, sign-corrected eq. 1.
        let (a, t, p, phi) = (2.1_f64, 0.4_f64, 0.9_f64, 0.8_f64);
        let w = f_from_g(a, t, p) * earth_rate_enu_rps(phi);
        let om = crate::core::earth::EARTH_RATE_RPS;
        let (sa, ca) = a.sin_cos();
        let (st, ct) = t.sin_cos();
        let (sp, cp) = p.sin_cos();
        let (sf, cf) = phi.sin_cos();
        let wx = om * sf * st * sp - om * cf * (sa * cp - ca * ct * sp);
        let wy = om * sf * st * cp + om * cf * (sa * sp + ca * ct * cp);
        let wz = om * sf * ct - om * cf * st * ca;
        assert!((w - Vector3::new(wx, wy, wz)).abs().max() < 1e-18);
    }

    #[test]
    fn gravity_direction_gives_inclination_and_toolface() {
        let (t, p) = (0.5_f64, 2.5_f64);
        let n = f_from_g(1.0, t, p) * Vector3::new(0.0, 0.0, 9.8);
        let (t2, p2) = inclination_toolface(&n);
        assert!((t2 - t).abs() < 1e-12 && (p2 - p).abs() < 1e-12);
    }

    #[test]
    fn c_heading_convention() {
        let phi = 0.6;
        let c = g_from_body_small_tilt(0.0, 0.0, phi);
        assert!((c.column(0) - Vector3::new(phi.cos(), phi.sin(), 0.0)).norm() < 1e-15);
        assert!((heading_of(&c) - phi).abs() < 1e-15);
    }

    #[test]
    fn vertical_m_and_c_agree() {
        // At theta = 0, M(A, 0, psi) is a pure turn about the vertical with Phi = psi - A.
        let (a, p) = (0.4, 1.3);
        let c = g_from_body_small_tilt(0.0, 0.0, p - a);
        assert!((f_from_g(a, 0.0, p).transpose() - c).abs().max() < 1e-12);
    }

    proptest! {
        #[test]
        fn m_is_a_rotation(a in -7.0..7.0f64, t in 0.0..PI, p in -7.0..7.0f64) {
            assert_rotation(&f_from_g(a, t, p));
        }

        #[test]
        fn c_is_a_rotation(mu in -0.5..0.5f64, nu in -0.5..0.5f64, h in -7.0..7.0f64) {
            assert_rotation(&g_from_body_small_tilt(mu, nu, h));
        }

        #[test]
        fn quarter_turn_moves_y_to_x(a in -7.0..7.0f64, t in 0.0..PI, p in -7.0..7.0f64, phi in -1.5..1.5f64) {
            // wx(psi + 90) = wy(psi), wx(psi + 180) = -wx(psi) (docs/METHOD.md section 2).
            let w = earth_rate_enu_rps(phi);
            let w0 = f_from_g(a, t, p) * w;
            let w90 = f_from_g(a, t, p + FRAC_PI_2) * w;
            let w180 = f_from_g(a, t, p + PI) * w;
            prop_assert!((w90.x - w0.y).abs() < 1e-17);
            prop_assert!((w180.x + w0.x).abs() < 1e-17);
            // The frame turns about z: the z component does not change.
            prop_assert!((w90.z - w0.z).abs() < 1e-17);
            // And the frame turn is the active rotation about z.
            let turned = rz_active(FRAC_PI_2).transpose() * w0;
            prop_assert!((turned - w90).norm() < 1e-17);
        }

        #[test]
        fn attitude_round_trip(a in 0.0..6.2f64, t in 0.01..3.1f64, p in -3.1..3.1f64) {
            // theta, psi come back from gravity; A from the matrix's z row.
            let m = f_from_g(a, t, p);
            let (t2, p2) = inclination_toolface(&(m * Vector3::z()));
            prop_assert!((t2 - t).abs() < 1e-9);
            prop_assert!(crate::units::wrap_pi(p2 - p).abs() < 1e-9);
            let a2 = crate::units::wrap_2pi((-m[(2, 0)]).atan2(-m[(2, 1)]));
            prop_assert!(crate::units::wrap_pi(a2 - a).abs() < 1e-9);
        }

        #[test]
        fn small_tilt_from_accelerometers(mu in -0.05..0.05f64, nu in -0.05..0.05f64, h in -3.1..3.1f64) {
            // sin mu = (nx sPhi + ny cPhi)/g, sin nu = (-nx cPhi + ny sPhi)/(g cmu)  (section 9 item 3)
            let c = g_from_body_small_tilt(mu, nu, h);
            let g = 9.81;
            let n = c.transpose() * Vector3::new(0.0, 0.0, g);
            let (sh, ch) = h.sin_cos();
            prop_assert!(((n.x * sh + n.y * ch) / g - mu.sin()).abs() < 1e-12);
            prop_assert!(((-n.x * ch + n.y * sh) / (g * mu.cos()) - nu.sin()).abs() < 1e-12);
            prop_assert!((n.z - g * mu.cos() * nu.cos()).abs() < 1e-12);
        }
    }
}
