//! IEEE 952 noise terms recovered from a simulated 10^6-sample gyro record with known
//! white (angle random walk N), flicker (bias instability B) and random-walk (rate random
//! walk K) rate noise: N to 2 %, B and K within a factor 1.5, by the slope-line reading
//! and by the weighted fit.

use gyrosurvey::core::allan::noise::{noise_terms, CurvePoint, Term};
use gyrosurvey::core::allan::{analyse, averaging_factors, rate_to_phase_in_place, CiOptions, Kind, TauSpec};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// Flicker rate noise as a sum of first-order Gauss-Markov processes, one per octave of
/// correlation time from `lo` to `hi` s: each Lorentzian of variance v contributes
/// `4 v tc / (1 + (2 pi f tc)^2)` (one-sided), and a log-uniform family of them sums to
/// `v / (f ln 2)`, so v = B^2 ln2 / (2 pi) gives IEEE 952's `S(f) = B^2 / (2 pi f)`.
struct Flicker {
    states: Vec<(f64, f64, f64)>, // (x, phi, innovation sigma)
}

impl Flicker {
    fn new(b: f64, lo: f64, hi: f64, dt: f64) -> Flicker {
        let v = b * b * std::f64::consts::LN_2 / (2.0 * std::f64::consts::PI);
        let mut states = Vec::new();
        let mut tc = lo;
        while tc <= hi {
            let phi = (-dt / tc).exp();
            states.push((0.0, phi, (v * (1.0 - phi * phi)).sqrt()));
            tc *= 2.0;
        }
        Flicker { states }
    }

    fn next(&mut self, rng: &mut impl rand::Rng, g: &Normal<f64>) -> f64 {
        let mut s = 0.0;
        for st in &mut self.states {
            st.0 = st.1 * st.0 + st.2 * g.sample(rng);
            s += st.0;
        }
        s
    }
}

#[test]
fn white_flicker_random_walk_terms_from_a_million_samples() {
    let dt: f64 = 0.1;
    // deg/h units: N in dph sqrt(s), B in dph, K in dph/sqrt(s).
    let (n_true, b_true, k_true) = (0.6, 0.5, 0.0257);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
    let g = Normal::new(0.0, 1.0).unwrap();
    let mut flicker = Flicker::new(b_true, 0.1, 2e4, dt);
    let mut walk = 0.0;
    let mut y: Vec<f64> = (0..1_000_000)
        .map(|_| {
            walk += k_true * dt.sqrt() * g.sample(&mut rng);
            n_true / dt.sqrt() * g.sample(&mut rng) + flicker.next(&mut rng, &g) + walk
        })
        .collect();
    rate_to_phase_in_place(&mut y, dt);
    let ms = averaging_factors(&TauSpec::PerDecade(10), Kind::Oadev, y.len(), dt).unwrap();
    let pts = analyse(Kind::Oadev, &y, None, dt, &ms, CiOptions::default());
    let curve: Vec<CurvePoint> = pts.iter().map(CurvePoint::from).collect();
    let terms = noise_terms(&curve);
    let truth = [
        (Term::AngleRandomWalk, n_true),
        (Term::BiasInstability, b_true),
        (Term::RateRandomWalk, k_true),
    ];
    for (how, readings) in [("slope", &terms.slope), ("fit", &terms.fit)] {
        for (t, want) in truth {
            let r = readings.iter().find(|r| r.term == t).unwrap();
            let got = r.value.unwrap_or(0.0);
            let ratio = got / want;
            println!(
                "{how} {}: {got:.5} (truth {want}, ratio {ratio:.3}, {:?}, resolved {})",
                t.name(),
                r.tau_range_s,
                r.resolved
            );
            match t {
                Term::AngleRandomWalk => assert!((ratio - 1.0).abs() < 0.02, "{how} {}: {got} vs {want}", t.name()),
                _ => assert!(ratio < 1.5 && ratio > 1.0 / 1.5, "{how} {}: {got} vs {want}", t.name()),
            }
            assert!(r.resolved, "{how} {} should be resolved", t.name());
        }
        // No rate ramp in the record: the fit must not find one that matters anywhere.
        if how == "fit" {
            let ramp = readings.iter().find(|r| r.term == Term::RateRamp).unwrap();
            assert!(!ramp.resolved, "rate ramp reported as resolved: {ramp:?}");
        }
    }
}
