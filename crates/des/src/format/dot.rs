//! Graphviz DOT export (DESIGN.md section 8), for looking at automata: `dot -Tsvg a.dot`.
//!
//! Conventions: states are circles labelled by name (anonymous states by `#n`, their 1-based
//! number), marked states are double circles, every initial state gets an arrow from an invisible
//! point; controllable events are solid edges, uncontrollable events dashed (the usual drawing in
//! supervisory control), unobservable events grey. Parallel edges with the same style between the
//! same two states are merged into one edge labelled `a, b`. Labels are escaped, so any name is
//! safe.

use std::fmt::Write as _;

use crate::automaton::Automaton;

/// Renders an automaton as a Graphviz `digraph`.
pub fn write(a: &Automaton) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "digraph {} {{", quote(a.name()));
    out.push_str("  rankdir=LR;\n  node [shape=circle];\n");
    for q in a.states() {
        let shape = if a.is_marked(q) {
            ", shape=doublecircle"
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "  s{} [label={}{shape}];",
            q.index(),
            quote(&a.state_label(q))
        );
    }
    for (i, q) in a.initial().iter().enumerate() {
        let _ = writeln!(
            out,
            "  init{i} [shape=point, label=\"\"];\n  init{i} -> s{};",
            q.index()
        );
    }
    let ab = a.alphabet();
    for q in a.states() {
        // Edges leave `q` sorted by (event, target): group by (target, style) in first-seen order.
        let mut groups: Vec<(EdgeStyle, Vec<&str>)> = Vec::new();
        for x in a.edges(q) {
            let key = (
                x.target.index(),
                ab.is_controllable(x.event),
                ab.is_observable(x.event),
            );
            match groups.iter_mut().find(|(k, _)| *k == key) {
                Some((_, names)) => names.push(ab.name(x.event)),
                None => groups.push((key, vec![ab.name(x.event)])),
            }
        }
        for ((target, controllable, observable), names) in groups {
            let mut attrs = vec![format!("label={}", quote(&names.join(", ")))];
            if !controllable {
                attrs.push("style=dashed".into());
            }
            if !observable {
                attrs.push("color=gray50, fontcolor=gray50".into());
            }
            let _ = writeln!(out, "  s{} -> s{target} [{}];", q.index(), attrs.join(", "));
        }
    }
    out.push_str("}\n");
    out
}

/// What merges parallel edges: target state, controllable, observable.
type EdgeStyle = (usize, bool, bool);

/// A DOT double-quoted string: backslashes, quotes and line breaks escaped.
fn quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => {}
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::from_lists;

    #[test]
    fn snapshots_of_textbook_automata() {
        for (name, a) in super::super::faudes::textbook() {
            insta::assert_snapshot!(format!("dot_{name}"), write(&a));
        }
    }

    #[test]
    fn renders_marking_initial_styles_and_escapes() {
        let a = from_lists(
            "say \"hi\"",
            &[
                ("I", "s", "W"),
                ("W", "f", "I"),
                ("W", "g", "I"),
                ("I", "s\\", "I"),
            ],
            &["I"],
            &["I"],
            &["s"],
        );
        let dot = write(&a);
        assert!(dot.starts_with("digraph \"say \\\"hi\\\"\" {"), "{dot}");
        assert!(
            dot.contains("s0 [label=\"I\", shape=doublecircle];"),
            "{dot}"
        );
        assert!(dot.contains("s1 [label=\"W\"];"), "{dot}");
        assert!(dot.contains("init0 -> s0;"), "{dot}");
        assert!(dot.contains("s0 -> s1 [label=\"s\"];"), "{dot}");
        assert!(
            dot.contains("s1 -> s0 [label=\"f, g\", style=dashed];"),
            "{dot}"
        );
        assert!(
            dot.contains("s0 -> s0 [label=\"s\\\\\", style=dashed];"),
            "{dot}"
        );
    }
}
