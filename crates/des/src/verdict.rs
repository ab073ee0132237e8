//! Three-valued verdicts (see `STYLE.md`, after kani): a property *holds*, is *violated* with a
//! witness, or is *unknown* with the reason (a bound was hit, a construct is unsupported).

use serde::Serialize;

/// The outcome of checking one property.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "verdict", content = "detail", rename_all = "lowercase")]
pub enum Verdict<W> {
    /// The property holds.
    Holds,
    /// The property is violated; the witness shows how.
    Violated(W),
    /// The property could not be decided; the string says why.
    Unknown(String),
}

impl<W> Verdict<W> {
    /// Whether the verdict is [`Verdict::Holds`].
    pub fn holds(&self) -> bool {
        matches!(self, Verdict::Holds)
    }

    /// Whether the verdict is [`Verdict::Violated`].
    pub fn is_violated(&self) -> bool {
        matches!(self, Verdict::Violated(_))
    }

    /// The witness of a violation.
    pub fn witness(&self) -> Option<&W> {
        match self {
            Verdict::Violated(w) => Some(w),
            _ => None,
        }
    }

    /// The word used in reports: `holds`, `violated` or `unknown`.
    pub fn word(&self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Violated(_) => "violated",
            Verdict::Unknown(_) => "unknown",
        }
    }

    /// Maps the witness.
    pub fn map<V>(self, f: impl FnOnce(W) -> V) -> Verdict<V> {
        match self {
            Verdict::Holds => Verdict::Holds,
            Verdict::Violated(w) => Verdict::Violated(f(w)),
            Verdict::Unknown(r) => Verdict::Unknown(r),
        }
    }
}
