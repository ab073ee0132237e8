//! Three-valued verdicts (see `STYLE.md`, after kani): a property *holds*, is *violated* with a
//! witness, or is *unknown* with the reason (a bound was hit, a construct is unsupported).

use serde::ser::{Serialize, SerializeStruct, Serializer};

/// The outcome of checking one property.
///
/// It serializes in the project's JSON convention (issue 2, DESIGN.md section 8):
/// `{"verdict": "holds" | "violated" | "unknown", "witness": W or null, "reason": string or null}`.
#[derive(Clone, Debug, PartialEq, Eq)]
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

impl<W: Serialize> Serialize for Verdict<W> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut out = serializer.serialize_struct("Verdict", 3)?;
        out.serialize_field("verdict", self.word())?;
        out.serialize_field("witness", &self.witness())?;
        let reason = match self {
            Verdict::Unknown(r) => Some(r.as_str()),
            _ => None,
        };
        out.serialize_field("reason", &reason)?;
        out.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serializes_in_the_project_convention() {
        let v: Verdict<Vec<&str>> = Verdict::Violated(vec!["a", "b"]);
        assert_eq!(
            serde_json::to_string(&v).unwrap(),
            r#"{"verdict":"violated","witness":["a","b"],"reason":null}"#
        );
        let u: Verdict<u8> = Verdict::Unknown("state budget".into());
        assert_eq!(
            serde_json::to_string(&u).unwrap(),
            r#"{"verdict":"unknown","witness":null,"reason":"state budget"}"#
        );
        assert_eq!(
            serde_json::to_string(&Verdict::<u8>::Holds).unwrap(),
            r#"{"verdict":"holds","witness":null,"reason":null}"#
        );
    }
}
