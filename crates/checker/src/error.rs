//! The error type of the checker: models that cannot be built or runs that cannot start. A run
//! that exceeds its budget is not an error: it ends with verdict unknown.

use thiserror::Error;

/// What prevents a model from being built or a run from starting.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CheckError {
    /// A composition has more components than a packed state can address.
    #[error("{given} components exceed the limit of {limit}")]
    TooManyComponents {
        /// The number of components given.
        given: usize,
        /// The limit.
        limit: usize,
    },
    /// The product of the component sizes does not fit a 64-bit packed state.
    #[error("the product of the component sizes ({sizes}) exceeds 2^64 packed states")]
    IndexSpaceTooLarge {
        /// The component sizes, comma separated.
        sizes: String,
    },
    /// The packed tuple does not fit the chosen state type, or (with `max_bits` 256) the
    /// widest supported one, [`crate::Wide`]`<`[`crate::MAX_WORDS`]`>`: each component's digit
    /// lies in one 64-bit word, the components filling the words in digit order.
    #[error(
        "the packed state needs {words} words of 64 bits ({bits} bits of component state, sizes \
         {sizes}), more than the {max_bits} bits of the state type"
    )]
    StateTooWide {
        /// The 64-bit words the packing needs.
        words: usize,
        /// The bits of information in the tuple: the sum of `log2` of the component sizes,
        /// rounded up.
        bits: u32,
        /// The bits of the state type.
        max_bits: u32,
        /// The component sizes, comma separated.
        sizes: String,
    },
    /// A component has no state.
    #[error("component '{0}' has no state")]
    EmptyComponent(String),
    /// An initial tuple or a component declaration does not fit the composition.
    #[error("{0}")]
    Invalid(String),
    /// The worker thread pool could not be created.
    #[error("cannot start the worker threads: {0}")]
    ThreadPool(String),
    /// A distributed run could not start (a process unreachable, a port taken).
    #[error("distributed run: {0}")]
    Distributed(String),
}
