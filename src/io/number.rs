//! Decimal numbers in file text: the one parser and the one writer.
//!
//! Reading: [`parse_f64`] (and [`parse_bytes`] on raw cells) gives exactly what
//! `str::parse::<f64>` gives, after trimming ASCII blanks, including `inf` and `NaN`
//! text and overflow to infinity; [`parse_finite_f64`] is the rule for data (NaN and
//! infinity are refused, with the message the readers report). The common form of a
//! cell (`-12.345`: at most 19 significant digits, the digits exact in an f64, at most 22
//! decimals) takes a fast path that is exact: the digits as an integer m <= 2^53 and
//! `m / 10^k` with both operands exact, so the one IEEE division rounds correctly
//! (Clinger's fast path, as in the standard library). Everything else goes to
//! `str::parse`.
//!
//! Writing: [`plain`] is the shortest text that reads back to the value; [`write_fixed`] writes exactly `decimals` digits after the point,
//! [`write_trimmed`] drops trailing zeros (down to a number of decimals the caller keeps,
//! and the point with them when it keeps none). Both round as `format!("{x:.N}")` does
//! (the exact binary value, correctly rounded), byte for byte, and neither writes a
//! negative zero: a value that rounds to zero is written `0.00`, never `-0.00`. Integer
//! arithmetic into a stack buffer; only a value within an ulp or so of a halfway point,
//! or beyond 9e15 units of the last place, goes through `format!`.
//!
//! The raw log and the trajectory listing round half away from zero instead, on the
//! product `x * 10^d` as computed ([`write_fixed_half_away`], [`half_away_digits`],
//! [`round_half_away_fixed`]): the survey's logs have always been written so, and a
//! Monte Carlo survey in memory reproduces its written log bit for bit only if both use
//! one rule.

use std::fmt;

/// Powers of ten exactly representable in an f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20,
    1e21, 1e22,
];

/// Why a cell is not a data value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NumberError {
    /// Not a decimal number at all.
    NotANumber,
    /// NaN or infinity (also a decimal beyond the f64 range, such as `1e400`).
    NotFinite,
}

impl NumberError {
    /// The message the file readers report.
    pub fn message(self) -> &'static str {
        match self {
            NumberError::NotANumber => "not a number",
            NumberError::NotFinite => "not a finite number (NaN and infinity are not data)",
        }
    }
}

impl fmt::Display for NumberError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for NumberError {}

/// `text` with ASCII blanks trimmed, as `str::parse::<f64>` reads it.
#[inline]
pub fn parse_f64(text: &str) -> Option<f64> {
    parse_bytes(text.as_bytes())
}

/// [`parse_f64`] on a raw cell (not UTF-8: not a number).
#[inline]
pub fn parse_bytes(raw: &[u8]) -> Option<f64> {
    let s = raw.trim_ascii();
    if let Some((x, end)) = scan_decimal(s, 0) {
        if end == s.len() {
            return Some(x);
        }
    }
    std::str::from_utf8(s).ok()?.parse::<f64>().ok()
}

/// [`parse_f64`] for data: NaN and infinity are errors.
#[inline]
pub fn parse_finite_f64(text: &str) -> Result<f64, NumberError> {
    parse_finite_bytes(text.as_bytes())
}

/// [`parse_finite_f64`] on a raw cell.
#[inline]
pub fn parse_finite_bytes(raw: &[u8]) -> Result<f64, NumberError> {
    match parse_bytes(raw) {
        Some(x) if x.is_finite() => Ok(x),
        Some(_) => Err(NumberError::NotFinite),
        None => Err(NumberError::NotANumber),
    }
}

