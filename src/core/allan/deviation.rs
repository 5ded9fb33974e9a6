//! The deviation sums on phase data (NIST SP 1065 section 5.2; `tests/data/allan/README.md`).
//!
//! Every estimator works on phase points `x[0..n]` spaced `tau0` apart, at an averaging
//! factor `m` (tau = m tau0). The sums are exact (the FFT route for many OADEV factors at
//! once is `super::fast`): the overlapping ones run over contiguous slices with several accumulators so the compiler vectorises them.
//! Where the record has gaps ([`Gaps`]) a term whose span touches a gap is left out and
//! the divisor counts only the terms kept (the gap-aware estimator of `--gaps fill`).

use super::Kind;

/// Bad intervals of a phase record: `prefix[k]` counts the bad intervals among the first
/// `k` (interval `j` joins phase points `j` and `j + 1`; for rate input it is rate sample
/// `j`). A term spanning phase points `a..=b` is clean when `prefix[b] == prefix[a]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Gaps {
    prefix: Vec<u32>,
}

impl Gaps {
    /// From a flag per interval (`bad.len()` = phase points - 1). None when nothing is bad.
    pub fn from_bad_intervals(bad: impl IntoIterator<Item = bool>) -> Option<Gaps> {
        let mut prefix = vec![0u32];
        let mut count = 0u32;
        for b in bad {
            count += u32::from(b);
            prefix.push(count);
        }
        (count > 0).then_some(Gaps { prefix })
    }

    /// From a flag per phase point: a bad point spoils both intervals that touch it.
    pub fn from_bad_points(bad: &[bool]) -> Option<Gaps> {
        let n = bad.len();
        Gaps::from_bad_intervals((0..n.saturating_sub(1)).map(|j| bad[j] || bad[j + 1]))
    }

    /// Number of bad intervals.
    pub fn count(&self) -> u32 {
        self.prefix.last().copied().unwrap_or(0)
    }

    #[inline]
    fn clean(&self, a: usize, b: usize) -> bool {
        self.prefix[b] == self.prefix[a]
    }
}

/// A variance estimate: the sum of squared terms already normalised, and how many terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The deviation (square root of the variance), in the unit of `x / tau0`.
    pub dev: f64,
    /// Number of terms in the sum.
    pub n: usize,
}

/// The largest averaging factor `kind` can be computed at on `n` phase points.
pub fn max_factor(kind: Kind, n: usize) -> usize {
    match kind {
        Kind::Adev | Kind::Oadev | Kind::Totdev => n.saturating_sub(1) / 2,
        Kind::Hdev | Kind::Ohdev => n.saturating_sub(1) / 3,
        Kind::Mdev | Kind::Tdev => n / 3,
    }
}

/// The deviation of `kind` at averaging factor `m` on phase `x`, or None where `m` is out
/// of range, or every term touches a gap.
///
/// # Units
/// `x` in any unit u of phase (e.g. deg for a gyro in deg/s, s for clocks), `tau0_s` in s;
/// the deviation is in u/s (TDEV in u).
pub fn deviation(kind: Kind, x: &[f64], gaps: Option<&Gaps>, m: usize, tau0_s: f64) -> Option<Estimate> {
    if m == 0 || m > max_factor(kind, x.len()) {
        return None;
    }
    let tau = m as f64 * tau0_s;
    let (sum, n, divisor) = match kind {
        Kind::Adev => {
            let (s, n) = second_differences(x, gaps, m, m);
            (s, n, 2.0)
        }
        Kind::Oadev => {
            let (s, n) = second_differences(x, gaps, m, 1);
            (s, n, 2.0)
        }
        Kind::Hdev => {
            let (s, n) = third_differences(x, gaps, m, m);
            (s, n, 6.0)
        }
        Kind::Ohdev => {
            let (s, n) = third_differences(x, gaps, m, 1);
            (s, n, 6.0)
        }
        Kind::Mdev | Kind::Tdev => {
            let (s, n) = modified_sums(x, gaps, m);
            (s, n, 2.0 * (m * m) as f64)
        }
        Kind::Totdev => {
            if gaps.is_some() {
                return None;
            }
            let s = total_sum(x, m);
            (s, x.len() - 2, 2.0)
        }
    };
    if n == 0 {
        return None;
    }
    let var = sum / (divisor * n as f64 * tau * tau);
    let dev = var.sqrt();
    // TDEV = tau / sqrt(3) MDEV (SP 1065 eq. 17).
    let dev = if kind == Kind::Tdev {
        dev * tau / 3f64.sqrt()
    } else {
        dev
    };
    Some(Estimate { dev, n })
}

