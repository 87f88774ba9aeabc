//! Three-valued outcomes of a check: certified, refuted (with the refutation), or inconclusive.
//!
//! A check never answers with a bare `bool`: it either *certifies* a claim and hands back the
//! witness that proves it, *refutes* it with a witness that disproves it, or says it could not
//! decide and why. Only [`Verdict::Certified`] may be reported as "certified".

use std::fmt;

/// The outcome of a check: `C` is the certificate carried on success, `R` the refutation witness.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Verdict<C, R> {
    /// The claim holds; `C` is the witness that proves it.
    Certified(C),
    /// The claim is false; `R` is the witness that disproves it.
    Refuted(R),
    /// The check could not decide; the reason says why, with the numbers.
    Inconclusive {
        /// Why no decision was reached.
        reason: String,
    },
}

impl<C, R> Verdict<C, R> {
    /// `true` only for [`Verdict::Certified`].
    pub fn is_certified(&self) -> bool {
        matches!(self, Verdict::Certified(_))
    }

    /// `true` only for [`Verdict::Refuted`].
    pub fn is_refuted(&self) -> bool {
        matches!(self, Verdict::Refuted(_))
    }

    /// The certificate, if certified.
    pub fn certificate(&self) -> Option<&C> {
        match self {
            Verdict::Certified(c) => Some(c),
            _ => None,
        }
    }

    /// The refutation witness, if refuted.
    pub fn refutation(&self) -> Option<&R> {
        match self {
            Verdict::Refuted(r) => Some(r),
            _ => None,
        }
    }

    /// A one-word label: `certified`, `refuted` or `inconclusive`.
    pub fn label(&self) -> VerdictLabel {
        match self {
            Verdict::Certified(_) => VerdictLabel::Certified,
            Verdict::Refuted(_) => VerdictLabel::Refuted,
            Verdict::Inconclusive { .. } => VerdictLabel::Inconclusive,
        }
    }
}

/// The kind of a [`Verdict`], without its payload (for summaries and JSON).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum VerdictLabel {
    /// See [`Verdict::Certified`].
    Certified,
    /// See [`Verdict::Refuted`].
    Refuted,
    /// See [`Verdict::Inconclusive`].
    Inconclusive,
    /// A claim that does not apply to this input (not requested, or nothing to check: e.g.
    /// the Metzler transform of a gain with a complex spectrum when none was given), with the
    /// reason in its detail. It neither certifies nor refutes anything, and a certificate whose
    /// envelope is certified by another claim stays certified.
    NotAvailable,
}

impl fmt::Display for VerdictLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            VerdictLabel::Certified => "certified",
            VerdictLabel::Refuted => "refuted",
            VerdictLabel::Inconclusive => "inconclusive",
            VerdictLabel::NotAvailable => "not_available",
        })
    }
}