/// Scans a simple decimal (`[+-]digits[.digits]`, no blanks) from `start`, returning the
/// value and the index of the first byte after it; None when the text there is not of
/// that form, has more than 19 significant digits, digits beyond 2^53 or more than 22
/// decimals (then the caller takes the general path). The caller checks what follows
/// (a `,`, the end). The value is below 2^53 in magnitude, so finite.
#[inline]
pub fn scan_decimal(text: &[u8], start: usize) -> Option<(f64, usize)> {
    let mut i = start;
    let neg = match text.get(i) {
        Some(b'-') => {
            i += 1;
            true
        }
        Some(b'+') => {
            i += 1;
            false
        }
        _ => false,
    };
    let mut mant: u64 = 0;
    let mut digits = take_digits(text, &mut i, &mut mant);
    let mut frac = 0;
    if text.get(i) == Some(&b'.') {
        i += 1;
        frac = take_digits(text, &mut i, &mut mant);
        digits += frac;
    }
    // At most 19 digits cannot overflow a u64 (longer ones, leading zeros and all, take the
    // exact slow path); the quotient is exact below 2^53.
    if digits == 0 || digits > 19 || mant > (1u64 << 53) || frac >= POW10.len() {
        return None;
    }
    let x = mant as f64 / POW10[frac];
    Some((if neg { -x } else { x }, i))
}

/// Appends the decimal digits at `text[*i..]` to `mant` (wrapping: the caller bounds the
/// digit count), advancing `i`; returns how many there were.
#[inline]
fn take_digits(text: &[u8], i: &mut usize, mant: &mut u64) -> usize {
    let first = *i;
    while let Some(d) = text.get(*i).map(|b| b.wrapping_sub(b'0')).filter(|d| *d < 10) {
        *mant = mant.wrapping_mul(10).wrapping_add(d as u64);
        *i += 1;
    }
    *i - first
}

/// `|x|` in units of the last of `decimals` places, correctly rounded, and whether the
/// written number has a minus sign; None where the fast path cannot decide (near a
/// halfway point, beyond 9e15 units, NaN or infinity, more than 22 decimals).
#[inline]
fn scaled_digits(x: f64, decimals: usize) -> Option<(bool, u64)> {
    let scale = *POW10.get(decimals)?;
    let scaled = x.abs() * scale;
    if scaled.is_nan() || scaled >= 9.0e15 {
        return None;
    }
    let whole = scaled as u64;
    // Exact below 2^53.
    let frac = scaled - whole as f64;
    // The product is within half an ulp of |x| * 10^d: away from a halfway point its
    // rounding is the exact value's rounding. At or near one, format! decides.
    if (frac - 0.5).abs() <= scaled * (4.0 * f64::EPSILON) {
        return None;
    }
    let k = whole + u64::from(frac > 0.5);
    Some((x < 0.0 && k != 0, k))
}

/// Appends `x` with exactly `decimals` digits after the point, rounded as
/// `format!("{x:.decimals$}")` rounds; `-0.00` is written `0.00`. NaN and infinity are
/// written as `format!` writes them (`NaN`, `inf`, `-inf`): callers that write something
/// else for them check first.
pub fn write_fixed(out: &mut Vec<u8>, x: f64, decimals: usize) {
    write_number(out, x, decimals, decimals);
}

/// As [`write_fixed`], with trailing zeros dropped down to `keep` decimals (`keep` = 0
/// drops the point with them: `30`, `1.25`; `keep` = 1 gives `30.0`).
pub fn write_trimmed(out: &mut Vec<u8>, x: f64, decimals: usize, keep: usize) {
    write_number(out, x, decimals, keep.min(decimals));
}

/// `x` as [`write_fixed`] writes it.
pub fn fixed(x: f64, decimals: usize) -> String {
    let mut b = Vec::with_capacity(24);
    write_fixed(&mut b, x, decimals);
    // Only ASCII is written.
    String::from_utf8(b).unwrap_or_default()
}

/// `x` as [`write_trimmed`] writes it.
pub fn trimmed(x: f64, decimals: usize, keep: usize) -> String {
    let mut b = Vec::with_capacity(24);
    write_trimmed(&mut b, x, decimals, keep);
    String::from_utf8(b).unwrap_or_default()
}

/// `x` in full precision, the shortest text that reads back to it (as `{}` of an f64
/// writes it), with a zero of either sign written `0`: the CSV outputs' numbers.
pub fn plain(x: f64) -> String {
    if x == 0.0 {
        "0".to_string()
    } else {
        x.to_string()
    }
}