/// Sum of squared second differences `x[i+2m] - 2 x[i+m] + x[i]` for i = 0, stride, ...
fn second_differences(x: &[f64], gaps: Option<&Gaps>, m: usize, stride: usize) -> (f64, usize) {
    let len = x.len() - 2 * m;
    match gaps {
        None if stride == 1 => (overlapping_d2(x, m), len),
        _ => {
            let (mut s, mut n) = (0.0, 0usize);
            for i in (0..len).step_by(stride) {
                if gaps.map_or(true, |g| g.clean(i, i + 2 * m)) {
                    let d = (x[i + 2 * m] + x[i]) - 2.0 * x[i + m];
                    s += d * d;
                    n += 1;
                }
            }
            (s, n)
        }
    }
}

/// The overlapping second-difference sum on a gap-free record.
fn overlapping_d2(x: &[f64], m: usize) -> f64 {
    d2_range(x, m, 0, x.len() - 2 * m)
}

/// `sum_{i=lo}^{hi-1} (x[i+2m] - 2 x[i+m] + x[i])^2`. On x86-64 with AVX2 and FMA (checked
/// at run time) the same loop is compiled for them: 4-wide vectors, fused multiply-adds.
fn d2_range(x: &[f64], m: usize, lo: usize, hi: usize) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports AVX2 and FMA, checked on the line above.
            return unsafe { d2_range_avx2_fma(x, m, lo, hi) };
        }
    }
    d2_body::<false>(x, m, lo, hi)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn d2_range_avx2_fma(x: &[f64], m: usize, lo: usize, hi: usize) -> f64 {
    d2_body::<true>(x, m, lo, hi)
}

/// The loop itself, 16 lanes of accumulators so the compiler keeps several vector sums in
/// flight; `FMA` fuses the multiply-adds (only where the CPU has them: `mul_add`
/// without hardware FMA is a slow library call).
#[inline(always)]
fn d2_body<const FMA: bool>(x: &[f64], m: usize, lo: usize, hi: usize) -> f64 {
    const W: usize = 16;
    let (a, b, c) = (&x[lo..hi], &x[lo + m..hi + m], &x[lo + 2 * m..hi + 2 * m]);
    let mut acc = [0.0f64; W];
    let (ac, bc, cc) = (a.chunks_exact(W), b.chunks_exact(W), c.chunks_exact(W));
    let (ar, br, cr) = (ac.remainder(), bc.remainder(), cc.remainder());
    for ((aw, bw), cw) in ac.zip(bc).zip(cc) {
        for k in 0..W {
            let d = (cw[k] + aw[k]) - 2.0 * bw[k];
            acc[k] = if FMA { d.mul_add(d, acc[k]) } else { acc[k] + d * d };
        }
    }
    let mut s = acc.iter().sum::<f64>();
    for ((a, b), c) in ar.iter().zip(br).zip(cr) {
        let d = (c + a) - 2.0 * b;
        s += d * d;
    }
    s
}

