//! The deviation sums on phase data (NIST SP 1065 section 5.2; `../shared/data/allan/README.md`).
//!
//! Every estimator works on phase points `x[0..n]` spaced `tau0` apart, at an averaging
//! factor `m` (tau = m tau0). The sums are exact (no FFT shortcut): the overlapping ones
//! run over contiguous slices with several accumulators so the compiler vectorises them.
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
                    let d = x[i + 2 * m] - 2.0 * x[i + m] + x[i];
                    s += d * d;
                    n += 1;
                }
            }
            (s, n)
        }
    }
}

/// The overlapping second-difference sum on a gap-free record, four lanes wide.
fn overlapping_d2(x: &[f64], m: usize) -> f64 {
    let len = x.len() - 2 * m;
    let (a, b, c) = (&x[..len], &x[m..m + len], &x[2 * m..2 * m + len]);
    let mut acc = [0.0f64; 4];
    let (ac, bc, cc) = (a.chunks_exact(4), b.chunks_exact(4), c.chunks_exact(4));
    let (ar, br, cr) = (ac.remainder(), bc.remainder(), cc.remainder());
    for ((a4, b4), c4) in ac.zip(bc).zip(cc) {
        for k in 0..4 {
            let d = c4[k] - 2.0 * b4[k] + a4[k];
            acc[k] += d * d;
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for ((a, b), c) in ar.iter().zip(br).zip(cr) {
        let d = c - 2.0 * b + a;
        s += d * d;
    }
    s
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
/// sum slides by one term a step and is recomputed exactly every 1024 steps so rounding
/// cannot accumulate along a long record.
fn modified_sums(x: &[f64], gaps: Option<&Gaps>, m: usize) -> (f64, usize) {
    let d2 = |i: usize| x[i + 2 * m] - 2.0 * x[i + m] + x[i];
    let fresh = |j: usize| (j..j + m).map(d2).sum::<f64>();
    let terms = x.len() + 1 - 3 * m;
    let (mut s, mut n) = (0.0, 0usize);
    let mut inner = fresh(0);
    for j in 0..terms {
        if j > 0 {
            inner = if j % 1024 == 0 {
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
