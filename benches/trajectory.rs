//! Trajectory core on 10^6 stations (issue 2 item 10): `cargo bench --bench trajectory`.
//! The whole process, CSV in and CSV out, is timed by `bench/trajectory.sh`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gyrosurvey::core::trajectory::{compute, Method, SurveyStation};
use std::hint::black_box;

/// A long, smoothly curving well, one station a metre: the inclination swings between 10
/// and 110 deg, the azimuth turns all the way round several times, so every course has a
/// real dogleg (no shortcut for straight hole).
fn well(n: usize) -> Vec<SurveyStation> {
    (0..n)
        .map(|i| {
            let s = i as f64;
            SurveyStation {
                md_m: s,
                inclination_rad: (60.0 + 50.0 * (s / 7000.0).sin()).to_radians(),
                azimuth_rad: (s * 0.0013 + 0.3 * (s / 500.0).sin()).rem_euclid(std::f64::consts::TAU),
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let stations = well(1_000_000);
    let mut g = c.benchmark_group("trajectory_1e6_stations");
    g.throughput(Throughput::Elements(stations.len() as u64));
    // The machine is shared: few samples, each a whole 10^6-station well, briefly.
    g.sample_size(10)
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3));
    for (name, method) in [
        ("minimum_curvature", Method::MinimumCurvature),
        ("balanced_tangential", Method::BalancedTangential),
        ("radius_of_curvature", Method::RadiusOfCurvature),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| compute(black_box(&stations), method, None, black_box(0.5)).map(|p| p.len()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