/// Overlapping Allan deviations at many factors of a gap-free record: the record is
/// walked in blocks of 4096 points and each block serves a group of 8 neighbouring
/// factors while it sits in cache; groups run in parallel. The sums are the exact sums of
/// [`deviation`] (added up block by block), except for a list of many factors where
/// [`super::fast`] is cheaper: its factors above 256 agree to 1e-10 relative.
///
/// # Units
/// As [`deviation`].
pub fn oadev_many(x: &[f64], ms: &[usize], tau0_s: f64) -> Vec<Option<Estimate>> {
    let max = max_factor(Kind::Oadev, x.len());
    // Many factors (`--taus all`): the O(N log^2 N) route of `fast`, which hands the small
    // factors and any it cannot do to 1e-10 back to the blocked sums.
    let sums = if super::fast::worthwhile(x.len(), ms) {
        super::fast::overlapping_d2_sums(x, ms, |list| blocked_sums(x, list))
    } else {
        blocked_sums(x, ms)
    };
    ms.iter()
        .zip(sums)
        .map(|(&m, s)| {
            (m >= 1 && m <= max).then(|| {
                let n = x.len() - 2 * m;
                let tau = m as f64 * tau0_s;
                Estimate {
                    dev: (s / (2.0 * n as f64 * tau * tau)).sqrt(),
                    n,
                }
            })
        })
        .collect()
}

/// The overlapping second-difference sums of [`oadev_many`] (0 where m is out of range).
fn blocked_sums(x: &[f64], ms: &[usize]) -> Vec<f64> {
    use rayon::prelude::*;
    const BLOCK: usize = 4096;
    let max = max_factor(Kind::Oadev, x.len());
    ms.par_chunks(8)
        .flat_map_iter(|group| {
            let mut sums = vec![0.0f64; group.len()];
            let longest = group
                .iter()
                .filter(|&&m| m >= 1 && m <= max)
                .map(|&m| x.len() - 2 * m)
                .max()
                .unwrap_or(0);
            for lo in (0..longest).step_by(BLOCK) {
                for (s, &m) in sums.iter_mut().zip(group) {
                    if m >= 1 && m <= max {
                        let hi = (lo + BLOCK).min(x.len() - 2 * m);
                        if lo < hi {
                            *s += d2_range(x, m, lo, hi);
                        }
                    }
                }
            }
            sums
        })
        .collect()
}

/// Sum of squared third differences `x[i+3m] - 3 x[i+2m] + 3 x[i+m] - x[i]` (Hadamard).
fn third_differences(x: &[f64], gaps: Option<&Gaps>, m: usize, stride: usize) -> (f64, usize) {
    let len = x.len() - 3 * m;
    let (mut s, mut n) = (0.0, 0usize);
    if gaps.is_none() && stride == 1 {
        let (a, b, c, d) = (
            &x[..len],
            &x[m..m + len],
            &x[2 * m..2 * m + len],
            &x[3 * m..3 * m + len],
        );
        let mut acc = [0.0f64; 4];
        let mut i = 0;
        while i + 4 <= len {
            for k in 0..4 {
                let t = d[i + k] - 3.0 * c[i + k] + 3.0 * b[i + k] - a[i + k];
                acc[k] += t * t;
            }
            i += 4;
        }
        for j in i..len {
            let t = d[j] - 3.0 * c[j] + 3.0 * b[j] - a[j];
            s += t * t;
        }
        return (s + (acc[0] + acc[1]) + (acc[2] + acc[3]), len);
    }
    for i in (0..len).step_by(stride) {
        if gaps.map_or(true, |g| g.clean(i, i + 3 * m)) {
            let t = x[i + 3 * m] - 3.0 * x[i + 2 * m] + 3.0 * x[i + m] - x[i];
            s += t * t;
            n += 1;
        }
    }
    (s, n)
}

