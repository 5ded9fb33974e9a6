//! Continuous mode through the simulator and the processor (issue #3): analytic cases with
//! a perfect sensor, round trips within the predicted sigmas, the closure on a run with a
//! known drift, and the degenerate cases (flags, never NaN).

use gyrosurvey::core::compass::CompassOptions;
use gyrosurvey::core::continuous::{ContinuousOptions, ContinuousProcessor, ContinuousResult, Flag};
use gyrosurvey::core::earth::Site;
use gyrosurvey::core::sample::Sample;
use gyrosurvey::core::simulate::{perfect_sensor, ContinuousPlan, ContinuousSimulator, WellProfile};
use gyrosurvey::units::{dph_to_rps, wrap_pi};

fn profile(points: &[(f64, f64, f64)]) -> WellProfile {
    let rad: Vec<(f64, f64, f64)> = points
        .iter()
        .map(|&(md, i, a)| (md, i.to_radians(), a.to_radians()))
        .collect();
    WellProfile::new(&rad).expect("valid profile")
}

fn plan(points: &[(f64, f64, f64)], seed: u64) -> ContinuousPlan {
    let mut p = ContinuousPlan::new(profile(points), Site::at_latitude(61f64.to_radians()));
    p.acquisition.sample_rate_hz = 50.0;
    p.acquisition.tau_s = 20.0;
    p.seed = seed;
    p
}

fn options(p: &ContinuousPlan) -> ContinuousOptions {
    ContinuousOptions {
        compass: CompassOptions {
            spec: p.spec.clone(),
            ..Default::default()
        },
        // As `continuous` reads it from the log's `tau_s`.
        finder: gyrosurvey::core::stations::FinderOptions {
            tau_s: Some(p.acquisition.tau_s),
            ..Default::default()
        },
        ..Default::default()
    }
}

fn process(samples: impl Iterator<Item = Sample>, p: &ContinuousPlan, opts: ContinuousOptions) -> ContinuousResult {
    let mut proc = ContinuousProcessor::new(p.site, opts);
    for s in samples {
        proc.push(&s);
    }
    proc.finish().expect("processed")
}

fn run(p: &ContinuousPlan) -> ContinuousResult {
    process(ContinuousSimulator::new(p), p, options(p))
}

/// Every output value is finite and in range (the azimuth's sigma may be infinite: no
/// bound after a near-vertical section, never NaN).
fn assert_finite(r: &ContinuousResult) {
    for s in &r.stations {
        for v in [
            s.md_m,
            s.inclination_rad,
            s.azimuth_rad,
            s.toolface_rad,
            s.sigma_inclination_rad,
        ] {
            assert!(v.is_finite(), "{s:?}");
        }
        assert!(!s.sigma_azimuth_rad.is_nan() && s.sigma_azimuth_rad >= 0.0, "{s:?}");
        assert!((0.0..std::f64::consts::TAU).contains(&s.azimuth_rad));
    }
}

/// Largest |azimuth error| in degrees and largest |error| / sigma.
fn errors(r: &ContinuousResult, p: &ContinuousPlan) -> (f64, f64) {
    assert_finite(r);
    let mut worst = (0.0f64, 0.0f64);
    for s in &r.stations {
        let e = wrap_pi(s.azimuth_rad - p.profile.at(s.md_m).azimuth_rad);
        worst.0 = worst.0.max(e.abs().to_degrees());
        worst.1 = worst.1.max(e.abs() / s.sigma_azimuth_rad.max(1e-15));
    }
    worst
}

fn perfect(mut p: ContinuousPlan) -> ContinuousPlan {
    p.spec = perfect_sensor();
    p
}

