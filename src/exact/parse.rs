//! Exact parsing of decimal and fraction strings into rationals.
//!
//! `"0.2"` is exactly 1/5, never the binary64 value nearest to 0.2 (docs/design.md §1). Accepted
//! forms: an optional sign, digits with an optional decimal point, an optional exponent
//! (`e`/`E`, optional sign, digits), or a fraction `p/q` of two integers with `q ≠ 0`.
//! Surrounding whitespace and `_` digit separators are not accepted: a spec value is either a
//! number or an error that names the text.

use rug::{Integer, Rational};
use thiserror::Error;

/// Why a string is not an exact number.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum ParseError {
    /// The text is not of the accepted forms.
    #[error("`{text}` is not an exact decimal or fraction ({why})")]
    Malformed {
        /// The offending text.
        text: String,
        /// What was wrong with it.
        why: &'static str,
    },
    /// A fraction with zero denominator.
    #[error("`{text}` has a zero denominator")]
    ZeroDenominator {
        /// The offending text.
        text: String,
    },
    /// An exponent too large to expand exactly.
    #[error("`{text}` has an exponent beyond ±{max}", max = MAX_EXPONENT)]
    ExponentTooLarge {
        /// The offending text.
        text: String,
    },
}

/// Largest decimal exponent accepted; larger ones would build huge integers for no purpose.
pub const MAX_EXPONENT: i64 = 4096;

/// Parses `text` exactly.
///
/// The returned rational equals the number written, with no rounding.
///
/// ```
/// use gtrack::exact::parse_rational;
/// use rug::Rational;
/// assert_eq!(parse_rational("0.2").unwrap(), Rational::from((1, 5)));
/// assert_eq!(parse_rational("-1.5e-3").unwrap(), Rational::from((-3, 2000)));
/// assert_eq!(parse_rational("22/7").unwrap(), Rational::from((22, 7)));
/// assert!(parse_rational("0.2x").is_err());
/// ```
pub fn parse_rational(text: &str) -> Result<Rational, ParseError> {
    let malformed = |why| ParseError::Malformed {
        text: text.to_owned(),
        why,
    };
    if text.is_empty() {
        return Err(malformed("empty"));
    }
    if let Some((num, den)) = text.split_once('/') {
        let n = parse_integer(num).ok_or_else(|| malformed("numerator is not an integer"))?;
        let d = parse_integer(den).ok_or_else(|| malformed("denominator is not an integer"))?;
        if d == 0 {
            return Err(ParseError::ZeroDenominator {
                text: text.to_owned(),
            });
        }
        return Ok(Rational::from((n, d)));
    }
    let (negative, rest) = match text.as_bytes()[0] {
        b'-' => (true, &text[1..]),
        b'+' => (false, &text[1..]),
        _ => (false, text),
    };
    let (mantissa, exponent) = match rest.find(['e', 'E']) {
        Some(pos) => (&rest[..pos], Some(&rest[pos + 1..])),
        None => (rest, None),
    };
    let (int_part, frac_part) = match mantissa.split_once('.') {
        Some((i, f)) => (i, f),
        None => (mantissa, ""),
    };
    if int_part.is_empty() && frac_part.is_empty() {
        return Err(malformed("no digits"));
    }
    if !int_part.bytes().all(|b| b.is_ascii_digit())
        || !frac_part.bytes().all(|b| b.is_ascii_digit())
    {
        return Err(malformed("unexpected character"));
    }
    let mut exp: i64 = match exponent {
        None => 0,
        Some(e) => {
            let digits = e.strip_prefix(['+', '-']).unwrap_or(e);
            if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
                return Err(malformed("bad exponent"));
            }
            if digits.len() > 6 {
                return Err(ParseError::ExponentTooLarge {
                    text: text.to_owned(),
                });
            }
            e.parse::<i64>().map_err(|_| malformed("bad exponent"))?
        }
    };
    let digits = format!("{int_part}{frac_part}");
    let mut value = Integer::from_str_radix(&digits, 10).map_err(|_| malformed("no digits"))?;
    exp -= frac_part.len() as i64;
    if exp.abs() > MAX_EXPONENT + frac_part.len() as i64 {
        return Err(ParseError::ExponentTooLarge {
            text: text.to_owned(),
        });
    }
    if negative {
        value = -value;
    }

    let scale = Integer::from(Integer::u_pow_u(10, exp.unsigned_abs() as u32));
    Ok(if exp >= 0 {
        Rational::from(value * scale)
    } else {
        Rational::from((value, scale))
    })
}