/// `x` rounded to `decimals` places as written, then read back (what a reader of the
/// written text gets; a negative zero reads as zero).
pub fn round_fixed(x: f64, decimals: usize) -> f64 {
    if let Some((neg, k)) = scaled_digits(x, decimals) {
        // k < 9e15 and 10^d exact: the division is the correctly rounded parse.
        let v = k as f64 / POW10[decimals];
        return if neg { -v } else { v };
    }
    let text = fixed(x, decimals);
    parse_f64(&text).unwrap_or(x)
}

/// `y` rounded to an integer, half away from zero, as `f64::round` rounds, without the
/// library call `round` compiles to on a baseline x86-64 (no SSE4.1): below 2^52, adding
/// and subtracting 2^52 rounds to an integer (ties to even) exactly; a tie that went down
/// is moved up.
#[inline]
pub fn round_half_away(y: f64) -> f64 {
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    let a = y.abs();
    // Integral already (or not finite).
    if a >= TWO_52 || a.is_nan() {
        return y;
    }
    let t = (a + TWO_52) - TWO_52;
    let r = if t - a == -0.5 { t + 1.0 } else { t };
    r.copysign(y)
}

/// `x * 10^decimals` rounded half away from zero, as (negative, digits): the sign is only
/// set when the digits are not all zero. None when not finite, beyond 9e15 units of the
/// last place, or more than 22 decimals.
#[inline]
pub fn half_away_digits(x: f64, decimals: usize) -> Option<(bool, u64)> {
    let scaled = round_half_away(x.abs() * *POW10.get(decimals)?);
    if scaled.is_nan() || scaled >= 9.0e15 {
        return None;
    }
    let k = scaled as u64;
    Some((x < 0.0 && k != 0, k))
}

/// Appends `x` with exactly `decimals` digits after the point, rounded half away from
/// zero ([`half_away_digits`]); `-0.000` is written `0.000`. Beyond the integer range it
/// writes as `format!` does (only absurd magnitudes reach that).
pub fn write_fixed_half_away(out: &mut Vec<u8>, x: f64, decimals: usize) {
    match half_away_digits(x, decimals) {
        Some((negative, k)) => write_scaled(out, negative, k, decimals),
        None => write_by_format(out, x, decimals, decimals),
    }
}

/// `x` as [`write_fixed_half_away`] writes it, read back (the digits over a power of ten,
/// the one correctly rounded division; a negative zero reads as zero).
pub fn round_half_away_fixed(x: f64, decimals: usize) -> f64 {
    match half_away_digits(x, decimals) {
        // The digits over an exact power of ten: the one correctly rounded division.
        Some((negative, k)) => {
            let v = k as f64 / POW10[decimals];
            if negative {
                -v
            } else {
                v
            }
        }
        // Where the writer falls back to `format!` (absurd magnitudes, more than 22
        // decimals), what it wrote, read back.
        None if x.is_finite() => {
            let mut text = Vec::with_capacity(32);
            write_by_format(&mut text, x, decimals, decimals);
            parse_bytes(&text).unwrap_or(x)
        }
        None => x,
    }
}

/// A [`Display`](fmt::Display) of `x` as [`write_fixed`] writes it, for `write!`
/// (`{}` of `Fixed(x, 3)`; width and alignment apply).
#[derive(Debug, Clone, Copy)]
pub struct Fixed(pub f64, pub usize);

impl fmt::Display for Fixed {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let mut b = Vec::with_capacity(24);
        write_fixed(&mut b, self.0, self.1);
        f.pad(std::str::from_utf8(&b).unwrap_or(""))
    }
}

fn write_number(out: &mut Vec<u8>, x: f64, decimals: usize, keep: usize) {
    let Some((negative, mut k)) = scaled_digits(x, decimals) else {
        return write_by_format(out, x, decimals, keep);
    };
    let mut frac_digits = decimals;
    while frac_digits > keep && k % 10 == 0 {
        k /= 10;
        frac_digits -= 1;
    }
    write_scaled(out, negative, k, frac_digits);
}

