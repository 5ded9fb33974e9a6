//! Round trips through the real pipeline: the probe simulator writes samples with known
//! truth and realistic MEMS errors, the streaming station finder averages the positions,
//! the calibration removes the g-sensitive drift, and each compassing method recovers
//! the azimuth (inclined stations) or the frame heading (vertical ones) within its own
//! predicted sigma.
//!
//! The grid of issue #2: inclinations 0, 0.5, 3, 10, 30, 60, 80 deg; azimuths on the
//! cardinal directions and in all four quadrants; toolfaces all round; latitudes 0 to
//! 75 deg. With honest sigmas a few of ~340 stations fall beyond 3 sigma by chance
//! (0.27 % each, 0.9 expected): the test allows up to 4 (P(5 or more) = 0.2 %), none
//! beyond 4.5 sigma, and requires the RMS of error/sigma within 0.88-1.12, so a sigma
//! padded by 15 % fails as surely as an optimistic one.

mod common;

use gyrosurvey::core::compass::{solve_station, CompassOptions, Method, StationSolution};
use gyrosurvey::core::earth::Site;
use gyrosurvey::core::sample::StationPositions;
use gyrosurvey::core::sensor::{Calibration, SensorSpec};
use gyrosurvey::core::simulate::{PointSimulator, PointSurveyPlan, StationPlan, StationTruth};
use gyrosurvey::core::stations::{FinderOptions, StationFinder};
use gyrosurvey::units::{dph_to_rps, wrap_pi, STANDARD_GRAVITY_MPS2};
use nalgebra::Vector3;

const INCLINATIONS_DEG: [f64; 7] = [0.0, 0.5, 3.0, 10.0, 30.0, 60.0, 80.0];
const AZIMUTHS_DEG: [f64; 8] = [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0];
const LATITUDES_DEG: [f64; 6] = [0.0, 15.0, 30.0, 45.0, 60.0, 75.0];

/// A realistic MEMS probe: the default specification (bias 3 deg/h, drift 1 deg/h per
/// hour, ARW 0.01 deg/sqrt(h), bias instability 0.02 deg/h, accelerometers 1e-4 g) with a
/// factory g-sensitivity of the gyro that the calibration removes.
fn spec() -> SensorSpec {
    let k = dph_to_rps(0.5) / STANDARD_GRAVITY_MPS2;
    SensorSpec {
        gyro_g_sensitivity_rps_per_mps2: Vector3::new(k, -0.6 * k, 0.4 * k),
        ..SensorSpec::default()
    }
}

/// Simulates one survey of the whole inclination x azimuth grid at `latitude_deg` and
/// runs the samples through calibration and the station finder.
fn survey(latitude_deg: f64, seed: u64) -> (Site, Vec<StationTruth>, Vec<StationPositions>) {
    let mut stations = Vec::new();
    for (i, &inc) in INCLINATIONS_DEG.iter().enumerate() {
        for (j, &az) in AZIMUTHS_DEG.iter().enumerate() {
            let n = i * AZIMUTHS_DEG.len() + j;
            stations.push(StationPlan {
                md_m: 100.0 + 30.0 * n as f64,
                inclination_rad: inc.to_radians(),
                // Small offsets keep the azimuths off exact multiples of 45 deg.
                azimuth_rad: (az + 0.37 * i as f64).to_radians(),
                housing_toolface_rad: Some((((n * 137) % 360) as f64).to_radians()),
            });
        }
    }
    let site = Site::at_latitude(latitude_deg.to_radians());
    let mut plan = PointSurveyPlan::new(stations, site);
    plan.spec = spec();
    plan.acquisition.sample_rate_hz = 10.0;
    plan.seed = seed;
    let cal = Calibration {
        gyro_g_sensitivity_rps_per_mps2: plan.spec.gyro_g_sensitivity_rps_per_mps2,
        ..Calibration::default()
    };
    let (truth, found) = common::simulate_and_find(&plan, Some(&cal));
    (site, truth, found)
}

/// Error / predicted sigma of the gyro's answer: azimuth where the station has one,
/// the frame heading where it is vertical.
fn normalised(sol: &StationSolution, t: &StationTruth) -> (f64, f64) {
    match (sol.azimuth_rad, sol.heading_rad) {
        (Some(a), _) => {
            // An ambiguous station (QC) has no sigma: it is
            // judged on its branch here; tests/honest_attitudes.rs checks the branch test.
            let e = wrap_pi(a - t.azimuth_rad);
            (e, e / sol.sigma_azimuth_rad.or(sol.sigma_azimuth_branch_rad).unwrap())
        }
        (None, Some(h)) => {
            let e = wrap_pi(h - t.heading_rad);
            (e, e / sol.sigma_heading_rad.unwrap())
        }
        _ => panic!("station {} unsolved: {:?}", sol.station, sol.note),
    }
}