fn parse_integer(text: &str) -> Option<Integer> {
    let digits = text.strip_prefix(['+', '-']).unwrap_or(text);
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Integer::from_str_radix(text.strip_prefix('+').unwrap_or(text), 10).ok()
}

/// The exact rational value of a finite binary64 number (every finite `f64` is a dyadic
/// rational). Returns `None` for NaN and infinities.
pub fn rational_from_f64(x: f64) -> Option<Rational> {
    Rational::from_f64(x)
}

/// Formats a rational as `p/q` (or `p` when integral): the canonical exact text form used in
/// certificates, parsed back by [`parse_rational`].
pub fn rational_to_string(q: &Rational) -> String {
    if *q.denom() == 1 {
        q.numer().to_string()
    } else {
        format!("{}/{}", q.numer(), q.denom())
    }
}

/// A decimal rendering of `q` with `digits` significant digits, for humans only (rounded to
/// nearest; never parsed back as a certified value).
pub fn rational_to_decimal(q: &Rational, digits: u32) -> String {
    let f = rug::Float::with_val(64 + 4 * digits, q);
    let s = f.to_string_radix(10, Some(digits as usize));
    tidy_float_string(&s)
}

fn tidy_float_string(s: &str) -> String {
    // rug renders e.g. "1.0000000e0" / "-2.5000e-3"; drop trailing zeros and a zero exponent.
    let (mant, exp) = match s.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (s, 0),
    };
    let mant = if mant.contains('.') {
        mant.trim_end_matches('0').trim_end_matches('.')
    } else {
        mant
    };
    if exp == 0 {
        mant.to_owned()
    } else {
        format!("{mant}e{exp}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64, d: i64) -> Rational {
        Rational::from((n, d))
    }

    #[test]
    fn decimals_are_exact() {
        assert_eq!(parse_rational("0.2").unwrap(), q(1, 5));
        assert_eq!(parse_rational("-0.2").unwrap(), q(-1, 5));
        assert_eq!(parse_rational("+3").unwrap(), q(3, 1));
        assert_eq!(parse_rational(".5").unwrap(), q(1, 2));
        assert_eq!(parse_rational("5.").unwrap(), q(5, 1));
        assert_eq!(parse_rational("1e3").unwrap(), q(1000, 1));
        assert_eq!(parse_rational("1.25E-2").unwrap(), q(1, 80));
        assert_eq!(parse_rational("-1.5e-3").unwrap(), q(-3, 2000));
        assert_eq!(parse_rational("7.47").unwrap(), q(747, 100));
    }

    #[test]
    fn fractions() {
        assert_eq!(parse_rational("3/-6").unwrap(), q(-1, 2));
        assert!(matches!(
            parse_rational("1/0"),
            Err(ParseError::ZeroDenominator { .. })
        ));
    }

    #[test]
    fn garbage_names_the_text() {
        for bad in [
            "", "-", ".", "e5", "1e", "1e+", "0.2.3", "abc", "1,5", " 1", "nan", "inf", "1/2/3",
            "1.5/2",
        ] {
            match parse_rational(bad) {
                Err(e) => assert!(e.to_string().contains(&format!("`{bad}`")), "{e}"),
                Ok(v) => panic!("{bad:?} parsed as {v}"),
            }
        }
        assert!(matches!(
            parse_rational("1e9999999"),
            Err(ParseError::ExponentTooLarge { .. })
        ));
    }

    #[test]
    fn text_round_trip() {
        for s in ["0", "-7/3", "1/5", "150"] {
            let v = parse_rational(s).unwrap();
            assert_eq!(parse_rational(&rational_to_string(&v)).unwrap(), v);
        }
        assert_eq!(rational_to_decimal(&q(1, 8), 6), "1.25e-1");
    }

    #[test]
    fn f64_is_dyadic_not_decimal() {
        // 0.1 in binary64 is not 1/10: the reason decimals are parsed exactly.
        assert_ne!(rational_from_f64(0.1).unwrap(), q(1, 10));
        assert!(rational_from_f64(f64::NAN).is_none());
    }
}
