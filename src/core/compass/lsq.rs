//! Least-squares compassing over all frame positions (docs/METHOD.md section 4, last part).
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
//! The heading alpha and the drift terms dw0, dw1 are fitted by least squares (three
//! unknowns, five equations): dw0 and dw1 are linear, so they are projected out and the sum
//! of squares left is a trigonometric quadratic in alpha, minimised over the whole circle
//! (not by local steps, which can stall away from the minimum). The linear fit that frees
//! the horizontal earth rate's magnitude (four unknowns: `P = Omega cphi cos(alpha)`,
//! `Q = ... sin`) gives the earth-rate check. Knowing the magnitude is what keeps the fit
//! good where eq. (7) degrades (high inclination): it fuses (5) and (7). There is no
//! division by sin(theta) or cos(theta): vertical stations are solved the same way.

//!
//! The sum of squares has at most two minima over the heading. Near the horizontal they
//! are the azimuth A and its mirror 180 deg - A, which a gyro in the cross-section can
//! tell apart only through cos(theta): the answer is the lower one (or, given a north
//! `hint`, the one nearest it: the sigma propagation stays on the nominal answer's
//! branch), and the other, or the mirror attitude where there is no other, is kept as the
//! alternative that the branch test (`readings.rs`) weighs against it.

use super::readings::{mirror, normal_solve, DriftBasis};
use super::{angles_of, gravity_in_f1, mean_gravity, relative_frame_angles, CompassOptions, Estimate, Formula};
use crate::core::earth::{Site, EARTH_RATE_RPS};
use crate::core::frames::rz_active;
use crate::core::sample::PositionMean;
use nalgebra::{Matrix3, Vector3};

/// Solves a station by least squares. `hint`, the north direction in F1 of a nominal
/// answer, picks the minimum nearest it instead of the lower one (module doc).
pub(crate) fn solve(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    hint: Option<&Vector3<f64>>,
) -> Result<Estimate, String> {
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
    let mut p = Vec::with_capacity(positions.len());
    let mut q = Vec::with_capacity(positions.len());
    let mut r = Vec::with_capacity(positions.len());
    for (pos, d) in positions.iter().zip(&rel) {
        let a = rz_active(*d) * opts.gyro_axis;
        p.push(a.dot(&h1));
        q.push(a.dot(&h2));
        r.push(pos.gyro_rps - EARTH_RATE_RPS * sphi * a.dot(&u));
    }
    // Without a spread of times (a summary with no times) the drift is not observable.
    // Times are scaled by their span so that the normal equations stay well conditioned.
    let drift = DriftBasis::new(positions);
    let (with_drift, span) = (drift.with_drift, drift.span_s);
    let tau: Vec<f64> = (0..positions.len()).map(|k| drift.row(k)[1]).collect();

    // The linear fit with a free magnitude (unknowns P, Q, dw0, dw1 * span): the start,
    // and the earth-rate check. Rates are scaled by h so every unknown is of order 1.
    let lin = normal_solve::<4>(p.len(), with_drift, |k| ([p[k], q[k], 1.0, tau[k]], r[k] / h))
        .ok_or("least squares failed: the positions do not determine the earth rate")?;
    let (p_lin, q_lin) = (lin[0] * h, lin[1] * h);

    // The fit with the magnitude known, (alpha, dw0, dw1): dw0 and dw1 enter linearly, so
    // for each heading they are the linear fit's, and what is left is a function of alpha
    // alone (variable projection). Its minimum over the whole circle is found directly
    // (`heading_minimum`); plain Gauss-Newton steps from the linear fit's heading cycled
    // without converging where the residuals are large beside the earth rate the gyro sees
    // (high inclination near east or west), and ended up to degrees from the minimum.
    let basis = |k: usize| drift.row(k);
    let (rp, pp, qp) = (drift.project(&r), drift.project(&p), drift.project(&q));
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let misfit = TrigQuadratic {
        a: dot(&rp, &pp) / h,
        b: dot(&rp, &qp) / h,
        c: dot(&pp, &pp),
        d: dot(&qp, &qp),
        e: dot(&pp, &qp),
    };
    let minima = heading_minima(misfit);
    let north_of = |alpha: f64| alpha.cos() * h1 + alpha.sin() * h2;
    let chosen = match hint {
        Some(hint) => minima
            .iter()
            .max_by(|x, y| north_of(**x).dot(hint).total_cmp(&north_of(**y).dot(hint)))
            .copied(),
        None => minima.first().copied(),
    };
    let alpha = chosen.ok_or("least squares failed: the positions do not determine the heading")?;
    let other = minima.iter().copied().find(|m| *m != alpha);
    // The profile sigma of the heading, for the nominal answer only (the sigma
    // propagation's re-solves do not use it).
    let profile = if hint.is_none() {
        let noise = super::sigma::largest_position_sigma_rps(positions, opts);
        profile_sigma(&misfit, alpha, opts.qc_sigmas, noise / h)
    } else {
        f64::NAN
    };
    let (sa, ca) = alpha.sin_cos();
    let drift_fit = normal_solve::<2>(p.len(), with_drift, |k| {
        (basis(k), (r[k] - h * (ca * p[k] + sa * q[k])) / h)
    })
    .ok_or("least squares failed: the positions do not determine the bias")?;
    let dw0 = drift_fit[0] * h;
    let dw1 = if with_drift { drift_fit[1] * h / span } else { 0.0 };
    if !alpha.is_finite() {
        return Err("least squares did not converge".into());
    }
    let attitude = |north: Vector3<f64>| {
        let east = north.cross(&u);
        Matrix3::from_rows(&[east.transpose(), north.transpose(), u.transpose()])
    };
    let north = north_of(alpha);
    let g_from_f1 = attitude(north);
    let (inclination, azimuth, heading) = angles_of(&g_from_f1);
    let toolface = crate::units::wrap_2pi(u.x.atan2(u.y));
    let alternative = match other {
        Some(a) => attitude(north_of(a)),
        None => mirror(inclination, azimuth, toolface),
    };
    let omega_f1 = h * north + EARTH_RATE_RPS * sphi * u;
    Ok(Estimate {
        g_from_f1,
        inclination_rad: inclination,
        azimuth_rad: azimuth,
        heading_rad: heading,
        toolface_rad: toolface,
        wx1_rps: omega_f1.x,
        wx2_rps: omega_f1.y,
        bias_rps: dw0,
        drift_rps_per_s: dw1,
        earth_rate_rps: p_lin.hypot(q_lin),
        gravity_mps2: mean_gravity(positions),
        formula: Formula::Lsq,
        alternative,
        note: None,
        profile_sigma_rad: profile,
    })
}

