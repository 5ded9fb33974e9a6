//! Issue #13: honest answers at every attitude. Near the horizontal a gyro in the
//! cross-section of the hole tells the azimuth A from its mirror 180 deg - A only through
//! cos(theta); the program must then say the answer is ambiguous (QC `ambiguous`, both
//! branches given), never print a mirror azimuth with a small sigma and no flag. Each of
//! the reproducers is a test here, run through the real binary, and the sweep
//! below simulates probes near the horizontal in every quadrant and checks that every
//! station is still answered and that the unflagged ones are within their sigma.

use gyrosurvey::core::compass::{solve_station, CompassOptions, Method, StationSolution};
use gyrosurvey::core::earth::Site;
use gyrosurvey::core::sample::StationPositions;
use gyrosurvey::core::sensor::SensorSpec;
use gyrosurvey::core::simulate::{PointSurveyPlan, StationPlan, StationTruth};
use gyrosurvey::units::wrap_pi;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

mod common;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gyrosurvey"))
}

fn run_ok(args: &[&str], dir: &Path) -> String {
    let out = bin().args(args).current_dir(dir).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Simulates one point station with the CLI and compasses it with `method`: the JSON
/// station.
fn compass_one(dir: &Path, sim: &[&str], method: &str) -> Value {
    let mut args = vec!["simulate", "point", "--md", "1000"];
    args.extend_from_slice(sim);
    args.extend_from_slice(&["-o", "s.csv"]);
    run_ok(&args, dir);
    let json = run_ok(&["compass", "s.csv", "--method", method, "--format", "json"], dir);
    let doc: Value = serde_json::from_str(&json).unwrap();
    doc["stations"][0].clone()
}

fn qc(st: &Value) -> Vec<String> {
    st["qc"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| q.as_str().unwrap().to_string())
        .collect()
}

/// The azimuth error from `truth_deg` of the answer and, when given, of the other branch.
fn errors_deg(st: &Value, truth_deg: f64) -> (f64, Option<f64>) {
    let e = |a: f64| wrap_pi((a - truth_deg).to_radians()).to_degrees().abs();
    (
        e(st["azimuth_deg"].as_f64().unwrap()),
        st["azimuth_alt_deg"].as_f64().map(e),
    )
}

#[test]
fn reproducer_1_mirror_azimuth_at_90_deg_is_flagged_ambiguous_with_both_branches() {
    // Was: azimuth 60.6 (the mirror of 120), earth rate 3621 deg/h against 7.52, qc [].
    let dir = tempfile::tempdir().unwrap();
    for sim in [
        vec!["--inclination-deg", "90", "--azimuth-deg", "120", "--latitude", "60"],
        vec![
            "--inclination-deg",
            "90",
            "--azimuth-deg",
            "70",
            "--latitude",
            "55",
            "--seed",
            "2",
        ],
        vec![
            "--inclination-deg",
            "89.5",
            "--azimuth-deg",
            "70",
            "--latitude",
            "55",
            "--seed",
            "2",
        ],
    ] {
        let truth: f64 = sim[3].parse().unwrap();
        for method in ["lsq", "closed", "paper"] {
            let st = compass_one(dir.path(), &sim, method);
            let q = qc(&st);
            let (e, alt) = errors_deg(&st, truth);
            // Either the answer is right within 4 sigma, or the station is flagged and the
            // truth is one of the two branches given.
            let sigma = st["sigma_azimuth_deg"].as_f64();
            let bounded_and_right = sigma.is_some_and(|s| e <= 4.0 * s + 0.05);
            assert!(
                bounded_and_right || !q.is_empty(),
                "{method} {sim:?}: azimuth off by {e} deg, sigma {sigma:?}, unflagged"
            );
            assert!(q.contains(&"ambiguous".to_string()), "{method} {sim:?}: {q:?}");
            assert!(sigma.is_none(), "{method} {sim:?}: an undecided branch has no sigma");
            let alt = alt.expect("an ambiguous station gives the other branch");
            assert!(
                e.min(alt) < 5.0,
                "{method} {sim:?}: neither branch is near the truth ({e}, {alt})"
            );
        }
    }
}

#[test]
fn reproducer_1_an_earth_rate_check_that_cannot_tell_the_rate_from_nothing_fails() {
    // At 90 deg the horizontal earth rate along the hole is not seen: its sigma is larger
    // than the rate itself, and the check fails instead of passing on an infinite tolerance.
    let dir = tempfile::tempdir().unwrap();
    let st = compass_one(
        dir.path(),
        &["--inclination-deg", "90", "--azimuth-deg", "120", "--latitude", "60"],
        "lsq",
    );
    assert!(qc(&st).contains(&"earth_rate".to_string()), "{st}");
}

#[test]
fn reproducer_1_survey_never_prints_an_infinite_sigma_or_passes_an_ambiguous_station() {
    let dir = tempfile::tempdir().unwrap();
    run_ok(
        &[
            "simulate",
            "point",
            "--md",
            "1000",
            "--inclination-deg",
            "90",
            "--azimuth-deg",
            "120",
            "--latitude",
            "60",
            "-o",
            "h.csv",
        ],
        dir.path(),
    );
    let out = bin()
        .args(["survey", "h.csv"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!text.contains("inf"), "{text}");
    assert!(!text.contains("1 of 1 stations pass"), "{text}");
}

#[test]
fn reproducer_2_closed_never_answers_a_pinned_eq7_near_horizontal() {
    // Was: 0 or 180 deg with sigma 0.01 deg at 90 deg inclination (eq. 7's atan2 pinned).
    let dir = tempfile::tempdir().unwrap();
    for (inc, az, lat, seed) in [
        ("90", "120", "60", "1"),
        ("89", "120", "60", "1"),
        ("90", "30", "55", "4"),
    ] {
        let sim = [
            "--inclination-deg",
            inc,
            "--azimuth-deg",
            az,
            "--latitude",
            lat,
            "--seed",
            seed,
        ];
        let st = compass_one(dir.path(), &sim, "closed");
        let truth: f64 = az.parse().unwrap();
        let (e, alt) = errors_deg(&st, truth);
        let q = qc(&st);
        let sigma = st["sigma_azimuth_deg"].as_f64();
        let right = sigma.is_some_and(|s| e <= 4.0 * s + 0.05);
        let flagged_with_truth = q.contains(&"ambiguous".to_string()) && alt.is_some_and(|a| e.min(a) <= 5.0);
        assert!(
            right && q.is_empty() || flagged_with_truth,
            "closed {sim:?}: azimuth {} (error {e}), sigma {sigma:?}, qc {q:?}",
            st["azimuth_deg"]
        );
        assert_ne!(st["formula"], "eq7", "{sim:?}: {st}");
    }
}

#[test]
fn reproducer_3_paper_falls_back_to_eq7_where_eq5_has_no_solution_and_says_so() {
    // Was: station unsolved (`compass --method paper`).
    let dir = tempfile::tempdir().unwrap();
    let st = compass_one(
        dir.path(),
        &[
            "--inclination-deg",
            "89",
            "--azimuth-deg",
            "88",
            "--latitude",
            "55",
            "--seed",
            "1",
        ],
        "paper",
    );
    assert!(st["azimuth_deg"].is_number(), "{st}");
    assert_eq!(st["formula"], "eq7");
    assert!(st["note"].as_str().unwrap().contains("eq. (7) used instead"), "{st}");
    assert!(!qc(&st).contains(&"unsolved".to_string()));
}

const INCLINATIONS_DEG: [f64; 8] = [80.0, 85.0, 88.0, 89.0, 89.5, 90.0, 91.0, 95.0];
const AZIMUTHS_DEG: [f64; 9] = [20.0, 70.0, 88.0, 110.0, 160.0, 200.0, 250.0, 290.0, 340.0];

/// One survey over the inclination x azimuth grid near the horizontal, through the
/// simulator and the station finder.
fn survey(latitude_deg: f64, seed: u64) -> (Site, Vec<StationTruth>, Vec<StationPositions>) {
    let mut stations = Vec::new();
    for (i, &inc) in INCLINATIONS_DEG.iter().enumerate() {
        for (j, &az) in AZIMUTHS_DEG.iter().enumerate() {
            let n = i * AZIMUTHS_DEG.len() + j;
            stations.push(StationPlan {
                md_m: 100.0 + 30.0 * n as f64,
                inclination_rad: inc.to_radians(),
                azimuth_rad: az.to_radians(),
                housing_toolface_rad: Some((((n * 137) % 360) as f64).to_radians()),
            });
        }
    }
    let site = Site::at_latitude(latitude_deg.to_radians());
    let mut plan = PointSurveyPlan::new(stations, site);
    plan.acquisition.sample_rate_hz = 10.0;
    plan.seed = seed;
    let (truth, found) = common::simulate_and_find(&plan, None);
    (site, truth, found)
}

/// Tallies of a sweep: normalised errors of the unflagged stations and the counts.
#[derive(Default)]
struct Tally {
    z: Vec<f64>,
    flagged: usize,
    ambiguous_with_truth: usize,
    ambiguous: usize,
    /// (ambiguous, stations) per inclination of the grid.
    by_inclination: [(usize, usize); INCLINATIONS_DEG.len()],
}

fn check(sol: &StationSolution, t: &StationTruth, method: Method, tally: &mut Tally) {
    let what = format!(
        "{method:?} station {} (inc {:.1}, az {:.1})",
        sol.station,
        t.inclination_rad.to_degrees(),
        t.azimuth_rad.to_degrees()
    );
    let azimuth = sol
        .azimuth_rad
        .unwrap_or_else(|| panic!("{what}: not answered: {:?}", sol.note));
    let e = wrap_pi(azimuth - t.azimuth_rad);
    let i = (sol.station - 1) / AZIMUTHS_DEG.len();
    tally.by_inclination[i].1 += 1;
    if sol.qc.iter().any(|q| q == "ambiguous") {
        tally.by_inclination[i].0 += 1;
    }
    if !sol.qc.is_empty() {
        tally.flagged += 1;
        if sol.qc.iter().any(|q| q == "ambiguous") {
            tally.ambiguous += 1;
            let alt = wrap_pi(sol.azimuth_alt_rad.unwrap() - t.azimuth_rad);
            if e.abs().min(alt.abs()) < 5f64.to_radians() {
                tally.ambiguous_with_truth += 1;
            }
        }
        return;
    }
    let s = sol
        .sigma_azimuth_rad
        .unwrap_or_else(|| panic!("{what}: unflagged without a sigma"));
    assert!(
        e.abs() <= 4.0 * s + 0.05f64.to_radians(),
        "{what}: unflagged azimuth off by {:.3} deg, sigma {:.3} deg",
        e.to_degrees(),
        s.to_degrees()
    );
    tally.z.push(e / s);
}

#[test]
fn near_horizontal_every_station_is_answered_and_no_unflagged_azimuth_is_wrong() {
    for method in [Method::Lsq, Method::Closed, Method::Paper] {
        let mut tally = Tally::default();
        let mut total = 0;
        for (k, &lat) in [0.0, 55.0, 78.0].iter().enumerate() {
            for seed in 0..2u64 {
                let (site, truth, found) = survey(lat, 1300 + 10 * k as u64 + seed);
                assert_eq!(found.len(), truth.len());
                let opts = CompassOptions {
                    method,
                    spec: SensorSpec::default(),
                    ..Default::default()
                };
                for (st, t) in found.iter().zip(&truth) {
                    let sol = solve_station(st, &site, &opts);
                    check(&sol, t, method, &mut tally);
                    total += 1;
                }
            }
        }
        let n = tally.z.len();
        let rms = (tally.z.iter().map(|x| x * x).sum::<f64>() / n.max(1) as f64).sqrt();
        eprintln!(
            "{method:?}: {total} stations, {} flagged ({} ambiguous, {} of them with the truth among the branches); \
             {n} unflagged, RMS error/sigma {rms:.3}",
            tally.flagged, tally.ambiguous, tally.ambiguous_with_truth
        );
        let envelope: Vec<String> = INCLINATIONS_DEG
            .iter()
            .zip(&tally.by_inclination)
            .map(|(inc, (a, n))| format!("{inc}: {a}/{n}"))
            .collect();
        eprintln!(
            "{method:?}: ambiguous by inclination (deg: ambiguous/stations): {}",
            envelope.join(", ")
        );
        assert!(n >= total / 4, "{method:?}: only {n} of {total} stations unflagged");
        assert!(rms <= 1.4, "{method:?}: unflagged RMS error/sigma {rms:.3}");
    }
}

/// Normalised azimuth and inclination errors of least squares over `surveys` simulated
/// surveys with `spec` at `latitude_deg` (inclinations 10-80 deg in every quadrant), the
/// stations unflagged by QC only.
fn z_scores(spec: &SensorSpec, latitude_deg: f64, surveys: u64) -> (Vec<f64>, Vec<f64>, usize) {
    z_scores_processed_with(spec, spec, latitude_deg, surveys)
}

/// [`z_scores`] of a probe simulated with `probe` and processed with `declared`.
fn z_scores_processed_with(
    probe: &SensorSpec,
    declared: &SensorSpec,
    latitude_deg: f64,
    surveys: u64,
) -> (Vec<f64>, Vec<f64>, usize) {
    let spec = probe;
    let (mut za, mut zi, mut flagged) = (Vec::new(), Vec::new(), 0);
    for seed in 0..surveys {
        let mut stations = Vec::new();
        for (i, inc) in [10.0f64, 30.0, 50.0, 70.0, 80.0].iter().enumerate() {
            for (j, az) in [35.0f64, 125.0, 215.0, 305.0].iter().enumerate() {
                let n = i * 4 + j;
                stations.push(StationPlan {
                    md_m: 100.0 + 30.0 * n as f64,
                    inclination_rad: inc.to_radians(),
                    azimuth_rad: (az + 7.0 * seed as f64).to_radians(),
                    housing_toolface_rad: Some((((n * 137 + 50 * seed as usize) % 360) as f64).to_radians()),
                });
            }
        }
        let site = Site::at_latitude(latitude_deg.to_radians());
        let mut plan = PointSurveyPlan::new(stations, site);
        plan.spec = spec.clone();
        plan.acquisition.sample_rate_hz = 10.0;
        plan.seed = 7000 + seed;
        let (truth, found) = common::simulate_and_find(&plan, None);
        let opts = CompassOptions {
            spec: declared.clone(),
            ..Default::default()
        };
        for (st, t) in found.iter().zip(&truth) {
            let sol = solve_station(st, &site, &opts);
            if !sol.qc.is_empty() {
                flagged += 1;
                continue;
            }
            za.push(wrap_pi(sol.azimuth_rad.unwrap() - t.azimuth_rad) / sol.sigma_azimuth_rad.unwrap());
            zi.push((sol.inclination_rad.unwrap() - t.inclination_rad) / sol.sigma_inclination_rad.unwrap());
        }
    }
    (za, zi, flagged)
}

fn rms(z: &[f64]) -> f64 {
    (z.iter().map(|x| x * x).sum::<f64>() / z.len().max(1) as f64).sqrt()
}

#[test]
fn a_declared_gyro_scale_error_keeps_the_sigmas_honest_at_latitude_80() {
    // Was: a 1 % residual scale error gave z-scores up to 2.4 and 15 deg errors at
    // latitude 80, flagged on half the stations. Declared as `gyro_scale`, it is in the sigma.
    let spec = SensorSpec {
        gyro_scale: 0.01,
        ..SensorSpec::default()
    };
    let (za, zi, flagged) = z_scores(&spec, 80.0, 12);
    eprintln!(
        "gyro_scale 1 %, latitude 80: {} stations unflagged ({flagged} flagged), z-RMS azimuth {:.3}, inclination {:.3}",
        za.len(),
        rms(&za),
        rms(&zi)
    );
    // At 80 deg inclination and latitude 80 the earth-rate check cannot tell the rate from
    // nothing (2.6 deg/h against its sigma) and fails: those stations, a fifth, are flagged.
    assert!(flagged * 4 <= za.len() + flagged, "{flagged} flagged");
    assert!(rms(&za) <= 1.4 && rms(&za) > 0.5, "azimuth z-RMS {}", rms(&za));
    assert!(rms(&zi) <= 1.4, "inclination z-RMS {}", rms(&zi));
}

#[test]
fn a_declared_frame_reading_error_keeps_the_inclination_sigma_honest() {
    // Was: with the frame sensor 0.3 deg off, the lsq inclination sigma was 8-22x too small.
    let spec = SensorSpec {
        frame_angle_reading_error_rad: 0.3f64.to_radians(),
        ..SensorSpec::default()
    };
    let (za, zi, flagged) = z_scores(&spec, 55.0, 8);
    eprintln!(
        "frame reading error 0.3 deg: {} stations unflagged ({flagged} flagged), z-RMS azimuth {:.3}, inclination {:.3}",
        za.len(),
        rms(&za),
        rms(&zi)
    );
    assert!(flagged * 10 <= za.len(), "{flagged} flagged");
    assert!(rms(&zi) <= 1.4 && rms(&zi) > 0.5, "inclination z-RMS {}", rms(&zi));
    assert!(rms(&za) <= 1.4, "azimuth z-RMS {}", rms(&za));
}

#[test]
fn undeclared_the_gyro_scale_error_makes_the_sigmas_too_small() {
    // The check above has teeth: the same probes processed with a specification that
    // leaves the term out give larger z-scores. (A 0.3 deg frame reading error moves this
    // probe's answers by little beside its gyro noise either way: declared or not, its
    // z-RMS stays near 1, which the test above checks.)
    let scale = SensorSpec {
        gyro_scale: 0.01,
        ..SensorSpec::default()
    };
    let (declared, _, flagged_declared) = z_scores(&scale, 80.0, 12);
    let (za, _, flagged) = z_scores_processed_with(&scale, &SensorSpec::default(), 80.0, 12);
    eprintln!(
        "gyro scale undeclared: azimuth z-RMS {:.3} over {} unflagged, {flagged} flagged (declared {:.3}, {flagged_declared} flagged)",
        rms(&za),
        za.len(),
        rms(&declared)
    );
    assert!(
        rms(&za) > 1.2 * rms(&declared),
        "gyro scale undeclared: azimuth z-RMS {}",
        rms(&za)
    );
}

#[test]
fn survey_decides_an_ambiguous_branch_by_continuity_and_says_so() {
    // A well turning horizontal at azimuth 120: the stations at 80-85 deg are decided by
    // the gyro, the ones at 90 deg are not; the survey takes their branch from the stations
    // around them, and the JSON says which rule decided each.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("well.stations.csv"),
        "md_m,inclination_deg,azimuth_deg\n1000,80,118\n1030,85,119\n1060,90,120\n1090,90,120.5\n1120,85,121\n1150,80,122\n",
    )
    .unwrap();
    run_ok(
        &[
            "simulate",
            "point",
            "--stations",
            "well.stations.csv",
            "--latitude",
            "60",
            "--seed",
            "3",
            "-o",
            "w.csv",
        ],
        dir.path(),
    );
    let doc: Value = serde_json::from_str(&run_ok(&["survey", "w.csv", "--format", "json", "-q"], dir.path())).unwrap();
    let st = doc["surveys"][0]["stations"].as_array().unwrap();
    let truth = [118.0, 119.0, 120.0, 120.5, 121.0, 122.0];
    let mut by_continuity = 0;
    for (s, t) in st.iter().zip(truth) {
        let how = s["azimuth_decided_by"].as_str().unwrap();
        let (e, _) = errors_deg(s, t);
        match how {
            "gyro" => assert!(e <= 4.0 * s["sigma_azimuth_deg"].as_f64().unwrap() + 0.05, "{s}"),
            "continuity" => {
                by_continuity += 1;
                assert!(qc(s).contains(&"ambiguous".to_string()), "{s}");
                assert!(e < 10.0, "continuity chose the wrong branch: {s}");
            }
            other => panic!("station decided by {other}: {s}"),
        }
    }
    assert!(by_continuity >= 1, "no station needed continuity: {doc}");
}