/// Appends `k / 10^frac_digits` with exactly `frac_digits` decimals (a point only when there
/// are any) and a minus sign when `negative`: the digits of a number already scaled and
/// rounded by its caller (who chose the rounding rule).
pub fn write_scaled(out: &mut Vec<u8>, negative: bool, mut k: u64, frac_digits: usize) {
    // Right to left, two digits a division: fraction, point, integer part, sign.
    let mut buf = [0u8; 48];
    let mut at = buf.len();
    let mut left = frac_digits;
    while left >= 2 {
        put_pair(&mut buf, &mut at, &mut k);
        left -= 2;
    }
    if left == 1 {
        at -= 1;
        buf[at] = b'0' + (k % 10) as u8;
        k /= 10;
    }
    if frac_digits > 0 {
        at -= 1;
        buf[at] = b'.';
    }
    let int_end = at;
    while k >= 10 {
        put_pair(&mut buf, &mut at, &mut k);
    }
    // The last digit, if odd in number; an integer part of 0 still has its 0.
    if k > 0 || at == int_end {
        at -= 1;
        buf[at] = b'0' + k as u8;
    }
    if negative {
        at -= 1;
        buf[at] = b'-';
    }
    out.extend_from_slice(&buf[at..]);
}

#[inline]
fn put_pair(buf: &mut [u8; 48], at: &mut usize, k: &mut u64) {
    let pair = (*k % 100) as usize * 2;
    *k /= 100;
    *at -= 2;
    buf[*at..*at + 2].copy_from_slice(&DIGIT_PAIRS[pair..pair + 2]);
}

/// The slow path: `format!`, then the same negative-zero rule and trimming.
#[cold]
fn write_by_format(out: &mut Vec<u8>, x: f64, decimals: usize, keep: usize) {
    let s = format!("{x:.decimals$}");
    let mut s = s.as_str();
    if !x.is_finite() {
        out.extend_from_slice(s.as_bytes());
        return;
    }
    if let Some(rest) = s.strip_prefix('-') {
        if rest.bytes().all(|b| b == b'0' || b == b'.') {
            s = rest;
        }
    }
    if let Some(point) = s.find('.') {
        let mut end = s.len();
        while end > point + 1 + keep && s.as_bytes()[end - 1] == b'0' {
            end -= 1;
        }
        if end == point + 1 {
            end = point;
        }
        s = &s[..end];
    }
    out.extend_from_slice(s.as_bytes());
}