#[test]
fn straight_hole_keeps_its_azimuth() {
    let p = perfect(plan(&[(100.0, 40.0, 250.0), (400.0, 40.0, 250.0)], 1));
    let r = run(&p);
    let (e, _) = errors(&r, &p);
    assert!(e < 1e-3, "{e} deg");
    assert_eq!(r.stations.len(), 31);
    // The start station's row is its own; nothing else to flag.
    assert_eq!(
        r.stations.first().map(|s| s.flags.clone()),
        Some(vec![Flag::PointStation])
    );
    assert!(
        r.stations.iter().skip(1).all(|s| s.flags.is_empty()),
        "{:?}",
        r.stations
    );
}

#[test]
fn constant_azimuth_turn_rate_is_integrated() {
    // Two points: the Hermite profile is linear, so A' = 0.2 deg/m * 1 m/s.
    let p = perfect(plan(&[(100.0, 30.0, 40.0), (400.0, 30.0, 100.0)], 2));
    let r = run(&p);
    let (e, _) = errors(&r, &p);
    assert!(e < 0.01, "{e} deg");
    let last = r.stations.last().expect("stations");
    assert!((last.md_m - 400.0).abs() < 1e-6 && (last.azimuth_rad.to_degrees() - 100.0).abs() < 0.01);
}

#[test]
fn housing_spinning_many_turns_is_held_off() {
    // 20 deg/s over a 300 s run: more than 16 turns of the housing.
    let mut p = perfect(plan(
        &[(100.0, 20.0, 300.0), (250.0, 25.0, 330.0), (400.0, 22.0, 10.0)],
        3,
    ));
    p.twist_rate_rps = 20f64.to_radians();
    p.twist_noise_rps = 5f64.to_radians();
    let mut sim = ContinuousSimulator::new(&p);
    let samples: Vec<Sample> = sim.by_ref().collect();
    let turns = samples.last().and_then(|s| s.frame_rad).unwrap_or(0.0).abs() / std::f64::consts::TAU;
    assert!(turns > 15.0, "the frame turned {turns} times against the housing");
    let r = process(samples.into_iter(), &p, options(&p));
    let (e, _) = errors(&r, &p);
    assert!(e < 0.02, "{e} deg");
}

#[test]
fn round_trips_at_inclinations_10_to_80_are_within_the_predicted_sigma() {
    for (k, inc) in [10.0, 30.0, 50.0, 80.0].into_iter().enumerate() {
        for seed in 0..3 {
            let mut p = plan(
                &[(100.0, inc, 40.0), (200.0, inc + 3.0, 60.0), (300.0, inc + 5.0, 70.0)],
                seed,
            );
            p.run_bias_shift_rps = dph_to_rps(0.1 / 3.0);
            p.seed = 10 * k as u64 + seed;
            let r = run(&p);
            let (e, z) = errors(&r, &p);
            assert!(z < 3.0, "inc {inc} seed {seed}: {e} deg, {z} sigma");
            for s in &r.stations {
                let di = (s.inclination_rad - p.profile.at(s.md_m).inclination_rad).abs();
                assert!(di < 4.0 * s.sigma_inclination_rad, "inc {inc} md {}: {di} rad", s.md_m);
            }
        }
    }
}

#[test]
fn out_of_the_hole_runs_upward() {
    let mut p = plan(&[(100.0, 35.0, 120.0), (300.0, 40.0, 150.0)], 4);
    p.into_hole = false;
    let r = run(&p);
    let (_, z) = errors(&r, &p);
    assert!(z < 3.0, "{z}");
    assert!(r.stations.windows(2).all(|w| w[1].md_m < w[0].md_m));
    assert_eq!(r.stations.first().map(|s| s.md_m), Some(300.0));
}

