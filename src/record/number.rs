//! Fast decimal text of `f64`, byte for byte what Rust's `Display` (`{}`) writes: the shortest
//! digits that read back as the same number (from the `zmij` crate, Schubfach), laid out without
//! an exponent, as `Display` does (`8`, `0.00003034105`, `-0`, `1000000000000000000000`).
//! Telemetry CSVs write tens of numbers per row; this is several times faster than `write!`.

/// Appends the `Display` text of `x` to `out`.
pub fn push_f64(out: &mut Vec<u8>, x: f64) {
    if x == 0.0 {
        out.extend_from_slice(if x.is_sign_negative() { b"-0" } else { b"0" });
        return;
    }
    // Below 2⁵³ the conversion to `i64` is exact for an integer and truncates anything else
    // (one instruction each way, where `trunc` is a library call on baseline x86-64).
    let int = x as i64;
    if x.abs() < EXACT_INT_MAX && x == int as f64 {
        // An integer below 2⁵³ converts exactly, and `Display` writes its digits alone.
        out.extend_from_slice(itoa::Buffer::new().format(int).as_bytes());
        return;
    }
    if !x.is_finite() || may_tie(x) {
        out.extend_from_slice(format!("{x}").as_bytes());
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(x).as_bytes();
    // zmij (1.0) writes an exponent only outside 1e-5 ≤ |x| < 1e16, and no integers reach it
    // here, so inside that range its text is `Display`'s. The proptests below compare with
    // `Display` across every magnitude, so a zmij that wrote otherwise would fail them.
    if (1e-5..1e15).contains(&x.abs()) || !s.contains(&b'e') {
        out.extend_from_slice(s);
        return;
    }
    if let Some(e) = s.iter().rposition(|&b| b == b'e') {
        let exp = parse_exp(&s[e + 1..]);
        let (neg, mant) = match s[..e].split_first() {
            Some((b'-', rest)) => (true, rest),
            _ => (false, &s[..e]),
        };
        // `d.ddd` or `d` with d ≠ 0 (zmij's exponent form): 0.000ddd… for a negative exponent.
        if exp < 0 && -exp as usize <= ZEROS.len() && mant.first().is_some_and(|&d| d != b'0') {
            if neg {
                out.push(b'-');
            }
            out.extend_from_slice(b"0.");
            out.extend_from_slice(&ZEROS[..(-exp - 1) as usize]);
            out.push(mant[0]);
            if mant.len() > 2 && mant[1] == b'.' {
                out.extend_from_slice(&mant[2..]);
            }
            return;
        }
    }
    push_general(out, s);
}

/// 2⁵³: integers below it are exact in `f64` and `i64`.
const EXACT_INT_MAX: f64 = 9_007_199_254_740_992.0;

/// Zeros after the decimal point of the smallest numbers (5e-324 has 323).
const ZEROS: [u8; 324] = [b'0'; 324];

/// The `Display` layout of any text zmij writes: the digits, and the decimal point placed
/// among them by the exponent.
fn push_general(out: &mut Vec<u8>, s: &[u8]) {
    let (neg, s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, s),
    };
    let (mant, exp) = match s.iter().position(|&b| b == b'e' || b == b'E') {
        Some(i) => (&s[..i], parse_exp(&s[i + 1..])),
        None => (s, 0),
    };
    let (int, frac) = match mant.iter().position(|&b| b == b'.') {
        Some(i) => (&mant[..i], &mant[i + 1..]),
        None => (mant, &mant[mant.len()..]),
    };
    // The digits, and where the decimal point falls among them.
    let mut digits = [0u8; 40];
    let mut n = 0;
    let mut point = int.len() as i32 + exp;
    for &d in int.iter().chain(frac) {
        if n == 0 && d == b'0' {
            point -= 1; // a leading zero
        } else if n < digits.len() {
            digits[n] = d;
            n += 1;
        }
    }
    while n > 0 && digits[n - 1] == b'0' {
        n -= 1;
    }
    if neg {
        out.push(b'-');
    }
    let d = &digits[..n];
    if d.is_empty() {
        out.push(b'0');
    } else if point <= 0 {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', point.unsigned_abs() as usize));
        out.extend_from_slice(d);
    } else if point as usize >= n {
        out.extend_from_slice(d);
        out.extend(std::iter::repeat_n(b'0', point as usize - n));
    } else {
        let (a, b) = d.split_at(point as usize);
        out.extend_from_slice(a);
        out.push(b'.');
        out.extend_from_slice(b);
    }
}

