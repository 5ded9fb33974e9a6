//! The Monte Carlo of issue #4 (item 5: 1000 point-mode surveys of 30 stations, simulate +
//! process, in under 60 s on 2 cores): the whole `budget --monte-carlo` command on a few
//! surveys of the 30-station well `data/vystrinskoye-30.stations.csv` with the demo probe
//! (`data/demo-point.sensor.json`, 40 s a position), at the sensor file's default 100 Hz
//! and at 10 Hz. Each iteration simulates, rounds as the log would, calibrates, finds the
//! stations, compasses, computes the trajectory and the statistics, and writes the CSV;
//! the surveys run in parallel on rayon's pool. docs/MONTE_CARLO.md has the figures and
//! the whole-command run of 1000 surveys.
//!
//! `cargo bench --bench montecarlo -- --warm-up-time 1 --measurement-time 20`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::{Path, PathBuf};

const SURVEYS: u64 = 4;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `data/demo-point.sensor.json` with the sample rate stated.
fn sensor_at(rate_hz: u32, dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("data/demo-point.sensor.json")).expect("demo sensor");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("sensor JSON");
    v["sample_rate_hz"] = rate_hz.into();
    let p = dir.join(format!("demo-{rate_hz}hz.sensor.json"));
    std::fs::write(&p, v.to_string()).expect("temporary sensor file");
    p
}

fn monte_carlo(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("gyrosurvey-bench-montecarlo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let stations = root().join("data/vystrinskoye-30.stations.csv");
    let out = dir.join("mc.csv");
    let mut g = c.benchmark_group("montecarlo");
    g.sample_size(10);
    g.throughput(Throughput::Elements(SURVEYS));
    for rate in [100, 10] {
        let sensor = sensor_at(rate, &dir);
        let args: Vec<String> = [
            "budget",
            "--monte-carlo",
            &SURVEYS.to_string(),
            "--stations",
            &stations.display().to_string(),
            "--sensor",
            &sensor.display().to_string(),
            "--format",
            "csv",
            "-q",
            "-o",
            &out.display().to_string(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        g.bench_function(format!("{SURVEYS} point surveys x 30 stations, {rate} Hz"), |b| {
            // The whole command as a process (the command line is the binary's own).
            b.iter(|| {
                let st = std::process::Command::new(env!("CARGO_BIN_EXE_gyrosurvey"))
                    .args(&args)
                    .status()
                    .expect("gyrosurvey runs");
                assert!(st.success(), "budget --monte-carlo");
            })
        });
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, monte_carlo);
criterion_main!(benches);
