//! Least-squares compassing over all frame positions (METHOD.md section 4, last part).
//!
//! The frame of position 1 (F1) is the reference. Each position k is F1 turned about z by
//! its measured frame angle d_k (from the frame-angle sensor; the nominal 90-degree steps
//! where there is none), so the gyro axis at position k is `a_k = Rz(d_k) a` in F1, and
//! the accelerometers of all positions, turned back into F1 and weighted so the four
//! directions count equally, give the up direction `u` in F1 (their x and y biases cancel).
//!
//! With a horizontal basis (h1, h2) of F1 (perpendicular to u), north is
//! `N = cos(alpha) h1 + sin(alpha) h2` and the earth rate `Omega cphi N + Omega sphi u`, so
//! the reading of position k at time t_k is
//!
//! ```text
//! w_k = Omega sphi (a_k . u) + Omega cphi (cos(alpha) a_k.h1 + sin(alpha) a_k.h2) + dw0 + dw1 (t_k - t_1)
//! ```
//!
//! The heading alpha and the drift terms dw0, dw1 are fitted by Gauss-Newton (three
//! unknowns, five equations), started from the linear fit that frees the horizontal
//! earth rate's magnitude (four unknowns: `P = Omega cphi cos(alpha)`, `Q = ... sin`),
//! whose magnitude is the earth-rate check. Knowing the magnitude is what keeps the fit
//! good where eq. (7) degrades (high inclination): it fuses (5) and (7). There is no
//! division by sin(theta) or cos(theta): vertical stations are solved the same way.

use super::{angles_of, gravity_in_f1, mean_gravity, relative_frame_angles, CompassOptions, Estimate, Formula};
use crate::core::earth::{Site, EARTH_RATE_RPS};
use crate::core::frames::rz_active;
use crate::core::sample::PositionMean;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

pub(crate) fn solve(positions: &[PositionMean], site: &Site, opts: &CompassOptions) -> Result<Estimate, String> {
    if positions.len() < 4 {
        return Err(format!(
            "least squares needs at least four frame positions for its four unknowns; this station has {}",
            positions.len()
        ));
    }
    let rel = relative_frame_angles(positions);
    let n = gravity_in_f1(positions, &rel);
    let g = n.norm();
    if !g.is_finite() || g <= 0.0 {
        return Err("no gravity measured (accelerometers read zero)".into());
    }
    let u = n / g;
    // The F1 axis closest to horizontal spans the reference direction h1: it never
    // degenerates (at least one axis is at 54.7 deg or more from the vertical).
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let b = axes
        .iter()
        .map(|a| a - u * a.dot(&u))
        .max_by(|p, q| p.norm().total_cmp(&q.norm()))
        .unwrap_or_else(Vector3::x);
    let h1 = b.normalize();
    let h2 = u.cross(&h1);

    let (sphi, cphi) = site.latitude_rad.sin_cos();
    let h = EARTH_RATE_RPS * cphi;
    let t1 = positions[0].t_s;
    let mut p = Vec::with_capacity(positions.len());
    let mut q = Vec::with_capacity(positions.len());
    let mut r = Vec::with_capacity(positions.len());
    let mut dt = Vec::with_capacity(positions.len());
    for (pos, d) in positions.iter().zip(&rel) {
        let a = rz_active(*d) * opts.gyro_axis;
        p.push(a.dot(&h1));
        q.push(a.dot(&h2));
        r.push(pos.gyro_rps - EARTH_RATE_RPS * sphi * a.dot(&u));
        dt.push(pos.t_s - t1);
    }
    // Without a spread of times (a summary with no times) the drift is not observable.
    // Times are scaled by their span so that the normal equations stay well conditioned.
    let span = dt.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let with_drift = span > 1e-9;
    let tau: Vec<f64> = dt.iter().map(|x| if with_drift { x / span } else { 0.0 }).collect();

    // The linear fit with a free magnitude (unknowns P, Q, dw0, dw1 * span): the start,
    // and the earth-rate check. Rates are scaled by h so every unknown is of order 1.
    let lin = normal_solve::<4>(p.len(), with_drift, |k| ([p[k], q[k], 1.0, tau[k]], r[k] / h))
        .ok_or("least squares failed: the positions do not determine the earth rate")?;
    let (p_lin, q_lin) = (lin[0] * h, lin[1] * h);
    let mut alpha = q_lin.atan2(p_lin);
    let mut dw0 = lin[2] * h;
    let mut dw1 = if with_drift { lin[3] * h / span } else { 0.0 };

    // Gauss-Newton on (alpha, dw0, dw1) with the magnitude known.
    for _ in 0..50 {
        let (sa, ca) = alpha.sin_cos();
        let step = normal_solve::<3>(p.len(), with_drift, |k| {
            let model = h * (ca * p[k] + sa * q[k]) + dw0 + dw1 * dt[k];
            ([-sa * p[k] + ca * q[k], 1.0, tau[k]], (r[k] - model) / h)
        })
        .ok_or("least squares failed: the positions do not determine the heading")?;
        alpha += step[0];
        dw0 += step[1] * h;
        if with_drift {
            dw1 += step[2] * h / span;
        }
        if step[0].abs() < 1e-13 {
            break;
        }
    }
    if !alpha.is_finite() {
        return Err("least squares did not converge".into());
    }
    let north = alpha.cos() * h1 + alpha.sin() * h2;
    let east = north.cross(&u);
    let g_from_f1 = Matrix3::from_rows(&[east.transpose(), north.transpose(), u.transpose()]);
    let (inclination, azimuth, heading) = angles_of(&g_from_f1);
    let omega_f1 = h * north + EARTH_RATE_RPS * sphi * u;
    Ok(Estimate {
        g_from_f1,
        inclination_rad: inclination,
        azimuth_rad: azimuth,
        heading_rad: heading,
        toolface_rad: crate::units::wrap_2pi(u.x.atan2(u.y)),
        wx1_rps: omega_f1.x,
        wx2_rps: omega_f1.y,
        bias_rps: dw0,
        drift_rps_per_s: dw1,
        earth_rate_rps: p_lin.hypot(q_lin),
        gravity_mps2: mean_gravity(positions),
        formula: Formula::Lsq,
    })
}

/// Solves the least-squares problem with rows `row(k) = (a_k, b_k)`, `k < rows`, by its
/// normal equations (N unknowns, Cholesky). The last unknown is the drift; without one
/// it is pinned to 0. The callers scale every column to order 1, which keeps the normal
/// equations as well conditioned as the problem itself. None when singular.
fn normal_solve<const N: usize>(
    rows: usize,
    with_drift: bool,
    row: impl Fn(usize) -> ([f64; N], f64),
) -> Option<SVector<f64, N>> {
    let mut ata = SMatrix::<f64, N, N>::zeros();
    let mut atb = SVector::<f64, N>::zeros();
    for k in 0..rows {
        let (a, b) = row(k);
        let a = SVector::<f64, N>::from(a);
        ata += a * a.transpose();
        atb += a * b;
    }
    if !with_drift {
        ata[(N - 1, N - 1)] = 1.0;
        atb[N - 1] = 0.0;
    }
    ata.cholesky().map(|c| c.solve(&atb))
}
