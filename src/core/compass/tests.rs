//! Compassing recovers a known truth: noise-free exactness for every method, vertical
//! stations, uneven frame stops, the analytic sigmas of section 6, and the honesty of
//! the predicted sigmas under the specification's errors.

use super::*;
use crate::core::frames::f_from_g;
use crate::core::sample::PositionMean;
use crate::units::{dph_to_rps, wrap_pi};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// The truth of a synthetic station and the errors to put on it.
#[derive(Clone)]
struct Truth {
    azimuth_deg: f64,
    inclination_deg: f64,
    housing_toolface_deg: f64,
    latitude_deg: f64,
    bias_dph: f64,
    drift_dph_per_h: f64,
    /// Frame stop errors per position, deg (the frame sensor reads the true stop).
    stop_error_deg: [f64; 5],
}

impl Truth {
    fn new(azimuth_deg: f64, inclination_deg: f64, housing_toolface_deg: f64, latitude_deg: f64) -> Self {
        Truth {
            azimuth_deg,
            inclination_deg,
            housing_toolface_deg,
            latitude_deg,
            bias_dph: 3.0,
            drift_dph_per_h: 1.5,
            stop_error_deg: [0.0; 5],
        }
    }

    fn site(&self) -> Site {
        Site::at_latitude(self.latitude_deg.to_radians())
    }
}

/// Averaged positions of one station at tau = 40 s, 5 s turns: the earth rate and
/// gravity in each position's frame from M(A, theta, psi), plus bias, drift and, when
/// `rng` is given, the specification's errors.
fn positions(t: &Truth, spec: &SensorSpec, rng: Option<&mut ChaCha8Rng>) -> Vec<PositionMean> {
    let site = t.site();
    let tau = 40.0;
    let step = tau + 5.0;
    let nominal = [0.0, 90.0, 180.0, 270.0, 0.0];
    let noise = |s: f64, r: &mut Option<&mut ChaCha8Rng>| match r {
        Some(r) if s > 0.0 => Normal::new(0.0, s).unwrap().sample(*r),
        _ => 0.0,
    };
    let mut rng = rng;
    let bias_a: Vec<f64> = (0..3).map(|_| noise(spec.accel_bias_mps2, &mut rng)).collect();
    let scale_a: Vec<f64> = (0..3).map(|_| noise(spec.accel_scale, &mut rng)).collect();
    (0..5)
        .map(|k| {
            let frame_deg = nominal[k] + t.stop_error_deg[k];
            let m = f_from_g(
                t.azimuth_deg.to_radians(),
                t.inclination_deg.to_radians(),
                (t.housing_toolface_deg + frame_deg).to_radians(),
            );
            let t_s = 20.0 + k as f64 * step;
            let omega = m * site.earth_rate_enu_rps();
            let mut n = m * nalgebra::Vector3::new(0.0, 0.0, site.gravity_mps2);
            for a in 0..3 {
                n[a] = n[a] * (1.0 + scale_a[a]) + bias_a[a] + noise(spec.accel_position_sigma_mps2(tau), &mut rng);
            }
            let gyro = omega.x
                + dph_to_rps(t.bias_dph)
                + dph_to_rps(t.drift_dph_per_h) / 3600.0 * t_s
                + noise(spec.gyro_position_sigma_rps(tau), &mut rng);
            PositionMean {
                position: k as u8 + 1,
                t_s,
                frame_rad: Some((100.0 + frame_deg).to_radians()),
                gyro_rps: gyro,
                accel_mps2: n,
                samples: Some(4000),
                duration_s: Some(tau),
                rejected: None,
            }
        })
        .collect()
}

fn station(t: &Truth, spec: &SensorSpec, rng: Option<&mut ChaCha8Rng>) -> StationPositions {
    StationPositions {
        station: 1,
        md_m: 100.0,
        positions: positions(t, spec, rng),
        problems: vec![],
    }
}

fn opts(method: Method) -> CompassOptions {
    CompassOptions {
        method,
        ..Default::default()
    }
}

fn az_err_deg(sol: &StationSolution, t: &Truth) -> f64 {
    wrap_pi(sol.azimuth_rad.expect("inclined station has an azimuth") - t.azimuth_deg.to_radians()).to_degrees()
}

const METHODS: [Method; 3] = [Method::Paper, Method::Closed, Method::Lsq];