/// The sum of squares left for a heading alpha, over h^2 and less a constant, with the
/// projected residual r, p and q (rates over h):
/// `s(alpha) = -2 (a cos alpha + b sin alpha) + c cos^2 alpha + d sin^2 alpha + 2 e sin alpha cos alpha`,
/// `a = r.p`, `b = r.q`, `c = p.p`, `d = q.q`, `e = p.q`.
#[derive(Debug, Clone, Copy)]
struct TrigQuadratic {
    a: f64,
    b: f64,
    c: f64,
    d: f64,
    e: f64,
}

impl TrigQuadratic {
    /// s, s' and s'' at alpha (in the double-angle form: `(c - d)/2 cos 2a + e sin 2a`).
    fn at(&self, alpha: f64) -> (f64, f64, f64) {
        let (s1, c1) = alpha.sin_cos();
        let (s2, c2) = (2.0 * alpha).sin_cos();
        let half = 0.5 * (self.c - self.d);
        let f = -2.0 * (self.a * c1 + self.b * s1) + half * c2 + self.e * s2;
        let f1 = 2.0 * (self.a * s1 - self.b * c1) - 2.0 * half * s2 + 2.0 * self.e * c2;
        let f2 = 2.0 * (self.a * c1 + self.b * s1) - 4.0 * half * c2 - 4.0 * self.e * s2;
        (f, f1, f2)
    }
}

