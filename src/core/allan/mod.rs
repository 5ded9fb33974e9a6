//! Allan deviation and its family (docs/METHOD.md section 7; NIST SP 1065): the estimators on
//! phase data, rate-to-phase conversion as Stable32 does it, averaging-time lists,
//! confidence intervals from the equivalent degrees of freedom, the gyro noise terms
//! (IEEE Std 952) and the per-position averaging-time recommendation.
//!
//! Conventions: the input is a rate (a "frequency" in time-and-frequency terms, e.g. a
//! gyro in rad/s) sampled every `tau0` seconds, or its integral, the phase (e.g. an
//! angle). A deviation at tau is in the rate's unit (TDEV in the phase's unit).

pub mod deviation;
pub mod edf;
pub mod fast;
pub mod noise;
pub mod recommend;

pub use deviation::{deviation, max_factor, Estimate, Gaps};
pub use edf::ChiSquare;
use rayon::prelude::*;

/// The estimator (`--kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Allan deviation, non-overlapping.
    Adev,
    /// Overlapping Allan deviation.
    Oadev,
    /// Modified Allan deviation.
    Mdev,
    /// Hadamard deviation, non-overlapping.
    Hdev,
    /// Overlapping Hadamard deviation.
    Ohdev,
    /// Time deviation, `tau MDEV / sqrt(3)`.
    Tdev,
    /// Total deviation (reflected record).
    Totdev,
}

impl Kind {
    pub const ALL: [Kind; 7] = [
        Kind::Adev,
        Kind::Oadev,
        Kind::Mdev,
        Kind::Hdev,
        Kind::Ohdev,
        Kind::Tdev,
        Kind::Totdev,
    ];

    /// The name `--kind` takes and JSON prints.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Adev => "adev",
            Kind::Oadev => "oadev",
            Kind::Mdev => "mdev",
            Kind::Hdev => "hdev",
            Kind::Ohdev => "ohdev",
            Kind::Tdev => "tdev",
            Kind::Totdev => "totdev",
        }
    }

    /// The difference order: 2 for the Allan family, 3 for Hadamard.
    fn order(self) -> u32 {
        match self {
            Kind::Hdev | Kind::Ohdev => 3,
            _ => 2,
        }
    }
}

/// Phase from rate exactly as Stable32 and allantools: `x[0] = 0`,
/// `x[k] = tau0 sum_{i<k} y[i]`, so N rates give N+1 phase points. Done in place: the
/// vector grows by one.
///
/// # Units
/// `y` in u (e.g. rad/s), `tau0_s` in s; phase in u s (rad).
pub fn rate_to_phase_in_place(y: &mut Vec<f64>, tau0_s: f64) {
    let mut acc = 0.0;
    for v in y.iter_mut() {
        let rate = *v;
        *v = acc;
        acc += tau0_s * rate;
    }
    y.push(acc);
}

/// Which averaging times (`--taus`).
#[derive(Debug, Clone, PartialEq)]
pub enum TauSpec {
    /// m = 1, 2, 4, 8, ...
    Octave,
    /// m = 1, 10, 100, ...
    Decade,
    /// Every m from 1 to the kind's maximum.
    All,
    /// k points a decade, log-spaced (rounded to whole m, duplicates dropped).
    PerDecade(u32),
    /// These taus, s (each must be a whole multiple of tau0).
    List(Vec<f64>),
}

