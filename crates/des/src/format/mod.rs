//! File formats for automata: libFAUDES `.gen`, the project's JSON, Graphviz DOT (DESIGN.md
//! section 8), DESUMA `.fsm`, and the module formats Supremica/Waters `.wmod` and CIF (issue 13).
//! Formats convert between text and [`crate::Automaton`] or [`crate::Module`]; reading and
//! writing files is the binaries' job (this crate does no IO).

pub mod cif;
pub mod dot;
pub mod faudes;
pub mod fsm;
pub mod json;
mod names;
pub mod wmod;
