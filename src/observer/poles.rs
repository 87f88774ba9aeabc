//! Requested poles of A − LC: real poles and complex conjugate pairs with exact rational real
//! and imaginary parts, and the real characteristic polynomial they define.
//!
//! A pole is written `"re"` (real) or `"re+imi"` / `"re-imi"` (complex), each part an exact
//! decimal or fraction as everywhere in a spec (`docs/spec-format.md` §3): `"-200"`,
//! `"-6.35+3.7i"`, `"-127/20-37/10i"`, `"-1e-3+2e-1i"`. A list of poles is valid when every
//! complex pole comes with its conjugate, the same number of times ([`pole_polynomial`]).

use crate::exact::{parse_rational, rational_to_decimal, rational_to_string, Poly, Rational};
use std::collections::BTreeMap;
use std::fmt;
use thiserror::Error;

/// One requested pole re + im·i, exact. `im = 0` is a real pole.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Pole {
    /// Real part.
    pub re: Rational,
    /// Imaginary part (0 for a real pole).
    pub im: Rational,
}

/// Why a pole or a list of poles is rejected.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum PoleError {
    /// The text is not `re`, `re+imi` or `re-imi` with exact numbers.
    #[error("`{text}` is not a pole: {why} (write \"re\", \"re+imi\" or \"re-imi\", e.g. \"-6.35+3.7i\")")]
    Syntax {
        /// The text as written.
        text: String,
        /// What is wrong with it.
        why: String,
    },
    /// A complex pole whose conjugate is missing (or present fewer times).
    #[error(
        "complex pole {pole} has no conjugate {} to pair with (a real A − LC has conjugate pairs)",
        pole.conjugate()
    )]
    Unpaired {
        /// The pole.
        pole: Box<Pole>,
    },
}

impl Pole {
    /// The real pole `re`.
    pub fn real(re: Rational) -> Self {
        Pole {
            re,
            im: Rational::new(),
        }
    }

    /// The pole re + im·i.
    pub fn complex(re: Rational, im: Rational) -> Self {
        Pole { re, im }
    }

    /// `true` when im = 0.
    pub fn is_real(&self) -> bool {
        self.im == 0
    }

    /// The conjugate re − im·i.
    pub fn conjugate(&self) -> Self {
        Pole {
            re: self.re.clone(),
            im: Rational::from(-&self.im),
        }
    }

    /// |λ|² = re² + im², exactly.
    pub fn modulus_squared(&self) -> Rational {
        Rational::from(&self.re * &self.re) + Rational::from(&self.im * &self.im)
    }

    /// Parses `re`, `re+imi` or `re-imi` exactly (spaces anywhere are ignored). A zero
    /// imaginary part is rejected: a real pole is written without one.
    pub fn parse(text: &str) -> Result<Self, PoleError> {
        let syntax = |why: &str| PoleError::Syntax {
            text: text.to_owned(),
            why: why.to_owned(),
        };
        let t: String = text.chars().filter(|c| !c.is_whitespace()).collect();
        let number = |part: &str, what: &str| {
            parse_rational(part).map_err(|e| syntax(&format!("{what}: {e}")))
        };
        let Some(body) = t.strip_suffix('i') else {
            return Ok(Pole::real(number(&t, "real pole")?));
        };
        let split = split_point(body).ok_or_else(|| {
            syntax("a complex pole needs a real part, then + or - and the imaginary part")
        })?;
        let (re, im) = body.split_at(split);
        let negative = im.starts_with('-');
        let magnitude = &im[1..];
        if magnitude.is_empty() || magnitude.starts_with(['+', '-']) {
            return Err(syntax("the imaginary part needs digits after its sign"));
        }
        let im = number(magnitude, "imaginary part")?;
        if im == 0 {
            return Err(syntax(
                "the imaginary part is 0: write a real pole as a number",
            ));
        }
        let im = if negative { -im } else { im };
        Ok(Pole::complex(number(re, "real part")?, im))
    }

    /// A decimal rendering with `digits` significant digits per part, for humans only.
    pub fn to_decimal(&self, digits: u32) -> String {
        self.render(|q| rational_to_decimal(q, digits))
    }

    fn render(&self, num: impl Fn(&Rational) -> String) -> String {
        if self.is_real() {
            return num(&self.re);
        }
        let sign = if self.im > 0 { '+' } else { '-' };
        format!(
            "{}{sign}{}i",
            num(&self.re),
            num(&Rational::from(self.im.abs_ref()))
        )
    }
}

/// The index of the sign that starts the imaginary part of `body` (the text without its final
/// `i`): the last `+` or `-` that is not the leading sign, not an exponent's sign and not
/// right after another sign.
fn split_point(body: &str) -> Option<usize> {
    let bytes = body.as_bytes();
    (1..bytes.len()).rev().find(|&k| {
        matches!(bytes[k], b'+' | b'-') && !matches!(bytes[k - 1], b'e' | b'E' | b'+' | b'-')
    })
}

impl fmt::Display for Pole {
    /// The exact text form, `p/q` parts (`"-127/20+37/10i"`; a real pole as
    /// [`rational_to_string`]), read back by [`Pole::parse`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(rational_to_string))
    }
}

