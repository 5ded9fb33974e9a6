//! The paper's simulated continuous survey (METHOD.md section 10; issue #3 item 3) over
//! Monte Carlo seeds: a Vystrinskoye-like well (`data/vystrinskoye.profile.csv`), 690 m at
//! 1 m/s, latitude 61 deg N; gyro constant drift 0.1 deg/h (3 sigma), accelerometer
//! constant error 4e-4 g (3 sigma), accelerometer noise 1e-4 g (1 sigma per sample at
//! 100 Hz). The paper claims an azimuth error accumulated over the run of at most
//! 0.23 deg and a plan position error at 690 m of at most 1.1 m.
//!
//! The full table (200 seeds, docs/CONTINUOUS.md):
//! `cargo test --release --test continuous_paper -- --ignored --nocapture`

use gyrosurvey::core::compass::CompassOptions;
use gyrosurvey::core::continuous::{ContinuousOptions, ContinuousProcessor, ContinuousResult};
use gyrosurvey::core::earth::Site;
use gyrosurvey::core::sensor::SensorSpec;
use gyrosurvey::core::simulate::{perfect_sensor, ContinuousPlan, ContinuousSimulator, WellProfile};
use gyrosurvey::core::trajectory::{compute, Method, SurveyStation};
use gyrosurvey::units::{dph_to_rps, g_to_mps2, wrap_pi};
use rayon::prelude::*;

fn vystrinskoye() -> WellProfile {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/vystrinskoye.profile.csv");
    let f = std::fs::File::open(path).expect("the shipped profile");
    let t = gyrosurvey::io::stations_file::read_stations(std::io::BufReader::new(f), path).expect("a stations file");
    let pts: Vec<(f64, f64, f64)> = t
        .rows
        .iter()
        .map(|r| (r.md_m, r.inclination_rad, r.azimuth_rad))
        .collect();
    WellProfile::new(&pts).expect("a valid profile")
}

/// The paper's error assumptions and nothing else.
fn paper_spec() -> SensorSpec {
    SensorSpec {
        gyro_bias_rps: dph_to_rps(3.0),
        accel_bias_mps2: g_to_mps2(4e-4 / 3.0),
        // 1e-4 g per sample at 100 Hz.
        accel_noise_mps2_rhz: g_to_mps2(1e-4 / 10.0),
        ..perfect_sensor()
    }
}

/// The paper's errors plus the default sensor's gyro noise (ARW 0.01 deg/sqrt(h), bias
/// instability 0.02 deg/h, in-station drift 1 deg/h per h) and frame stops within 0.05 deg:
/// what a real MEMS probe adds to the paper's assumptions.
fn realistic_spec() -> SensorSpec {
    SensorSpec {
        accel_bias_mps2: g_to_mps2(4e-4 / 3.0),
        accel_noise_mps2_rhz: g_to_mps2(1e-4 / 10.0),
        accel_scale: 0.0,
        ..SensorSpec::default()
    }
}

fn plan(seed: u64, end_station: bool, spec: &SensorSpec) -> ContinuousPlan {
    let mut p = ContinuousPlan::new(vystrinskoye(), Site::at_latitude(61f64.to_radians()));
    p.spec = spec.clone();
    p.acquisition.sample_rate_hz = 100.0;
    p.run_bias_shift_rps = dph_to_rps(0.1 / 3.0);
    p.end_station = end_station;
    p.seed = seed;
    p
}

#[derive(Debug, Clone, Copy)]
struct Outcome {
    /// Azimuth error at 690 m, and its growth over the run (end minus start), deg.
    az_end_deg: f64,
    az_growth_deg: f64,
    /// Plan distance between the computed and the true position at 690 m, m.
    plan_m: f64,
}

fn process(p: &ContinuousPlan, station_accel_bias: bool, closure: bool) -> ContinuousResult {
    let opts = ContinuousOptions {
        station_accel_bias,
        closure,
        compass: CompassOptions {
            spec: p.spec.clone(),
            ..Default::default()
        },
        ..Default::default()
    };
    let mut proc = ContinuousProcessor::new(p.site, opts);
    for s in ContinuousSimulator::new(p) {
        proc.push(&s);
    }
    proc.finish().expect("the run is processed")
}

fn outcome(p: &ContinuousPlan, r: &ContinuousResult) -> Outcome {
    let err = |s: &gyrosurvey::core::continuous::ContinuousStation| {
        wrap_pi(s.azimuth_rad - p.profile.at(s.md_m).azimuth_rad).to_degrees()
    };
    let (first, last) = (&r.stations[0], &r.stations[r.stations.len() - 1]);
    let est: Vec<SurveyStation> = r
        .stations
        .iter()
        .map(|s| SurveyStation {
            md_m: s.md_m,
            inclination_rad: s.inclination_rad,
            azimuth_rad: s.azimuth_rad,
        })
        .collect();
    let truth: Vec<SurveyStation> = r
        .stations
        .iter()
        .map(|s| {
            let t = p.profile.at(s.md_m);
            SurveyStation {
                md_m: s.md_m,
                inclination_rad: t.inclination_rad,
                azimuth_rad: t.azimuth_rad,
            }
        })
        .collect();
    let a = compute(&est, Method::MinimumCurvature, None, 0.0).expect("trajectory");
    let b = compute(&truth, Method::MinimumCurvature, None, 0.0).expect("trajectory");
    let (ea, eb) = (a[a.len() - 1], b[b.len() - 1]);
    Outcome {
        az_end_deg: err(last),
        az_growth_deg: err(last) - err(first),
        plan_m: (ea.north_m - eb.north_m).hypot(ea.east_m - eb.east_m),
    }
}