/// Appends the text `format!("{x:.D$}")` writes (`D` ≤ 9 places): the exact binary value
/// rounded to `decimals` places, ties to even, the sign kept (`-0.000000`). Exact integer
/// arithmetic for |x| < 1e15; `format!` itself beyond, and for NaN and infinities.
pub fn push_fixed<const D: usize>(out: &mut String, x: f64) {
    use std::fmt::Write;
    if D > 9 || !x.is_finite() || x.abs() >= 1e15 {
        let _ = write!(out, "{x:.D$}");
        return;
    }
    // |x| = m·2^e exactly, m < 2⁵³; below 1e15 < 2⁵⁰ the exponent is negative.
    let (m, e) = mantissa_exponent(x);
    let scale = 10u128.pow(D as u32);
    let n = u128::from(m) * scale; // < 2⁸³
    let k = -e; // ≥ 3
    let q = if k >= 128 {
        0 // n / 2^k < 2⁻⁴⁵: rounds to zero
    } else {
        let (q, rem, half) = (n >> k, n & ((1u128 << k) - 1), 1u128 << (k - 1));
        q + u128::from(rem > half || (rem == half && q & 1 == 1))
    };
    // Whole part and `D` digits of fraction; the whole part is below 1e15.
    let (whole, mut frac) = match u64::try_from(q) {
        Ok(q) => (q / scale as u64, q % scale as u64), // the common case: 64-bit division
        Err(_) => ((q / scale) as u64, (q % scale) as u64),
    };
    let mut b = [b'0'; 32];
    let mut i = b.len();
    for _ in 0..D {
        i -= 1;
        b[i] = b'0' + (frac % 10) as u8;
        frac /= 10;
    }
    if D > 0 {
        i -= 1;
        b[i] = b'.';
    }
    let mut whole_digits = itoa::Buffer::new();
    let w = whole_digits.format(whole).as_bytes();
    i -= w.len();
    b[i..i + w.len()].copy_from_slice(w);
    if x.is_sign_negative() {
        i -= 1;
        b[i] = b'-';
    }
    out.push_str(std::str::from_utf8(&b[i..]).unwrap_or("0"));
}

/// `(m, e)` with |x| = m·2^e exactly and m < 2⁵³ (finite `x`).
fn mantissa_exponent(x: f64) -> (u64, i32) {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1 << 52) - 1);
    if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1 << 52), biased - 1075)
    }
}

/// Whether the shortest digits of `x` could be a tie between two neighbours (`x` exactly half
/// way between them), where `zmij` rounds half to even and `Display` does not: only numbers
/// whose exact decimal expansion has at most 18 significant digits. Nonzero finite `x` is
/// m·2^e with m odd; for e < 0 its expansion has as many significant digits as m·5^(−e), at
/// least 19 when −e ≥ 26; for e ≥ 0 it is an integer, exact in 16 digits below 2^53.
fn may_tie(x: f64) -> bool {
    let (m, e) = mantissa_exponent(x);
    let tz = m.trailing_zeros() as i32;
    let e = e + tz;
    if e >= 0 {
        x.abs() >= EXACT_INT_MAX
    } else {
        e > -26
    }
}

