//! Overlapping second-difference sums at many averaging factors at once, in O(N log^2 N)
//! (`--taus all`). The direct sum costs N - 2m per factor, so every factor of a
//! record of N points costs ~N^2/4; here every factor together costs a few FFTs per level
//! of a divide and conquer, and the factors where the expansion below loses accuracy are
//! summed directly after all.
//!
//! Expanding the square of `d(i) = x[i+2m] - 2 x[i+m] + x[i]`, with `L = N - 2m`:
//!
//! ```text
//! S(m) = sum_{i<L} d(i)^2
//!      = P2(2m..N) + P2(0..L) + 4 P2(m..N-m) + 2 R(2m) - 4 [R(m) - H(m)] - 4 [R(m) - T(m)]
//! ```
//!
//! - `P2(a..b) = sum_{a<=i<b} x[i]^2` (compensated prefix sums),
//! - `R(k) = sum_{i=0}^{N-1-k} x[i] x[i+k]`, the autocorrelation (one zero-padded FFT),
//! - `sum_{i<L} x[i+2m] x[i+m] = R(m) - H(m)`, the head `H(m) = sum_{j<m} x[j] x[j+m]`,
//! - `sum_{i<L} x[i+m] x[i] = R(m) - T(m)`, the tail `T(m) = sum_{i=N-2m}^{N-m-1} x[i] x[i+m]`,
//!   which is the head of the reversed record.
//!
//! The heads of every m form a triangle (pairs j < m); `heads` splits it by divide and
//! conquer into rectangles, each one cross-correlation by FFT, hence the log^2.
//!
//! Accuracy: the expansion adds terms of the size of `E = sum x^2` to get `S(m)`, so its
//! rounding error is `~ eps log2(N) E` while the direct sum's is `~ eps S(m)`. Removing
//! the least-squares line from x first leaves every `d(i)` unchanged (a second difference
//! annihilates `a + b i`) and makes E as small as a line can. Where the error bound
//! [`ERROR_BOUND`]` eps log2(nfft) E` still exceeds [`TOLERANCE`]` S(m)` (small m, where
//! `E / S(m) ~ N / m` for a random-walk phase; the last few m, where L is a handful of terms;
//! steep noise), and below [`DIRECT_UP_TO`], the factor is summed directly instead.

use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::sync::{Arc, Mutex, OnceLock};

/// Factors up to this are always summed directly: that costs at most this many passes over
/// the record, and there `E / S(m)` is largest.
pub const DIRECT_UP_TO: usize = 256;

/// The relative accuracy asked of every sum the expansion delivers (against the exact sum);
/// a factor whose error bound is larger is summed directly.
pub const TOLERANCE: f64 = 1e-10;

/// The error bound's constant: `|S_fft(m) - S(m)| <= ERROR_BOUND eps log2(nfft) E`. The
/// measured worst over the noise types and sizes of the tests is 3 (at N = 10; 1.5 from
/// N = 1000 to 10^6, docs/ALLAN.md); 16 leaves a margin of 5.
pub const ERROR_BOUND: f64 = 16.0;

/// Below this span the head triangle is summed by the double loop (cheaper than 3 FFTs).
const LEAF: usize = 128;

/// The FFT route's cost in units of one direct term (one `d(i)^2` of the blocked AVX2
/// kernel, ~0.2 ns on two cores), per `N log2(N)^2`: measured 5-6 at N = 10^5 and 10^6
/// (docs/ALLAN.md). Every factor of a record goes the FFT way from N ~ 5000 on.
const COST_PER_N_LOG2_SQ: f64 = 6.0;

/// Whether the FFT route is expected to be cheaper than the direct sums for factors `ms`
/// on `n` phase points: direct costs `sum (n - 2m)`, the FFT route
/// `COST_PER_N_LOG2_SQ n log2(n)^2` plus the direct sums of the factors up to
/// [`DIRECT_UP_TO`]. Octave and decade lists (at most `log2 n` factors) never qualify:
/// their direct cost is below `n log2 n`.
pub fn worthwhile(n: usize, ms: &[usize]) -> bool {
    let (direct, fft) = costs(n, ms);
    fft < direct
}