/// "00" to "99", for writing two digits per division.
const DIGIT_PAIRS: &[u8; 200] = b"\
0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `format!` with the negative-zero rule: what the writer must give.
    fn reference(x: f64, d: usize) -> String {
        let s = format!("{x:.d$}");
        match s.strip_prefix('-') {
            Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
            _ => s,
        }
    }

    fn reference_trimmed(x: f64, d: usize, keep: usize) -> String {
        let s = reference(x, d);
        let Some(point) = s.find('.') else { return s };
        let mut t = s.trim_end_matches('0').to_string();
        while t.len() < point + 1 + keep {
            t.push('0');
        }
        t.trim_end_matches('.').to_string()
    }

    #[test]
    fn parse_edge_cases() {
        assert_eq!(parse_f64(""), None);
        assert_eq!(parse_f64("   "), None);
        assert_eq!(parse_f64(" 1.5\t"), Some(1.5));
        assert_eq!(parse_f64("1e400"), Some(f64::INFINITY));
        assert_eq!(parse_finite_f64("1e400"), Err(NumberError::NotFinite));
        assert_eq!(parse_finite_f64("-1e400"), Err(NumberError::NotFinite));
        let z = parse_f64("-0").unwrap();
        assert!(z == 0.0 && z.is_sign_negative());
        assert_eq!(parse_f64(".5"), Some(0.5));
        assert_eq!(parse_f64("5."), Some(5.0));
        assert_eq!(parse_f64("+1"), Some(1.0));
        assert_eq!(parse_f64("-"), None);
        assert_eq!(parse_f64("+"), None);
        assert_eq!(parse_f64("."), None);
        assert_eq!(parse_f64("1.2.3"), None);
        assert_eq!(parse_f64("1,5"), None);
        assert_eq!(parse_f64("1 5"), None);
        assert_eq!(parse_f64("--1"), None);
        assert_eq!(parse_f64("1e5"), Some(1e5));
        assert_eq!(parse_f64("1E-3"), Some(1e-3));
        assert_eq!(parse_f64("0x10"), None);
        assert!(parse_f64("nan").unwrap().is_nan());
        assert_eq!(parse_f64("inf"), Some(f64::INFINITY));
        assert_eq!(parse_finite_f64("NaN"), Err(NumberError::NotFinite));
        assert_eq!(parse_finite_f64("abc"), Err(NumberError::NotANumber));
        assert_eq!(parse_finite_bytes(b"\xff"), Err(NumberError::NotANumber));
        assert_eq!(parse_f64("9007199254740993"), Some(9007199254740992.0));
        assert_eq!(parse_f64("00000000000000000000000.1"), Some(0.1));
        let long = "0.1234567890123456789012345";
        assert_eq!(parse_f64(long), long.parse::<f64>().ok());
    }

    #[test]
    fn scan_stops_after_the_number() {
        assert_eq!(scan_decimal(b"1.5,2", 0), Some((1.5, 3)));
        assert_eq!(scan_decimal(b"1.5,-2", 4), Some((-2.0, 6)));
        assert_eq!(scan_decimal(b"1e5", 0), Some((1.0, 1)));
        assert_eq!(scan_decimal(b",", 0), None);
    }

    #[test]
    fn writes_fixed_and_trimmed() {
        assert_eq!(fixed(-0.00001, 4), "0.0000");
        assert_eq!(fixed(-0.0, 2), "0.00");
        assert_eq!(fixed(-1.25, 1), "-1.2");
        assert_eq!(fixed(12.0, 2), "12.00");
        assert_eq!(fixed(9.99996, 4), "10.0000");
        assert_eq!(fixed(-123.4, 0), "-123");
        assert_eq!(fixed(0.4, 0), "0");
        assert_eq!(fixed(1e20, 2), "100000000000000000000.00");
        assert_eq!(fixed(f64::NAN, 2), "NaN");
        assert_eq!(fixed(f64::NEG_INFINITY, 2), "-inf");
        assert_eq!(trimmed(30.0, 4, 1), "30.0");
        assert_eq!(trimmed(30.0, 4, 0), "30");
        assert_eq!(trimmed(1229.99, 4, 1), "1229.99");
        assert_eq!(trimmed(-0.00001, 4, 0), "0");
        assert_eq!(trimmed(-0.00001, 4, 1), "0.0");
        assert_eq!(trimmed(0.000123, 6, 0), "0.000123");
        assert_eq!(trimmed(5.0, 0, 0), "5");
        assert_eq!(format!("[{:>7}]", Fixed(-0.0001, 2)), "[   0.00]");
        assert_eq!(plain(-0.0), "0");
        assert_eq!(plain(-1e-3), "-0.001");
        assert_eq!(plain(12.5), "12.5");
        assert_eq!(round_fixed(-0.00001, 3).to_bits(), 0f64.to_bits());
        assert_eq!(round_fixed(1.23456, 3), 1.235);
    }

    #[test]
    fn halfway_points_round_as_format_does() {
        for (x, d) in [
            (0.125, 2),
            (0.5, 0),
            (1.5, 0),
            (2.5, 0),
            (1.005, 2),
            (100.03125, 4),
            (-0.0625, 3),
        ] {
            assert_eq!(fixed(x, d), reference(x, d), "{x} to {d}");
        }
    }

    /// Random decimal text: sign, digits, point, digits, exponent, blanks.
    fn decimal_text() -> impl Strategy<Value = String> {
        (
            prop_oneof![Just(""), Just("-"), Just("+")],
            "[0-9]{0,25}",
            proptest::option::of("[0-9]{0,25}"),
            proptest::option::of(("[eE]", prop_oneof![Just(""), Just("-"), Just("+")], "[0-9]{1,3}")),
            prop_oneof![Just(""), Just(" "), Just("\t")],
        )
            .prop_map(|(sign, int, frac, exp, pad)| {
                let mut s = format!("{pad}{sign}{int}");
                if let Some(f) = frac {
                    s.push('.');
                    s.push_str(&f);
                }
                if let Some((e, es, ed)) = exp {
                    s.push_str(&format!("{e}{es}{ed}"));
                }
                s.push_str(pad);
                s
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4096))]

        #[test]
        fn parses_as_str_parse_does(text in decimal_text()) {
            let want = text.trim().parse::<f64>().ok();
            let got = parse_f64(&text);
            prop_assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{:?}", text);
        }

        #[test]
        fn parses_short_decimals_as_str_parse_does(int in 0u64..100_000_000, frac in 0u64..10_000_000_000, width in 1usize..11, neg: bool) {
            let text = format!("{}{int}.{frac:0width$}", if neg { "-" } else { "" });
            prop_assert_eq!(parse_f64(&text).map(f64::to_bits), Some(text.parse::<f64>().unwrap().to_bits()));
        }

        #[test]
        fn parses_any_text_as_str_parse_does(text in "\\PC{0,12}") {
            let want = text.trim_matches(|c: char| c.is_ascii_whitespace()).parse::<f64>().ok();
            prop_assert_eq!(parse_f64(&text).map(f64::to_bits), want.map(f64::to_bits));
        }

        #[test]
        fn writes_as_format_does(x in -1e7..1e7f64, d in 0usize..9) {
            prop_assert_eq!(fixed(x, d), reference(x, d));
            prop_assert_eq!(trimmed(x, d, 0), reference_trimmed(x, d, 0));
            prop_assert_eq!(trimmed(x, d, 1), reference_trimmed(x, d, 1));
            let back = parse_f64(&fixed(x, d)).unwrap();
            prop_assert_eq!(round_fixed(x, d).to_bits(), (back + 0.0).to_bits());
        }

        #[test]
        fn writes_short_decimals_as_format_does(k in -10_000_000i64..10_000_000, d in 0usize..7, e in 0i32..5) {
            // Values near the written decimals and their halfway points.
            let x = k as f64 / 10f64.powi(d as i32 + e);
            prop_assert_eq!(fixed(x, d), reference(x, d));
            prop_assert_eq!(trimmed(x, d, 1), reference_trimmed(x, d, 1));
        }
    }

    #[test]
    fn negative_zero_and_carries() {
        let f = |x: f64, d: u32| {
            let mut b = Vec::new();
            write_fixed_half_away(&mut b, x, d as usize);
            String::from_utf8(b).unwrap()
        };
        assert_eq!(f(-0.00001, 4), "0.0000");
        assert_eq!(f(-0.00006, 4), "-0.0001");
        assert_eq!(f(9.99996, 4), "10.0000");
        assert_eq!(f(-123.4, 0), "-123");
        assert_eq!(f(1e20, 2), "100000000000000000000.00");
    }

    proptest! {
        #[test]
        fn fixed_decimals_round_to_the_nearest(x in -1e6..1e6f64, d in 0u32..8) {
            let mut b = Vec::new();
            write_fixed_half_away(&mut b, x, d as usize);
            let text = String::from_utf8(b).unwrap();
            let back: f64 = text.parse().unwrap();
            let half = 0.5 * 10f64.powi(-(d as i32));
            prop_assert!((back - x).abs() <= half * (1.0 + 1e-9) + 1e-9 * x.abs(), "{x} -> {text}");
            let digits = text.split('.').nth(1).map_or(0, str::len);
            prop_assert_eq!(digits, d as usize);
        }
    }

    #[test]
    fn rounding_is_std_round() {
        let mut x = 0.37f64;
        for _ in 0..200_000 {
            x = (x * 7.31 + 0.123).fract() * 2e4 - 1e4;
            for y in [x, x.trunc() + 0.5, -(x.trunc() + 0.5), x * 1e-6, x * 1e12] {
                assert_eq!(round_half_away(y).to_bits(), y.round().to_bits(), "{y}");
            }
        }
        for y in [
            0.5,
            -0.5,
            1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            4503599627370495.5,
            1e300,
            -0.0,
        ] {
            assert_eq!(round_half_away(y).to_bits(), y.round().to_bits(), "{y}");
        }
    }
}