/// Median and 95th percentile of |x|.
fn stats(mut v: Vec<f64>) -> (f64, f64) {
    for x in &mut v {
        *x = x.abs();
    }
    v.sort_by(f64::total_cmp);
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    (q(0.5), q(0.95))
}

/// The four processings: (name, end station simulated, station accel bias, closure).
const VARIANTS: [(&str, bool, bool, bool); 4] = [
    ("paper (start station, integration)", false, false, false),
    ("+ accelerometer x/y bias from the start station", false, true, false),
    ("+ closure on an end station", true, false, true),
    ("both", true, true, true),
];

fn table(seeds: u64, spec: &SensorSpec) -> Vec<(&'static str, [(f64, f64); 3])> {
    VARIANTS
        .iter()
        .map(|&(name, end, bias, closure)| {
            let out: Vec<Outcome> = (0..seeds)
                .into_par_iter()
                .map(|seed| {
                    let p = plan(seed, end, spec);
                    outcome(&p, &process(&p, bias, closure))
                })
                .collect();
            let col = |f: fn(&Outcome) -> f64| stats(out.iter().map(f).collect());
            (
                name,
                [col(|o| o.az_end_deg), col(|o| o.az_growth_deg), col(|o| o.plan_m)],
            )
        })
        .collect()
}

fn print(rows: &[(&str, [(f64, f64); 3])], seeds: u64) {
    println!("{seeds} seeds | azimuth error at 690 m, deg (median / p95) | azimuth growth over the run, deg | plan error at 690 m, m");
    for (name, [a, g, p]) in rows {
        println!(
            "| {name} | {:.3} / {:.3} | {:.3} / {:.3} | {:.2} / {:.2} |",
            a.0, a.1, g.0, g.1, p.0, p.1
        );
    }
}

#[test]
fn paper_survey_few_seeds_meets_the_papers_figures() {
    let seeds = 12;
    let rows = table(seeds, &paper_spec());
    print(&rows, seeds);
    let paper = rows[0].1;
    // The paper's bounds, at its assumptions, hold at the median.
    assert!(paper[0].0 < 0.23, "azimuth {:?}", paper[0]);
    assert!(paper[2].0 < 1.1, "plan {:?}", paper[2]);
    // Removing the station-found accelerometer bias beats the paper's processing.
    assert!(rows[1].1[0].0 < paper[0].0, "{:?} vs {:?}", rows[1].1[0], paper[0]);
    // The aim: half the paper's error, azimuth and plan, with both improvements.
    assert!(
        rows[3].1[0].0 < 0.5 * paper[0].0,
        "{:?} vs {:?}",
        rows[3].1[0],
        paper[0]
    );
    assert!(
        rows[3].1[2].0 < 0.5 * paper[2].0,
        "{:?} vs {:?}",
        rows[3].1[2],
        paper[2]
    );
}

#[test]
#[ignore = "200 Monte Carlo seeds: the table of docs/CONTINUOUS.md"]
fn paper_survey_monte_carlo_table() {
    let seeds = 200;
    println!("The paper's assumptions:");
    let paper = table(seeds, &paper_spec());
    print(&paper, seeds);
    println!("With a real gyro's noise too:");
    let real = table(seeds, &realistic_spec());
    print(&real, seeds);
    // The medians and 95th percentiles docs/CONTINUOUS.md prints, per row: azimuth at
    // 690 m (deg) and plan error (m). The seeds are fixed, so the table reproduces to its
    // printed digits; 10 % (or one unit of the last digit) keeps the doc honest without
    // tying it to rounding.
    let docs_paper = [
        ((0.055, 0.160), (0.20, 0.56)),
        ((0.019, 0.057), (0.07, 0.17)),
        ((0.005, 0.013), (0.07, 0.18)),
        ((0.004, 0.011), (0.02, 0.05)),
    ];
    let docs_real = [
        ((0.337, 0.891), (1.24, 3.08)),
        ((0.351, 0.835), (1.21, 3.06)),
        ((0.236, 0.714), (0.84, 2.71)),
        ((0.242, 0.732), (0.84, 2.68)),
    ];
    let near = |got: f64, doc: f64, unit: f64| (got - doc).abs() <= (0.1 * doc).max(unit);
    for (rows, docs) in [(&paper, &docs_paper), (&real, &docs_real)] {
        for ((name, [az, _, plan]), (daz, dplan)) in rows.iter().zip(docs.iter()) {
            assert!(
                near(az.0, daz.0, 0.001) && near(az.1, daz.1, 0.001),
                "{name}: azimuth {az:?} against the doc's {daz:?}"
            );
            assert!(
                near(plan.0, dplan.0, 0.01) && near(plan.1, dplan.1, 0.01),
                "{name}: plan {plan:?} against the doc's {dplan:?}"
            );
        }
    }
    // The doc's conclusions: under the paper's assumptions its bounds hold even at the 95th
    // percentile; with real noise the closure cuts the median plan error.
    assert!(paper[0].1[0].1 < 0.23 && paper[0].1[2].1 < 1.1);
    assert!(real[2].1[2].0 < real[0].1[2].0);
}
