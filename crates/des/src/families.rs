//! Named textbook automata shared by tests, benchmarks and peer comparisons of every crate, so
//! that each model is written once: the transfer line of issue 2 (DESIGN.md section 9).

use crate::automaton::{Automaton, from_lists};

/// Machine `M_i`: `I --s_i--> W --f_i--> I`, `s_i` controllable, `I` initial and marked.
pub fn machine(i: usize) -> Automaton {
    let (s, f) = (format!("s{i}"), format!("f{i}"));
    from_lists(
        &format!("M{i}"),
        &[("I", &s, "W"), ("W", &f, "I")],
        &["I"],
        &["I"],
        &[&s],
    )
}

/// The one-slot buffer `B_i` between machines `i` and `i + 1`: `E --f_i--> F --s_{i+1}--> E`
/// (`f_i` fills it, `s_{i+1}` empties it), `E` initial and marked.
pub fn buffer(i: usize) -> Automaton {
    let (f, s) = (format!("f{i}"), format!("s{}", i + 1));
    from_lists(
        &format!("B{i}"),
        &[("E", &f, "F"), ("F", &s, "E")],
        &["E"],
        &["E"],
        &[&s],
    )
}

/// The transfer line of `machines` machines and `machines - 1` buffers, in line order
/// `M1, B1, M2, ..., M_n`. Their `sync` is the plant times the buffer specification: every tuple
/// is reachable (`2^(2n-1)` states); ten machines give 524,288 states and 2,883,584 transitions.
pub fn transfer_line(machines: usize) -> Vec<Automaton> {
    let mut out = Vec::with_capacity(2 * machines);
    for i in 1..=machines {
        out.push(machine(i));
        if i < machines {
            out.push(buffer(i));
        }
    }
    out
}
