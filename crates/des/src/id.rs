//! Dense integer identifiers for states and events.
//!
//! Following `regex-automata`, IDs are `u32` newtypes: a [`StateId`] can never be confused with an
//! [`EventId`], and both index slices directly through [`StateId::index`] / [`EventId::index`].

use serde::{Deserialize, Serialize};

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
        #[serde(transparent)]
        pub struct $name(u32);

        impl $name {
            /// The largest representable identifier.
            pub const MAX: usize = u32::MAX as usize - 1;

            /// Makes an identifier from an index.
            ///
            /// # Panics
            /// Panics when `index` exceeds [`Self::MAX`]; automata are capped far below that by
            /// their builders, so this is an internal invariant, not an input error.
            #[inline]
            pub fn new(index: usize) -> Self {
                assert!(index <= Self::MAX, "identifier {index} out of range");
                Self(index as u32)
            }

            /// Makes an identifier from a raw `u32`.
            #[inline]
            pub const fn from_u32(raw: u32) -> Self {
                Self(raw)
            }

            /// The identifier as a slice index.
            #[inline]
            pub const fn index(self) -> usize {
                self.0 as usize
            }

            /// The identifier as a raw `u32`.
            #[inline]
            pub const fn as_u32(self) -> u32 {
                self.0
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}

id_type!(
    /// A state of one automaton, an index into its state table.
    StateId
);
id_type!(
    /// An event of one alphabet, an index into its event table.
    EventId
);