#[test]
fn closure_recovers_a_known_drift() {
    let mut p = perfect(plan(
        &[(100.0, 20.0, 100.0), (300.0, 25.0, 130.0), (500.0, 30.0, 140.0)],
        5,
    ));
    p.spec.gyro_bias_rps = dph_to_rps(3.0);
    p.run_bias_shift_rps = dph_to_rps(2.0);
    p.end_station = true;
    let shift = ContinuousSimulator::new(&p).truth().run_bias_shift_rps;
    assert!(shift.abs() > dph_to_rps(0.3), "seed draws a usable drift: {shift}");
    let without = run(&p);
    let (e_without, _) = errors(&without, &p);
    let r = process(
        ContinuousSimulator::new(&p),
        &p,
        ContinuousOptions {
            closure: true,
            ..options(&p)
        },
    );
    let (e_with, _) = errors(&r, &p);
    let c = r.closures.first().expect("one closure at the end station");
    assert!(
        (c.drift_rps - shift).abs() < 0.02 * shift.abs(),
        "{} vs {shift}",
        c.drift_rps
    );
    assert!(
        e_without > 0.05 && e_with < 0.05 * e_without,
        "{e_without} -> {e_with} deg"
    );
    assert!(r.stations.iter().skip(1).all(|s| s.flags.contains(&Flag::Closure)));
}

#[test]
fn near_vertical_sections_are_held_and_flagged() {
    let p = plan(&[(100.0, 1.0, 50.0), (200.0, 1.5, 60.0), (300.0, 10.0, 70.0)], 6);
    let mut o = options(&p);
    o.initial_azimuth_rad = Some(50f64.to_radians());
    let r = process(ContinuousSimulator::new(&p), &p, o);
    assert_finite(&r);
    let flagged: Vec<f64> = r
        .stations
        .iter()
        .filter(|s| s.flags.contains(&Flag::NearVertical))
        .map(|s| s.md_m)
        .collect();
    assert!(flagged.contains(&110.0) && flagged.contains(&200.0), "{flagged:?}");
    assert!(!flagged.contains(&300.0), "{flagged:?}");
    // Held means held: the flagged stations keep one azimuth (the last may take up the
    // integration where its interval leaves the section), and every station's error, held
    // or not, stays within 3 of its predicted sigmas (issue #13 item 8: not only a flag).
    let held: Vec<f64> = r
        .stations
        .iter()
        .filter(|s| s.flags.contains(&Flag::NearVertical))
        .map(|s| s.azimuth_rad)
        .collect();
    let inside = &held[..held.len() - 1];
    assert!(inside.windows(2).all(|w| (w[1] - w[0]).abs() < 1e-12), "{held:?}");
    // Held through the section the azimuth has no bound (issue #13: it was held with a
    // sigma of nothing while the hole turned 10 deg): from the first held station on, the
    // sigma is infinite; before it, the stations are within 3 sigma.
    let first = r
        .stations
        .iter()
        .position(|s| s.flags.contains(&Flag::NearVertical))
        .unwrap();
    assert!(r.stations[first..].iter().all(|s| s.sigma_azimuth_rad.is_infinite()));
    for s in &r.stations[..first] {
        let e = wrap_pi(s.azimuth_rad - p.profile.at(s.md_m).azimuth_rad);
        assert!(e.abs() < 3.0 * s.sigma_azimuth_rad.max(1e-9), "md {}: {e} rad", s.md_m);
    }
}

#[test]
fn a_frame_that_cannot_follow_is_flagged_and_bridged() {
    let mut p = plan(&[(100.0, 30.0, 10.0), (400.0, 30.0, 70.0)], 7);
    p.twist_rate_rps = 40f64.to_radians();
    p.twist_noise_rps = 0.0;
    p.motor_max_rps = 10f64.to_radians();
    let r = run(&p);
    assert_finite(&r);
    assert!(r.stations.iter().any(|s| s.flags.contains(&Flag::FrameOffApsidal)));
    // The bridge carries the azimuth across within the predicted sigma (not only a flag).
    let (e, z) = errors(&r, &p);
    assert!(z < 3.0, "bridged: {e} deg = {z} sigma");
}

