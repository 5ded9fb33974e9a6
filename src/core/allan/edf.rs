//! Confidence intervals: the power-law noise type at each tau (lag-1 autocorrelation,
//! Riley & Greenhall 2004), the equivalent degrees of freedom (Greenhall & Riley 2004,
//! "Uncertainty of stability variances based on finite differences", eqs. 7-13 and
//! tables 1-3; total deviation: NIST SP 1065 table 7), and chi-square bounds
//! (SP 1065 eq. 45).
//!
//! Noise exponents are alpha of `S_y(f) ~ f^alpha` for the rate (frequency) input:
//! +2 white PM, +1 flicker PM, 0 white FM (a gyro's angle random walk), -1 flicker FM
//! (bias instability), -2 random-walk FM (rate random walk).

/// Greenhall's `sw` (eq. 7): the generalised autocovariance of the noise `alpha`.
fn sw(t: f64, alpha: i32) -> f64 {
    let tl = |p: i32| if t == 0.0 { 0.0 } else { t.powi(p) * t.abs().ln() };
    match alpha {
        2 => -t.abs(),
        1 => tl(2),
        0 => t.abs().powi(3),
        -1 => tl(4),
        -2 => t.abs().powi(5),
        -3 => tl(6),
        _ => t.abs().powi(7),
    }
}

/// Eq. (8): the filter of an average over `1/f` (f = infinity: no averaging).
fn sx(t: f64, f: f64, alpha: i32) -> f64 {
    if f.is_infinite() {
        return sw(t, alpha + 2);
    }
    f * f * (2.0 * sw(t, alpha) - sw(t - 1.0 / f, alpha) - sw(t + 1.0 / f, alpha))
}

/// Eq. (9): the d-th difference; binomial weights of `(1 - B)^(2d)` centred on t.
fn sz(t: f64, f: f64, alpha: i32, d: u32) -> f64 {
    let w: &[f64] = match d {
        1 => &[2.0, -1.0],
        2 => &[6.0, -4.0, 1.0],
        _ => &[20.0, -15.0, 6.0, -1.0],
    };
    let mut s = w[0] * sx(t, f, alpha);
    for (k, wk) in w.iter().enumerate().skip(1) {
        let k = k as f64;
        s += wk * (sx(t - k, f, alpha) + sx(t + k, f, alpha));
    }
    s
}

/// Eq. (10): the basic sum.
///
/// White PM unaveraged over the stride (alpha = 2, `f = s`, the overlapping unmodified case
/// at large m, where j reaches (d + 1) m): `sx(t)` is a tent of half-width `1/f`, so
/// `sz(k/s)` vanishes unless k is a multiple of s, and only those terms are added (at most
/// d + 1 of them instead of j).
fn basic_sum(j: f64, m: f64, s: f64, f: f64, alpha: i32, d: u32) -> f64 {
    let mut sum = sz(0.0, f, alpha, d).powi(2) + (1.0 - j / m) * sz(j / s, f, alpha, d).powi(2);
    if alpha == 2 && s == f && s > 1.0 && s.fract() == 0.0 {
        let mut k = s;
        while k < j {
            sum += 2.0 * (1.0 - k / m) * sz(k / s, f, alpha, d).powi(2);
            k += s;
        }
        return sum;
    }
    let mut k = 1.0;
    while k < j {
        sum += 2.0 * (1.0 - k / m) * sz(k / s, f, alpha, d).powi(2);
        k += 1.0;
    }
    sum
}

/// Table 1 (modified variances), `(a0, a1)` by alpha (+2 .. -4) and d (1 .. 3).
fn table1(alpha: i32, d: u32) -> (f64, f64) {
    const T: [[(f64, f64); 3]; 7] = [
        [(2.0 / 3.0, 1.0 / 3.0), (7.0 / 9.0, 0.5), (22.0 / 25.0, 2.0 / 3.0)],
        [(0.840, 0.345), (0.997, 0.616), (1.141, 0.843)],
        [(1.079, 0.368), (1.033, 0.607), (1.184, 0.848)],
        [(f64::NAN, f64::NAN), (1.048, 0.534), (1.180, 0.816)],
        [(f64::NAN, f64::NAN), (1.302, 0.535), (1.175, 0.777)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.194, 0.703)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.489, 0.702)],
    ];
    T[(2 - alpha) as usize][d as usize - 1]
}

