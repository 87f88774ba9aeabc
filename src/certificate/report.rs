//! What a re-verification reports: one [`Check`] per identity, witness and claim, and the
//! [`Conclusion`].

use serde::{Deserialize, Serialize};

/// Why a certificate could not be read (as opposed to a claim that fails to check).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CertificateError {
    /// Not JSON of the format, a field missing or of the wrong type, a number that does not
    /// parse, or inputs of the wrong shape.
    #[error("malformed certificate: {0}")]
    Malformed(String),
    /// Not a gtrack certificate of a known version or kind.
    #[error("unsupported certificate: {0}")]
    Unsupported(String),
}

/// The top-level verdict of a certificate document (`"verdict"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum DocumentVerdict {
    /// `certified`: every claim of the document is certified (or does not apply) and the
    /// envelope is certified.
    Certified,
    /// `not_certified`: otherwise.
    NotCertified,
}

impl DocumentVerdict {
    /// `Certified` exactly when `all_certified`.
    pub fn of(all_certified: bool) -> Self {
        if all_certified {
            DocumentVerdict::Certified
        } else {
            DocumentVerdict::NotCertified
        }
    }

    /// The name as written in certificates.
    pub fn as_str(self) -> &'static str {
        match self {
            DocumentVerdict::Certified => "certified",
            DocumentVerdict::NotCertified => "not_certified",
        }
    }
}

impl std::fmt::Display for DocumentVerdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

/// Whether one re-verification check passed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum CheckOutcome {
    /// The stored number, witness or text is the re-derived one.
    Passed,
    /// It is not (or a stored witness does not satisfy the identity it must).
    Failed,
}

/// One check of a re-verification: what was checked, whether it passed, and what was compared.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Check {
    /// What was checked: `input_sha256`, a witness (`R`, `hurwitz_v`, …), a claim name.
    pub name: &'static str,
    /// Passed or failed.
    pub outcome: CheckOutcome,
    /// What was compared (the identity, the regenerated detail, or the mismatch).
    pub detail: String,
}

impl Check {
    /// `true` when the check passed.
    pub fn passed(&self) -> bool {
        self.outcome == CheckOutcome::Passed
    }
}

/// What a re-verification concludes about a document.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Conclusion {
    /// Every check passed and the document states `certified`.
    Verified,
    /// Every check passed, and the document (consistently) states `not_certified`.
    ConsistentNotCertified,
    /// Some check failed.
    Rejected,
}

/// The outcome of re-verifying a certificate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VerifyReport {
    /// One line per check, in the order they ran.
    pub checks: Vec<Check>,
    /// The document's top-level verdict as stated.
    pub stated: Option<DocumentVerdict>,
}

impl VerifyReport {
    /// `true` when there is at least one check and every check passed.
    pub fn ok(&self) -> bool {
        !self.checks.is_empty() && self.checks.iter().all(Check::passed)
    }

    /// The names of the checks that failed, in the order they ran (empty when all passed).
    pub fn failed(&self) -> Vec<&'static str> {
        self.checks
            .iter()
            .filter(|c| !c.passed())
            .map(|c| c.name)
            .collect()
    }

    /// Verified, consistent but not certified, or rejected.
    pub fn conclusion(&self) -> Conclusion {
        match (self.ok(), self.stated) {
            (true, Some(DocumentVerdict::Certified)) => Conclusion::Verified,
            (true, _) => Conclusion::ConsistentNotCertified,
            (false, _) => Conclusion::Rejected,
        }
    }

    /// Records one check.
    pub(crate) fn push(&mut self, name: &'static str, passed: bool, detail: impl Into<String>) {
        self.checks.push(Check {
            name,
            outcome: if passed {
                CheckOutcome::Passed
            } else {
                CheckOutcome::Failed
            },
            detail: detail.into(),
        });
    }
}