/// What the sums at `ms` cost, in direct terms: the cheaper of the direct sums and the FFT
/// route (as [`worthwhile`] chooses).
pub fn cost(n: usize, ms: &[usize]) -> f64 {
    let (direct, fft) = costs(n, ms);
    direct.min(fft)
}

/// The direct cost and the FFT route's (infinite where the route is not taken at all).
fn costs(n: usize, ms: &[usize]) -> (f64, f64) {
    let max = n.saturating_sub(1) / 2;
    let terms = |m: usize| if m >= 1 && m <= max { (n - 2 * m) as f64 } else { 0.0 };
    let direct: f64 = ms.iter().map(|&m| terms(m)).sum();
    if n < 4 * DIRECT_UP_TO || ms.len() <= 64 {
        return (direct, f64::INFINITY);
    }
    let kept: f64 = ms.iter().filter(|&&m| m <= DIRECT_UP_TO).map(|&m| terms(m)).sum();
    let lg = (n as f64).log2();
    (direct, COST_PER_N_LOG2_SQ * n as f64 * lg * lg + kept)
}

/// `S(m) = sum_{i<N-2m} (x[i+2m] - 2 x[i+m] + x[i])^2` at each factor of `ms` (0 where m is
/// outside `1 ..= (N-1)/2`). Factors up to [`DIRECT_UP_TO`], and those whose error bound
/// misses [`TOLERANCE`], are handed to `direct` (which sums the listed factors exactly and
/// returns them in order); the rest come from the expansion in the module's doc.
/// Deterministic: the result does not depend on the number of threads.
///
/// # Units
/// `x` phase in any unit u; sums in u^2.
pub fn overlapping_d2_sums(x: &[f64], ms: &[usize], direct: impl FnOnce(&[usize]) -> Vec<f64>) -> Vec<f64> {
    let n = x.len();
    let max = n.saturating_sub(1) / 2;
    let valid = |m: usize| m >= 1 && m <= max;
    let mut out = vec![0.0; ms.len()];
    // (m, index in ms) of the factors summed directly.
    let mut slow: Vec<(usize, usize)> = Vec::new();
    let top = ms.iter().copied().filter(|&m| valid(m) && m > DIRECT_UP_TO).max();
    if let Some(top) = top {
        let e = expansion(x, top);
        for (k, &m) in ms.iter().enumerate() {
            if !valid(m) || m <= DIRECT_UP_TO {
                continue;
            }
            let s = e.sum(m);
            if s * TOLERANCE > e.bound {
                out[k] = s.max(0.0);
            } else {
                slow.push((m, k));
            }
        }
    }
    for (k, &m) in ms.iter().enumerate() {
        if valid(m) && m <= DIRECT_UP_TO {
            slow.push((m, k));
        }
    }
    if !slow.is_empty() {
        // Ascending, so the direct route's neighbouring factors share its cache blocks.
        slow.sort_unstable();
        let list: Vec<usize> = slow.iter().map(|&(m, _)| m).collect();
        for (&(_, k), s) in slow.iter().zip(direct(&list)) {
            out[k] = s;
        }
    }
    out
}

/// The terms of the expansion for every factor up to `top`, on the detrended record.
struct Expansion {
    /// Compensated prefix sums of x^2: `hi[k] + lo[k] = sum_{i<k} x[i]^2`.
    hi: Vec<f64>,
    lo: Vec<f64>,
    /// `r[k] = R(k)`, k = 0 ..= 2 top.
    r: Vec<f64>,
    /// `h[m] = H(m)`, `t[m] = T(m)`, m = 0 ..= top.
    h: Vec<f64>,
    t: Vec<f64>,
    /// Absolute error bound of any `sum(m)`.
    bound: f64,
}

impl Expansion {
    /// `P2(a..b)`.
    fn p2(&self, a: usize, b: usize) -> f64 {
        (self.hi[b] - self.hi[a]) + (self.lo[b] - self.lo[a])
    }