/// Table 2 (unmodified variances), as table 1.
fn table2(alpha: i32, d: u32) -> (f64, f64) {
    const T: [[(f64, f64); 3]; 7] = [
        [(1.5, 0.5), (35.0 / 18.0, 1.0), (231.0 / 100.0, 1.5)],
        [(78.6, 25.2), (790.0, 410.0), (9950.0, 6520.0)],
        [(2.0 / 3.0, 1.0 / 6.0), (2.0 / 3.0, 1.0 / 3.0), (7.0 / 9.0, 0.5)],
        [(f64::NAN, f64::NAN), (0.852, 0.375), (0.997, 0.617)],
        [(f64::NAN, f64::NAN), (1.079, 0.368), (1.033, 0.607)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.053, 0.553)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.302, 0.535)],
    ];
    T[(2 - alpha) as usize][d as usize - 1]
}

/// Table 3 (flicker PM, unmodified): `(b0, b1)` by d.
fn table3(d: u32) -> (f64, f64) {
    [(6.0, 4.0), (15.23, 12.0), (47.8, 40.0)][d as usize - 1]
}

/// The smallest alpha Greenhall's method admits for a d-th difference (`alpha + 2d > 1`).
pub fn min_alpha(d: u32) -> i32 {
    2 - 2 * d as i32
}

/// Equivalent degrees of freedom by Greenhall's algorithm.
///
/// `alpha` noise exponent (clamped to `[2 - 2d, 2]`), `d` 2 for Allan, 3 for Hadamard,
/// `m` averaging factor, `n` number of phase points, `overlapping` (stride tau0 instead
/// of tau), `modified` (MVAR/TVAR).
pub fn edf_greenhall(alpha: i32, d: u32, m: usize, n: usize, overlapping: bool, modified: bool) -> f64 {
    let alpha = alpha.clamp(min_alpha(d), 2);
    let mf = m as f64;
    let df = f64::from(d);
    let f = if modified { 1.0 } else { mf };
    let s = if overlapping { mf } else { 1.0 };
    let l = mf / f + mf * df;
    let big_m = 1.0 + (s * (n as f64 - l) / mf).floor();
    if big_m < 1.0 {
        return f64::NAN;
    }
    let j = big_m.min((df + 1.0) * s);
    const J_MAX: f64 = 100.0;
    let r = big_m / s;
    let direct =
        |f_eff: f64| 1.0 / (basic_sum(j, big_m, s, f_eff, alpha, d) / (sz(0.0, f_eff, alpha, d).powi(2) * big_m));
    let inv_from = |a0: f64, a1: f64| 1.0 / ((a0 - a1 / r) / r);
    if modified {
        if j <= J_MAX {
            direct(1.0)
        } else if r > df + 1.0 {
            let (a0, a1) = table1(alpha, d);
            inv_from(a0, a1)
        } else {
            let mp = J_MAX / r;
            1.0 / (basic_sum(J_MAX, J_MAX, mp, 1.0, alpha, d) / (sz(0.0, 1.0, alpha, d).powi(2) * J_MAX))
        }
    } else if alpha <= 0 {
        if j <= J_MAX {
            direct(if mf * (df + 1.0) <= J_MAX { mf } else { f64::INFINITY })
        } else if r > df + 1.0 {
            let (a0, a1) = table2(alpha, d);
            inv_from(a0, a1)
        } else {
            let mp = J_MAX / r;
            let inf = f64::INFINITY;
            1.0 / (basic_sum(J_MAX, J_MAX, mp, inf, alpha, d) / (sz(0.0, inf, alpha, d).powi(2) * J_MAX))
        }
    } else if alpha == 1 {
        let (b0, b1) = table3(d);
        let scale = (b0 + b1 * mf.ln()).powi(2);
        if j <= J_MAX {
            direct(mf)
        } else if r > df + 1.0 {
            let (a0, a1) = table2(alpha, d);
            1.0 / ((a0 - a1 / r) / (scale * r))
        } else {
            let mp = J_MAX / r;
            1.0 / (basic_sum(J_MAX, J_MAX, mp, mp, 1, d) / (scale * J_MAX))
        }
    } else {
        // White PM, unmodified (case 4): closed form once r exceeds d, else the exact sum.
        let k = r.ceil();
        if k <= df {
            direct(mf)
        } else {
            let a0 = binomial(4 * d, 2 * d) / binomial(2 * d, d).powi(2);
            let a1 = df / 2.0;
            1.0 / ((a0 - a1 / r) / big_m)
        }
    }
}

fn binomial(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * f64::from(n - i) / f64::from(i + 1))
}

/// EDF of the total deviation (SP 1065 table 7: `b N/m - c` for white, flicker and
/// random-walk FM); other noises fall back to the overlapping Allan EDF, which the total
/// estimator never has fewer of.
pub fn edf_totdev(alpha: i32, m: usize, n: usize) -> f64 {
    let (b, c) = match alpha {
        0 => (1.50, 0.0),
        -1 => (1.17, 0.22),
        -2 => (0.93, 0.36),
        _ => return edf_greenhall(alpha, 2, m, n, true, false),
    };
    b * n as f64 / m as f64 - c
}

