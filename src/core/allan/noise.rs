//! Gyro noise terms from an Allan-variance curve (IEEE Std 952-1997 annex C;
//! `tests/data/allan/README.md`):
//!
//! `sigma^2(tau) = 3 Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2`
//!
//! Two readings. The slope lines: each term alone is a straight line of slope -1, -1/2,
//! 0, +1/2, +1 on the log-log plot (the standard reading where its term dominates: the
//! -1/2 line at tau = 1 gives N, the flat part gives B, the +1/2 line at tau = 3 gives K),
//! read where the term dominates from points with enough degrees of freedom
//! (`slope_reading`); since the terms add, the curve never dips below any of them, so
//! where a term does not dominate anywhere the highest line still touching the curve from
//! below bounds it (an upper bound, not a reading). And
//! the weighted least-squares fit of the five-term model, weights from each point's EDF
//! (the variance of a variance estimate is `2 sigma^4 / edf`), coefficients kept
//! non-negative.
//!
//! Units: for a rate in u (e.g. rad/s): Q in u s, N in u sqrt(s), B in u, K in u/sqrt(s),
//! R in u/s.

use std::f64::consts::{LN_2, PI};

/// One of the five IEEE 952 terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Term {
    Quantization,
    AngleRandomWalk,
    BiasInstability,
    RateRandomWalk,
    RateRamp,
}

impl Term {
    pub const ALL: [Term; 5] = [
        Term::Quantization,
        Term::AngleRandomWalk,
        Term::BiasInstability,
        Term::RateRandomWalk,
        Term::RateRamp,
    ];

    /// The exponent p of `sigma^2 ~ tau^p`.
    pub fn power(self) -> i32 {
        self as i32 - 2
    }

    /// `sigma^2 = factor * value^2 * tau^p`.
    fn factor(self) -> f64 {
        match self {
            Term::Quantization => 3.0,
            Term::AngleRandomWalk => 1.0,
            Term::BiasInstability => 2.0 * LN_2 / PI,
            Term::RateRandomWalk => 1.0 / 3.0,
            Term::RateRamp => 0.5,
        }
    }

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Term::Quantization => "quantization",
            Term::AngleRandomWalk => "angle random walk",
            Term::BiasInstability => "bias instability",
            Term::RateRandomWalk => "rate random walk",
            Term::RateRamp => "rate ramp",
        }
    }
}

/// A point of the curve the terms are read from: an Allan-type (ADEV/OADEV) deviation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    pub tau_s: f64,
    pub dev: f64,
    pub edf: f64,
}

impl From<&super::Point> for CurvePoint {
    /// The part of an analysed point the noise reading needs.
    fn from(p: &super::Point) -> Self {
        CurvePoint {
            tau_s: p.tau_s,
            dev: p.dev,
            edf: p.edf,
        }
    }
}

/// One term as read.
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    pub term: Term,
    /// The coefficient (units in the module doc); None where nothing can be read.
    pub value: Option<f64>,
    /// The taus where this term carries at least half the variance, s.
    pub tau_range_s: Option<(f64, f64)>,
    /// Whether the record resolves the term (else `value` is an upper bound or absent).
    pub resolved: bool,
    /// Why not, when not ("masked by angle random walk", "record too short", ...).
    pub note: Option<String>,
}

/// Both readings of the five terms.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseTerms {
    pub slope: Vec<Reading>,
    pub fit: Vec<Reading>,
}

/// Points worth reading from: an EDF of at least 4 (a 68 % interval within about ±40 %).
fn usable(curve: &[CurvePoint]) -> Vec<CurvePoint> {
    curve
        .iter()
        .copied()
        .filter(|p| p.dev > 0.0 && p.dev.is_finite() && p.tau_s > 0.0 && (p.edf >= 4.0 || p.edf.is_nan()))
        .collect()
}

/// Reads both ways. Needs at least 3 usable points; else every term is unresolved.
pub fn noise_terms(curve: &[CurvePoint]) -> NoiseTerms {
    let pts = usable(curve);
    let fit_c = fit(&pts);
    let fit_readings = Term::ALL
        .iter()
        .zip(fit_c)
        .map(|(&t, c)| fit_reading(&pts, &fit_c, t, c))
        .collect();
    let slope = Term::ALL.iter().map(|&t| slope_reading(&pts, &fit_c, t)).collect();
    NoiseTerms {
        slope,
        fit: fit_readings,
    }
}

fn var_term(c: f64, t: Term, tau: f64) -> f64 {
    c * tau.powi(t.power())
}