    /// `S(m)` by the expansion (may be slightly negative by rounding).
    fn sum(&self, m: usize) -> f64 {
        let n = self.hi.len() - 1;
        let l = n - 2 * m;
        let squares = self.p2(2 * m, n) + self.p2(0, l) + 4.0 * self.p2(m, n - m);
        let products = 2.0 * self.r[2 * m] - 8.0 * self.r[m] + 4.0 * (self.h[m] + self.t[m]);
        squares + products
    }
}

/// The record less its least-squares line (exact in the second differences; see the
/// module's doc).
fn detrended(x: &[f64]) -> Vec<f64> {
    let n = x.len() as f64;
    let ibar = (n - 1.0) / 2.0;
    let xbar = x.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, &v) in x.iter().enumerate() {
        let di = i as f64 - ibar;
        sxy += di * (v - xbar);
        sxx += di * di;
    }
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    x.iter()
        .enumerate()
        .map(|(i, &v)| (v - xbar) - b * (i as f64 - ibar))
        .collect()
}

fn expansion(x: &[f64], top: usize) -> Expansion {
    let x = detrended(x);
    let n = x.len();
    // One transform at a time (the autocorrelation, then the heads): the peak memory is the
    // larger of the two, not their sum.
    let lags = 2 * top;
    let r = autocorrelation(&x, lags, half_size(n + lags));
    let (h, t) = heads(&x, top);
    let mut hi = Vec::with_capacity(n + 1);
    let mut lo = Vec::with_capacity(n + 1);
    let (mut s, mut c) = (0.0f64, 0.0f64);
    hi.push(0.0);
    lo.push(0.0);
    for &v in &x {
        // Neumaier: the rounding error of each addition is carried in `c`.
        let a = v * v;
        let t = s + a;
        c += if s.abs() >= a { (s - t) + a } else { (a - t) + s };
        s = t;
        hi.push(s);
        lo.push(c);
    }
    let energy = s + c;
    let nfft = 2 * half_size(n + lags);
    let bound = ERROR_BOUND * f64::EPSILON * (nfft as f64).log2() * energy;
    Expansion { hi, lo, r, h, t, bound }
}

/// Transforms of at most this length keep their plans (twiddles) for the process; a longer
/// one is planned for the one use, so its tables go with it.
const KEEP_PLANS_UP_TO: usize = 1 << 20;

/// An FFT plan: from the process-wide planner (made once per size and reused) up to
/// [`KEEP_PLANS_UP_TO`], a planner of its own above.
fn plan(len: usize, inverse: bool) -> Arc<dyn Fft<f64>> {
    static PLANNER: OnceLock<Mutex<FftPlanner<f64>>> = OnceLock::new();
    let make = |planner: &mut FftPlanner<f64>| {
        if inverse {
            planner.plan_fft_inverse(len)
        } else {
            planner.plan_fft_forward(len)
        }
    };
    if len > KEEP_PLANS_UP_TO {
        return make(&mut FftPlanner::new());
    }
    let planner = PLANNER.get_or_init(|| Mutex::new(FftPlanner::new()));
    // A poisoned lock only means another thread panicked while planning; the planner's
    // cache is still consistent (plans are inserted whole).
    let mut planner = planner.lock().unwrap_or_else(|p| p.into_inner());
    make(&mut planner)
}

/// The transform length for `len` points: the next power of two up to 2^16; above, the
/// smallest length `>= len` of the form `k 2^e`, k in 4..=7: the FFT is about as fast as at
/// a power of two and wastes at most a quarter of the memory, where the next power of two
/// may waste half.
fn nice_size(len: usize) -> usize {
    if len <= 1 << 16 {
        return len.max(1).next_power_of_two();
    }
    let mut e = 1usize;
    while 8 * e < len {
        e *= 2;
    }
    (4..=8).map(|k| k * e).find(|&v| v >= len).unwrap_or(8 * e)
}

/// Half the length of the real transform for a linear correlation of `len` points: the
/// complex transform of that size does it ([`autocorrelation`]).
fn half_size(len: usize) -> usize {
    nice_size(len.div_ceil(2))
}