#[test]
fn gaps_and_reversals_are_flagged() {
    let p = plan(&[(100.0, 30.0, 10.0), (400.0, 35.0, 70.0)], 8);
    let sim = ContinuousSimulator::new(&p);
    let (t0, _) = (sim.truth().t_run_start_s, sim.truth().t_run_end_s);
    // A 5 s gap 100 s into the run, and the depth wound back by up to 2 m around 200 s.
    let samples = sim
        .filter(|s| !(s.t_s > t0 + 100.0 && s.t_s < t0 + 105.0))
        .map(|mut s| {
            let u = s.t_s - (t0 + 200.0);
            if (0.0..4.0).contains(&u) {
                s.depth_m = s.depth_m.map(|d| d - 2.0 * u.min(4.0 - u));
            }
            s
        });
    let r = process(samples, &p, options(&p));
    assert_finite(&r);
    let has = |f: Flag| r.stations.iter().filter(|s| s.flags.contains(&f)).count();
    assert_eq!(has(Flag::Gap), 1);
    assert_eq!(has(Flag::DepthReversal), 1);
    // Each depth once, in order.
    assert!(r.stations.windows(2).all(|w| w[1].md_m > w[0].md_m));
    let (e, _) = errors(&r, &p);
    assert!(e < 1.0, "{e}");
}

/// Rows in strictly increasing MD, finite, each point station once with its flag.
fn assert_rows(r: &ContinuousResult, station_md: f64) {
    assert_finite(r);
    assert!(r.stations.windows(2).all(|w| w[1].md_m > w[0].md_m), "{:?}", r.stations);
    let near: Vec<_> = r
        .stations
        .iter()
        .filter(|s| (s.md_m - station_md).abs() < 1.0)
        .collect();
    assert_eq!(near.len(), 1, "{near:?}");
    assert!(near[0].flags.contains(&Flag::PointStation), "{near:?}");
}

#[test]
fn a_mid_run_station_restarts_the_bias_and_the_azimuth() {
    // A bias shift the start station cannot see: the mid station at 300 m measures it.
    let mut p = plan(&[(100.0, 20.0, 100.0), (300.0, 25.0, 130.0), (500.0, 30.0, 140.0)], 5);
    p.run_bias_shift_rps = dph_to_rps(10.0);
    let shift = ContinuousSimulator::new(&p).truth().run_bias_shift_rps;
    assert!(shift.abs() > dph_to_rps(3.0), "seed draws a usable shift: {shift}");
    let without = run(&p);
    p.mid_stations_m = vec![300.0];
    let sim = ContinuousSimulator::new(&p);
    let mid = sim.truth().mid_stations.first().expect("a mid station").clone();
    assert_eq!(mid.md_m, 300.0);
    let with = process(sim, &p, options(&p));
    assert_rows(&with, 300.0);
    assert_eq!(with.point_stations.len(), 2);
    let err = |s: &gyrosurvey::core::continuous::ContinuousStation| {
        wrap_pi(s.azimuth_rad - p.profile.at(s.md_m).azimuth_rad).abs()
    };
    let row = with
        .stations
        .iter()
        .find(|s| s.flags.contains(&Flag::PointStation) && s.md_m > 200.0);
    let sigma_mid = row.expect("the mid station's row").sigma_azimuth_rad;
    let after = |r: &ContinuousResult| -> Vec<(f64, f64, f64)> {
        r.stations
            .iter()
            .filter(|s| s.md_m > 300.5)
            .map(|s| (s.md_m, err(s), s.sigma_azimuth_rad))
            .collect()
    };
    let (a_with, a_without) = (after(&with), after(&without));
    // After the station: within 3 of its predicted sigmas, which start at the station's
    // own sigma; without it, the shift's error grows along the run past that bound.
    for &(md, e, s) in &a_with {
        assert!(e < 3.0 * s && s >= sigma_mid * 0.999, "md {md}: {e} rad, sigma {s}");
    }
    let worst = |v: &[(f64, f64, f64)]| v.iter().map(|x| x.1).fold(0.0, f64::max);
    let end_without = a_without.last().map_or(0.0, |x| x.1);
    let at_station_without = without
        .stations
        .iter()
        .find(|s| (s.md_m - 300.0).abs() < 1e-6)
        .map_or(0.0, err);
    assert!(
        end_without > at_station_without + 2.0 * sigma_mid,
        "{end_without} vs {at_station_without}"
    );
    // With it, the error after the station stays at the station's own (no growth to speak of).
    let spread = a_with.iter().map(|x| x.1).fold(0.0, f64::max) - a_with.iter().map(|x| x.1).fold(1.0, f64::min);
    assert!(spread < 0.1 * sigma_mid, "{spread} rad");
    assert!(
        worst(&a_with) < 0.5 * worst(&a_without),
        "{} vs {}",
        worst(&a_with),
        worst(&a_without)
    );
}