#[test]
fn noise_free_stations_come_back_exactly() {
    let spec = SensorSpec::default();
    for &inc in &[3.0, 10.0, 30.0, 60.0, 80.0] {
        for &az in &[0.0, 37.0, 90.0, 135.0, 180.0, 222.0, 270.0, 300.0, 359.0] {
            for &tf in &[0.0, 70.0, 180.0, 250.0] {
                for &lat in &[0.0, 30.0, 61.2, 75.0, -40.0] {
                    let mut t = Truth::new(az, inc, tf, lat);
                    // The paper's eq. (4) is exact only without linear drift.
                    for m in METHODS {
                        t.drift_dph_per_h = if m == Method::Paper { 0.0 } else { 1.5 };
                        let sol = solve_station(&station(&t, &spec, None), &t.site(), &opts(m));
                        let e = az_err_deg(&sol, &t);
                        assert!(
                            e.abs() < 1e-6,
                            "{m:?} inc {inc} az {az} tf {tf} lat {lat}: azimuth error {e} deg"
                        );
                        let ie = sol.inclination_rad.unwrap().to_degrees() - inc;
                        assert!(ie.abs() < 1e-9, "{m:?}: inclination error {ie}");
                        let te = wrap_pi(sol.toolface_rad.unwrap() - tf.to_radians()).to_degrees();
                        assert!(te.abs() < 1e-6, "{m:?}: toolface error {te}");
                        let be =
                            crate::units::rps_to_dph(sol.bias_rps.unwrap()) - (3.0 + t.drift_dph_per_h * 20.0 / 3600.0);
                        assert!(be.abs() < 1e-9, "{m:?}: bias error {be} deg/h");
                        let de = crate::units::rps_to_dph(sol.drift_rps_per_s.unwrap()) * 3600.0 - t.drift_dph_per_h;
                        assert!(de.abs() < 1e-6, "{m:?}: drift error {de} deg/h/h");
                        assert!(sol.qc.is_empty(), "{m:?}: qc {:?}", sol.qc);
                    }
                }
            }
        }
    }
}

#[test]
fn papers_form_leaves_the_drift_in_wx2() {
    // Section 9 item 2: the doubled correction puts dw1 tau into wx2.
    let t = Truth::new(40.0, 20.0, 10.0, 60.0);
    let spec = SensorSpec::default();
    let st = station(&t, &spec, None);
    let paper = solve_station(&st, &t.site(), &opts(Method::Paper));
    let closed = solve_station(&st, &t.site(), &opts(Method::Closed));
    let dw1_tau = dph_to_rps(t.drift_dph_per_h) / 3600.0 * 45.0;
    assert!((paper.wx2_rps.unwrap() - closed.wx2_rps.unwrap() - dw1_tau).abs() < 1e-15);
    assert!(az_err_deg(&closed, &t).abs() < 1e-6);
    assert!(az_err_deg(&paper, &t).abs() > 1e-3);
}

#[test]
fn vertical_station_gives_the_frame_heading() {
    let spec = SensorSpec::default();
    for m in METHODS {
        for &tf in &[0.0, 45.0, 200.0] {
            for &az in &[0.0, 123.0] {
                let mut t = Truth::new(az, 0.0, tf, 55.0);
                t.drift_dph_per_h = 0.0;
                let sol = solve_station(&station(&t, &spec, None), &t.site(), &opts(m));
                assert_eq!(sol.azimuth_rad, None);
                assert_eq!(
                    sol.formula,
                    Some(if m == Method::Lsq { Formula::Lsq } else { Formula::Eq13 })
                );
                // At theta = 0, Phi = psi - A (frames.rs, vertical_m_and_c_agree).
                let want = (tf - az).to_radians();
                let e = wrap_pi(sol.heading_rad.unwrap() - want).to_degrees();
                assert!(e.abs() < 1e-6, "{m:?} tf {tf} az {az}: heading error {e}");
            }
        }
    }
}

#[test]
fn least_squares_uses_the_measured_frame_stops() {
    // The frame stops up to 2 degrees off its nominal angles; the sensor reads where.
    let spec = SensorSpec::default();
    let mut t = Truth::new(130.0, 25.0, 40.0, 61.2);
    t.stop_error_deg = [0.0, 1.5, -2.0, 0.7, 1.1];
    let st = station(&t, &spec, None);
    let lsq = solve_station(&st, &t.site(), &opts(Method::Lsq));
    assert!(az_err_deg(&lsq, &t).abs() < 1e-6, "lsq {}", az_err_deg(&lsq, &t));
    let closed = solve_station(&st, &t.site(), &opts(Method::Closed));
    assert!(
        az_err_deg(&closed, &t).abs() > 0.05,
        "closed {}",
        az_err_deg(&closed, &t)
    );
}

