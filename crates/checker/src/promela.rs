//! Export of a composition of automata to Promela, so that SPIN explores exactly the same model
//! (DESIGN.md section 8: peers on the same files).
//!
//! The export is one process whose `do` loop takes one product event per iteration; every event
//! is one `d_step` whose guard is the conjunction of the participants' enabling conditions, and
//! whose body moves every participant. Component `i` is the global variable `c<i>` holding its
//! state index. Because the only control location where SPIN stores states is the loop head,
//! **SPIN's "states stored" equals the number of reachable product states**, plus one when there
//! are several initial tuples (the process's start, before it picks one). The loop head carries
//! an `end` label so that a deadlock of the product is a valid end state, not an error that
//! stops the search. Generate the verifier with `spin -a -o2`: by default SPIN hides
//! variables that are never read from the state vector (a component that never takes part in
//! an enabled event would be one), and its state count would then be smaller.
//!
//! Deterministic participants of an event are encoded compactly (an `if` over their source
//! states inside the `d_step`); a participant with several successors under an event is expanded
//! into one loop option per edge, because a `d_step` would resolve its choice deterministically.

use std::fmt::Write as _;

use des::StateId;

use crate::compose::Composition;
use crate::error::CheckError;

/// The Promela type wide enough for `n` state indices.
fn var_type(n: usize) -> &'static str {
    if n <= 256 {
        "byte"
    } else if n <= 32_768 {
        "short"
    } else {
        "int"
    }
}

/// The Promela model of `c`; every component must be an automaton.
pub fn export(c: &Composition) -> Result<String, CheckError> {
    let automata = (0..c.len())
        .map(|i| {
            c.automaton(i).ok_or_else(|| {
                CheckError::Invalid(format!(
                    "component {i} is written in Rust and has no Promela form"
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = String::new();
    let names: Vec<&str> = c.component_names().collect();
    let _ = writeln!(
        out,
        "/* The composition {} exported by aviary's checker: one process, one d_step per\n   \
         product event; SPIN's stored states are the product's reachable states. */",
        names.join(" || ")
    );
    let init = c.initial_states();
    let single = init.len() == 1;
    for (i, a) in automata.iter().enumerate() {
        let start = if single { c.decode(init[0])[i] } else { 0 };
        let _ = writeln!(
            out,
            "{} c{i} = {start}; /* {}: {} states */",
            var_type(a.num_states()),
            a.name().replace("*/", "* /"),
            a.num_states()
        );
    }
    out.push_str("\nactive proctype product() {\n");
    if !single {
        out.push_str("  if\n");
        for &s in init {
            let t = c.decode(s);
            let assign: Vec<String> = t
                .iter()
                .enumerate()
                .map(|(i, q)| format!("c{i} = {q}"))
                .collect();
            let _ = writeln!(out, "  :: d_step {{ {} }}", assign.join("; "));
        }
        out.push_str("  fi;\n");
    }
    out.push_str("end:\n  do\n");
    let mut options = 0;
    for g in c.alphabet().ids() {
        let name = c.alphabet().name(g);
        // Participants: (component, local event, whether deterministic on this event).
        let mut parts = Vec::new();
        for (i, a) in automata.iter().enumerate() {
            if let Some(le) = a.alphabet().get(name) {
                let det = a.states().all(|q| a.edges_on(q, le).len() <= 1);
                parts.push((i, le, det));
            }
        }
        if parts.is_empty() {
            continue;
        }
        let mut guard = Vec::new();
        let mut body = Vec::new();
        let mut choices: Vec<Vec<(String, String)>> = vec![Vec::new()];
        for &(i, le, det) in &parts {
            let a = automata[i];
            let edges: Vec<(StateId, StateId)> = a
                .states()
                .flat_map(|q| a.edges_on(q, le).iter().map(move |x| (q, x.target)))
                .collect();
            if edges.is_empty() {
                guard.clear();
                choices.clear();
                break;
            }
            if det {
                let sources: Vec<String> =
                    edges.iter().map(|(q, _)| format!("c{i} == {q}")).collect();
                guard.push(format!("({})", sources.join(" || ")));
                let moves: Vec<String> = edges
                    .iter()
                    .filter(|(q, t)| q != t)
                    .map(|(q, t)| format!(":: c{i} == {q} -> c{i} = {t}"))
                    .collect();
                if !moves.is_empty() {
                    body.push(format!("if {} :: else fi", moves.join(" ")));
                }
            } else {
                choices = choices
                    .iter()
                    .flat_map(|ch| {
                        edges.iter().map(move |(q, t)| {
                            let mut ch = ch.clone();
                            ch.push((format!("c{i} == {q}"), format!("c{i} = {t}")));
                            ch
                        })
                    })
                    .collect();
            }
        }
        for ch in &choices {
            options += 1;
            let mut g2 = guard.clone();
            g2.extend(ch.iter().map(|(g, _)| g.clone()));
            let mut b2: Vec<String> = ch.iter().map(|(_, b)| b.clone()).collect();
            b2.extend(body.iter().cloned());
            if b2.is_empty() {
                b2.push("skip".into());
            }
            let _ = writeln!(
                out,
                "  :: d_step {{ {} -> {} }} /* {} */",
                g2.join(" && "),
                b2.join("; "),
                name.replace("*/", "* /")
            );
        }
    }
    if options == 0 {
        // No event is ever enabled: a loop needs one option, and this one never executes.
        out.push_str("  :: false -> skip\n");
    }
    out.push_str("  od\n}\n");
    Ok(out)
}