/// Bounds of the deviation at confidence `level` (two-sided, e.g. 0.683) from `edf`
/// degrees of freedom: `dev sqrt(edf / chi2_{1-p}(edf)) .. dev sqrt(edf / chi2_p(edf))`,
/// p = (1 - level)/2 (SP 1065 eq. 45).
///
/// `chi_square` chooses how the quantiles are computed: exactly, or as Stable32 does.
pub fn confidence_interval(dev: f64, edf: f64, level: f64, chi_square: ChiSquare) -> Option<(f64, f64)> {
    if !(edf > 0.0 && edf.is_finite() && level > 0.0 && level < 1.0) {
        return None;
    }
    let p = (1.0 - level) / 2.0;
    let q = |prob: f64| match chi_square {
        ChiSquare::Exact => chi2_quantile(prob, edf),
        ChiSquare::Stable32 => chi2_quantile_stable32(prob, edf),
    };
    let lo = q(1.0 - p)?;
    let hi = q(p)?;
    Some((dev * (edf / lo).sqrt(), dev * (edf / hi).sqrt()))
}

/// How chi-square quantiles are computed for the confidence intervals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChiSquare {
    /// The exact quantile (inverse of the regularised incomplete gamma function).
    #[default]
    Exact,
    /// Stable32's convention, to reproduce its printed limits: exact (iteratively) up to
    /// 100 degrees of freedom, and above that the large-EDF approximation of Abramowitz
    /// & Stegun 26.4.17 with the normal quantile of 26.2.22, whose coefficient a1 Stable32
    /// carries as 0.27601 (A&S print 0.27061; A. Wallin, "Fun with chi-squared", 2020,
    /// read from the Stable32 source). The difference from the exact quantile is up to
    /// 1e-3 of chi2/EDF near 100 degrees of freedom.
    Stable32,
}

/// The chi-square quantile as Stable32 computes it (see [`ChiSquare::Stable32`]).
pub fn chi2_quantile_stable32(p: f64, edf: f64) -> Option<f64> {
    if edf <= 100.0 {
        return chi2_quantile(p, edf);
    }
    if !(p > 0.0 && p < 1.0 && edf.is_finite()) {
        return None;
    }
    // A&S 26.2.22: x with upper-tail probability q in (0, 0.5], error below 3e-3;
    // a1 as Stable32 has it.
    let upper_tail_quantile = |q: f64| {
        let t = (-2.0 * q.ln()).sqrt();
        t - (2.30753 + 0.27601 * t) / (1.0 + 0.99229 * t + 0.04481 * t * t)
    };
    // The quantile of the lower-tail probability p is the upper-tail quantile of 1 - p.
    let upper = 1.0 - p;
    let x = if upper <= 0.5 {
        upper_tail_quantile(upper)
    } else {
        -upper_tail_quantile(1.0 - upper)
    };
    // A&S 26.4.17 (Wilson-Hilferty).
    let h = 2.0 / (9.0 * edf);
    Some(edf * (1.0 - h + x * h.sqrt()).powi(3))
}

/// ln Gamma(x) for x > 0 (Lanczos, g = 7, 9 terms; relative error below 1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Gamma(x) Gamma(1 - x) = pi / sin(pi x).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularized lower incomplete gamma function P(a, x): the series below a + 1, the
/// continued fraction (modified Lentz) above.
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let lnpre = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..100_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (sum.ln() + lnpre).exp().min(1.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..100_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (1.0 - (lnpre.exp() * h)).max(0.0)
    }
}

/// The chi-square quantile: x with `P(edf/2, x/2) = p`, by bisection on a bracket
/// refined with Newton steps from the Wilson-Hilferty start. None for p outside (0, 1).
pub fn chi2_quantile(p: f64, edf: f64) -> Option<f64> {
    if !(p > 0.0 && p < 1.0 && edf > 0.0 && edf.is_finite()) {
        return None;
    }
    let a = edf / 2.0;
    let cdf = |x: f64| gamma_p(a, x / 2.0);
    // Wilson-Hilferty: chi2 ~ k (1 - 2/(9k) + z sqrt(2/(9k)))^3.
    let z = normal_quantile(p);
    let h = 2.0 / (9.0 * edf);
    let mut x = (edf * (1.0 - h + z * h.sqrt()).powi(3)).max(1e-12);
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    for _ in 0..200 {
        let f = cdf(x) - p;
        if f.abs() < 1e-15 {
            return Some(x);
        }
        if f < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        // Density of chi2: x^(a-1) e^(-x/2) / (2^a Gamma(a)).
        let ln_pdf = (a - 1.0) * x.ln() - x / 2.0 - a * 2f64.ln() - ln_gamma(a);
        let step = f / ln_pdf.exp();
        let mut next = x - step;
        if !(next > lo && next < hi && next.is_finite()) {
            next = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                2.0 * x.max(lo) + 1.0
            };
        }
        if (next - x).abs() <= 1e-14 * x {
            return Some(next);
        }
        x = next;
    }
    Some(x)
}