#[test]
fn every_method_recovers_the_truth_within_its_sigma() {
    let methods = [Method::Paper, Method::Closed, Method::Lsq];
    let mut z: Vec<Vec<f64>> = vec![Vec::new(); 3];
    // RMS azimuth error (deg) per method and inclination: the table of README.md.
    let mut sq = vec![vec![(0.0f64, 0usize); INCLINATIONS_DEG.len()]; 3];
    for (k, &lat) in LATITUDES_DEG.iter().enumerate() {
        let (site, truth, found) = survey(lat, 100 + k as u64);
        assert_eq!(found.len(), truth.len(), "latitude {lat}: stations found");
        for (st, t) in found.iter().zip(&truth) {
            assert!(
                st.is_complete() && st.problems.is_empty(),
                "station {}: {:?}",
                st.station,
                st.problems
            );
            assert!((st.md_m - t.md_m).abs() < 0.01);
            for (m, &method) in methods.iter().enumerate() {
                let opts = CompassOptions {
                    method,
                    spec: spec(),
                    ..Default::default()
                };
                let sol = solve_station(st, &site, &opts);
                assert!(
                    sol.inclination_rad.is_some(),
                    "{method:?} station {} unsolved: {:?}",
                    st.station,
                    sol.note
                );
                let inc_err = sol.inclination_rad.unwrap() - t.inclination_rad;
                assert!(
                    inc_err.abs() < 4.5 * sol.sigma_inclination_rad.unwrap(),
                    "{method:?} lat {lat} station {}: inclination error {} deg, sigma {}",
                    st.station,
                    inc_err.to_degrees(),
                    sol.sigma_inclination_rad.unwrap().to_degrees()
                );
                let (e, zi) = normalised(&sol, t);
                assert!(
                    zi.abs() < 4.5,
                    "{method:?} lat {lat} station {} (inc {:.1}, az {:.1}): error {:.3} deg = {zi:.2} sigma",
                    st.station,
                    t.inclination_rad.to_degrees(),
                    t.azimuth_rad.to_degrees(),
                    e.to_degrees()
                );
                z[m].push(zi);
                let i = (st.station - 1) / AZIMUTHS_DEG.len();
                sq[m][i].0 += e.to_degrees().powi(2);
                sq[m][i].1 += 1;
            }
        }
    }
    eprintln!("RMS gyro-answer error, deg (heading at inclination 0, azimuth elsewhere), 48 stations each:");
    eprintln!("inc_deg  paper  closed  lsq");
    for (i, inc) in INCLINATIONS_DEG.iter().enumerate() {
        let r = |m: usize| (sq[m][i].0 / sq[m][i].1 as f64).sqrt();
        eprintln!("{inc:7.1}  {:5.3}  {:6.3}  {:5.3}", r(0), r(1), r(2));
    }
    for (m, method) in methods.iter().enumerate() {
        let n = z[m].len();
        let rms = (z[m].iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
        let beyond3 = z[m].iter().filter(|x| x.abs() > 3.0).count();
        eprintln!("{method:?}: {n} stations, RMS error/sigma {rms:.3}, {beyond3} beyond 3 sigma");
        // 336 stations: the RMS itself scatters by about 1/sqrt(2 N) = 0.04, so +-0.12 is
        // 3 of those, and a sigma padded (or shrunk) by 15 % fails.
        assert!((0.88..1.12).contains(&rms), "{method:?}: RMS of error/sigma {rms:.3}");
        assert!(beyond3 <= 4, "{method:?}: {beyond3} of {n} beyond 3 sigma");
    }
}

#[test]
fn a_perfect_sensor_gives_the_exact_answer() {
    // No noise, no bias instability, no accelerometer errors: what is left is the
    // pipeline's own error (samples of a turn or a move averaged into a position, a
    // mid-time off, a drift not cancelled). Bias and drift stay on: they must cancel.
    let mut stations = Vec::new();
    for (n, &(inc, az)) in [(0.0, 0.0), (5.0, 30.0), (30.0, 100.0), (60.0, 200.0), (80.0, 330.0)]
        .iter()
        .enumerate()
    {
        stations.push(StationPlan {
            md_m: 50.0 + 40.0 * n as f64,
            inclination_rad: f64::to_radians(inc),
            azimuth_rad: f64::to_radians(az),
            housing_toolface_rad: Some((70.0 * n as f64).to_radians()),
        });
    }
    let site = Site::at_latitude(50f64.to_radians());
    let mut plan = PointSurveyPlan::new(stations, site);
    plan.spec = SensorSpec {
        gyro_arw_rprs: 0.0,
        gyro_bias_instability_rps: 0.0,
        accel_bias_mps2: 0.0,
        accel_scale: 0.0,
        accel_noise_mps2_rhz: 0.0,
        frame_position_error_rad: 0.0,
        ..SensorSpec::default()
    };
    plan.acquisition.sample_rate_hz = 20.0;
    let mut sim = PointSimulator::new(&plan);
    let truth = sim.truth().to_vec();
    let mut finder = StationFinder::new(FinderOptions {
        tau_s: Some(40.0),
        ..Default::default()
    });
    let mut found = Vec::new();
    for s in sim.by_ref() {
        found.extend(finder.push(&s));
    }
    found.extend(finder.finish());
    assert_eq!(found.len(), truth.len());
    for method in [Method::Closed, Method::Lsq] {
        for (st, t) in found.iter().zip(&truth) {
            let sol = solve_station(
                st,
                &site,
                &CompassOptions {
                    method,
                    ..Default::default()
                },
            );
            let (e, _) = normalised(&sol, t);
            // Least squares uses the measured times and angles: exact. The closed forms
            // assume equal spacing, and position 1 (which includes the settle time) has
            // an earlier mid-time: the drift leaves a few thousandths of a degree.
            let tol_deg = if method == Method::Lsq { 1e-6 } else { 0.01 };
            assert!(
                e.to_degrees().abs() < tol_deg,
                "{method:?} station {}: error {} deg",
                st.station,
                e.to_degrees()
            );
        }
    }
}