/// Sum over j of `(sum_{i=j}^{j+m-1} d2(i))^2` (modified Allan, SP 1065 eq. 14). The inner
/// sum slides by one term a step and is recomputed exactly every `max(1024, m)` steps so
/// rounding cannot accumulate along a long record (a recomputation costs m terms, so at most
/// one more term a step: `O(N)` per factor at every m).
fn modified_sums(x: &[f64], gaps: Option<&Gaps>, m: usize) -> (f64, usize) {
    let d2 = |i: usize| x[i + 2 * m] - 2.0 * x[i + m] + x[i];
    let fresh = |j: usize| (j..j + m).map(d2).sum::<f64>();
    let terms = x.len() + 1 - 3 * m;
    let every = m.max(1024);
    let (mut s, mut n) = (0.0, 0usize);
    let mut inner = fresh(0);
    for j in 0..terms {
        if j > 0 {
            inner = if j % every == 0 {
                fresh(j)
            } else {
                inner + d2(j + m - 1) - d2(j - 1)
            };
        }
        // Term j spans phase points j ..= j + 3m - 1.
        if gaps.map_or(true, |g| g.clean(j, j + 3 * m - 1)) {
            s += inner * inner;
            n += 1;
        }
    }
    (s, n)
}

/// The total-variance sum (SP 1065 eq. 25): the record extended by reflection at both
/// ends, `x*[-j] = 2 x[0] - x[j]` and `x*[n-1+j] = 2 x[n-1] - x[n-1-j]`, summed over the
/// interior points 1 ..= n-2.
fn total_sum(x: &[f64], m: usize) -> f64 {
    let n = x.len();
    let last = n - 1;
    let ext = |j: isize| -> f64 {
        if j < 0 {
            2.0 * x[0] - x[(-j) as usize]
        } else if j as usize > last {
            2.0 * x[last] - x[2 * last - j as usize]
        } else {
            x[j as usize]
        }
    };
    let m = m as isize;
    (1..last as isize)
        .map(|i| {
            let d = ext(i - m) - 2.0 * x[i as usize] + ext(i + m);
            d * d
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The blocked, vectorised route must give the plain sum (the bound for any
    /// faster route is 1e-8 relative; summation order alone stays near 1e-13).
    #[test]
    fn blocked_oadev_equals_the_plain_sum() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mut x = vec![0.0f64];
        for _ in 0..20_000 {
            let last = *x.last().unwrap_or(&0.0);
            x.push(last + rng.gen_range(-1.0..1.0) + 0.3);
        }
        let ms: Vec<usize> = (1..=max_factor(Kind::Oadev, x.len()))
            .step_by(37)
            .chain([4095, 4096, 4097])
            .collect();
        let fast = oadev_many(&x, &ms, 0.5);
        for (&m, f) in ms.iter().zip(fast) {
            let n = x.len() - 2 * m;
            let plain: f64 = (0..n).map(|i| (x[i + 2 * m] - 2.0 * x[i + m] + x[i]).powi(2)).sum();
            let tau = m as f64 * 0.5;
            let want = (plain / (2.0 * n as f64 * tau * tau)).sqrt();
            let f = f.unwrap();
            assert_eq!(f.n, n);
            assert!((f.dev - want).abs() <= 1e-12 * want, "m={m}: {} vs {want}", f.dev);
        }
        assert!(oadev_many(&x, &[0, x.len()], 1.0).iter().all(Option::is_none));
    }

    #[test]
    fn a_gap_leaves_out_exactly_the_terms_that_touch_it() {
        let x: Vec<f64> = (0..50).map(|k| f64::from(k * k % 7)).collect();
        // Interval 20 (points 20-21) bad: an m = 3 overlapping term i spans i ..= i + 6.
        let gaps = Gaps::from_bad_intervals((0..49).map(|j| j == 20)).unwrap();
        let got = deviation(Kind::Oadev, &x, Some(&gaps), 3, 1.0).unwrap();
        let kept: Vec<usize> = (0..44).filter(|&i| !(i <= 20 && 20 < i + 6)).collect();
        assert_eq!(got.n, kept.len());
        let s: f64 = kept.iter().map(|&i| (x[i + 6] - 2.0 * x[i + 3] + x[i]).powi(2)).sum();
        assert!((got.dev - (s / (2.0 * kept.len() as f64 * 9.0)).sqrt()).abs() < 1e-12);
    }
}
