//! Continuous mode end to end on one hour of 1 kHz data (3.6 million samples, issue #3):
//! CSV text in memory -> log reader -> calibration, station finder, filters, RK4 ->
//! stations every 10 m. The log is written once by the simulator (a start station, then a
//! 3360 m run at 1 m/s). The whole-process figure on a file is in docs/CONTINUOUS.md.
//!
//! `cargo bench --bench continuous -- --warm-up-time 1 --measurement-time 10`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gyrosurvey::core::continuous::{ContinuousOptions, ContinuousProcessor};
use gyrosurvey::core::earth::Site;
use gyrosurvey::core::simulate::{ContinuousPlan, ContinuousSimulator, WellProfile};
use gyrosurvey::io::log_reader::{LogFormat, LogReader, ReadOptions};
use gyrosurvey::io::log_writer::{LogColumns, LogWriter};
use gyrosurvey::io::meta::Metadata;

/// The simulated hour as CSV bytes.
fn hour_log() -> Vec<u8> {
    let pts: Vec<(f64, f64, f64)> = [
        (0.0, 5.0, 100.0),
        (800.0, 25.0, 140.0),
        (1600.0, 45.0, 160.0),
        (2400.0, 60.0, 150.0),
        (3360.0, 70.0, 130.0),
    ]
    .iter()
    .map(|&(md, i, a): &(f64, f64, f64)| (md, i.to_radians(), a.to_radians()))
    .collect();
    let mut plan = ContinuousPlan::new(
        WellProfile::new(&pts).expect("valid profile"),
        Site::at_latitude(61f64.to_radians()),
    );
    plan.acquisition.sample_rate_hz = 1000.0;
    let mut meta = Metadata::default();
    meta.set("latitude_deg", "61");
    meta.set("mode", "continuous");
    let mut w = LogWriter::new(Vec::new(), &meta, LogColumns::all(), LogFormat::Csv).expect("in memory");
    for s in ContinuousSimulator::new(&plan) {
        w.write(&s).expect("in memory");
    }
    w.into_inner().expect("in memory")
}

fn bench(c: &mut Criterion) {
    let log = hour_log();
    let site = Site::at_latitude(61f64.to_radians());
    let mut g = c.benchmark_group("continuous");
    g.sample_size(10);
    g.throughput(Throughput::Bytes(log.len() as u64));
    g.bench_function("hour_1khz_csv_to_stations", |b| {
        b.iter(|| {
            let mut r = LogReader::new(&log[..], "hour.csv", LogFormat::Csv, ReadOptions::default()).expect("header");
            let mut p = ContinuousProcessor::new(site, ContinuousOptions::default());
            while let Some(s) = r.next_sample().expect("valid rows") {
                p.push(&s);
            }
            p.finish().expect("stations").stations.len()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
