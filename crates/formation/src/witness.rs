//! The witnesses of the obligations' verdicts, in the paper's vocabulary: counterexample traces
//! ([`Witness`], with the followers' regions when they live in the refined closed loop) and the
//! conditions of Lemma 5 a row rests on ([`Conditions`]).
//!
//! Designs, the report of [`crate::obligations`] and the simulator's counterexample flights
//! (crate `sim`) all speak these types; of the crate they use only the partition's regions.

use des::Verdict;
use serde::Serialize;

use crate::partition::Region;

/// The followers' regions as witnesses show them: `(i,j) / (i,j) / ..`, follower 1 first.
pub fn regions_text(regions: impl IntoIterator<Item = Region>) -> String {
    regions
        .into_iter()
        .map(|r| r.to_string())
        .collect::<Vec<_>>()
        .join(" / ")
}

/// One step of a counterexample: the event and the followers' regions after it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WitnessStep {
    /// The event, by name.
    pub event: String,
    /// The regions of the followers after the event (`(i,j) / (i,j)`), when the witness lives
    /// in the refined closed loop.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub regions: Option<String>,
}

/// A counterexample or other witness, printable in the paper's vocabulary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Witness {
    /// One line: what goes wrong.
    pub summary: String,
    /// The initial regions (refined closed loop) or state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial: Option<String>,
    /// The events, in order.
    pub steps: Vec<WitnessStep>,
    /// For a lasso, the step index (0-based) where the cycle starts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loop_start: Option<usize>,
    /// The full state at the end of the trace, when known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub last_state: Option<String>,
    /// Each follower's region at the start and after every step, when the witness lives in the
    /// refined closed loop (empty otherwise): the trace typed, for replay (`simulate
    /// --counterexample` flies it).
    #[serde(skip)]
    pub path: Vec<Vec<Region>>,
}

impl Witness {
    /// A witness of a string of events (no regions, no initial state).
    pub(crate) fn of_string(summary: String, events: &[String]) -> Self {
        Self {
            summary,
            initial: None,
            steps: events
                .iter()
                .map(|e| WitnessStep {
                    event: e.clone(),
                    regions: None,
                })
                .collect(),
            loop_start: None,
            last_state: None,
            path: Vec::new(),
        }
    }
}

/// The conditions of Lemma 5 for the paper's `A_C` of every pair (DESIGN.md section 5,
/// obligation 3), each with its verdict and witness: the first pair that violates it, or that
/// leaves it unknown, decides. DC3 and DC4 depend on the projection form and are decided in
/// both (observer and the paper's quotient).
#[derive(Clone, Debug, Serialize)]
pub struct Conditions {
    /// DC1 (choice): two events no agent shares, both enabled, can happen in both orders.
    #[serde(serialize_with = "serialize_verdict")]
    pub dc1: Verdict<Witness>,
    /// DC2 (order): what follows does not depend on the order of such two events.
    #[serde(serialize_with = "serialize_verdict")]
    pub dc2: Verdict<Witness>,
    /// DC3 (interleaving): `L(P_1(A_C) || P_2(A_C)) ⊆ L(A_C)`, both projection forms.
    #[serde(serialize_with = "serialize_verdict")]
    pub dc3: Verdict<Witness>,
    /// DC4 (determinism): each `P_k(A_C)` deterministic up to the languages of its successors,
    /// both projection forms.
    #[serde(serialize_with = "serialize_verdict")]
    pub dc4: Verdict<Witness>,
    /// The direct test `A_C ≅ P_1(A_C) || P_2(A_C)` with observer projections.
    #[serde(serialize_with = "serialize_verdict")]
    pub direct_observer: Verdict<Witness>,
    /// The direct test with the paper's quotient projections.
    #[serde(serialize_with = "serialize_verdict")]
    pub direct_quotient: Verdict<Witness>,
}

impl Conditions {
    /// Every condition as (field name, label in the paper's words, verdict), in table order.
    pub fn named(&self) -> [(&'static str, &'static str, &Verdict<Witness>); 6] {
        [
            ("dc1", "DC1 (choice)", &self.dc1),
            ("dc2", "DC2 (order)", &self.dc2),
            ("dc3", "DC3 (interleaving)", &self.dc3),
            ("dc4", "DC4 (determinism)", &self.dc4),
            (
                "direct_observer",
                "A_C ≅ ||P_k(A_C), observer",
                &self.direct_observer,
            ),
            (
                "direct_quotient",
                "A_C ≅ ||P_k(A_C), quotient",
                &self.direct_quotient,
            ),
        ]
    }
}

/// A row's verdict in the project's JSON convention (`des::Verdict`'s), with the violation in
/// words as the reason of a violated verdict.
pub(crate) fn serialize_verdict<S: serde::Serializer>(
    v: &Verdict<Witness>,
    s: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeStruct as _;
    let mut out = s.serialize_struct("Verdict", 3)?;
    out.serialize_field("verdict", v.word())?;
    out.serialize_field("witness", &v.witness())?;
    let reason = match v {
        Verdict::Holds => None,
        Verdict::Violated(w) => Some(w.summary.as_str()),
        Verdict::Unknown(r) => Some(r.as_str()),
    };
    out.serialize_field("reason", &reason)?;
    out.end()
}

/// A controllability counterexample in the paper's vocabulary: the string, then the
/// uncontrollable event the specification disables.
pub(crate) fn controllability_witness(w: &des::control::ControllabilityWitness) -> Witness {
    Witness::of_string(
        format!(
            "after this string the plant (at {}) can do the uncontrollable {}, which the \
             specification (at {}) disables",
            w.plant_state, w.event, w.spec_state
        ),
        &w.string,
    )
}