/// The headings in [0, 2 pi) of the minima of `s` over the whole circle, the lowest
/// first. s is a trigonometric polynomial of degree 2: at most two minima, each in a basin
/// between two maxima. Every grid point of 64 lower than both neighbours starts a
/// safeguarded Newton iteration on s' inside its bracket (bisection where a Newton step
/// leaves it); minima found twice (from neighbouring grid points) count once. Empty when
/// s is flat (the positions see no horizontal earth rate).
fn heading_minima(s: TrigQuadratic) -> Vec<f64> {
    const GRID: usize = 64;
    let scale = s.c + s.d;
    if ![s.a, s.b, s.c, s.d, s.e].iter().all(|x| x.is_finite()) || scale <= 1e-12 {
        return Vec::new();
    }
    let step = std::f64::consts::TAU / GRID as f64;
    // s on the grid, the angles by rotation (rounding of 1e-14 is nothing to a grid that
    // only picks the brackets): 64 sine pairs a solve would cost as much as the rest.
    let (ds, dc) = step.sin_cos();
    let half = 0.5 * (s.c - s.d);
    let mut values = [0.0f64; GRID];
    let (mut sin, mut cos) = (0.0f64, 1.0f64);
    for v in values.iter_mut() {
        let (s2, c2) = (2.0 * sin * cos, cos * cos - sin * sin);
        *v = -2.0 * (s.a * cos + s.b * sin) + half * c2 + s.e * s2;
        (sin, cos) = (sin * dc + cos * ds, cos * dc - sin * ds);
    }
    let mut found: Vec<(f64, f64)> = Vec::with_capacity(2);
    for i in 0..GRID {
        let (prev, next) = (values[(i + GRID - 1) % GRID], values[(i + 1) % GRID]);
        if values[i] > prev || values[i] > next {
            continue;
        }
        let alpha = crate::units::wrap_2pi(refine(
            &s,
            (i as f64 - 1.0) * step,
            (i as f64 + 1.0) * step,
            i as f64 * step,
        ));
        let same = |b: f64| crate::units::wrap_pi(alpha - b).abs() < 1e-9;
        if !found.iter().any(|&(_, b)| same(b)) {
            found.push((s.at(alpha).0, alpha));
        }
    }
    found.sort_by(|x, y| x.0.total_cmp(&y.0));
    found.into_iter().map(|(_, alpha)| alpha).collect()
}