#[test]
fn a_near_vertical_start_takes_the_mid_station_azimuth() {
    // Too close to vertical to compass at the start (the given start azimuth is far off)
    // or to integrate; the mid station at 300 m is inclined enough and gives the answer.
    let mut p = plan(
        &[
            (100.0, 1.0, 50.0),
            (200.0, 1.5, 60.0),
            (260.0, 15.0, 70.0),
            (400.0, 20.0, 80.0),
        ],
        6,
    );
    let mut o = options(&p);
    o.initial_azimuth_rad = Some(200f64.to_radians());
    let without = process(ContinuousSimulator::new(&p), &p, o.clone());
    p.mid_stations_m = vec![300.0];
    let with = process(ContinuousSimulator::new(&p), &p, o);
    assert_rows(&with, 300.0);
    let after = |r: &ContinuousResult| -> Vec<(f64, f64)> {
        r.stations
            .iter()
            .filter(|s| s.md_m > 299.5)
            .map(|s| {
                (
                    wrap_pi(s.azimuth_rad - p.profile.at(s.md_m).azimuth_rad).abs(),
                    s.sigma_azimuth_rad,
                )
            })
            .collect()
    };
    let a = after(&with);
    assert_eq!(a.len(), 11);
    for (e, s) in &a {
        assert!(
            e < &(3.0 * s) && s.to_degrees() < 2.0,
            "{} deg, sigma {} deg",
            e.to_degrees(),
            s.to_degrees()
        );
    }
    assert!(after(&without).iter().all(|(e, _)| e.to_degrees() > 30.0));
    assert!(with
        .stations
        .iter()
        .any(|s| s.md_m < 200.0 && s.flags.contains(&Flag::NearVertical)));
}

/// Issue #13 item 8: continuous mode's sigmas checked as a distribution, not only as a
/// bound: over 120 seeds of a 200 m run (inclinations 30-40 deg, the azimuth turning),
/// the RMS of error/sigma at the end of the run and over every depth station lies within
/// 0.85-1.15 (the RMS of 120 independent z scatters by about 0.065: the band is about 2.3
/// of those; the stations of one run are correlated, so the end-of-run z is the strict
/// one).
#[test]
fn continuous_sigmas_are_honest_over_120_seeds() {
    let (mut end, mut all) = (Vec::new(), Vec::new());
    for seed in 0..120u64 {
        let mut p = plan(&[(100.0, 30.0, 40.0), (200.0, 35.0, 55.0), (300.0, 40.0, 60.0)], seed);
        p.acquisition.sample_rate_hz = 20.0;
        p.seed = 5000 + seed;
        let r = run(&p);
        assert_finite(&r);
        for s in r.stations.iter().skip(1) {
            let e = wrap_pi(s.azimuth_rad - p.profile.at(s.md_m).azimuth_rad);
            all.push(e / s.sigma_azimuth_rad);
        }
        let last = r.stations.last().expect("stations");
        end.push(wrap_pi(last.azimuth_rad - p.profile.at(last.md_m).azimuth_rad) / last.sigma_azimuth_rad);
    }
    let rms = |z: &[f64]| (z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64).sqrt();
    eprintln!(
        "continuous, 120 seeds: end-of-run z-RMS {:.3}, all {} stations {:.3}",
        rms(&end),
        all.len(),
        rms(&all)
    );
    assert!((0.85..1.15).contains(&rms(&end)), "end-of-run z-RMS {}", rms(&end));
    assert!((0.85..1.15).contains(&rms(&all)), "per-station z-RMS {}", rms(&all));
}

