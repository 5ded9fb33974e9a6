//! Compassing throughput: stations solved per second by each method, predicted sigmas
//! and QC included (what `compass` does per station after ingest).
//!
//! `cargo bench --bench compass`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gyrosurvey::core::compass::{solve_station, CompassOptions, Method};
use gyrosurvey::core::earth::Site;
use gyrosurvey::core::frames::f_from_g;
use gyrosurvey::core::sample::{PositionMean, StationPositions};
use nalgebra::Vector3;

/// A noise-free inclined station (the work per station does not depend on the noise).
fn station(site: &Site) -> StationPositions {
    let positions = (0..5)
        .map(|k| {
            let frame = [0.0f64, 90.0, 180.0, 270.0, 0.0][k].to_radians();
            let m = f_from_g(2.0, 0.5, 0.3 + frame);
            PositionMean {
                position: k as u8 + 1,
                t_s: 20.0 + 45.0 * k as f64,
                frame_rad: Some(frame),
                gyro_rps: (m * site.earth_rate_enu_rps()).x + 1.5e-5,
                accel_mps2: m * Vector3::new(0.0, 0.0, site.gravity_mps2),
                samples: Some(4000),
                duration_s: Some(40.0),
                rejected: None,
            }
        })
        .collect();
    StationPositions {
        station: 1,
        md_m: 1000.0,
        positions,
        problems: vec![],
    }
}

fn bench(c: &mut Criterion) {
    let site = Site::at_latitude(61.2f64.to_radians());
    let st = station(&site);
    let mut g = c.benchmark_group("compass_station");
    g.throughput(Throughput::Elements(1));
    for method in [Method::Paper, Method::Closed, Method::Lsq] {
        let opts = CompassOptions {
            method,
            ..Default::default()
        };
        g.bench_with_input(BenchmarkId::from_parameter(method.name()), &opts, |b, o| {
            b.iter(|| solve_station(std::hint::black_box(&st), &site, o))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
