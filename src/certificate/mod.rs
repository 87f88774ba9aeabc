//! Versioned JSON certificates (format v2, `docs/certificate-format.md`) and their independent
//! checker (`proofs/checker.md`).
//!
//! A certificate holds the inputs as exact strings, every witness (L, G, R, E, v, Z(0), the
//! exact widths, the sampled-data invariant Ŵ_Z, the error-hull record, the LMI claim or its
//! refutation with δ and x), the claims with their verdicts and detail texts, the SHA-256 of
//! the canonical input JSON and a seal over the whole file. [`observer_certificate`] builds it
//! from a [`crate::observer::Certification`]; [`verify`] re-checks it from the inputs and
//! witnesses alone, in the exact and interval layers, without any proposer or solver, and
//! regenerates every claim's verdict and detail text from the checked numbers.

mod check;
mod format;
mod report;
mod tube;
mod write;

pub use check::verify;
pub use format::{
    document_hash, input_hash, parse_document, seal, BoundsText, BoxText, ClaimText, DerivedText,
    Inputs, LmiDecisionText, LmiInputs, LmiText, MatText, ObserverDocument, ProposedG,
    ReferenceDocument, Witnesses, FORMAT, SEAL, VERSION,
};
pub use report::{
    CertificateError, Check, CheckOutcome, Conclusion, DocumentVerdict, VerifyReport,
};
pub use tube::{
    tube_certificate, FailureText, ReferenceText, RefusedScale, ScenarioText, TubeDocument,
    TubeInputs,
};
pub use write::{inputs_json, observer_certificate, observer_document, reference_certificate};