/// The heading's sigma from the profile of the misfit (module doc): the half-width, over
/// `k`, of the set of headings about the minimum `alpha` whose sum of squares is within
/// `k^2 noise^2` of it (`noise` a reading's sigma over h), the wider side. By Wilks'
/// theorem that set covers the truth with the probability of a k-sigma interval whether
/// or not the misfit is quadratic there; near the horizontal, where the heading is found
/// from the misfit's curvature rather than its slope, it is wider than the linearised
/// sigma. Infinite when the set reaches the other side of the circle; 0 without noise.
fn profile_sigma(s: &TrigQuadratic, alpha: f64, k: f64, noise: f64) -> f64 {
    let threshold = (k * noise).powi(2);
    if !threshold.is_finite() || threshold <= 0.0 {
        return 0.0;
    }
    let base = s.at(alpha).0;
    let inside = |x: f64| s.at(x).0 - base <= threshold;
    let mut widest = 0.0f64;
    for dir in [-1.0, 1.0] {
        // Steps that double until the profile leaves the set, then bisection.
        let (mut lo, mut hi) = (0.0f64, 1e-5f64);
        while inside(alpha + dir * hi) {
            lo = hi;
            hi *= 2.0;
            if hi >= std::f64::consts::PI {
                return f64::INFINITY;
            }
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if inside(alpha + dir * mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        widest = widest.max(hi);
    }
    widest / k
}

/// The minimum of `s` in [lo, hi] from `x`: Newton on s' kept inside a bracket that shrinks
/// on the sign of s' (s' < 0 left of the minimum, > 0 right of it).
fn refine(s: &TrigQuadratic, mut lo: f64, mut hi: f64, mut x: f64) -> f64 {
    for _ in 0..100 {
        let (_, f1, f2) = s.at(x);
        if f1 < 0.0 {
            lo = x;
        } else if f1 > 0.0 {
            hi = x;
        } else {
            return x;
        }
        let newton = x - f1 / f2;
        let next = if f2 > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - x).abs() <= 1e-15 * (1.0 + x.abs()) {
            return next;
        }
        x = next;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::frames::f_from_g;
    use crate::units::{dph_to_rps, wrap_pi};

    /// A station at (azimuth, inclination, housing toolface, latitude), noise-free but for
    /// `gyro_error_rps` on each position's mean, with 3 deg/h bias and 1.5 deg/h/h drift.
    fn station(az_deg: f64, inc_deg: f64, tf_deg: f64, site: &Site, gyro_error_rps: [f64; 5]) -> Vec<PositionMean> {
        (0..5)
            .map(|k| {
                let frame_deg = [0.0, 90.0, 180.0, 270.0, 0.0][k];
                let m = f_from_g(
                    az_deg.to_radians(),
                    inc_deg.to_radians(),
                    (tf_deg + frame_deg).to_radians(),
                );
                let t_s = 20.0 + 45.0 * k as f64;
                PositionMean {
                    position: k as u8 + 1,
                    t_s,
                    frame_rad: Some(frame_deg.to_radians()),
                    gyro_rps: (m * site.earth_rate_enu_rps()).x
                        + dph_to_rps(3.0)
                        + dph_to_rps(1.5) / 3600.0 * t_s
                        + gyro_error_rps[k],
                    accel_mps2: m * Vector3::new(0.0, 0.0, site.gravity_mps2),
                    samples: Some(4000),
                    duration_s: Some(40.0),
                    rejected: None,
                }
            })
            .collect()
    }

    /// The sum of squared gyro residuals of the full three-unknown problem when the estimate's
    /// north is turned by `delta` about the up direction (bias and drift refitted), by brute
    /// force: independent of the projection and of the heading search.
    fn sum_of_squares(positions: &[PositionMean], site: &Site, est: &Estimate, delta: f64) -> f64 {
        let rel = relative_frame_angles(positions);
        let u = est.g_from_f1.row(2).transpose();
        let north = est.g_from_f1.row(1).transpose();
        let turned = delta.cos() * north + delta.sin() * u.cross(&north);
        let (sphi, cphi) = site.latitude_rad.sin_cos();
        let omega = EARTH_RATE_RPS * (cphi * turned + sphi * u);
        let rows: Vec<(f64, f64)> = positions
            .iter()
            .zip(&rel)
            .map(|(p, d)| {
                (
                    p.t_s - positions[0].t_s,
                    p.gyro_rps - omega.dot(&(rz_active(*d) * Vector3::x())),
                )
            })
            .collect();
        let fit = normal_solve::<2>(rows.len(), true, |k| ([1.0, rows[k].0 / 200.0], rows[k].1)).unwrap();
        rows.iter()
            .map(|(t, w)| (w - fit[0] - fit[1] * t / 200.0).powi(2))
            .sum()
    }

    /// The case where Gauss-Newton stalled (tests/properties.rs found it): azimuth 243.85,
    /// inclination 78.11, latitude -74.46, gyro errors of a few 1e-6 rad/s. The heading must
    /// be the least-squares minimum over the whole circle: no turn of it in 0.01-deg steps
    /// does better, and small turns either side do worse.
    #[test]
    fn the_heading_is_the_least_squares_minimum_where_gauss_newton_stalled() {
        let site = Site::at_latitude((-74.46f64).to_radians());
        let errors = [4.709e-6, 0.0, -4.588e-6, 2.562e-6, 3.354e-6];
        let positions = station(243.85, 78.11, 0.0, &site, errors);
        let opts = CompassOptions::default();
        let est = solve(&positions, &site, &opts, None).unwrap();
        let at_solution = sum_of_squares(&positions, &site, &est, 0.0);
        let (mut best, mut best_delta) = (f64::INFINITY, 0.0);
        for i in 0..36000 {
            let delta = wrap_pi((i as f64 * 0.01).to_radians());
            let s = sum_of_squares(&positions, &site, &est, delta);
            if s < best {
                (best, best_delta) = (s, delta);
            }
        }
        assert!(
            best_delta.abs() <= 0.01f64.to_radians(),
            "the minimum is {} deg away",
            best_delta.to_degrees()
        );
        assert!(at_solution <= best * (1.0 + 1e-12), "{at_solution} > {best}");
        for delta in [-1e-5, 1e-5] {
            assert!(
                sum_of_squares(&positions, &site, &est, delta) > at_solution,
                "delta {delta}"
            );
        }
        // Where Gauss-Newton ended (269.40 deg) is far from this minimum.
        assert!(
            (est.azimuth_rad.to_degrees() - 269.40).abs() > 1.0,
            "{}",
            est.azimuth_rad.to_degrees()
        );
    }

    /// The same check on stations spread over attitude and latitude with large gyro errors.
    #[test]
    fn the_heading_is_the_minimum_over_a_grid_of_hard_stations() {
        for (i, &lat) in [-74.0, -40.0, 0.0, 61.2, 80.0].iter().enumerate() {
            let site = Site::at_latitude(f64::to_radians(lat));
            for az in (0..360).step_by(45) {
                for inc in [5.0, 45.0, 80.0, 85.0] {
                    let e = 5e-6 * (i as f64 + 1.0) / 5.0;
                    let positions = station(az as f64 + 0.3, inc, 30.0, &site, [e, -e, 0.5 * e, e, -0.7 * e]);
                    let est = solve(&positions, &site, &CompassOptions::default(), None).unwrap();
                    let here = sum_of_squares(&positions, &site, &est, 0.0);
                    for k in 1..720 {
                        let delta = wrap_pi((k as f64 * 0.5).to_radians());
                        let s = sum_of_squares(&positions, &site, &est, delta);
                        assert!(
                            s >= here * (1.0 - 1e-9),
                            "lat {lat} az {az} inc {inc}: {delta} gives {s} < {here}"
                        );
                    }
                }
            }
        }
    }
}