/// The fitted model's variance at `tau`: the five terms summed.
fn model_var(fit_c: &[f64; 5], tau: f64) -> f64 {
    Term::ALL.iter().zip(fit_c).map(|(&u, &cu)| var_term(cu, u, tau)).sum()
}

/// The term that carries most of the fitted variance at `tau`.
fn dominant(fit_c: &[f64; 5], tau: f64) -> Term {
    let mut best = (Term::AngleRandomWalk, -1.0);
    for (&t, &c) in Term::ALL.iter().zip(fit_c) {
        let v = var_term(c, t, tau);
        if v > best.1 {
            best = (t, v);
        }
    }
    best.0
}

fn range_where(pts: &[CurvePoint], share: impl Fn(&CurvePoint) -> f64) -> Option<(f64, f64)> {
    let inside: Vec<f64> = pts.iter().filter(|p| share(p) >= 0.5).map(|p| p.tau_s).collect();
    Some((*inside.first()?, *inside.last()?))
}

/// The EDF a point needs for the slope reading to use it: its variance estimate is then
/// within about +-35 % (1 sigma, `sqrt(2 / edf)`), and a handful of such points fix a line.
const EDF_FOR_READING: f64 = 16.0;

/// The slope reading of one term (module doc). The line of the term's slope is read where
/// the fitted model gives the term at least half the variance, from the points with at
/// least [`EDF_FOR_READING`] degrees of freedom: the EDF-weighted mean of `sigma^2 / tau^p`
/// there, each point less the fitted variance of the other terms (each point's variance
/// is an unbiased estimate; the lowest point of a noisy curve is not: it sits below the
/// line by its scatter). IEEE 952 reads the angle random
/// walk the same way, on the -1/2 slope at tau = 1 s. Where no such region exists, or the
/// curve there does not follow the term's slope, the term is not resolved and the value is
/// the highest line that still touches the curve from below: an upper bound.
fn slope_reading(pts: &[CurvePoint], fit_c: &[f64; 5], t: Term) -> Reading {
    let mut unresolved = Reading {
        term: t,
        value: None,
        tau_range_s: None,
        resolved: false,
        note: None,
    };
    if pts.len() < 3 {
        unresolved.note = Some("too few points on the curve".into());
        return unresolved;
    }
    let p = t.power();
    // The upper bound: the highest line of slope p/2 that still touches the curve.
    let (at, c_bound) = pts
        .iter()
        .map(|q| (q.tau_s, q.dev * q.dev / q.tau_s.powi(p)))
        .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
    let bound = (c_bound / t.factor()).sqrt();
    let total = |tau: f64| model_var(fit_c, tau);
    let c_fit = fit_c[t as usize];
    let region: Vec<&CurvePoint> = pts
        .iter()
        .filter(|q| q.edf >= EDF_FOR_READING && c_fit > 0.0 && var_term(c_fit, t, q.tau_s) >= 0.5 * total(q.tau_s))
        .collect();
    let slope = log_slope(&region);
    let span_decades = match (region.first(), region.last()) {
        (Some(a), Some(b)) => (b.tau_s / a.tau_s).log10(),
        _ => 0.0,
    };
    let ok = match t {
        Term::BiasInstability => span_decades >= 1.0 && slope.is_some_and(|s| s.abs() < 0.2),
        _ => region.len() >= 2 && slope.is_some_and(|s| (s - f64::from(p) / 2.0).abs() < 0.2),
    };
    let as_bound = || Reading {
        term: t,
        value: Some(bound),
        tau_range_s: None,
        resolved: false,
        note: Some(reason(pts, fit_c, t, at, true)),
    };
    if !ok {
        return as_bound();
    }
    let weight: f64 = region.iter().map(|q| q.edf).sum();
    // Each point less what the fit gives the other terms there.
    let c = region
        .iter()
        .map(|q| q.edf * (q.dev * q.dev - (total(q.tau_s) - var_term(c_fit, t, q.tau_s))) / q.tau_s.powi(p))
        .sum::<f64>()
        / weight;
    if c.is_nan() || c <= 0.0 {
        return as_bound();
    }
    Reading {
        term: t,
        value: Some((c / t.factor()).sqrt()),
        tau_range_s: Some((region[0].tau_s, region[region.len() - 1].tau_s)),
        resolved: true,
        note: None,
    }
}

