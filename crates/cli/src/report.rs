//! JSON and text reports shared by the commands (issue 2's conventions): counts are integers
//! named `states`, `events`, `transitions`; a verdict is
//! `{"verdict": "holds" | "violated" | "unknown", "witness": ..., "reason": ...}`; boolean
//! commands add `"result": true | false` (`null` when unknown).

use serde_json::{Value, json};

use des::{Automaton, Verdict};

/// The verdict object: `witness` is `null` unless violated, `reason` is the explanation (the
/// violation in words, or why the verdict is unknown), `null` when the property holds.
pub fn verdict_json(verdict: &Verdict<Value>, reason: Option<&str>) -> Value {
    let reason = match verdict {
        Verdict::Unknown(r) => Some(r.as_str()),
        _ => reason,
    };
    json!({
        "verdict": verdict.word(),
        "witness": verdict.witness().cloned().unwrap_or(Value::Null),
        "reason": reason,
    })
}

/// The answer of a boolean command (`des controllable`, `nonblocking`, `equal`, `bisim`).
#[derive(Clone, Debug, PartialEq)]
pub struct BooleanReport {
    /// The verdict, with the witness as JSON.
    pub verdict: Verdict<Value>,
    /// The witness in words, printed after `false` (one line each).
    pub witness_lines: Vec<String>,
    /// A one-line explanation of a violation.
    pub reason: Option<String>,
}

impl BooleanReport {
    /// A report that the property holds.
    pub fn holds() -> Self {
        Self {
            verdict: Verdict::Holds,
            witness_lines: Vec::new(),
            reason: None,
        }
    }

    /// A violation with its witness (JSON and text) and explanation.
    pub fn violated(witness: Value, witness_lines: Vec<String>, reason: String) -> Self {
        Self {
            verdict: Verdict::Violated(witness),
            witness_lines,
            reason: Some(reason),
        }
    }

    /// An undecided verdict.
    pub fn unknown(reason: String) -> Self {
        Self {
            verdict: Verdict::Unknown(reason),
            witness_lines: Vec::new(),
            reason: None,
        }
    }

    /// `{"result": ..., "verdict": ..., "witness": ..., "reason": ...}`.
    pub fn to_json(&self) -> Value {
        let mut v = verdict_json(&self.verdict, self.reason.as_deref());
        let result = match self.verdict {
            Verdict::Holds => json!(true),
            Verdict::Violated(_) => json!(false),
            Verdict::Unknown(_) => Value::Null,
        };
        v.as_object_mut()
            .expect("verdict_json makes an object")
            .insert("result".into(), result);
        v
    }

    /// The text form: `true`, or `false` followed by the reason and the witness lines, or
    /// `unknown` followed by the reason.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        match &self.verdict {
            Verdict::Holds => out.push_str("true\n"),
            Verdict::Violated(_) => {
                out.push_str("false\n");
                if let Some(r) = &self.reason {
                    out.push_str(r);
                    out.push('\n');
                }
                for l in &self.witness_lines {
                    out.push_str(l);
                    out.push('\n');
                }
            }
            Verdict::Unknown(r) => {
                out.push_str("unknown\n");
                out.push_str(r);
                out.push('\n');
            }
        }
        out
    }
}

/// The counts of an automaton: `states`, `events`, `transitions`, `initial`, `marked`,
/// `deterministic`, plus its `name`.
pub fn counts_json(a: &Automaton) -> Value {
    json!({
        "name": a.name(),
        "states": a.num_states(),
        "events": a.alphabet().len(),
        "transitions": a.num_transitions(),
        "initial": a.initial().len(),
        "marked": a.num_marked(),
        "deterministic": a.is_deterministic(),
    })
}

/// A word as text: events separated by spaces, `ε` for the empty word.
pub fn word_text<S: AsRef<str>>(word: &[S]) -> String {
    if word.is_empty() {
        "ε (the empty string)".to_string()
    } else {
        word.iter()
            .map(|s| s.as_ref())
            .collect::<Vec<_>>()
            .join(" ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boolean_report_shapes() {
        assert_eq!(
            BooleanReport::holds().to_json(),
            json!({"result": true, "verdict": "holds", "witness": null, "reason": null})
        );
        assert_eq!(BooleanReport::holds().to_text(), "true\n");
        let v = BooleanReport::violated(json!(["a"]), vec!["witness: a".into()], "why".into());
        assert_eq!(
            v.to_json(),
            json!({"result": false, "verdict": "violated", "witness": ["a"], "reason": "why"})
        );
        assert_eq!(v.to_text(), "false\nwhy\nwitness: a\n");
        let u = BooleanReport::unknown("budget hit".into());
        assert_eq!(
            u.to_json(),
            json!({"result": null, "verdict": "unknown", "witness": null, "reason": "budget hit"})
        );
        assert_eq!(u.to_text(), "unknown\nbudget hit\n");
    }

    #[test]
    fn words() {
        assert_eq!(word_text(&["a", "b"]), "a b");
        assert_eq!(word_text::<&str>(&[]), "ε (the empty string)");
    }
}