/// The averaging factors of `spec` on `n` phase points spaced `tau0_s`.
///
/// # Errors
/// A listed tau that is not a whole multiple of tau0 (to 1e-6 relative), or beyond what
/// the record supports, is refused with a message naming it.
pub fn averaging_factors(spec: &TauSpec, kind: Kind, n: usize, tau0_s: f64) -> Result<Vec<usize>, String> {
    let max = max_factor(kind, n);
    if max == 0 {
        return Err(format!("{n} phase points are too few for {}", kind.name()));
    }
    let geometric = |base: f64| -> Vec<usize> {
        let mut v = Vec::new();
        let mut m = 1.0f64;
        while m.round() as usize <= max {
            v.push(m.round() as usize);
            m *= base;
        }
        v
    };
    let mut ms = match spec {
        TauSpec::Octave => geometric(2.0),
        TauSpec::Decade => geometric(10.0),
        TauSpec::All => (1..=max).collect(),
        TauSpec::PerDecade(k) => {
            let k = f64::from((*k).max(1));
            let mut v = Vec::new();
            let mut i = 0.0;
            loop {
                let m = 10f64.powf(i / k).round() as usize;
                if m > max {
                    break;
                }
                v.push(m);
                i += 1.0;
            }
            v
        }
        TauSpec::List(taus) => {
            let mut v = Vec::with_capacity(taus.len());
            for &tau in taus {
                let r = tau / tau0_s;
                let m = r.round();
                if !(m >= 1.0 && (r - m).abs() <= 1e-6 * m) {
                    return Err(format!(
                        "tau {} s is not a whole multiple of tau0 = {} s",
                        crate::error::Short(tau),
                        crate::error::Short(tau0_s)
                    ));
                }
                let m = m as usize;
                if m > max {
                    return Err(format!(
                        "tau {tau} s needs m = {m}, but {} on {n} phase points goes to m = {max} ({} s)",
                        kind.name(),
                        max as f64 * tau0_s
                    ));
                }
                v.push(m);
            }
            v
        }
    };
    ms.dedup();
    Ok(ms)
}

/// The most the sums of one curve may cost ([`sum_cost`], about a nanosecond a unit on one
/// core); a request past it is refused ([`check_cost`]) rather than left to run for hours.
/// About a minute on two cores (docs/ALLAN.md).
pub const MAX_SUM_COST: f64 = 5e10;

/// What the sums of `kind` at the factors `ms` on `n` phase points cost, in units of one
/// vectorised squared term (measured: docs/ALLAN.md): `N - 3m` a factor for the overlapping
/// Hadamard sum, 1.5 (N - 2m) for the overlapping Allan sum with gaps, 2.5 (N - 3m + 1) for
/// the modified (a slide and a square a term), 1.5 (N - 2) for the total, `N/m` for the
/// non-overlapping kinds; a gap-free OADEV counts the cheaper of its blocked direct sums and
/// its FFT route (`fast::cost`, 0.4 of a unit a term). So every factor (`--taus all`) costs about `N^2/6` (ohdev),
/// `0.42 N^2` (mdev, tdev), `0.75 N^2` (totdev), `0.37 N^2` (oadev with gaps), `N ln N` (adev,
/// hdev) and `6 N log2(N)^2` (gap-free oadev).
pub fn sum_cost(kind: Kind, n: usize, ms: &[usize], gapped: bool) -> f64 {
    if kind == Kind::Oadev && !gapped {
        // `fast`'s unit is one term of the blocked AVX2 kernel, 0.4 of this one.
        return 0.4 * fast::cost(n, ms);
    }
    let max = max_factor(kind, n);
    let nf = n as f64;
    let per = |m: usize| -> f64 {
        if m == 0 || m > max {
            return 0.0;
        }
        let m = m as f64;
        match kind {
            Kind::Adev => (nf - 2.0 * m) / m,
            Kind::Hdev => (nf - 3.0 * m) / m,
            Kind::Oadev => 1.5 * (nf - 2.0 * m),
            Kind::Ohdev => nf - 3.0 * m,
            Kind::Mdev | Kind::Tdev => 2.5 * (nf - 3.0 * m + 1.0),
            Kind::Totdev => 1.5 * (nf - 2.0),
        }
    };
    ms.iter().map(|&m| per(m)).sum()
}