/// `R(k)` for k = 0 ..= `lags` by one forward and one inverse complex FFT of size `half`,
/// which is a real transform of `2 half >= n + lags` points (so the circular correlation does
/// not wrap): `z[k] = x[2k] + i x[2k+1]`, the spectrum `X` of x unpacked from `Z`, `|X|^2`,
/// and the inverse packed the same way (`r[2k]` and `r[2k+1]` as real and imaginary parts).
fn autocorrelation(x: &[f64], lags: usize, half: usize) -> Vec<f64> {
    let n = x.len();
    let mut z = vec![Complex64::new(0.0, 0.0); half];
    for (k, zk) in z.iter_mut().enumerate().take(n.div_ceil(2)) {
        zk.re = x[2 * k];
        zk.im = x.get(2 * k + 1).copied().unwrap_or(0.0);
    }
    plan(half, false).process(&mut z);
    let nfft = 2 * half;
    // k = 0 (and half): X[0] = Re Z0 + Im Z0, X[half] = Re Z0 - Im Z0.
    let (p0, ph) = ((z[0].re + z[0].im).powi(2), (z[0].re - z[0].im).powi(2));
    z[0] = Complex64::new(p0 + ph, p0 - ph);
    // The pairs k, j = half - k: with E = (Z[k] + conj Z[j]) / 2, O = (Z[k] - conj Z[j]) / 2i
    // and w = exp(-2 pi i k / nfft), X[k] = E + w O and X[j] = conj(E - w O); then
    // Y[k] = (P[k] + P[j]) + i (P[k] - P[j]) conj(w), Y[j] = (P[k] + P[j]) + i (P[k] - P[j]) w.
    for k in 1..=half / 2 {
        let j = half - k;
        let (zk, zj) = (z[k], z[j]);
        let e = (zk + zj.conj()) * 0.5;
        let o = (zk - zj.conj()) * Complex64::new(0.0, -0.5);
        let (sin, cos) = (-2.0 * std::f64::consts::PI * k as f64 / nfft as f64).sin_cos();
        let w = Complex64::new(cos, sin);
        let (pk, pj) = ((e + w * o).norm_sqr(), (e - w * o).norm_sqr());
        let i_diff = Complex64::new(0.0, pk - pj);
        z[k] = Complex64::new(pk + pj, 0.0) + i_diff * w.conj();
        z[j] = Complex64::new(pk + pj, 0.0) + i_diff * w;
    }
    plan(half, true).process(&mut z);
    let scale = 1.0 / nfft as f64;
    (0..=lags)
        .map(|l| {
            let c = z[l / 2];
            scale * if l % 2 == 0 { c.re } else { c.im }
        })
        .collect()
}

/// The heads `H(m) = sum_{j<m} x[j] x[j+m]` of `x` and of its reverse (the tails of x), for
/// m = 0 ..= `top` (needs `2 top <= x.len()`).
fn heads(x: &[f64], top: usize) -> (Vec<f64>, Vec<f64>) {
    let mut h = vec![0.0; top + 1];
    let mut t = vec![0.0; top + 1];
    solve(x, 0, top + 1, &mut h, &mut t);
    (h, t)
}

/// Adds to `h[m - lo]` (and `t`, for the reversed record) the pairs `x[j] x[j+m]` with
/// `lo <= j < m`, for every m in `lo..hi`: the two halves recursively (in parallel; they
/// write disjoint parts), then the rectangle j in `lo..mid` by m in `mid..hi` as one
/// cross-correlation.
fn solve(x: &[f64], lo: usize, hi: usize, h: &mut [f64], t: &mut [f64]) {
    let last = x.len() - 1;
    if hi - lo <= LEAF {
        for m in lo..hi {
            let (mut a, mut b) = (0.0, 0.0);
            for j in lo..m {
                a += x[j] * x[j + m];
                b += x[last - j] * x[last - j - m];
            }
            h[m - lo] += a;
            t[m - lo] += b;
        }
        return;
    }
    let mid = lo + (hi - lo) / 2;
    {
        let (h0, h1) = h.split_at_mut(mid - lo);
        let (t0, t1) = t.split_at_mut(mid - lo);
        rayon::join(|| solve(x, lo, mid, h0, t0), || solve(x, mid, hi, h1, t1));
    }
    let (ch, ct) = rectangle(x, lo, mid, hi);
    for (d, (a, b)) in ch.into_iter().zip(ct).enumerate() {
        h[mid - lo + d] += a;
        t[mid - lo + d] += b;
    }
}