/// The standard normal quantile (Acklam's rational approximation, relative error 1e-9;
/// only a starting point here).
fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -39.696_830_286_653_76,
        220.946_098_424_520_5,
        -275.928_510_446_968_7,
        138.357_751_867_269,
        -30.664_798_066_147_16,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -54.476_098_798_224_06,
        161.585_836_858_040_9,
        -155.698_979_859_886_6,
        66.801_311_887_719_72,
        -13.280_681_552_885_72,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -0.322_396_458_041_136_5,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        0.322_467_129_070_039_8,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The dominant power-law noise at averaging factor `m` by the lag-1 autocorrelation of
/// the phase decimated by m with its quadratic trend removed, differenced until
/// `rho = r1/(1 + r1) < 0.25` or `dmax` times (Riley & Greenhall 2004):
/// `alpha = 2 - round(2 rho) - 2 d`. None when fewer than 30 decimated points remain.
/// At most the first 2^17 decimated points are used: r1 is then known to about 0.003,
/// far inside the 0.25-wide steps of the rule, and a 10^7-sample record stays quick.
pub fn noise_alpha(x: &[f64], m: usize, dmax: u32) -> Option<i32> {
    const MAX_POINTS: usize = 1 << 17;
    let n = (x.len().checked_sub(1)? / m.max(1) + 1).min(MAX_POINTS);
    if m == 0 || n < 30 {
        return None;
    }
    let trend = quadratic_fit(x, m, n)?;
    let z = |k: usize| x[k * m] - trend(k);
    let mut d = 0u32;
    loop {
        let r1 = lag1_acf(&z, n, d);
        let rho = r1 / (1.0 + r1);
        if rho < 0.25 || d >= dmax {
            return Some(2 - (2.0 * rho).round() as i32 - 2 * d as i32);
        }
        d += 1;
    }
}