#[test]
fn least_squares_with_four_positions_and_closed_forms_refuse() {
    let spec = SensorSpec::default();
    let t = Truth::new(70.0, 15.0, 0.0, 45.0);
    let mut st = station(&t, &spec, None);
    st.positions.remove(3);
    st.problems
        .push(crate::core::sample::StationProblem::MissingPosition { position: 4 });
    let lsq = solve_station(&st, &t.site(), &opts(Method::Lsq));
    assert!(az_err_deg(&lsq, &t).abs() < 1e-6);
    assert_eq!(lsq.qc, vec![Flag::MissingPosition]);
    let closed = solve_station(&st, &t.site(), &opts(Method::Closed));
    assert_eq!(closed.azimuth_rad, None);
    assert!(closed.qc.contains(&Flag::Unsolved) && closed.note.is_some());
}

#[test]
fn numeric_sigma_matches_the_papers_formulas() {
    // Gyro noise alone: the propagated sigma of (5) and (7) equals section 6's forms
    // with the eq. (4) sigmas of wx1 and wx2.
    let spec = SensorSpec {
        accel_bias_mps2: 0.0,
        accel_scale: 0.0,
        accel_noise_mps2_rhz: 0.0,
        frame_position_error_rad: 0.0,
        ..Default::default()
    };
    let s = spec.gyro_position_sigma_rps(40.0);
    let (s1, s2) = sigma::sigma_wx_eq4(s);
    for &(az, inc, tf, lat) in &[
        (30.0, 20.0, 10.0, 60.0),
        (120.0, 50.0, 200.0, 30.0),
        (250.0, 70.0, 300.0, 10.0),
    ] {
        let t = Truth::new(az, inc, tf, lat);
        let st = station(&t, &spec, None);
        let o = CompassOptions {
            spec: spec.clone(),
            ..opts(Method::Closed)
        };
        for f in [Formula::Eq5, Formula::Eq7] {
            let e = closed::solve(&st.positions, &t.site(), &o, closed::Variant::Corrected, Some(f)).unwrap();
            let numeric = super::propagate(&st.positions, &t.site(), &o, &e).azimuth_rad;
            let (a, i, p, l) = (az.to_radians(), inc.to_radians(), tf.to_radians(), lat.to_radians());
            let analytic = match f {
                Formula::Eq5 => sigma::sigma_azimuth_eq5(a, p, l, s1, s2),
                _ => sigma::sigma_azimuth_eq7(a, i, p, l, s1, s2),
            };
            assert!(
                (numeric / analytic - 1.0).abs() < 1e-3,
                "{f:?} at {az},{inc}: {numeric} vs {analytic}"
            );
        }
    }
}

#[test]
fn exact_selection_criterion_of_section_9() {
    // With equal sigmas, (5) beats (7) exactly when cos^2 theta (1 + cos^2 A) < cos^2 A.
    for inc in (1..89).step_by(4) {
        for az in (0..360).step_by(7) {
            let (a, i) = ((az as f64).to_radians(), (inc as f64).to_radians());
            let s5 = sigma::sigma_azimuth_eq5(a, 0.3, 0.8, 1.0, 1.0);
            let s7 = sigma::sigma_azimuth_eq7(a, i, 0.3, 0.8, 1.0, 1.0);
            let crit = i.cos().powi(2) * (1.0 + a.cos().powi(2)) < a.cos().powi(2);
            if (s5 / s7 - 1.0).abs() > 1e-9 {
                assert_eq!(s5 < s7, crit, "inc {inc} az {az}");
            }
        }
    }
}

/// Normalised azimuth errors (error / predicted sigma) of many noisy stations, and the
/// number of stations whose formula had no bounded sigma (eq. 5 pushed past |sin A| = 1).
fn normalised_errors(method: Method, trials: usize, seed: u64) -> (Vec<f64>, usize) {
    let spec = SensorSpec::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut z = Vec::new();
    let mut unbounded = 0;
    let incs = [3.0, 10.0, 30.0, 60.0, 80.0];
    for i in 0..trials {
        let mut t = Truth::new(
            (i * 47 % 360) as f64,
            incs[i % incs.len()],
            (i * 113 % 360) as f64,
            [0.0, 30.0, 60.0, 75.0][i % 4],
        );
        t.stop_error_deg = [0.0; 5].map(|_| {
            Normal::new(0.0, spec.frame_position_error_rad.to_degrees())
                .unwrap()
                .sample(&mut rng)
        });
        let st = station(&t, &spec, Some(&mut rng));
        let sol = solve_station(&st, &t.site(), &opts(method));
        // An ambiguous station (QC) has no sigma; the linearisation is checked on its branch.
        match sol.sigma_azimuth_rad.or(sol.sigma_azimuth_branch_rad) {
            Some(s) if s.is_finite() => {
                let zi = az_err_deg(&sol, &t).to_radians() / s;
                assert!(zi.is_finite(), "{method:?} {i}: {sol:?}");
                z.push(zi);
            }
            _ => unbounded += 1,
        }
    }
    (z, unbounded)
}

