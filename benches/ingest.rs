//! Ingest throughput on an in-memory log (no disk, no page cache): the raw-log reader
//! alone, and the reader with the station finder (what `ingest` does per sample), for
//! CSV and JSON Lines. `bench/ingest.sh` times the whole process on a 200 MB file.
//!
//! `cargo bench --bench ingest`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gyrosurvey::core::stations::{FinderOptions, StationFinder};
use gyrosurvey::io::log_reader::{LogFormat, LogReader, ReadOptions};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use std::fmt::Write;

/// A point survey at 100 Hz: `stations` stations of five 40-s positions, 5-s turns and
/// a 30-m move at 1 m/s, written with the decimals of a probe log. About 2 MB a station.
fn point_log(stations: usize, json: bool) -> String {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let noise = Normal::new(0.0, 1.0).expect("valid sigma");
    let mut out = String::from("# gyrosurvey-log 1\n# latitude_deg = 61.2\n");
    if !json {
        out.push_str("t_s,depth_m,frame_deg,gyro_dph,ax_g,ay_g,az_g,temp_c\n");
    }
    let (dt, mut t, mut depth) = (0.01, 0.0, 100.0);
    let mut row = |out: &mut String, t: f64, depth: f64, frame: f64| {
        let psi = (frame + 30.0f64).to_radians();
        let (g, a, b) = (
            7.5 * psi.sin() + 3.0 + 0.6 * noise.sample(&mut rng),
            0.17 * psi.sin() + 2e-4 * noise.sample(&mut rng),
            0.17 * psi.cos() + 2e-4 * noise.sample(&mut rng),
        );
        let _ = if json {
            writeln!(
                out,
                "{{\"t_s\":{t:.4},\"depth_m\":{depth:.3},\"frame_deg\":{:.4},\"gyro_dph\":{g:.4},\
                 \"ax_g\":{a:.7},\"ay_g\":{b:.7},\"az_g\":0.9848078,\"temp_c\":31.20}}",
                frame.rem_euclid(360.0)
            )
        } else {
            writeln!(
                out,
                "{t:.4},{depth:.3},{:.4},{g:.4},{a:.7},{b:.7},0.9848078,31.20",
                frame.rem_euclid(360.0)
            )
        };
    };
    for _ in 0..stations {
        let mut frame = 0.0;
        for k in 0..5 {
            for _ in 0..4000 {
                row(&mut out, t, depth, frame);
                t += dt;
            }
            if k < 4 {
                let step = if k < 3 { 90.0 } else { -270.0 };
                let n = (500.0 * step / 90.0f64).abs() as usize;
                for _ in 0..n {
                    frame += step / n as f64;
                    row(&mut out, t, depth, frame);
                    t += dt;
                }
            }
        }
        for _ in 0..3000 {
            depth += 0.01;
            row(&mut out, t, depth, frame);
            t += dt;
        }
    }
    out
}

/// Reads every sample; with `find`, also finds the stations. Returns a count so the
/// work is not optimised away.
fn ingest(text: &str, format: LogFormat, find: bool) -> usize {
    let mut r = LogReader::new(text.as_bytes(), "bench", format, ReadOptions::default()).expect("a valid log");
    let mut finder = StationFinder::new(FinderOptions::default());
    let mut n = 0;
    while let Some(s) = r.next_sample().expect("valid rows") {
        if find && finder.push(&s).is_some() {
            n += 1;
        }
    }
    n + finder.finish().is_some() as usize + r.rows_read() as usize
}

fn bench(c: &mut Criterion) {
    let csv = point_log(10, false);
    let jsonl = point_log(2, true);
    let mut g = c.benchmark_group("ingest");
    g.sample_size(10);
    g.throughput(Throughput::Bytes(csv.len() as u64));
    g.bench_function("csv_read", |b| b.iter(|| ingest(&csv, LogFormat::Csv, false)));
    g.bench_function("csv_read_find", |b| b.iter(|| ingest(&csv, LogFormat::Csv, true)));
    g.throughput(Throughput::Bytes(jsonl.len() as u64));
    g.bench_function("jsonl_read_find", |b| {
        b.iter(|| ingest(&jsonl, LogFormat::JsonLines, true))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