/// Why a term is not resolved; `bound` when a value is still given (an upper bound).
fn reason(pts: &[CurvePoint], fit_c: &[f64; 5], t: Term, at: f64, bound: bool) -> String {
    let d = dominant(fit_c, at);
    let first = pts.first().map_or(at, |p| p.tau_s);
    let last = pts.last().map_or(at, |p| p.tau_s);
    let why = if d != t {
        format!("masked by {}", d.name())
    } else if t.power() > 0 && at >= last {
        "the record is too short".into()
    } else if t.power() < 0 && at <= first {
        "the sampling is too slow".into()
    } else {
        "the curve does not follow the term's slope over enough taus".into()
    };
    let tail = if bound { " (value is an upper bound)" } else { "" };
    format!("not resolved: {why}{tail}")
}

/// Least-squares slope of log dev against log tau.
fn log_slope(pts: &[&CurvePoint]) -> Option<f64> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (sx, sy) = pts
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.tau_s.ln(), a.1 + p.dev.ln()));
    let (mx, my) = (sx / n, sy / n);
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for p in pts {
        let dx = p.tau_s.ln() - mx;
        sxx += dx * dx;
        sxy += dx * (p.dev.ln() - my);
    }
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Non-negative weighted least squares of `sigma^2 = sum c_p tau^p` in relative
/// residuals `sum edf_i (model_i / sigma_i^2 - 1)^2`: every subset of terms is solved and
/// the best one with all coefficients non-negative kept (5 terms: 31 small solves).
fn fit(pts: &[CurvePoint]) -> [f64; 5] {
    let mut best = ([0.0; 5], f64::INFINITY);
    if pts.len() < 3 {
        return best.0;
    }
    for mask in 1u32..32 {
        let cols: Vec<usize> = (0..5).filter(|j| mask & (1 << j) != 0).collect();
        if cols.len() > pts.len() {
            continue;
        }
        let a = nalgebra::DMatrix::from_fn(pts.len(), cols.len(), |i, k| {
            let p = &pts[i];
            p.edf.sqrt() * p.tau_s.powi(cols[k] as i32 - 2) / (p.dev * p.dev)
        });
        let b = nalgebra::DVector::from_fn(pts.len(), |i, _| pts[i].edf.sqrt());
        // Column scaling: tau^-2 and tau^2 differ by many decades.
        let norms: Vec<f64> = (0..cols.len()).map(|k| a.column(k).norm()).collect();
        if norms.iter().any(|n| !(*n > 0.0 && n.is_finite())) {
            continue;
        }
        let mut a_s = a.clone();
        for (k, n) in norms.iter().enumerate() {
            a_s.column_mut(k).scale_mut(1.0 / n);
        }
        let Ok(x) = a_s.clone().svd(true, true).solve(&b, 1e-12) else {
            continue;
        };
        let c: Vec<f64> = x.iter().zip(&norms).map(|(v, n)| v / n).collect();
        if c.iter().any(|v| *v < 0.0 || !v.is_finite()) {
            continue;
        }
        let r = (&a_s * &x - &b).norm_squared();
        if r < best.1 {
            let mut full = [0.0; 5];
            for (k, &j) in cols.iter().enumerate() {
                full[j] = c[k];
            }
            best = (full, r);
        }
    }
    best.0
}

fn fit_reading(pts: &[CurvePoint], fit_c: &[f64; 5], t: Term, c: f64) -> Reading {
    let total = |tau: f64| model_var(fit_c, tau);
    let share = |q: &CurvePoint| var_term(c, t, q.tau_s) / total(q.tau_s);
    let range = if c > 0.0 { range_where(pts, share) } else { None };
    let resolved = range.is_some();
    let note = (!resolved).then(|| {
        // Where the term comes closest to mattering.
        let at = pts
            .iter()
            .map(|q| (q.tau_s, if c > 0.0 { share(q) } else { 0.0 }))
            .fold((0.0, -1.0), |a, b| if b.1 > a.1 { b } else { a });
        let at = if c > 0.0 {
            at.0
        } else if t.power() > 0 {
            pts.last().map_or(0.0, |p| p.tau_s)
        } else {
            pts.first().map_or(0.0, |p| p.tau_s)
        };
        reason(pts, fit_c, t, at, c > 0.0)
    });
    Reading {
        term: t,
        value: (c > 0.0).then(|| (c / t.factor()).sqrt()),
        tau_range_s: range,
        resolved,
        note,
    }
}

/// The model curve of given coefficients, for plotting and tests: sigma(tau).
pub fn model_dev(values: &[(Term, f64)], tau_s: f64) -> f64 {
    values
        .iter()
        .map(|&(t, v)| t.factor() * v * v * tau_s.powi(t.power()))
        .sum::<f64>()
        .sqrt()
}