/// Refuses a curve whose sums would cost more than [`MAX_SUM_COST`], saying why and what to
/// ask for instead. A gap-free OADEV is never refused: every tau costs it `O(N log^2 N)`
/// (its FFT route), not `O(N^2)`.
///
/// # Errors
/// The message, for the caller to report as a usage error.
pub fn check_cost(kind: Kind, n: usize, ms: &[usize], gapped: bool) -> Result<(), String> {
    let cost = sum_cost(kind, n, ms, gapped);
    if cost <= MAX_SUM_COST || (kind == Kind::Oadev && !gapped) {
        return Ok(());
    }
    let route = if kind == Kind::Oadev {
        " with gaps (gap-free oadev has an O(N log^2 N) route for every tau)"
    } else {
        " (only gap-free oadev has an O(N log^2 N) route for every tau)"
    };
    Err(format!(
        "{} at {} averaging factors on {n} phase points would cost about {cost:.1e} terms, more than the {MAX_SUM_COST:.0e} allowed: \
         its cost grows with the square of the record{route}. Use --taus octave, decade or N-per-decade (e.g. 10-per-decade), or a shorter record",
        kind.name(),
        ms.len(),
    ))
}

/// One point of a deviation curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Averaging factor, tau = m tau0.
    pub m: usize,
    /// Averaging time, s.
    pub tau_s: f64,
    /// The deviation (u/s for rate unit u; TDEV in u s).
    pub dev: f64,
    /// Number of terms in the sum.
    pub n: usize,
    /// Noise exponent alpha used for the EDF (identified or given).
    pub alpha: i32,
    /// Equivalent degrees of freedom.
    pub edf: f64,
    /// Confidence bounds at the requested level (None where the EDF is undefined).
    pub ci: Option<(f64, f64)>,
}

/// How confidence intervals are formed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CiOptions {
    /// Two-sided confidence level (Stable32: 0.683).
    pub level: f64,
    /// The noise exponent to assume; None identifies it at each tau.
    pub alpha: Option<i32>,
    /// How the chi-square quantiles are computed (exact, or Stable32's way).
    pub chi_square: ChiSquare,
}

impl Default for CiOptions {
    fn default() -> Self {
        CiOptions {
            level: 0.683,
            alpha: None,
            chi_square: ChiSquare::Exact,
        }
    }
}

