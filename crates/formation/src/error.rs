//! The error type of the formation models.

use std::sync::Arc;

use thiserror::Error;

/// What is wrong with a scenario or a request on the formation models, or what stopped a run.
#[derive(Debug, Clone, Error)]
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
    /// A follower's local supervisor could not be built from its design.
    #[error("the local supervisor of follower {follower}: {source}")]
    LocalSupervisor {
        /// The follower (1-based).
        follower: usize,
        /// The automata layer's error.
        #[source]
        source: des::DesError,
    },
    /// The worker threads of a run could not be started.
    #[error("cannot start {threads} worker threads (0: one per core): {source}")]
    ThreadPool {
        /// The number of threads asked for.
        threads: usize,
        /// Rayon's error (shared, so the error stays `Clone`).
        #[source]
        source: Arc<rayon::ThreadPoolBuildError>,
    },
}
