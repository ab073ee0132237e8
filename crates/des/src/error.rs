//! The error type of the automata layer.
//!
//! Every precondition an operation cannot express in its types (a deterministic operand, a known
//! event, a state budget) is reported as a [`DesError`], never as a panic.

use thiserror::Error;

/// What went wrong in an operation on automata.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum DesError {
    /// The operation needs a deterministic automaton (one initial state, at most one successor
    /// per state and event).
    #[error("automaton '{automaton}' is not deterministic: {detail}")]
    NotDeterministic {
        /// The automaton's name.
        automaton: String,
        /// Where the nondeterminism is.
        detail: String,
    },
    /// The automaton has no initial state where one is required.
    #[error("automaton '{automaton}' has no initial state")]
    NoInitialState {
        /// The automaton's name.
        automaton: String,
    },
    /// An event name was not found in an alphabet.
    #[error("unknown event '{event}'{context}")]
    UnknownEvent {
        /// The event name.
        event: String,
        /// Where it was looked up (may be empty).
        context: String,
    },
    /// The same event carries different flags in two automata.
    #[error("event '{event}' is {detail}")]
    InconsistentEvent {
        /// The event name.
        event: String,
        /// How the declarations disagree.
        detail: String,
    },
    /// A result would exceed a size limit.
    #[error("{what}: {given} exceeds the limit of {limit}")]
    TooLarge {
        /// What grew too large.
        what: String,
        /// The size reached or requested.
        given: usize,
        /// The limit in force.
        limit: usize,
    },
    /// A file could not be parsed or is inconsistent.
    #[error("{}{message}", line.map(|l| format!("line {l}: ")).unwrap_or_default())]
    Format {
        /// The 1-based line where the problem is, when there is one.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The arguments of an operation do not fit together.
    #[error("{0}")]
    Invalid(String),
    /// A [`crate::lockstep::Limit`] stopped the operation: its reason (a memory budget).
    #[error("{0}")]
    Stopped(String),
}

/// Results of this crate.
pub type Result<T, E = DesError> = std::result::Result<T, E>;