/// The real polynomial ∏ᵢ (s − pᵢ) of a list of poles, expanded exactly (constant first).
///
/// The list must be closed under conjugation with multiplicities (checked exactly; otherwise
/// [`PoleError::Unpaired`]). Then each pair a ± bi contributes the real factor
/// (s − a − bi)(s − a + bi) = s² − 2as + a² + b², each real pole the factor s − a, and the
/// product of these real factors is ∏ᵢ (s − pᵢ) over ℂ, so it has rational coefficients and
/// degree = the number of poles.
pub fn pole_polynomial(poles: &[Pole]) -> Result<Poly, PoleError> {
    // Multiplicity of each upper pole a + bi (b > 0) minus that of its conjugate.
    let mut balance: BTreeMap<Pole, i64> = BTreeMap::new();
    for p in poles {
        if p.im > 0 {
            *balance.entry(p.clone()).or_insert(0) += 1;
        } else if p.im < 0 {
            *balance.entry(p.conjugate()).or_insert(0) -= 1;
        }
    }
    if let Some((upper, count)) = balance.iter().find(|(_, c)| **c != 0) {
        let pole = if *count > 0 {
            upper.clone()
        } else {
            upper.conjugate()
        };
        return Err(PoleError::Unpaired {
            pole: Box::new(pole),
        });
    }
    let reals: Vec<Rational> = poles
        .iter()
        .filter(|p| p.is_real())
        .map(|p| p.re.clone())
        .collect();
    let mut poly = Poly::from_roots(&reals);
    for p in poles.iter().filter(|p| p.im > 0) {
        let quadratic = [
            p.modulus_squared(),
            Rational::from(-2 * &p.re),
            Rational::from(1),
        ];
        poly = multiply(&poly, &quadratic);
    }
    Ok(poly)
}

/// The product of `p` and the polynomial with coefficients `q` (constant first), exactly.
fn multiply(p: &Poly, q: &[Rational]) -> Poly {
    let mut out = vec![Rational::new(); p.coeffs.len() + q.len() - 1];
    for (i, a) in p.coeffs.iter().enumerate() {
        for (j, b) in q.iter().enumerate() {
            out[i + j] += Rational::from(a * b);
        }
    }
    Poly { coeffs: out }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(s: &str) -> Rational {
        parse_rational(s).expect("literal")
    }

    #[test]
    fn parse_and_display_round_trip() {
        let cases = [
            ("-200", Pole::real(q("-200")), "-200"),
            (
                "-6.35+3.7i",
                Pole::complex(q("-6.35"), q("3.7")),
                "-127/20+37/10i",
            ),
            (
                "-6.35 - 3.7i",
                Pole::complex(q("-6.35"), q("-3.7")),
                "-127/20-37/10i",
            ),
            (
                "-1e-3+2e-1i",
                Pole::complex(q("-0.001"), q("0.2")),
                "-1/1000+1/5i",
            ),
            (
                "-1/3-1/7i",
                Pole::complex(q("-1/3"), q("-1/7")),
                "-1/3-1/7i",
            ),
            ("2E+1-1i", Pole::complex(q("20"), q("-1")), "20-1i"),
        ];
        for (text, pole, exact) in cases {
            let p = Pole::parse(text).expect(text);
            assert_eq!(p, pole, "{text}");
            assert_eq!(p.to_string(), exact);
            assert_eq!(Pole::parse(&p.to_string()).expect("round trip"), p);
        }
        assert_eq!(
            Pole::complex(q("-6.35"), q("3.7")).to_decimal(4),
            "-6.35+3.7i"
        );
    }

    #[test]
    fn bad_syntax_is_refused_with_the_reason() {
        for (text, needle) in [
            ("3.7i", "needs a real part"),
            ("-6.35+3.7j", "real pole"),
            ("-6.35+i", "digits after its sign"),
            ("-6.35+-3i", "digits after its sign"),
            ("-6.35+0i", "imaginary part is 0"),
            ("-6.35+x3i", "imaginary part"),
            ("--6+3i", "real part"),
            ("", "real pole"),
        ] {
            let e = Pole::parse(text).expect_err(text).to_string();
            assert!(e.contains(needle) && e.contains("re+imi"), "{text}: {e}");
        }
    }

    #[test]
    fn the_polynomial_of_a_pair_is_real_and_unpaired_poles_are_refused() {
        let pair = [
            Pole::parse("-1+2i").unwrap(),
            Pole::parse("-3").unwrap(),
            Pole::parse("-1-2i").unwrap(),
        ];
        // (s² + 2s + 5)(s + 3) = s³ + 5s² + 11s + 15.
        let p = pole_polynomial(&pair).unwrap();
        let want: Vec<Rational> = [15, 11, 5, 1].iter().map(|&k| Rational::from(k)).collect();
        assert_eq!(p.coeffs, want);
        let lonely = [Pole::parse("-1+2i").unwrap(), Pole::parse("-1+2i").unwrap()];
        let e = pole_polynomial(&lonely).unwrap_err();
        assert_eq!(
            e,
            PoleError::Unpaired {
                pole: Box::new(Pole::parse("-1+2i").unwrap()),
            }
        );
        // A pair whose multiplicities differ is unpaired as well.
        let twice = [
            Pole::parse("-1+2i").unwrap(),
            Pole::parse("-1+2i").unwrap(),
            Pole::parse("-1-2i").unwrap(),
        ];
        assert!(pole_polynomial(&twice).is_err());
        let mismatched = [Pole::parse("-1+2i").unwrap(), Pole::parse("-2-2i").unwrap()];
        assert!(pole_polynomial(&mismatched).is_err());
    }
}