#[test]
fn the_linearised_propagation_matches_errors_drawn_from_the_same_specification() {
    // Over 600 noisy stations the normalised errors have unit RMS and almost none exceed 3
    // (0.27 % expected). The noise is drawn with the very sigmas the propagation uses, so
    // this checks the linearisation of each method, not the error model: the simulator
    // round trips (tests/round_trip.rs, tests/honest_attitudes.rs) check that.
    for m in METHODS {
        let (z, unbounded) = normalised_errors(m, 600, 7);
        // Only the paper's rule can land on eq. (5) next to |sin A| = 1.
        let allowed = if m == Method::Paper { 12 } else { 0 };
        assert!(
            unbounded <= allowed,
            "{m:?}: {unbounded} stations without a bounded sigma"
        );
        let rms = (z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64).sqrt();
        let beyond3 = z.iter().filter(|x| x.abs() > 3.0).count();
        assert!((0.85..1.15).contains(&rms), "{m:?}: RMS of error/sigma {rms}");
        assert!(beyond3 <= 6, "{m:?}: {beyond3} of 600 beyond 3 sigma");
    }
}

#[test]
fn least_squares_is_never_worse_than_the_closed_forms() {
    // Predicted sigmas over a grid: lsq <= min-sigma closed <= paper's rule (the
    // selection table of the README comes from here).
    let spec = SensorSpec::default();
    let mut paper_rule_loses = 0;
    eprintln!("paper's rule against the smaller sigma: '.' same choice, '5'/'7' the formula min-sigma picks instead");
    eprintln!(
        "inc\\az {}",
        (0..360).step_by(15).map(|a| format!("{a:>4}")).collect::<String>()
    );
    for inc in [3.0, 10.0, 30.0, 45.0, 60.0, 70.0, 80.0] {
        let mut line = format!("{inc:>6} ");
        for az in (0..360).step_by(15) {
            let mut t = Truth::new(az as f64, inc, 30.0, 60.0);
            t.drift_dph_per_h = 0.0;
            let st = station(&t, &spec, None);
            // The linearised sigmas (the reported ones of least squares may be wider where
            // the profile of its misfit says so, lsq.rs).
            let sig = |m| {
                let e = estimate(&st.positions, &t.site(), &opts(m)).unwrap();
                super::propagate(&st.positions, &t.site(), &opts(m), &e).azimuth_rad
            };
            let (p, c, l) = (sig(Method::Paper), sig(Method::Closed), sig(Method::Lsq));
            assert!(c <= p * (1.0 + 1e-9), "inc {inc} az {az}: closed {c} paper {p}");
            assert!(l <= c * 1.02, "inc {inc} az {az}: lsq {l} closed {c}");
            let f = |m| solve_station(&st, &t.site(), &opts(m)).formula.unwrap();
            // The paper's sigma also carries its eq. (4) drift term; compare the choices.
            if f(Method::Paper) != f(Method::Closed) {
                paper_rule_loses += 1;
                line.push_str(&format!("{:>4}", &f(Method::Closed).name()[2..]));
            } else {
                line.push_str("   .");
            }
        }
        eprintln!("{line}");
    }
    // The paper's rule is not the exact criterion: somewhere it picks the worse formula.
    assert!(paper_rule_loses > 0);
    eprintln!("{paper_rule_loses} of 168 grid points: the paper's rule picks the formula with the larger sigma");
}

#[test]
fn qc_flags_wrong_latitude_and_gravity() {
    let spec = SensorSpec::default();
    let t = Truth::new(100.0, 20.0, 0.0, 60.0);
    let st = station(&t, &spec, None);
    let wrong = Site::at_latitude(40f64.to_radians());
    let sol = solve_station(&st, &wrong, &opts(Method::Lsq));
    assert!(sol.qc.contains(&Flag::EarthRate), "{:?}", sol.qc);
    let mut heavy = t.site();
    heavy.gravity_mps2 *= 1.01;
    let sol = solve_station(&st, &heavy, &opts(Method::Lsq));
    assert!(sol.qc.contains(&Flag::Gravity), "{:?}", sol.qc);
}

