//! The error type of the formation models.

use thiserror::Error;

/// What is wrong with a scenario or a request on the formation models.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FormationError {
    /// A parameter is out of range or the parameters do not fit together.
    #[error("{0}")]
    Parameter(String),
    /// A scenario file could not be parsed.
    #[error("{}{message}", line.map(|l| format!("line {l}: ")).unwrap_or_default())]
    Parse {
        /// The 1-based line of the problem, when known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// A model of the checker could not be built or run.
    #[error(transparent)]
    Check(#[from] checker::CheckError),
    /// An operation of the automata layer failed.
    #[error(transparent)]
    Des(#[from] des::DesError),
}
