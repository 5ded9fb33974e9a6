//! Allan deviation speed (issue #5): octave OADEV of 10^7 samples on one core, and every
//! tau (`--taus all`) of 10^5 samples on the machine's cores; the every-tau sums alone,
//! direct (10^5) and by the FFT route of allan::fast (10^5, 10^6; issue #8).
//! `bench/allan.sh` times the whole command and compares with allantools.

use criterion::{criterion_group, criterion_main, Criterion};
use gyrosurvey::core::allan::deviation::oadev_many;
use gyrosurvey::core::allan::{
    analyse, averaging_factors, deviation, rate_to_phase_in_place, CiOptions, Kind, TauSpec,
};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use std::time::Duration;

fn white_phase(n: usize) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let g = Normal::new(0.0, 1.0).unwrap();
    let mut y: Vec<f64> = (0..n).map(|_| g.sample(&mut rng)).collect();
    rate_to_phase_in_place(&mut y, 0.01);
    y
}

fn bench(c: &mut Criterion) {
    let ci = CiOptions {
        level: 0.683,
        alpha: Some(0),
        ..CiOptions::default()
    };
    let x = white_phase(10_000_000);
    let ms = averaging_factors(&TauSpec::Octave, Kind::Oadev, x.len(), 0.01).unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut g = c.benchmark_group("allan");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    g.bench_function("oadev_octave_1e7_one_core", |b| {
        b.iter(|| one.install(|| analyse(Kind::Oadev, &x, None, 0.01, &ms, ci)))
    });
    let x5 = white_phase(100_000);
    let all = averaging_factors(&TauSpec::All, Kind::Oadev, x5.len(), 0.01).unwrap();
    g.bench_function("oadev_all_taus_1e5", |b| {
        b.iter(|| analyse(Kind::Oadev, &x5, None, 0.01, &all, ci))
    });
    // The sums alone at every tau (no EDF): one direct sum per factor, against
    // `oadev_many`, which takes the O(N log^2 N) route of allan::fast for such a list.
    g.bench_function("oadev_all_direct_1e5", |b| {
        b.iter(|| {
            all.par_iter()
                .map(|&m| deviation(Kind::Oadev, &x5, None, m, 0.01))
                .collect::<Vec<_>>()
        })
    });
    g.bench_function("oadev_all_fast_1e5", |b| b.iter(|| oadev_many(&x5, &all, 0.01)));
    let x6 = white_phase(1_000_000);
    let all6 = averaging_factors(&TauSpec::All, Kind::Oadev, x6.len(), 0.01).unwrap();
    g.bench_function("oadev_all_fast_1e6", |b| b.iter(|| oadev_many(&x6, &all6, 0.01)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