/// `c[d] = sum_{j=lo}^{mid-1} x[j] x[j + mid + d]` for d in `0..hi-mid`, for `x` and for
/// its reverse. With `u[k] = x[lo+k]` (k < mid-lo) and `v[k] = x[lo+mid+k]` this is the
/// correlation `sum_k u[k] v[k+d]`: one FFT of `u + i v` gives both spectra (u and v are
/// real), `conj(U) V` is the correlation's, and the two records' correlations (both real)
/// share one inverse FFT as real and imaginary parts.
fn rectangle(x: &[f64], lo: usize, mid: usize, hi: usize) -> (Vec<f64>, Vec<f64>) {
    let (a, b) = (mid - lo, hi - mid);
    let nfft = nice_size(a + b);
    let fwd = plan(nfft, false);
    let last = x.len() - 1;
    let spectrum = |at: &dyn Fn(usize) -> f64| {
        let mut z = vec![Complex64::new(0.0, 0.0); nfft];
        for (k, zk) in z.iter_mut().enumerate().take(a + b - 1) {
            zk.im = at(lo + mid + k);
            if k < a {
                zk.re = at(lo + k);
            }
        }
        fwd.process(&mut z);
        // U = (Z[k] + conj Z[-k]) / 2, V = (Z[k] - conj Z[-k]) / 2i, conj(U) V; in place,
        // k and -k together.
        let corr = |zk: Complex64, zn: Complex64| {
            let zn = zn.conj();
            let u = (zk + zn) * 0.5;
            let v = (zk - zn) * Complex64::new(0.0, -0.5);
            u.conj() * v
        };
        for k in 0..=nfft / 2 {
            let j = (nfft - k) % nfft;
            let (zk, zj) = (z[k], z[j]);
            z[k] = corr(zk, zj);
            z[j] = corr(zj, zk);
        }
        z
    };
    let mut w = spectrum(&|i| x[i]);
    let i = Complex64::new(0.0, 1.0);
    {
        let rev = spectrum(&|i| x[last - i]);
        for (p, q) in w.iter_mut().zip(rev) {
            *p += i * q;
        }
    }
    plan(nfft, true).process(&mut w);
    let scale = 1.0 / nfft as f64;
    w[..b].iter().map(|c| (c.re * scale, c.im * scale)).unzip()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, Normal};

    /// The plain sum, compensated (Neumaier) so that its own rounding, `~eps sqrt(L) S`
    /// when summed naively, stays far below what is being measured.
    fn plain(x: &[f64], m: usize) -> f64 {
        let (mut s, mut c) = (0.0f64, 0.0f64);
        for i in 0..x.len() - 2 * m {
            let a = (x[i + 2 * m] - 2.0 * x[i + m] + x[i]).powi(2);
            let t = s + a;
            c += if s.abs() >= a { (s - t) + a } else { (a - t) + s };
            s = t;
        }
        s + c
    }

    /// What fast may differ from direct by at m: [`TOLERANCE`], plus what either loses
    /// forming the differences of large values. Each `d(i)` is off by at most
    /// `~4 eps max|x|` in either route (an offset of 1e9 on a unit random walk costs 1e-7
    /// per difference), so each sum by `2 |d| 4 eps max|x|` summed, `<= 8 eps max|x| sqrt(L S)`;
    /// twice that for the difference of the two. Negligible without an offset.
    fn allowed(x: &[f64], m: usize, want: f64) -> f64 {
        TOLERANCE * want + representation(x, m, want)
    }

    fn representation(x: &[f64], m: usize, want: f64) -> f64 {
        let big = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let l = (x.len() - 2 * m) as f64;
        16.0 * f64::EPSILON * big * (l * want).sqrt()
    }

    fn plain_all(x: &[f64], ms: &[usize]) -> Vec<f64> {
        ms.iter().map(|&m| plain(x, m)).collect()
    }

    fn rng(seed: u64) -> rand_chacha::ChaCha8Rng {
        rand_chacha::ChaCha8Rng::seed_from_u64(seed)
    }

    /// Phase records of the noise types (as phase x, alpha of the rate): white PM (+2),
    /// white FM (0), random-walk FM (-2), flicker-like FM (-1, a sum of AR(1) with time
    /// constants a decade apart), each with a large bias and drift added.
    fn records(n: usize, seed: u64) -> Vec<(&'static str, Vec<f64>)> {
        let mut r = rng(seed);
        let g = Normal::new(0.0, 1.0).unwrap();
        let wpm: Vec<f64> = (0..n).map(|_| g.sample(&mut r)).collect();
        let integrate = |y: &[f64]| {
            let mut acc = 0.0;
            let mut x = vec![0.0];
            for v in y {
                acc += v;
                x.push(acc);
            }
            x.truncate(y.len());
            x
        };
        let wfm = integrate(&wpm);
        let rwfm = integrate(&wfm);
        let mut flicker = vec![0.0; n];
        for tc in [3.0, 30.0, 300.0, 3000.0] {
            let phi = (-1.0f64 / tc).exp();
            let mut s = 0.0;
            for v in flicker.iter_mut() {
                s = phi * s + (1.0 - phi * phi).sqrt() * g.sample(&mut r);
                *v += s;
            }
        }
        let ffm = integrate(&flicker);
        let biased: Vec<f64> = wfm.iter().enumerate().map(|(i, v)| 1e6 + 3e3 * i as f64 + v).collect();
        vec![
            ("white PM", wpm),
            ("white FM", wfm),
            ("random-walk FM", rwfm),
            ("flicker FM", ffm),
            ("white FM + bias and drift", biased),
        ]
    }

    /// The heads and tails by divide and conquer equal the double loop at every m, across
    /// the leaf boundary and for odd spans.
    #[test]
    fn heads_equal_the_double_loop() {
        let mut r = rng(3);
        for n in [3usize, 4, 9, 300, 1001, 2 * LEAF + 7] {
            let x: Vec<f64> = (0..n).map(|_| r.gen_range(-1.0..1.0)).collect();
            let top = (n - 1) / 2;
            let (h, t) = heads(&x, top);
            for m in 0..=top {
                let want_h: f64 = (0..m).map(|j| x[j] * x[j + m]).sum();
                let want_t: f64 = (n - 2 * m..n - m).map(|i| x[i] * x[i + m]).sum();
                assert!(
                    (h[m] - want_h).abs() <= 1e-12 * (1.0 + m as f64),
                    "n={n} m={m} H {} vs {want_h}",
                    h[m]
                );
                assert!(
                    (t[m] - want_t).abs() <= 1e-12 * (1.0 + m as f64),
                    "n={n} m={m} T {} vs {want_t}",
                    t[m]
                );
            }
        }
    }

    #[test]
    fn nice_sizes() {
        for len in (1..5000usize).chain((1 << 16) - 100..(1 << 16) + 5000) {
            let s = nice_size(len);
            assert!(s >= len, "{len} -> {s}");
            if len <= 1 << 16 {
                assert!(s.is_power_of_two() && s < 2 * len, "{len} -> {s}");
            } else {
                assert!(4 * s <= 5 * len + 20, "{len} -> {s}");
            }
        }
        assert_eq!(nice_size(1 << 20), 1 << 20);
        assert_eq!(nice_size((1 << 20) + 1), 5 << 18);
    }

    #[test]
    fn autocorrelation_equals_the_direct_sum() {
        let mut r = rng(4);
        let x: Vec<f64> = (0..777).map(|_| r.gen_range(-1.0..1.0)).collect();
        for (n, lags) in [(777usize, 776usize), (776, 775), (10, 9), (1, 0), (2, 1), (1000, 400)] {
            let x: Vec<f64> = x.iter().copied().cycle().take(n).collect();
            for half in [half_size(n + lags), (n + lags).div_ceil(2).next_power_of_two()] {
                let got = autocorrelation(&x, lags, half);
                assert_eq!(got.len(), lags + 1);
                for (k, g) in got.iter().enumerate() {
                    let want: f64 = (0..n - k).map(|i| x[i] * x[i + k]).sum();
                    assert!((g - want).abs() <= 1e-12, "n={n} half={half} k={k}: {g} vs {want}");
                }
            }
        }
    }

    /// The expansion alone (no direct fallback) at every m of every noise type: within its
    /// error bound, and the bound is not vacuous (it is far below the sums at mid m).
    #[test]
    fn the_expansion_is_within_its_bound_at_every_m() {
        for n in [10usize, 17, 1000, 4099] {
            for (name, x) in records(n, n as u64) {
                let top = (n - 1) / 2;
                let e = expansion(&x, top);
                let mut worst: f64 = 0.0;
                for m in 1..=top {
                    let want = plain(&x, m);
                    let got = e.sum(m);
                    let err = (got - want).abs();
                    if !name.contains("bias") {
                        worst = worst.max(err / (e.bound / ERROR_BOUND));
                    }
                    assert!(
                        err <= e.bound + representation(&x, m, want),
                        "{name} n={n} m={m}: {got} vs {want}, bound {}",
                        e.bound
                    );
                }
                // Measured up to ~3 (docs/ALLAN.md): the constant keeps a margin of 4 or more.
                assert!(
                    worst <= ERROR_BOUND / 4.0,
                    "{name} n={n}: error / (eps log2(nfft) E) = {worst}"
                );
            }
        }
    }

    /// The public route at every m: exact where direct, within TOLERANCE elsewhere.
    #[test]
    fn every_m_matches_the_direct_sum() {
        for n in [10usize, 17, 1000, 2 * DIRECT_UP_TO + 1, 3001] {
            for (name, x) in records(n, 7 + n as u64) {
                let max = (n - 1) / 2;
                let ms: Vec<usize> = (0..=max + 1).collect();
                let mut handed = Vec::new();
                let got = overlapping_d2_sums(&x, &ms, |list| {
                    handed = list.to_vec();
                    plain_all(&x, list)
                });
                assert!((1..=DIRECT_UP_TO.min(max)).all(|m| handed.contains(&m)));
                for (&m, g) in ms.iter().zip(&got) {
                    if m == 0 || m > max {
                        assert_eq!(*g, 0.0);
                        continue;
                    }
                    let want = plain(&x, m);
                    if handed.contains(&m) {
                        assert_eq!(*g, want, "{name} n={n} m={m}: direct");
                    } else {
                        assert!(
                            (g - want).abs() <= allowed(&x, m, want),
                            "{name} n={n} m={m}: {g} vs {want}"
                        );
                    }
                }
            }
        }
    }

    /// The fallback is not the whole story: on a long white-FM record most factors come from
    /// the expansion.
    #[test]
    fn most_factors_come_from_the_expansion() {
        let n = 20_000;
        let (_, x) = records(n, 11).swap_remove(1);
        let ms: Vec<usize> = (1..=(n - 1) / 2).collect();
        let mut handed = 0;
        let got = overlapping_d2_sums(&x, &ms, |list| {
            handed = list.len();
            plain_all(&x, list)
        });
        assert!(handed < ms.len() / 10, "{handed} of {} summed directly", ms.len());
        for (&m, g) in ms.iter().zip(&got).step_by(97) {
            let want = plain(&x, m);
            assert!((g - want).abs() <= TOLERANCE * want, "m={m}: {g} vs {want}");
        }
    }

    #[test]
    fn short_records() {
        for n in 0..4usize {
            let x: Vec<f64> = (0..n).map(|i| (i * i) as f64 + 0.5 * i as f64).collect();
            let ms = [0usize, 1, 2];
            let got = overlapping_d2_sums(&x, &ms, |list| plain_all(&x, list));
            let want: Vec<f64> = ms
                .iter()
                .map(|&m| if m >= 1 && 2 * m < n { plain(&x, m) } else { 0.0 })
                .collect();
            assert_eq!(got, want, "n={n}");
        }
    }

    #[test]
    fn the_cost_model_keeps_octave_and_decade_lists_direct() {
        for n in [10usize, 1000, 100_001, 1_000_001, 10_000_001, 100_000_001] {
            let max = (n - 1) / 2;
            let geometric = |base: usize| {
                let mut v = vec![1usize];
                while v[v.len() - 1] * base <= max {
                    v.push(v[v.len() - 1] * base);
                }
                v
            };
            assert!(!worthwhile(n, &geometric(2)), "octave, n={n}");
            assert!(!worthwhile(n, &geometric(10)), "decade, n={n}");
        }
        let all: Vec<usize> = (1..=49_999).collect();
        assert!(worthwhile(100_000, &all));
        assert!(!worthwhile(300, &(1..=149).collect::<Vec<_>>()));
    }

    /// The result does not depend on the number of threads.
    #[test]
    fn deterministic_across_thread_counts() {
        let (_, x) = records(5000, 13).swap_remove(3);
        let ms: Vec<usize> = (1..=2499).collect();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| overlapping_d2_sums(&x, &ms, |list| plain_all(&x, list)))
        };
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, run(5));
    }

    /// The accuracy table of docs/ALLAN.md (`cargo test --lib allan::fast -- --ignored
    /// --nocapture`): at N = 10^5 and 10^6, for each noise type, the expansion's worst error in
    /// units of `eps log2(nfft) E`, the worst relative difference of the public route from the
    /// direct sum, and how many factors it summed directly, over every m up to 2000 and 400
    /// more spread to the maximum.
    #[test]
    #[ignore]
    fn accuracy_report() {
        for n in [100_000usize, 1_000_000] {
            for (name, x) in records(n, 21) {
                let max = (n - 1) / 2;
                let all: Vec<usize> = (1..=max).collect();
                let mut handed = Vec::new();
                let got = overlapping_d2_sums(&x, &all, |list| {
                    handed = list.to_vec();
                    vec![f64::NAN; list.len()]
                });
                let e = expansion(&x, max);
                let unit = e.bound / ERROR_BOUND;
                let probe: Vec<usize> = (1..=2000)
                    .chain((0..=400).map(|k| 2001 + (max - 2001) * k / 400))
                    .collect();
                let (mut worst_unit, mut worst_rel) = (0.0f64, 0.0f64);
                for &m in &probe {
                    let want = plain(&x, m);
                    worst_unit = worst_unit.max((e.sum(m) - want).abs() / unit);
                    let g = got[m - 1];
                    if !g.is_nan() {
                        worst_rel = worst_rel.max((g - want).abs() / want);
                    }
                }
                eprintln!(
                    "n={n} {name}: expansion error <= {worst_unit:.2} eps log2(nfft) E; fast vs direct <= {worst_rel:.1e} relative; {} of {max} factors direct (m <= 256: {})",
                    handed.len(),
                    handed.iter().filter(|&&m| m <= DIRECT_UP_TO).count()
                );
                // The bounds the table of docs/ALLAN.md shows: the expansion within 2 units
                // from N = 1000 on (not for an offset record, note (a) there), the public
                // route within 1.5e-11 of the direct sums.
                if !name.contains("bias") {
                    assert!(worst_unit <= 2.0, "n={n} {name}: expansion error {worst_unit} units");
                }
                assert!(worst_rel <= 1.5e-11, "n={n} {name}: fast vs direct {worst_rel:e}");
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
        /// Random lengths 3..3000, random walks with offsets up to 1e9 and slopes up to 1e3 per
        /// sample: fast == direct within [`allowed`] at every m (exact where direct).
        #[test]
        fn fast_equals_direct(n in 3usize..3000, seed in 0u64..1_000_000, offset in -1e9f64..1e9, slope in -1e3f64..1e3) {
            let mut r = rng(seed);
            let mut acc = 0.0;
            let x: Vec<f64> = (0..n).map(|i| { acc += r.gen_range(-1.0..1.0); offset + slope * i as f64 + acc }).collect();
            let ms: Vec<usize> = (1..=(n - 1) / 2).collect();
            let got = overlapping_d2_sums(&x, &ms, |list| plain_all(&x, list));
            for (&m, g) in ms.iter().zip(&got) {
                let want = plain(&x, m);
                proptest::prop_assert!((g - want).abs() <= allowed(&x, m, want), "n={} m={}: {} vs {}", n, m, g, want);
            }
        }
    }
}
