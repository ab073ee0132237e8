//! File formats for automata: libFAUDES `.gen`, the project's JSON, Graphviz DOT (DESIGN.md
//! section 8). Formats convert between text and [`crate::Automaton`]; reading and writing files is
//! the binaries' job (this crate does no IO).

pub mod dot;
pub mod faudes;
pub mod json;