/// The exponent after `e` (optional sign, decimal digits).
fn parse_exp(s: &[u8]) -> i32 {
    let (neg, digits) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, s),
    };
    let v = digits
        .iter()
        .fold(0i32, |v, &d| v * 10 + i32::from(d.wrapping_sub(b'0')));
    if neg {
        -v
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::push_f64;
    use proptest::prelude::*;

    fn text(x: f64) -> String {
        let mut v = Vec::new();
        push_f64(&mut v, x);
        String::from_utf8(v).expect("ascii")
    }

    #[test]
    fn edge_values_match_display() {
        for x in [
            0.0,
            -0.0,
            1.0,
            8.0,
            -8.5,
            0.1,
            1e-10,
            3.0341050047454008e-5,
            1e21,
            1e22,
            123456789012345680000.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            3308.182558504777,
            100.0,
            -3.0,
            9_007_199_254_740_991.0,
            9_007_199_254_740_992.0,
            1e-5,
            9.99e-6,
            -1e-7,
            1.5e-300,
            -2.5e-310,
            0.5,
        ] {
            assert_eq!(text(x), format!("{x}"), "{x:e}");
        }
    }

    fn fixed(x: f64, d: usize) -> String {
        let mut s = String::new();
        match d {
            0 => super::push_fixed::<0>(&mut s, x),
            1 => super::push_fixed::<1>(&mut s, x),
            2 => super::push_fixed::<2>(&mut s, x),
            3 => super::push_fixed::<3>(&mut s, x),
            4 => super::push_fixed::<4>(&mut s, x),
            5 => super::push_fixed::<5>(&mut s, x),
            6 => super::push_fixed::<6>(&mut s, x),
            7 => super::push_fixed::<7>(&mut s, x),
            8 => super::push_fixed::<8>(&mut s, x),
            9 => super::push_fixed::<9>(&mut s, x),
            _ => super::push_fixed::<12>(&mut s, x),
        }
        s
    }

    #[test]
    fn fixed_edge_values_match_format() {
        for x in [
            0.0,
            -0.0,
            0.25,
            0.75,
            0.125,
            0.375,
            0.5,
            1.5,
            2.5,
            -2.5,
            -1e-9,
            5e-7,
            2.5e-6,
            1e-10,
            9.81,
            -9.81,
            0.001,
            123456.7890125,
            999999.9999995,
            1e15,
            -1e16,
            5e-324,
            f64::NAN,
            f64::INFINITY,
            0.0000005,
            1.0000005,
            4503599627370495.5,
        ] {
            for d in [0, 1, 2, 6, 9, 12] {
                assert_eq!(fixed(x, d), format!("{x:.d$}"), "{x:e} to {d} places");
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]
        #[test]
        fn fixed_matches_format_for_any_bit_pattern(bits in any::<u64>(), d in 0usize..=9) {
            let x = f64::from_bits(bits);
            prop_assert_eq!(fixed(x, d), format!("{x:.d$}"));
        }

        #[test]
        fn fixed_matches_format_for_ordinary_magnitudes(x in -1e4f64..1e4, e in -12i32..6, d in 0usize..=9) {
            let x = x * 10f64.powi(e);
            prop_assert_eq!(fixed(x, d), format!("{x:.d$}"));
            // Values on a tie: k/2·10^-d exactly representable for small k.
            let tie = (x * 10f64.powi(d as i32)).trunc() + 0.5;
            let t = tie / 10f64.powi(d as i32);
            prop_assert_eq!(fixed(t, d), format!("{t:.d$}"));
        }

        #[test]
        fn any_bit_pattern_matches_display(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            prop_assert_eq!(text(x), format!("{}", x));
        }

        #[test]
        fn ordinary_magnitudes_match_display(x in -1e6f64..1e6) {
            prop_assert_eq!(text(x), format!("{}", x));
        }

        #[test]
        fn small_magnitudes_match_display(x in -1e-4f64..1e-4, scale in -320i32..0) {
            let x = x * 10f64.powi(scale);
            prop_assert_eq!(text(x), format!("{}", x));
        }

        #[test]
        fn integers_match_display(i in any::<i64>(), shift in 0u32..64) {
            let x = (i >> shift) as f64;
            prop_assert_eq!(text(x), format!("{}", x));
            prop_assert_eq!(text(x + 0.5), format!("{}", x + 0.5));
        }
    }
}