#[test]
fn methods_by_name() {
    for m in Method::ALL {
        assert_eq!(Method::from_name(m.name()), Some(m));
    }
    assert_eq!(Method::from_name("LSQ"), None);
    assert_eq!(Method::default(), Method::Lsq);
}

/// The readings of an inclined station written out from the paper's eq. (1) as docs/METHOD.md
/// section 2 gives it (sign-corrected), with no use of `f_from_g`:
/// `wx = Omega sphi stheta spsi - Omega cphi (sA cpsi - cA ctheta spsi)` and
/// `n = g (stheta spsi, stheta cpsi, ctheta)`, psi the toolface of each position.
fn eq1_positions(az_deg: f64, inc_deg: f64, tf_deg: f64, lat_deg: f64) -> Vec<PositionMean> {
    let (sa, ca) = az_deg.to_radians().sin_cos();
    let (st, ct) = inc_deg.to_radians().sin_cos();
    let (sphi, cphi) = lat_deg.to_radians().sin_cos();
    let omega = crate::core::earth::EARTH_RATE_RPS;
    let g = 9.81;
    (0..5)
        .map(|k| {
            let frame_deg = [0.0, 90.0, 180.0, 270.0, 0.0][k];
            let (sp, cp) = (tf_deg + frame_deg).to_radians().sin_cos();
            PositionMean {
                position: k as u8 + 1,
                t_s: 20.0 + 45.0 * k as f64,
                frame_rad: Some(frame_deg.to_radians()),
                gyro_rps: omega * sphi * st * sp - omega * cphi * (sa * cp - ca * ct * sp),
                accel_mps2: nalgebra::Vector3::new(g * st * sp, g * st * cp, g * ct),
                samples: Some(4000),
                duration_s: Some(40.0),
                rejected: None,
            }
        })
        .collect()
}

#[test]
fn every_method_inverts_eq1_written_out_independently() {
    for &(az, inc, tf, lat) in &[
        (37.0, 30.0, 20.0, 55.0),
        (222.0, 60.0, 250.0, 61.2),
        (300.0, 80.0, 70.0, 30.0),
        (135.0, 10.0, 180.0, -40.0),
    ] {
        let site = Site {
            latitude_rad: f64::to_radians(lat),
            gravity_mps2: 9.81,
        };
        let ps = eq1_positions(az, inc, tf, lat);
        for m in METHODS {
            let e = estimate(&ps, &site, &opts(m)).unwrap();
            let da = wrap_pi(e.azimuth_rad - f64::to_radians(az)).to_degrees();
            let di = e.inclination_rad.to_degrees() - inc;
            let dt = wrap_pi(e.toolface_rad - f64::to_radians(tf)).to_degrees();
            assert!(
                da.abs() < 1e-9 && di.abs() < 1e-9 && dt.abs() < 1e-9,
                "{m:?} az {az} inc {inc} tf {tf} lat {lat}: errors {da} {di} {dt} deg"
            );
        }
    }
}

#[test]
fn least_squares_flags_a_quadratic_drift_as_misfit() {
    // A bias drifting quadratically (not the linear drift the methods cancel) leaves
    // residuals the model cannot explain: the misfit check names it.
    let site = Site {
        latitude_rad: 55f64.to_radians(),
        gravity_mps2: 9.81,
    };
    let mut ps = eq1_positions(100.0, 30.0, 40.0, 55.0);
    let t0 = ps[2].t_s;
    for p in &mut ps {
        p.gyro_rps += dph_to_rps(0.5) * ((p.t_s - t0) / 90.0).powi(2);
    }
    let st = StationPositions {
        station: 1,
        md_m: 100.0,
        positions: ps.clone(),
        problems: vec![],
    };
    let sol = solve_station(&st, &site, &opts(Method::Lsq));
    assert!(sol.qc.contains(&Flag::Misfit), "{:?} {:?}", sol.qc, sol.misfit);
    // Without it the same station passes.
    let clean = StationPositions {
        positions: eq1_positions(100.0, 30.0, 40.0, 55.0),
        ..st
    };
    let sol = solve_station(&clean, &site, &opts(Method::Lsq));
    assert!(sol.qc.is_empty(), "{:?}", sol.qc);
    assert_eq!(sol.misfit.map(|m| m.dof), Some(2));
}
