//! The project's own JSON format for automata (documented in the README).