/// Lag-1 autocorrelation of the d-th difference of `z(0..n)`, computed on the fly.
fn lag1_acf(z: &dyn Fn(usize) -> f64, n: usize, d: u32) -> f64 {
    let w: &[f64] = match d {
        0 => &[1.0],
        1 => &[-1.0, 1.0],
        2 => &[1.0, -2.0, 1.0],
        _ => &[-1.0, 3.0, -3.0, 1.0],
    };
    let len = n - d as usize;
    let v = |k: usize| w.iter().enumerate().map(|(i, wi)| wi * z(k + i)).sum::<f64>();
    let mean = (0..len).map(v).sum::<f64>() / len as f64;
    let (mut num, mut den) = (0.0, 0.0);
    let mut prev = v(0) - mean;
    den += prev * prev;
    for k in 1..len {
        let cur = v(k) - mean;
        num += prev * cur;
        den += cur * cur;
        prev = cur;
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// Least-squares quadratic through `x[k m]`, k = 0..n, on a time scaled to [-1, 1].
fn quadratic_fit(x: &[f64], m: usize, n: usize) -> Option<impl Fn(usize) -> f64> {
    let half = (n as f64 - 1.0).max(1.0) / 2.0;
    let t = move |k: usize| (k as f64 - half) / half;
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    for k in 0..n {
        let tk = t(k);
        let row = nalgebra::Vector3::new(1.0, tk, tk * tk);
        ata += row * row.transpose();
        atb += row * x[k * m];
    }
    let c = ata.lu().solve(&atb)?;
    Some(move |k: usize| {
        let tk = t(k);
        c[0] + c[1] * tk + c[2] * tk * tk
    })
}

#[cfg(test)]
mod tests {
    /// The white-PM basic sum over the multiples of the stride only equals the sum over every
    /// k (the other terms vanish: `sx` is a tent of half-width 1/f), for Allan and Hadamard.
    #[test]
    fn the_sparse_white_pm_sum_equals_the_full_one() {
        let full = |j: f64, m: f64, s: f64, f: f64, d: u32| {
            let mut sum = sz(0.0, f, 2, d).powi(2) + (1.0 - j / m) * sz(j / s, f, 2, d).powi(2);
            let mut k = 1.0;
            while k < j {
                sum += 2.0 * (1.0 - k / m) * sz(k / s, f, 2, d).powi(2);
                k += 1.0;
            }
            sum
        };
        for d in [2u32, 3] {
            for m in [2usize, 3, 7, 64, 250, 1000] {
                for n in [4 * m, 5 * m + 3, 7 * m] {
                    let mf = m as f64;
                    let big_m = 1.0 + (mf * (n as f64 - mf * f64::from(d)) / mf).floor();
                    let j = big_m.min((f64::from(d) + 1.0) * mf);
                    let (a, b) = (basic_sum(j, big_m, mf, mf, 2, d), full(j, big_m, mf, mf, d));
                    assert!((a - b).abs() <= 1e-9 * b.abs(), "d={d} m={m} n={n}: {a} vs {b}");
                }
            }
        }
    }

    use super::*;

    #[test]
    fn chi_square_quantiles_match_tables() {
        // Abramowitz & Stegun table 26.8 / NIST handbook values.
        for (p, k, want) in [
            (0.95, 1.0, 3.841_459),
            (0.5, 1.0, 0.454_936),
            (0.975, 10.0, 20.483_18),
            (0.025, 10.0, 3.246_973),
            (0.95, 100.0, 124.342_1),
            (0.05, 100.0, 77.929_47),
            (0.99, 2.0, 9.210_340),
        ] {
            let got = chi2_quantile(p, k).unwrap();
            assert!((got - want).abs() / want < 2e-6, "chi2({p}, {k}) = {got}, want {want}");
        }
        // Large EDF: the median approaches k - 2/3.
        let med = chi2_quantile(0.5, 1e6).unwrap();
        assert!((med - (1e6 - 2.0 / 3.0)).abs() < 0.01, "{med}");
    }

    #[test]
    fn stable32_quantiles_are_exact_to_100_and_a_and_s_above() {
        for k in [1.0, 9.55, 43.35, 100.0] {
            for p in [0.1585, 0.8415] {
                assert_eq!(chi2_quantile_stable32(p, k), chi2_quantile(p, k));
            }
        }
        // Above 100: Wilson-Hilferty with A&S 26.2.22's normal quantile, close to exact
        // (Wallin: up to ~1e-3 of chi2/EDF just above 100) but not equal to it.
        for k in [100.5, 166.0, 540.7, 782.0, 1e4] {
            for p in [0.025, 0.1585, 0.8415, 0.975] {
                let (approx, exact) = (chi2_quantile_stable32(p, k).unwrap(), chi2_quantile(p, k).unwrap());
                let rel = (approx - exact).abs() / k;
                assert!(rel < 1.5e-3 && rel > 1e-9, "k={k} p={p}: {approx} vs {exact}");
            }
        }
        // The approximation by hand at k = 782, p = 0.8415: t = sqrt(-2 ln 0.1585),
        // x = t - (2.30753 + 0.27601 t)/(1 + 0.99229 t + 0.04481 t^2),
        // chi2 = k (1 - 2/(9k) + x sqrt(2/(9k)))^3.
        let t = (-2.0 * 0.1585f64.ln()).sqrt();
        let x = t - (2.30753 + 0.27601 * t) / (1.0 + 0.99229 * t + 0.04481 * t * t);
        let h: f64 = 2.0 / (9.0 * 782.0);
        let want = 782.0 * (1.0 - h + x * h.sqrt()).powi(3);
        assert!((chi2_quantile_stable32(0.8415, 782.0).unwrap() - want).abs() < 1e-9);
        assert_eq!(chi2_quantile_stable32(0.0, 782.0), None);
    }

    #[test]
    fn ln_gamma_known_values() {
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
        assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn greenhall_exact_sum_and_table_agree_where_they_meet() {
        // J = 3m reaches J_max = 100 between m = 33 (exact sum) and m = 34 (table 2): the
        // EDF scales as ~1/m there, so m * edf must be continuous across the switch.
        for alpha in [0, -1, -2] {
            let a = 33.0 * edf_greenhall(alpha, 2, 33, 100_000, true, false);
            let b = 34.0 * edf_greenhall(alpha, 2, 34, 100_000, true, false);
            assert!((a - b).abs() / a < 0.05, "alpha {alpha}: {a} vs {b}");
        }
        // White FM, m = 1 overlapping equals non-overlapping (S = 1 = m).
        let o = edf_greenhall(0, 2, 1, 1001, true, false);
        let n = edf_greenhall(0, 2, 1, 1001, false, false);
        assert!((o - n).abs() < 1e-9);
    }
}