/// Issue #13 item 7: where the frame already sits within the rest tolerance of its holding
/// angle after the start station (housing toolface near 90 deg: the hold is psi = 90 deg),
/// it does not slew, and position 5's rest ran on into the lead before the winch starts
/// (41.3 s against 21.1 s when the frame slews, tau 20 s), shifting its mid-time. With the
/// finder options a run uses, position 5 ends where the others do.
#[test]
fn the_start_stations_last_position_ends_where_the_frame_starts_holding() {
    for housing_deg in [90.2f64, 30.0] {
        let mut p = plan(&[(100.0, 40.0, 250.0), (300.0, 40.0, 250.0)], 6);
        p.housing_toolface_rad = Some(housing_deg.to_radians());
        p.twist_noise_rps = 0.0;
        p.lead_s = 20.0;
        let finder_opts = gyrosurvey::core::continuous::finder_options(&options(&p));
        let mut finder = gyrosurvey::core::stations::StationFinder::new(finder_opts);
        let start = ContinuousSimulator::new(&p)
            .find_map(|s| finder.push(&s))
            .expect("the start station");
        let d: Vec<f64> = start.positions.iter().map(|q| q.duration_s.unwrap()).collect();
        assert_eq!(d.len(), 5);
        for k in 1..5 {
            assert!((d[k] - d[0]).abs() < 0.5, "housing {housing_deg}: durations {d:?}");
        }
        assert!((d[4] - p.acquisition.tau_s).abs() < 0.5, "housing {housing_deg}: {d:?}");
    }
}

/// Issue #13 item 4 in continuous mode: a 1 % residual gyro scale-factor error (drawn per
/// run by the simulator) on a run whose azimuth turns 40 -> 160 deg. Declared as the
/// sensor's `gyro_scale`, the end-of-run z-RMS over 60 seeds stays within 0.7-1.3 (60
/// independent z scatter by about 0.09); the same runs processed with the term left out
/// show it was needed (z-RMS above 1.3).
#[test]
fn a_declared_gyro_scale_error_keeps_continuous_sigmas_honest() {
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for seed in 0..60u64 {
        let mut p = plan(
            &[(100.0, 40.0, 40.0), (250.0, 45.0, 100.0), (400.0, 45.0, 160.0)],
            7000 + seed,
        );
        p.acquisition.sample_rate_hz = 10.0;
        p.spec.gyro_scale = 0.01;
        let truth = p.profile.at(400.0).azimuth_rad;
        let end = |r: &ContinuousResult| {
            let last = r.stations.last().expect("stations");
            assert!((last.md_m - 400.0).abs() < 1.0, "{}", last.md_m);
            wrap_pi(last.azimuth_rad - truth) / last.sigma_azimuth_rad
        };
        with.push(end(&run(&p)));
        let mut blind = options(&p);
        blind.compass.spec.gyro_scale = 0.0;
        without.push(end(&process(ContinuousSimulator::new(&p), &p, blind)));
    }
    let rms = |z: &[f64]| (z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64).sqrt();
    eprintln!(
        "1 % gyro scale, 60 seeds: z-RMS declared {:.3}, left out {:.3}",
        rms(&with),
        rms(&without)
    );
    assert!((0.7..1.3).contains(&rms(&with)), "declared: z-RMS {}", rms(&with));
    assert!(rms(&without) > 1.3, "left out: z-RMS {}", rms(&without));
}