/// The deviation of `kind` at each averaging factor, with EDF and confidence bounds. The
/// taus are computed in parallel; factors where every term touches a gap are dropped.
///
/// Noise identification needs 30 decimated points: at longer taus the last identified
/// exponent carries on (Stable32 does the same); with none identified, white FM.
///
/// # Units
/// `x` phase in u s, `tau0_s` in s; deviations in u.
pub fn analyse(kind: Kind, x: &[f64], gaps: Option<&Gaps>, tau0_s: f64, ms: &[usize], ci: CiOptions) -> Vec<Point> {
    let devs: Vec<Option<Estimate>> = if kind == Kind::Oadev && gaps.is_none() {
        deviation::oadev_many(x, ms, tau0_s)
    } else {
        ms.par_iter().map(|&m| deviation(kind, x, gaps, m, tau0_s)).collect()
    };
    let d = kind.order();
    let alphas: Vec<Option<i32>> = match ci.alpha {
        Some(a) => vec![Some(a); ms.len()],
        None => ms.par_iter().map(|&m| edf::noise_alpha(x, m, d)).collect(),
    };
    let mut last_alpha = 0;
    let n = x.len();
    let mut out = Vec::with_capacity(ms.len());
    for ((&m, est), alpha) in ms.iter().zip(devs).zip(alphas) {
        let alpha = alpha.unwrap_or(last_alpha);
        last_alpha = alpha;
        let Some(est) = est else { continue };
        let edf = match kind {
            Kind::Adev => edf::edf_greenhall(alpha, 2, m, n, false, false),
            Kind::Oadev => edf::edf_greenhall(alpha, 2, m, n, true, false),
            Kind::Mdev | Kind::Tdev => edf::edf_greenhall(alpha, 2, m, n, true, true),
            Kind::Hdev => edf::edf_greenhall(alpha, 3, m, n, false, false),
            Kind::Ohdev => edf::edf_greenhall(alpha, 3, m, n, true, false),
            Kind::Totdev => edf::edf_totdev(alpha, m, n),
        };
        out.push(Point {
            m,
            tau_s: m as f64 * tau0_s,
            dev: est.dev,
            n: est.n,
            alpha,
            edf,
            ci: edf::confidence_interval(est.dev, edf, ci.level, ci.chi_square),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rate_to_phase_gives_n_plus_one_points() {
        let mut v = vec![1.0, 2.0, 3.0];
        rate_to_phase_in_place(&mut v, 0.5);
        assert_eq!(v, vec![0.0, 0.5, 1.5, 3.0]);
    }

    #[test]
    fn tau_lists() {
        assert_eq!(
            averaging_factors(&TauSpec::Octave, Kind::Oadev, 1001, 1.0).unwrap(),
            vec![1, 2, 4, 8, 16, 32, 64, 128, 256]
        );
        assert_eq!(
            averaging_factors(&TauSpec::Decade, Kind::Oadev, 1001, 1.0).unwrap(),
            vec![1, 10, 100]
        );
        assert_eq!(
            averaging_factors(&TauSpec::All, Kind::Hdev, 10, 1.0).unwrap(),
            vec![1, 2, 3]
        );
        assert_eq!(
            averaging_factors(&TauSpec::PerDecade(3), Kind::Oadev, 1001, 1.0).unwrap(),
            vec![1, 2, 5, 10, 22, 46, 100, 215, 464]
        );
        assert_eq!(
            averaging_factors(&TauSpec::List(vec![0.5, 5.0]), Kind::Oadev, 1001, 0.5).unwrap(),
            vec![1, 10]
        );
        assert!(averaging_factors(&TauSpec::List(vec![0.7]), Kind::Oadev, 1001, 0.5).is_err());
        assert!(averaging_factors(&TauSpec::List(vec![600.0]), Kind::Oadev, 1001, 1.0).is_err());
    }

    #[test]
    fn every_tau_of_a_quadratic_kind_is_refused_past_the_cost() {
        let all = |kind: Kind, n: usize| averaging_factors(&TauSpec::All, kind, n, 1.0).unwrap();
        let octave = |kind: Kind, n: usize| averaging_factors(&TauSpec::Octave, kind, n, 1.0).unwrap();
        for kind in [Kind::Mdev, Kind::Tdev, Kind::Ohdev, Kind::Totdev] {
            assert!(
                check_cost(kind, 100_001, &all(kind, 100_001), false).is_ok(),
                "{kind:?}"
            );
            let e = check_cost(kind, 1_000_001, &all(kind, 1_000_001), false).unwrap_err();
            assert!(e.contains("square of the record") && e.contains("--taus octave"), "{e}");
            assert!(
                check_cost(kind, 15_000_001, &octave(kind, 15_000_001), false).is_ok(),
                "{kind:?}"
            );
        }
        // Gap-free OADEV has its FFT route; with gaps it is quadratic too. The non-overlapping
        // kinds cost N ln N.
        assert!(check_cost(Kind::Oadev, 15_000_001, &all(Kind::Oadev, 15_000_001), false).is_ok());
        assert!(check_cost(Kind::Oadev, 1_000_001, &all(Kind::Oadev, 1_000_001), true).is_err());
        for kind in [Kind::Adev, Kind::Hdev] {
            assert!(
                check_cost(kind, 15_000_001, &all(kind, 15_000_001), false).is_ok(),
                "{kind:?}"
            );
        }
        // The limit in N for every tau (docs/ALLAN.md): mdev 346 000, ohdev 548 000, totdev 258 000.
        let limit = |kind: Kind| {
            let (mut lo, mut hi) = (1000usize, 10_000_000usize);
            while hi - lo > 1000 {
                let mid = (lo + hi) / 2;
                if check_cost(kind, mid, &all(kind, mid), false).is_ok() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        for (kind, want) in [
            (Kind::Mdev, 346_000.0),
            (Kind::Ohdev, 548_000.0),
            (Kind::Totdev, 258_000.0),
        ] {
            let got = limit(kind) as f64;
            assert!((got - want).abs() <= 0.01 * want, "{kind:?}: {got}");
        }
    }
}
